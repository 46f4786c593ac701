//! The state of a flight and how it ended.

use crate::control::{Command, Controller, ControllerState};
use crate::dynamics::{Inputs, State};

/// The complete simulation state: everything needed to continue a flight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimState {
    /// Step counter (time = `k · dt`).
    pub k: u64,
    /// Plant state.
    pub x: State,
    /// Controller integrators.
    pub ctrl: ControllerState,
    /// Command held since the last controller sample.
    pub cmd: Command,
    /// Forces the plant receives (the command through the aerodynamic block), held likewise.
    pub inp: Inputs,
    /// τ at the left and right rotors when `inp` was computed.
    pub tau: (f64, f64),
    /// Clearance budget left before the next exact check \[m\] (< 0: check now).
    pub budget: f64,
    /// Smallest clearance seen by exact checks so far \[m\].
    pub min_clearance: f64,
}

impl SimState {
    /// A still hover at `q = (q1, q3, 0, q7)` at step 0, with the controller's
    /// integrators at their equilibrium values (a bumpless start in flight).
    pub fn hover(controller: &Controller, q1: f64, q3: f64, q7: f64) -> Self {
        let q = [q1, q3, 0.0, q7];
        SimState {
            k: 0,
            x: State { q, u: [0.0; 4] },
            ctrl: controller.hover_state(&q),
            cmd: Command::default(),
            inp: Inputs::default(),
            tau: (1.0, 1.0),
            budget: -1.0,
            min_clearance: f64::INFINITY,
        }
    }
}

/// Where and when a flight ended badly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Violation {
    /// Time \[s\].
    pub t: f64,
    /// Configuration at that time.
    pub q: [f64; 4],
    /// Clearance at that time \[m\].
    pub clearance: f64,
    /// Nearest obstacle (index in the scene).
    pub obstacle: Option<usize>,
    /// True when the footprint left the operational limits.
    pub out_of_limits: bool,
}

/// Why a flight was declared divergent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DivergenceReason {
    /// A state variable became NaN.
    StateNan,
    /// A speed exceeded `sim.max_speed`.
    SpeedRunaway,
}

impl std::fmt::Display for DivergenceReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            DivergenceReason::StateNan => "state is NaN",
            DivergenceReason::SpeedRunaway => "speed runaway",
        })
    }
}

/// How a flight ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    /// The whole requested interval was flown without violation.
    Completed,
    /// The footprint violated the safety margin or the limits.
    Collision(Violation),
    /// The state became NaN or ran away.
    Divergence {
        /// Time \[s\].
        t: f64,
        /// Which check failed.
        reason: DivergenceReason,
    },
    /// Stopped by the cancel flag.
    Cancelled {
        /// Time \[s\].
        t: f64,
    },
}

/// How a flight ended, without the details (`plan.json`'s `execution.outcome`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutcomeKind {
    /// [`Outcome::Completed`].
    Completed,
    /// [`Outcome::Collision`].
    Collision,
    /// [`Outcome::Divergence`].
    Divergence,
    /// [`Outcome::Cancelled`].
    Cancelled,
}

impl Outcome {
    /// The kind of ending.
    pub fn kind(&self) -> OutcomeKind {
        match self {
            Outcome::Completed => OutcomeKind::Completed,
            Outcome::Collision(_) => OutcomeKind::Collision,
            Outcome::Divergence { .. } => OutcomeKind::Divergence,
            Outcome::Cancelled { .. } => OutcomeKind::Cancelled,
        }
    }

    /// True for [`Outcome::Completed`].
    pub fn is_completed(&self) -> bool {
        matches!(self, Outcome::Completed)
    }
}
