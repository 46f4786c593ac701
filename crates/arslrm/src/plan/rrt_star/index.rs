//! NEAREST / NEAR over `(x, z, w·q7)` with the periodic arm angle (a scan
//! of every node while the tree is young, then a grid), the portable RNG,
//! SAMPLE and STEER.

use super::{rank, SearchSpace};
use crate::angles::wrap_angle;
use crate::math;
use crate::params::PlannerConfig;
use crate::scene::Limits;
use crate::trajectory::delta as edge_delta;
use rand_chacha::ChaCha8Rng;
use rand_core::RngCore;
use std::f64::consts::{PI, TAU};

/// Cells of a new tree's grid.
const FIRST_CELLS: usize = 64;

/// Nodes per cell, on average, at which the grid is rebuilt finer (to
/// `REGRID_NODES / 2` per cell): the search visits few cells and few nodes
/// per cell (measured on the bridge: ~1.5 per cell or ~16 both cost more).
const REGRID_NODES: usize = 8;

/// Nodes up to which NEAREST / NEAR scan every node (four to an AVX2
/// register where the CPU has them) instead of visiting the grid: a young
/// tree's whole scan costs less than the grid's box walk, and MP-ARM's
/// first solution on the bridge comes in that range (the measurements
/// behind the threshold are in CHANGELOG).
const SCAN_NODES: usize = 512;

/// Room \[m\] taken off a cell's or a region's distance before it rules
/// anything out: far above the rounding of coordinates of tens of metres.
const SLACK: f64 = 1e-9;

/// NEAREST / NEAR: the nodes in a uniform grid of cubic cells over
/// `(x, z, w·q7)` (edge `h` in `x`, `z`; `h / w` or a little more in `q7`),
/// periodic in the arm angle. A query visits the cells box by growing box
/// around its own cell, skips cells whose distance already exceeds the
/// `k`-th nearest found, and stops once no unvisited cell can hold one.
/// The outermost cells also hold nodes beyond the limits (the root may be).
/// The grid is rebuilt finer as the tree grows ([`REGRID_NODES`]). Up to
/// [`SCAN_NODES`] nodes a query scans them all instead (the same answer).
pub(super) struct Index {
    w: f64,
    limits: Limits,
    /// Lower corner of the grid in `(x, z)` \[m\].
    lo: [f64; 2],
    /// Cell edge in `x` and `z` \[m\], and its inverse.
    h: f64,
    inv_h: f64,
    /// Cell width in `q7` \[rad\].
    da: f64,
    /// Cells along `x`, `z` and `q7`.
    n: [usize; 3],
    /// The nodes `(q, index)` per cell, `x` fastest, then `z`, then `q7`
    /// (their configurations kept here, next to each other, for the search).
    cells: Vec<Vec<([f64; 3], usize)>>,
    /// Every node's `x`, `z`, `q7` and index, in insertion order (the scan
    /// of a young tree, [`SCAN_NODES`]; not kept beyond it).
    scan: [Vec<f64>; 3],
    scan_ids: Vec<usize>,
    len: usize,
    /// Node count at which the grid is rebuilt.
    regrid_at: usize,
}

/// Offers `e` (a node's squared distance and index) to `best`, the `k`
/// nearest so far in [`rank`] order: kept, in order, if it ranks among them.
#[inline]
fn offer(best: &mut Vec<(f64, usize)>, k: usize, e: (f64, usize)) {
    if best.len() < k || rank(e, best[k - 1]).is_lt() {
        let at = best.partition_point(|b| rank(*b, e).is_lt());
        best.insert(at, e);
        best.truncate(k);
    }
}

/// Distance from `t` to cell `i` of `n` along one axis (`[lo + i h,
/// lo + (i + 1) h]`, the first and last cells open outwards).
#[inline]
fn axis_gap(t: f64, lo: f64, h: f64, i: usize, n: usize) -> f64 {
    let a = lo + i as f64 * h;
    let b = a + h;
    if i > 0 && t < a {
        a - t
    } else if i + 1 < n && t > b {
        t - b
    } else {
        0.0
    }
}

/// `g - SLACK` squared, or 0: a lower bound on a distance `g` computed with rounding.
#[inline]
fn shrunk2(g: f64) -> f64 {
    let g = (g - SLACK).max(0.0);
    g * g
}

impl Index {
    /// An empty index over the operational limits with arm weight `w`.
    pub(super) fn new(limits: &Limits, w: f64) -> Self {
        Self::with_cells(limits, w, FIRST_CELLS)
    }

    /// An empty index of about `cells` cubic cells over the limits.
    fn with_cells(limits: &Limits, w: f64, cells: usize) -> Self {
        let (lx, lz) = (limits.x[1] - limits.x[0], limits.z[1] - limits.z[0]);
        let la = TAU * w;
        let c = cells as f64;
        let mut h = math::cbrt(lx * lz * la / c);
        if !(la >= h && h > 0.0) {
            // The arm coordinate spans less than a cell: a grid in (x, z).
            h = (lx * lz / c).sqrt();
        }
        let cells_along = |l: f64| ((l / h).ceil() as usize).clamp(1, cells);
        let na = ((la / h).floor() as usize).clamp(1, cells);
        let n = [cells_along(lx), cells_along(lz), na];
        let total = n[0] * n[1] * n[2];
        Self {
            w,
            limits: *limits,
            lo: [limits.x[0], limits.z[0]],
            h,
            inv_h: 1.0 / h,
            da: TAU / na as f64,
            n,
            cells: vec![Vec::new(); total],
            scan: Default::default(),
            scan_ids: Vec::new(),
            len: 0,
            regrid_at: total * REGRID_NODES,
        }
    }

    /// The cell `[ix, iz, ia]` holding `q` (`q7` in `(-π, π]`).
    fn cell(&self, q: &[f64; 3]) -> [usize; 3] {
        let at = |t: f64, n: usize| (t.max(0.0) as usize).min(n - 1);
        [
            at((q[0] - self.lo[0]) * self.inv_h, self.n[0]),
            at((q[1] - self.lo[1]) * self.inv_h, self.n[1]),
            at((q[2] + PI) / self.da, self.n[2]),
        ]
    }

    fn slot(&self, [ix, iz, ia]: [usize; 3]) -> usize {
        (ia * self.n[1] + iz) * self.n[0] + ix
    }

    /// Distance in the arm coordinate from `q7` to arm cell `j`
    /// (`[-π + j da, -π + (j + 1) da]`, on the circle).
    fn arm_gap(&self, q7: f64, j: usize) -> f64 {
        if self.n[2] == 1 {
            return 0.0;
        }
        let a = -PI + j as f64 * self.da;
        let b = a + self.da;
        if (a..=b).contains(&q7) {
            0.0
        } else {
            self.w * wrap_angle(a - q7).abs().min(wrap_angle(q7 - b).abs())
        }
    }

    fn dist2(&self, a: &[f64; 3], b: &[f64; 3]) -> f64 {
        let dx = a[0] - b[0];
        let dz = a[1] - b[1];
        let da = self.w * wrap_angle(a[2] - b[2]);
        dx * dx + dz * dz + da * da
    }

    pub(super) fn insert(&mut self, q: &[f64; 3], i: usize) {
        if self.len >= self.regrid_at {
            let mut finer = Self::with_cells(&self.limits, self.w, 2 * self.len / REGRID_NODES);
            for (q, i) in self.cells.drain(..).flatten() {
                finer.place(&q, i);
            }
            finer.len = self.len;
            finer.scan = std::mem::take(&mut self.scan);
            finer.scan_ids = std::mem::take(&mut self.scan_ids);
            *self = finer;
        }
        self.place(q, i);
        if self.len < SCAN_NODES {
            for (c, v) in self.scan.iter_mut().zip(q) {
                c.push(*v);
            }
            self.scan_ids.push(i);
        }
        self.len += 1;
    }

    /// Puts node `i` at `q` into its grid cell.
    fn place(&mut self, q: &[f64; 3], i: usize) {
        let slot = self.slot(self.cell(q));
        self.cells[slot].push((*q, i));
    }

    /// [`Index::k_nearest`] of a young tree ([`SCAN_NODES`]): every node's
    /// distance, four at a time where the CPU has AVX2 (the same operations
    /// as [`Index::dist2`], so the same bits), ranked as the grid ranks them.
    fn k_nearest_scan(&self, q: &[f64; 3], k: usize) -> Vec<usize> {
        let mut best: Vec<(f64, usize)> = Vec::with_capacity(k + 1);
        #[cfg(target_arch = "x86_64")]
        let done = if crate::trig::x4::avx2() {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { self.scan_x4(q, k, &mut best) }
        } else {
            0
        };
        #[cfg(not(target_arch = "x86_64"))]
        let done = 0;
        for j in done..self.scan_ids.len() {
            let p = [self.scan[0][j], self.scan[1][j], self.scan[2][j]];
            offer(&mut best, k, (self.dist2(&p, q), self.scan_ids[j]));
        }
        best.into_iter().map(|e| e.1).collect()
    }

    /// The scan's whole registers: each node's [`Index::dist2`] to `q`, four
    /// at a time, [`offer`]ed to `best` where it could rank among the `k`
    /// nearest; returns how many nodes it covered.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn scan_x4(&self, q: &[f64; 3], k: usize, best: &mut Vec<(f64, usize)>) -> usize {
        use crate::trig::x4::V;
        use std::arch::x86_64::_CMP_LE_OQ;
        let n = self.scan_ids.len() / 4 * 4;
        let v = V::from_array([0.0; 4]);
        let (qx, qz, qa) = (v.splat(q[0]), v.splat(q[1]), v.splat(q[2]));
        let (w, pi, tau) = (v.splat(self.w), v.splat(PI), v.splat(TAU));
        let minus_pi = v.splat(-PI);
        // The k-th distance so far (+∞ until there are k): a node farther
        // cannot rank (a tie goes to `offer`, which breaks it by index).
        let mut bar = v.splat(f64::INFINITY);
        for at in (0..n).step_by(4) {
            let dx = V::load(&self.scan[0], at).sub(qx);
            let dz = V::load(&self.scan[1], at).sub(qz);
            // `wrap_angle(a - q7)`: `a - τ ⌊(a + π) / τ⌋`, then `+ τ` at or below -π.
            let d = V::load(&self.scan[2], at).sub(qa);
            let wr = d.sub(tau.mul(d.add(pi).div(tau).floor()));
            let wr = V::select(wr.cmp::<_CMP_LE_OQ>(minus_pi), wr.add(tau), wr);
            let da = w.mul(wr);
            let d2 = dx.mul(dx).add(dz.mul(dz)).add(da.mul(da));
            let mut m = d2.cmp::<_CMP_LE_OQ>(bar).bits();
            if m == 0 {
                continue;
            }
            let d2 = d2.to_array();
            while m != 0 {
                let l = m.trailing_zeros() as usize;
                m &= m - 1;
                offer(best, k, (d2[l], self.scan_ids[at + l]));
            }
            if best.len() == k {
                bar = v.splat(best[k - 1].0);
            }
        }
        n
    }

    /// The `k` nearest nodes to `q` under the periodic metric, nearest first
    /// (ties by index), exactly as a brute-force search ranks them.
    pub(super) fn k_nearest(&self, q: &[f64; 3], k: usize) -> Vec<usize> {
        let k = k.min(self.len);
        if k == 0 {
            return Vec::new();
        }
        if self.len <= SCAN_NODES {
            return self.k_nearest_scan(q, k);
        }
        let mut best: Vec<(f64, usize)> = Vec::with_capacity(k + 1);
        let c = self.cell(q);
        let [nx, nz, na] = self.n;
        let mut s = 0usize;
        loop {
            let (x0, x1) = (c[0].saturating_sub(s), (c[0] + s).min(nx - 1));
            let (z0, z1) = (c[1].saturating_sub(s), (c[1] + s).min(nz - 1));
            // The box of radius `s` covers every arm cell.
            let arm_full = 2 * s + 1 >= na;
            for iz in z0..=z1 {
                let gz2 = shrunk2(axis_gap(q[1], self.lo[1], self.h, iz, nz));
                for ix in x0..=x1 {
                    let gxz2 = gz2 + shrunk2(axis_gap(q[0], self.lo[0], self.h, ix, nx));
                    if best.len() == k && gxz2 > best[k - 1].0 {
                        continue;
                    }
                    // The arm cells new to this column at radius `s`: all
                    // of the box's on its faces in (x, z), else its two ends.
                    let face = ix.abs_diff(c[0]) == s || iz.abs_diff(c[1]) == s;
                    let (from, to): (isize, isize) = match (face, arm_full) {
                        (true, true) => (0, na as isize - 1),
                        (true, false) => (-(s as isize), s as isize),
                        (false, _) if 2 * s > na => continue,
                        (false, true) => (s as isize, (na - s) as isize),
                        (false, false) => (-(s as isize), s as isize),
                    };
                    let step = if !face && !arm_full {
                        2 * s as isize
                    } else {
                        1
                    };
                    let mut d = from;
                    while d <= to {
                        let j = (c[2] as isize + d).rem_euclid(na as isize) as usize;
                        d += step;
                        let lb2 = gxz2 + shrunk2(self.arm_gap(q[2], j));
                        if best.len() == k && lb2 > best[k - 1].0 {
                            continue;
                        }
                        for (p, i) in &self.cells[self.slot([ix, iz, j])] {
                            offer(&mut best, k, (self.dist2(p, q), *i));
                        }
                    }
                }
            }
            let all = x0 == 0 && x1 == nx - 1 && z0 == 0 && z1 == nz - 1 && arm_full;
            if all {
                break;
            }
            if best.len() == k {
                // Every unvisited node lies beyond a face of the box.
                let mut reach = f64::INFINITY;
                if x0 > 0 {
                    reach = reach.min(q[0] - (self.lo[0] + x0 as f64 * self.h));
                }
                if x1 + 1 < nx {
                    reach = reach.min(self.lo[0] + (x1 + 1) as f64 * self.h - q[0]);
                }
                if z0 > 0 {
                    reach = reach.min(q[1] - (self.lo[1] + z0 as f64 * self.h));
                }
                if z1 + 1 < nz {
                    reach = reach.min(self.lo[1] + (z1 + 1) as f64 * self.h - q[1]);
                }
                if !arm_full {
                    let a0 = -PI + (c[2] as f64 - s as f64) * self.da;
                    let a1 = -PI + (c[2] + s + 1) as f64 * self.da;
                    reach = reach.min(self.w * (q[2] - a0).min(a1 - q[2]));
                }
                if reach > SLACK && best[k - 1].0 < shrunk2(reach) {
                    break;
                }
            }
            s += 1;
        }
        best.into_iter().map(|e| e.1).collect()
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

/// A valid state, by the strength's [`StateValidity`](crate::plan::StateValidity).
pub(super) fn state_valid(space: &SearchSpace<'_>, q: &[f64; 3]) -> bool {
    space.valid.is_valid(q)
}

/// SAMPLE: uniform in the limits and the arm circle, or a goal pose.
pub(super) fn sample(space: &SearchSpace<'_>, cfg: &PlannerConfig, rng: &mut Rng) -> [f64; 3] {
    let l = &space.scene.limits;
    if rng.unit() < cfg.goal_bias {
        let th = rng.range(-PI, PI);
        let rad = 0.5 * space.goal.tolerance * rng.unit().sqrt();
        let phi = rng.range(-PI, PI);
        let lb = space.params.l_b;
        let px = space.goal.point[0] + rad * math::cos(phi);
        let pz = space.goal.point[1] + rad * math::sin(phi);
        [
            px - lb * math::cos(th),
            pz + lb * math::sin(th),
            wrap_angle(th),
        ]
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
    let lxz = math::hypot(d[0], d[1]);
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
    use super::super::Node;
    use super::*;
    use crate::cost::EdgeCost;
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
        let limits = Limits {
            x: [-4.0, 4.0],
            z: [0.0, 3.0],
        };
        // The default weight, none (a grid in (x, z)) and a heavy one (many
        // arm cells); some nodes and queries beyond the limits. Queried as
        // the tree grows: the scan of a young tree (up to SCAN_NODES, whole
        // registers and a tail), and the grid beyond it.
        for w in [0.5, 0.0, 7.0] {
            let mut index = Index::new(&limits, w);
            let first_grid = index.n;
            let mut nodes = Vec::new();
            let mut asked = [false; 6];
            for i in 0..1500 {
                let q = [
                    rng.range(-4.5, 4.5),
                    rng.range(-0.3, 3.3),
                    rng.range(-PI, PI),
                ];
                let q = [q[0], q[1], wrap_angle(q[2])];
                // Every 50th node twice: a tie broken by index.
                for _ in 0..1 + usize::from(i % 50 == 7) {
                    index.insert(&q, nodes.len());
                    nodes.push(node(q));
                }
                let at = [3, 101, SCAN_NODES - 1, SCAN_NODES, SCAN_NODES + 1, 1500];
                let Some(stage) = (0..at.len()).find(|&j| !asked[j] && nodes.len() >= at[j]) else {
                    continue;
                };
                asked[stage] = true;
                for t in 0..[40, 40, 60, 60, 60, 400][stage] {
                    // Arm angles everywhere, many near the ±π seam.
                    let a = if t % 2 == 0 {
                        rng.range(-PI, PI)
                    } else {
                        PI - rng.range(0.0, 0.3) * if t % 4 == 1 { 1.0 } else { -1.0 }
                    };
                    let q = [rng.range(-5.0, 5.0), rng.range(-0.5, 3.5), wrap_angle(a)];
                    // A query on a node: distance 0, and the tie of a twin.
                    let q = if t % 9 == 4 {
                        nodes[t % nodes.len()].q
                    } else {
                        q
                    };
                    for k in [1, 7, 30, 2000] {
                        let mut all: Vec<(f64, usize)> = nodes
                            .iter()
                            .enumerate()
                            .map(|(i, n)| (index.dist2(&n.q, &q), i))
                            .collect();
                        all.sort_by(|a, b| rank(*a, *b));
                        let want: Vec<usize> = all.iter().take(k).map(|e| e.1).collect();
                        let got = index.k_nearest(&q, k);
                        assert_eq!(got, want, "w {w}, {} nodes, q {q:?}, k {k}", nodes.len());
                    }
                }
            }
            assert_eq!(asked, [true; 6], "every stage queried");
            assert_ne!(index.n, first_grid, "the grid was rebuilt finer");
        }
    }
}
