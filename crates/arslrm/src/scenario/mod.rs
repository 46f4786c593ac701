//! Scenario files (TOML): scene, start, goal and the optional configuration tables.
//!
//! A scenario file describes one planning problem (section 5 of the paper):
//!
//! ```toml
//! name = "bridge"
//! safety_margin = 0.2                 # m, a clearance below it is a collision
//!
//! [limits]                            # operational limits [m]
//! x = [-6.0, 6.0]
//! z = [0.0, 6.0]
//!
//! [[obstacles]]                       # zero or more
//! name = "deck"
//! rect = { x = [-6.0, 6.0], z = [5.0, 6.0] }   # sugar for a 4-point polygon
//!
//! [[obstacles]]
//! name = "pillar"
//! polygon = [[1.0, 0.0], [2.0, 0.0], [2.0, 5.0], [1.0, 5.0]]
//!
//! [start]                             # UAV centre (q1, q3) [m], arm joint q7 [rad]; pitch 0
//! q1 = -4.0
//! q3 = 2.0
//! q7 = 1.5707963267948966
//!
//! [goal]                              # end-effector target [x, z] [m] and tolerance [m]
//! point = [3.0, 4.6]
//! tolerance = 0.05
//!
//! # Optional tables, read straight into the crate::params structs:
//! # [vehicle] (with [vehicle.drivetrain]), [aero], [controller], [sim],
//! # [planner], [objective], [ensemble], [uncertainty], [frame]
//! ```
//!
//! `[objective]` and `[ensemble]` land in [`Scenario::planner`]
//! (`planner.objective`, `planner.ensemble`), `[vehicle.drivetrain]` in
//! `vehicle.drivetrain`. Unknown keys are errors everywhere; a `[planner]`
//! key that an earlier format had there and this one keeps elsewhere (`rho`,
//! `p1`, `ensemble`, ...: [`crate::params::MOVED_PLANNER_KEYS`]) is refused
//! with its new place, e.g. `planner.rho: moved to vehicle.drivetrain.rho`. [`Scenario::from_toml_str`] first reads
//! the syntax and the types ([`ScenarioError::Parse`], with line and column),
//! then checks the meaning ([`ScenarioError::Invalid`], naming the field path,
//! e.g. `obstacles[1].polygon`, and its line): non-finite numbers, the
//! parameter tables' own checks, limits, margin, polygons and rectangles,
//! obstacle names, the start pose (inside the limits and collision-free), the
//! goal (tolerance, and some collision-free pitch-0 pose reaching it) and the
//! controller period (a whole number of simulation steps).
//!
//! Every key, with its unit, default and range: `docs/scenario-format.md`
//! (kept equal to the code by the test in `format_doc.rs`).

use crate::math;
mod checks;
#[cfg(test)]
mod format_doc;
mod raw;
mod source;
#[cfg(test)]
mod tests;

use std::path::Path;

use serde::{Deserialize, Serialize};
use toml_edit::ImDocument;

use crate::error::FieldError;
use crate::params::{
    AeroConfig, ControllerConfig, FrameConfig, PlannerConfig, SimConfig, UncertaintyConfig,
    VehicleParams,
};
use crate::scene::Scene;
use checks::build;
use raw::RawScenario;
use source::{parse_error, Source};

/// Largest τ-map a scenario may ask for (nodes); 8 bytes each.
pub const MAX_MAP_NODES: f64 = 16e6;

/// Start configuration: the UAV hovers level (pitch `q5 = 0`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Start {
    /// UAV centre of mass x \[m\].
    pub q1: f64,
    /// UAV centre of mass z \[m\].
    pub q3: f64,
    /// Arm joint angle relative to the UAV \[rad\] (`π/2` hangs straight down).
    pub q7: f64,
}

impl Start {
    /// The start configuration `q = [q1, q3, 0 (pitch), q7]`.
    pub fn q(&self) -> [f64; 4] {
        [self.q1, self.q3, 0.0, self.q7]
    }

    /// The planner's configuration `(q1, q3, q7)`.
    pub fn config(&self) -> [f64; 3] {
        [self.q1, self.q3, self.q7]
    }

    /// A start at the planner's configuration `(q1, q3, q7)`.
    pub fn from_config(c: [f64; 3]) -> Self {
        Self {
            q1: c[0],
            q3: c[1],
            q7: c[2],
        }
    }
}

/// Goal: a target for the end effector (the viewing point of the inspection).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    /// End-effector target `[x, z]` \[m\].
    pub point: [f64; 2],
    /// Distance from `point` within which the goal is reached \[m\] (> 0).
    pub tolerance: f64,
}

impl Goal {
    /// Checks the point is finite and the tolerance positive (fields `point`, `tolerance`).
    pub fn validate(&self) -> Result<(), FieldError> {
        if !self.point.iter().all(|v| v.is_finite()) {
            return Err(FieldError::new(
                "point",
                format!("must be finite, got {:?}", self.point),
            ));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(FieldError::new(
                "tolerance",
                format!("must be > 0 m, got {}", self.tolerance),
            ));
        }
        Ok(())
    }

    /// True when the end-effector position `ee` is within the tolerance of the point.
    #[inline]
    pub fn reached_by(&self, ee: [f64; 2]) -> bool {
        math::hypot(ee[0] - self.point[0], ee[1] - self.point[1]) <= self.tolerance
    }
}

/// A validated planning problem with every default resolved.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Name used in reports.
    pub name: String,
    /// Obstacles, operational limits and safety margin.
    pub scene: Scene,
    /// Start configuration.
    pub start: Start,
    /// End-effector goal.
    pub goal: Goal,
    /// Physical parameters (`[vehicle]`, default Table 1) and the drivetrain
    /// (`[vehicle.drivetrain]`).
    pub vehicle: VehicleParams,
    /// Aerodynamic model (`[aero]`).
    pub aero: AeroConfig,
    /// Controller (`[controller]`).
    pub controller: ControllerConfig,
    /// Simulator (`[sim]`).
    pub sim: SimConfig,
    /// Planner (`[planner]`), with its objective (`[objective]`, in
    /// `planner.objective`) and MP-ARM-RADA's ensemble (`[ensemble]`, in
    /// `planner.ensemble`).
    pub planner: PlannerConfig,
    /// How the flown world may differ from the model (`[uncertainty]`).
    pub uncertainty: UncertaintyConfig,
    /// Where the plane lies in the world (`[frame]`; for export only).
    pub frame: FrameConfig,
}

/// Why a scenario file could not be loaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// TOML syntax error, wrong type, unknown or missing key.
    #[error("{origin}:{line}:{column}: {message}")]
    Parse {
        /// File name (or other origin) of the text.
        origin: String,
        /// 1-based line.
        line: usize,
        /// 1-based column (characters).
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// The file is well-formed but describes an unusable scenario.
    #[error("{origin}{}: {field}: {message}", .line.map(|l| format!(":{l}")).unwrap_or_default())]
    Invalid {
        /// File name (or other origin) of the text.
        origin: String,
        /// Path of the offending field, e.g. `obstacles[1].polygon` or `vehicle.m_a`.
        field: String,
        /// 1-based line of the field (of its table header when the field is
        /// not in the file), if known.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
}

impl ScenarioError {
    /// Path of the offending field (semantic errors only).
    pub fn field(&self) -> Option<&str> {
        match self {
            ScenarioError::Invalid { field, .. } => Some(field),
            _ => None,
        }
    }

    /// 1-based line of the error, when known.
    pub fn line(&self) -> Option<usize> {
        match self {
            ScenarioError::Io { .. } => None,
            ScenarioError::Parse { line, .. } => Some(*line),
            ScenarioError::Invalid { line, .. } => *line,
        }
    }
}

/// Largest scenario file read \[bytes\] (16 MiB: the bridge is 3 kB).
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;

impl Scenario {
    /// Reads and validates a scenario file; messages name the path as given.
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let origin = path.display().to_string();
        let text = crate::error::read_text(path, MAX_SCENARIO_BYTES).map_err(|message| {
            ScenarioError::Io {
                path: origin.clone(),
                message,
            }
        })?;
        Self::from_toml_str(&text, &origin)
    }

    /// This scenario with some fields replaced, each named by its dotted path
    /// in the file (`"safety_margin"`, `"aero.k1"`, `"planner.iterations"`):
    /// the resolved TOML with the values set, validated again as a file is
    /// (an unknown field or a bad value is the usual error, naming the
    /// field). `origin` prefixes the messages. For sweeps.
    pub fn with_changes(
        &self,
        changes: &[(String, toml::Value)],
        origin: &str,
    ) -> Result<Scenario, ScenarioError> {
        let invalid = |field: &str, message: String| ScenarioError::Invalid {
            origin: origin.to_string(),
            field: field.to_string(),
            line: None,
            message,
        };
        let mut doc: toml::Table =
            toml::from_str(&self.to_toml_string()).expect("a resolved scenario reads back");
        for (path, value) in changes {
            let keys: Vec<&str> = path.split('.').collect();
            if keys.iter().any(|k| k.is_empty()) {
                return Err(invalid(path, "not a dotted field path".into()));
            }
            let (last, tables) = keys.split_last().expect("split gives one key at least");
            let mut table = &mut doc;
            for (i, k) in tables.iter().enumerate() {
                table = match table.get_mut(*k) {
                    Some(toml::Value::Table(t)) => t,
                    Some(_) => {
                        return Err(invalid(
                            &keys[..=i].join("."),
                            "is a value, not a table".into(),
                        ))
                    }
                    None => return Err(invalid(&keys[..=i].join("."), "no such table".into())),
                };
            }
            if matches!(table.get(*last), Some(toml::Value::Table(_))) {
                return Err(invalid(path, "is a table; name one of its fields".into()));
            }
            table.insert(last.to_string(), value.clone());
        }
        let text = toml::to_string(&doc).expect("a TOML table serialises");
        // The text is ours, not the user's: name the field, not its line.
        Self::from_toml_str(&text, origin).map_err(|e| match e {
            ScenarioError::Parse { line, message, .. } => {
                invalid(&field_at_line(&text, line), message)
            }
            ScenarioError::Invalid { field, message, .. } => invalid(&field, message),
            other => other,
        })
    }

    /// Parses and validates a scenario from TOML text; `origin` (usually the
    /// file name) prefixes the error messages.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        let doc = ImDocument::parse(text)
            .map_err(|e| parse_error(text, origin, e.span(), e.message()))?;
        // A key of an earlier format: name its new place, not "unknown field".
        if let Some(e) = source::moved_key(text, &doc, origin) {
            return Err(e);
        }
        let raw: RawScenario = toml::from_str(text).map_err(|e| {
            // Name the field whose value has the wrong type, in plain words.
            let field = e
                .span()
                .and_then(|sp| source::key_at(doc.as_table(), "", sp.start));
            let message = source::plain_types(e.message());
            let message = match field {
                Some(f) => format!("{f}: {message}"),
                None => message,
            };
            parse_error(text, origin, e.span(), &message)
        })?;
        let src = Source { text, doc, origin };
        build(raw, &src)
    }

    /// The resolved scenario as TOML (every default written out, rectangles
    /// as polygons); [`Scenario::from_toml_str`] reads it back to an equal scenario.
    ///
    /// # Panics
    ///
    /// If an integer field (`planner.seed`, `planner.iterations`, ...) was set
    /// above `i64::MAX`, which TOML cannot represent.
    pub fn to_toml_string(&self) -> String {
        let body = toml::to_string(&RawScenario::from_scenario(self))
            .expect("a scenario serialises to TOML");
        format!("# Resolved scenario (all defaults filled in)\n{body}")
    }
}

/// The dotted path (`aero.k1`, `obstacles[1].rect`) of the key on 1-based
/// `line` of a TOML text `toml` wrote: its table header and its key.
fn field_at_line(text: &str, line: usize) -> String {
    let mut table = String::new();
    let mut arrays: std::collections::HashMap<String, usize> = Default::default();
    let mut key = String::new();
    for l in text.lines().take(line) {
        let t = l.trim();
        if let Some(name) = t.strip_prefix("[[").and_then(|r| r.strip_suffix("]]")) {
            let n = arrays.entry(name.to_string()).or_insert(0);
            table = format!("{name}[{n}]");
            *n += 1;
            key.clear();
        } else if let Some(name) = t.strip_prefix('[').and_then(|r| r.strip_suffix(']')) {
            table = name.to_string();
            key.clear();
        } else if let Some((k, _)) = t.split_once('=') {
            key = k.trim().trim_matches('"').to_string();
        }
    }
    match (table.is_empty(), key.is_empty()) {
        (true, _) => key,
        (false, true) => table,
        (false, false) => format!("{table}.{key}"),
    }
}
