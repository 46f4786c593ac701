//! Closed-loop behaviour: hover, disturbance rejection, full arm turns,
//! continuation and the held aerodynamic block.

use super::*;
use crate::aero::TauField;
use crate::aero::{NoAero, UniformTau};
use crate::params::{ControllerConfig, VehicleParams};
use crate::scene::Limits;
use crate::trajectory::{PathReference, Segment};

/// The default step \[s\].
const DT: f64 = 0.005;

/// Steps of the default step in `t` seconds.
fn k(t: f64) -> u64 {
    (t / DT).round() as u64
}

#[test]
fn the_default_step_is_the_controller_period() {
    assert_eq!(SimConfig::default().dt, DT);
    assert_eq!(1.0 / ControllerConfig::default().rate_hz, DT);
}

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
        dt: DT,
        segments: vec![Segment {
            k0: 0,
            n: 1,
            from: [0.0, 0.0, 0.9],
            delta: [0.0; 3],
        }],
    };
    assert!(sim.run(&mut st, &r, k(5.0), None, None).is_completed());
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
        dt: DT,
        segments: vec![Segment {
            k0: 0,
            n: 1,
            from: [0.0, 0.0, std::f64::consts::FRAC_PI_2],
            delta: [0.0; 3],
        }],
    };
    let mut tr = Trace::default();
    assert!(sim
        .run(&mut st, &r, k(30.0), Some(&mut tr), None)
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
        dt: DT,
        segments: vec![Segment {
            k0: 0,
            n: k(3.0),
            from: [0.0, 0.0, start],
            delta: [0.0, 0.0, delta],
        }],
    };
    let mut tr = Trace::default();
    assert!(sim
        .run(&mut st, &r, k(6.0), Some(&mut tr), None)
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
        dt: DT,
        segments: vec![Segment {
            k0: 0,
            n: k(8.0),
            from: [0.0, 0.0, 0.0],
            delta: [0.0, 0.0, -std::f64::consts::TAU],
        }],
    };
    let mut tr = Trace::default();
    assert!(sim
        .run(&mut st, &r, k(12.0), Some(&mut tr), None)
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
        dt: DT,
        segments: vec![
            Segment {
                k0: 0,
                n: k(1.5),
                from: [0.0, 0.0, 0.0],
                delta: [1.0, 0.5, 1.0],
            },
            Segment {
                k0: k(1.5),
                n: k(2.0),
                from: [1.0, 0.5, 1.0],
                delta: [-2.0, 0.0, -2.0],
            },
        ],
    };
    let mut a = sim.hover_start(0.0, 0.0, 0.0);
    sim.run(&mut a, &r, k(4.0), None, None);
    let mut b = sim.hover_start(0.0, 0.0, 0.0);
    sim.run(&mut b, &r, k(1.5), None, None);
    sim.run(&mut b, &r, k(4.0), None, None);
    assert_eq!(a, b);
}

#[test]
fn holding_tau_with_the_command_matches_evaluating_it_every_step() {
    // A pass under a ceiling, through its edge: the held aerodynamic block
    // and the per-step one give the same flight to well under a millimetre
    // (at 1 ms steps, five per controller period: at the default step the
    // two are the same thing).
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
            dt: 1e-3,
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

/// A feed of prepared flights that records how each ended.
struct Recorder<'s, T: TauField> {
    flights: Vec<LaneFlight<&'s Simulator<'s, T>, PathReference>>,
    ends: Vec<Option<(Outcome, SimState)>>,
    stop_at_first_failure: bool,
}

impl<'s, T: TauField> LaneFeed<&'s Simulator<'s, T>, PathReference> for Recorder<'s, T> {
    fn next(&mut self) -> Option<LaneFlight<&'s Simulator<'s, T>, PathReference>> {
        let i = self.ends.len();
        let f = self.flights.get(i)?.clone();
        self.ends.push(None);
        Some(f)
    }
    fn done(&mut self, tag: usize, outcome: Outcome, state: &SimState) -> bool {
        assert!(self.ends[tag].is_none(), "flight {tag} ended twice");
        self.ends[tag] = Some((outcome, *state));
        !self.stop_at_first_failure || outcome.is_completed()
    }
}

/// Flights of every kind over and into a slab, in three plants (and a fourth
/// simulator with a low speed limit): clear ones,
/// collisions, a speed runaway, starts between controller samples, and one
/// already at its end.
fn mixed_flights<'s>(
    sims: &'s [Simulator<'s, UniformTau>],
) -> Vec<LaneFlight<&'s Simulator<'s, UniformTau>, PathReference>> {
    let mut out = Vec::new();
    for i in 0..23u64 {
        // The last simulator allows only slow flight: flight 11 runs away in it.
        let sim = &sims[if i == 11 { 3 } else { i as usize % 3 }];
        let from = [-2.0 + 0.2 * i as f64, 1.0, 0.3 * i as f64];
        let k0 = [0, 3, 7, 1000][i as usize % 4];
        // Every third flight climbs into the slab at z = 2.4; one is far too fast.
        let climb = if i % 3 == 0 { 1.6 } else { 0.3 };
        let n = if i == 11 { 40 } else { 900 + 173 * (i % 5) };
        let delta = if i == 11 {
            [8.0, -1.0, 0.0]
        } else {
            [0.8 - 0.1 * i as f64, climb, 2.0 - 0.4 * i as f64]
        };
        let mut st = sim.hover_start(from[0], from[1], from[2]);
        st.k = k0;
        let reference = PathReference {
            dt: sim.cfg.dt,
            segments: vec![Segment { k0, n, from, delta }],
        };
        let k_end = if i == 5 { k0 } else { k0 + n + 200 * (i % 3) };
        out.push(LaneFlight {
            sim,
            state: st,
            reference,
            k_end,
            tag: out.len(),
        });
    }
    out
}

#[test]
fn flights_in_lanes_end_bit_for_bit_as_alone() {
    let models: Vec<Model> = [1.0, 1.04, 0.95]
        .iter()
        .map(|f| {
            let mut p = VehicleParams::default();
            p.m_a *= f;
            p.i_a *= 2.0 - f;
            Model::new(p)
        })
        .collect();
    let c = Controller::new(&models[0], ControllerConfig::default());
    let (_, _, scene) = slab_world();
    let tau = UniformTau(1.03);
    // At the default step, and at 1 ms (flights that start between
    // controller samples).
    for dt in [DT, 1e-3] {
        lanes_match_alone(&models, &c, &scene, &tau, dt);
    }
}

fn lanes_match_alone(models: &[Model], c: &Controller, scene: &Scene, tau: &UniformTau, dt: f64) {
    let cfg = SimConfig {
        dt,
        ..SimConfig::default()
    };
    let mut sims: Vec<_> = models
        .iter()
        .map(|m| Simulator::new(m, c, scene, tau, cfg).unwrap())
        .collect();
    let slow = SimConfig {
        max_speed: 1.0,
        ..cfg
    };
    sims.push(Simulator::new(&models[1], c, scene, tau, slow).unwrap());
    let flights = mixed_flights(&sims);
    let alone: Vec<(Outcome, SimState)> = flights
        .iter()
        .map(|f| {
            let mut s = f.state;
            (f.sim.run(&mut s, &f.reference, f.k_end, None, None), s)
        })
        .collect();
    let kinds: Vec<_> = alone.iter().map(|(o, _)| o.kind()).collect();
    for k in [
        OutcomeKind::Completed,
        OutcomeKind::Collision,
        OutcomeKind::Divergence,
    ] {
        assert!(kinds.contains(&k), "the fixture has a {k:?}: {kinds:?}");
    }
    fn lanes<'s, const W: usize>(
        flights: &[LaneFlight<&'s Simulator<'s, UniformTau>, PathReference>],
        stop: bool,
    ) -> Vec<Option<(Outcome, SimState)>> {
        let mut feed = Recorder {
            flights: flights.to_vec(),
            ends: Vec::new(),
            stop_at_first_failure: stop,
        };
        fly_lanes::<W, _, _, _>(&mut feed);
        feed.ends
    }
    for (w, ends) in [
        (1, lanes::<1>(&flights, false)),
        (4, lanes::<4>(&flights, false)),
        (8, lanes::<8>(&flights, false)),
    ] {
        assert_eq!(ends.len(), flights.len(), "W = {w}: every flight flown");
        for (i, (got, want)) in ends.iter().zip(&alone).enumerate() {
            assert_eq!(got.as_ref(), Some(want), "W = {w}, flight {i}");
        }
    }
    // Stopping at the first failure: what ended before it is still exact,
    // and nothing starts after it.
    let ends = lanes::<4>(&flights, true);
    let first_bad = ends
        .iter()
        .position(|e| e.is_some_and(|(o, _)| !o.is_completed()))
        .expect("a failure");
    assert!(ends.len() < flights.len(), "the feed stopped early");
    for (got, want) in ends.iter().zip(&alone) {
        if let Some(got) = got {
            if got.0.is_completed() {
                assert_eq!(got, want);
            }
        }
    }
    assert_eq!(ends[first_bad].unwrap(), alone[first_bad]);
}

/// A world with a slab whose underside is at z = 2.4 (margin 0.2).
fn slab_world() -> (Model, Controller, Scene) {
    let (m, c, _) = world();
    let slab = crate::scene::Obstacle {
        name: "slab".into(),
        polygon: vec![[-10.0, 2.4], [10.0, 2.4], [10.0, 3.0], [-10.0, 3.0]],
    };
    let scene = Scene::new(
        Limits {
            x: [-20.0, 20.0],
            z: [-20.0, 20.0],
        },
        vec![slab],
        0.2,
    )
    .unwrap();
    (m, c, scene)
}

#[test]
fn a_contact_inside_a_step_is_found_where_a_fine_flight_finds_it() {
    let (m, c, scene) = slab_world();
    let climb = |dt: f64| {
        let per = (DT / dt).round() as u64;
        let r = PathReference {
            dt,
            segments: vec![Segment {
                k0: 0,
                n: k(2.0) * per,
                from: [0.0, 1.0, 0.0],
                delta: [0.3, 1.2, 0.4],
            }],
        };
        let cfg = SimConfig {
            dt,
            ..SimConfig::default()
        };
        let sim = Simulator::new(&m, &c, &scene, &NoAero, cfg).unwrap();
        let mut s = sim.hover_start(0.0, 1.0, 0.0);
        let out = sim.run(&mut s, &r, k(3.0) * per, None, None);
        // A recorded flight ends exactly as an unrecorded one, its last row
        // at the violation.
        let mut t = sim.hover_start(0.0, 1.0, 0.0);
        let mut tr = Trace::default();
        assert_eq!(sim.run(&mut t, &r, k(3.0) * per, Some(&mut tr), None), out);
        let Outcome::Collision(v) = out else {
            panic!("the climb reaches the slab: {out:?}")
        };
        assert_eq!(*tr.t.last().unwrap(), v.t);
        assert_eq!(tr.q[1].last(), Some(&v.q[1]));
        v
    };
    let coarse = climb(DT);
    let fine = climb(DT / 50.0);
    let margin = scene.safety_margin;
    for v in [coarse, fine] {
        assert!(
            v.clearance >= margin && v.clearance < margin + GRAZE,
            "{v:?}"
        );
    }
    // Inside a step, not at its end (where a check of the steps alone
    // would put it), and where the 0.1 ms flight puts it.
    let steps = coarse.t / DT;
    assert!(
        steps.fract() > 1e-6 && steps.fract() < 1.0 - 1e-6,
        "{steps}"
    );
    assert!(
        (coarse.t - fine.t).abs() < 2e-5,
        "{} vs {}",
        coarse.t,
        fine.t
    );
}

#[test]
fn a_graze_between_two_clear_steps_is_caught() {
    // Two step states 2 mm clear of the margin, rising at 2 m/s and falling
    // at 2 m/s: between them the flight rises 2.5 mm, into the margin.
    let (m, c, scene) = slab_world();
    let sim = Simulator::new(&m, &c, &scene, &NoAero, SimConfig::default()).unwrap();
    let clearance = |z: f64| {
        scene
            .check(&Footprint::new(&m.params, &[0.0, z, 0.0, 0.0]))
            .clearance
            .distance
    };
    let z0 = 1.5 + (clearance(1.5) - scene.safety_margin - 0.002);
    assert!((clearance(z0) - scene.safety_margin - 0.002).abs() < 1e-9);
    let x0 = State {
        q: [0.0, z0, 0.0, 0.0],
        u: [0.0, 2.0, 0.0, 0.0],
    };
    let x1 = State {
        q: [0.0, z0, 0.0, 0.0],
        u: [0.0, -2.0, 0.0, 0.0],
    };
    // The step from t = 0 (after_plant counts it).
    let mut s = sim.hover_start(0.0, z0, 0.0);
    s.x = x1;
    let mut cur = Cursor { to_tick: 1, x0 };
    // With the budget of the first state's check, nothing is missed.
    s.budget = clearance(z0) - scene.safety_margin;
    let v1 = sim.speed_bound(&x1);
    let Some(Outcome::Collision(v)) = sim.after_plant(&mut s, &mut cur, v1, None) else {
        panic!("the graze is a violation");
    };
    assert!(v.t > 0.0 && v.t < 0.5 * DT, "{v:?}");
    assert!(v.q[1] > z0 + 0.002 - 1e-6, "{v:?}");
    // The same step, 4 mm clear at both ends, rises only 2.5 mm: clear.
    let mut s = sim.hover_start(0.0, z0 - 0.002, 0.0);
    let lower = |x: State| State {
        q: [0.0, z0 - 0.002, 0.0, 0.0],
        ..x
    };
    s.x = lower(x1);
    let mut cur = Cursor {
        to_tick: 1,
        x0: lower(x0),
    };
    s.budget = clearance(z0 - 0.002) - scene.safety_margin;
    assert_eq!(sim.after_plant(&mut s, &mut cur, v1, None), None);
    assert!(s.budget >= 0.0 && s.budget < 0.004);
}

#[test]
fn run_side_by_side_ends_each_flight_as_run_does() {
    // Eleven flights of one reference (more than the eight lanes), from
    // hovers at z = 0.8 to 2.3: the highest start within the margin of the
    // slab at z = 2.4 and end at once, the others follow the reference.
    let (model, c, scene) = slab_world();
    let tau = UniformTau(1.03);
    let sim = Simulator::new(&model, &c, &scene, &tau, SimConfig::default()).unwrap();
    let reference = PathReference {
        dt: sim.cfg.dt,
        segments: vec![Segment {
            k0: 0,
            n: 600,
            from: [0.0, 1.0, 1.0],
            delta: [0.5, 0.0, -1.0],
        }],
    };
    let starts: Vec<SimState> = (0..11)
        .map(|i| sim.hover_start(-1.0 + 0.2 * i as f64, 0.8 + 0.15 * i as f64, 1.0))
        .collect();
    let mut side = starts.clone();
    let outcomes = sim.run_side_by_side(&mut side, &reference, 800);
    let mut collided = 0;
    for (i, s0) in starts.iter().enumerate() {
        let mut alone = *s0;
        let o = sim.run(&mut alone, &reference, 800, None, None);
        assert_eq!(outcomes[i], o, "flight {i}");
        assert_eq!(side[i], alone, "flight {i}");
        collided += usize::from(!o.is_completed());
    }
    // Both kinds of ending are covered.
    assert!(collided > 0 && collided < starts.len(), "{collided}");
}
