//! τ lookups in the bridge scene: the precomputed τ-map (`TauMap`, what the
//! closed loop reads) against the exact scan of every facing edge
//! (`SceneTau`), at seeded random rotor positions; and building the map.

// `criterion_group!` expands to an undocumented `pub fn`.
#![allow(missing_docs)]

mod common;

use arslrm::aero::map::TauMap;
use arslrm::aero::TauField;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use std::hint::black_box;
use std::time::Duration;

/// Rotor positions per batch (reported per element).
const N: usize = 1024;

fn bench_lookup(c: &mut Criterion) {
    let world = common::bridge_world();
    let pts = common::random_rotor_points(&world, N, 7);
    let map = world.tau();
    let exact = world.tau().exact();

    let mut g = c.benchmark_group("tau_lookup");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("map_sample", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &p in black_box(&pts) {
                acc += map.sample(p).tau;
            }
            acc
        })
    });
    g.bench_function("map_tau", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &p in black_box(&pts) {
                acc += map.tau(p);
            }
            acc
        })
    });
    g.bench_function("exact_sample", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &p in black_box(&pts) {
                acc += exact.sample(p).tau;
            }
            acc
        })
    });
    g.bench_function("exact_tau", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &p in black_box(&pts) {
                acc += exact.tau(p);
            }
            acc
        })
    });
    g.finish();
}

fn bench_build(c: &mut Criterion) {
    let scn = common::bridge();
    let world = common::bridge_world();
    let exact = world.tau().exact().clone();
    let l = world.scene().limits;
    let h = scn.aero.map_resolution;

    let mut g = c.benchmark_group("tau_map");
    g.bench_function("build_bridge", |b| {
        b.iter_batched(
            || exact.clone(),
            |e| TauMap::new(e, l.x, l.z, black_box(h)),
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    targets = bench_lookup, bench_build
}
criterion_main!(benches);
