//! The motion planner (section 4): one RRT* (`rrt_star`, Algorithm 1)
//! with a pluggable edge validator (`edge.rs`, after OMPL's motion
//! validator) in four strengths ([`PlannerKind`]: the paper's three and MP-ARM-RADA), the cost model
//! ([`CostModel`], Fig. 10), path simplification (`simplify.rs`), the smooth
//! trajectory through the path (`smooth.rs`, `planner.smooth`) and the
//! execution of a plan in the world with aerodynamics ([`Execution`],
//! [`execute_plan`]).
//!
//! | planner | edges checked by |
//! |---|---|
//! | MP-ARM | geometric interpolation |
//! | MP-ARM-DA | closed-loop simulation, no aerodynamics, root to candidate |
//! | MP-ARM-ADA | closed-loop simulation with the aerodynamic block, root to candidate |
//!
//! A strength of one's own needs no change here (after OMPL's split): a
//! [`StateValidity`] for the steered samples (the built-in [`LevelPose`]),
//! a [`MotionValidator`] for the edges, goal hovers and smooth pieces, an
//! [`Objective`] for the edges' cost (the built-in [`CostModel`]) and,
//! optionally, a [`Termination`], bundled as a [`Strength`] and planned
//! with [`plan_with`]: the same search as the built-ins, which [`plan`]
//! runs with the same parts. `examples/side_wind.rs` writes one.

pub(crate) mod batch;
pub(crate) mod edge;
pub(crate) mod execute;
pub(crate) mod ext;
pub(crate) mod rrt_star;
mod simplify;
pub(crate) mod smooth;
#[cfg(test)]
mod tests;

pub use crate::cost::{CostModel, EdgeCost};
pub use execute::{
    execute_plan, verdict, Crash, CrashKind, Divergence, Execution, ViolationReport,
};
pub use ext::{LevelPose, MotionValidator, Objective, StateValidity, Strength, Termination};
pub use rrt_star::{CostSample, Hooks, Progress, StopReason};
pub use smooth::{PeaksDoc, SmoothingReport};

use crate::aero::NoAero;
use crate::error::FieldError;
use crate::geometry::Footprint;
use crate::params::PlannerConfig;
use crate::scenario::Goal;
use crate::sim::{SimError, SimState};
use crate::trajectory::{PathReference, PlanReference};
use crate::uncertainty::{ensemble_worlds, Ensemble};
use crate::world::World;
use edge::{ClosedLoop, EdgeValidator, Geometric};
use ext::Motion;
use rrt_star::{search, SearchSpace, Tree};

/// MP-ARM's state check (Algorithm 1's state validity): the level footprint
/// (pitch 0) at `q = (x, z, q7)` keeps the safety margin and the limits. For
/// peers that plan on this project's problem (an OMPL state validity checker).
pub fn geometric_state_valid(scn: &crate::scenario::Scenario, q: [f64; 3]) -> bool {
    edge::level_pose_valid(&scn.vehicle, &scn.scene, &q)
}

/// MP-ARM's edge check (Algorithm 1's COLLISIONFREE for MP-ARM, the
/// `Geometric` edge validator): the level footprint at every pose of the
/// straight edge from `a` to `b` (`(x, z, q7)`, the arm the short way)
/// keeps the margin and the limits, certified from the poses it checks by
/// their clearance budgets, exactly as the planner checks its edges.
/// For peers (an OMPL motion validator).
pub fn geometric_edge_valid(scn: &crate::scenario::Scenario, a: [f64; 3], b: [f64; 3]) -> bool {
    let v = Geometric {
        params: &scn.vehicle,
        scene: &scn.scene,
        resolution: scn.planner.resolution,
    };
    let from = [a[0], a[1], crate::angles::wrap_angle(a[2])];
    let seg = crate::trajectory::Segment {
        k0: 0,
        n: 0,
        from,
        delta: crate::trajectory::delta(&from, &b),
    };
    v.check_edge(&(), &seg).is_some()
}

/// Which planner: one RRT* with four strengths of edge validation (the paper's three, and MP-ARM-RADA).
///
/// ```
/// use arslrm::PlannerKind;
/// let k: PlannerKind = "ada".parse().unwrap();
/// assert_eq!(k, PlannerKind::Ada);
/// assert_eq!(k.name(), "mp-arm-ada");
/// assert!("foo".parse::<PlannerKind>().is_err());
/// ```
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub enum PlannerKind {
    /// MP-ARM: geometric edges.
    #[serde(rename = "mp-arm")]
    MpArm,
    /// MP-ARM-DA: closed-loop edges without aerodynamics.
    #[serde(rename = "mp-arm-da")]
    Da,
    /// MP-ARM-ADA: closed-loop edges with aerodynamics.
    #[serde(rename = "mp-arm-ada")]
    Ada,
    /// MP-ARM-RADA (beyond the paper): closed-loop edges with aerodynamics,
    /// flown in the nominal world and an ensemble of perturbed worlds.
    #[serde(rename = "mp-arm-rada")]
    Rada,
}

impl PlannerKind {
    /// Every planner strength, weakest first.
    pub const ALL: [PlannerKind; 4] = [
        PlannerKind::MpArm,
        PlannerKind::Da,
        PlannerKind::Ada,
        PlannerKind::Rada,
    ];

    /// The paper's three planners.
    pub const PAPER: [PlannerKind; 3] = [PlannerKind::MpArm, PlannerKind::Da, PlannerKind::Ada];

    /// The paper's name in lower case (`mp-arm`, `mp-arm-da`, `mp-arm-ada`; `mp-arm-rada`):
    /// what `plan.json`, reports and output directories use.
    pub fn name(self) -> &'static str {
        match self {
            PlannerKind::MpArm => "mp-arm",
            PlannerKind::Da => "mp-arm-da",
            PlannerKind::Ada => "mp-arm-ada",
            PlannerKind::Rada => "mp-arm-rada",
        }
    }

    /// The short name the CLI and Python take (`mp-arm`, `da`, `ada`, `rada`).
    pub fn short_name(self) -> &'static str {
        match self {
            PlannerKind::MpArm => "mp-arm",
            PlannerKind::Da => "da",
            PlannerKind::Ada => "ada",
            PlannerKind::Rada => "rada",
        }
    }

    /// Whether its search reads τ (the world's τ-map): MP-ARM-ADA and
    /// MP-ARM-RADA. The others plan while the map is built.
    pub fn reads_tau(self) -> bool {
        match self {
            PlannerKind::MpArm | PlannerKind::Da => false,
            PlannerKind::Ada | PlannerKind::Rada => true,
        }
    }

    /// What validates its edges, in a few words.
    pub fn description(self) -> &'static str {
        match self {
            PlannerKind::MpArm => "geometric edge checks",
            PlannerKind::Da => "closed-loop edge checks, no aerodynamics",
            PlannerKind::Ada => "closed-loop edge checks with aerodynamics",
            PlannerKind::Rada => {
                "closed-loop edge checks with aerodynamics in an ensemble of perturbed worlds"
            }
        }
    }

    /// Colours of its (planned, executed) paths, after the paper's figures:
    /// blue MP-ARM, green MP-ARM-DA, orange MP-ARM-ADA.
    pub fn colours(self) -> (&'static str, &'static str) {
        match self {
            PlannerKind::MpArm => ("#8fb8e8", "#1f4e9c"),
            PlannerKind::Da => ("#9fd8a0", "#1e7b34"),
            PlannerKind::Ada => ("#f6c08a", "#c25e00"),
            PlannerKind::Rada => ("#d2b0ea", "#6a1b9a"),
        }
    }
}

impl std::fmt::Display for PlannerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A planner name that is not one of [`PlannerKind::ALL`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown planner `{0}`: expected mp-arm, da (mp-arm-da), ada (mp-arm-ada) or rada (mp-arm-rada)")]
pub struct UnknownPlanner(pub String);

impl std::str::FromStr for PlannerKind {
    type Err = UnknownPlanner;

    /// The short or the full name, in any case (`_` for `-` too).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let k = s.trim().to_ascii_lowercase().replace('_', "-");
        PlannerKind::ALL
            .into_iter()
            .find(|p| k == p.name() || k == p.short_name() || k == p.name().replace('-', ""))
            .ok_or_else(|| UnknownPlanner(s.to_string()))
    }
}

/// Errors that stop planning before it starts.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The start configuration collides or leaves the limits.
    #[error("start: the start pose is in collision or outside the limits")]
    InvalidStart,
    /// Simulator assembly failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Bad planner configuration (the field is `planner.…`).
    #[error(transparent)]
    Config(#[from] FieldError),
}

/// How a planning run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanStatus {
    /// A path reaching the goal region was found.
    Solved,
    /// No node reached the goal region with a valid inspection hover.
    NoSolution,
}

/// The result of a planning run.
#[derive(Clone, Debug)]
pub struct PlanResult {
    /// The built-in planner used; `None` for a strength of one's own
    /// ([`plan_with`]).
    pub planner: Option<PlannerKind>,
    /// The strength's name: the built-in planner's ([`PlannerKind::name`]),
    /// or that of the [`Strength`] planned with.
    pub strength: String,
    /// Seed used.
    pub seed: u64,
    /// Solved or not.
    pub status: PlanStatus,
    /// Why the search stopped.
    pub stop: StopReason,
    /// Iterations run.
    pub iterations: usize,
    /// Tree size.
    pub nodes: usize,
    /// Wall-clock planning time \[s\].
    pub time_s: f64,
    /// Cost (`CF`) of what the plan flies, infinite without a solution.
    pub cost: f64,
    /// Cost of the tree's best path before shortcutting.
    pub cost_tree: f64,
    /// Shortcuts applied to the tree's best path.
    pub shortcuts: usize,
    /// UAV energy of what the plan flies \[J\].
    pub e_uav: f64,
    /// Arm energy of what the plan flies \[J\].
    pub e_arm: f64,
    /// Arm joint travel `∫|ω| dt` of what the plan flies \[rad\].
    pub arm_travel: f64,
    /// Best cost over time.
    pub history: Vec<CostSample>,
    /// Configurations `(x, z, q7)` of the path's nodes, root first.
    pub waypoints: Vec<[f64; 3]>,
    /// What the plan flies, exactly as validated: the smooth trajectory when
    /// `planner.smooth` gave one, else the path's rest-to-rest edges.
    pub reference: PlanReference,
    /// The path's rest-to-rest minimum-jerk edges, as the search validated
    /// them (the paper's reference; the same as `reference` when that is
    /// rest-to-rest).
    pub edges: PathReference,
    /// Last step to fly: end of the motion plus the inspection hover.
    pub k_end: u64,
    /// Edge validations run, speculative ones by idle threads included (varies with the thread schedule; the plan does not).
    pub validations: u64,
    /// Rewires applied / refused.
    pub rewires: (u64, u64),
    /// For closed-loop planners: the simulator state the validation reached at
    /// the end of the goal hover (what executing the plan in the validated
    /// world must reproduce bit for bit).
    pub validated_end: Option<SimState>,
    /// Tree edges `(parent q, child q)` for plotting.
    pub tree_edges: Vec<([f64; 3], [f64; 3])>,
    /// What smoothing did (None when `planner.smooth` is off or unsolved).
    pub smoothing: Option<SmoothingReport>,
    /// When the plan flies a smooth trajectory: the figures of its
    /// rest-to-rest edges, the paper's reference ([`PlanResult::rest_to_rest`]).
    pub rest_to_rest: Option<RestToRest>,
}

/// The figures of a path's rest-to-rest edges, kept beside a smooth
/// trajectory that replaced them.
#[derive(Clone, Debug, PartialEq)]
pub struct RestToRest {
    /// Cost `CF`.
    pub cost: f64,
    /// UAV energy \[J\].
    pub e_uav: f64,
    /// Arm energy \[J\].
    pub e_arm: f64,
    /// Arm joint travel \[rad\].
    pub arm_travel: f64,
    /// Last step to fly (motion and inspection hover).
    pub k_end: u64,
    /// The validated end of the goal hover (closed-loop planners).
    pub validated_end: Option<SimState>,
    /// Planning time without smoothing \[s\].
    pub time_s: f64,
}

impl PlanResult {
    /// The same plan flying its rest-to-rest edges (the paper's reference):
    /// itself when it already does.
    pub fn rest_to_rest(&self) -> PlanResult {
        let mut p = self.clone();
        if let Some(r) = self.rest_to_rest.clone() {
            p.reference = PlanReference::RestToRest(self.edges.clone());
            p.cost = r.cost;
            p.e_uav = r.e_uav;
            p.e_arm = r.e_arm;
            p.arm_travel = r.arm_travel;
            p.k_end = r.k_end;
            p.validated_end = r.validated_end;
            p.time_s = r.time_s;
            p.rest_to_rest = None;
            p.smoothing = None;
        }
        p
    }
}

/// Plans in `world` towards `goal` with `cfg` and planner `kind`.
pub fn plan(
    world: &World,
    goal: Goal,
    cfg: &PlannerConfig,
    kind: PlannerKind,
    hooks: &Hooks<'_>,
) -> Result<PlanResult, PlanError> {
    let setup = Setup::new(world, cfg)?;
    let params = &world.model.params;
    let level = LevelPose::of_world(world);
    let space = setup.space(world, goal, &level, &setup.cost, None);
    let label = Label {
        planner: Some(kind),
        strength: kind.name().to_string(),
        // MP-ARM-RADA's worlds keep a buffer beyond the margin: its knots keep it too.
        buffer: match kind {
            PlannerKind::Rada => cfg.ensemble.buffer.max(cfg.ensemble.nominal_buffer),
            _ => 0.0,
        },
    };
    let t0 = std::time::Instant::now();
    let result = match kind {
        PlannerKind::MpArm => {
            let v = Geometric {
                params,
                scene: &world.scene,
                resolution: cfg.resolution,
            };
            let tree = search(&space, cfg, &v, setup.start, (), hooks);
            finish(&space, &v, label, cfg, setup.lim, tree)
        }
        PlannerKind::Da => {
            let v = ClosedLoop {
                sim: world.simulator(&NoAero)?,
            };
            let tree = search(&space, cfg, &v, setup.start, world.start_state(), hooks);
            finish(&space, &v, label, cfg, setup.lim, tree)
        }
        PlannerKind::Ada => {
            let v = ClosedLoop {
                sim: world.simulator(&world.tau)?,
            };
            let tree = search(&space, cfg, &v, setup.start, world.start_state(), hooks);
            finish(&space, &v, label, cfg, setup.lim, tree)
        }
        PlannerKind::Rada => {
            let worlds =
                ensemble_worlds(world, cfg.seed, cfg.ensemble.members, cfg.ensemble.corners);
            let members_scene = world.scene.tightened(cfg.ensemble.buffer);
            let nominal_scene = world.scene.tightened(cfg.ensemble.nominal_buffer);
            let nominal = world.simulator_in(&nominal_scene, &world.tau)?;
            let v = Ensemble::new(nominal, &worlds, &members_scene);
            let root = v.root(world);
            let tree = search(&space, cfg, &v, setup.start, root, hooks);
            // The nominal member is what the execution flies.
            finish(&space, &v, label, cfg, setup.lim, tree)
        }
    };
    Ok(timed(t0, result))
}

/// Plans in `world` towards `goal` with `cfg` and a [`Strength`] of one's
/// own: the same RRT* as [`plan`], with the strength's state validity,
/// motion validator, objective and termination. The result is labelled
/// with the strength's name ([`PlanResult::strength`]; its
/// [`PlanResult::planner`] is `None`).
pub fn plan_with<M: MotionValidator>(
    world: &World,
    goal: Goal,
    cfg: &PlannerConfig,
    strength: &Strength<'_, M>,
    hooks: &Hooks<'_>,
) -> Result<PlanResult, PlanError> {
    let setup = Setup::new(world, cfg)?;
    let space = setup.space(
        world,
        goal,
        strength.state_validity,
        strength.objective,
        strength.termination,
    );
    let label = Label {
        planner: None,
        strength: strength.name.clone(),
        buffer: 0.0,
    };
    let t0 = std::time::Instant::now();
    let v = Motion(&strength.motion_validator);
    let tree = search(&space, cfg, &v, setup.start, strength.root.clone(), hooks);
    let result = finish(&space, &v, label, cfg, setup.lim, tree);
    Ok(timed(t0, result))
}

/// What every strength's search starts from: the configuration checked,
/// the start valid, the timing and the smoothing limits.
struct Setup {
    /// The start configuration `(x, z, q7)`.
    start: [f64; 3],
    /// The built-in cost model (the edges' timing).
    cost: crate::cost::CostModel,
    /// Steps of the inspection hover.
    hold_steps: u64,
    /// The smooth trajectory's limits (`planner.smooth`).
    lim: Option<smooth::Limits>,
}

impl Setup {
    fn new(world: &World, cfg: &PlannerConfig) -> Result<Self, PlanError> {
        cfg.validate().map_err(|e| e.within("planner"))?;
        if world
            .scene
            .is_collision(&Footprint::new(&world.model.params, &world.start.q()))
        {
            return Err(PlanError::InvalidStart);
        }
        let probe = world.simulator(&NoAero)?;
        let dt = world.sim.dt;
        Ok(Self {
            start: world.start.config(),
            cost: crate::cost::CostModel::new(&world.model, cfg, dt, probe.ctrl_every()),
            hold_steps: (world.sim.hold_s / dt).round() as u64,
            lim: cfg
                .smooth
                .then(|| smooth::limits(&world.model, &world.controller, cfg)),
        })
    }

    fn space<'a>(
        &self,
        world: &'a World,
        goal: Goal,
        valid: &'a dyn StateValidity,
        objective: &'a dyn Objective,
        termination: Option<&'a dyn Termination>,
    ) -> SearchSpace<'a> {
        SearchSpace {
            params: &world.model.params,
            scene: &world.scene,
            cost: self.cost,
            valid,
            objective,
            termination,
            goal,
            hold_steps: self.hold_steps,
        }
    }
}

/// What a plan is labelled, and what its strength's smoothing keeps.
struct Label {
    planner: Option<PlannerKind>,
    strength: String,
    /// Room the validator keeps beyond the margin (the smooth trajectory's
    /// knots keep it too).
    buffer: f64,
}

/// The result with its planning time, measured from `t0`.
fn timed(t0: std::time::Instant, result: PlanResult) -> PlanResult {
    let time_s = t0.elapsed().as_secs_f64();
    let smoothing_s = result.smoothing.as_ref().map_or(0.0, |s| s.time_s);
    let mut result = PlanResult { time_s, ..result };
    if let Some(r) = &mut result.rest_to_rest {
        r.time_s = time_s - smoothing_s;
    }
    result
}

fn finish<V: EdgeValidator>(
    space: &SearchSpace<'_>,
    v: &V,
    label: Label,
    cfg: &PlannerConfig,
    lim: Option<smooth::Limits>,
    tree: Tree<V::Data>,
) -> PlanResult {
    let dt = space.cost.dt();
    let tree_edges = tree
        .nodes
        .iter()
        .skip(1)
        .map(|n| (tree.nodes[n.parent].q, n.q))
        .collect();
    let mut out = PlanResult {
        planner: label.planner,
        strength: label.strength,
        seed: cfg.seed,
        status: PlanStatus::NoSolution,
        stop: tree.stop,
        iterations: tree.iterations,
        nodes: tree.nodes.len(),
        time_s: 0.0,
        cost: f64::INFINITY,
        cost_tree: f64::INFINITY,
        shortcuts: 0,
        e_uav: 0.0,
        e_arm: 0.0,
        arm_travel: 0.0,
        history: tree.history.clone(),
        waypoints: Vec::new(),
        reference: PlanReference::RestToRest(PathReference {
            dt,
            segments: Vec::new(),
        }),
        edges: PathReference {
            dt,
            segments: Vec::new(),
        },
        k_end: 0,
        validations: tree.validations,
        rewires: (tree.rewires, tree.rewires_refused),
        validated_end: None,
        tree_edges,
        smoothing: None,
        rest_to_rest: None,
    };
    let Some(b) = tree.best else {
        return out;
    };
    let Some(hold) = tree.nodes[b].goal_hold.clone() else {
        return out;
    };
    let path: Vec<_> = tree
        .path_to(b)
        .iter()
        .map(|&i| tree.nodes[i].clone())
        .collect();
    out.cost_tree = tree.nodes[b].cost;
    let (path, hold, applied) =
        simplify::shortcut(space, v, path, hold, cfg.shortcut_attempts, cfg.seed);
    let last = &path[path.len() - 1];
    out.status = PlanStatus::Solved;
    out.cost = last.cost;
    out.shortcuts = applied;
    out.e_uav = path.iter().map(|n| n.edge.e_uav).sum();
    out.e_arm = path.iter().map(|n| n.edge.e_arm).sum();
    out.arm_travel = path.iter().map(|n| n.edge.travel).sum();
    out.waypoints = path.iter().map(|n| n.q).collect();
    out.edges.segments = path.iter().skip(1).map(|n| n.seg).collect();
    out.reference = PlanReference::RestToRest(out.edges.clone());
    out.k_end = last.arrival() + space.hold_steps;
    out.validated_end = V::flown_state(&hold);
    let Some(lim) = lim else {
        return out;
    };
    // The smooth trajectory through the path, validated from the root.
    let deltas: Vec<[f64; 3]> = path.iter().skip(1).map(|n| n.seg.delta).collect();
    let (smoothed, mut report) = smooth::smooth(
        space,
        v,
        &path[0].data,
        &out.waypoints,
        &deltas,
        &lim,
        label.buffer,
    );
    match smoothed {
        Some(s) if s.cost.total < out.cost => {
            out.rest_to_rest = Some(RestToRest {
                cost: out.cost,
                e_uav: out.e_uav,
                e_arm: out.e_arm,
                arm_travel: out.arm_travel,
                k_end: out.k_end,
                validated_end: out.validated_end,
                time_s: 0.0,
            });
            out.cost = s.cost.total;
            out.e_uav = s.cost.e_uav;
            out.e_arm = s.cost.e_arm;
            out.arm_travel = s.cost.travel;
            out.k_end = s.reference.k_end() + space.hold_steps;
            out.validated_end = V::flown_state(&s.end);
            out.reference = PlanReference::Smooth(s.reference);
            report.applied = true;
        }
        Some(s) => {
            report.reason = Some(format!(
                "the smooth trajectory (cost {:.2}) is not cheaper than the rest-to-rest edges ({:.2})",
                s.cost.total, out.cost
            ));
        }
        None => {}
    }
    out.smoothing = Some(report);
    out
}
