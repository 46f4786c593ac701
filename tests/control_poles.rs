//! The controller's linearised closed loops have the poles that were placed
//! (section 2.3, pole assignment). The continuous-time closed loop — plant
//! eq. (3)-(5), control law, integrators — is linearised numerically about a
//! still hover and its eigenvalues are compared with the design.

use arslrm::angles::wrap_angle;
use arslrm::control::{Controller, ControllerState};
use arslrm::dynamics::{Inputs, Model, State};
use arslrm::params::{ControllerConfig, VehicleParams};
use arslrm::trajectory::Reference;
use nalgebra::DMatrix;

fn closed_loop(m: &Model, c: &Controller, r: &Reference, x: &[f64; 12]) -> [f64; 12] {
    let s = State {
        q: [x[0], x[1], x[2], x[3]],
        u: [x[4], x[5], x[6], x[7]],
    };
    let st = ControllerState {
        ix: x[8],
        iz: x[9],
        i5: x[10],
        i7: x[11],
    };
    let cmd = c.peek(&st, &s, r);
    let a = m.accelerations(
        &s.q,
        &s.u,
        &Inputs {
            f3: cmd.f3,
            t2: cmd.t2,
            t7: cmd.t7,
            ..Default::default()
        },
    );
    [
        s.u[0],
        s.u[1],
        s.u[2],
        s.u[3],
        a[0],
        a[1],
        a[2],
        a[3],
        r.q[0] - s.q[0],
        r.q[1] - s.q[1],
        cmd.pitch_ref - s.q[2],
        wrap_angle(r.q[2] - s.q[3]),
    ]
}

fn eigenvalues(params: VehicleParams, cfg: ControllerConfig, q7: f64) -> Vec<(f64, f64)> {
    let m = Model::new(params);
    let c = Controller::new(&m, cfg);
    let q = [0.0, 5.0, 0.0, q7];
    let h0 = c.hover_state(&q);
    let r = Reference {
        q: [0.0, 5.0, q7],
        ..Default::default()
    };
    let x0 = [
        q[0], q[1], q[2], q[3], 0.0, 0.0, 0.0, 0.0, h0.ix, h0.iz, h0.i5, h0.i7,
    ];
    let f0 = closed_loop(&m, &c, &r, &x0);
    assert!(
        f0.iter().all(|v| v.abs() < 1e-12),
        "hover is an equilibrium of the closed loop: {f0:?}"
    );
    let h = 1e-6;
    let mut jac = DMatrix::<f64>::zeros(12, 12);
    for j in 0..12 {
        let mut xp = x0;
        let mut xm = x0;
        xp[j] += h;
        xm[j] -= h;
        let fp = closed_loop(&m, &c, &r, &xp);
        let fm = closed_loop(&m, &c, &r, &xm);
        for i in 0..12 {
            jac[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let mut ev: Vec<(f64, f64)> = jac
        .complex_eigenvalues()
        .iter()
        .map(|z| (z.re, z.im))
        .collect();
    ev.sort_by(|a, b| a.0.total_cmp(&b.0));
    ev
}

fn has_pole(ev: &[(f64, f64)], p: f64, tol: f64) -> bool {
    ev.iter()
        .any(|&(re, im)| (re + p).abs() < tol && im.abs() < tol)
}

/// Eigenvalues of a small linear system given by a Jacobian closure.
fn eig_of(n: usize, f: impl Fn(&[f64]) -> Vec<f64>) -> Vec<(f64, f64)> {
    let x0 = vec![0.0; n];
    let h = 1e-6;
    let mut jac = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        let mut xp = x0.clone();
        let mut xm = x0.clone();
        xp[j] += h;
        xm[j] -= h;
        let (fp, fm) = (f(&xp), f(&xm));
        for i in 0..n {
            jac[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    jac.complex_eigenvalues()
        .iter()
        .map(|z| (z.re, z.im))
        .collect()
}

#[test]
fn each_loop_on_the_model_it_inverts_has_the_placed_poles() {
    let cfg = ControllerConfig::default();
    let m = Model::new(VehicleParams::default());
    let c = Controller::new(&m, cfg);
    let (ia, j77, k1, g) = (m.params.i_a, m.arm_inertia(), m.arm_moment(), m.params.g);
    let hover = |dx: f64, dz: f64, q5: f64, q7: f64, u: [f64; 4], st: ControllerState| {
        let s = State {
            q: [dx, 5.0 + dz, q5, 0.4 + q7],
            u,
        };
        let r = Reference {
            q: [0.0, 5.0, 0.4],
            ..Default::default()
        };
        c.peek(&st, &s, &r)
    };
    // Pitch loop on I22a q̈5 = T2: state (q5, u5, ∫e5).
    let ev = eig_of(3, |x| {
        let cmd = hover(
            0.0,
            0.0,
            x[0],
            0.0,
            [0.0, 0.0, x[1], 0.0],
            ControllerState {
                i5: x[2],
                ..c.hover_state(&[0.0, 5.0, 0.0, 0.4])
            },
        );
        vec![
            x[1],
            (cmd.t2 - (-k1 * g * 0.4f64.cos())) / ia,
            cmd.pitch_ref - x[0],
        ]
    });
    for p in cfg.poles_pitch {
        assert!(
            has_pole(&ev, p, 1e-4),
            "pitch pole -{p} missing from {ev:?}"
        );
    }
    // Arm loop on J77 θ̈ = T7 + l_b ξ1 g cos θ (UAV held): state (q7, u7, ∫e7).
    let ev = eig_of(3, |x| {
        let cmd = hover(
            0.0,
            0.0,
            0.0,
            x[0],
            [0.0, 0.0, 0.0, x[1]],
            ControllerState {
                i7: x[2],
                ..c.hover_state(&[0.0, 5.0, 0.0, 0.4])
            },
        );
        vec![x[1], (cmd.t7 + k1 * g * (0.4 + x[0]).cos()) / j77, -x[0]]
    });
    for p in cfg.poles_arm {
        assert!(has_pole(&ev, p, 1e-4), "arm pole -{p} missing from {ev:?}");
    }
    // Horizontal loop on m ẍ = F3 sin q5 with the pitch at its reference (cascade design).
    let mt = m.total_mass();
    let ev = eig_of(3, |x| {
        let mut st = c.hover_state(&[0.0, 5.0, 0.0, 0.4]);
        st.ix = x[2];
        let cmd = hover(x[0], 0.0, 0.0, 0.0, [x[1], 0.0, 0.0, 0.0], st);
        vec![x[1], cmd.f3 * cmd.pitch_ref.sin() / mt, -x[0]]
    });
    for p in cfg.poles_x {
        assert!(has_pole(&ev, p, 1e-4), "x pole -{p} missing from {ev:?}");
    }
}

#[test]
fn full_vehicle_keeps_the_altitude_poles_and_is_stable() {
    let cfg = ControllerConfig::default();
    // Arm hanging down: the arm does not couple into altitude at first order,
    // so the z poles of the whole coupled system are exactly the placed ones.
    let ev = eigenvalues(VehicleParams::default(), cfg, std::f64::consts::FRAC_PI_2);
    for p in cfg.poles_z {
        assert!(has_pole(&ev, p, 1e-5), "z pole -{p} missing from {ev:?}");
    }
    // The arm reaction on pitch (left out of the inversion, section 2.3) moves
    // the pitch and arm poles, but the coupled loop stays stable at every arm angle.
    for q7 in [0.0, 0.8, std::f64::consts::FRAC_PI_2, 2.5, -1.2, 3.1] {
        let ev = eigenvalues(VehicleParams::default(), cfg, q7);
        assert!(ev.iter().all(|e| e.0 < -0.3), "q7 = {q7}: {ev:?}");
    }
}
