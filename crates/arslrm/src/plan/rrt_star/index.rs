//! NEAREST / NEAR over `(x, z, w·q7)` with the periodic arm angle, the
//! portable RNG, SAMPLE and STEER.

use super::{Node, SearchSpace};
use crate::angles::wrap_angle;
use crate::params::PlannerConfig;
use crate::trajectory::delta as edge_delta;
use rand_chacha::ChaCha8Rng;
use rand_core::RngCore;
use rstar::primitives::GeomWithData;
use rstar::RTree;
use std::f64::consts::{PI, TAU};

type Point = GeomWithData<[f64; 3], usize>;

/// The nodes' R*-tree.
pub(super) struct Index {
    pub(super) tree: RTree<Point>,
    pub(super) w: f64,
}

impl Index {
    fn key(&self, q: &[f64; 3]) -> [f64; 3] {
        [q[0], q[1], self.w * q[2]]
    }

    fn dist2(&self, a: &[f64; 3], b: &[f64; 3]) -> f64 {
        let dx = a[0] - b[0];
        let dz = a[1] - b[1];
        let da = self.w * wrap_angle(a[2] - b[2]);
        dx * dx + dz * dz + da * da
    }

    pub(super) fn insert(&mut self, q: &[f64; 3], i: usize) {
        self.tree.insert(GeomWithData::new(self.key(q), i));
    }

    /// The `k` nearest nodes to `q` under the periodic metric, nearest first
    /// (ties by index): the `k` nearest keys to `q`'s and to its copies one
    /// turn up and down, merged. The copies are searched only when they can
    /// matter: every key's arm coordinate is within `w π` of 0, so a copy is
    /// at least `w (π - |q7|)` from every key, and when the `k`-th nearest
    /// key to `q` is nearer than that, no copy's neighbour can enter.
    pub(super) fn k_nearest<D>(&self, nodes: &[Node<D>], q: &[f64; 3], k: usize) -> Vec<usize> {
        let mut found: Vec<(f64, usize)> = Vec::with_capacity(3 * k);
        let key = self.key(q);
        let mut kth2 = 0.0f64;
        for p in self.tree.nearest_neighbor_iter(&key).take(k) {
            let g = p.geom();
            let e2 = (g[0] - key[0]).powi(2) + (g[1] - key[1]).powi(2) + (g[2] - key[2]).powi(2);
            kth2 = kth2.max(e2);
            found.push((self.dist2(&nodes[p.data].q, q), p.data));
        }
        let gap = self.w * (PI - q[2].abs());
        let copies_matter = found.len() < k || !(gap > 0.0 && kth2 < gap * gap * (1.0 - 1e-9));
        if copies_matter {
            for shift in [TAU, -TAU] {
                let mut key = key;
                key[2] += self.w * shift;
                for p in self.tree.nearest_neighbor_iter(&key).take(k) {
                    found.push((self.dist2(&nodes[p.data].q, q), p.data));
                }
            }
        }
        found.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        found.dedup_by_key(|e| e.1);
        found.truncate(k);
        found.into_iter().map(|e| e.1).collect()
    }
}

pub(crate) struct Rng(pub(crate) ChaCha8Rng);

impl Rng {
    pub(crate) fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    pub(super) fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// A valid state: the level footprint at `q` is clear of the scene.
pub(super) fn state_valid(space: &SearchSpace<'_>, q: &[f64; 3]) -> bool {
    crate::plan::edge::level_pose_valid(space.params, space.scene, q)
}

/// SAMPLE: uniform in the limits and the arm circle, or a goal pose.
pub(super) fn sample(space: &SearchSpace<'_>, cfg: &PlannerConfig, rng: &mut Rng) -> [f64; 3] {
    let l = &space.scene.limits;
    if rng.unit() < cfg.goal_bias {
        let th = rng.range(-PI, PI);
        let rad = 0.5 * space.goal.tolerance * rng.unit().sqrt();
        let phi = rng.range(-PI, PI);
        let lb = space.params.l_b;
        let px = space.goal.point[0] + rad * phi.cos();
        let pz = space.goal.point[1] + rad * phi.sin();
        [px - lb * th.cos(), pz + lb * th.sin(), wrap_angle(th)]
    } else {
        [
            rng.range(l.x[0], l.x[1]),
            rng.range(l.z[0], l.z[1]),
            rng.range(-PI, PI),
        ]
    }
}

/// STEER: at most `step_xz` of UAV motion and `step_arm` of arm rotation.
pub(super) fn steer(from: &[f64; 3], to: &[f64; 3], cfg: &PlannerConfig) -> [f64; 3] {
    let d = edge_delta(from, to);
    let lxz = d[0].hypot(d[1]);
    let mut s: f64 = 1.0;
    if lxz > cfg.step_xz {
        s = s.min(cfg.step_xz / lxz);
    }
    if d[2].abs() > cfg.step_arm {
        s = s.min(cfg.step_arm / d[2].abs());
    }
    [
        from[0] + s * d[0],
        from[1] + s * d[1],
        wrap_angle(from[2] + s * d[2]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::cost::EdgeCost;
    use crate::trajectory::Segment;

    fn node(q: [f64; 3]) -> Node<()> {
        Node {
            q,
            parent: 0,
            seg: Segment {
                k0: 0,
                n: 0,
                from: q,
                delta: [0.0; 3],
            },
            edge: EdgeCost::default(),
            cost: 0.0,
            data: (),
            children: Vec::new(),
            goal_hold: None,
        }
    }

    #[test]
    fn k_nearest_is_the_brute_force_k_nearest_on_the_circle() {
        let mut rng = Rng(<ChaCha8Rng as rand_core::SeedableRng>::seed_from_u64(5));
        let w = 0.5;
        let mut index = Index {
            tree: RTree::new(),
            w,
        };
        let mut nodes = Vec::new();
        for i in 0..600 {
            let q = [
                rng.range(-4.0, 4.0),
                rng.range(0.0, 3.0),
                rng.range(-PI, PI),
            ];
            let q = [q[0], q[1], wrap_angle(q[2])];
            nodes.push(node(q));
            index.insert(&q, i);
        }
        for t in 0..400 {
            // Arm angles everywhere, many near the ±π seam.
            let a = if t % 2 == 0 {
                rng.range(-PI, PI)
            } else {
                PI - rng.range(0.0, 0.3) * if t % 4 == 1 { 1.0 } else { -1.0 }
            };
            let q = [rng.range(-4.0, 4.0), rng.range(0.0, 3.0), wrap_angle(a)];
            for k in [1, 7, 30] {
                let mut all: Vec<(f64, usize)> = nodes
                    .iter()
                    .enumerate()
                    .map(|(i, n)| (index.dist2(&n.q, &q), i))
                    .collect();
                all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                let want: Vec<usize> = all.iter().take(k).map(|e| e.1).collect();
                assert_eq!(index.k_nearest(&nodes, &q, k), want, "q {q:?}, k {k}");
            }
        }
    }
}
