//! The controller's ceiling band (issue 8, item 5): below which rotor-to-soffit
//! gap can the height loop no longer hold the vehicle under a flat ceiling?
//!
//! Linearised height loop. The controller commands `F = m (g + a_z)` with
//! `a_z = kd ė + kp e + ki ∫e` (pole assignment, `crate::control`), and the
//! plant receives `τ(gap) F` (eq. 12). At a hover under the ceiling the
//! integrator has settled at `F0 = m g / τ0`. For a rise `δ` (the gap shrinks
//! by `δ`), with `τ_z = -dτ/dgap > 0`:
//!
//! `m δ̈ = τ0 m (-kd δ̇ - kp δ - ki ∫δ) + F0 τ_z δ`, so the characteristic
//! polynomial is `s³ + τ0 kd s² + (τ0 kp - g τ_z / τ0) s + τ0 ki`.
//!
//! Routh-Hurwitz (`a2 a1 > a0`, all positive): stable iff
//! `τ0 kp - g τ_z / τ0 > ki / kd`, i.e. the aerodynamic negative stiffness
//! `k_aero = F0 τ_z = T_hover · |dτ/dgap|` must stay below
//! `m (τ0 kp - ki / kd)`. Without integral action the bound would be the
//! static one `k_aero < m τ0 kp`; the integrator makes the loop lose
//! stability earlier, through growing oscillations (a Hopf crossing,
//! `s = ±j sqrt(τ0 ki / (τ0 kd))`), before the static divergence.
//!
//! The test computes the critical gap from eq. (9) (centimetre reading of
//! `k2`, Table 1's `R`) and the default z poles, then hovers the simulated
//! vehicle (exact τ, no τ-map interpolation) 1.5 cm above and below it: above
//! it holds (the initial 2 mm nudge decays), below it is pulled into the ceiling.

use arslrm::aero::SceneTau;
use arslrm::params::{AeroConfig, ControllerConfig, VehicleParams};
use arslrm::scenario::Scenario;
use arslrm::sim::{Outcome, SimState};
use arslrm::trajectory::{Reference, ReferenceSource};
use arslrm::world::World;

const CEILING_Z: f64 = 8.0;

/// `(kp, ki, kd)` of a loop with closed-loop poles `-p`.
fn gains(p: [f64; 3]) -> (f64, f64, f64) {
    (
        p[0] * p[1] + p[0] * p[2] + p[1] * p[2],
        p[0] * p[1] * p[2],
        p[0] + p[1] + p[2],
    )
}

/// Eq. (9) with lengths in the unit of `k2`: τ and dτ/dgap (per metre) at `gap` metres.
fn tau_ce(gap: f64) -> (f64, f64) {
    let a = AeroConfig::default();
    let u = a.k2_unit.metres();
    let (r, z, k2) = (VehicleParams::default().r / u, gap / u, a.k2);
    let x = (r / (z + k2)).powi(2) / a.k1;
    let tau = 1.0 / (1.0 - x);
    // dτ/dz = τ² dx/dz, dx/dz = -2 x / (z + k2), per unit; / u per metre.
    let dtau = tau * tau * (-2.0 * x / (z + k2)) / u;
    (tau, dtau)
}

/// Stability margin of the linearised loop at `gap` (> 0: holds).
fn margin(gap: f64) -> f64 {
    let (kp, ki, kd) = gains(ControllerConfig::default().poles_z);
    let g = VehicleParams::default().g;
    let (tau0, dtau) = tau_ce(gap);
    tau0 * kp - g * (-dtau) / tau0 - ki / kd
}

/// The critical rotor-to-soffit gap, by bisection.
fn critical_gap() -> f64 {
    let (mut lo, mut hi) = (0.05, 1.0);
    assert!(margin(lo) < 0.0 && margin(hi) > 0.0);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if margin(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

struct Hold([f64; 3]);
impl ReferenceSource for Hold {
    fn at(&self, _k: u64) -> Reference {
        Reference {
            q: self.0,
            ..Default::default()
        }
    }
}

/// Hovers with the rotors `gap` below a flat ceiling for 120 s after a 2 mm
/// upward nudge; true if the vehicle holds.
fn holds(gap: f64) -> bool {
    let p = VehicleParams::default();
    let q7 = std::f64::consts::FRAC_PI_2; // arm hanging: no torque on the UAV
    let z0 = CEILING_Z - p.d3 - gap;
    let toml = format!(
        r#"
name = "flat ceiling"
safety_margin = 0.05
[limits]
x = [-4.0, 4.0]
z = [2.0, {CEILING_Z}]
[[obstacles]]
name = "ceiling"
rect = {{ x = [-20.0, 20.0], z = [{CEILING_Z}, 9.0] }}
[start]
q1 = 0.0
q3 = {z0}
q7 = {q7}
[goal]
point = [0.0, 5.0]
tolerance = 0.1
"#
    );
    let scn = Scenario::from_toml_str(&toml, "ceiling").unwrap();
    let world = World::new(&scn).unwrap();
    let exact = SceneTau::new(world.scene(), &scn.aero, p.r);
    let sim = world.simulator(&exact).unwrap();
    let mut s = SimState::hover(world.controller(), 0.0, z0, q7);
    // In-effect equilibrium: the integrator already compensates τ0 (F = m g / τ0).
    let (tau0, _) = tau_ce(gap);
    s.ctrl.iz = p.g * (1.0 / tau0 - 1.0) / world.controller().gz.ki;
    s.x.q[1] += 0.002;
    let k_end = (120.0 / scn.sim.dt) as u64;
    match sim.run(&mut s, &Hold([0.0, z0, q7]), k_end, None, None) {
        Outcome::Completed => (s.x.q[1] - z0).abs() < 0.002,
        Outcome::Collision(v) => {
            assert_eq!(v.obstacle, Some(0), "{v:?}"); // obstacle 0 is the ceiling
            false
        }
        o => panic!("{o:?}"),
    }
}

#[test]
fn the_height_loop_holds_above_the_critical_gap_and_is_pulled_in_below() {
    let gap = critical_gap();
    let m = VehicleParams::default().total_mass();
    let (kp, ki, kd) = gains(ControllerConfig::default().poles_z);
    let (tau0, dtau) = tau_ce(gap);
    let k_aero = m * VehicleParams::default().g / tau0 * (-dtau);
    println!(
        "critical rotor-to-soffit gap {gap:.4} m: tau {tau0:.4}, k_aero {k_aero:.2} N/m, \
         m kp = {:.2} N/m, m (tau0 kp - ki/kd) = {:.2} N/m",
        m * kp,
        m * (tau0 * kp - ki / kd)
    );
    // Default z poles {0.8, 1.0, 1.2} rad/s: kp = 2.96, ki = 0.96, kd = 3.
    assert!((gap - 0.300).abs() < 0.002, "{gap}");
    assert!(holds(gap + 0.015), "should hold at {:.3} m", gap + 0.015);
    assert!(
        !holds(gap - 0.015),
        "should be pulled in at {:.3} m",
        gap - 0.015
    );
}
