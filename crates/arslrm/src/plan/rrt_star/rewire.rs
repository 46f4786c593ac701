//! REWIRE: near nodes that get cheaper through a new node. With a
//! path-dependent validator the whole subtree's flight changes, so the new
//! edge and every edge and goal hover below it are re-simulated: level by
//! level, each level of every candidate's subtree one batch of the
//! validator's checks (`EdgeValidator::add_batch`: closed-loop flights side
//! by side in lanes). Candidates are validated together and applied in a
//! fixed order, so the tree does not depend on the thread count. A
//! path-independent validator's candidates come found and checked by ADD.

use super::{price_segment, timed_segment, Node, SearchSpace, NO_PARENT};
use crate::cost::EdgeCost;
use crate::params::PlannerConfig;
use crate::plan::batch::BatchJob;
use crate::plan::edge::EdgeValidator;
use crate::trajectory::Segment;
use rayon::prelude::*;
use std::sync::atomic::AtomicU64;
use std::time::Instant;

/// One re-validated node of a rewired subtree.
struct NodeUpdate<D> {
    node: usize,
    /// Its edge, re-timed.
    seg: Segment,
    /// Its new validator data at arrival.
    data: D,
    /// Its new goal hover's data (goal nodes).
    hold: Option<D>,
}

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

/// A near node that would get cheaper through a new node: the node, its
/// new edge (from the new node) and that edge's price.
#[derive(Clone, Copy, Debug)]
pub(super) struct RewireEdge {
    pub(super) node: usize,
    pub(super) seg: Segment,
    pub(super) edge: EdgeCost,
}

/// A candidate rewire: a new node and a near node's new edge from it.
#[derive(Clone, Copy, Debug)]
struct RewireCand {
    new: usize,
    rewire: RewireEdge,
}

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

/// The rewire candidates of a new node `new` with near nodes `near`: those
/// that would get cheaper through it.
pub(super) fn candidates<'a, D>(
    space: &'a SearchSpace<'_>,
    ro: &'a [Node<D>],
    new: Fresh,
    near: &'a [usize],
) -> impl Iterator<Item = RewireEdge> + 'a {
    let mut ancestors = ancestors_of(ro, new.parent);
    ancestors.push(new.parent);
    near.iter().filter_map(move |&p| {
        if ancestors.contains(&p) {
            return None;
        }
        // An edge whose lower bound already cannot improve `p` is not
        // priced (the bound never exceeds the price).
        let seg = timed_segment(space, &new.q, new.arrival, &ro[p].q);
        let lb = space.objective.price_lower_bound(&seg);
        if new.cost + lb >= ro[p].cost - 1e-9 {
            return None;
        }
        let edge = price_segment(space, &seg);
        (new.cost + edge.total < ro[p].cost - 1e-9).then_some(RewireEdge { node: p, seg, edge })
    })
}

/// A rewire candidate of a new node with whether its edge is valid: what a
/// path-independent validator needs, found and checked in ADD's parallel pass.
#[derive(Clone, Copy, Debug)]
pub(super) struct PrecheckedRewire {
    pub(super) rewire: RewireEdge,
    pub(super) valid: bool,
}

/// A new node's rewire candidates, checked during ADD (empty for a
/// path-dependent validator).
pub(super) type Prechecked = Vec<PrecheckedRewire>;

/// A node inserted this round: what REWIRE needs of it.
pub(super) struct Inserted {
    /// The new node.
    pub(super) node: usize,
    /// Its near nodes.
    pub(super) near: Vec<usize>,
    /// Its rewire candidates, checked (path-independent validators).
    pub(super) prechecked: Prechecked,
}

/// A candidate's validation: its plan, or `None` when refused.
type Checked<D> = Option<RewirePlan<D>>;

/// A candidate rewire, validated: new edge and re-simulated subtree.
struct RewirePlan<D> {
    /// The near node and its new edge.
    rewire: RewireEdge,
    /// Every node of the subtree, re-validated, parents first.
    updates: Vec<NodeUpdate<D>>,
}

/// Rewires around the nodes inserted in this batch (`fresh`); returns
/// `(applied, refused)`.
pub(super) fn rewire_batch<V: EdgeValidator>(
    space: &SearchSpace<'_>,
    cfg: &PlannerConfig,
    v: &V,
    nodes: &mut [Node<V::Data>],
    fresh: &[Inserted],
    validations: &AtomicU64,
) -> (u64, u64) {
    let (mut rewires, mut refused) = (0u64, 0u64);
    let ro: &[Node<V::Data>] = nodes;
    let (rewire_cands, plans): (Vec<RewireCand>, Vec<Checked<V::Data>>) = if V::PATH_DEPENDENT {
        let rewire_cands: Vec<RewireCand> = fresh
            .par_iter()
            .flat_map_iter(|f| {
                candidates(space, ro, Fresh::of(ro, f.node), &f.near).map(|rewire| RewireCand {
                    new: f.node,
                    rewire,
                })
            })
            .collect();
        let plans = resimulate_all(space, cfg, v, ro, &rewire_cands, validations);
        (rewire_cands, plans)
    } else {
        // Only the new edge needs a check: ADD has made it.
        fresh
            .iter()
            .flat_map(|f| {
                f.prechecked.iter().map(|c| {
                    let plan = c.valid.then(|| RewirePlan {
                        rewire: c.rewire,
                        updates: Vec::new(),
                    });
                    (
                        RewireCand {
                            new: f.node,
                            rewire: c.rewire,
                        },
                        plan,
                    )
                })
            })
            .unzip()
    };
    let mut touched: Vec<usize> = Vec::new();
    for (cand, plan) in rewire_cands.iter().zip(plans) {
        let Some(plan) = plan else {
            refused += 1;
            continue;
        };
        let new = cand.new;
        let stale = V::PATH_DEPENDENT
            && (touched.contains(&new) || plan.updates.iter().any(|u| touched.contains(&u.node)));
        let p = plan.rewire.node;
        if stale
            || nodes[new].cost + plan.rewire.edge.total >= nodes[p].cost - 1e-9
            || ancestors_of(nodes, new).contains(&p)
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

/// A flight of [`resimulate_all`]'s level.
#[derive(Clone, Copy, Debug)]
struct Pending {
    /// Index of the candidate whose subtree it re-simulates.
    cand: usize,
    /// The node flown to.
    node: usize,
    /// Its new edge.
    seg: Segment,
    /// Where its start comes from: `None` for the candidate's new node,
    /// `Some(j)` for the node of the candidate's `j`-th update.
    from: Option<usize>,
}

/// Re-simulates each candidate: its near node `p` on its new edge from the
/// new node's data, then every node below `p` from its parent's new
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
    cands: &[RewireCand],
    validations: &AtomicU64,
) -> Vec<Checked<V::Data>> {
    let cap = cfg.rewire_subtree_max.max(1);
    let mut updates: Vec<Option<Vec<NodeUpdate<V::Data>>>> = cands
        .iter()
        .map(|c| subtree(nodes, c.rewire.node, cap).map(|_| Vec::new()))
        .collect();
    let mut level: Vec<Pending> = cands
        .iter()
        .enumerate()
        .filter(|(r, _)| updates[*r].is_some())
        .map(|(r, c)| Pending {
            cand: r,
            node: c.rewire.node,
            seg: c.rewire.seg,
            from: None,
        })
        .collect();
    let t0 = Instant::now();
    while !level.is_empty() {
        let jobs: Vec<BatchJob<'_, V::Data>> = level
            .iter()
            .map(|f| {
                let start = match (f.from, &updates[f.cand]) {
                    (Some(j), Some(u)) => &u[j].data,
                    _ => &nodes[cands[f.cand].new].data,
                };
                BatchJob {
                    cands: vec![(start, f.seg)],
                    hold: nodes[f.node].goal_hold.is_some(),
                }
            })
            .collect();
        let results = v.add_batch(&jobs, space.hold_steps, t0, validations);
        drop(jobs);
        let mut next = Vec::new();
        for (f, res) in level.into_iter().zip(results) {
            let Some(u) = &mut updates[f.cand] else {
                continue;
            };
            match res {
                // A goal keeps its hover only if that still holds.
                Some(found) if found.hold.is_some() == nodes[f.node].goal_hold.is_some() => {
                    let j = u.len();
                    u.push(NodeUpdate {
                        node: f.node,
                        seg: f.seg,
                        data: found.data,
                        hold: found.hold,
                    });
                    next.extend(nodes[f.node].children.iter().map(|&c| Pending {
                        cand: f.cand,
                        node: c,
                        seg: Segment {
                            k0: f.seg.k_end(),
                            ..nodes[c].seg
                        },
                        from: Some(j),
                    }));
                }
                _ => updates[f.cand] = None,
            }
        }
        next.retain(|f| updates[f.cand].is_some());
        level = next;
    }
    updates
        .into_iter()
        .zip(cands)
        .map(|(u, c)| {
            Some(RewirePlan {
                rewire: c.rewire,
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
    let p = plan.rewire.node;
    let old_parent = nodes[p].parent;
    nodes[old_parent].children.retain(|&c| c != p);
    nodes[new].children.push(p);
    nodes[p].parent = new;
    nodes[p].seg = plan.rewire.seg;
    nodes[p].edge = plan.rewire.edge;
    let delta = nodes[p].cost - (nodes[new].cost + plan.rewire.edge.total);
    // Costs of the whole subtree drop by the same amount.
    let mut stack = vec![p];
    while let Some(i) = stack.pop() {
        nodes[i].cost -= delta;
        stack.extend(nodes[i].children.iter().copied());
    }
    for u in plan.updates {
        nodes[u.node].seg = u.seg;
        nodes[u.node].data = u.data;
        nodes[u.node].goal_hold = u.hold;
        touched.push(u.node);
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
