//! The cost `CF(p1, p2)` of a motion (Fig. 10) and the timing of tree edges.
//!
//! The paper's formula is in an earlier paper we do not have; this is our
//! energy model, computed on the reference (so every planner prices a path
//! the same way):
//!
//! * **UAV energy** `E_uav = ∫ max(F·v, 0) dt`, the positive mechanical power
//!   of the lift that moves the UAV: `F = m (a + g n3)`, `v`, `a` from the
//!   reference. Climbing costs `m g Δz`, accelerating costs `½ m v²`; descent
//!   and braking give nothing back (rotors do not regenerate).
//! * **Arm energy** `E_arm = ∫ max(T7 ω, 0) dt`, the positive joint work with
//!   `T7 = J77 θ̈ - l_b ξ1 g cos θ` (inertia and gravity about the joint).
//! * **Time** `T`, weighted `p_time` \[J/s\].
//!
//! `CF = p1 E_uav + p2 E_arm + p_time T`. With `p1 ≫ p2` the cheapest way to
//! a goal moves the arm and keeps the UAV still; with `p2 ≫ p1` the reverse.
//!
//! Edges are rest-to-rest minimum-jerk motions (peak speed `1.875 L / T`);
//! their duration is the least that keeps the UAV under `v_max` and the arm
//! under `w_max` (at least 0.5 s), rounded up to whole controller periods.

use crate::dynamics::Model;
use crate::params::PlannerConfig;
use crate::trajectory::{min_jerk, MIN_JERK_PEAK};

/// Priced pieces of one edge.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct EdgeCost {
    /// UAV motion energy \[J\].
    pub(crate) e_uav: f64,
    /// Arm motion energy \[J\].
    pub(crate) e_arm: f64,
    /// Duration \[s\].
    pub(crate) time: f64,
    /// `p1 e_uav + p2 e_arm + p_time time`.
    pub(crate) total: f64,
}

/// Edge timing and pricing.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CostModel {
    p1: f64,
    p2: f64,
    p_time: f64,
    v_max: f64,
    w_max: f64,
    m: f64,
    g: f64,
    j77: f64,
    k1: f64,
    dt: f64,
    ctrl_every: u64,
}

const QUAD: usize = 32;
const MIN_EDGE_S: f64 = 0.5;

impl CostModel {
    /// Cost model for a vehicle, planner weights and simulator timing.
    pub(crate) fn new(model: &Model, cfg: &PlannerConfig, dt: f64, ctrl_every: u64) -> Self {
        Self {
            p1: cfg.p1,
            p2: cfg.p2,
            p_time: cfg.p_time,
            v_max: cfg.v_max,
            w_max: cfg.w_max,
            m: model.total_mass(),
            g: model.params.g,
            j77: model.arm_inertia(),
            k1: model.arm_moment(),
            dt,
            ctrl_every,
        }
    }

    /// Duration of an edge with displacement `delta`, in steps.
    pub(crate) fn steps(&self, delta: &[f64; 3]) -> u64 {
        let t = (MIN_JERK_PEAK * delta[0].hypot(delta[1]) / self.v_max)
            .max(MIN_JERK_PEAK * delta[2].abs() / self.w_max)
            .max(MIN_EDGE_S);
        let period = self.ctrl_every as f64 * self.dt;
        let periods = (t / period - 1e-9).ceil().max(1.0) as u64;
        periods * self.ctrl_every
    }

    /// Prices an edge starting at arm angle `q7` with displacement `delta` over `n` steps.
    pub(crate) fn price(&self, q7: f64, delta: &[f64; 3], n: u64) -> EdgeCost {
        let tt = n as f64 * self.dt;
        let mut e_uav = 0.0;
        let mut e_arm = 0.0;
        for i in 0..QUAD {
            let s = (i as f64 + 0.5) / QUAD as f64;
            let (sig, ds, dds) = min_jerk(s);
            let (dsig, ddsig) = (ds / tt, dds / (tt * tt));
            let (vx, vz) = (delta[0] * dsig, delta[1] * dsig);
            let (ax, az) = (delta[0] * ddsig, delta[1] * ddsig);
            let p_uav = self.m * (ax * vx + (az + self.g) * vz);
            e_uav += p_uav.max(0.0);
            let th = q7 + delta[2] * sig;
            let w = delta[2] * dsig;
            let t7 = self.j77 * delta[2] * ddsig - self.k1 * self.g * th.cos();
            e_arm += (t7 * w).max(0.0);
        }
        let h = tt / QUAD as f64;
        e_uav *= h;
        e_arm *= h;
        EdgeCost {
            e_uav,
            e_arm,
            time: tt,
            total: self.p1 * e_uav + self.p2 * e_arm + self.p_time * tt,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::VehicleParams;

    fn cm() -> CostModel {
        let m = Model::new(VehicleParams::default());
        CostModel::new(&m, &PlannerConfig::default(), 1e-3, 5)
    }

    #[test]
    fn climbing_costs_m_g_dz_and_descending_is_free_of_work() {
        let c = cm();
        let d = [0.0, 1.0, 0.0];
        let n = c.steps(&d);
        let up = c.price(0.0, &d, n);
        // m g Δz plus the kinetic hump; the quadrature of the smooth part is exact to ~1e-3.
        assert!(
            up.e_uav > 5.35 * 9.81 * 0.999 && up.e_uav < 5.35 * 9.81 * 1.05,
            "{up:?}"
        );
        let down = c.price(0.0, &[0.0, -1.0, 0.0], n);
        assert_eq!(down.e_uav, 0.0);
        assert_eq!(up.e_arm, down.e_arm);
    }

    #[test]
    fn horizontal_motion_costs_the_kinetic_energy() {
        let c = cm();
        let d = [2.0, 0.0, 0.0];
        let n = c.steps(&d);
        let e = c.price(0.0, &d, n);
        let v_pk = 1.875 * 2.0 / (n as f64 * 1e-3);
        assert!(
            (e.e_uav - 0.5 * 5.35 * v_pk * v_pk).abs() < 0.02 * e.e_uav,
            "{e:?}"
        );
        assert!(v_pk <= 0.8 + 1e-9);
    }

    #[test]
    fn raising_the_arm_costs_its_potential_energy() {
        let c = cm();
        // From hanging down (θ = π/2) to horizontal (θ = 0): lift l_b ξ1 by l_b ξ1 g.
        let d = [0.0, 0.0, -std::f64::consts::FRAC_PI_2];
        let n = c.steps(&d);
        let e = c.price(std::f64::consts::FRAC_PI_2, &d, n);
        let pot = 0.2 * 9.81;
        assert!(e.e_arm >= pot * 0.999 && e.e_arm < pot * 1.1, "{e:?}");
        assert_eq!(e.e_uav, 0.0);
    }

    #[test]
    fn durations_are_whole_controller_periods_and_respect_speed_limits() {
        let c = cm();
        for d in [[0.1, 0.0, 0.0], [3.0, 1.0, 0.2], [0.0, 0.0, 3.0]] {
            let n = c.steps(&d);
            assert_eq!(n % 5, 0);
            let t = n as f64 * 1e-3;
            assert!(t >= 0.5);
            assert!(1.875 * d[0].hypot(d[1]) / t <= 0.8 + 1e-9);
            assert!(1.875 * d[2].abs() / t <= 0.8 + 1e-9);
        }
    }
}
