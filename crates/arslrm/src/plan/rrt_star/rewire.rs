//! REWIRE: near nodes that get cheaper through a new node. With a
//! path-dependent validator the whole subtree's flight changes, so the new
//! edge and every edge and goal hover below it are re-simulated: level by
//! level, each level of every candidate's subtree one batch of the
//! validator's checks (`EdgeValidator::add_batch`: closed-loop flights side
//! by side in lanes). Candidates are validated together and applied in a
//! fixed order, so the tree does not depend on the thread count. A
//! path-independent validator's candidates come found and checked by ADD.

use super::{price_segment, timed_segment, Node, SearchSpace, NO_PARENT};
use crate::params::PlannerConfig;
use crate::plan::batch::BatchJob;
use crate::plan::cost::EdgeCost;
use crate::plan::edge::EdgeValidator;
use crate::trajectory::Segment;
use rayon::prelude::*;
use std::sync::atomic::AtomicU64;
use std::time::Instant;

/// `(node, new seg, new data, new goal hold)` for one re-validated node.
type NodeUpdate<D> = (usize, Segment, D, Option<D>);

/// Indices of the ancestors of `i`, parent first.
pub(super) fn ancestors_of<D>(nodes: &[Node<D>], i: usize) -> Vec<usize> {
    let mut a = Vec::new();
    let mut j = nodes[i].parent;
    while j != NO_PARENT {
        a.push(j);
        j = nodes[j].parent;
    }
    a
}

/// A candidate rewire: `(new node, near node p, p's new edge, its price)`.
type Cand = (usize, usize, Segment, EdgeCost);

/// What the rewire candidates of a new node depend on: its configuration,
/// cost and arrival, and its parent (its ancestors are the parent's chain).
/// Inserting a batch changes none of this for its nodes nor for their near
/// nodes (older ones), so ADD may look for them before the insertion.
#[derive(Clone, Copy)]
pub(super) struct Fresh {
    pub(super) q: [f64; 3],
    pub(super) cost: f64,
    pub(super) arrival: u64,
    pub(super) parent: usize,
}

impl Fresh {
    /// Node `i` of the tree.
    fn of<D>(nodes: &[Node<D>], i: usize) -> Self {
        Self {
            q: nodes[i].q,
            cost: nodes[i].cost,
            arrival: nodes[i].arrival(),
            parent: nodes[i].parent,
        }
    }
}

/// The rewire candidates `(p, p's new edge, its price)` of a new node
/// `new` with near nodes `near`: those that would get cheaper through it.
pub(super) fn candidates<'a, D>(
    space: &'a SearchSpace<'_>,
    ro: &'a [Node<D>],
    new: Fresh,
    near: &'a [usize],
) -> impl Iterator<Item = (usize, Segment, EdgeCost)> + 'a {
    let mut ancestors = ancestors_of(ro, new.parent);
    ancestors.push(new.parent);
    near.iter().filter_map(move |&p| {
        if ancestors.contains(&p) {
            return None;
        }
        // An edge whose lower bound already cannot improve `p` is not
        // priced (the bound never exceeds the price).
        let seg = timed_segment(space, &new.q, new.arrival, &ro[p].q);
        let lb = space.cost.lower_bound(&seg.delta, seg.n);
        if new.cost + lb >= ro[p].cost - 1e-9 {
            return None;
        }
        let ec = price_segment(space, &seg);
        (new.cost + ec.total < ro[p].cost - 1e-9).then_some((p, seg, ec))
    })
}

/// The rewire candidates of a new node, each with whether its edge is
/// valid: what a path-independent validator needs, found and checked in
/// ADD's parallel pass (`(p, edge, price, valid)`).
pub(super) type Prechecked = Vec<(usize, Segment, EdgeCost, bool)>;

/// A candidate's validation: its plan, or `None` when refused.
type Checked<D> = Option<RewirePlan<D>>;

/// A candidate rewire, validated: new edge and re-simulated subtree.
struct RewirePlan<D> {
    node: usize,
    seg: Segment,
    edge: EdgeCost,
    /// `(node, new seg, new data, new goal hold)` for every node of the subtree, parents first.
    updates: Vec<NodeUpdate<D>>,
}

/// Rewires around the nodes inserted in this batch (`fresh`: each new node
/// with its near set and, for a path-independent validator, its candidates
/// already checked); returns `(applied, refused)`.
pub(super) fn rewire_batch<V: EdgeValidator>(
    space: &SearchSpace<'_>,
    cfg: &PlannerConfig,
    v: &V,
    nodes: &mut [Node<V::Data>],
    fresh: &[(usize, Vec<usize>, Prechecked)],
    validations: &AtomicU64,
) -> (u64, u64) {
    let (mut rewires, mut refused) = (0u64, 0u64);
    let ro: &[Node<V::Data>] = nodes;
    let (rewire_cands, plans): (Vec<Cand>, Vec<Checked<V::Data>>) = if V::PATH_DEPENDENT {
        let rewire_cands: Vec<Cand> = fresh
            .par_iter()
            .flat_map_iter(|(new, near, _)| {
                candidates(space, ro, Fresh::of(ro, *new), near)
                    .map(|(p, seg, ec)| (*new, p, seg, ec))
            })
            .collect();
        let plans = resimulate_all(space, cfg, v, ro, &rewire_cands, validations);
        (rewire_cands, plans)
    } else {
        // Only the new edge needs a check: ADD has made it.
        fresh
            .iter()
            .flat_map(|(new, _, checked)| {
                checked.iter().map(|&(p, seg, ec, valid)| {
                    let plan = valid.then(|| RewirePlan {
                        node: p,
                        seg,
                        edge: ec,
                        updates: Vec::new(),
                    });
                    ((*new, p, seg, ec), plan)
                })
            })
            .unzip()
    };
    let mut touched: Vec<usize> = Vec::new();
    for ((new, ..), plan) in rewire_cands.iter().zip(plans) {
        let Some(plan) = plan else {
            refused += 1;
            continue;
        };
        let new = *new;
        let stale = V::PATH_DEPENDENT
            && (touched.contains(&new) || plan.updates.iter().any(|u| touched.contains(&u.0)));
        if stale
            || nodes[new].cost + plan.edge.total >= nodes[plan.node].cost - 1e-9
            || ancestors_of(nodes, new).contains(&plan.node)
        {
            refused += 1;
            continue;
        }
        apply_rewire(nodes, new, plan, &mut touched);
        rewires += 1;
    }
    (rewires, refused)
}

fn subtree(nodes: &[Node<impl Sized>], root: usize, cap: usize) -> Option<Vec<usize>> {
    let mut out = vec![root];
    let mut i = 0;
    while i < out.len() {
        for &c in &nodes[out[i]].children {
            out.push(c);
            if out.len() > cap {
                return None;
            }
        }
        i += 1;
    }
    Some(out)
}

/// A flight of [`resimulate_all`]'s level: `(candidate, node, its new
/// edge, where its start comes from)`: `None` for the candidate's new node,
/// `Some(j)` for the node of the candidate's `j`-th update.
type Pending = (usize, usize, Segment, Option<usize>);

/// Re-simulates each candidate `(new, p, seg, price)`: `p` on its new edge
/// `seg` from `new`'s data, then every node below `p` from its parent's new
/// data, with goal hovers. Level by level: the flights of one depth, of
/// every candidate, are one batch of [`EdgeValidator::add_batch`] (one
/// candidate edge each). `None` for a candidate whose subtree is larger
/// than `rewire_subtree_max` (nothing simulated) or any of whose flights
/// fails; otherwise its updates, parents before children.
fn resimulate_all<V: EdgeValidator>(
    space: &SearchSpace<'_>,
    cfg: &PlannerConfig,
    v: &V,
    nodes: &[Node<V::Data>],
    cands: &[Cand],
    validations: &AtomicU64,
) -> Vec<Checked<V::Data>> {
    let cap = cfg.rewire_subtree_max.max(1);
    let mut updates: Vec<Option<Vec<NodeUpdate<V::Data>>>> = cands
        .iter()
        .map(|&(_, p, ..)| subtree(nodes, p, cap).map(|_| Vec::new()))
        .collect();
    let mut level: Vec<Pending> = cands
        .iter()
        .enumerate()
        .filter(|(r, _)| updates[*r].is_some())
        .map(|(r, &(_, p, seg, _))| (r, p, seg, None))
        .collect();
    let t0 = Instant::now();
    while !level.is_empty() {
        let jobs: Vec<BatchJob<'_, V::Data>> = level
            .iter()
            .map(|&(r, i, seg, from)| {
                let start = match (from, &updates[r]) {
                    (Some(j), Some(u)) => &u[j].2,
                    _ => &nodes[cands[r].0].data,
                };
                BatchJob {
                    cands: vec![(start, seg)],
                    hold: nodes[i].goal_hold.is_some(),
                }
            })
            .collect();
        let results = v.add_batch(&jobs, space.hold_steps, t0, validations);
        drop(jobs);
        let mut next = Vec::new();
        for ((r, i, seg, _), res) in level.into_iter().zip(results) {
            let Some(u) = &mut updates[r] else { continue };
            match res {
                // A goal keeps its hover only if that still holds.
                Some((_, d, hold, _)) if hold.is_some() == nodes[i].goal_hold.is_some() => {
                    let j = u.len();
                    u.push((i, seg, d, hold));
                    next.extend(nodes[i].children.iter().map(|&c| {
                        let s = Segment {
                            k0: seg.k_end(),
                            ..nodes[c].seg
                        };
                        (r, c, s, Some(j))
                    }));
                }
                _ => updates[r] = None,
            }
        }
        next.retain(|&(r, ..)| updates[r].is_some());
        level = next;
    }
    updates
        .into_iter()
        .zip(cands)
        .map(|(u, &(_, p, seg, ec))| {
            Some(RewirePlan {
                node: p,
                seg,
                edge: ec,
                updates: u?,
            })
        })
        .collect()
}

fn apply_rewire<D: Clone>(
    nodes: &mut [Node<D>],
    new: usize,
    plan: RewirePlan<D>,
    touched: &mut Vec<usize>,
) {
    let p = plan.node;
    let old_parent = nodes[p].parent;
    nodes[old_parent].children.retain(|&c| c != p);
    nodes[new].children.push(p);
    nodes[p].parent = new;
    nodes[p].seg = plan.seg;
    nodes[p].edge = plan.edge;
    let delta = nodes[p].cost - (nodes[new].cost + plan.edge.total);
    // Costs of the whole subtree drop by the same amount.
    let mut stack = vec![p];
    while let Some(i) = stack.pop() {
        nodes[i].cost -= delta;
        stack.extend(nodes[i].children.iter().copied());
    }
    for (i, seg, data, hold) in plan.updates {
        nodes[i].seg = seg;
        nodes[i].data = data;
        nodes[i].goal_hold = hold;
        touched.push(i);
    }
    if !touched.contains(&p) {
        touched.push(p);
    }
    // Geometric trees keep their timing consistent too.
    let mut stack = vec![p];
    while let Some(i) = stack.pop() {
        let k = nodes[i].arrival();
        for c in nodes[i].children.clone() {
            nodes[c].seg.k0 = k;
            stack.push(c);
        }
    }
}
