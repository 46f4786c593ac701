//! A recorded flight checked against the physics, independently of the
//! simulator's code: accelerations from finite differences of the recorded
//! speeds against eq. (3)-(5) solved here by plain Gaussian elimination with
//! the recorded forces; the recorded plant forces against the aerodynamic
//! block (eq. 10, 12) with the recorded τ; the recorded clearance against the
//! footprint.

use arslrm::geometry::Footprint;
use arslrm::{Hooks, PlanRequest, PlannerKind, Scenario};

fn solve4(mut a: [[f64; 4]; 4], mut b: [f64; 4]) -> [f64; 4] {
    for c in 0..4 {
        let p = (c..4)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..4 {
            let f = a[r][c] / a[c][c];
            let pivot = a[c];
            for (x, p) in a[r].iter_mut().zip(pivot).skip(c) {
                *x -= f * p;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; 4];
    for r in (0..4).rev() {
        let s: f64 = (r + 1..4).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x
}

/// Eq. (3)-(5) with Table 1, written out from the paper.
fn paper_accelerations(q: [f64; 4], u: [f64; 4], f3: f64, t2: f64, t7: f64) -> [f64; 4] {
    let (ma, mb, me, lam, ia, ib, lb, g) = (5.0, 0.3, 0.05, 0.5, 0.093, 0.025, 1.0, 9.81);
    let m = ma + mb + me;
    let x1 = me + lam * mb;
    let x2 = me + lam * lam * mb;
    let (s5, c5) = q[2].sin_cos();
    let (s57, c57) = (q[2] + q[3]).sin_cos();
    let w2 = (u[2] + u[3]).powi(2);
    let a = [
        [m, 0.0, -lb * x1 * s57, -lb * x1 * s57],
        [0.0, m, -lb * x1 * c57, -lb * x1 * c57],
        [
            -lb * x1 * s57,
            -lb * x1 * c57,
            ia + ib + lb * lb * x2,
            ib + lb * lb * x2,
        ],
        [
            -lb * x1 * s57,
            -lb * x1 * c57,
            ib + lb * lb * x2,
            ib + lb * lb * x2,
        ],
    ];
    let b = [
        f3 * s5 + lb * x1 * c57 * w2,
        f3 * c5 - m * g - lb * x1 * s57 * w2,
        t2 + lb * x1 * c57 * g,
        t7 + lb * x1 * c57 * g,
    ];
    solve4(a, b)
}

#[test]
fn executed_bridge_flight_obeys_the_equations_of_motion() {
    let mut scn = Scenario::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/bridge.toml"
    ))
    .unwrap();
    scn.planner.iterations = 600;
    let run = PlanRequest::new(scn.clone(), PlannerKind::MpArm)
        .run(&Hooks::default())
        .unwrap();
    let (world, exec) = (&run.world, run.execution.as_ref().unwrap());
    let tr = &exec.flight.trace;
    assert!(tr.len() > 1000);
    let dt = scn.sim.dt;
    let d1 = scn.vehicle.d1;
    let mut worst: f64 = 0.0;
    for i in 1..tr.len() - 2 {
        let q = [tr.q[0][i], tr.q[1][i], tr.q[2][i], tr.q[3][i]];
        let u = [tr.u[0][i], tr.u[1][i], tr.u[2][i], tr.u[3][i]];
        // Forces are constant over [t_i, t_i+1): the forward difference of u is
        // the mean acceleration over the step, Simpson's rule on the
        // accelerations at its ends and its middle (the middle state from the
        // ends' cubic Hermite interpolant) to O(dt⁴).
        let q1 = [
            tr.q[0][i + 1],
            tr.q[1][i + 1],
            tr.q[2][i + 1],
            tr.q[3][i + 1],
        ];
        let u1 = [
            tr.u[0][i + 1],
            tr.u[1][i + 1],
            tr.u[2][i + 1],
            tr.u[3][i + 1],
        ];
        let qm: [f64; 4] =
            std::array::from_fn(|k| 0.5 * (q[k] + q1[k]) + dt / 8.0 * (u[k] - u1[k]));
        let um: [f64; 4] =
            std::array::from_fn(|k| 1.5 * (q1[k] - q[k]) / dt - 0.25 * (u[k] + u1[k]));
        let (f3, t2, t7) = (tr.f3[i], tr.t2[i], tr.t7[i]);
        let acc = paper_accelerations(q, u, f3, t2, t7);
        let accm = paper_accelerations(qm, um, f3, t2, t7);
        let acc1 = paper_accelerations(q1, u1, f3, t2, t7);
        for k in 0..4 {
            let fd = (u1[k] - u[k]) / dt;
            let mean = (acc[k] + 4.0 * accm[k] + acc1[k]) / 6.0;
            worst = worst.max((fd - mean).abs() / (1.0 + mean.abs()));
        }
        // Aerodynamic block: F_j = τ_j F_j,cmd (eq. 12), recombined by eq. (10).
        let fl = 0.5 * tr.f3_cmd[i] + 0.5 * tr.t2_cmd[i] / d1;
        let fr = 0.5 * tr.f3_cmd[i] - 0.5 * tr.t2_cmd[i] / d1;
        let f3 = tr.tau_left[i] * fl + tr.tau_right[i] * fr;
        let t2 = d1 * (tr.tau_left[i] * fl - tr.tau_right[i] * fr);
        assert!((f3 - tr.f3[i]).abs() < 1e-9 && (t2 - tr.t2[i]).abs() < 1e-9);
        assert!(tr.tau_left[i] >= 1.0 && tr.tau_right[i] >= 1.0);
        // Clearance recomputed from the footprint.
        if i % 97 == 0 {
            let c = world
                .scene()
                .clearance(&Footprint::new(&world.model().params, &q))
                .distance;
            assert!((c - tr.clearance[i]).abs() < 1e-12);
        }
    }
    assert!(
        worst < 1e-5,
        "finite-difference accelerations disagree by {worst}"
    );
}
