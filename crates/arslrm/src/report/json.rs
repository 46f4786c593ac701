//! `plan.json`: the typed document of a planned (and executed) run — what the
//! CLI writes, what Python's `Plan.to_json` gives and what `simulate` reads.

use crate::error::num;
use crate::plan::{CostSample, Crash, Divergence, Execution, PlanResult, PlanStatus, PlannerKind};
use crate::plan::{SmoothingReport, StopReason, ViolationReport};
use crate::scenario::Scenario;
use crate::sim::{OutcomeKind, Trace};
use crate::trajectory::{
    Knot, PathReference, PlanReference, Segment, SmoothReference, TrajectoryKind,
};
use serde::{Deserialize, Serialize};

/// Version of the `plan.json` layout (2: the reference's kind, knots,
/// velocity and acceleration columns, and the digests that bind the file's
/// parts; version 1 files, which have none, are refused: plan again).
pub const SCHEMA_VERSION: u32 = 2;

/// Largest `plan.json` read \[bytes\]: a plan of [`MAX_FLIGHT_ROWS`] rows is
/// about 0.5 GB.
pub const MAX_PLAN_JSON_BYTES: u64 = 1 << 30;

pub use crate::params::MAX_FLIGHT_ROWS;

/// Errors reading a saved plan.
#[derive(Debug, thiserror::Error)]
pub enum DocumentError {
    /// Not JSON, or a field is missing, of the wrong type or inconsistent.
    #[error("{origin}: {message}")]
    Format {
        /// Where the text came from (a file name).
        origin: String,
        /// What is wrong, naming the field.
        message: String,
    },
    /// The embedded scenario does not load.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// `plan.json` records plans of the built-in planners
    /// ([`PlannerKind`]); a strength of one's own
    /// ([`crate::plan::plan_with`]) has no document.
    #[error(
        "plan.json records plans of the built-in planners; `{strength}` is a strength of one's own"
    )]
    NotBuiltIn {
        /// The plan's strength ([`PlanResult::strength`]).
        strength: String,
    },
}

/// The `plan.json` document.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanDocument {
    /// Layout version ([`SCHEMA_VERSION`]).
    pub schema_version: u32,
    /// Version of arslrm that wrote it.
    pub arslrm_version: String,
    /// Scenario name.
    pub scenario: String,
    /// Planner strength.
    pub planner: PlannerKind,
    /// Seed used.
    pub seed: u64,
    /// How planning went.
    pub planning: PlanningDoc,
    /// The reference: sampled columns and the exact validated segments.
    pub reference: ReferenceDoc,
    /// The execution in the world with aerodynamics (absent when not executed).
    pub execution: Option<ExecutionDoc>,
    /// The resolved scenario (every default written out), so the plan can be flown again.
    pub scenario_toml: String,
    /// SHA-256 digests of `scenario_toml` and of `reference`, so that a file
    /// whose parts do not belong together (a swapped scenario, an edited
    /// reference) is refused, naming the part.
    pub digests: Digests,
}

/// The `digests` block: SHA-256, lowercase hex.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Digests {
    /// Of `scenario_toml`, its UTF-8 bytes.
    pub scenario: String,
    /// Of the reference ([`ReferenceDoc::digest`]).
    pub reference: String,
}

fn hex(bytes: &[u8]) -> String {
    use std::fmt::Write;
    bytes
        .iter()
        .fold(String::with_capacity(2 * bytes.len()), |mut s, b| {
            let _ = write!(s, "{b:02x}");
            s
        })
}

/// The SHA-256 of a text, lowercase hex (`digests.scenario`).
pub fn text_digest(text: &str) -> String {
    use sha2::Digest;
    hex(&sha2::Sha256::digest(text.as_bytes()))
}

/// The `planning` block.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanningDoc {
    /// A path reaching the goal was found.
    pub solved: bool,
    /// `solved` or `no_solution`.
    pub status: PlanStatus,
    /// Why the search stopped.
    pub stop: StopReason,
    /// Iterations run.
    pub iterations: usize,
    /// Tree size.
    pub nodes: usize,
    /// Planning wall-clock time \[s\].
    pub time_s: f64,
    /// Cost `CF` of the chosen path (null without a solution).
    pub cost: Option<f64>,
    /// Cost of the tree's best path before simplification.
    pub cost_tree: Option<f64>,
    /// Simplifications applied.
    pub shortcuts: usize,
    /// UAV energy of what the plan flies \[J\].
    pub e_uav: f64,
    /// Arm energy of what the plan flies \[J\].
    pub e_arm: f64,
    /// Arm joint travel `∫|ω| dt` of what the plan flies \[rad\].
    #[serde(default)]
    pub arm_travel: f64,
    /// What smoothing did (absent when `planner.smooth` is off or unsolved).
    #[serde(default)]
    pub smoothing: Option<SmoothingReport>,
    /// When the plan flies a smooth trajectory: the figures of its
    /// rest-to-rest edges (`reference.segments`), the paper's reference.
    #[serde(default)]
    pub rest_to_rest: Option<RestToRestDoc>,
    /// Edge validations run, speculative ones by idle threads included (varies with the thread schedule; the plan does not).
    pub validations: u64,
    /// Rewires applied.
    pub rewires: u64,
    /// Rewires refused.
    pub rewires_refused: u64,
    /// Best cost over iterations and time.
    pub cost_history: Vec<CostSample>,
    /// Path nodes `(q1, q3, q7)`, root first.
    pub waypoints: Vec<[f64; 3]>,
}

/// The figures of the rest-to-rest edges beside a smooth trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RestToRestDoc {
    /// Cost `CF`.
    pub cost: f64,
    /// UAV energy \[J\].
    pub e_uav: f64,
    /// Arm energy \[J\].
    pub e_arm: f64,
    /// Arm joint travel \[rad\].
    pub arm_travel: f64,
    /// Last step it would fly (motion and inspection hover).
    pub k_end: u64,
}

/// The `reference` block: what the plan flies, sampled at every step of
/// `0..=k_end` (positions, velocities, accelerations; `q5 = 0`: the planner
/// leaves pitch to the controller), and its exact definition: the path's
/// rest-to-rest `segments` and, for a smooth trajectory, its `knots`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReferenceDoc {
    /// What the columns follow: `rest_to_rest` (the segments) or `smooth`
    /// (the knots).
    #[serde(default = "rest_to_rest")]
    pub kind: TrajectoryKind,
    /// Time \[s\].
    pub t: Vec<f64>,
    /// UAV x \[m\].
    pub q1: Vec<f64>,
    /// UAV z \[m\].
    pub q3: Vec<f64>,
    /// Pitch (0) \[rad\].
    pub q5: Vec<f64>,
    /// Arm joint \[rad\].
    pub q7: Vec<f64>,
    /// UAV x velocity \[m/s\].
    #[serde(default)]
    pub v1: Vec<f64>,
    /// UAV z velocity \[m/s\].
    #[serde(default)]
    pub v3: Vec<f64>,
    /// Arm joint rate \[rad/s\].
    #[serde(default)]
    pub v7: Vec<f64>,
    /// UAV x acceleration \[m/s²\].
    #[serde(default)]
    pub a1: Vec<f64>,
    /// UAV z acceleration \[m/s²\].
    #[serde(default)]
    pub a3: Vec<f64>,
    /// Arm joint angular acceleration \[rad/s²\].
    #[serde(default)]
    pub a7: Vec<f64>,
    /// The path's validated rest-to-rest minimum-jerk segments.
    pub segments: Vec<Segment>,
    /// The smooth trajectory's knots (empty for a rest-to-rest reference).
    #[serde(default)]
    pub knots: Vec<Knot>,
    /// Integration step \[s\].
    pub dt: f64,
    /// Last step flown (end of the motion plus the inspection hover).
    pub k_end: u64,
}

fn rest_to_rest() -> TrajectoryKind {
    TrajectoryKind::RestToRest
}

impl ReferenceDoc {
    /// Samples `reference` at every step of `0..=k_end`; `edges` are the
    /// path's rest-to-rest segments.
    pub fn new(reference: &PlanReference, edges: &PathReference, k_end: u64) -> Self {
        let n = k_end as usize + 1;
        let col = || Vec::with_capacity(n);
        let mut d = ReferenceDoc {
            kind: reference.kind(),
            t: col(),
            q1: col(),
            q3: col(),
            q5: col(),
            q7: col(),
            v1: col(),
            v3: col(),
            v7: col(),
            a1: col(),
            a3: col(),
            a7: col(),
            segments: edges.segments.clone(),
            knots: match reference {
                PlanReference::Smooth(s) => s.knots.clone(),
                PlanReference::RestToRest(_) => Vec::new(),
            },
            dt: reference.dt(),
            k_end,
        };
        for k in 0..=k_end {
            let (q, v, a, _) = reference.sample(k);
            d.t.push(k as f64 * d.dt);
            d.q1.push(q[0]);
            d.q3.push(q[1]);
            d.q5.push(0.0);
            d.q7.push(q[2]);
            d.v1.push(v[0]);
            d.v3.push(v[1]);
            d.v7.push(v[2]);
            d.a1.push(a[0]);
            d.a3.push(a[1]);
            d.a7.push(a[2]);
        }
        d
    }

    /// The sampled columns, by name.
    pub fn columns(&self) -> [(&'static str, &[f64]); 11] {
        [
            ("t", &self.t),
            ("q1", &self.q1),
            ("q3", &self.q3),
            ("q5", &self.q5),
            ("q7", &self.q7),
            ("v1", &self.v1),
            ("v3", &self.v3),
            ("v7", &self.v7),
            ("a1", &self.a1),
            ("a3", &self.a3),
            ("a7", &self.a7),
        ]
    }

    /// The sampled columns, by name, to take out and put back.
    pub fn columns_mut(&mut self) -> [(&'static str, &mut Vec<f64>); 11] {
        [
            ("t", &mut self.t),
            ("q1", &mut self.q1),
            ("q3", &mut self.q3),
            ("q5", &mut self.q5),
            ("q7", &mut self.q7),
            ("v1", &mut self.v1),
            ("v3", &mut self.v3),
            ("v7", &mut self.v7),
            ("a1", &mut self.a1),
            ("a3", &mut self.a3),
            ("a7", &mut self.a7),
        ]
    }

    /// The path's rest-to-rest edges the segments define.
    pub fn path(&self) -> PathReference {
        PathReference {
            dt: self.dt,
            segments: self.segments.clone(),
        }
    }

    /// What the plan flies: the segments, or the knots of a smooth trajectory.
    pub fn reference(&self) -> PlanReference {
        match self.kind {
            TrajectoryKind::RestToRest => PlanReference::RestToRest(self.path()),
            TrajectoryKind::Smooth => PlanReference::Smooth(SmoothReference {
                dt: self.dt,
                knots: self.knots.clone(),
            }),
        }
    }

    /// SHA-256 (lowercase hex) of the reference: its kind, `dt`, `k_end`,
    /// segments, knots and every column, each number as its IEEE-754 bits,
    /// little-endian, in the document's order (`digests.reference`).
    pub fn digest(&self) -> String {
        use sha2::Digest;
        let mut h = sha2::Sha256::new();
        h.update(b"arslrm plan.json reference 2\0");
        h.update(self.kind.name().as_bytes());
        h.update(self.dt.to_bits().to_le_bytes());
        h.update(self.k_end.to_le_bytes());
        h.update((self.segments.len() as u64).to_le_bytes());
        for g in &self.segments {
            h.update(g.k0.to_le_bytes());
            h.update(g.n.to_le_bytes());
            for x in g.from.iter().chain(&g.delta) {
                h.update(x.to_bits().to_le_bytes());
            }
        }
        h.update((self.knots.len() as u64).to_le_bytes());
        for k in &self.knots {
            h.update(k.k.to_le_bytes());
            for x in k.q.iter().chain(&k.v).chain(&k.a) {
                h.update(x.to_bits().to_le_bytes());
            }
        }
        for (name, col) in self.columns() {
            h.update(name.as_bytes());
            h.update((col.len() as u64).to_le_bytes());
            let mut buf = Vec::with_capacity(8 * col.len());
            for x in col {
                buf.extend_from_slice(&x.to_bits().to_le_bytes());
            }
            h.update(&buf);
        }
        hex(&h.finalize())
    }

    /// The first column sample that is not what the definition gives at its
    /// step (`Some((column, step))`), or a column of the wrong length.
    fn disagreement(&self) -> Option<String> {
        let n = self.k_end as usize + 1;
        if let Some((name, _)) = self.columns().iter().find(|(_, c)| c.len() != n) {
            return Some(format!(
                "reference.{name} has {} samples, not k_end + 1 = {n}",
                self.columns()
                    .iter()
                    .find(|(c, _)| c == name)
                    .map_or(0, |(_, c)| c.len())
            ));
        }
        let r = self.reference();
        for k in 0..=self.k_end {
            let (q, v, a, _) = r.sample(k);
            let want = [
                k as f64 * self.dt,
                q[0],
                q[1],
                0.0,
                q[2],
                v[0],
                v[1],
                v[2],
                a[0],
                a[1],
                a[2],
            ];
            for ((name, col), w) in self.columns().iter().zip(want) {
                if col[k as usize].to_bits() != w.to_bits() {
                    return Some(format!(
                        "reference.{name}[{k}] = {} is not what the reference's {} give at that step ({})",
                        num(col[k as usize]),
                        match self.kind {
                            TrajectoryKind::Smooth => "knots",
                            TrajectoryKind::RestToRest => "segments",
                        },
                        num(w)
                    ));
                }
            }
        }
        None
    }

    /// True when there is no motion to fly (an unsolved plan): no segments,
    /// or a smooth reference without knots.
    pub fn is_empty(&self) -> bool {
        self.segments.is_empty() || (self.kind == TrajectoryKind::Smooth && self.knots.is_empty())
    }
}

/// The `execution` block: the recorded columns ([`Trace::COLUMNS`]) and the
/// measurements.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExecutionDoc {
    /// The recorded flight, one array per column.
    #[serde(flatten)]
    pub trace: Trace,
    /// How the flight ended: `completed`, `collision`, `divergence`.
    pub outcome: OutcomeKind,
    /// The flight violated the margin or the limits, or diverged.
    pub collided: bool,
    /// Smallest exact clearance \[m\] (null with no obstacle).
    pub min_clearance: Option<f64>,
    /// End-effector distance to the goal point at the end \[m\].
    pub end_effector_error: f64,
    /// RMS UAV tracking error \[m\].
    pub tracking_rms: f64,
    /// Largest UAV tracking error \[m\].
    pub tracking_max: f64,
    /// UAV energy along the flight \[J\] (the planner's energy model).
    pub energy_uav: f64,
    /// Arm energy along the flight \[J\] (likewise).
    pub energy_arm: f64,
    /// UAV path length \[m\].
    pub uav_path_length: f64,
    /// Arm angular displacement \[rad\].
    pub arm_angular_displacement: f64,
    /// Flight duration \[s\].
    pub duration: f64,
    /// Smallest vertical gap from a rotor centre to the surface above along
    /// the flight \[m\] (null: never under a surface).
    #[serde(default)]
    pub min_rotor_gap_above: Option<f64>,
    /// First violation.
    pub first_violation: Option<ViolationReport>,
    /// Divergence.
    pub divergence: Option<Divergence>,
    /// Why it crashed: aerodynamic or dynamic, the part that hit, the rotors'
    /// gaps and τ (absent for a clear flight).
    #[serde(default)]
    pub crash: Option<Crash>,
}

impl ExecutionDoc {
    /// How the flight ended, in one line (as [`Execution::verdict`]).
    pub fn verdict(&self) -> String {
        crate::plan::verdict(self.first_violation.as_ref(), self.divergence.as_ref())
    }

    /// The block of an execution.
    pub fn new(e: &Execution) -> Self {
        Self {
            trace: e.flight.trace.clone(),
            outcome: e.flight.outcome.kind(),
            collided: e.collided,
            min_clearance: Some(e.min_clearance).filter(|c| c.is_finite()),
            end_effector_error: e.end_effector_error,
            tracking_rms: e.tracking_rms,
            tracking_max: e.tracking_max,
            energy_uav: e.energy_uav,
            energy_arm: e.energy_arm,
            uav_path_length: e.uav_path_length,
            arm_angular_displacement: e.arm_angular_displacement,
            duration: e.duration,
            min_rotor_gap_above: e.min_rotor_gap_above,
            first_violation: e.violation.clone(),
            divergence: e.divergence,
            crash: e.crash.clone(),
        }
    }
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl PlanDocument {
    /// The document of a plan of `scn` and (when executed) its execution;
    /// [`DocumentError::NotBuiltIn`] for a plan of a strength of one's own
    /// ([`crate::plan::plan_with`]).
    pub fn new(
        scn: &Scenario,
        plan: &PlanResult,
        exec: Option<&Execution>,
    ) -> Result<Self, DocumentError> {
        let Some(planner) = plan.planner else {
            return Err(DocumentError::NotBuiltIn {
                strength: plan.strength.clone(),
            });
        };
        let reference = ReferenceDoc::new(&plan.reference, &plan.edges, plan.k_end);
        let scenario_toml = scn.to_toml_string();
        let digests = Digests {
            scenario: text_digest(&scenario_toml),
            reference: reference.digest(),
        };
        Ok(Self {
            schema_version: SCHEMA_VERSION,
            arslrm_version: env!("CARGO_PKG_VERSION").to_string(),
            scenario: scn.name.clone(),
            planner,
            seed: plan.seed,
            planning: PlanningDoc {
                solved: plan.status == PlanStatus::Solved,
                status: plan.status,
                stop: plan.stop,
                iterations: plan.iterations,
                nodes: plan.nodes,
                time_s: plan.time_s,
                cost: finite(plan.cost),
                cost_tree: finite(plan.cost_tree),
                shortcuts: plan.shortcuts,
                e_uav: plan.e_uav,
                e_arm: plan.e_arm,
                arm_travel: plan.arm_travel,
                smoothing: plan.smoothing.clone(),
                rest_to_rest: plan.rest_to_rest.as_ref().map(|r| RestToRestDoc {
                    cost: r.cost,
                    e_uav: r.e_uav,
                    e_arm: r.e_arm,
                    arm_travel: r.arm_travel,
                    k_end: r.k_end,
                }),
                validations: plan.validations,
                rewires: plan.rewires.0,
                rewires_refused: plan.rewires.1,
                cost_history: plan.history.clone(),
                waypoints: plan.waypoints.clone(),
            },
            reference,
            execution: exec.map(ExecutionDoc::new),
            scenario_toml,
            digests,
        })
    }

    /// The document as JSON text (what `plan.json` holds).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a plan document serialises to JSON")
    }

    /// Reads and checks a `plan.json` file (at most [`MAX_PLAN_JSON_BYTES`]),
    /// named by its path in errors; a file that cannot be read becomes the
    /// caller's error through `io(path, message)`.
    pub(crate) fn read<E: From<DocumentError>>(
        path: &std::path::Path,
        io: impl FnOnce(String, String) -> E,
    ) -> Result<Self, E> {
        let origin = path.display().to_string();
        match crate::error::read_text(path, MAX_PLAN_JSON_BYTES) {
            Ok(text) => Ok(Self::from_json(&text, &origin)?),
            Err(e) => Err(io(origin, format!("cannot read: {e}"))),
        }
    }

    /// Reads and checks a `plan.json` text; `origin` names it in errors.
    pub fn from_json(text: &str, origin: &str) -> Result<Self, DocumentError> {
        let format = |message: String| DocumentError::Format {
            origin: origin.to_string(),
            message,
        };
        let doc: PlanDocument =
            serde_json::from_str(text).map_err(|e| format(format!("not a plan document: {e}")))?;
        if doc.schema_version != SCHEMA_VERSION {
            return Err(format(format!(
                "schema_version = {} is not supported (this is version {SCHEMA_VERSION}; plan again for a file of this version)",
                doc.schema_version
            )));
        }
        if text_digest(&doc.scenario_toml) != doc.digests.scenario {
            return Err(format(
                "scenario_toml does not match digests.scenario: the scenario was edited or swapped for another one (`arslrm simulate plan.json --scenario FILE` flies this reference in another scenario's world, on purpose)".into(),
            ));
        }
        let r = &doc.reference;
        if !(r.dt.is_finite() && r.dt > 0.0) {
            return Err(format(format!(
                "reference.dt = {} is not a step",
                num(r.dt)
            )));
        }
        for (i, s) in r.segments.iter().enumerate() {
            // Each segment starts where the last ended (the arm wrapped).
            let joined = |p: &Segment| {
                let e = p.to();
                (e[0] - s.from[0]).abs() <= 1e-9 * (1.0 + e[0].abs())
                    && (e[1] - s.from[1]).abs() <= 1e-9 * (1.0 + e[1].abs())
                    && crate::angles::wrap_angle(e[2] - s.from[2]).abs() <= 1e-9
            };
            let ok = s.n > 0
                && s.from.iter().chain(s.delta.iter()).all(|x| x.is_finite())
                && (i == 0 || s.k0 == r.segments[i - 1].k_end())
                && (i == 0 || joined(&r.segments[i - 1]))
                && (i > 0 || s.k0 == 0);
            if !ok {
                return Err(format(format!(
                    "reference.segments[{i}] is malformed or not contiguous"
                )));
            }
        }
        if r.kind == TrajectoryKind::Smooth {
            check_knots(&r.knots).map_err(format)?;
        }
        if doc.planning.solved == r.is_empty() {
            return Err(format(if doc.planning.solved {
                "reference: planning.solved is true but the reference has no motion (an edited file)".into()
            } else {
                "reference: planning.solved is false but the reference has a motion (an edited file)".into()
            }));
        }
        let motion_end = r.reference().k_end();
        if r.k_end < motion_end {
            return Err(format(format!(
                "reference.k_end = {} ends before the motion's last step {motion_end}",
                r.k_end
            )));
        }
        if r.k_end + 1 > MAX_FLIGHT_ROWS {
            return Err(format(format!(
                "reference.k_end = {}: the flight would be {} steps, more than the {MAX_FLIGHT_ROWS} a flight may have",
                r.k_end,
                r.k_end + 1
            )));
        }
        if r.digest() != doc.digests.reference {
            return Err(format(
                "reference does not match digests.reference: its segments, knots or columns were edited".into(),
            ));
        }
        if let Some(why) = r.disagreement() {
            return Err(format(why));
        }
        Ok(doc)
    }

    /// The scenario embedded in the document, validated like a file.
    ///
    /// (Its `reference.dt` must be the scenario's `sim.dt`.)
    ///
    /// A plan written before `sim.scheme` existed was flown by RK4: its
    /// scenario, which names no scheme, gets `rk4` back (not today's
    /// default), so that it is flown again as it was validated.
    pub fn scenario(&self, origin: &str) -> Result<Scenario, DocumentError> {
        let mut scn =
            Scenario::from_toml_str(&self.scenario_toml, &format!("{origin} (scenario_toml)"))?;
        let names_scheme = toml::from_str::<toml::Table>(&self.scenario_toml)
            .ok()
            .and_then(|t| t.get("sim")?.get("scheme").cloned())
            .is_some();
        if !names_scheme {
            scn.sim.scheme = crate::params::Scheme::Rk4;
        }
        self.fits(&scn, origin)?;
        Ok(scn)
    }

    /// Checks that the reference can be flown in `scn`'s world: the same
    /// step (`reference.dt` = `sim.dt`), starting at its start pose, every
    /// knot and segment end inside its operational limits.
    pub fn fits(&self, scn: &Scenario, origin: &str) -> Result<(), DocumentError> {
        let err = |message: String| DocumentError::Format {
            origin: origin.to_string(),
            message,
        };
        let r = &self.reference;
        if r.dt != scn.sim.dt {
            return Err(err(format!(
                "reference.dt = {} differs from the scenario's sim.dt = {}",
                num(r.dt),
                num(scn.sim.dt)
            )));
        }
        let start = scn.start.config();
        let firsts = r
            .segments
            .first()
            .map(|s| s.from)
            .into_iter()
            .chain(r.knots.first().map(|k| k.q));
        for q in firsts {
            let same = (q[0] - start[0]).abs() < 1e-9
                && (q[1] - start[1]).abs() < 1e-9
                && crate::angles::wrap_angle(q[2] - start[2]).abs() < 1e-9;
            if !same {
                return Err(err(format!(
                    "the reference starts at ({}, {}, {}), not at the scenario's start ({}, {}, {})",
                    num(q[0]),
                    num(q[1]),
                    num(q[2]),
                    num(start[0]),
                    num(start[1]),
                    num(start[2])
                )));
            }
        }
        let l = scn.scene.limits;
        let inside =
            |q: [f64; 3]| (l.x[0]..=l.x[1]).contains(&q[0]) && (l.z[0]..=l.z[1]).contains(&q[1]);
        let points = r
            .segments
            .iter()
            .map(|s| s.to())
            .chain(r.knots.iter().map(|k| k.q));
        if let Some(q) = points.into_iter().find(|q| !inside(*q)) {
            return Err(err(format!(
                "the reference passes ({}, {}), outside the scenario's limits x {:?}, z {:?}",
                num(q[0]),
                num(q[1]),
                l.x,
                l.z
            )));
        }
        Ok(())
    }
}

/// A smooth reference's knots are at least two, at strictly increasing steps
/// from 0, finite, and at rest at both ends.
fn check_knots(knots: &[Knot]) -> Result<(), String> {
    if knots.len() < 2 {
        return Err(format!(
            "reference.knots: a smooth reference needs at least two knots, got {}",
            knots.len()
        ));
    }
    if knots[0].k != 0 {
        return Err(format!(
            "reference.knots[0].k = {} must be 0 (the flight starts there)",
            knots[0].k
        ));
    }
    for (i, kn) in knots.iter().enumerate() {
        if i > 0 && kn.k <= knots[i - 1].k {
            return Err(format!(
                "reference.knots[{i}].k = {} is not after the knot before ({})",
                kn.k,
                knots[i - 1].k
            ));
        }
        if let Some(x) =
            kn.q.iter()
                .chain(&kn.v)
                .chain(&kn.a)
                .find(|x| !x.is_finite())
        {
            return Err(format!(
                "reference.knots[{i}]: every value must be finite, got {x}"
            ));
        }
    }
    for (i, kn) in [(0, &knots[0]), (knots.len() - 1, &knots[knots.len() - 1])] {
        if kn.v != [0.0; 3] || kn.a != [0.0; 3] {
            return Err(format!(
                "reference.knots[{i}]: the first and last knots must be at rest (v = a = 0)"
            ));
        }
    }
    Ok(())
}
