//! Execution of a plan (section 6): the reference is flown by the controlled
//! system in a world — by default the one *with* aerodynamic effects, the
//! truth whatever the planner knew — and the flight is measured.

use super::PlanResult;
use crate::geometry::end_effector;
use crate::sim::{Outcome, PathReference, ReferenceSource, SimError, Violation};
use crate::world::{Flight, World};
use std::sync::atomic::AtomicBool;

/// Measurements of an executed plan.
#[derive(Clone, Debug)]
pub struct Execution {
    /// The recorded flight.
    pub flight: Flight,
    /// True when the flight violated the safety margin or the limits.
    pub collided: bool,
    /// First violation (time, place, nearest obstacle).
    pub violation: Option<Violation>,
    /// Set when the flight diverged: `(time, reason)`.
    pub divergence: Option<(f64, &'static str)>,
    /// Smallest exact clearance along the flight \[m\].
    pub min_clearance: f64,
    /// Distance from the end effector to the goal point at the end \[m\].
    pub end_effector_error: f64,
    /// RMS distance between the UAV and its reference position \[m\].
    pub tracking_rms: f64,
    /// Largest distance between the UAV and its reference position \[m\].
    pub tracking_max: f64,
    /// Positive work of the lift on the UAV \[J\].
    pub energy_uav: f64,
    /// Positive work of the arm joint torque \[J\].
    pub energy_arm: f64,
    /// Length of the UAV centre's path \[m\].
    pub uav_path_length: f64,
    /// Total arm rotation `∫|u7| dt` \[rad\].
    pub arm_angular_displacement: f64,
    /// Flight duration \[s\].
    pub duration: f64,
}

/// Flies `plan` in `world` (`aero`: with aerodynamic effects) and measures it.
pub fn execute(
    world: &World,
    plan: &PlanResult,
    goal_point: [f64; 2],
    aero: bool,
    cancel: Option<&AtomicBool>,
) -> Result<Execution, SimError> {
    let flight = world.fly(&plan.reference, plan.k_end, aero, cancel)?;
    Ok(measure(world, &plan.reference, goal_point, flight))
}

/// Measures a recorded flight that followed `reference`.
pub fn measure(
    world: &World,
    reference: &PathReference,
    goal_point: [f64; 2],
    flight: Flight,
) -> Execution {
    let tr = &flight.trace;
    let dt = world.sim.dt;
    let n = tr.len();
    let (mut sq, mut worst, mut e_uav, mut e_arm, mut len, mut arm) =
        (0.0, 0.0f64, 0.0, 0.0, 0.0, 0.0);
    let mut min_c = f64::INFINITY;
    for i in 0..n {
        let r = reference.at(i as u64);
        let e = (tr.q[0][i] - r.q[0]).hypot(tr.q[1][i] - r.q[1]);
        sq += e * e;
        worst = worst.max(e);
        if tr.clearance[i].is_finite() {
            min_c = min_c.min(tr.clearance[i]);
        }
        if i + 1 < n {
            let (s5, c5) = tr.q[2][i].sin_cos();
            e_uav += (tr.f3[i] * (s5 * tr.u[0][i] + c5 * tr.u[1][i])).max(0.0) * dt;
            e_arm += (tr.t7[i] * tr.u[3][i]).max(0.0) * dt;
            len += (tr.q[0][i + 1] - tr.q[0][i]).hypot(tr.q[1][i + 1] - tr.q[1][i]);
            arm += (tr.q[3][i + 1] - tr.q[3][i]).abs();
        }
    }
    let last = flight.state.x.q;
    let ee = end_effector(&world.model.params, &last);
    let (violation, divergence) = match flight.outcome {
        Outcome::Collision(v) => (Some(v), None),
        Outcome::Divergence { t, reason } => (None, Some((t, reason))),
        _ => (None, None),
    };
    Execution {
        collided: violation.is_some() || divergence.is_some(),
        violation,
        divergence,
        min_clearance: min_c,
        end_effector_error: (ee[0] - goal_point[0]).hypot(ee[1] - goal_point[1]),
        tracking_rms: if n > 0 { (sq / n as f64).sqrt() } else { 0.0 },
        tracking_max: worst,
        energy_uav: e_uav,
        energy_arm: e_arm,
        uav_path_length: len,
        arm_angular_displacement: arm,
        duration: flight.state.k as f64 * dt,
        flight,
    }
}
