//! Execution of a plan (section 6): the reference is flown by the controlled
//! system in a world — by default the one *with* aerodynamic effects, the
//! truth whatever the planner knew — and the flight is measured.

use crate::geometry::end_effector;
use crate::geometry::rotor_positions;
use crate::math;
use crate::scenario::Start;
use crate::scene::{Scene, VehiclePart};
use crate::sim::{DivergenceReason, Outcome, SimError, Violation};
use crate::trajectory::ReferenceSource;
use crate::world::{Flight, World};
use std::sync::atomic::AtomicBool;

/// The first violation of a flight, with the obstacle named.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ViolationReport {
    /// Time \[s\].
    pub t: f64,
    /// Configuration `(q1, q3, q5, q7)` at that time.
    pub q: [f64; 4],
    /// Exact clearance at that time \[m\].
    pub clearance: f64,
    /// Name of the nearest obstacle.
    pub obstacle: Option<String>,
    /// True when the footprint left the operational limits.
    pub out_of_limits: bool,
}

impl ViolationReport {
    /// The report of a simulator violation in `scene`.
    pub fn new(v: &Violation, scene: &Scene) -> Self {
        Self {
            t: v.t,
            q: v.q,
            clearance: v.clearance,
            obstacle: v
                .obstacle
                .and_then(|i| scene.obstacles.get(i))
                .map(|o| o.name.clone()),
            out_of_limits: v.out_of_limits,
        }
    }
}

/// When and why a flight diverged.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Divergence {
    /// Time \[s\].
    pub t: f64,
    /// Which check failed.
    pub reason: DivergenceReason,
}

/// Whether a crash is the aerodynamics' doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CrashKind {
    /// The same reference flown without aerodynamic effects is clear: ground
    /// or ceiling effect brought the vehicle down.
    Aerodynamic,
    /// It crashes without aerodynamic effects too: a dynamic failure
    /// (tracking, arm-UAV coupling, a path at the margin).
    Dynamic,
}

/// Why and how a flight with aerodynamics crashed (section 6.4).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Crash {
    /// Aerodynamic or dynamic (by a second flight without aerodynamics).
    pub kind: CrashKind,
    /// Time of the first violation or divergence \[s\].
    pub t: f64,
    /// The part of the vehicle nearest the obstacle (or the limits) then.
    pub part: VehiclePart,
    /// That obstacle.
    pub obstacle: Option<String>,
    /// Vertical gap from each rotor centre (left, right) to the surface
    /// above it \[m\] (None: no surface above).
    pub rotor_gap_above: [Option<f64>; 2],
    /// The same to the surface below \[m\].
    pub rotor_gap_below: [Option<f64>; 2],
    /// τ at each rotor (left, right) then.
    pub tau: [f64; 2],
    /// When the flight without aerodynamics crashed too: its time \[s\].
    pub no_aero_violation_t: Option<f64>,
}

impl Crash {
    /// The crash in one line.
    pub fn line(&self) -> String {
        let gap = |g: Option<f64>| g.map_or("-".to_string(), |g| format!("{g:.3}"));
        format!(
            "{} crash: {} hit{} · rotor gap to the surface above {} / {} m · τ {:.3} / {:.3} (left / right){}",
            match self.kind {
                CrashKind::Aerodynamic => "aerodynamic",
                CrashKind::Dynamic => "dynamic",
            },
            self.part.name(),
            self.obstacle
                .as_ref()
                .map(|o| format!(" `{o}`"))
                .unwrap_or_else(|| " the limits".into()),
            gap(self.rotor_gap_above[0]),
            gap(self.rotor_gap_above[1]),
            self.tau[0],
            self.tau[1],
            match self.no_aero_violation_t {
                Some(t) => format!(" · without aerodynamics it crashes too, at t = {t:.2} s"),
                None => " · clear without aerodynamics".into(),
            }
        )
    }
}

/// Measurements of an executed plan (or any recorded flight).
#[derive(Clone, Debug)]
pub struct Execution {
    /// The recorded flight.
    pub flight: Flight,
    /// True when the flight aerodynamics were on (the world with aerodynamic effects).
    pub aero: bool,
    /// True when the flight violated the safety margin or the limits, or diverged.
    pub collided: bool,
    /// First violation (time, place, nearest obstacle).
    pub violation: Option<ViolationReport>,
    /// Set when the flight diverged.
    pub divergence: Option<Divergence>,
    /// For a flight with aerodynamics that crashed: why (flown again without
    /// aerodynamics: aerodynamic or dynamic, the part that hit).
    pub crash: Option<Crash>,
    /// Smallest exact clearance along the flight \[m\] (infinite with no obstacle).
    pub min_clearance: f64,
    /// Distance from the end effector to the goal point at the end \[m\].
    pub end_effector_error: f64,
    /// RMS distance between the UAV and its reference position \[m\].
    pub tracking_rms: f64,
    /// Largest distance between the UAV and its reference position \[m\].
    pub tracking_max: f64,
    /// Energy of the UAV along the flight \[J\], by the planner's energy model
    /// (`objective.energy_model`) on the lift and speeds actually flown.
    pub energy_uav: f64,
    /// Energy of the arm along the flight \[J\], likewise.
    pub energy_arm: f64,
    /// Length of the UAV centre's path \[m\].
    pub uav_path_length: f64,
    /// Total arm rotation `∫|u7| dt` \[rad\].
    pub arm_angular_displacement: f64,
    /// Flight duration \[s\].
    pub duration: f64,
    /// Smallest vertical gap from a rotor centre to the surface above it
    /// along the flight (a deck's soffit, where the ceiling effect acts)
    /// \[m\]; None when no rotor ever flew under a surface.
    pub min_rotor_gap_above: Option<f64>,
}

impl Execution {
    /// How the flight ended, in one line (`collision-free`, `COLLISION at …`,
    /// `DIVERGED at …`): the one rendering every report uses.
    pub fn verdict(&self) -> String {
        verdict(self.violation.as_ref(), self.divergence.as_ref())
    }

    /// Which world it was flown in, in words.
    pub fn world_name(&self) -> &'static str {
        if self.aero {
            "with aerodynamics"
        } else {
            "without aerodynamics"
        }
    }

    /// The measurements in one line.
    pub fn metrics_line(&self) -> String {
        format!(
            "min clearance {:.3} m · end-effector error {:.3} m · tracking rms {:.3} m · UAV path {:.2} m · arm rotation {:.2} rad · {:.1} s",
            self.min_clearance,
            self.end_effector_error,
            self.tracking_rms,
            self.uav_path_length,
            self.arm_angular_displacement,
            self.duration
        )
    }
}

/// How a flight ended, in one line, from its first violation or divergence.
pub fn verdict(violation: Option<&ViolationReport>, divergence: Option<&Divergence>) -> String {
    match (violation, divergence) {
        (Some(v), _) => format!(
            "COLLISION at t = {:.2} s, UAV at ({:.2}, {:.2}), clearance {:.3} m{}{}",
            v.t,
            v.q[0],
            v.q[1],
            v.clearance,
            v.obstacle
                .as_ref()
                .map(|o| format!(" to `{o}`"))
                .unwrap_or_default(),
            if v.out_of_limits {
                " (outside the limits)"
            } else {
                ""
            }
        ),
        (None, Some(d)) => format!("DIVERGED at t = {:.2} s ({})", d.t, d.reason),
        _ => "collision-free".into(),
    }
}

/// Flies a solved `plan` in `world` with aerodynamics (its reference from
/// the world's start to its last step, the goal hover included) and
/// measures the flight against `goal_point`, a crash attributed
/// ([`Execution::crash`]): what a planning job does with its plan. `None`
/// for an unsolved plan.
pub fn execute_plan(
    world: &World,
    plan: &super::PlanResult,
    goal_point: [f64; 2],
    cancel: Option<&AtomicBool>,
) -> Result<Option<Execution>, SimError> {
    if plan.status != super::PlanStatus::Solved {
        return Ok(None);
    }
    let (r, k_end) = (&plan.reference, plan.k_end);
    let mut e = execute(world, r, k_end, goal_point, true, cancel)?;
    attribute(world, &world.start, r, k_end, &mut e, cancel)?;
    Ok(Some(e))
}

/// Flies `reference` from the world's start until `k_end` (`aero`: with
/// aerodynamic effects) and measures the flight against the goal point.
pub(crate) fn execute<R: ReferenceSource>(
    world: &World,
    reference: &R,
    k_end: u64,
    goal_point: [f64; 2],
    aero: bool,
    cancel: Option<&AtomicBool>,
) -> Result<Execution, SimError> {
    let flight = world.fly(reference, k_end, aero, cancel)?;
    Ok(measure(world, reference, goal_point, flight, aero))
}

/// Measures a recorded flight that followed `reference`.
pub(crate) fn measure<R: ReferenceSource>(
    world: &World,
    reference: &R,
    goal_point: [f64; 2],
    flight: Flight,
    aero: bool,
) -> Execution {
    let tr = &flight.trace;
    let dt = world.sim.dt;
    let n = tr.len();
    let (mut sq, mut worst, mut e_uav, mut e_arm, mut len, mut arm) =
        (0.0, 0.0f64, 0.0, 0.0, 0.0, 0.0);
    let mut min_c = f64::INFINITY;
    let mut gap_above = f64::INFINITY;
    let exact = world.tau.exact();
    for i in 0..n {
        let q = [tr.q[0][i], tr.q[1][i], tr.q[2][i], tr.q[3][i]];
        let (l, r) = rotor_positions(&world.model.params, &q);
        for p in [l, r] {
            if let Some(d) = exact.gap(false, p) {
                gap_above = gap_above.min(d);
            }
        }
        let r = reference.at(i as u64);
        let e = math::hypot(tr.q[0][i] - r.q[0], tr.q[1][i] - r.q[1]);
        sq += e * e;
        worst = worst.max(e);
        if tr.clearance[i].is_finite() {
            min_c = min_c.min(tr.clearance[i]);
        }
        if i + 1 < n {
            // The planner's energy model on the flown lift and speeds.
            let (s5, c5) = math::sin_cos(tr.q[2][i]);
            let vc = s5 * tr.u[0][i] + c5 * tr.u[1][i];
            e_uav += world.energy.uav_power(tr.f3[i], vc) * dt;
            e_arm += world.energy.arm_power(tr.t7[i], tr.u[3][i]) * dt;
            len += math::hypot(tr.q[0][i + 1] - tr.q[0][i], tr.q[1][i + 1] - tr.q[1][i]);
            arm += (tr.q[3][i + 1] - tr.q[3][i]).abs();
        }
    }
    let last = flight.state.x.q;
    let ee = end_effector(&world.model.params, &last);
    let (violation, divergence) = match flight.outcome {
        Outcome::Collision(v) => (Some(ViolationReport::new(&v, &world.scene)), None),
        Outcome::Divergence { t, reason } => (None, Some(Divergence { t, reason })),
        _ => (None, None),
    };
    Execution {
        aero,
        collided: violation.is_some() || divergence.is_some(),
        violation,
        divergence,
        crash: None,
        min_clearance: min_c,
        end_effector_error: math::hypot(ee[0] - goal_point[0], ee[1] - goal_point[1]),
        tracking_rms: if n > 0 { (sq / n as f64).sqrt() } else { 0.0 },
        tracking_max: worst,
        energy_uav: e_uav,
        energy_arm: e_arm,
        uav_path_length: len,
        arm_angular_displacement: arm,
        duration: flight.state.k as f64 * dt,
        min_rotor_gap_above: gap_above.is_finite().then_some(gap_above),
        flight,
    }
}

/// Attributes the crash of `exec` (flown with aerodynamics along
/// `reference` from `start`): the same reference is flown again without aerodynamics
/// (aerodynamic crash when that flight is clear), and the part that hit, the
/// rotors' gaps to the surfaces above and below and their τ at the time are
/// recorded. Sets `exec.crash`; does nothing for a clear flight or one flown
/// without aerodynamics.
pub(crate) fn attribute<R: ReferenceSource>(
    world: &World,
    start: &Start,
    reference: &R,
    k_end: u64,
    exec: &mut Execution,
    cancel: Option<&AtomicBool>,
) -> Result<(), SimError> {
    if !exec.aero || !exec.collided {
        return Ok(());
    }
    let (t, q, out_of_limits) = match (&exec.violation, &exec.divergence) {
        (Some(v), _) => (v.t, v.q, v.out_of_limits),
        (None, Some(d)) => (d.t, exec.flight.state.x.q, false),
        _ => return Ok(()),
    };
    let dry = world.fly_from(start, reference, k_end, false, cancel)?;
    let no_aero_violation_t = match dry.outcome {
        Outcome::Collision(v) => Some(v.t),
        Outcome::Divergence { t, .. } => Some(t),
        _ => None,
    };
    let p = &world.model.params;
    let (contact, obstacle) = world.scene.violation_contact(p, &q, out_of_limits);
    let (l, r) = rotor_positions(p, &q);
    let exact = world.tau.exact();
    let (sl, sr) = (exact.sample(l), exact.sample(r));
    exec.crash = Some(Crash {
        kind: if no_aero_violation_t.is_some() {
            CrashKind::Dynamic
        } else {
            CrashKind::Aerodynamic
        },
        t,
        part: contact.part,
        obstacle,
        rotor_gap_above: [sl.above.map(|s| s.d), sr.above.map(|s| s.d)],
        rotor_gap_below: [sl.below.map(|s| s.d), sr.below.map(|s| s.d)],
        tau: [sl.tau, sr.tau],
        no_aero_violation_t,
    });
    Ok(())
}
