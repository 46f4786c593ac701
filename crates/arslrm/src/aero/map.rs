//! The τ-map of a scene (Fig. 9, 15): a grid precomputed over the operational
//! limits for fast lookups in the closed-loop simulation.
//!
//! Interpolating τ itself cannot be accurate near a surface: close to the
//! non-flyable band τ'' reaches ~6000 m⁻², so a 1e-3 bilinear error would
//! need 1 mm cells. The map therefore stores, per grid node, *which surface*
//! is nearest on each side (ids into [`SceneTau`]'s floor and ceiling lists).
//! A lookup reads its cell, which holds the surface its four corners agree
//! on: that one surface is evaluated in closed form (distance and disk
//! coverage, O(1)); where that surface is flat and covers the whole disk of
//! every rotor centred in the cell, the cell also holds its height and the
//! lookup is the vertical gap alone (coverage 1). Where the corners
//! disagree — a cell in which the nearest surface changes — the lookup
//! falls back to the exact scan. The result equals the exact evaluation
//! except for features smaller than a cell.

use super::{AeroModel, SceneTau, Surface, TauField, TauSample};
use crate::geometry::P2;

const NONE: u32 = u32::MAX;
/// A cell whose corners disagree on the nearest surface.
const MIXED: u32 = u32::MAX - 1;

/// One grid cell: per side (below, above) the surface its four corners
/// agree on, and the height of that surface where it is flat and covers
/// the whole disk of every rotor centred in the cell.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Cell {
    /// `[below, above]`: the surface's height \[m\] where a lookup needs
    /// only the vertical gap (its coverage is 1); `+∞` below and `-∞` above
    /// where it does not, so that no gap there is positive.
    flat: [f64; 2],
    /// `[below_id, above_id]`: the id the cell's four corner nodes agree
    /// on, `NONE` when they agree there is none, `MIXED` when they disagree.
    id: [u32; 2],
}

/// Heights of [`Cell::flat`] that give no positive gap.
const NOT_FLAT: [f64; 2] = [f64::INFINITY, f64::NEG_INFINITY];

/// Precomputed nearest-surface grid over a box, with exact fallback.
#[derive(Clone, Debug)]
pub struct TauMap {
    exact: SceneTau,
    origin: P2,
    h: f64,
    inv_h: f64,
    nx: usize,
    nz: usize,
    /// The cells, `nx - 1` per row, row-major in x.
    cells: Vec<Cell>,
}

impl TauMap {
    /// Builds the map of `exact` over `[x0, x1] × [z0, z1]` with cell size `h`
    /// \[m\]. Rows are built in parallel (each node is a pure function of its
    /// position: the map does not depend on the thread count). A plan whose
    /// planner reads τ waits for it; MP-ARM and MP-ARM-DA build it beside
    /// their search (`World::new_beside`).
    pub fn new(exact: SceneTau, x: [f64; 2], z: [f64; 2], h: f64) -> Self {
        use rayon::prelude::*;
        let nx = (((x[1] - x[0]) / h).ceil() as usize).max(1) + 1;
        let nz = (((z[1] - z[0]) / h).ceil() as usize).max(1) + 1;
        let node = |i: usize, j: usize| -> [u32; 2] {
            let p = [x[0] + i as f64 * h, z[0] + j as f64 * h];
            let b = exact.nearest(true, p).map_or(NONE, |s| s.id);
            let a = exact.nearest(false, p).map_or(NONE, |s| s.id);
            [b, a]
        };
        let ids: Vec<[u32; 2]> = (0..nz)
            .into_par_iter()
            .flat_map_iter(|j| (0..nx).map(move |i| node(i, j)))
            .collect();
        let exact_ref = &exact;
        let cells: Vec<Cell> = (0..nz - 1)
            .into_par_iter()
            .flat_map_iter(|j| {
                let ids = &ids;
                (0..nx - 1).map(move |i| {
                    let c0 = j * nx + i;
                    let corner = [c0, c0 + 1, c0 + nx, c0 + nx + 1];
                    let id: [u32; 2] = std::array::from_fn(|k| {
                        let id = ids[c0][k];
                        if corner.iter().all(|&c| ids[c][k] == id) {
                            id
                        } else {
                            MIXED
                        }
                    });
                    let xs = [x[0] + i as f64 * h, x[0] + (i + 1) as f64 * h];
                    let flat = std::array::from_fn(|k| {
                        exact_ref
                            .flat_over(k == 0, id[k], xs)
                            .unwrap_or(NOT_FLAT[k])
                    });
                    Cell { flat, id }
                })
            })
            .collect();
        Self {
            exact,
            origin: [x[0], z[0]],
            h,
            inv_h: 1.0 / h,
            nx,
            nz,
            cells,
        }
    }

    /// A map without cells over `exact`: every lookup is the exact
    /// evaluation (which a built map equals but for features smaller than a
    /// cell), only slower. What a world holds while its map is built beside
    /// work that reads no τ.
    pub(crate) fn exact_only(exact: SceneTau) -> Self {
        Self {
            exact,
            origin: [0.0; 2],
            h: f64::INFINITY,
            inv_h: 0.0,
            nx: 1,
            nz: 1,
            cells: Vec::new(),
        }
    }

    /// The exact evaluator behind the map.
    pub fn exact(&self) -> &SceneTau {
        &self.exact
    }

    /// Grid node coordinates `(xs, zs)` \[m\].
    pub fn nodes(&self) -> (Vec<f64>, Vec<f64>) {
        let xs = (0..self.nx)
            .map(|i| self.origin[0] + i as f64 * self.h)
            .collect();
        let zs = (0..self.nz)
            .map(|j| self.origin[1] + j as f64 * self.h)
            .collect();
        (xs, zs)
    }

    /// Cell size \[m\].
    pub fn resolution(&self) -> f64 {
        self.h
    }

    /// One side at `p` in cell `cell`: the corners' surface in closed form,
    /// or the exact scan where they disagree (or that surface is not over `p`).
    #[inline]
    fn side(&self, below: bool, k: usize, cell: usize, p: P2) -> Option<Surface> {
        match self.cells[cell].id[k] {
            NONE => None,
            MIXED => self.exact.nearest(below, p),
            id => self
                .exact
                .surface_at(below, id, p)
                .or_else(|| self.exact.nearest(below, p)),
        }
    }

    /// τ sample at a rotor centre (same fields as [`SceneTau::sample`]).
    #[inline]
    pub fn sample(&self, p: P2) -> TauSample {
        self.sample_with(&self.exact.model, p)
    }

    /// τ sample of the same surfaces under another per-rotor model `m` (other
    /// coefficients, same rotor radius and switches): the map stores geometry
    /// only, so a perturbed world needs no map of its own.
    #[inline]
    pub fn sample_with(&self, m: &AeroModel, p: P2) -> TauSample {
        let (below, above) = self.surfaces(m, p);
        m.combine(below, above)
    }

    /// [`TauMap::sample_with`]'s `tau` alone, bit for bit: what the
    /// simulator's aerodynamic block reads at each rotor.
    #[inline]
    pub fn tau_with(&self, m: &AeroModel, p: P2) -> f64 {
        self.tau_at(m, p)
    }

    /// [`TauMap::tau_with`] at both rotor centres, bit for bit. The hot
    /// path of the aerodynamic block: each side's factor is computed in
    /// place from the cell's surface (no [`Surface`] goes through memory),
    /// and only a mixed cell or a point off the grid takes the exact scan.
    #[inline(always)]
    pub fn tau_pair_with(&self, m: &AeroModel, l: P2, r: P2) -> (f64, f64) {
        debug_assert_eq!(
            m.r, self.exact.model.r,
            "the map was built for one rotor radius"
        );
        (self.tau_at(m, l), self.tau_at(m, r))
    }

    /// [`TauMap::tau_with`] by the hot path of [`TauMap::tau_pair_with`].
    #[inline(always)]
    fn tau_at(&self, m: &AeroModel, p: P2) -> f64 {
        // `AeroModel::tau_of` of the surfaces (a side without one, `f = 0`,
        // gives 1 as a missing surface does).
        let [db, fb, da, fa] = self.lane_sides_with(m, p);
        m.side(true, db, fb).0 * m.side(false, da, fa).0
    }

    /// [`TauMap::surfaces`] under `m` as `aero::lane_sides` writes them: what
    /// [`TauMap::tau_pair_with`] and the lanes' aerodynamic block read. No
    /// [`Surface`] goes through memory, and only a mixed cell or a point off
    /// the grid takes the exact scan.
    #[inline(always)]
    pub(crate) fn lane_sides_with(&self, m: &AeroModel, p: P2) -> [f64; 4] {
        let Some(cell) = self.cell(p) else {
            return self.lane_sides_exact(m, p);
        };
        let (db, fb) = self.lane_side(m.ground, true, cell, p);
        let (da, fa) = self.lane_side(m.ceiling, false, cell, p);
        [db, fb, da, fa]
    }

    /// One side of [`TauMap::lane_sides_with`] in cell `cell` (`on`: the
    /// model looks at that side).
    #[inline(always)]
    fn lane_side(&self, on: bool, below: bool, cell: usize, p: P2) -> (f64, f64) {
        if !on {
            return (1.0, 0.0);
        }
        let c = &self.cells[cell];
        let k = usize::from(!below);
        // A flat surface over the whole disk: `SceneTau::surface_at`'s gap
        // and coverage (1) without reading the surface.
        let h = c.flat[k];
        let d = if below { p[1] - h } else { h - p[1] };
        if d > 0.0 {
            return (d, 1.0);
        }
        match c.id[k] {
            NONE => (1.0, 0.0),
            MIXED => self.lane_side_exact(below, p),
            id => match self.exact.surface_at(below, id, p) {
                Some(s) => (s.d, s.f),
                None => self.lane_side_exact(below, p),
            },
        }
    }

    /// [`TauMap::lane_side`] by the exact scan.
    #[cold]
    #[inline(never)]
    fn lane_side_exact(&self, below: bool, p: P2) -> (f64, f64) {
        let [d, f, ..] = super::lane_sides(self.exact.nearest(below, p), None);
        (d, f)
    }

    /// [`TauMap::lane_sides_with`] off the grid (or at NaN).
    #[cold]
    #[inline(never)]
    fn lane_sides_exact(&self, m: &AeroModel, p: P2) -> [f64; 4] {
        let (below, above) = self.exact.surfaces_with(m, p);
        super::lane_sides(below, above)
    }

    /// The grid cell holding `p`, or `None` off the grid (or at NaN).
    #[inline(always)]
    fn cell(&self, p: P2) -> Option<usize> {
        let fx = (p[0] - self.origin[0]) * self.inv_h;
        let fz = (p[1] - self.origin[1]) * self.inv_h;
        if !(fx >= 0.0 && fz >= 0.0) {
            return None;
        }
        let (i, j) = (fx as usize, fz as usize);
        if i + 1 >= self.nx || j + 1 >= self.nz {
            return None;
        }
        Some(j * (self.nx - 1) + i)
    }

    /// The surfaces below and above a rotor at `p` that `m` looks at.
    #[inline]
    fn surfaces(&self, m: &AeroModel, p: P2) -> (Option<Surface>, Option<Surface>) {
        debug_assert_eq!(
            m.r, self.exact.model.r,
            "the map was built for one rotor radius"
        );
        // Outside the grid (or NaN): exact evaluation.
        let Some(cell) = self.cell(p) else {
            return self.exact.surfaces_with(m, p);
        };
        let below = if m.ground {
            self.side(true, 0, cell, p)
        } else {
            None
        };
        let above = if m.ceiling {
            self.side(false, 1, cell, p)
        } else {
            None
        };
        (below, above)
    }
}

impl TauField for TauMap {
    #[inline]
    fn tau(&self, p: P2) -> f64 {
        self.tau_with(&self.exact.model, p)
    }
    #[inline(always)]
    fn tau_pair(&self, l: P2, r: P2) -> (f64, f64) {
        self.tau_pair_with(&self.exact.model, l, r)
    }
    fn lane_model(&self) -> Option<&AeroModel> {
        Some(&self.exact.model)
    }
    #[inline(always)]
    fn lane_sides(&self, p: P2) -> [f64; 4] {
        self.lane_sides_with(&self.exact.model, p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::AeroConfig;
    use crate::scene::{Limits, Obstacle, Scene};

    /// What the lanes' aerodynamic block reads at `p` (the surfaces under
    /// the field's lane model) gives its τ, bit for bit: the map's, the
    /// exact field's, and the map's under another model (a perturbed world).
    fn lane_reading_is_tau(map: &TauMap, exact: &SceneTau, other: &AeroModel, p: P2) {
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        // The lanes' block reads `lane_sides`; `lane_sides` of the
        // surfaces is what it reads in each field.
        let (below, above) = map.surfaces(&map.exact.model, p);
        let want = super::super::lane_sides(below, above).map(f64::to_bits);
        assert_eq!(
            TauField::lane_sides(map, p).map(f64::to_bits),
            want,
            "{p:?}"
        );
        assert!(
            same(map.exact.model.tau_of(below, above), map.tau(p)),
            "map at {p:?}"
        );
        let (below, above) = exact.surfaces_with(&exact.model, p);
        let want = super::super::lane_sides(below, above).map(f64::to_bits);
        assert_eq!(exact.lane_sides(p).map(f64::to_bits), want, "{p:?}");
        assert!(
            same(exact.model.tau_of(below, above), exact.tau(p)),
            "exact at {p:?}"
        );
        let (below, above) = map.surfaces(other, p);
        let want = super::super::lane_sides(below, above).map(f64::to_bits);
        assert_eq!(
            map.lane_sides_with(other, p).map(f64::to_bits),
            want,
            "{p:?}"
        );
        assert!(
            same(other.tau_of(below, above), map.tau_with(other, p)),
            "{p:?}"
        );
        assert!(map.lane_model() == Some(&map.exact.model) && exact.lane_model().is_some());
    }

    #[test]
    fn map_agrees_with_exact_evaluation() {
        // Deck, pillar, ground and a sloped roof: steps, edges and slopes.
        let scene = Scene::new(
            Limits {
                x: [-8.0, 8.0],
                z: [0.0, 10.0],
            },
            vec![
                Obstacle {
                    name: "deck".into(),
                    polygon: vec![[-6.0, 6.0], [2.0, 6.0], [2.0, 7.0], [-6.0, 7.0]],
                },
                Obstacle {
                    name: "pillar".into(),
                    polygon: vec![[-1.0, 0.0], [0.0, 0.0], [0.0, 6.0], [-1.0, 6.0]],
                },
                Obstacle {
                    name: "ground".into(),
                    polygon: vec![[-8.0, -1.0], [8.0, -1.0], [8.0, 0.0], [-8.0, 0.0]],
                },
                Obstacle {
                    name: "roof".into(),
                    polygon: vec![[3.0, 8.0], [6.0, 9.0], [3.0, 9.5]],
                },
            ],
            0.2,
        )
        .unwrap();
        let cfg = AeroConfig::default();
        let exact = SceneTau::new(&scene, &cfg, 0.19);
        let map = TauMap::new(exact.clone(), [-8.0, 8.0], [0.0, 10.0], 0.05);
        // The rows are built in parallel: the same map on any pool.
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let m = pool.install(|| TauMap::new(exact.clone(), [-8.0, 8.0], [0.0, 10.0], 0.05));
            assert_eq!(m.cells, map.cells, "{threads} threads");
        }
        // The cells hold both kinds: agreed surfaces and mixed cells.
        assert!(map
            .cells
            .iter()
            .any(|c| c.id[0] == MIXED || c.id[1] == MIXED));
        assert!(map.cells.iter().any(|c| c.id[0] < MIXED && c.id[1] < MIXED));
        // Some agreed surfaces are flat over whole disks, some are not.
        let flat = |c: &Cell, k: usize| c.flat[k] != NOT_FLAT[k];
        assert!(map.cells.iter().any(|c| flat(c, 0) && flat(c, 1)));
        assert!(map
            .cells
            .iter()
            .any(|c| c.id[0] < MIXED && !flat(c, 0) || c.id[1] < MIXED && !flat(c, 1)));
        let mut seed = 3u64;
        let mut next = || crate::lcg_unit(&mut seed);
        let mut checked = 0;
        let mut worst: f64 = 0.0;
        for _ in 0..200_000 {
            let p = [-8.0 + 16.0 * next(), 10.0 * next()];
            let e = exact.sample(p);
            if e.non_flyable {
                continue;
            }
            let m = map.sample(p);
            assert!(!m.non_flyable);
            // What the simulator reads is the sample's τ, bit for bit.
            assert_eq!(map.tau(p).to_bits(), m.tau.to_bits(), "{p:?}");
            worst = worst.max((e.tau - m.tau).abs());
            checked += 1;
        }
        assert!(checked > 150_000);
        assert!(worst < 1e-3, "worst map error {worst}");
        // Both rotors at once: each τ as alone, bit for bit, also under
        // other coefficients.
        let other = AeroModel {
            k1: exact.model.k1 * 0.8,
            ..exact.model
        };
        for _ in 0..20_000 {
            let (l, r) = (
                [-8.0 + 16.0 * next(), 10.0 * next()],
                [-8.0 + 16.0 * next(), 10.0 * next()],
            );
            let (tl, tr) = map.tau_pair(l, r);
            assert_eq!(
                (tl.to_bits(), tr.to_bits()),
                (map.tau(l).to_bits(), map.tau(r).to_bits())
            );
            let (tl, tr) = map.tau_pair_with(&other, l, r);
            let alone = (map.tau_with(&other, l), map.tau_with(&other, r));
            assert_eq!(
                (tl.to_bits(), tr.to_bits()),
                (alone.0.to_bits(), alone.1.to_bits())
            );
            lane_reading_is_tau(&map, &exact, &other, l);
        }
        // Where a flat cell's disk leaves its surface (the deck's right end
        // at x = 2, the roof's slope ends at x = 3), on and between cell
        // borders: the flat cells' gap and coverage are the surface's.
        let r = exact.model.r;
        for i in 0..20_000 {
            let x = if i % 2 == 0 {
                2.0 - r + 0.2 * (next() - 0.5)
            } else {
                3.0 - r + 0.05 * ((i / 2) % 9) as f64 - 0.2
            };
            let z = if i % 3 == 0 {
                0.4 * next()
            } else {
                5.4 + 0.6 * next()
            };
            lane_reading_is_tau(&map, &exact, &other, [x, z]);
        }
        // A map without cells evaluates exactly everywhere.
        let none = TauMap::exact_only(exact.clone());
        for _ in 0..20_000 {
            let p = [-8.0 + 16.0 * next(), 10.0 * next()];
            assert_eq!(none.sample(p), exact.sample(p), "{p:?}");
            assert_eq!(none.tau(p).to_bits(), exact.sample(p).tau.to_bits());
        }
        // Outside the grid (and NaN) the map evaluates exactly.
        for p in [[-9.0, 5.0], [0.5, 10.5], [9.0, -0.5], [f64::NAN, 3.0]] {
            let (e, m) = (exact.sample(p).tau, map.tau(p));
            assert!(e.to_bits() == m.to_bits(), "{p:?}: {e} against {m}");
            lane_reading_is_tau(&map, &exact, &other, p);
        }
        // Points near the surfaces, where τ varies fastest.
        for i in 0..4000 {
            let x = -7.0 + 14.0 * (i as f64) / 4000.0;
            for z in [5.6, 5.75, 5.9, 7.1, 7.3, 0.1, 0.3] {
                let e = exact.sample([x, z]);
                let m = map.sample([x, z]);
                assert_eq!(map.tau([x, z]).to_bits(), m.tau.to_bits());
                if !e.non_flyable {
                    assert!((e.tau - m.tau).abs() < 1e-3);
                }
            }
        }
    }
}
