//! Property tests (proptest) on random states, parameters and files:
//! dynamics invariants, the τ models' shape, perturbed worlds, and
//! scenario round trips.

use arslrm::aero::{tau_ceiling, tau_ground};
use arslrm::dynamics::{Inputs, Model, State};
use arslrm::params::{UncertaintyConfig, VehicleParams};
use arslrm::uncertainty::Perturbation;
use arslrm::Scenario;
use proptest::prelude::*;

fn angle() -> impl Strategy<Value = f64> {
    -std::f64::consts::PI..std::f64::consts::PI
}

fn params() -> impl Strategy<Value = VehicleParams> {
    (
        2.0..8.0f64,
        0.05..0.2f64,
        0.1..1.0f64,
        0.1..0.9f64,
        0.0..0.5f64,
    )
        .prop_map(|(m_a, i_a, m_b, lambda_b, m_e)| VehicleParams {
            m_a,
            i_a,
            m_b,
            lambda_b,
            m_e,
            ..Default::default()
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    /// Eq. (4): the mass matrix is symmetric positive definite everywhere.
    #[test]
    fn mass_matrix_is_symmetric_positive_definite(p in params(), q5 in angle(), q7 in angle()) {
        let a = Model::new(p).mass_matrix(&[0.0, 0.0, q5, q7]);
        prop_assert!((a - a.transpose()).abs().max() < 1e-12);
        prop_assert!(a.cholesky().is_some(), "{a}");
    }

    /// No inputs, no gravity: kinetic energy is conserved (RK4 drift only).
    #[test]
    fn energy_is_conserved_without_inputs_or_gravity(
        p in params(), q5 in angle(), q7 in angle(),
        u in prop::array::uniform4(-2.0..2.0f64),
    ) {
        let m = Model::new(VehicleParams { g: 1e-12, ..p });
        let mut s = State { q: [0.0, 0.0, q5, q7], u };
        let e0 = m.kinetic_energy(&s.q, &s.u);
        prop_assume!(e0 > 1e-3);
        for _ in 0..2000 {
            s = m.rk4_step(&s, &Inputs::default(), 1e-3);
        }
        let drift = ((m.kinetic_energy(&s.q, &s.u) - e0) / e0).abs();
        prop_assert!(drift < 1e-7, "drift {drift}");
    }

    /// The equations do not depend on where the vehicle is: a horizontal or
    /// vertical shift leaves the accelerations unchanged, bit for bit.
    #[test]
    fn dynamics_are_invariant_under_a_shift(
        p in params(), q5 in angle(), q7 in angle(), dx in -100.0..100.0f64, dz in -100.0..100.0f64,
        u in prop::array::uniform4(-3.0..3.0f64), f3 in 0.0..90.0f64, t2 in -5.0..5.0f64, t7 in -5.0..5.0f64,
    ) {
        let m = Model::new(p);
        let inp = Inputs { f3, t2, t7, ..Default::default() };
        let a = m.accelerations(&[0.0, 0.0, q5, q7], &u, &inp);
        let b = m.accelerations(&[dx, dz, q5, q7], &u, &inp);
        prop_assert_eq!(a, b);
    }

    /// Eq. (8), (9): τ ≥ 1, and it falls as the surface gets farther.
    #[test]
    fn tau_is_at_least_one_and_falls_with_distance(
        r in 0.05..0.5f64, d in 0.0..3.0f64, more in 0.0..3.0f64,
        k1 in 1.0..20.0f64, k2 in 0.0..0.1f64,
    ) {
        for (near, far) in [
            (tau_ground(d, r), tau_ground(d + more, r)),
            (tau_ceiling(d, r, k1, k2), tau_ceiling(d + more, r, k1, k2)),
        ] {
            prop_assert!(near >= 1.0 && far >= 1.0);
            prop_assert!(far <= near, "{far} > {near}");
        }
    }

    /// A perturbed world stays inside its spreads, and is a function of (seed, index).
    #[test]
    fn perturbed_worlds_respect_their_spreads(seed in any::<u64>(), index in any::<u64>()) {
        let u = UncertaintyConfig::default();
        let v = VehicleParams::default();
        let p = Perturbation::sample(&u, &v, seed, index);
        prop_assert_eq!(p, Perturbation::sample(&u, &v, seed, index));
        for (a, b, rel) in [
            (p.plant.m_a, v.m_a, u.mass_rel), (p.plant.m_b, v.m_b, u.mass_rel),
            (p.plant.i_a, v.i_a, u.inertia_rel), (p.plant.i_b, v.i_b, u.inertia_rel),
            (p.k1_scale, 1.0, u.tau_rel), (p.k2_scale, 1.0, u.tau_rel), (p.ground_scale, 1.0, u.tau_rel),
        ] {
            prop_assert!((a / b - 1.0).abs() <= rel + 1e-12);
        }
        prop_assert!((0.0..=1.0).contains(&p.plant.lambda_b));
        prop_assert!(p.wind.steady[0].abs() <= u.wind_steady_max);
        for i in 0..200 {
            let w = p.wind.velocity(i as f64 * 0.37);
            let g = (w[0] - p.wind.steady[0]).hypot(w[1] - p.wind.steady[1]);
            prop_assert!(g <= u.gust_max + 1e-12);
        }
    }

    /// load → to_toml → load is the identity.
    #[test]
    fn scenario_round_trips_through_toml(
        x0 in -4.0..-2.5f64, z0 in 1.5..3.0f64, q7 in 0.5..2.5f64,
        gx in -1.0..3.0f64, gz in 3.0..4.4f64, tol in 0.02..0.3f64,
        seed in 0u64..1000, k1 in 3.0..10.0f64, mass_rel in 0.0..0.5f64,
    ) {
        let text = format!(r#"
name = "prop"
safety_margin = 0.2
[limits]
x = [-5.0, 5.0]
z = [0.0, 6.0]
[[obstacles]]
name = "deck"
rect = {{ x = [-5.0, 5.0], z = [5.0, 6.0] }}
[start]
q1 = {x0}
q3 = {z0}
q7 = {q7}
[goal]
point = [{gx}, {gz}]
tolerance = {tol}
[aero]
k1 = {k1}
[planner]
seed = {seed}
[uncertainty]
mass_rel = {mass_rel}
"#);
        // The ranges keep every file valid: start clear of the deck and the
        // limits, the goal under the deck, reachable and not yet reached.
        let a = Scenario::from_toml_str(&text, "prop.toml").unwrap();
        let b = Scenario::from_toml_str(&a.to_toml_string(), "again.toml").unwrap();
        prop_assert_eq!(a.to_toml_string(), b.to_toml_string());
        prop_assert_eq!(a.start, b.start);
        prop_assert_eq!(a.goal, b.goal);
        prop_assert_eq!(a.aero, b.aero);
        prop_assert_eq!(a.planner, b.planner);
        prop_assert_eq!(a.uncertainty, b.uncertainty);
        prop_assert_eq!(&a.scene.obstacles, &b.scene.obstacles);
    }
}
