//! The file as written: the serde structure of a scenario file, also used to
//! write the resolved scenario back.

use serde::{Deserialize, Serialize};

use super::{Goal, Scenario, Start};
use crate::geometry::P2;
use crate::params::{
    AeroConfig, ControllerConfig, EnsembleConfig, FrameConfig, ObjectiveConfig, PlannerConfig,
    SimConfig, UncertaintyConfig, VehicleParams,
};
use crate::scene::Limits;

/// A scenario file's top level.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    pub(super) name: String,
    pub(super) safety_margin: f64,
    pub(super) limits: Limits,
    pub(super) start: Start,
    pub(super) goal: Goal,
    #[serde(default)]
    pub(super) obstacles: Vec<RawObstacle>,
    #[serde(default)]
    pub(super) vehicle: VehicleParams,
    #[serde(default)]
    pub(super) aero: AeroConfig,
    #[serde(default)]
    pub(super) controller: ControllerConfig,
    #[serde(default)]
    pub(super) sim: SimConfig,
    #[serde(default)]
    pub(super) planner: PlannerConfig,
    #[serde(default)]
    pub(super) objective: ObjectiveConfig,
    #[serde(default)]
    pub(super) ensemble: EnsembleConfig,
    #[serde(default)]
    pub(super) uncertainty: UncertaintyConfig,
    #[serde(default)]
    pub(super) frame: FrameConfig,
}

/// An obstacle as written: a polygon or a rectangle.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawObstacle {
    pub(super) name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) polygon: Option<Vec<P2>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) rect: Option<RawRect>,
}

/// `rect = { x = [x0, x1], z = [z0, z1] }`, sugar for a 4-point polygon.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRect {
    pub(super) x: [f64; 2],
    pub(super) z: [f64; 2],
}

impl RawScenario {
    /// The resolved scenario as a file: every default written out,
    /// rectangles as polygons.
    pub(super) fn from_scenario(s: &Scenario) -> Self {
        RawScenario {
            name: s.name.clone(),
            safety_margin: s.scene.safety_margin,
            limits: s.scene.limits,
            start: s.start,
            goal: s.goal,
            obstacles: s
                .scene
                .obstacles
                .iter()
                .map(|o| RawObstacle {
                    name: o.name.clone(),
                    polygon: Some(o.polygon.clone()),
                    rect: None,
                })
                .collect(),
            vehicle: s.vehicle,
            aero: s.aero,
            controller: s.controller,
            sim: s.sim,
            planner: s.planner,
            objective: s.planner.objective,
            ensemble: s.planner.ensemble,
            uncertainty: s.uncertainty,
            frame: s.frame,
        }
    }
}
