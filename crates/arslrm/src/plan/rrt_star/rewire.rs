//! REWIRE: near nodes that get cheaper through a new node. With a
//! path-dependent validator the whole subtree's flight changes, so the new
//! edge and every edge and goal hover below it are re-simulated (siblings in
//! parallel); candidates are validated in parallel and applied in a fixed
//! order, so the tree does not depend on the thread count.

use super::{price_segment, timed_segment, Node, SearchSpace, NO_PARENT};
use crate::params::PlannerConfig;
use crate::plan::cost::EdgeCost;
use crate::plan::edge::EdgeValidator;
use crate::trajectory::Segment;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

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

/// A candidate rewire, validated: new edge and re-simulated subtree.
struct RewirePlan<D> {
    node: usize,
    seg: Segment,
    edge: EdgeCost,
    /// `(node, new seg, new data, new goal hold)` for every node of the subtree, in DFS order.
    updates: Vec<NodeUpdate<D>>,
}

/// Rewires around the nodes inserted in this batch (`fresh`: each new node
/// with its near set); returns `(applied, refused)`.
pub(super) fn rewire_batch<V: EdgeValidator>(
    space: &SearchSpace<'_>,
    cfg: &PlannerConfig,
    v: &V,
    nodes: &mut [Node<V::Data>],
    fresh: &[(usize, Vec<usize>)],
    validations: &AtomicU64,
) -> (u64, u64) {
    let (mut rewires, mut refused) = (0u64, 0u64);
    let ro: &[Node<V::Data>] = nodes;
    let rewire_cands: Vec<(usize, usize, Segment, EdgeCost)> = fresh
        .par_iter()
        .flat_map_iter(|(new, near)| {
            let new = *new;
            let ancestors = ancestors_of(ro, new);
            near.iter().filter_map(move |&p| {
                if p == ro[new].parent || ancestors.contains(&p) {
                    return None;
                }
                // An edge whose lower bound already cannot improve `p` is
                // not priced (the bound never exceeds the price).
                let seg = timed_segment(space, &ro[new].q, ro[new].arrival(), &ro[p].q);
                let lb = space.cost.lower_bound(&seg.delta, seg.n);
                if ro[new].cost + lb >= ro[p].cost - 1e-9 {
                    return None;
                }
                let ec = price_segment(space, &seg);
                (ro[new].cost + ec.total < ro[p].cost - 1e-9).then_some((new, p, seg, ec))
            })
        })
        .collect();
    if rewire_cands.is_empty() {
        return (0, 0);
    }
    let plans: Vec<Option<RewirePlan<V::Data>>> = rewire_cands
        .par_iter()
        .map(|&(new, p, seg, ec)| plan_rewire(space, cfg, v, ro, new, p, seg, ec, validations))
        .collect();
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

#[allow(clippy::too_many_arguments)]
fn plan_rewire<V: EdgeValidator>(
    space: &SearchSpace<'_>,
    cfg: &PlannerConfig,
    v: &V,
    nodes: &[Node<V::Data>],
    new: usize,
    p: usize,
    seg: Segment,
    ec: EdgeCost,
    validations: &AtomicU64,
) -> Option<RewirePlan<V::Data>> {
    if !V::PATH_DEPENDENT {
        validations.fetch_add(1, Ordering::Relaxed);
        v.check_edge(&nodes[new].data, &seg)?;
        return Some(RewirePlan {
            node: p,
            seg,
            edge: ec,
            updates: Vec::new(),
        });
    }
    // Refuse a subtree larger than the cap before simulating anything.
    subtree(nodes, p, cfg.rewire_subtree_max.max(1))?;
    let updates = resimulate(space, v, nodes, p, seg, &nodes[new].data, validations)?;
    Some(RewirePlan {
        node: p,
        seg,
        edge: ec,
        updates,
    })
}

/// Re-simulates node `i` on its new edge `seg` from `parent_data`, then its
/// children (in parallel: each depends only on its own parent), with goal
/// hovers; `None` as soon as any flight fails. Parents come before children
/// in the result, siblings in tree order.
fn resimulate<V: EdgeValidator>(
    space: &SearchSpace<'_>,
    v: &V,
    nodes: &[Node<V::Data>],
    i: usize,
    seg: Segment,
    parent_data: &V::Data,
    validations: &AtomicU64,
) -> Option<Vec<NodeUpdate<V::Data>>> {
    validations.fetch_add(1, Ordering::Relaxed);
    let d = v.check_edge(parent_data, &seg)?;
    let hold = if nodes[i].goal_hold.is_some() {
        validations.fetch_add(1, Ordering::Relaxed);
        Some(v.check_hold(&d, &seg, space.hold_steps)?)
    } else {
        None
    };
    let below: Vec<Vec<NodeUpdate<V::Data>>> = nodes[i]
        .children
        .par_iter()
        .map(|&c| {
            let s = Segment {
                k0: seg.k_end(),
                ..nodes[c].seg
            };
            resimulate(space, v, nodes, c, s, &d, validations)
        })
        .collect::<Option<Vec<_>>>()?;
    let mut out = Vec::with_capacity(1 + below.iter().map(Vec::len).sum::<usize>());
    out.push((i, seg, d, hold));
    out.extend(below.into_iter().flatten());
    Some(out)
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
