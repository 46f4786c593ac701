//! Closed-loop behaviour: hover, disturbance rejection, full arm turns,
//! continuation and the held aerodynamic block.

use super::*;
use crate::aero::{NoAero, UniformTau};
use crate::params::{ControllerConfig, VehicleParams};
use crate::scene::Limits;
use crate::trajectory::{PathReference, Segment};

fn world() -> (Model, Controller, Scene) {
    let m = Model::new(VehicleParams::default());
    let c = Controller::new(&m, ControllerConfig::default());
    let s = Scene::new(
        Limits {
            x: [-50.0, 50.0],
            z: [-50.0, 50.0],
        },
        vec![],
        0.2,
    )
    .unwrap();
    (m, c, s)
}

#[test]
fn closed_loop_hover_stays_put() {
    let (m, c, s) = world();
    let sim = Simulator::new(&m, &c, &s, &NoAero, SimConfig::default()).unwrap();
    let mut st = sim.hover_start(0.0, 0.0, 0.9);
    let r = PathReference {
        dt: 1e-3,
        segments: vec![Segment {
            k0: 0,
            n: 1,
            from: [0.0, 0.0, 0.9],
            delta: [0.0; 3],
        }],
    };
    assert!(sim.run(&mut st, &r, 5000, None, None).is_completed());
    for v in st.x.q.iter().zip([0.0, 0.0, 0.0, 0.9]) {
        assert!((v.0 - v.1).abs() < 1e-9, "{:?}", st.x.q);
    }
}

#[test]
fn integral_action_rejects_ten_percent_extra_thrust() {
    let (m, c, s) = world();
    let tau = UniformTau(1.1);
    let sim = Simulator::new(&m, &c, &s, &tau, SimConfig::default()).unwrap();
    let mut st = sim.hover_start(0.0, 0.0, std::f64::consts::FRAC_PI_2);
    let r = PathReference {
        dt: 1e-3,
        segments: vec![Segment {
            k0: 0,
            n: 1,
            from: [0.0, 0.0, std::f64::consts::FRAC_PI_2],
            delta: [0.0; 3],
        }],
    };
    let mut tr = Trace::default();
    assert!(sim
        .run(&mut st, &r, 30_000, Some(&mut tr), None)
        .is_completed());
    let peak = tr.q[1].iter().fold(0.0f64, |a, v| a.max(*v));
    // Linear prediction: z'' = 1.1 a_cmd + 0.1 g with the PID on z, i.e.
    // the error obeys s³ + 1.1 (kd s² + kp s + ki) driven by the step 0.1 g.
    let g = c.gz;
    let (mut z, mut v, mut iz, mut lin_peak) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let h = 1e-4;
    for _ in 0..300_000 {
        let a = 1.1 * (-g.kd * v - g.kp * z - g.ki * iz) + 0.1 * 9.81;
        iz += h * z;
        z += h * v;
        v += h * a;
        lin_peak = lin_peak.max(z);
    }
    assert!(
        (peak - lin_peak).abs() < 0.15 * lin_peak,
        "peak {peak} vs linear {lin_peak}"
    );
    assert!(st.x.q[1].abs() < 2e-3, "final z error {}", st.x.q[1]);
    // The controller commanded the reduced thrust the plant needed.
    let f3 = *tr.f3_cmd.last().unwrap();
    assert!((f3 * 1.1 - m.total_mass() * 9.81).abs() < 0.05);
}

#[test]
fn arm_swings_through_180_without_a_jump() {
    let (m, c, s) = world();
    let sim = Simulator::new(&m, &c, &s, &NoAero, SimConfig::default()).unwrap();
    let start = 2.8;
    let mut st = sim.hover_start(0.0, 0.0, start);
    // From 2.8 rad across ±π to -2.8 (= 3.48): a 0.68 rad move the short way.
    let delta = crate::angles::wrap_angle(-2.8 - start);
    let r = PathReference {
        dt: 1e-3,
        segments: vec![Segment {
            k0: 0,
            n: 3000,
            from: [0.0, 0.0, start],
            delta: [0.0, 0.0, delta],
        }],
    };
    let mut tr = Trace::default();
    assert!(sim
        .run(&mut st, &r, 6000, Some(&mut tr), None)
        .is_completed());
    let max_step = tr.q[3]
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max);
    assert!(max_step < 0.01, "arm angle jumped by {max_step}");
    assert!(crate::angles::wrap_angle(st.x.q[3] + 2.8).abs() < 0.01);
    let max_t7 = tr.t7.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(max_t7 < 3.0, "no violent torque: {max_t7}");
    // And a full turn the long way round (through the top and bottom).
    let mut st = sim.hover_start(0.0, 0.0, 0.0);
    let r = PathReference {
        dt: 1e-3,
        segments: vec![Segment {
            k0: 0,
            n: 8000,
            from: [0.0, 0.0, 0.0],
            delta: [0.0, 0.0, -std::f64::consts::TAU],
        }],
    };
    let mut tr = Trace::default();
    assert!(sim
        .run(&mut st, &r, 12_000, Some(&mut tr), None)
        .is_completed());
    let last = *tr.q[3].last().unwrap();
    assert!((last + std::f64::consts::TAU).abs() < 0.01, "{last}");
    let z_dev = tr.q[1].iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(z_dev < 0.1, "UAV altitude held during the swing: {z_dev}");
}

#[test]
fn continuation_is_bit_identical() {
    let (m, c, s) = world();
    let sim = Simulator::new(&m, &c, &s, &NoAero, SimConfig::default()).unwrap();
    let r = PathReference {
        dt: 1e-3,
        segments: vec![
            Segment {
                k0: 0,
                n: 1500,
                from: [0.0, 0.0, 0.0],
                delta: [1.0, 0.5, 1.0],
            },
            Segment {
                k0: 1500,
                n: 2000,
                from: [1.0, 0.5, 1.0],
                delta: [-2.0, 0.0, -2.0],
            },
        ],
    };
    let mut a = sim.hover_start(0.0, 0.0, 0.0);
    sim.run(&mut a, &r, 4000, None, None);
    let mut b = sim.hover_start(0.0, 0.0, 0.0);
    sim.run(&mut b, &r, 1500, None, None);
    sim.run(&mut b, &r, 4000, None, None);
    assert_eq!(a, b);
}

#[test]
fn holding_tau_with_the_command_matches_evaluating_it_every_step() {
    // A pass under a ceiling, through its edge: the held aerodynamic block
    // and the per-step one give the same flight to well under a millimetre.
    let m = Model::new(VehicleParams::default());
    let c = Controller::new(&m, ControllerConfig::default());
    let scene = Scene::new(
        Limits {
            x: [-10.0, 10.0],
            z: [0.0, 10.0],
        },
        vec![crate::scene::Obstacle {
            name: "deck".into(),
            polygon: vec![[-10.0, 6.0], [0.0, 6.0], [0.0, 7.0], [-10.0, 7.0]],
        }],
        0.1,
    )
    .unwrap();
    let tau = crate::aero::SceneTau::new(&scene, &crate::params::AeroConfig::default(), 0.19);
    let r = PathReference {
        dt: 1e-3,
        segments: vec![Segment {
            k0: 0,
            n: 6000,
            from: [3.0, 5.3, 0.0],
            delta: [-5.0, 0.0, 0.0],
        }],
    };
    let mut ends = Vec::new();
    for every in [false, true] {
        let cfg = SimConfig {
            aero_every_step: every,
            ..SimConfig::default()
        };
        let sim = Simulator::new(&m, &c, &scene, &tau, cfg).unwrap();
        let mut st = sim.hover_start(3.0, 5.3, 0.0);
        assert!(sim.run(&mut st, &r, 8000, None, None).is_completed());
        ends.push(st.x.q);
    }
    for i in 0..4 {
        assert!((ends[0][i] - ends[1][i]).abs() < 2e-4, "{ends:?}");
    }
    // The deck really acted: the UAV was pulled up on entering.
    assert!(ends[0][1] > 5.3 + 1e-3, "{ends:?}");
}

#[test]
fn bad_period_is_an_error() {
    let (m, _, s) = world();
    let c = Controller::new(
        &m,
        ControllerConfig {
            rate_hz: 300.0,
            ..ControllerConfig::default()
        },
    );
    let cfg = SimConfig {
        dt: 0.002,
        ..SimConfig::default()
    };
    assert!(matches!(
        Simulator::new(&m, &c, &s, &NoAero, cfg),
        Err(SimError::Config(FieldError { .. }))
    ));
}
