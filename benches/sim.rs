//! One simulated second of closed-loop flight in the bridge world
//! (controller → aerodynamic block → Runge-Kutta plant, RK3 by default, one
//! step per 5 ms controller period, one thread): with the τ-map, without
//! aerodynamics, recording a trace, and at 1 ms steps with the aerodynamic
//! block every step.
//! Target: ≤ 40 µs per simulated second with the τ-map.

// `criterion_group!` expands to an undocumented `pub fn`.
#![allow(missing_docs)]

mod common;

use arslrm::aero::NoAero;
use arslrm::sim::Trace;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::time::Duration;

fn bench_sim(c: &mut Criterion) {
    let world = common::bridge_world();
    let reference = common::hover_and_move(&world);
    let k_end = (1.0 / world.sim().dt).round() as u64;
    assert_eq!(k_end as f64 * world.sim().dt, 1.0, "one simulated second");
    let start = world.start_state();
    let aero = world.simulator(world.tau()).expect("simulator");
    let no_aero = world.simulator(&NoAero).expect("simulator");

    // The fixture must be a clean flight, or we would time an early exit.
    let mut s = start;
    let o = aero.run(&mut s, &reference, k_end, None, None);
    assert!(o.is_completed(), "aero: {o:?}");
    let mut s = start;
    let o = no_aero.run(&mut s, &reference, k_end, None, None);
    assert!(o.is_completed(), "no aero: {o:?}");
    let mut s = start;
    let mut tr = Trace::default();
    let o = aero.run(&mut s, &reference, k_end, Some(&mut tr), None);
    assert!(o.is_completed(), "aero, recorded: {o:?}");
    let tau = tr
        .tau_left
        .iter()
        .chain(&tr.tau_right)
        .fold(1.0f64, |m, t| m.max(*t));
    eprintln!(
        "fixture: {} rows, min clearance {:.3} m, max tau {tau:.4}, end q {:.3?}",
        tr.len(),
        s.min_clearance,
        s.x.q
    );

    let mut g = c.benchmark_group("sim_1s");
    g.bench_function("aero", |b| {
        b.iter(|| {
            let mut s = black_box(start);
            let o = aero.run(&mut s, black_box(&reference), k_end, None, None);
            (o, s)
        })
    });
    g.bench_function("no_aero", |b| {
        b.iter(|| {
            let mut s = black_box(start);
            let o = no_aero.run(&mut s, black_box(&reference), k_end, None, None);
            (o, s)
        })
    });
    // Five steps per controller period, the aerodynamic block at each.
    let fine = arslrm::params::SimConfig {
        dt: world.sim().dt / 5.0,
        aero_every_step: true,
        ..*world.sim()
    };
    let every_step = arslrm::sim::Simulator::new(
        world.model(),
        world.controller(),
        world.scene(),
        world.tau(),
        fine,
    )
    .expect("simulator");
    let fine_reference = common::hover_and_move_at(&world, fine.dt);
    g.bench_function("aero_every_step_dt1ms", |b| {
        b.iter(|| {
            let mut s = black_box(start);
            let o = every_step.run(&mut s, black_box(&fine_reference), 5 * k_end, None, None);
            (o, s)
        })
    });
    g.bench_function("aero_trace", |b| {
        b.iter(|| {
            let mut s = black_box(start);
            let mut tr = Trace::default();
            let o = aero.run(&mut s, black_box(&reference), k_end, Some(&mut tr), None);
            (o, tr)
        })
    });
    g.finish();
}

/// MP-ARM-RADA's edge check: one simulated second flown by the nominal
/// world and M = 8 perturbed worlds, in lockstep against one member after
/// another; then four such ensembles together in the lanes, as the
/// planner's batches fly them (throughput in member-steps).
fn bench_ensemble(c: &mut Criterion) {
    use arslrm::uncertainty::{ensemble_worlds, Ensemble};
    let world = common::bridge_world();
    let reference = common::hover_and_move(&world);
    let k_end = (1.0 / world.sim().dt).round() as u64;
    let worlds = ensemble_worlds(&world, 1, 8, 4);
    let ens = Ensemble::new(
        world.simulator(world.tau()).expect("simulator"),
        &worlds,
        world.scene(),
    );
    let root = ens.root(&world);
    let mut a = root.clone();
    let mut b = root.clone();
    assert!(
        ens.fly(&mut a, &reference, k_end),
        "a clean flight for every member"
    );
    assert!(ens.fly_sequential(&mut b, &reference, k_end));
    assert_eq!(a, b, "lockstep and sequential flights agree");
    let mut g = c.benchmark_group("ensemble_1s");
    g.throughput(criterion::Throughput::Elements(ens.len() as u64 * k_end));
    g.bench_function("lockstep_m8", |bn| {
        bn.iter(|| {
            let mut s = black_box(root.clone());
            (ens.fly(&mut s, black_box(&reference), k_end), s)
        })
    });
    g.bench_function("sequential_m8", |bn| {
        bn.iter(|| {
            let mut s = black_box(root.clone());
            (ens.fly_sequential(&mut s, black_box(&reference), k_end), s)
        })
    });
    g.finish();

    // The planner's batches fly several edges' members together
    // (`plan::batch`): four ensembles, each along its own reference, all
    // 36 members in the lanes (`Ensemble::fly_many`), against the four one
    // member after another.
    let refs: Vec<_> = [1.0, -0.5, 0.7, -0.3]
        .iter()
        .map(|f| {
            let mut r = reference.clone();
            let d = &mut r.segments[1].delta;
            *d = [d[0] * f, d[1] * f.abs(), d[2] * f];
            r
        })
        .collect();
    let k_ends = vec![k_end; refs.len()];
    let roots = vec![root.clone(); refs.len()];
    let mut a = roots.clone();
    let v = ens.fly_many(&mut a, &refs, &k_ends);
    assert!(v.iter().all(|&c| c), "{v:?}");
    for (e, r) in refs.iter().enumerate() {
        let mut b = root.clone();
        assert!(ens.fly_sequential(&mut b, r, k_end));
        assert_eq!(a[e], b, "ensemble {e}: lanes and sequential flights agree");
    }
    let mut g = c.benchmark_group("ensembles_4x_1s");
    g.throughput(criterion::Throughput::Elements(
        (refs.len() * ens.len()) as u64 * k_end,
    ));
    g.bench_function("lanes_m8", |bn| {
        bn.iter(|| {
            let mut s = black_box(roots.clone());
            (ens.fly_many(&mut s, black_box(&refs), &k_ends), s)
        })
    });
    g.bench_function("sequential_m8", |bn| {
        bn.iter(|| {
            let mut s = black_box(roots.clone());
            let clear: Vec<bool> = s
                .iter_mut()
                .zip(&refs)
                .map(|(s, r)| ens.fly_sequential(s, black_box(r), k_end))
                .collect();
            (clear, s)
        })
    });
    g.finish();
}

/// Eight flights of the nominal closed loop with aerodynamics (the
/// planner's DA/ADA edge checks): side by side in lanes
/// (`Simulator::run_side_by_side`, eight lanes) against one after another
/// (`Simulator::run`), throughput in flight-steps.
fn bench_lanes(c: &mut Criterion) {
    let world = common::bridge_world();
    let reference = common::hover_and_move(&world);
    let k_end = (1.0 / world.sim().dt).round() as u64;
    let aero = world.simulator(world.tau()).expect("simulator");
    let start = world.start_state();
    let mut g = c.benchmark_group("flights_1s");
    g.throughput(criterion::Throughput::Elements(8 * k_end));
    g.bench_function("lanes_w8", |bn| {
        bn.iter(|| {
            let mut states = [black_box(start); 8];
            let outcomes = aero.run_side_by_side(&mut states, black_box(&reference), k_end);
            assert!(outcomes.iter().all(|o| o.is_completed()));
            states
        })
    });
    g.bench_function("alone_x8", |bn| {
        bn.iter(|| {
            (0..8)
                .map(|_| {
                    let mut s = black_box(start);
                    aero.run(&mut s, black_box(&reference), k_end, None, None)
                        .is_completed()
                })
                .filter(|c| *c)
                .count()
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(30)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = bench_sim, bench_ensemble, bench_lanes
}
criterion_main!(benches);
