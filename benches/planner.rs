//! Planning the bridge scenario: one full MP-ARM-ADA plan with the scenario's
//! own `[planner]` table (global rayon pool, then pools of 1 and 2 threads),
//! one full MP-ARM-RADA plan (its 8 perturbed worlds per edge) on one thread,
//! and the growth of the planner's cost with the iteration budget for MP-ARM
//! (geometric edges) and MP-ARM-DA (closed-loop edges without aerodynamics);
//! MP-ARM at 1 000, 3 000 and 10 000 iterations on pools of 1 and 2 threads
//! (`plan_mp_arm_threads`: what a second core buys the geometric planner);
//! MP-ARM's search to its first solution on pools of 1 and 2 threads
//! (`plan_mp_arm_first`: the world built once, no shortcuts, the figure the
//! peer table's `t_first` compares with OMPL's RRT*).
//!
//! A plan takes up to a few seconds: every benchmark runs criterion's minimum
//! of 10 samples of one plan each (flat sampling, tiny warm-up).

// `criterion_group!` expands to an undocumented `pub fn`.
#![allow(missing_docs)]

mod common;

use arslrm::{Hooks, PlanRequest, PlanStatus, PlannerKind, Scenario, World};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode};
use std::hint::black_box;
use std::time::Duration;

/// Plans `scn` with `kind`; returns the status and tree size (kept alive).
fn plan_once(scn: &Scenario, kind: PlannerKind) -> (PlanStatus, usize) {
    let mut req = PlanRequest::new(black_box(scn).clone(), kind);
    req.execute = false;
    let r = req.run(&Hooks::default()).expect("plan").plan;
    (r.status, r.nodes)
}

/// A rayon pool of `threads` workers.
fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("rayon pool")
}

fn with_iterations(n: usize) -> Scenario {
    let mut scn = common::bridge();
    scn.planner.iterations = n;
    scn.planner.max_iterations = 0; // a fixed budget, solved or not
    scn
}

fn slow_group<'a>(
    c: &'a mut Criterion,
    name: &str,
) -> criterion::BenchmarkGroup<'a, criterion::measurement::WallTime> {
    let mut g = c.benchmark_group(name);
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(1));
    g
}

fn bench_ada(c: &mut Criterion) {
    let scn = common::bridge();
    let mut g = slow_group(c, "plan_ada_bridge");
    g.bench_function("global_pool", |b| {
        b.iter(|| plan_once(&scn, PlannerKind::Ada))
    });
    for threads in [1usize, 2] {
        let pool = pool(threads);
        g.bench_with_input(BenchmarkId::new("threads", threads), &threads, |b, _| {
            b.iter(|| pool.install(|| plan_once(&scn, PlannerKind::Ada)))
        });
    }
    g.finish();
    let mut g = slow_group(c, "plan_rada_bridge");
    let one = pool(1);
    g.bench_with_input(BenchmarkId::new("threads", 1), &1, |b, _| {
        b.iter(|| one.install(|| plan_once(&scn, PlannerKind::Rada)))
    });
    g.finish();
}

fn bench_scaling(c: &mut Criterion) {
    let mut g = slow_group(c, "plan_mp_arm_iterations");
    for n in [1000usize, 2000, 4000, 8000] {
        let scn = with_iterations(n);
        g.bench_with_input(BenchmarkId::from_parameter(n), &scn, |b, scn| {
            b.iter(|| plan_once(scn, PlannerKind::MpArm))
        });
    }
    g.finish();

    let mut g = slow_group(c, "plan_da_iterations");
    for n in [500usize, 1000, 2000] {
        let scn = with_iterations(n);
        g.bench_with_input(BenchmarkId::from_parameter(n), &scn, |b, scn| {
            b.iter(|| plan_once(scn, PlannerKind::Da))
        });
    }
    g.finish();
}

fn bench_threads(c: &mut Criterion) {
    let mut g = slow_group(c, "plan_mp_arm_threads");
    for n in [1000usize, 3000, 10_000] {
        let scn = with_iterations(n);
        for threads in [1usize, 2] {
            let pool = pool(threads);
            g.bench_with_input(
                BenchmarkId::new(format!("{n}_it"), format!("{threads}_threads")),
                &scn,
                |b, scn| b.iter(|| pool.install(|| plan_once(scn, PlannerKind::MpArm))),
            );
        }
    }
    g.finish();
}

fn bench_first(c: &mut Criterion) {
    let mut scn = common::bridge();
    // A budget of one iteration that an unsolved search extends: the search
    // stops at the end of the round that found its first solution.
    scn.planner.iterations = 1;
    scn.planner.shortcut_attempts = 0;
    scn.planner.smooth = false;
    let world = World::new(&scn).expect("world");
    let mut g = c.benchmark_group("plan_mp_arm_first");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(3));
    for threads in [1usize, 2] {
        let pool = pool(threads);
        g.bench_with_input(BenchmarkId::new("threads", threads), &threads, |b, _| {
            b.iter(|| {
                // Seeds 1-10 (the peer table's), one search each.
                pool.install(|| {
                    (1..=10u64)
                        .map(|seed| {
                            let mut cfg = scn.planner;
                            cfg.seed = seed;
                            let r = arslrm::plan::plan(
                                &world,
                                scn.goal,
                                black_box(&cfg),
                                PlannerKind::MpArm,
                                &Hooks::default(),
                            )
                            .expect("plan");
                            assert_eq!(r.status, PlanStatus::Solved);
                            r.iterations
                        })
                        .sum::<usize>()
                })
            })
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    bench_ada,
    bench_scaling,
    bench_threads,
    bench_first
);
criterion_main!(benches);
