//! RRT* (Algorithm 1) over `(q1, q3, q7)` with a pluggable edge validator.
//!
//! * SAMPLE: uniform in the operational limits and the arm circle, or (with
//!   probability `goal_bias`) a goal pose: the end effector on the viewing
//!   point, the arm at a random angle. ChaCha8 seeded by `seed`: portable.
//! * NEAREST / NEAR: a uniform grid of cells on `(x, z, w·q7)`, periodic in
//!   the arm angle, searched cell box by growing box (exact: the same nodes
//!   and order as a brute-force search). NEAR takes the `k = k_rrt ln n`
//!   nearest nodes (k-nearest RRT*).
//! * STEER: at most `step_xz` of UAV motion and `step_arm` of arm rotation.
//! * Samples are processed in batches of `batch` (default 32): drawn in RNG
//!   order, then NEAREST/STEER/NEAR and the parent search run in parallel
//!   against the tree as it was before the batch, and the new nodes are
//!   inserted in sample order (batch RRT*: samples of one batch do not see
//!   each other). Rounds start small ([`round_size`]): closed-loop
//!   validators draw 1, 2, 4, … samples (their lanes want full rounds);
//!   path-independent ones (MP-ARM's geometric check) keep a round within
//!   1/16 of the tree, so that the young tree grows nearly as a sequential
//!   RRT*'s does (MP-ARM's first solution on the bridge at a median sample
//!   399.5 over seeds 1-20, against 352.5 one sample per round and 539.5
//!   with 1, 2, 4, …; `docs/planners.md`).
//! * ADD: near nodes sorted by the cost through them; the first valid one in
//!   that order becomes the parent (idle threads, and for the closed-loop
//!   validators idle lanes, may check later candidates speculatively; the
//!   choice is the same). Closed-loop validators check the whole batch at
//!   once, the flights of different samples side by side (`plan::batch`).
//! * REWIRE: near nodes that get cheaper through a new node. With a
//!   path-dependent validator the whole subtree's flight changes, so the new
//!   edge *and every edge and goal hover below it* are re-simulated (level by
//!   level, one depth of every candidate's subtree at once); a rewire whose subtree is larger than `rewire_subtree_max`,
//!   or any of whose re-simulations fails, is refused, and so is one that an
//!   earlier rewire of the same batch made stale. Candidates are validated in
//!   parallel and applied in a fixed order. A path-independent validator
//!   checks only the new edge, and a sample's candidates do not change when
//!   the batch is inserted: ADD's parallel pass finds and checks them.
//! * The tree depends on the seed and `batch`, never on the thread count.
//! * TRAJECTORY: the cheapest node whose end effector is within the goal
//!   tolerance and whose inspection hover (`sim.hold_s`) was validated.

use super::batch::BatchJob;
use super::edge::EdgeValidator;
use super::ext::{Objective, StateValidity, Termination};
use crate::angles::wrap_angle;
use crate::cost::{CostModel, EdgeCost};
use crate::geometry::end_effector;
use crate::math;
use crate::params::{PlannerConfig, VehicleParams};
use crate::scenario::Goal;
use crate::scene::Scene;
use crate::trajectory::{delta as edge_delta, Segment};
use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

mod index;
mod rewire;

pub(crate) use index::Rng;
use index::{sample, state_valid, steer, Index};
use rewire::{Fresh, Inserted, Prechecked, PrecheckedRewire};

const NO_PARENT: usize = usize::MAX;

/// A tree node.
#[derive(Clone, Debug)]
pub(crate) struct Node<D> {
    /// Configuration `(x, z, q7)`, `q7` in `(-π, π]`.
    pub(crate) q: [f64; 3],
    /// Parent index (`usize::MAX` for the root).
    pub(crate) parent: usize,
    /// Edge from the parent (its `k0` is the parent's arrival step).
    pub(crate) seg: Segment,
    /// Price of that edge.
    pub(crate) edge: EdgeCost,
    /// Cost from the root.
    pub(crate) cost: f64,
    /// Validator data at arrival (simulator state for closed-loop validators).
    pub(crate) data: D,
    /// Children indices.
    pub(crate) children: Vec<usize>,
    /// Validator data at the end of the goal hover, for goal nodes.
    pub(crate) goal_hold: Option<D>,
}

impl<D> Node<D> {
    /// Arrival step.
    pub(crate) fn arrival(&self) -> u64 {
        self.seg.k_end()
    }
}

/// Best cost found so far, over time (anytime behaviour). The first solution
/// is recorded at the sample that found it (its iteration, and the time its
/// edge and goal hover were validated); later improvements at the end of the
/// batch that made them (insertions and rewires).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CostSample {
    /// Iteration (samples drawn, 1-based) at which it was found.
    pub iteration: usize,
    /// Planning time \[s\].
    pub time_s: f64,
    /// Best cost.
    pub cost: f64,
}

/// Live progress of a planning run.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Iterations done.
    pub iteration: usize,
    /// Iteration budget (`max_iterations` while an extended search is unsolved).
    pub iterations: usize,
    /// Tree size.
    pub nodes: usize,
    /// Best cost (infinite until solved).
    pub best_cost: f64,
}

/// Everything the tree search needs besides the validator.
pub(crate) struct SearchSpace<'a> {
    /// Vehicle (geometry of the footprint and the arm).
    pub(crate) params: &'a VehicleParams,
    /// Scene (limits of the samples).
    pub(crate) scene: &'a Scene,
    /// Edge timing (and the built-in prices).
    pub(crate) cost: CostModel,
    /// What the steered samples must be.
    pub(crate) valid: &'a dyn StateValidity,
    /// The price of an edge.
    pub(crate) objective: &'a dyn Objective,
    /// An extra stop, asked before every round.
    pub(crate) termination: Option<&'a dyn Termination>,
    /// Goal region.
    pub(crate) goal: Goal,
    /// Steps of the inspection hover validated at a goal.
    pub(crate) hold_steps: u64,
}

/// Termination and observation hooks.
#[derive(Default)]
pub struct Hooks<'a> {
    /// Stop as soon as this becomes true.
    pub cancel: Option<&'a AtomicBool>,
    /// Called every few iterations.
    pub progress: Option<&'a (dyn Fn(&Progress) + Sync)>,
}

/// Why the search stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The iteration budget was used.
    Iterations,
    /// The time limit was reached.
    TimeLimit,
    /// Cancelled from outside.
    Cancelled,
    /// The strength's [`Termination`] asked to stop.
    Terminated,
}

/// The finished tree.
#[derive(Clone, Debug)]
pub(crate) struct Tree<D> {
    /// All nodes; index 0 is the root.
    pub(crate) nodes: Vec<Node<D>>,
    /// Best goal node.
    pub(crate) best: Option<usize>,
    /// Iterations done.
    pub(crate) iterations: usize,
    /// Best cost over time.
    pub(crate) history: Vec<CostSample>,
    /// Why it stopped.
    pub(crate) stop: StopReason,
    /// Edge validations run (edges, rewire re-simulations and goal hovers).
    pub(crate) validations: u64,
    /// Rewires applied.
    pub(crate) rewires: u64,
    /// Rewires refused (subtree too large or re-validation failed).
    pub(crate) rewires_refused: u64,
}

impl<D> Tree<D> {
    /// Node indices from the root to `i`.
    pub(crate) fn path_to(&self, mut i: usize) -> Vec<usize> {
        let mut p = vec![i];
        while self.nodes[i].parent != NO_PARENT {
            i = self.nodes[i].parent;
            p.push(i);
        }
        p.reverse();
        p
    }
}

/// One sample of a batch: the steered configuration, its near nodes and the
/// parent candidates sorted by the cost through them.
struct Job {
    /// Index of the sample in its batch.
    sample: usize,
    q: [f64; 3],
    near: Vec<usize>,
    parents: ParentCands,
}

/// The planner's order of `(cost or distance, node)` pairs: by value, ties
/// by node index (candidates, neighbours, goals).
#[inline]
pub(super) fn rank(a: (f64, usize), b: (f64, usize)) -> std::cmp::Ordering {
    a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
}

/// A candidate parent of a sample, priced.
#[derive(Clone, Copy, Debug)]
pub(super) struct ParentCand {
    /// Cost from the root through `parent` and the edge.
    pub(super) cost: f64,
    /// The candidate parent node.
    pub(super) parent: usize,
    /// The edge from the parent to the sample.
    pub(super) seg: Segment,
    /// Its price.
    pub(super) edge: EdgeCost,
}

impl ParentCand {
    /// Its place in the planner's order ([`rank`]).
    fn key(&self) -> (f64, usize) {
        (self.cost, self.parent)
    }
}

/// A candidate parent not priced yet.
#[derive(Clone, Copy, Debug)]
struct Bound {
    /// Lower bound of the cost through the parent ([`Objective::price_lower_bound`]).
    lower: f64,
    parent: usize,
    seg: Segment,
}

/// A sample's candidate parents, handed out in the order of the cost
/// through them (ties by index) and priced lazily: an edge is priced only
/// when the lower bound of the cost through it ([`Objective::price_lower_bound`],
/// never above the price) no longer rules it out of being the next one.
/// Most samples take their cheapest candidate, so most edges are never priced.
pub(super) struct ParentCands {
    /// Every candidate by its bound; those from `unpriced` on are not priced yet.
    bounds: Vec<Bound>,
    pub(super) unpriced: usize,
    /// Priced, not yet handed out.
    priced: Vec<ParentCand>,
}

impl ParentCands {
    pub(super) fn new<D>(
        space: &SearchSpace<'_>,
        nodes: &[Node<D>],
        near: &[usize],
        q: &[f64; 3],
    ) -> Self {
        let mut bounds: Vec<Bound> = near
            .iter()
            .map(|&p| {
                let seg = timed_segment(space, &nodes[p].q, nodes[p].arrival(), q);
                let lb = space.objective.price_lower_bound(&seg);
                Bound {
                    lower: nodes[p].cost + lb,
                    parent: p,
                    seg,
                }
            })
            .collect();
        bounds.sort_by(|a, b| rank((a.lower, a.parent), (b.lower, b.parent)));
        Self {
            bounds,
            unpriced: 0,
            priced: Vec::new(),
        }
    }

    fn price<D>(space: &SearchSpace<'_>, nodes: &[Node<D>], b: Bound) -> ParentCand {
        let edge = price_segment(space, &b.seg);
        ParentCand {
            cost: nodes[b.parent].cost + edge.total,
            parent: b.parent,
            seg: b.seg,
            edge,
        }
    }

    /// The next candidate in `(cost, parent)` order: the cheapest priced
    /// one, once every unpriced bound lies above its cost.
    pub(super) fn next<D>(
        &mut self,
        space: &SearchSpace<'_>,
        nodes: &[Node<D>],
    ) -> Option<ParentCand> {
        loop {
            let best = (0..self.priced.len())
                .min_by(|&i, &j| rank(self.priced[i].key(), self.priced[j].key()));
            match (best, self.bounds.get(self.unpriced)) {
                (Some(i), Some(b)) if b.lower > self.priced[i].cost => {
                    return Some(self.priced.swap_remove(i))
                }
                (_, Some(&b)) => {
                    self.unpriced += 1;
                    self.priced.push(Self::price(space, nodes, b));
                }
                (Some(i), None) => return Some(self.priced.swap_remove(i)),
                (None, None) => return None,
            }
        }
    }

    /// Every candidate not yet handed out, priced, in `(cost, parent)` order.
    pub(super) fn all<D>(&mut self, space: &SearchSpace<'_>, nodes: &[Node<D>]) -> Vec<ParentCand> {
        let mut all = std::mem::take(&mut self.priced);
        all.extend(
            self.bounds[self.unpriced..]
                .iter()
                .map(|&b| Self::price(space, nodes, b)),
        );
        self.unpriced = self.bounds.len();
        all.sort_by(|a, b| rank(a.key(), b.key()));
        all
    }
}

/// A sample's chosen parent and what its validation gave.
struct Added<D> {
    parent: usize,
    /// The edge from the parent.
    seg: Segment,
    /// Its price.
    edge: EdgeCost,
    /// Validator data at the sample.
    data: D,
    /// Validator data at the end of its goal hover (a sample in the goal
    /// region whose hover held).
    hold: Option<D>,
    /// When its validations ended \[s since the search started\].
    t_done: f64,
}

/// A sample of a batch after ADD: its job, its parent if it got one, and
/// (path-independent validators) its rewire candidates, checked.
struct Done<D> {
    job: Job,
    added: Option<Added<D>>,
    prechecked: Prechecked,
}

/// The search between rounds of Algorithm 1's loop: the tree and its
/// bookkeeping.
struct Search<'s, 'a, V: EdgeValidator> {
    space: &'s SearchSpace<'a>,
    cfg: &'s PlannerConfig,
    v: &'s V,
    t0: Instant,
    rng: Rng,
    nodes: Vec<Node<V::Data>>,
    index: Index,
    validations: AtomicU64,
    /// Nodes whose goal hover held.
    goals: Vec<usize>,
    best: Option<usize>,
    history: Vec<CostSample>,
    rewires: u64,
    refused: u64,
    /// Rounds drawn so far ([`round_size`]).
    round: u32,
    /// Samples drawn so far.
    it: usize,
}

/// Nodes of the tree per sample of a round, for validators that check one
/// edge at a time: a round of `b` samples on a tree of `n` nodes holds
/// `b ≤ n / FRESH_NODES_PER_SAMPLE`, so a sample misses at most 1/16 of the
/// tree it would see in a sequential RRT* (`docs/planners.md`, batch rounds).
const FRESH_NODES_PER_SAMPLE: usize = 16;

/// Samples of round `round` (0-based) on a tree of `nodes` nodes, at most
/// `batch`: validators that check a whole round side by side in lanes
/// ([`EdgeValidator::PRICE_ALL`]) draw 1, 2, 4, … (full lanes soon);
/// path-independent ones, whose checks are cheap and made one at a time,
/// keep the round small beside the tree ([`FRESH_NODES_PER_SAMPLE`]).
fn round_size<V: EdgeValidator>(batch: usize, round: u32, nodes: usize) -> usize {
    let ramp = if V::PRICE_ALL {
        1usize << round.min(20)
    } else {
        (nodes / FRESH_NODES_PER_SAMPLE).max(1)
    };
    batch.max(1).min(ramp)
}

/// Runs RRT* from `root` with validator `v`: Algorithm 1's loop, a batch
/// of samples per round.
pub(crate) fn search<V: EdgeValidator>(
    space: &SearchSpace<'_>,
    cfg: &PlannerConfig,
    v: &V,
    root: [f64; 3],
    root_data: V::Data,
    hooks: &Hooks<'_>,
) -> Tree<V::Data> {
    let mut s = Search::new(space, cfg, v, root, root_data);
    // The root itself may already be a solution.
    s.try_goal(0);
    let mut stop = StopReason::Iterations;
    while s.it < s.budget() {
        if let Some(why) = s.terminated(hooks) {
            stop = why;
            break;
        }
        let (it0, draws) = s.sample_batch();
        let done = s.choose_parents(&draws);
        if let Some(p) = hooks.progress {
            p(&s.progress());
        }
        let fresh = s.insert(it0, done);
        s.rewire(&fresh);
        s.update_best();
    }
    s.into_tree(stop)
}

impl<'s, 'a, V: EdgeValidator> Search<'s, 'a, V> {
    /// The tree holding only the root (Algorithm 1's initialisation).
    fn new(
        space: &'s SearchSpace<'a>,
        cfg: &'s PlannerConfig,
        v: &'s V,
        root: [f64; 3],
        root_data: V::Data,
    ) -> Self {
        let t0 = Instant::now();
        let root_q = [root[0], root[1], wrap_angle(root[2])];
        let nodes = vec![Node {
            q: root_q,
            parent: NO_PARENT,
            seg: Segment {
                k0: 0,
                n: 0,
                from: root_q,
                delta: [0.0; 3],
            },
            edge: EdgeCost::default(),
            cost: 0.0,
            data: root_data,
            children: Vec::new(),
            goal_hold: None,
        }];
        let mut index = Index::new(&space.scene.limits, cfg.arm_metric_weight);
        index.insert(&root_q, 0);
        Self {
            space,
            cfg,
            v,
            t0,
            rng: Rng(ChaCha8Rng::seed_from_u64(cfg.seed)),
            nodes,
            index,
            validations: AtomicU64::new(0),
            goals: Vec::new(),
            best: None,
            history: Vec::new(),
            rewires: 0,
            refused: 0,
            round: 0,
            it: 0,
        }
    }

    /// The iteration budget: `iterations`, or up to `max_iterations` while unsolved.
    fn budget(&self) -> usize {
        if self.best.is_some() {
            self.cfg.iterations
        } else {
            self.cfg.iterations.max(self.cfg.max_iterations)
        }
    }

    /// The loop's termination besides the budget: cancelled, out of time,
    /// or the strength's own stop.
    fn terminated(&self, hooks: &Hooks<'_>) -> Option<StopReason> {
        if hooks.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return Some(StopReason::Cancelled);
        }
        if self.cfg.time_limit_s > 0.0 && self.t0.elapsed().as_secs_f64() > self.cfg.time_limit_s {
            return Some(StopReason::TimeLimit);
        }
        if let Some(t) = self.space.termination {
            if t.should_stop(&self.progress()) {
                return Some(StopReason::Terminated);
            }
        }
        None
    }

    /// SAMPLE (Algorithm 1): a batch of samples in RNG order; returns the
    /// iterations done before it, and the samples.
    fn sample_batch(&mut self) -> (usize, Vec<[f64; 3]>) {
        let left = self.budget() - self.it;
        let batch = round_size::<V>(self.cfg.batch, self.round, self.nodes.len());
        self.round += 1;
        let draws: Vec<[f64; 3]> = (0..batch.min(left))
            .map(|_| sample(self.space, self.cfg, &mut self.rng))
            .collect();
        let it0 = self.it;
        self.it += draws.len();
        (it0, draws)
    }

    /// NEAREST, STEER and NEAR (Algorithm 1), against the tree as it was
    /// before the batch: the steered sample if it is a valid state, its near
    /// nodes and its candidate parents.
    fn near(&self, sample: usize, q_rand: &[f64; 3]) -> Option<Job> {
        let (space, cfg, nodes) = (self.space, self.cfg, &self.nodes);
        let nearest = self.index.k_nearest(q_rand, 1)[0];
        let q_new = steer(&nodes[nearest].q, q_rand, cfg);
        if !state_valid(space, &q_new) {
            return None;
        }
        let n = nodes.len() as f64;
        let k = ((cfg.k_rrt * math::ln(n + 1.0)).ceil() as usize).clamp(1, nodes.len());
        let mut near = self.index.k_nearest(&q_new, k);
        if !near.contains(&nearest) {
            near.push(nearest);
        }
        let parents = ParentCands::new(space, nodes, &near, &q_new);
        Some(Job {
            sample,
            q: q_new,
            near,
            parents,
        })
    }

    /// ADD's choice of parent (Algorithm 1, CHOOSEPARENT): each sample takes
    /// the cheapest valid parent (candidates validated in cost order), and a
    /// sample in the goal region also gets its inspection hover validated.
    fn choose_parents(&self, draws: &[[f64; 3]]) -> Vec<Done<V::Data>> {
        if V::PRICE_ALL {
            self.choose_parents_in_batch(draws)
        } else {
            self.choose_parents_lazily(draws)
        }
    }

    /// CHOOSEPARENT with every candidate priced, in parallel over the batch;
    /// then the validator checks the whole batch (closed-loop flights of
    /// different samples side by side).
    fn choose_parents_in_batch(&self, draws: &[[f64; 3]]) -> Vec<Done<V::Data>> {
        let (jobs, cands): (Vec<Job>, Vec<Vec<ParentCand>>) = draws
            .par_iter()
            .enumerate()
            .filter_map(|(sample, q_rand)| {
                let mut job = self.near(sample, q_rand)?;
                let cands = job.parents.all(self.space, &self.nodes);
                Some((job, cands))
            })
            .unzip();
        let batch: Vec<BatchJob<'_, V::Data>> = jobs
            .iter()
            .zip(&cands)
            .map(|(job, cs)| BatchJob {
                cands: cs
                    .iter()
                    .map(|c| (&self.nodes[c.parent].data, c.seg))
                    .collect(),
                hold: ee_in_goal(self.space, &job.q),
            })
            .collect();
        let found = self
            .v
            .add_batch(&batch, self.space.hold_steps, self.t0, &self.validations);
        jobs.into_iter()
            .zip(found)
            .zip(&cands)
            .map(|((job, found), cs)| Done {
                job,
                added: found.map(|f| {
                    let c = cs[f.cand];
                    Added {
                        parent: c.parent,
                        seg: c.seg,
                        edge: c.edge,
                        data: f.data,
                        hold: f.hold,
                        t_done: f.t_done,
                    }
                }),
                prechecked: Vec::new(),
            })
            .collect()
    }

    /// CHOOSEPARENT with candidates priced lazily and checked in cost order,
    /// one task per sample.
    fn choose_parents_lazily(&self, draws: &[[f64; 3]]) -> Vec<Done<V::Data>> {
        draws
            .par_iter()
            .enumerate()
            .filter_map(|(sample, q_rand)| {
                let mut job = self.near(sample, q_rand)?;
                let added = self.choose_parent(&mut job);
                let prechecked = added
                    .as_ref()
                    .map_or_else(Vec::new, |a| self.precheck_rewires(&job, a));
                Some(Done {
                    job,
                    added,
                    prechecked,
                })
            })
            .collect()
    }

    /// CHOOSEPARENT for one sample: the first valid candidate in cost order,
    /// then its goal hover.
    fn choose_parent(&self, job: &mut Job) -> Option<Added<V::Data>> {
        let (c, data) =
            std::iter::from_fn(|| job.parents.next(self.space, &self.nodes)).find_map(|c| {
                self.validations.fetch_add(1, Ordering::Relaxed);
                self.v
                    .check_edge(&self.nodes[c.parent].data, &c.seg)
                    .map(|d| (c, d))
            })?;
        let hold = self.goal_hover(&job.q, &data, &c.seg);
        Some(Added {
            parent: c.parent,
            seg: c.seg,
            edge: c.edge,
            data,
            hold,
            t_done: self.t0.elapsed().as_secs_f64(),
        })
    }

    /// The goal hover (Algorithm 1's goal test, with the inspection hover
    /// `sim.hold_s` validated): the data at its end, for a sample in the
    /// goal region whose hover holds.
    fn goal_hover(&self, q: &[f64; 3], data: &V::Data, seg: &Segment) -> Option<V::Data> {
        if !ee_in_goal(self.space, q) {
            return None;
        }
        self.validations.fetch_add(1, Ordering::Relaxed);
        self.v.check_hold(data, seg, self.space.hold_steps)
    }

    /// REWIRE's candidates of a sample, found and checked during ADD: a
    /// path-independent validator checks only the new edge of a rewire, and
    /// the candidates do not change with the insertion (`Fresh`).
    fn precheck_rewires(&self, job: &Job, a: &Added<V::Data>) -> Prechecked {
        if V::PATH_DEPENDENT {
            return Vec::new();
        }
        let new = Fresh {
            q: job.q,
            cost: self.nodes[a.parent].cost + a.edge.total,
            arrival: a.seg.k_end(),
            parent: a.parent,
        };
        rewire::candidates(self.space, &self.nodes, new, &job.near)
            .map(|rewire| {
                self.validations.fetch_add(1, Ordering::Relaxed);
                let valid = self.v.check_edge(&a.data, &rewire.seg).is_some();
                PrecheckedRewire { rewire, valid }
            })
            .collect()
    }

    /// The search's progress now.
    fn progress(&self) -> Progress {
        Progress {
            iteration: self.it,
            iterations: self.budget(),
            nodes: self.nodes.len(),
            best_cost: self.best.map_or(f64::INFINITY, |b| self.nodes[b].cost),
        }
    }

    /// ADD's insertion (Algorithm 1, ADDNODE and ADDEDGE), in sample order;
    /// the first solution is recorded at the sample that found it. Returns
    /// the new nodes with their near sets, for REWIRE.
    fn insert(&mut self, it0: usize, done: Vec<Done<V::Data>>) -> Vec<Inserted> {
        let mut fresh = Vec::new();
        for Done {
            job,
            added,
            prechecked,
        } in done
        {
            let Some(a) = added else {
                continue;
            };
            let new = self.nodes.len();
            let is_goal = a.hold.is_some();
            let cost = self.nodes[a.parent].cost + a.edge.total;
            self.nodes.push(Node {
                q: job.q,
                parent: a.parent,
                seg: a.seg,
                edge: a.edge,
                cost,
                data: a.data,
                children: Vec::new(),
                goal_hold: a.hold,
            });
            self.nodes[a.parent].children.push(new);
            self.index.insert(&job.q, new);
            if is_goal {
                self.goals.push(new);
                if self.history.is_empty() {
                    // The first solution, at the sample that found it.
                    self.history.push(CostSample {
                        iteration: it0 + job.sample + 1,
                        time_s: a.t_done,
                        cost,
                    });
                }
            }
            fresh.push(Inserted {
                node: new,
                near: job.near,
                prechecked,
            });
        }
        fresh
    }

    /// REWIRE (Algorithm 1): candidates of every new node, validated in
    /// parallel on the tree after the insertions, applied in a fixed order.
    fn rewire(&mut self, fresh: &[Inserted]) {
        let (applied, refusals) = rewire::rewire_batch(
            self.space,
            self.cfg,
            self.v,
            &mut self.nodes,
            fresh,
            &self.validations,
        );
        self.rewires += applied;
        self.refused += refusals;
    }

    /// Bookkeeping at the end of a round: the best goal (costs may have
    /// changed through rewires) and the best cost over time.
    fn update_best(&mut self) {
        let nodes = &self.nodes;
        let b = self
            .goals
            .iter()
            .copied()
            .min_by(|&a, &b| rank((nodes[a].cost, a), (nodes[b].cost, b)));
        if let Some(b) = b {
            let cost = nodes[b].cost;
            if self
                .history
                .last()
                .is_none_or(|h: &CostSample| cost < h.cost - 1e-12)
            {
                self.history.push(CostSample {
                    iteration: self.it,
                    time_s: self.t0.elapsed().as_secs_f64(),
                    cost,
                });
            }
            self.best = Some(b);
        }
    }

    /// Node `i` becomes a goal if its end effector is in the goal region
    /// and its hover holds (the root, before the loop).
    fn try_goal(&mut self, i: usize) {
        let hold_seg = hold_segment(&self.nodes[i]);
        if let Some(h) = self.goal_hover(&self.nodes[i].q, &self.nodes[i].data, &hold_seg) {
            self.nodes[i].goal_hold = Some(h);
            self.goals.push(i);
        }
    }

    /// The finished tree (TRAJECTORY: its best goal node).
    fn into_tree(self, stop: StopReason) -> Tree<V::Data> {
        // The root may be the goal without any iteration.
        let best = self.best.or_else(|| self.goals.first().copied());
        Tree {
            nodes: self.nodes,
            best,
            iterations: self.it,
            history: self.history,
            stop,
            validations: self.validations.load(Ordering::Relaxed),
            rewires: self.rewires,
            rewires_refused: self.refused,
        }
    }
}

/// The timed, priced edge from `from` (reached at step `k0`) to `to`.
pub(crate) fn edge_between(
    space: &SearchSpace<'_>,
    from: &[f64; 3],
    k0: u64,
    to: &[f64; 3],
) -> (Segment, EdgeCost) {
    let seg = timed_segment(space, from, k0, to);
    (seg, price_segment(space, &seg))
}

/// The timed edge from `from` (reached at step `k0`) to `to`, unpriced.
pub(super) fn timed_segment(
    space: &SearchSpace<'_>,
    from: &[f64; 3],
    k0: u64,
    to: &[f64; 3],
) -> Segment {
    let delta = edge_delta(from, to);
    Segment {
        k0,
        n: space.cost.steps(&delta),
        from: *from,
        delta,
    }
}

/// The price of a timed edge.
pub(super) fn price_segment(space: &SearchSpace<'_>, seg: &Segment) -> EdgeCost {
    space.objective.price_edge(seg)
}

fn ee_in_goal(space: &SearchSpace<'_>, q: &[f64; 3]) -> bool {
    space
        .goal
        .reached_by(end_effector(space.params, &[q[0], q[1], 0.0, q[2]]))
}

/// The reference a goal hover follows: the node's own edge, held at its end
/// (exactly what the executed path reference does after its last segment).
pub(crate) fn hold_segment<D>(n: &Node<D>) -> Segment {
    if n.seg.n == 0 {
        // Root: a zero motion at its position.
        Segment {
            k0: 0,
            n: 1,
            from: n.q,
            delta: [0.0; 3],
        }
    } else {
        n.seg
    }
}
