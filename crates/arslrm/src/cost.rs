//! The cost `CF(p1, p2)` of a motion (Fig. 10) and the timing of tree edges.
//!
//! The paper's formula is in an earlier paper we do not have; this is our
//! energy model, computed on the reference (so every planner prices a path
//! the same way). `CF = p1 E_uav + p2 E_arm + p_time T`, with two models
//! selected by `objective.energy_model`:
//!
//! ## `"rotor_power"` (default): electrical energy, momentum theory
//!
//! * **UAV.** The lift the reference needs is `F = m |a + g n3|` (`a` from the
//!   reference; the arm's coupling is left out, as in the controller's
//!   inversion). It is shared by `N = vehicle.drivetrain.rotor_disks` disks of radius
//!   `vehicle.r` (default 4: Table 1's vehicle is a quadrotor, each side of
//!   the planar model standing for a pair of rotors), total disk area
//!   `A = N π r²`. With the hover induced velocity `v_h = sqrt(F / (2 ρ A))`
//!   and the axial (climb) speed through the disks `V_c = v · (a + g n3) /
//!   |a + g n3|` (the velocity along the thrust axis), actuator-disk momentum
//!   theory gives the ideal power (Leishman, *Principles of Helicopter
//!   Aerodynamics*, 2nd ed., 2006, §2.7-2.14; Johnson, *Helicopter Theory*,
//!   1980, ch. 2):
//!   `P_ideal = F (V_c/2 + sqrt((V_c/2)² + v_h²))` for `V_c ≥ 0` (in hover
//!   `F^{3/2} / sqrt(2 ρ A)`; for small climb rates `≈ F v_h + F V_c / 2`).
//!   In descent (`V_c < 0`) momentum theory is invalid (vortex-ring state
//!   for `|V_c| < ~2 v_h`, and the planner's speeds, ≤ 0.8 m/s, are far below
//!   this vehicle's `v_h ≈ 5.4 m/s`); measured rotors in slow descent draw
//!   about hover power, so the model holds the floor `P_ideal = F v_h`, the
//!   hover-induced power at the current thrust (continuous at `V_c = 0`).
//!   Forward flight's induced-power relief (translational lift) is ignored:
//!   at ≤ 0.8 m/s it is a few percent (`μ`-dependence of `v_i` is negligible
//!   for `V / v_h < 0.15`), and ignoring it is conservative.
//!   The electrical power is `P_uav = P_ideal / (FoM η_motor)`, with the
//!   hover figure of merit `FoM` (default 0.65) and the motor + ESC
//!   efficiency `η_motor` (default 0.85); dividing the climb term by `FoM`
//!   too is a simplification (profile power does not grow with climb), which
//!   slightly overprices climbing. For this vehicle (5.35 kg, r = 0.19 m,
//!   4 disks) hover is `P_ideal ≈ 361 W`, shaft ≈ 555 W, electrical ≈ 653 W.
//! * **Arm.** `T7 = J77 θ̈ - l_b ξ1 g cos θ` (inertia and gravity about the
//!   joint); the motor draws `P_arm = |T7 ω| / η_arm + c_cu T7²`: the
//!   mechanical power through a drive of efficiency `η_arm` (default 0.8;
//!   braking is dissipated, not regenerated, hence `|·|`) plus the copper
//!   loss `R i² = (R / k_t²) T7²` that holding a torque costs
//!   (`c_cu = vehicle.drivetrain.arm_copper_loss`, default 0.9 W/(N m)², from a 12 V
//!   geared servo of the 8 N m class; Table 1 gives no motor). Holding the
//!   arm horizontal (`T7 ≈ 1.96 N m`) costs ≈ 3.5 W.
//! * **Time** is priced by the hover power itself, so `p_time` defaults to 0.
//! * **Arm travel.** The arm's energy is small beside the rotors' (a few tens
//!   of joules against ~20 kJ for a bridge inspection), so on energy alone
//!   the arm's motion costs nothing and the planner turns it as far as a
//!   random tree happens to (4.7 rad where 2.8 reach the goal). What turning
//!   costs a real long-reach manipulator is not its motor's joules but what
//!   the turn takes: each swing of the 1 m, 0.35 kg arm couples into the
//!   platform (the paper's Fig. 11, the reason for Dynamics Awareness), it
//!   wears the joint's gears and cables in proportion to its travel, and
//!   operators of long-reach aerial manipulators therefore turn the arm as
//!   little as the task needs, as a phase of its own, at the joint's cruise
//!   rate, while the platform holds (the "transportation" and "inspection"
//!   phases of Caballero et al., IROS 2018, the paper's \[11\]; Suarez et al.,
//!   IEEE RA-L 3(2), 2018, for the same practice on compliant long-reach
//!   arms). So each radian of joint travel is priced as the time it takes
//!   at `w_max` at the cost model's price of time: `c_θ = objective.arm_travel_weight ·
//!   (P_hover + p_time) / w_max` per radian (`P_hover`: the model's power in
//!   hover, 653 W here, 0 in the mechanical-work model), i.e. 816 J/rad by
//!   default: a radian of the arm weighs as much as the 1.25 s the vehicle
//!   hovers while it turns, and at `p1 = p2` the arm's travel and the UAV's
//!   flight are traded at the same rate (a metre of the end effector against
//!   a metre of the UAV, each at its cruise speed). It is counted with the
//!   arm's energy under `p2`: `E_arm' = E_arm + c_θ ∫|ω| dt`.
//!
//! ## `"mechanical_work"`: the earlier model
//!
//! * `E_uav = ∫ max(F·v, 0) dt`, the positive mechanical power of the lift
//!   (climbing costs `m g Δz`, accelerating `½ m v²`; hovering and descent
//!   are free), `E_arm = ∫ max(T7 ω, 0) dt`; time only through `p_time`
//!   (the earlier default was 5 J/s).
//!
//! With `p1 ≫ p2` the cheapest way to a goal moves the arm and keeps the UAV
//! still; with `p2 ≫ p1` the reverse (Fig. 10).
//!
//! Edges are rest-to-rest minimum-jerk motions (peak speed `1.875 L / T`);
//! their duration is the least that keeps the UAV under `v_max` and the arm
//! under `w_max` (at least 0.5 s), rounded up to whole controller periods.

use crate::dynamics::Model;
use crate::math;
use crate::params::{EnergyModel, PlannerConfig};
use crate::trajectory::spline::Quintic;
use crate::trajectory::{min_jerk, MIN_JERK_PEAK};
use crate::trig::sin_cos_lanes;

/// The price of an edge ([`Objective`](crate::plan::Objective)): the pieces a
/// plan reports, and the total the search minimises.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EdgeCost {
    /// UAV energy \[J\] (the built-in [`CostModel`]: of the selected
    /// `objective.energy_model`), reported as [`PlanResult::e_uav`](crate::plan::PlanResult::e_uav).
    pub e_uav: f64,
    /// Arm energy \[J\], reported as [`PlanResult::e_arm`](crate::plan::PlanResult::e_arm).
    pub e_arm: f64,
    /// Arm joint travel `∫|ω| dt` \[rad\], reported as [`PlanResult::arm_travel`](crate::plan::PlanResult::arm_travel).
    pub travel: f64,
    /// Duration \[s\].
    pub time: f64,
    /// The cost the search minimises: what the plan's cost sums (the
    /// built-in [`CostModel`]: `p1 e_uav + p2 (e_arm + c_θ travel) + p_time time`).
    pub total: f64,
}

impl EdgeCost {
    /// The sum of two prices.
    pub fn plus(&self, o: &EdgeCost) -> EdgeCost {
        EdgeCost {
            e_uav: self.e_uav + o.e_uav,
            e_arm: self.e_arm + o.e_arm,
            travel: self.travel + o.travel,
            time: self.time + o.time,
            total: self.total + o.total,
        }
    }
}

/// Edge timing and pricing: the paper's cost `CF` (Fig. 10), the built-in
/// [`Objective`](crate::plan::Objective), with the weights, the energy model and
/// the speed limits of a [`PlannerConfig`].
#[derive(Clone, Copy, Debug)]
pub struct CostModel {
    p1: f64,
    p2: f64,
    p_time: f64,
    /// Price of a radian of arm travel `c_θ` \[J/rad\].
    travel_cost: f64,
    v_max: f64,
    w_max: f64,
    m: f64,
    g: f64,
    j77: f64,
    k1: f64,
    dt: f64,
    ctrl_every: u64,
    /// Rotor-power model (`None`: the mechanical-work model).
    rotor: Option<RotorPower>,
    /// The min-jerk profile at the quadrature nodes.
    quad: Quadrature,
}

/// `(σ, σ', σ'')` of [`min_jerk`] at the midpoint nodes `s = (i + ½) / QUAD`,
/// computed once: every edge is priced at the same nodes.
#[derive(Clone, Copy, Debug)]
struct Quadrature {
    sig: [f64; QUAD],
    ds: [f64; QUAD],
    dds: [f64; QUAD],
    /// `Σ σ''(s_i) / QUAD` (the midpoint rule's mean of `σ''`, near 0).
    dds_mean: f64,
}

impl Quadrature {
    fn new() -> Self {
        let mut q = Self {
            sig: [0.0; QUAD],
            ds: [0.0; QUAD],
            dds: [0.0; QUAD],
            dds_mean: 0.0,
        };
        for i in 0..QUAD {
            (q.sig[i], q.ds[i], q.dds[i]) = min_jerk((i as f64 + 0.5) / QUAD as f64);
        }
        q.dds_mean = q.dds.iter().sum::<f64>() / QUAD as f64;
        q
    }
}

/// Constants of the `"rotor_power"` model.
#[derive(Clone, Copy, Debug)]
struct RotorPower {
    /// `2 ρ A` with `A` the total disk area \[kg/m\].
    two_rho_a: f64,
    /// `1 / (FoM η_motor)`.
    inv_eff: f64,
    /// `1 / η_arm`.
    inv_eta_arm: f64,
    /// Copper loss `R / k_t²` \[W/(N m)²\].
    copper: f64,
}

const QUAD: usize = 32;
const MIN_EDGE_S: f64 = 0.5;

impl CostModel {
    /// Cost model for a vehicle, planner weights and simulator timing.
    pub(crate) fn new(model: &Model, cfg: &PlannerConfig, dt: f64, ctrl_every: u64) -> Self {
        let obj = &cfg.objective;
        let drive = &model.params.drivetrain;
        let mut c = Self {
            p1: obj.p1,
            p2: obj.p2,
            p_time: obj.p_time,
            travel_cost: 0.0,
            v_max: cfg.v_max,
            w_max: cfg.w_max,
            m: model.total_mass(),
            g: model.params.g,
            j77: model.arm_inertia(),
            k1: model.arm_moment(),
            dt,
            ctrl_every,
            quad: Quadrature::new(),
            rotor: match obj.energy_model {
                EnergyModel::MechanicalWork => None,
                EnergyModel::RotorPower => Some(RotorPower {
                    two_rho_a: 2.0
                        * drive.rho
                        * drive.rotor_disks as f64
                        * std::f64::consts::PI
                        * model.params.r
                        * model.params.r,
                    inv_eff: 1.0 / (drive.figure_of_merit * drive.motor_efficiency),
                    inv_eta_arm: 1.0 / drive.arm_efficiency,
                    copper: drive.arm_copper_loss,
                }),
            },
        };
        c.travel_cost = obj.arm_travel_weight * (c.hover_power() + obj.p_time) / cfg.w_max;
        c
    }

    /// The power the model charges for hovering \[W\]: the rotors' electrical
    /// power at `m g` (0 in the mechanical-work model).
    pub(crate) fn hover_power(&self) -> f64 {
        self.uav_power(self.m * self.g, 0.0)
    }

    /// The cost `p1 e_uav + p2 (e_arm + c_θ travel) + p_time time`.
    fn total(&self, e_uav: f64, e_arm: f64, travel: f64, time: f64) -> f64 {
        self.p1 * e_uav + self.p2 * (e_arm + self.travel_cost * travel) + self.p_time * time
    }

    /// Electrical power \[W\] of the rotors giving lift `f` (N, ≥ 0) with axial
    /// speed `vc` through the disks (> 0 climbing), by momentum theory with the
    /// hover-induced floor in descent (see the module docs).
    #[inline(always)]
    fn rotor_power(rp: &RotorPower, f: f64, vc: f64) -> f64 {
        let vh2 = f / rp.two_rho_a;
        // Climbing: `h + sqrt(h² + v_h²)`; otherwise `h = 0` gives the floor
        // `sqrt(v_h²)` exactly (a select, not a branch).
        let h = if vc > 0.0 { 0.5 * vc } else { 0.0 };
        f * (h + (h * h + vh2).sqrt()) * rp.inv_eff
    }

    /// Power \[W\] the UAV draws (or, in the mechanical-work model, the
    /// positive power of its lift) for lift `f` \[N\] with speed `vc` \[m/s\]
    /// along the thrust axis.
    pub(crate) fn uav_power(&self, f: f64, vc: f64) -> f64 {
        match &self.rotor {
            None => (f * vc).max(0.0),
            Some(rp) => Self::rotor_power(rp, f.max(0.0), vc),
        }
    }

    /// Power \[W\] the arm motor draws (or the positive joint power) for joint
    /// torque `t7` \[N m\] at joint rate `w` \[rad/s\].
    pub(crate) fn arm_power(&self, t7: f64, w: f64) -> f64 {
        match &self.rotor {
            None => (t7 * w).max(0.0),
            Some(rp) => (t7 * w).abs() * rp.inv_eta_arm + rp.copper * t7 * t7,
        }
    }

    /// Integration steps per controller period (edges last whole periods).
    pub(crate) fn ctrl_every(&self) -> u64 {
        self.ctrl_every
    }

    /// Integration step \[s\].
    pub(crate) fn dt(&self) -> f64 {
        self.dt
    }

    /// Duration of an edge with displacement `delta`, in steps.
    pub(crate) fn steps(&self, delta: &[f64; 3]) -> u64 {
        let t = (MIN_JERK_PEAK * math::hypot(delta[0], delta[1]) / self.v_max)
            .max(MIN_JERK_PEAK * delta[2].abs() / self.w_max)
            .max(MIN_EDGE_S);
        let period = self.ctrl_every as f64 * self.dt;
        let periods = (t / period - 1e-9).ceil().max(1.0) as u64;
        periods * self.ctrl_every
    }

    /// A lower bound on `price(_, delta, n).total`, in a few operations: the
    /// rewire step skips edges this already rules out.
    ///
    /// Rotor power: every node draws at least the hover-induced power of its
    /// lift, `c f^{3/2}` (`c = 1 / (sqrt(2 ρ A) FoM η)`), so by Jensen's
    /// inequality (`f^{3/2}` is convex) and the triangle inequality the
    /// midpoint sum is at least `T c (m |ā + g n3|)^{3/2}`, with `ā` the
    /// nodes' mean acceleration; the arm's energy is at least 0, its travel
    /// is `|Δq7|` (the edge turns one way). The mechanical-work model's
    /// energies are at least 0. A relative `1e-6` is taken off for rounding
    /// (the sums round at ~1e-14).
    pub(crate) fn lower_bound(&self, delta: &[f64; 3], n: u64) -> f64 {
        let tt = n as f64 * self.dt;
        let uav = match &self.rotor {
            None => 0.0,
            Some(rp) => {
                let a = self.quad.dds_mean / (tt * tt);
                let (nx, nz) = (delta[0] * a, delta[1] * a + self.g);
                let f = self.m * (nx * nx + nz * nz).sqrt();
                tt * f * (f / rp.two_rho_a).sqrt() * rp.inv_eff
            }
        };
        self.total(uav, 0.0, delta[2].abs(), tt) * (1.0 - 1e-6)
    }

    /// Prices an edge starting at arm angle `q7` with displacement `delta`
    /// over `n` steps: the midpoint rule on [`QUAD`] nodes, written as
    /// branch-free loops over the nodes (the planner prices every candidate
    /// and rewire edge, so this is MP-ARM's inner loop).
    #[allow(clippy::needless_range_loop)] // node `i` indexes several arrays
    pub(crate) fn price(&self, q7: f64, delta: &[f64; 3], n: u64) -> EdgeCost {
        let tt = n as f64 * self.dt;
        let inv_t = 1.0 / tt;
        let inv_t2 = inv_t * inv_t;
        let qd = &self.quad;
        // The arm's angle, rate and torque at the nodes.
        let mut th = [0.0; QUAD];
        for i in 0..QUAD {
            th[i] = q7 + delta[2] * qd.sig[i];
        }
        let (_, cos_th) = sin_cos_lanes(&th);
        // The powers at the nodes (independent: the loops vectorise), then
        // their sums in node order.
        let mut p_uav = [0.0; QUAD];
        let mut p_arm = [0.0; QUAD];
        let (mut t7, mut w) = ([0.0; QUAD], [0.0; QUAD]);
        let (mut vx, mut vz, mut ax, mut az) = ([0.0; QUAD], [0.0; QUAD], [0.0; QUAD], [0.0; QUAD]);
        for i in 0..QUAD {
            let (dsig, ddsig) = (qd.ds[i] * inv_t, qd.dds[i] * inv_t2);
            (vx[i], vz[i]) = (delta[0] * dsig, delta[1] * dsig);
            (ax[i], az[i]) = (delta[0] * ddsig, delta[1] * ddsig);
            w[i] = delta[2] * dsig;
            t7[i] = self.j77 * delta[2] * ddsig - self.k1 * self.g * cos_th[i];
        }
        match &self.rotor {
            None => {
                for i in 0..QUAD {
                    p_uav[i] = self.lift_work([vx[i], vz[i]], [ax[i], az[i]]);
                    p_arm[i] = (t7[i] * w[i]).max(0.0);
                }
            }
            Some(rp) => {
                for i in 0..QUAD {
                    p_uav[i] = self.lift_power(rp, [vx[i], vz[i]], [ax[i], az[i]]);
                    p_arm[i] = (t7[i] * w[i]).abs() * rp.inv_eta_arm + rp.copper * t7[i] * t7[i];
                }
            }
        }
        let (mut e_uav, mut e_arm) = (0.0, 0.0);
        for i in 0..QUAD {
            e_uav += p_uav[i];
            e_arm += p_arm[i];
        }
        let h = tt / QUAD as f64;
        self.edge_cost(e_uav * h, e_arm * h, delta[2].abs(), tt)
    }

    /// The priced pieces and their total.
    fn edge_cost(&self, e_uav: f64, e_arm: f64, travel: f64, time: f64) -> EdgeCost {
        EdgeCost {
            e_uav,
            e_arm,
            travel,
            time,
            total: self.total(e_uav, e_arm, travel, time),
        }
    }

    /// Rotor power for the reference's velocity `v` and acceleration `a`
    /// (x, z): the lift `F = m |a + g n3|` along the thrust axis
    /// `n = (a + g n3) / |a + g n3|`, climbing at `V_c = v · n`.
    #[inline(always)]
    fn lift_power(&self, rp: &RotorPower, v: [f64; 2], a: [f64; 2]) -> f64 {
        let (nx, nz) = (a[0], a[1] + self.g);
        let an = (nx * nx + nz * nz).sqrt();
        let vc = if an > 0.0 {
            (v[0] * nx + v[1] * nz) / an
        } else {
            0.0
        };
        Self::rotor_power(rp, self.m * an, vc)
    }

    /// The mechanical-work model's UAV power: the positive power of the lift.
    #[inline(always)]
    fn lift_work(&self, v: [f64; 2], a: [f64; 2]) -> f64 {
        (self.m * (a[0] * v[0] + (a[1] + self.g) * v[1])).max(0.0)
    }

    /// Prices a piece of a smooth reference (pitch 0, as [`CostModel::price`]):
    /// the midpoint rule on [`QUAD`] nodes for the energies and the arm's
    /// travel `∫|ω| dt`.
    pub(crate) fn price_quintic(&self, p: &Quintic) -> EdgeCost {
        let tt = p.t;
        let (mut e_uav, mut e_arm, mut travel) = (0.0, 0.0, 0.0);
        let mut th = [0.0; QUAD];
        let mut smp = [Default::default(); QUAD];
        for i in 0..QUAD {
            smp[i] = p.sample((i as f64 + 0.5) / QUAD as f64);
            th[i] = smp[i].0[2];
        }
        let (_, cos_th) = sin_cos_lanes(&th);
        for i in 0..QUAD {
            let (_, v, a, _) = smp[i];
            let t7 = self.j77 * a[2] - self.k1 * self.g * cos_th[i];
            e_uav += match &self.rotor {
                None => self.lift_work([v[0], v[1]], [a[0], a[1]]),
                Some(rp) => self.lift_power(rp, [v[0], v[1]], [a[0], a[1]]),
            };
            e_arm += self.arm_power(t7, v[2]);
            travel += v[2].abs();
        }
        let h = tt / QUAD as f64;
        self.edge_cost(e_uav * h, e_arm * h, travel * h, tt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{ObjectiveConfig, VehicleParams};

    /// The earlier (mechanical-work) model.
    fn cm() -> CostModel {
        let m = Model::new(VehicleParams::default());
        let cfg = PlannerConfig {
            objective: ObjectiveConfig {
                energy_model: EnergyModel::MechanicalWork,
                ..Default::default()
            },
            ..Default::default()
        };
        CostModel::new(&m, &cfg, 1e-3, 5)
    }

    /// The default (rotor-power) model.
    fn rp() -> CostModel {
        let m = Model::new(VehicleParams::default());
        CostModel::new(&m, &PlannerConfig::default(), 1e-3, 5)
    }

    /// Momentum theory written out independently: hover power of the whole
    /// vehicle, electrical, `T^{3/2} / sqrt(2 ρ A_total) / (FoM η)`.
    fn hover_power() -> f64 {
        let t: f64 = 5.35 * 9.81;
        let a_total = 4.0 * std::f64::consts::PI * 0.19 * 0.19;
        t.powf(1.5) / (2.0 * 1.225 * a_total).sqrt() / (0.65 * 0.85)
    }

    #[test]
    fn hovering_one_second_costs_the_momentum_theory_hover_power() {
        let c = rp();
        let e = c.price(std::f64::consts::FRAC_PI_2, &[0.0, 0.0, 0.0], 1000);
        let p = hover_power();
        assert!((e.e_uav - p).abs() < 1e-9 * p, "{} vs {p}", e.e_uav);
        // 361 W ideal, 555 W shaft, 653 W electrical.
        assert!((p - 652.7).abs() < 1.0, "{p}");
        // Arm hanging straight down: no torque, no arm power.
        assert!(e.e_arm.abs() < 1e-12, "{e:?}");
        assert_eq!(e.total, e.e_uav + e.e_arm);
    }

    #[test]
    fn climbing_costs_more_than_hovering_and_descending_at_least_the_floor() {
        let c = rp();
        let d = [0.0, 1.0, 0.0];
        let n = c.steps(&d);
        let tt = n as f64 * 1e-3;
        let hover = hover_power() * tt;
        let up = c.price(0.0, &d, n);
        let down = c.price(0.0, &[0.0, -1.0, 0.0], n);
        let mgdz = 5.35 * 9.81 * 1.0 / (0.65 * 0.85);
        // Momentum theory bounds: F v_h + F V_c / 2 <= P <= F v_h + F V_c, and
        // the mean of F^{3/2} over a rest-to-rest motion is >= (m g)^{3/2}.
        assert!(up.e_uav > hover + 0.5 * mgdz * 0.99, "{up:?} {hover}");
        assert!(up.e_uav < hover * 1.01 + mgdz, "{up:?} {hover}");
        assert!(down.e_uav >= hover * (1.0 - 1e-3), "{down:?} {hover}");
        assert!(down.e_uav < up.e_uav);
        assert_eq!(up.e_arm, down.e_arm);
    }

    #[test]
    fn arm_power_is_motor_power_plus_copper_loss() {
        let c = rp();
        // Holding the arm horizontal for 1 s: copper loss of k1 g = 1.962 N m.
        let e = c.price(0.0, &[0.0, 0.0, 0.0], 1000);
        let t7: f64 = 0.2 * 9.81;
        assert!((e.e_arm - 0.9 * t7 * t7).abs() < 1e-9, "{e:?}");
        // Raising it from hanging to horizontal costs at least its potential energy / η.
        let d = [0.0, 0.0, -std::f64::consts::FRAC_PI_2];
        let n = c.steps(&d);
        let e = c.price(std::f64::consts::FRAC_PI_2, &d, n);
        assert!(e.e_arm > 0.2 * 9.81 / 0.8, "{e:?}");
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

    #[test]
    fn a_radian_of_arm_travel_costs_the_hover_energy_of_its_time_at_w_max() {
        let c = rp();
        // 653 W for 1 / 0.8 s per radian.
        assert!(
            (c.travel_cost - hover_power() / 0.8).abs() < 1e-9,
            "{}",
            c.travel_cost
        );
        assert!((c.travel_cost - 815.9).abs() < 0.5);
        // An arm turn pays it under p2 beside its motor energy: a pure turn
        // of the hanging arm costs hover + motor + c_θ |Δq7|.
        let d = [0.0, 0.0, 1.2];
        let n = c.steps(&d);
        let e = c.price(0.3, &d, n);
        assert_eq!(e.travel, 1.2);
        assert!((e.total - (e.e_uav + e.e_arm + c.travel_cost * 1.2)).abs() < 1e-9);
        // Twice the weight, twice the price; none, none (the energy-only cost).
        let m = Model::new(VehicleParams::default());
        for w in [0.0, 2.0] {
            let cfg = PlannerConfig {
                objective: ObjectiveConfig {
                    arm_travel_weight: w,
                    ..Default::default()
                },
                ..Default::default()
            };
            let cw = CostModel::new(&m, &cfg, 1e-3, 5);
            assert!((cw.travel_cost - w * c.travel_cost).abs() < 1e-9);
        }
        // The mechanical-work model prices time only through p_time.
        let cm = CostModel::new(
            &m,
            &PlannerConfig {
                objective: ObjectiveConfig {
                    energy_model: EnergyModel::MechanicalWork,
                    p_time: 5.0,
                    ..Default::default()
                },
                ..Default::default()
            },
            1e-3,
            5,
        );
        assert!((cm.travel_cost - 5.0 / 0.8).abs() < 1e-12);
    }

    #[test]
    fn a_quintic_at_rest_at_both_ends_prices_as_its_minimum_jerk_edge() {
        use crate::trajectory::spline::KnotState;
        for c in [rp(), cm()] {
            for (q7, d) in [(0.4, [1.2, -0.5, 0.9]), (-2.0, [0.0, 0.7, -1.5])] {
                let n = c.steps(&d);
                let k0 = KnotState {
                    q: [0.0, 0.0, q7],
                    ..Default::default()
                };
                let k1 = KnotState {
                    q: [d[0], d[1], q7 + d[2]],
                    ..Default::default()
                };
                let a = c.price(q7, &d, n);
                let b = c.price_quintic(&Quintic::new(&k0, &k1, n as f64 * 1e-3));
                // The same nodes: the same energies.
                for (x, y) in [(a.e_uav, b.e_uav), (a.e_arm, b.e_arm), (a.time, b.time)] {
                    assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "{a:?} vs {b:?}");
                }
                // The exact |Δq7| against the midpoint rule's ∫|ω| dt.
                assert!(
                    (a.travel - b.travel).abs() <= 1e-5 * a.travel,
                    "{a:?} vs {b:?}"
                );
                assert!(
                    (a.total - b.total).abs() <= 1e-5 * a.total,
                    "{a:?} vs {b:?}"
                );
            }
        }
    }

    #[test]
    fn the_lower_bound_never_exceeds_the_price_and_holds_the_hover_energy() {
        let m = Model::new(VehicleParams::default());
        let mut seed = 11u64;
        let mut next = || crate::lcg_unit(&mut seed);
        for model in [EnergyModel::RotorPower, EnergyModel::MechanicalWork] {
            for _ in 0..3000 {
                let cfg = PlannerConfig {
                    objective: ObjectiveConfig {
                        energy_model: model,
                        p1: 2.0 * next(),
                        p2: 2.0 * next(),
                        p_time: if next() < 0.5 { 0.0 } else { 10.0 * next() },
                        ..Default::default()
                    },
                    ..Default::default()
                };
                let c = CostModel::new(&m, &cfg, 1e-3, 5);
                let d = [
                    3.0 * (next() - 0.5),
                    3.0 * (next() - 0.5),
                    6.0 * (next() - 0.5),
                ];
                // The planner's durations, and longer (slower) ones.
                let n = c.steps(&d) * (1 + (next() * 3.0) as u64);
                let q7 = 6.0 * (next() - 0.5);
                let (lb, price) = (c.lower_bound(&d, n), c.price(q7, &d, n).total);
                assert!(
                    lb >= 0.0 && lb <= price,
                    "{model:?} {d:?} n {n}: {lb} > {price}"
                );
            }
        }
        // Pure hover: the bound is the hover energy, which is all the UAV pays.
        let c = rp();
        let n = 1000;
        let hover = c.price(0.3, &[0.0, 0.0, 0.0], n);
        let lb = c.lower_bound(&[0.0, 0.0, 0.0], n);
        assert!(
            (lb - hover.e_uav).abs() <= 2e-6 * hover.e_uav,
            "{lb} vs {}",
            hover.e_uav
        );
        assert!(lb < hover.total);
        // A slow UAV move costs little more than hovering for as long.
        let d = [0.5, -0.3, 0.0];
        let slow = c.price(0.0, &d, 4 * c.steps(&d));
        assert!(c.lower_bound(&d, 4 * c.steps(&d)) > 0.97 * slow.total);
    }
}
