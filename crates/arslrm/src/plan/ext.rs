//! The planner's public extension points, after OMPL's split of a planning
//! problem: a [`StateValidity`] (OMPL's StateValidityChecker), a
//! [`MotionValidator`], an [`Objective`] (OptimizationObjective) and a
//! [`Termination`] (PlannerTerminationCondition). A [`Strength`] bundles
//! them under a name; [`plan_with`](super::plan_with) runs the planner's
//! RRT* (Algorithm 1) with it, through the same search as the built-in
//! strengths ([`PlannerKind`](super::PlannerKind)).
//!
//! What a validator needs is public: the edge it checks ([`Segment`], a
//! rest-to-rest minimum-jerk motion from a node's arrival step), the smooth
//! trajectory it checks in pieces ([`SmoothReference`]), and for a
//! closed-loop check the simulator ([`Simulator::run`](crate::sim::Simulator::run)
//! flies a [`SegmentRef`](crate::trajectory::SegmentRef) or a smooth
//! reference from a [`SimState`]), disturbed by any
//! [`Disturbance`](crate::sim::Disturbance)
//! ([`Simulator::with_disturbance`](crate::sim::Simulator::with_disturbance)).

use super::rrt_star::Progress;
use crate::cost::{CostModel, EdgeCost};
use crate::params::VehicleParams;
use crate::scene::Scene;
use crate::sim::SimState;
use crate::trajectory::spline::Quintic;
use crate::trajectory::{Segment, SmoothReference};

/// Whether a configuration is valid: what the search checks on every
/// steered sample before it looks for a parent (Algorithm 1's state check).
pub trait StateValidity: Sync {
    /// True when the configuration `q = (x, z, q7)` (`q7` in `(-π, π]`) is
    /// valid.
    fn is_valid(&self, q: &[f64; 3]) -> bool;
}

/// The built-in state validity: the level footprint (pitch 0) at `q` keeps
/// the scene's safety margin and the operational limits (every built-in
/// strength uses it).
#[derive(Clone, Copy, Debug)]
pub struct LevelPose<'a> {
    /// Vehicle geometry.
    pub params: &'a VehicleParams,
    /// Scene to check against.
    pub scene: &'a Scene,
}

impl<'a> LevelPose<'a> {
    /// The check in `world`'s scene with its vehicle.
    pub fn of_world(world: &'a crate::World) -> Self {
        Self {
            params: &world.model.params,
            scene: &world.scene,
        }
    }
}

impl StateValidity for LevelPose<'_> {
    fn is_valid(&self, q: &[f64; 3]) -> bool {
        super::edge::level_pose_valid(self.params, self.scene, q)
    }
}

/// Decides whether tree edges are valid, and what a node remembers (OMPL's
/// motion validator; Algorithm 1's COLLISIONFREE).
///
/// Each node keeps the validator's [`Data`](MotionValidator::Data) at its
/// arrival (for a closed-loop validator, the simulator state there), and an
/// edge is checked from its parent's data, so the check of an edge may see
/// the whole path from the root. The search checks the candidate edges of
/// different samples on several threads at once.
pub trait MotionValidator: Sync {
    /// What each node keeps (`()` for a geometric check, the simulator
    /// state for a closed-loop one).
    type Data: Clone + Send + Sync + std::fmt::Debug;
    /// True when a node's data depends on its path (a flight): a rewire then
    /// re-validates the rewired node's whole subtree. False when it does
    /// not (a geometric check): only the new edge is checked.
    const PATH_DEPENDENT: bool;
    /// Validates the edge `seg` leaving a node with data `parent`; returns
    /// the child's data, or `None` when the edge is invalid. `seg.k0` is the
    /// parent's arrival step.
    fn check_edge(&self, parent: &Self::Data, seg: &Segment) -> Option<Self::Data>;
    /// Validates holding the end of `seg` for `steps` more steps from `at`
    /// (the inspection hover at a goal, `sim.hold_s`); returns the data at
    /// the end.
    fn check_hold(&self, at: &Self::Data, seg: &Segment, steps: u64) -> Option<Self::Data>;
    /// Validates the smooth reference `r` over steps `k0 ..= k1` from the
    /// data `from` at step `k0` (a piece of a smoothed path, or its goal
    /// hover, when `planner.smooth` is on); returns the data at `k1`.
    fn check_span(
        &self,
        from: &Self::Data,
        r: &SmoothReference,
        k0: u64,
        k1: u64,
    ) -> Option<Self::Data>;
    /// The simulator state a node's data holds, if any: the plan reports
    /// the one at the end of its goal hover ([`PlanResult::validated_end`](super::PlanResult::validated_end)).
    fn flown_state(_data: &Self::Data) -> Option<SimState> {
        None
    }
}

/// The cost of an edge (OMPL's optimization objective): what RRT*
/// minimises along the path. The built-in one is [`CostModel`], the paper's
/// `CF` (Fig. 10). Prices must not be negative. An edge's timing (its
/// steps) is the planner's, from its speed limits, whatever the objective.
pub trait Objective: Sync {
    /// The price of the rest-to-rest edge `seg`.
    fn price_edge(&self, seg: &Segment) -> EdgeCost;
    /// A lower bound on `price_edge(seg).total`, never above it: the search
    /// skips pricing candidates this already rules out. The default, 0, is
    /// always right (and rules nothing out).
    fn price_lower_bound(&self, _seg: &Segment) -> f64 {
        0.0
    }
    /// The price of a piece of a smooth trajectory (`planner.smooth`).
    fn price_piece(&self, piece: &Quintic) -> EdgeCost;
}

impl Objective for CostModel {
    fn price_edge(&self, seg: &Segment) -> EdgeCost {
        self.price(seg.from[2], &seg.delta, seg.n)
    }
    fn price_lower_bound(&self, seg: &Segment) -> f64 {
        self.lower_bound(&seg.delta, seg.n)
    }
    fn price_piece(&self, piece: &Quintic) -> EdgeCost {
        self.price_quintic(piece)
    }
}

/// When to stop searching (OMPL's PlannerTerminationCondition), besides the
/// built-in stops (`planner.iterations`, `planner.time_limit_s`, the
/// cancel flag of [`Hooks`](super::Hooks)): asked before every round of the
/// search (a batch of samples) with its progress.
pub trait Termination: Sync {
    /// True to stop now ([`StopReason::Terminated`](super::StopReason::Terminated)).
    fn should_stop(&self, progress: &Progress) -> bool;
}

impl<F: Fn(&Progress) -> bool + Sync> Termination for F {
    fn should_stop(&self, progress: &Progress) -> bool {
        self(progress)
    }
}

/// A planner strength: a name and the checks and objective the search uses.
pub struct Strength<'a, M: MotionValidator> {
    /// What the plan is labelled ([`PlanResult::strength`](super::PlanResult::strength));
    /// not a built-in's name.
    pub name: String,
    /// Checked on every steered sample.
    pub state_validity: &'a dyn StateValidity,
    /// Checks the edges, the goal hovers and the smooth trajectory.
    pub motion_validator: M,
    /// The validator's data at the start (the root of the tree), e.g.
    /// [`World::start_state`](crate::World::start_state).
    pub root: M::Data,
    /// The cost of the edges.
    pub objective: &'a dyn Objective,
    /// An extra stop, if any.
    pub termination: Option<&'a dyn Termination>,
}

/// Any [`MotionValidator`] as the search's edge validator: ADD checks a
/// batch one sample's candidates after another (later ones speculatively on
/// idle threads). A path-dependent validator is taken for a flight, far
/// dearer than pricing an edge: every candidate is priced up front.
pub(crate) struct Motion<'v, M>(pub(crate) &'v M);

impl<M: MotionValidator> super::edge::EdgeValidator for Motion<'_, M> {
    const PRICE_ALL: bool = M::PATH_DEPENDENT;
}

impl<M: MotionValidator> MotionValidator for Motion<'_, M> {
    type Data = M::Data;
    const PATH_DEPENDENT: bool = M::PATH_DEPENDENT;

    fn check_edge(&self, parent: &M::Data, seg: &Segment) -> Option<M::Data> {
        self.0.check_edge(parent, seg)
    }
    fn check_hold(&self, at: &M::Data, seg: &Segment, steps: u64) -> Option<M::Data> {
        self.0.check_hold(at, seg, steps)
    }
    fn check_span(&self, from: &M::Data, r: &SmoothReference, k0: u64, k1: u64) -> Option<M::Data> {
        self.0.check_span(from, r, k0, k1)
    }
    fn flown_state(data: &M::Data) -> Option<SimState> {
        M::flown_state(data)
    }
}
