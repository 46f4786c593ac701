//! One footprint check on the bridge (issue 11, item 1): the closed-form
//! queries against the parry2d reference they replaced, side by side on the
//! same seeded states (q1, q3 over the operational limits, |q5| ≤ 0.4 rad,
//! any arm angle), cycling through a batch. Reported per check.
//! Target: ≤ 80 ns per check.

// `criterion_group!` expands to an undocumented `pub fn`.
#![allow(missing_docs)]

mod common;

use arslrm::geometry::Footprint;
use arslrm::scene::{Scene, StateCheck};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use std::time::Duration;

/// Footprints per batch (reported per element).
const N: usize = 1024;

fn bench_footprint(c: &mut Criterion) {
    let scn = common::bridge();
    let scene = &scn.scene;
    let l = scene.limits;
    let mut g = common::Gen::new(7);
    let fps: Vec<Footprint> = (0..N)
        .map(|_| {
            let q = [
                g.range(l.x[0], l.x[1]),
                g.range(l.z[0], l.z[1]),
                g.range(-0.4, 0.4),
                g.range(-std::f64::consts::PI, std::f64::consts::PI),
            ];
            Footprint::new(&scn.vehicle, &q)
        })
        .collect();
    let hits = fps.iter().filter(|f| scene.is_collision(f)).count();
    eprintln!("footprint fixture: {N} states, {hits} in collision");

    let mut grp = c.benchmark_group("footprint_bridge");
    grp.throughput(Throughput::Elements(N as u64));
    type Check = fn(&Scene, &Footprint) -> StateCheck;
    let checks: [(&str, Check); 2] = [
        ("check_parry", Scene::check_reference),
        ("check_fast", Scene::check),
    ];
    for (name, check) in checks {
        grp.bench_function(name, |b| {
            b.iter(|| {
                let s = black_box(scene);
                black_box(&fps).iter().fold(0.0, |a, f| {
                    let c = check(s, f);
                    a + c.clearance.distance.min(9.0) + c.limit_slack
                })
            })
        });
    }
    grp.bench_function("is_collision_parry", |b| {
        b.iter(|| {
            let s = black_box(scene);
            black_box(&fps)
                .iter()
                .filter(|f| s.is_collision_reference(f))
                .count()
        })
    });
    grp.bench_function("is_collision_fast", |b| {
        b.iter(|| {
            let s = black_box(scene);
            black_box(&fps).iter().filter(|f| s.is_collision(f)).count()
        })
    });
    grp.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(30)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    targets = bench_footprint
}
criterion_main!(benches);
