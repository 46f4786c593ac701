//! Perturbed worlds: reproducible draws, the nominal draw is the nominal
//! world, perturbed hovers are equilibria, and the wind, drag, noise and τ
//! pieces follow their models.

use super::*;
use crate::params::{AeroConfig, ControllerConfig, SimConfig};
use crate::scene::{Limits, Obstacle, Scene};
use crate::trajectory::{PathReference, Segment};

fn world() -> World {
    world_with_deck(true)
}

/// A 20 m deck at z = 6-7 m over an open field (or the open field alone).
fn world_with_deck(deck: bool) -> World {
    let vehicle = VehicleParams::default();
    let model = Model::new(vehicle);
    let ctrl = Controller::new(&model, ControllerConfig::default());
    let slab = Obstacle {
        name: "deck".into(),
        polygon: vec![[-10.0, 6.0], [10.0, 6.0], [10.0, 7.0], [-10.0, 7.0]],
    };
    let scene = Scene::new(
        Limits {
            x: [-10.0, 10.0],
            z: [0.0, 8.0],
        },
        if deck { vec![slab] } else { vec![] },
        0.2,
    )
    .unwrap();
    World::from_parts(
        model,
        ctrl,
        scene,
        &AeroConfig::default(),
        SimConfig::default(),
        Start::from_config([0.0, 5.0, std::f64::consts::FRAC_PI_2]),
        &Default::default(),
        true,
    )
    .unwrap()
}

/// The default step \[s\].
const DT: f64 = 0.005;

fn hold(at: [f64; 3], n: u64) -> PathReference {
    PathReference {
        dt: DT,
        segments: vec![Segment {
            k0: 0,
            n,
            from: at,
            delta: [0.0; 3],
        }],
    }
}

fn moving() -> PathReference {
    PathReference {
        dt: DT,
        segments: vec![Segment {
            k0: 0,
            n: 800,
            from: [0.0, 5.0, std::f64::consts::FRAC_PI_2],
            delta: [2.0, 0.3, 1.0],
        }],
    }
}

#[test]
fn a_world_is_a_function_of_seed_and_index() {
    let u = UncertaintyConfig::default();
    let v = VehicleParams::default();
    assert_eq!(
        Perturbation::sample(&u, &v, 7, 3),
        Perturbation::sample(&u, &v, 7, 3)
    );
    assert_ne!(
        Perturbation::sample(&u, &v, 7, 3),
        Perturbation::sample(&u, &v, 7, 4)
    );
    assert_ne!(
        Perturbation::sample(&u, &v, 7, 3),
        Perturbation::sample(&u, &v, 8, 3)
    );
    // Factors stay inside their spreads.
    for i in 0..200 {
        let p = Perturbation::sample(&u, &v, 1, i);
        assert!((p.plant.m_a / v.m_a - 1.0).abs() <= u.mass_rel);
        assert!((p.plant.i_b / v.i_b - 1.0).abs() <= u.inertia_rel);
        assert!((p.k1_scale - 1.0).abs() <= u.tau_rel && (p.ground_scale - 1.0).abs() <= u.tau_rel);
        assert!(p.wind.steady[0].abs() <= u.wind_steady_max && p.wind.steady[1] == 0.0);
    }
}

#[test]
fn the_nominal_draw_flies_exactly_the_nominal_world() {
    let w = world();
    let pw = PerturbedWorld::new(&w, Perturbation::nominal(&w.model.params));
    let r = moving();
    let nominal = w.fly(&r, 1200, true, None).unwrap();
    let mut tr = Trace::default();
    let (out, _) = pw.fly(&w.start, &r, 1200, Some(&mut tr), None);
    assert_eq!(out, nominal.outcome);
    assert_eq!(tr, nominal.trace, "bit for bit");
}

#[test]
fn a_perturbed_plant_hovers_still_under_the_nominal_controller() {
    // Away from every surface (τ = 1), so that the hover is an equilibrium.
    let w = world_with_deck(false);
    let mut p = Perturbation::nominal(&w.model.params);
    p.plant.m_a *= 1.05;
    p.plant.m_b *= 0.95;
    p.plant.lambda_b = 0.56;
    p.plant.i_a *= 1.1;
    let pw = PerturbedWorld::new(&w, p);
    let start = Start::from_config([0.0, 3.0, 0.7]);
    let (out, s) = pw.fly(&start, &hold(start.config(), 1), 1000, None, None);
    assert!(out.is_completed());
    for (a, b) in s.x.q.iter().zip(start.q()) {
        assert!((a - b).abs() < 1e-9, "{:?}", s.x.q);
    }
    // Started from the nominal integrators instead, it would move.
    let mut s2 = SimState::hover(&w.controller, 0.0, 3.0, 0.7);
    pw.simulator()
        .run(&mut s2, &hold(start.config(), 1), 1000, None, None);
    assert!((s2.x.q[1] - 3.0).abs() > 1e-3, "{:?}", s2.x.q);
}

#[test]
fn gusts_are_one_minus_cosine_and_bounded() {
    let u = UncertaintyConfig::default();
    let w = Perturbation::sample(&u, &VehicleParams::default(), 2, 0).wind;
    let mut peak: f64 = 0.0;
    let mut prev = w.velocity(0.0);
    for i in 1..80_000 {
        let t = i as f64 * 1e-3;
        let v = w.velocity(t);
        let g = (v[0] - w.steady[0]).hypot(v[1] - w.steady[1]);
        assert!(g <= u.gust_max + 1e-12);
        // Continuous: the 1-cosine shape starts and ends at zero.
        assert!((v[0] - prev[0]).hypot(v[1] - prev[1]) < 0.01, "jump at {t}");
        peak = peak.max(g);
        prev = v;
    }
    assert!(peak > 0.0, "10 windows, some gust");
    let calm = Wind { gust_max: 0.0, ..w };
    assert_eq!(calm.velocity(3.0), w.steady);
}

/// Between gusts the velocity skips drawing the gust's direction; it is
/// still, bit for bit, the steady wind plus the drawn gust written out in
/// full (amplitude, direction, gradient time, start from the window's hash),
/// also when a steady component is a zero of either sign.
#[test]
fn random_gusts_are_their_drawn_one_minus_cosine_bit_for_bit() {
    let u = UncertaintyConfig::default();
    let drawn = Perturbation::sample(&u, &VehicleParams::default(), 2, 0).wind;
    let full = |w: &Wind, t: f64| -> [f64; 2] {
        let wi = (t / w.gust_interval_s).floor();
        let h = mix64(w.key ^ (wi as u64).wrapping_mul(0xA076_1D64_78BD_642F));
        let amp = w.gust_max * unit(mix64(h ^ 1));
        let (s, c) = crate::trig::sin_cos(std::f64::consts::TAU * unit(mix64(h ^ 2)));
        let [lo, hi] = w.gust_time_s;
        let tg = lo + (hi - lo) * unit(mix64(h ^ 3));
        let start = (w.gust_interval_s - 2.0 * tg) * unit(mix64(h ^ 4));
        let tau = t - wi * w.gust_interval_s - start;
        let g = if (0.0..=2.0 * tg).contains(&tau) {
            0.5 * amp * (1.0 - crate::trig::sin_cos(std::f64::consts::PI * tau / tg).1)
        } else {
            0.0
        };
        [w.steady[0] + g * c, w.steady[1] + g * s]
    };
    let bits = |v: [f64; 2]| v.map(f64::to_bits);
    let (mut calm, mut gusty) = (0, 0);
    for steady in [drawn.steady, [0.0, 0.0], [-0.0, 0.7], [0.4, -0.0]] {
        for key in 0..8u64 {
            let w = Wind {
                steady,
                key: drawn.key ^ key,
                ..drawn
            };
            for i in 0..4_000 {
                let t = i as f64 * 0.0173;
                assert_eq!(
                    bits(w.velocity(t)),
                    bits(full(&w, t)),
                    "{steady:?} {key} t {t}"
                );
                if w.velocity(t) == w.steady {
                    calm += 1;
                } else {
                    gusty += 1;
                }
            }
        }
    }
    assert!(
        calm > 10_000 && gusty > 10_000,
        "{calm} calm, {gusty} gusty"
    );
}

#[test]
fn drag_opposes_the_air_relative_velocity() {
    let u = UncertaintyConfig {
        gust_max: 0.0,
        ..Default::default()
    };
    let w = Perturbation::sample(&u, &VehicleParams::default(), 3, 0).wind;
    let at = |vx: f64, vz: f64| State {
        q: [0.0; 4],
        u: [vx, vz, 0.0, 0.0],
    };
    // Moving with the wind: no force.
    let f = w.force(1.0, &at(w.steady[0], 0.0));
    assert!(f[0].abs() < 1e-12 && f[1].abs() < 1e-12);
    // Relative speed v: F = (m d + ½ρ C_d A v) v.
    let f = w.force(1.0, &at(w.steady[0] - 2.0, 0.0));
    let want = (w.mass * u.rotor_drag + 0.5 * u.air_density * u.drag_area_m2 * 2.0) * 2.0;
    assert!((f[0] - want).abs() < 1e-12, "{f:?} vs {want}");
}

#[test]
fn feedback_noise_has_the_stated_spread() {
    let u = UncertaintyConfig::default();
    let n = Perturbation::sample(&u, &VehicleParams::default(), 4, 0).noise;
    let x = State::default();
    let count = 40_000;
    let (mut s1, mut s2) = (0.0, 0.0);
    for k in 0..count {
        let e = n.apply(k, &x).q[0];
        s1 += e;
        s2 += e * e;
    }
    let mean = s1 / count as f64;
    let sd = (s2 / count as f64 - mean * mean).sqrt();
    assert!(mean.abs() < 4.0 * u.noise_position_m / (count as f64).sqrt());
    assert!((sd / u.noise_position_m - 1.0).abs() < 0.03, "sd {sd}");
    assert_eq!(n.apply(17, &x), n.apply(17, &x), "a function of the step");
}

#[test]
fn a_smaller_k1_is_a_stronger_ceiling_effect() {
    let w = world();
    let mut p = Perturbation::nominal(&w.model.params);
    let under_deck = [0.0, 5.6];
    let t0 = PerturbedWorld::new(&w, p).tau.tau(under_deck);
    assert_eq!(t0, w.tau.tau(under_deck));
    p.k1_scale = 0.8;
    let t1 = PerturbedWorld::new(&w, p).tau.tau(under_deck);
    assert!(t1 > t0 && t0 > 1.0, "{t0} {t1}");
    // The ground-effect factor scales eq. (8)'s coefficient.
    let mut g = Perturbation::nominal(&w.model.params);
    g.ground_scale = 1.2;
    let m = g.aero_model(&w.tau.exact().model);
    let r = m.r;
    let d: f64 = 0.3;
    let want = 1.0 / (1.0 - 1.2 * (r / (4.0 * d)).powi(2));
    let got = crate::aero::tau_ground(d * m.ground_dist_scale, r);
    assert!((got - want).abs() < 1e-12);
}

#[test]
fn a_steady_wind_pushes_the_hover_downwind_then_integral_action_returns_it() {
    let w = world_with_deck(false);
    let mut p = Perturbation::nominal(&w.model.params);
    p.wind = Wind {
        steady: [1.5, 0.0],
        rotor_drag: 0.35,
        ..p.wind
    };
    let pw = PerturbedWorld::new(&w, p);
    let start = Start::from_config([0.0, 3.0, std::f64::consts::FRAC_PI_2]);
    let mut tr = Trace::default();
    let (out, _) = pw.fly(
        &start,
        &hold(start.config(), 1),
        30_000,
        Some(&mut tr),
        None,
    );
    assert!(out.is_completed());
    let x = tr.column("q1").unwrap();
    let peak = x.iter().cloned().fold(f64::MIN, f64::max);
    assert!(peak > 0.01, "pushed downwind: {peak}");
    assert!(
        x.last().unwrap().abs() < 0.2 * peak,
        "returned: {}",
        x.last().unwrap()
    );
}

#[test]
fn lockstep_and_sequential_ensemble_flights_agree() {
    let w = world();
    let worlds = ensemble_worlds(&w, 5, 4, 2);
    let ens = Ensemble::new(w.simulator(&w.tau).unwrap(), &worlds, &w.scene);
    assert_eq!(ens.len(), 5);
    let r = moving();
    for k_end in [300, 800, 1200] {
        let mut b = ens.root(&w);
        assert!(
            ens.fly_sequential(&mut b, &r, k_end),
            "the moving reference stays clear of the deck"
        );
        // All in the lanes, the planner's one alone first, more alone.
        for solo in [0, 1, 3] {
            let mut a = ens.root(&w);
            assert!(ens.fly_solo(&mut a, &r, k_end, solo));
            assert_eq!(a, b, "k_end {k_end}, solo {solo}");
        }
        // The planner's check, whichever member it flies alone first.
        for suspect in 0..4 {
            ens.set_suspect(suspect);
            let mut a = ens.root(&w);
            assert!(ens.check(&mut a, &r, k_end));
            assert_eq!(a, b, "k_end {k_end}, suspect {suspect}");
        }
    }
}

/// Several ensemble flights at once (`fly_many`): clear ones end in the
/// states of flying each alone, and one into the deck fails, next to them.
#[test]
fn many_ensemble_flights_in_lanes_are_each_flown_alone() {
    let w = world();
    let worlds = ensemble_worlds(&w, 5, 6, 2);
    let ens = Ensemble::new(w.simulator(&w.tau).unwrap(), &worlds, &w.scene);
    let up = |dz: f64, n: u64| PathReference {
        dt: DT,
        segments: vec![Segment {
            k0: 0,
            n,
            from: [0.0, 5.0, std::f64::consts::FRAC_PI_2],
            delta: [0.5, dz, -0.8],
        }],
    };
    // Climbing 1.2 m takes the arm (1 m, pointing up) into the deck at z = 6.
    let refs = [
        moving(),
        up(-0.5, 240),
        up(1.2, 300),
        up(0.1, 180),
        moving(),
    ];
    let k_ends = [600, 400, 500, 440, 800];
    let mut many: Vec<_> = refs.iter().map(|_| ens.root(&w)).collect();
    let verdicts = ens.fly_many(&mut many, &refs, &k_ends);
    let alone: Vec<_> = refs
        .iter()
        .zip(&k_ends)
        .map(|(r, &k_end)| {
            let mut s = ens.root(&w);
            (ens.fly_sequential(&mut s, r, k_end), s)
        })
        .collect();
    assert_eq!(verdicts, [true, true, false, true, true]);
    assert_eq!(verdicts, alone.iter().map(|a| a.0).collect::<Vec<_>>());
    // The clear ones end in the states of flying them alone.
    for e in [0, 1, 3, 4] {
        assert_eq!(many[e], alone[e].1, "ensemble {e}");
    }
}

#[test]
fn perturbed_members_keep_the_buffer_beyond_the_margin_and_the_nominal_the_margin() {
    let w = world();
    let worlds = ensemble_worlds(&w, 5, 4, 2);
    let r = moving();
    let k_end = 1200;
    // The clearance the moving reference keeps in every member.
    let mut least = f64::INFINITY;
    for pw in &worlds {
        let mut sim = pw.simulator();
        sim.min_clearance_resolution = Some(1e-4);
        let mut s = pw.hover_state(&w.start);
        assert!(sim.run(&mut s, &r, k_end, None, None).is_completed());
        least = least.min(s.min_clearance);
    }
    let margin = w.scene.safety_margin;
    assert!(least > margin + 0.01, "clear by {}", least - margin);
    let fly = |buffer: f64| {
        let mut tight = w.scene.clone();
        tight.safety_margin += buffer;
        let ens = Ensemble::new(w.simulator(&w.tau).unwrap(), &worlds, &tight);
        let mut s = ens.root(&w);
        let ok = ens.fly_sequential(&mut s, &r, k_end);
        for solo in [0, 1, 2] {
            let mut s = ens.root(&w);
            assert_eq!(ens.fly_solo(&mut s, &r, k_end, solo), ok, "solo {solo}");
        }
        for suspect in 0..4 {
            ens.set_suspect(suspect);
            let mut s = ens.root(&w);
            assert_eq!(ens.check(&mut s, &r, k_end), ok, "suspect {suspect}");
        }
        // A failed check moves the suspect to the member that failed in the
        // lanes; the verdicts stay.
        let mut s = ens.root(&w);
        assert_eq!(ens.check(&mut s, &r, k_end), ok, "after the moves");
        ok
    };
    assert!(fly(least - margin - 1e-3), "a buffer the members keep");
    assert!(!fly(least - margin + 1e-3), "a buffer one member breaks");
    // The nominal member is held to the margin alone: with every perturbed
    // member removed, no buffer rejects the flight.
    let mut tight = w.scene.clone();
    tight.safety_margin += 1.0;
    let ens = Ensemble::new(w.simulator(&w.tau).unwrap(), &[], &tight);
    let mut s = ens.root(&w);
    assert!(ens.fly_sequential(&mut s, &r, k_end));
}

#[test]
fn corner_worlds_gust_straight_up_at_full_strength_spread_over_the_interval() {
    let u = UncertaintyConfig::default();
    let v = VehicleParams::default();
    let of = 2;
    for j in 0..of {
        let p = Perturbation::corner(&u, &v, 9, j as u64, j, of);
        let sampled = Perturbation::sample(&u, &v, 9, j as u64);
        // Plant, τ and noise are the sampled world's; the steady wind is gone.
        assert_eq!(p.plant, sampled.plant);
        assert_eq!((p.k1_scale, p.noise), (sampled.k1_scale, sampled.noise));
        assert_eq!(p.wind.steady, [0.0, 0.0]);
        let phase = u.gust_interval_s * j as f64 / of as f64;
        let tg = u.gust_time_s[1];
        for n in 0..3 {
            let peak = phase + n as f64 * u.gust_interval_s + tg;
            let w = p.wind.velocity(peak);
            assert!(
                w[0].abs() < 1e-12 && (w[1] - u.gust_max).abs() < 1e-12,
                "{w:?}"
            );
            // Calm between gusts, and nothing before the first one.
            let calm = p.wind.velocity(peak + 1.5 * tg);
            assert!(calm[1].abs() < 1e-12, "{calm:?}");
        }
        if phase > 0.0 {
            assert_eq!(p.wind.velocity(0.5 * phase), [0.0, 0.0]);
        }
    }
}

#[test]
fn feedback_noise_is_its_box_muller_pairs_bit_for_bit() {
    // The four pairs' sines and cosines are computed side by side; each
    // draw must be the one-pair formula's, bit for bit.
    let u = UncertaintyConfig::default();
    let n = Perturbation::sample(&u, &VehicleParams::default(), 11, 3).noise;
    let x = State {
        q: [1.0, 9.0, 0.05, -2.0],
        u: [0.3, -0.1, 0.02, 0.5],
    };
    for k in (0..20_000).chain([u64::MAX / 3, u64::MAX]) {
        let h = super::mix64(n.key ^ k.wrapping_mul(0xD6E8_FEB8_6659_FD93));
        let mut want = x;
        for i in 0..4 {
            let (a, b) = super::gauss_pair(
                super::mix64(h ^ (2 * i as u64 + 1)),
                super::mix64(h ^ (2 * i as u64 + 2)),
            );
            want.q[i] += n.sigma_q[i] * a;
            want.u[i] += n.sigma_u[i] * b;
        }
        assert_eq!(n.apply(k, &x), want, "step {k}");
    }
}
