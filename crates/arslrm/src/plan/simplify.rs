//! Path simplification after RRT* (after OMPL's `PathSimplifier`): shortcuts
//! and node pulls that lower the cost are kept when the changed path is still
//! valid **for the same validator**. For closed-loop validators every changed
//! edge, every edge after it (re-timed) and the goal hover are re-simulated
//! from the stored state of the last unchanged node, so the simplified path
//! is again exactly what was validated. This is what lets each planner find
//! the most efficient path *it* considers safe: MP-ARM tightens up to the
//! geometric margin, MP-ARM-ADA only as far as the flight with aerodynamics
//! stays clear.
//!
//! Candidates are drawn from a seeded ChaCha8 stream in batches of a fixed
//! size (closed-loop ones validated in parallel, geometric ones in order)
//! and the first valid one in draw order is taken: the result does not
//! depend on the thread count.

use super::edge::EdgeValidator;
use super::rrt_star::{edge_between, Node, Rng, SearchSpace};
use crate::cost::EdgeCost;
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};
use rayon::prelude::*;

const BATCH: usize = 4;

/// A path through the tree: root first, each node with its incoming edge.
pub(crate) type Path<D> = Vec<Node<D>>;

/// A validated changed path and the state at the end of its goal hover.
type Checked<D> = Option<(Path<D>, D)>;

/// Simplifies `path` (root first; the last node is the goal, whose hover
/// state is `hold`) by two moves: *shortcut* (drop the nodes between `i` and
/// `j`) and *pull* (move node `i` half-way, or a quarter of the way, towards
/// the midpoint of its neighbours, which tightens the path around corners).
/// A move is kept when it lowers the cost and the same validator accepts the
/// changed path. Returns the new path, its hover end state and the number of
/// moves applied.
pub(crate) fn shortcut<V: EdgeValidator>(
    space: &SearchSpace<'_>,
    v: &V,
    mut path: Path<V::Data>,
    mut hold: V::Data,
    attempts: usize,
    seed: u64,
) -> (Path<V::Data>, V::Data, usize) {
    let mut rng = Rng(ChaCha8Rng::seed_from_u64(seed ^ 0x5348_4f52_5443_5554));
    let mut applied = 0;
    let mut done = 0;
    while done < attempts && path.len() > 2 {
        let m = path.len() - 1;
        let moves: Vec<(usize, Vec<[f64; 3]>)> = (0..BATCH)
            .map(|_| {
                if rng.unit() < 0.5 {
                    // Shortcut: keep ..=i, continue with P_j ..= P_m.
                    let i = (rng.0.next_u64() % (m as u64 - 1)) as usize;
                    let j = i + 2 + (rng.0.next_u64() % (m - i - 1) as u64) as usize;
                    (i, path[j..].iter().map(|n| n.q).collect())
                } else {
                    // Pull node i (not the root, not the goal) towards its neighbours.
                    let i = 1 + (rng.0.next_u64() % (m as u64 - 1).max(1)) as usize;
                    let lam = if rng.unit() < 0.5 { 0.5 } else { 0.25 };
                    let (a, b, c) = (path[i - 1].q, path[i].q, path[i + 1].q);
                    let d_ab = crate::trajectory::delta(&b, &a);
                    let d_cb = crate::trajectory::delta(&b, &c);
                    let mut q = [0.0; 3];
                    for k in 0..3 {
                        q[k] = b[k] + lam * 0.5 * (d_ab[k] + d_cb[k]);
                    }
                    q[2] = crate::angles::wrap_angle(q[2]);
                    let mut qs = vec![q];
                    qs.extend(path[i + 1..].iter().map(|n| n.q));
                    (i - 1, qs)
                }
            })
            .collect();
        done += BATCH;
        let old_cost = path[m].cost;
        // The first cheaper valid move in draw order. Closed-loop moves are
        // flown in parallel; geometric ones are too cheap to hand out, and
        // in order the search stops at the first that succeeds.
        let found = if !V::PRICE_ALL {
            moves
                .iter()
                .find_map(|(k, qs)| try_path(space, v, &path, *k, qs, old_cost))
        } else {
            let results: Vec<Checked<V::Data>> = moves
                .par_iter()
                .map(|(k, qs)| try_path(space, v, &path, *k, qs, old_cost))
                .collect();
            results.into_iter().flatten().next()
        };
        if let Some((p, h)) = found {
            path = p;
            hold = h;
            applied += 1;
        }
    }
    (path, hold, applied)
}

/// Keeps `path[..=k]` and continues through `qs`; returns the validated path
/// and its hover end state when it is cheaper than `old_cost`.
fn try_path<V: EdgeValidator>(
    space: &SearchSpace<'_>,
    v: &V,
    path: &Path<V::Data>,
    k: usize,
    qs: &[[f64; 3]],
    old_cost: f64,
) -> Checked<V::Data> {
    // Price first (cheap), validate only a cheaper path.
    let mut out: Path<V::Data> = path[..=k].to_vec();
    let mut cost = path[k].cost;
    let mut plan = Vec::with_capacity(qs.len());
    let mut from = path[k].q;
    let mut k0 = path[k].arrival();
    for q in qs {
        let (seg, ec) = edge_between(space, &from, k0, q);
        cost += ec.total;
        plan.push((*q, seg, ec, cost));
        from = *q;
        k0 = seg.k_end();
    }
    if cost >= old_cost - 1e-9 {
        return None;
    }
    let mut data = path[k].data.clone();
    for (q, seg, ec, c) in plan {
        data = v.check_edge(&data, &seg)?;
        out.push(node(q, out.len() - 1, seg, ec, c, data.clone()));
    }
    let last = out.last()?;
    let hold = v.check_hold(&last.data, &last.seg, space.hold_steps)?;
    Some((out, hold))
}

fn node<D>(
    q: [f64; 3],
    parent: usize,
    seg: crate::trajectory::Segment,
    edge: EdgeCost,
    cost: f64,
    data: D,
) -> Node<D> {
    Node {
        q,
        parent,
        seg,
        edge,
        cost,
        data,
        children: Vec::new(),
        goal_hold: None,
    }
}
