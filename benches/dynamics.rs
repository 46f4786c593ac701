//! Plant benchmarks: closed-form accelerations (eq. 3), one RK4 and one RK3 step, and the
//! mass matrix `A(q)` (eq. 4), each over a batch of seeded random states.

// `criterion_group!` expands to an undocumented `pub fn`.
#![allow(missing_docs)]

mod common;

use arslrm::dynamics::{Inputs, Model, State};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use std::time::Duration;

/// States per batch (reported per element).
const N: usize = 64;

fn inputs() -> (Model, Vec<(State, Inputs)>) {
    let scn = common::bridge();
    (Model::new(scn.vehicle), common::random_states(N, 42))
}

fn bench_dynamics(c: &mut Criterion) {
    let (model, states) = inputs();
    let dt = 1e-3;
    let mut g = c.benchmark_group("dynamics");
    g.throughput(Throughput::Elements(N as u64));

    g.bench_function("accelerations", |b| {
        b.iter(|| {
            let m = black_box(&model);
            let mut acc = 0.0;
            for (s, inp) in black_box(&states) {
                let a = m.accelerations(&s.q, &s.u, inp);
                acc += a[0] + a[1] + a[2] + a[3];
            }
            acc
        })
    });

    g.bench_function("rk4_step", |b| {
        b.iter(|| {
            let m = black_box(&model);
            let mut acc = 0.0;
            for (s, inp) in black_box(&states) {
                let n = m.rk4_step(s, inp, dt);
                acc += n.q[0] + n.u[3];
            }
            acc
        })
    });

    g.bench_function("rk3_step", |b| {
        b.iter(|| {
            let m = black_box(&model);
            let mut acc = 0.0;
            for (s, inp) in black_box(&states) {
                let n = m.step(s, inp, dt, arslrm::params::Scheme::Rk3);
                acc += n.q[0] + n.u[3];
            }
            acc
        })
    });

    g.bench_function("mass_matrix", |b| {
        b.iter(|| {
            let m = black_box(&model);
            let mut acc = 0.0;
            for (s, _) in black_box(&states) {
                let a = m.mass_matrix(&s.q);
                acc += a[(0, 2)] + a[(3, 1)];
            }
            acc
        })
    });
    g.finish();

    // One flight's steps in a chain (each step starts from the last): the
    // latency a closed-loop simulation sees, where the batch above measures
    // throughput. Hover inputs with the arm turning, 1000 steps.
    let mut g = c.benchmark_group("dynamics_chain");
    g.throughput(Throughput::Elements(1000));
    let hover = model.hover_inputs(0.3);
    let inp = Inputs {
        t7: hover.t7 + 0.2,
        ..hover
    };
    let start = State {
        q: [1.0, 9.0, 0.05, 0.3],
        u: [0.4, -0.2, 0.1, 0.8],
    };
    g.bench_function("rk4_step_x1000", |b| {
        b.iter(|| {
            let m = black_box(&model);
            let mut s = black_box(start);
            for _ in 0..1000 {
                s = m.rk4_step(&s, black_box(&inp), dt);
            }
            s
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(30)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    targets = bench_dynamics
}
criterion_main!(benches);
