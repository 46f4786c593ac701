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
//!   each other). The first batches hold 1, 2, 4, 8 and 16 samples, so that
//!   the young tree grows as fast as a sequential RRT*'s.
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
use super::cost::{CostModel, EdgeCost};
use super::edge::EdgeValidator;
use crate::angles::wrap_angle;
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
use rewire::{Fresh, Prechecked};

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
    /// Scene (state validity).
    pub(crate) scene: &'a Scene,
    /// Edge timing and pricing.
    pub(crate) cost: CostModel,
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
    cands: Cands,
}

/// The planner's order of `(cost or distance, node)` pairs: by value, ties
/// by node index (candidates, neighbours, goals).
#[inline]
pub(super) fn rank(a: (f64, usize), b: (f64, usize)) -> std::cmp::Ordering {
    a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
}

/// A candidate parent: `(cost through it, parent, edge, edge price)`.
pub(super) type Cand = (f64, usize, Segment, EdgeCost);

/// A sample's candidate parents, handed out in the order of the cost
/// through them (ties by index) and priced lazily: an edge is priced only
/// when the lower bound of the cost through it ([`CostModel::lower_bound`],
/// never above the price) no longer rules it out of being the next one.
/// Most samples take their cheapest candidate, so most edges are never priced.
pub(super) struct Cands {
    /// `(lower bound of the cost through, parent, edge)`, by bound; those
    /// from `unpriced` on are not priced yet.
    bounds: Vec<(f64, usize, Segment)>,
    pub(super) unpriced: usize,
    /// Priced, not yet handed out.
    priced: Vec<Cand>,
}

impl Cands {
    pub(super) fn new<D>(
        space: &SearchSpace<'_>,
        nodes: &[Node<D>],
        near: &[usize],
        q: &[f64; 3],
    ) -> Self {
        let mut bounds: Vec<(f64, usize, Segment)> = near
            .iter()
            .map(|&p| {
                let seg = timed_segment(space, &nodes[p].q, nodes[p].arrival(), q);
                let lb = space.cost.lower_bound(&seg.delta, seg.n);
                (nodes[p].cost + lb, p, seg)
            })
            .collect();
        bounds.sort_by(|a, b| rank((a.0, a.1), (b.0, b.1)));
        Self {
            bounds,
            unpriced: 0,
            priced: Vec::new(),
        }
    }

    fn price<D>(
        space: &SearchSpace<'_>,
        nodes: &[Node<D>],
        (_, p, seg): (f64, usize, Segment),
    ) -> Cand {
        let ec = price_segment(space, &seg);
        (nodes[p].cost + ec.total, p, seg, ec)
    }

    /// The next candidate in `(cost, parent)` order: the cheapest priced
    /// one, once every unpriced bound lies above its cost.
    pub(super) fn next<D>(&mut self, space: &SearchSpace<'_>, nodes: &[Node<D>]) -> Option<Cand> {
        loop {
            let best = (0..self.priced.len()).min_by(|&i, &j| {
                let (a, b) = (&self.priced[i], &self.priced[j]);
                rank((a.0, a.1), (b.0, b.1))
            });
            match (best, self.bounds.get(self.unpriced)) {
                (Some(i), Some(&(lb, ..))) if lb > self.priced[i].0 => {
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
    pub(super) fn all<D>(&mut self, space: &SearchSpace<'_>, nodes: &[Node<D>]) -> Vec<Cand> {
        let mut all = std::mem::take(&mut self.priced);
        all.extend(
            self.bounds[self.unpriced..]
                .iter()
                .map(|&b| Self::price(space, nodes, b)),
        );
        self.unpriced = self.bounds.len();
        all.sort_by(|a, b| rank((a.0, a.1), (b.0, b.1)));
        all
    }
}

/// A sample's chosen parent: `(parent, edge, price, data, goal hover, time
/// the validations ended [s])`.
type Added<D> = (usize, Segment, EdgeCost, D, Option<D>, f64);

/// A sample of a batch after ADD: its job, its parent if it got one, and
/// (path-independent validators) its rewire candidates, checked.
type Done<D> = (Job, Option<Added<D>>, Prechecked);

/// Runs RRT* from `root` with validator `v`.
pub(crate) fn search<V: EdgeValidator>(
    space: &SearchSpace<'_>,
    cfg: &PlannerConfig,
    v: &V,
    root: [f64; 3],
    root_data: V::Data,
    hooks: &Hooks<'_>,
) -> Tree<V::Data> {
    let t0 = Instant::now();
    let mut rng = Rng(ChaCha8Rng::seed_from_u64(cfg.seed));
    let root_q = [root[0], root[1], wrap_angle(root[2])];
    let mut nodes = vec![Node {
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
    let validations = AtomicU64::new(0);
    let mut goals: Vec<usize> = Vec::new();
    let mut best: Option<usize> = None;
    let mut history = Vec::new();
    let mut rewires = 0u64;
    let mut refused = 0u64;
    let full_batch = cfg.batch.max(1);
    // Rounds drawn so far: round r draws min(2^r, batch) samples.
    let mut round = 0u32;
    let mut stop = StopReason::Iterations;
    let mut it = 0;
    // The root itself may already be a solution.
    try_goal(space, v, &mut nodes, 0, &validations, &mut goals);

    // The budget: `iterations`, or up to `max_iterations` while unsolved.
    let budget = |solved: bool| {
        if solved {
            cfg.iterations
        } else {
            cfg.iterations.max(cfg.max_iterations)
        }
    };
    while it < budget(best.is_some()) {
        if hooks.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            stop = StopReason::Cancelled;
            break;
        }
        if cfg.time_limit_s > 0.0 && t0.elapsed().as_secs_f64() > cfg.time_limit_s {
            stop = StopReason::TimeLimit;
            break;
        }
        // SAMPLE a batch, in RNG order.
        let left = budget(best.is_some()) - it;
        let batch = full_batch.min(1usize << round.min(20));
        round += 1;
        let draws: Vec<[f64; 3]> = (0..batch.min(left))
            .map(|_| sample(space, cfg, &mut rng))
            .collect();
        let it0 = it;
        it += draws.len();
        // NEAREST, STEER and NEAR (against the tree as it was before the batch).
        let prepare = |sample: usize, q_rand: &[f64; 3]| -> Option<Job> {
            let nearest = index.k_nearest(q_rand, 1)[0];
            let q_new = steer(&nodes[nearest].q, q_rand, cfg);
            if !state_valid(space, &q_new) {
                return None;
            }
            let n = nodes.len() as f64;
            let k = ((cfg.k_rrt * math::ln(n + 1.0)).ceil() as usize).clamp(1, nodes.len());
            let mut near = index.k_nearest(&q_new, k);
            if !near.contains(&nearest) {
                near.push(nearest);
            }
            let cands = Cands::new(space, &nodes, &near, &q_new);
            Some(Job {
                sample,
                q: q_new,
                near,
                cands,
            })
        };
        // ADD: each sample takes the cheapest valid parent (candidates
        // validated in cost order), and a sample in the goal region also
        // gets its inspection hover validated.
        let done: Vec<Done<V::Data>> = if V::PRICE_ALL {
            // Every candidate priced, in parallel over the batch; then the
            // validator checks the whole batch (closed-loop flights of
            // different samples side by side).
            let (jobs, cands): (Vec<Job>, Vec<Vec<Cand>>) = draws
                .par_iter()
                .enumerate()
                .filter_map(|(sample, q_rand)| {
                    let mut job = prepare(sample, q_rand)?;
                    let cands = job.cands.all(space, &nodes);
                    Some((job, cands))
                })
                .unzip();
            let batch: Vec<BatchJob<'_, V::Data>> = jobs
                .iter()
                .zip(&cands)
                .map(|(job, cs)| BatchJob {
                    cands: cs.iter().map(|c| (&nodes[c.1].data, c.2)).collect(),
                    hold: ee_in_goal(space, &job.q),
                })
                .collect();
            let added = v.add_batch(&batch, space.hold_steps, t0, &validations);
            jobs.into_iter()
                .zip(added.into_iter().zip(&cands).map(|(r, cs)| {
                    r.map(|(i, d, hold, t)| {
                        let (_, p, seg, ec) = cs[i];
                        (p, seg, ec, d, hold, t)
                    })
                }))
                .map(|(job, a)| (job, a, Vec::new()))
                .collect()
        } else {
            // Candidates priced lazily, checked in cost order.
            let add = |job: &mut Job| -> Option<Added<V::Data>> {
                let (p, seg, ec, d) = std::iter::from_fn(|| job.cands.next(space, &nodes))
                    .find_map(|(_, p, seg, ec)| {
                        validations.fetch_add(1, Ordering::Relaxed);
                        v.check_edge(&nodes[p].data, &seg).map(|d| (p, seg, ec, d))
                    })?;
                let hold = if ee_in_goal(space, &job.q) {
                    validations.fetch_add(1, Ordering::Relaxed);
                    v.check_hold(&d, &seg, space.hold_steps)
                } else {
                    None
                };
                Some((p, seg, ec, d, hold, t0.elapsed().as_secs_f64()))
            };
            // A path-independent validator checks only the new edge of a
            // rewire, and the candidates do not change with the insertion
            // (`Fresh`): they are found and checked here too.
            let precheck = |job: &Job, a: &Added<V::Data>| -> Prechecked {
                if V::PATH_DEPENDENT {
                    return Vec::new();
                }
                let &(parent, seg, ec, ref d, ..) = a;
                let new = Fresh {
                    q: job.q,
                    cost: nodes[parent].cost + ec.total,
                    arrival: seg.k_end(),
                    parent,
                };
                rewire::candidates(space, &nodes, new, &job.near)
                    .map(|(p, seg, ec)| {
                        validations.fetch_add(1, Ordering::Relaxed);
                        (p, seg, ec, v.check_edge(d, &seg).is_some())
                    })
                    .collect()
            };
            // One task per sample.
            draws
                .par_iter()
                .enumerate()
                .filter_map(|(sample, q_rand)| {
                    let mut job = prepare(sample, q_rand)?;
                    let added = add(&mut job);
                    let checked = added.as_ref().map_or_else(Vec::new, |a| precheck(&job, a));
                    Some((job, added, checked))
                })
                .collect()
        };
        if let Some(p) = hooks.progress {
            p(&Progress {
                iteration: it,
                iterations: budget(best.is_some()),
                nodes: nodes.len(),
                best_cost: best.map_or(f64::INFINITY, |b| nodes[b].cost),
            });
        }
        // Insert in sample order.
        let mut fresh: Vec<(usize, Vec<usize>, Prechecked)> = Vec::new();
        for (job, a, checked) in done {
            let Some((parent, seg, ec, data, hold, t_done)) = a else {
                continue;
            };
            let new = nodes.len();
            let is_goal = hold.is_some();
            nodes.push(Node {
                q: job.q,
                parent,
                seg,
                edge: ec,
                cost: nodes[parent].cost + ec.total,
                data,
                children: Vec::new(),
                goal_hold: hold,
            });
            nodes[parent].children.push(new);
            index.insert(&job.q, new);
            if is_goal {
                goals.push(new);
                if history.is_empty() {
                    // The first solution, at the sample that found it.
                    history.push(CostSample {
                        iteration: it0 + job.sample + 1,
                        time_s: t_done,
                        cost: nodes[new].cost,
                    });
                }
            }
            fresh.push((new, job.near, checked));
        }
        // REWIRE: candidates of every new node, validated in parallel on the
        // tree after the insertions, applied in a fixed order.
        let (applied, refusals) =
            rewire::rewire_batch(space, cfg, v, &mut nodes, &fresh, &validations);
        rewires += applied;
        refused += refusals;
        // Best goal (costs may have changed through rewires).
        let b = goals
            .iter()
            .copied()
            .min_by(|&a, &b| rank((nodes[a].cost, a), (nodes[b].cost, b)));
        if let Some(b) = b {
            let cost = nodes[b].cost;
            if history
                .last()
                .is_none_or(|h: &CostSample| cost < h.cost - 1e-12)
            {
                history.push(CostSample {
                    iteration: it,
                    time_s: t0.elapsed().as_secs_f64(),
                    cost,
                });
            }
            best = Some(b);
        }
    }
    // The root may be the goal without any iteration.
    if best.is_none() {
        best = goals.first().copied();
    }
    Tree {
        nodes,
        best,
        iterations: it,
        history,
        stop,
        validations: validations.load(Ordering::Relaxed),
        rewires,
        rewires_refused: refused,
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
    space.cost.price(seg.from[2], &seg.delta, seg.n)
}

fn ee_in_goal(space: &SearchSpace<'_>, q: &[f64; 3]) -> bool {
    space
        .goal
        .reached_by(end_effector(space.params, &[q[0], q[1], 0.0, q[2]]))
}

fn try_goal<V: EdgeValidator>(
    space: &SearchSpace<'_>,
    v: &V,
    nodes: &mut [Node<V::Data>],
    i: usize,
    validations: &AtomicU64,
    goals: &mut Vec<usize>,
) {
    if !ee_in_goal(space, &nodes[i].q) {
        return;
    }
    validations.fetch_add(1, Ordering::Relaxed);
    let hold_seg = hold_segment(&nodes[i]);
    if let Some(h) = v.check_hold(&nodes[i].data, &hold_seg, space.hold_steps) {
        nodes[i].goal_hold = Some(h);
        goals.push(i);
    }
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
