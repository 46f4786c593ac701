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
//! # [vehicle], [aero], [controller], [sim], [planner]
//! ```
//!
//! Unknown keys are errors everywhere. [`Scenario::from_toml_str`] first reads
//! the syntax and the types ([`ScenarioError::Parse`], with line and column),
//! then checks the meaning ([`ScenarioError::Invalid`], naming the field path,
//! e.g. `obstacles[1].polygon`, and its line): non-finite numbers, the
//! parameter tables' own checks, limits, margin, polygons and rectangles,
//! obstacle names, the start pose (inside the limits and collision-free), the
//! goal (tolerance, and some collision-free pitch-0 pose reaching it) and the
//! controller period (a whole number of simulation steps).

use std::ops::Range;
use std::path::Path;

use serde::{Deserialize, Serialize};
use toml_edit::{ImDocument, Item, Table, Value};

use crate::geometry::{Footprint, P2};
use crate::params::{AeroConfig, ControllerConfig, PlannerConfig, SimConfig, VehicleParams};
use crate::scene::{normalise_polygon, Limits, Obstacle, Scene, SceneError};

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

/// Goal: a target for the end effector.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    /// End-effector target `[x, z]` \[m\].
    pub point: [f64; 2],
    /// Distance from `point` within which the goal is reached \[m\] (> 0).
    pub tolerance: f64,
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
    /// Physical parameters (`[vehicle]`, default Table 1).
    pub vehicle: VehicleParams,
    /// Aerodynamic model (`[aero]`).
    pub aero: AeroConfig,
    /// Controller (`[controller]`).
    pub controller: ControllerConfig,
    /// Simulator (`[sim]`).
    pub sim: SimConfig,
    /// Planner (`[planner]`).
    pub planner: PlannerConfig,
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

// ---------------------------------------------------------------------------
// Raw file structure (also used to write the resolved scenario back).

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: String,
    safety_margin: f64,
    limits: RawLimits,
    start: Start,
    goal: Goal,
    #[serde(default)]
    obstacles: Vec<RawObstacle>,
    #[serde(default)]
    vehicle: VehicleParams,
    #[serde(default)]
    aero: AeroConfig,
    #[serde(default)]
    controller: ControllerConfig,
    #[serde(default)]
    sim: SimConfig,
    #[serde(default)]
    planner: PlannerConfig,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLimits {
    x: [f64; 2],
    z: [f64; 2],
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    polygon: Option<Vec<P2>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rect: Option<RawRect>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRect {
    x: [f64; 2],
    z: [f64; 2],
}

// ---------------------------------------------------------------------------
// Source locations.

/// 1-based line and column (in characters) of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

fn parse_error(
    text: &str,
    origin: &str,
    span: Option<Range<usize>>,
    message: &str,
) -> ScenarioError {
    let (line, column) = span.map_or((1, 1), |s| line_column(text, s.start));
    let message = message
        .trim()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ");
    ScenarioError::Parse {
        origin: origin.to_string(),
        line,
        column,
        message,
    }
}

/// The parsed text, for turning field paths into lines.
struct Source<'a> {
    text: &'a str,
    doc: ImDocument<&'a str>,
    origin: &'a str,
}

impl Source<'_> {
    /// Span of the deepest element of `path` present in the file
    /// (`a.b[2].c`: keys separated by dots, array indices in brackets).
    fn span_of(&self, path: &str) -> Option<Range<usize>> {
        let mut item: &Item = self.doc.as_item();
        let mut best = None;
        for piece in path.split('.') {
            let (key, indices) = match piece.find('[') {
                Some(i) => (&piece[..i], &piece[i..]),
                None => (piece, ""),
            };
            let key_span = item
                .as_table_like()
                .and_then(|t| t.key(key))
                .and_then(|k| k.span());
            let Some(next) = item.get(key) else {
                return best;
            };
            best = key_span.or_else(|| next.span()).or(best);
            item = next;
            for index in indices
                .split(['[', ']'])
                .filter(|s| !s.is_empty())
                .filter_map(|s| s.parse::<usize>().ok())
            {
                let Some(next) = item.get(index) else {
                    return best;
                };
                best = next.span().or(best);
                item = next;
            }
        }
        best
    }

    fn line_of(&self, path: &str) -> Option<usize> {
        self.span_of(path)
            .map(|s| line_column(self.text, s.start).0)
    }

    fn invalid(&self, field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
        let field = field.into();
        ScenarioError::Invalid {
            origin: self.origin.to_string(),
            line: self.line_of(&field),
            field,
            message: message.into(),
        }
    }

    fn invalid_at(
        &self,
        field: impl Into<String>,
        span: Option<Range<usize>>,
        message: impl Into<String>,
    ) -> ScenarioError {
        let field = field.into();
        let line = match span {
            Some(s) => Some(line_column(self.text, s.start).0),
            None => self.line_of(&field),
        };
        ScenarioError::Invalid {
            origin: self.origin.to_string(),
            field,
            line,
            message: message.into(),
        }
    }
}

/// A non-finite float found in the document: field path, span, message.
type NonFinite = (String, Option<Range<usize>>, String);

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

fn non_finite_in_table(table: &Table, path: &str) -> Option<NonFinite> {
    table
        .iter()
        .find_map(|(key, item)| non_finite_in_item(item, &join(path, key)))
}

fn non_finite_in_item(item: &Item, path: &str) -> Option<NonFinite> {
    match item {
        Item::None => None,
        Item::Table(t) => non_finite_in_table(t, path),
        Item::ArrayOfTables(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, t)| non_finite_in_table(t, &format!("{path}[{i}]"))),
        Item::Value(v) => non_finite_in_value(v, path, ""),
    }
}

/// `element` locates a scalar inside (nested) inline arrays, e.g. `[2][0]`;
/// arrays of inline tables extend the path instead.
fn non_finite_in_value(value: &Value, path: &str, element: &str) -> Option<NonFinite> {
    match value {
        Value::Float(f) => {
            let v = *f.value();
            (!v.is_finite()).then(|| {
                let what = if element.is_empty() {
                    String::new()
                } else {
                    format!("element {element} ")
                };
                (
                    path.to_string(),
                    value.span(),
                    format!("{what}must be a finite number, got {v}"),
                )
            })
        }
        Value::Array(a) => a.iter().enumerate().find_map(|(i, v)| {
            if v.is_inline_table() {
                non_finite_in_value(v, &format!("{path}[{i}]"), "")
            } else {
                non_finite_in_value(v, path, &format!("{element}[{i}]"))
            }
        }),
        Value::InlineTable(t) => t
            .iter()
            .find_map(|(key, v)| non_finite_in_value(v, &join(path, key), "")),
        _ => None,
    }
}

// ---------------------------------------------------------------------------
// Checks.

/// Number of samples of the arm direction when looking for a goal pose.
const GOAL_ANGLE_SAMPLES: usize = 720;

/// A level (pitch 0) configuration whose end effector is within the goal
/// tolerance and whose footprint is inside the limits and collision-free.
fn free_goal_pose(scene: &Scene, vehicle: &VehicleParams, goal: &Goal) -> Option<[f64; 4]> {
    let mut targets = vec![goal.point];
    for radius in [0.5, 0.95] {
        for k in 0..8 {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            let r = radius * goal.tolerance;
            targets.push([goal.point[0] + r * a.cos(), goal.point[1] + r * a.sin()]);
        }
    }
    for target in targets {
        for i in 0..GOAL_ANGLE_SAMPLES {
            let th = std::f64::consts::TAU * i as f64 / GOAL_ANGLE_SAMPLES as f64;
            let (s, c) = th.sin_cos();
            let q = [
                target[0] - vehicle.l_b * c,
                target[1] + vehicle.l_b * s,
                0.0,
                th,
            ];
            if !scene.is_collision(&Footprint::new(vehicle, &q)) {
                return Some(q);
            }
        }
    }
    None
}

/// Describes the worst way a footprint leaves the limits, if it does.
fn limit_violation(limits: &Limits, fp: &Footprint) -> Option<String> {
    let [c0, c1, c2, c3] = fp.corners();
    let points = [
        ("end effector", fp.tip),
        ("body box", c0),
        ("body box", c1),
        ("body box", c2),
        ("body box", c3),
    ];
    let mut worst: Option<(f64, String)> = None;
    for (part, p) in points {
        for (axis, k, range) in [("x", 0, limits.x), ("z", 1, limits.z)] {
            let candidates = [
                (
                    range[0] - p[k],
                    format!("below limits.{axis}[0] = {}", range[0]),
                ),
                (
                    p[k] - range[1],
                    format!("above limits.{axis}[1] = {}", range[1]),
                ),
            ];
            for (excess, side) in candidates {
                if excess > 0.0 && worst.as_ref().is_none_or(|(w, _)| excess > *w) {
                    worst = Some((
                        excess,
                        format!("the {part} reaches {axis} = {:.3}, {side}", p[k]),
                    ));
                }
            }
        }
    }
    worst.map(|(_, m)| m)
}

fn obstacle_name(scene: &Scene, index: Option<usize>) -> String {
    index
        .and_then(|i| scene.obstacles.get(i))
        .map_or_else(|| "?".to_string(), |o| format!("`{}`", o.name))
}

fn check_interval(
    src: &Source<'_>,
    field: &str,
    r: [f64; 2],
    what: &str,
) -> Result<(), ScenarioError> {
    if !(r[0].is_finite() && r[1].is_finite()) {
        return Err(src.invalid(field, format!("must be finite, got [{}, {}]", r[0], r[1])));
    }
    if r[0] >= r[1] {
        return Err(src.invalid(
            field,
            format!("[{}, {}] is empty or inverted (need {what})", r[0], r[1]),
        ));
    }
    Ok(())
}

fn build(raw: RawScenario, src: &Source<'_>) -> Result<Scenario, ScenarioError> {
    // Any NaN or infinity anywhere (TOML allows `nan` and `inf`).
    if let Some((field, span, message)) = non_finite_in_table(src.doc.as_table(), "") {
        return Err(src.invalid_at(field, span, message));
    }

    // The parameter tables' own checks.
    let checks = [
        ("vehicle", raw.vehicle.validate()),
        ("aero", raw.aero.validate()),
        ("controller", raw.controller.validate()),
        ("sim", raw.sim.validate()),
        ("planner", raw.planner.validate()),
    ];
    for (table, result) in checks {
        if let Err((field, message)) = result {
            return Err(src.invalid(format!("{table}.{field}"), message));
        }
    }

    // The controller period must be a whole number of simulation steps.
    let period = 1.0 / raw.controller.rate_hz;
    let steps = period / raw.sim.dt;
    let whole = steps.round();
    if whole < 1.0 || (steps - whole).abs() > 1e-9 * steps {
        let message = format!(
            "the controller period 1/{} Hz = {period} s is not a whole number of sim.dt = {} s steps ({steps})",
            raw.controller.rate_hz, raw.sim.dt
        );
        let field = "controller.rate_hz";
        let line = src.line_of(field).or_else(|| src.line_of("sim.dt"));
        return Err(ScenarioError::Invalid {
            origin: src.origin.to_string(),
            field: field.to_string(),
            line,
            message,
        });
    }

    // Limits and margin.
    check_interval(src, "limits.x", raw.limits.x, "min < max")?;
    check_interval(src, "limits.z", raw.limits.z, "min < max")?;
    // The τ-map covers the limits: keep it to a sane size (memory and build time).
    let h = raw.aero.map_resolution;
    let nodes = ((raw.limits.x[1] - raw.limits.x[0]) / h + 2.0)
        * ((raw.limits.z[1] - raw.limits.z[0]) / h + 2.0);
    if nodes > MAX_MAP_NODES {
        return Err(src.invalid(
            "aero.map_resolution",
            format!(
                "the τ-map over limits {:?} × {:?} at {h} m would have {nodes:.3e} nodes (at most {}): \
                 coarsen aero.map_resolution or shrink the limits",
                raw.limits.x,
                raw.limits.z,
                MAX_MAP_NODES as u64
            ),
        ));
    }
    if raw.safety_margin < 0.0 {
        return Err(src.invalid(
            "safety_margin",
            format!("must be >= 0 m, got {}", raw.safety_margin),
        ));
    }

    // Obstacles.
    let mut obstacles = Vec::with_capacity(raw.obstacles.len());
    for (i, ob) in raw.obstacles.into_iter().enumerate() {
        let base = format!("obstacles[{i}]");
        if ob.name.trim().is_empty() {
            return Err(src.invalid(format!("{base}.name"), "must not be empty"));
        }
        if let Some(j) = obstacles.iter().position(|o: &Obstacle| o.name == ob.name) {
            return Err(src.invalid(
                format!("{base}.name"),
                format!(
                    "duplicate obstacle name `{}` (also obstacles[{j}])",
                    ob.name
                ),
            ));
        }
        let polygon = match (ob.polygon, ob.rect) {
            (Some(_), Some(_)) => {
                return Err(src.invalid(base, "give either `polygon` or `rect`, not both"))
            }
            (None, None) => {
                return Err(src.invalid(base, "needs a `polygon` or a `rect`"));
            }
            (Some(polygon), None) => {
                let field = format!("{base}.polygon");
                normalise_polygon(&polygon).map_err(|m| src.invalid(&field, m))?;
                polygon
            }
            (None, Some(rect)) => {
                check_interval(src, &format!("{base}.rect.x"), rect.x, "x0 < x1")?;
                check_interval(src, &format!("{base}.rect.z"), rect.z, "z0 < z1")?;
                let ([x0, x1], [z0, z1]) = (rect.x, rect.z);
                vec![[x0, z0], [x1, z0], [x1, z1], [x0, z1]]
            }
        };
        obstacles.push(Obstacle {
            name: ob.name,
            polygon,
        });
    }

    let limits = Limits {
        x: raw.limits.x,
        z: raw.limits.z,
    };
    let scene = Scene::new(limits, obstacles, raw.safety_margin).map_err(|e| match e {
        SceneError::Polygon { index, message, .. } => {
            src.invalid(format!("obstacles[{index}].polygon"), message)
        }
        SceneError::Limits(m) => src.invalid("limits", m),
        SceneError::Margin(m) => src.invalid("safety_margin", m),
    })?;

    // Goal tolerance.
    let goal = raw.goal;
    if goal.tolerance <= 0.0 {
        return Err(src.invalid(
            "goal.tolerance",
            format!("must be > 0 m, got {}", goal.tolerance),
        ));
    }

    // Start pose: inside the limits and collision-free.
    let start = raw.start;
    let vehicle = raw.vehicle;
    let start_q = [start.q1, start.q3, 0.0, start.q7];
    let fp = Footprint::new(&vehicle, &start_q);
    let check = scene.check(&fp);
    let pose = format!("(q1, q3, q7) = ({}, {}, {})", start.q1, start.q3, start.q7);
    if check.limit_slack < 0.0 {
        let how = limit_violation(&scene.limits, &fp).unwrap_or_default();
        return Err(src.invalid(
            "start",
            format!("the start pose {pose} leaves the operational limits: {how}"),
        ));
    }
    if check.clearance.distance < scene.safety_margin {
        return Err(src.invalid(
            "start",
            format!(
                "the start pose {pose} is in collision: clearance {:.3} m to obstacle {} is below the safety margin {} m",
                check.clearance.distance,
                obstacle_name(&scene, check.clearance.obstacle),
                scene.safety_margin
            ),
        ));
    }

    // Goal: some level pose reaches it.
    if free_goal_pose(&scene, &vehicle, &goal).is_none() {
        return Err(src.invalid(
            "goal.point",
            format!(
                "no collision-free pose within the limits puts the end effector at [{}, {}]: the arm is {} m long \
                 (pitch 0, tolerance {} m, safety margin {} m)",
                goal.point[0], goal.point[1], vehicle.l_b, goal.tolerance, scene.safety_margin
            ),
        ));
    }

    Ok(Scenario {
        name: raw.name,
        scene,
        start,
        goal,
        vehicle,
        aero: raw.aero,
        controller: raw.controller,
        sim: raw.sim,
        planner: raw.planner,
    })
}

impl Scenario {
    /// Reads and validates a scenario file; messages name the path as given.
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: origin.clone(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text, &origin)
    }

    /// Parses and validates a scenario from TOML text; `origin` (usually the
    /// file name) prefixes the error messages.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        let doc = ImDocument::parse(text)
            .map_err(|e| parse_error(text, origin, e.span(), e.message()))?;
        let raw: RawScenario =
            toml::from_str(text).map_err(|e| parse_error(text, origin, e.span(), e.message()))?;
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
        let raw = RawScenario {
            name: self.name.clone(),
            safety_margin: self.scene.safety_margin,
            limits: RawLimits {
                x: self.scene.limits.x,
                z: self.scene.limits.z,
            },
            start: self.start,
            goal: self.goal,
            obstacles: self
                .scene
                .obstacles
                .iter()
                .map(|o| RawObstacle {
                    name: o.name.clone(),
                    polygon: Some(o.polygon.clone()),
                    rect: None,
                })
                .collect(),
            vehicle: self.vehicle,
            aero: self.aero,
            controller: self.controller,
            sim: self.sim,
            planner: self.planner,
        };
        let body = toml::to_string(&raw).expect("a scenario serialises to TOML");
        format!("# Resolved scenario (all defaults filled in)\n{body}")
    }

    /// Start configuration `q = [q1, q3, 0 (pitch), q7]`.
    pub fn start_q(&self) -> [f64; 4] {
        [self.start.q1, self.start.q3, 0.0, self.start.q7]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"name = "unit"
safety_margin = 0.2

[limits]
x = [-5.0, 5.0]
z = [0.0, 6.0]

[[obstacles]]
name = "deck"
rect = { x = [-5.0, 5.0], z = [5.0, 6.0] }

[start]
q1 = -3.0
q3 = 2.0
q7 = 1.5707963267948966

[goal]
point = [2.0, 4.5]
tolerance = 0.05
"#;

    /// MINIMAL with `old` replaced by `new` (which must occur once).
    fn edit(old: &str, new: &str) -> String {
        assert_eq!(MINIMAL.matches(old).count(), 1, "{old}");
        MINIMAL.replace(old, new)
    }

    fn err(text: &str) -> ScenarioError {
        Scenario::from_toml_str(text, "t.toml").expect_err("should fail")
    }

    #[test]
    fn minimal_loads_with_defaults() {
        let s = Scenario::from_toml_str(MINIMAL, "t.toml").unwrap();
        assert_eq!(s.name, "unit");
        assert_eq!(s.scene.obstacles.len(), 1);
        assert_eq!(
            s.scene.obstacles[0].polygon,
            vec![[-5.0, 5.0], [5.0, 5.0], [5.0, 6.0], [-5.0, 6.0]]
        );
        assert_eq!(s.vehicle, VehicleParams::default());
        assert_eq!(s.planner, PlannerConfig::default());
        assert_eq!(s.start_q(), [-3.0, 2.0, 0.0, std::f64::consts::FRAC_PI_2]);
        assert!(!s
            .scene
            .is_collision(&Footprint::new(&s.vehicle, &s.start_q())));
    }

    #[test]
    fn round_trip() {
        let s = Scenario::from_toml_str(MINIMAL, "t.toml").unwrap();
        let text = s.to_toml_string();
        let back = Scenario::from_toml_str(&text, "resolved.toml").unwrap();
        assert_eq!(format!("{s:?}"), format!("{back:?}"));
        assert_eq!(back.to_toml_string(), text);
    }

    #[test]
    fn display_formats() {
        let e = err(&edit("x = [-5.0, 5.0]\nz", "x = [5.0, -5.0]\nz"));
        assert_eq!(e.field(), Some("limits.x"));
        assert_eq!(e.line(), Some(5));
        assert!(
            e.to_string()
                .starts_with("t.toml:5: limits.x: [5, -5] is empty"),
            "{e}"
        );
        let e = err(&edit("safety_margin = 0.2", "safety_margin = 0.2.5"));
        assert!(matches!(e, ScenarioError::Parse { line: 2, .. }), "{e:?}");
        assert!(e.to_string().starts_with("t.toml:2:"), "{e}");
        let e = ScenarioError::Invalid {
            origin: "a.toml".into(),
            field: "f".into(),
            line: None,
            message: "m".into(),
        };
        assert_eq!(e.to_string(), "a.toml: f: m");
    }

    #[test]
    fn line_column_counts_characters() {
        assert_eq!(line_column("ab\ncé\nx", 0), (1, 1));
        assert_eq!(line_column("ab\ncé\nx", 3), (2, 1));
        assert_eq!(line_column("ab\ncé\nx", 7), (3, 1));
        assert_eq!(line_column("ab\ncé\nx", 6), (2, 3));
    }

    #[test]
    fn unknown_and_missing_keys_are_parse_errors() {
        let e = err(&edit(
            "tolerance = 0.05",
            "tolerance = 0.05\ntolerence = 0.1",
        ));
        assert_eq!(e.line(), Some(20), "{e}");
        assert!(e.to_string().contains("tolerence"), "{e}");
        let e = err(&edit("q7 = 1.5707963267948966\n", ""));
        assert!(matches!(e, ScenarioError::Parse { .. }), "{e}");
        assert!(e.to_string().contains("q7"), "{e}");
        let e = err(&edit("[goal]", "[vehicle]\nm_a = \"five\"\n\n[goal]"));
        assert_eq!(e.line(), Some(18), "{e}");
    }

    #[test]
    fn non_finite_numbers_name_the_field() {
        let e = err(&edit("q3 = 2.0", "q3 = nan"));
        assert_eq!((e.field(), e.line()), (Some("start.q3"), Some(14)));
        let e = err(&edit("point = [2.0, 4.5]", "point = [2.0, -inf]"));
        assert_eq!((e.field(), e.line()), (Some("goal.point"), Some(18)));
        assert!(e.to_string().contains("element [1]"), "{e}");
        let e = err(&edit("z = [5.0, 6.0]", "z = [5.0, inf]"));
        assert_eq!(
            (e.field(), e.line()),
            (Some("obstacles[0].rect.z"), Some(10))
        );
        let e = err(&edit(
            "rect = { x = [-5.0, 5.0], z = [5.0, 6.0] }",
            "polygon = [\n  [-5.0, 5.0],\n  [5.0, nan],\n  [0.0, 6.0],\n]",
        ));
        assert_eq!(
            (e.field(), e.line()),
            (Some("obstacles[0].polygon"), Some(12))
        );
        assert!(e.to_string().contains("element [1][1]"), "{e}");
    }

    #[test]
    fn params_checks_are_prefixed() {
        let e = err(&format!("{MINIMAL}\n[aero]\nk1 = -1.0\n"));
        assert_eq!((e.field(), e.line()), (Some("aero.k1"), Some(22)));
        let e = err(&format!("{MINIMAL}\n[planner]\niterations = 0\n"));
        assert_eq!(
            (e.field(), e.line()),
            (Some("planner.iterations"), Some(22))
        );
        let e = err(&format!("{MINIMAL}\n[vehicle]\nm_a = 5.0\nd1 = 0.0\n"));
        assert_eq!((e.field(), e.line()), (Some("vehicle.d1"), Some(23)));
    }

    #[test]
    fn dt_must_divide_the_controller_period() {
        let e = err(&format!("{MINIMAL}\n[sim]\ndt = 0.0015\n"));
        assert_eq!(e.field(), Some("controller.rate_hz"));
        assert_eq!(e.line(), Some(22), "no [controller]: points at sim.dt");
        let ok = format!("{MINIMAL}\n[sim]\ndt = 0.0005\n[controller]\nrate_hz = 400.0\n");
        assert!(Scenario::from_toml_str(&ok, "t").is_ok());
        let ok = format!("{MINIMAL}\n[sim]\ndt = 0.002\n[controller]\nrate_hz = 100.0\n");
        assert!(Scenario::from_toml_str(&ok, "t").is_ok());
        let e = err(&format!("{MINIMAL}\n[controller]\nrate_hz = 3000.0\n"));
        assert_eq!(
            (e.field(), e.line()),
            (Some("controller.rate_hz"), Some(22))
        );
    }

    #[test]
    fn obstacle_shapes() {
        let e = err(&edit(
            "rect = { x = [-5.0, 5.0], z",
            "rect = { x = [5.0, 5.0], z",
        ));
        assert_eq!(
            (e.field(), e.line()),
            (Some("obstacles[0].rect.x"), Some(10))
        );
        let e = err(&edit(
            "rect = {",
            "polygon = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]\nrect = {",
        ));
        assert_eq!((e.field(), e.line()), (Some("obstacles[0]"), Some(8)));
        let e = err(&edit("rect = { x = [-5.0, 5.0], z = [5.0, 6.0] }\n", ""));
        assert_eq!((e.field(), e.line()), (Some("obstacles[0]"), Some(8)));
        let e = err(&edit(
            "rect = { x = [-5.0, 5.0], z = [5.0, 6.0] }",
            "polygon = [[1.0, 1.0], [1.0, 1.0], [2.0, 1.0], [1.0, 2.0]]",
        ));
        assert_eq!(
            (e.field(), e.line()),
            (Some("obstacles[0].polygon"), Some(10))
        );
        assert!(e.to_string().contains("coincide"), "{e}");
        let e = err(&edit(
            "rect = { x = [-5.0, 5.0], z = [5.0, 6.0] }",
            "polygon = [[1.0, 1.0], [2.0, 1.0], [3.0, 1.0]]",
        ));
        assert!(e.to_string().contains("zero area"), "{e}");
        // Inline array of inline tables works too (before any table header).
        let text = edit(
            "[[obstacles]]\nname = \"deck\"\nrect = { x = [-5.0, 5.0], z = [5.0, 6.0] }\n",
            "",
        )
        .replace(
            "safety_margin = 0.2\n",
            "safety_margin = 0.2\nobstacles = [\n  { name = \"a\", rect = { x = [-5.0, 5.0], z = [5.0, 6.0] } },\n  { name = \"\", rect = { x = [0.0, 1.0], z = [0.0, 0.1] } },\n]\n",
        );
        let e = err(&text);
        assert_eq!((e.field(), e.line()), (Some("obstacles[1].name"), Some(5)));
    }

    #[test]
    fn duplicate_names_and_margin() {
        let e = err(&edit(
            "[start]",
            "[[obstacles]]\nname = \"deck\"\nrect = { x = [-5.0, -4.0], z = [0.0, 0.1] }\n\n[start]",
        ));
        assert_eq!((e.field(), e.line()), (Some("obstacles[1].name"), Some(13)));
        let e = err(&edit("safety_margin = 0.2", "safety_margin = -0.1"));
        assert_eq!((e.field(), e.line()), (Some("safety_margin"), Some(2)));
    }

    #[test]
    fn start_must_be_free_and_inside() {
        // Arm hanging down from z = 0.5 reaches z = -0.5.
        let e = err(&edit("q3 = 2.0", "q3 = 0.5"));
        assert_eq!((e.field(), e.line()), (Some("start"), Some(12)));
        assert!(
            e.to_string()
                .contains("end effector reaches z = -0.500, below limits.z[0] = 0"),
            "{e}"
        );
        // Box top at 4.9 is 0.1 below the deck.
        let e = err(&edit("q3 = 2.0", "q3 = 4.7"));
        assert_eq!(e.field(), Some("start"));
        assert!(
            e.to_string()
                .contains("clearance 0.100 m to obstacle `deck`"),
            "{e}"
        );
    }

    #[test]
    fn goal_checks() {
        let e = err(&edit("tolerance = 0.05", "tolerance = 0.0"));
        assert_eq!((e.field(), e.line()), (Some("goal.tolerance"), Some(19)));
        // Inside the deck.
        let e = err(&edit("point = [2.0, 4.5]", "point = [2.0, 5.5]"));
        assert_eq!((e.field(), e.line()), (Some("goal.point"), Some(18)));
        assert!(e.to_string().contains("the arm is 1 m long"), "{e}");
        // Just below the deck by less than the margin, but the tolerance reaches free space.
        let e = err(&edit("point = [2.0, 4.5]", "point = [2.0, 4.85]"));
        assert_eq!(e.field(), Some("goal.point"));
        let ok = edit("point = [2.0, 4.5]", "point = [2.0, 4.85]")
            .replace("tolerance = 0.05", "tolerance = 0.1");
        let s = Scenario::from_toml_str(&ok, "t").unwrap();
        let q = free_goal_pose(&s.scene, &s.vehicle, &s.goal).unwrap();
        let ee = crate::geometry::end_effector(&s.vehicle, &q);
        assert!((ee[0] - 2.0).hypot(ee[1] - 4.85) <= 0.1);
    }

    #[test]
    fn module_doc_example_is_valid() {
        let text: String = include_str!("scenario.rs")
            .lines()
            .skip_while(|l| *l != "//! ```toml")
            .skip(1)
            .take_while(|l| *l != "//! ```")
            .map(|l| format!("{}\n", l.trim_start_matches("//!").trim_start()))
            .collect();
        assert!(text.contains("[goal]"), "{text}");
        let s = Scenario::from_toml_str(&text, "doc").unwrap();
        assert_eq!(s.scene.obstacles.len(), 2);
    }

    #[test]
    fn io_error() {
        let e = Scenario::load("/nonexistent/x.toml").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("cannot read /nonexistent/x.toml: "),
            "{e}"
        );
        assert_eq!((e.field(), e.line()), (None, None));
    }
}
