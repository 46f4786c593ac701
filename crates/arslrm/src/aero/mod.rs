//! Aerodynamic effects near surfaces (section 3) and the aerodynamic block of
//! the closed loop (eq. 10-12, Fig. 13b).
//!
//! * [`models`]: the single-rotor τ models, ground (eq. 8) and ceiling (eq. 9).
//! * [`SceneTau`]: τ for a rotor anywhere in a scene (exact evaluation).
//! * [`map::TauMap`]: the precomputed τ-map over a scene (Fig. 9, 15).
//! * [`fit`]: eq. (8), (9) fitted to bench measurements, with intervals and `tau_rel`.
//! * [`block`]: commanded `(F3, T2)` → per-rotor thrust × τ → `(F3, T2)` (eq. 10, 12).
//!
//! ## How a rotor sees a scene (our choices, see the model notes)
//! * A rotor is a disk of radius `R` whose projection on the x axis is
//!   `[x - R, x + R]`, with `(x, z)` its centre (eq. 11). Tilt is neglected
//!   for the projection (it shortens it by `cos q5 ≥ 0.9`).
//! * **Below**: among the up-facing obstacle edges overlapping that span and
//!   lying (at least partly) below the centre, the *nearest* one sets the
//!   ground effect, at the vertical distance `d` from the centre to its
//!   highest point over the overlap. **Above**: the same with down-facing
//!   edges and the ceiling effect. Vertical walls have no effect (section 3).
//! * **Partial overlap** (a rotor only partly under an edge): the effect is
//!   weighted by the covered fraction `f` of the rotor disk's area,
//!   `τ_side = 1 + f (τ_model(d) - 1)`, which goes continuously to 1 as the
//!   rotor leaves the edge.
//! * **Both surfaces near**: `τ = τ_below · τ_above` (independent thrust ratios).
//! * **Non-flyable band**: a side with `f > 0` whose full-coverage model value
//!   exceeds `tau_max` (or is singular, eq. 8 at `d ≤ R/4`, eq. 9 at
//!   `d ≤ R/√k1 - k2`). There τ is reported as non-flyable and saturates at
//!   `1 + f (tau_max - 1)`; the footprint's safety margin makes it a collision
//!   long before in any sensible scenario.

pub mod block;
pub mod fit;
mod lanes;
pub mod map;
pub mod models;

use crate::geometry::P2;
use crate::params::AeroConfig;
use crate::scene::{FacingEdge, Scene};
pub(crate) use lanes::{block_lanes, BlockIn, BlockOut, LaneAero};
pub use models::{tau_ceiling, tau_ground};

/// The aerodynamic parameters one rotor needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AeroModel {
    /// Rotor radius `R` \[m\].
    pub r: f64,
    /// Ceiling fit `k1`.
    pub k1: f64,
    /// Ceiling fit `k2` \[m\].
    pub k2_m: f64,
    /// Non-flyable threshold on the full-coverage τ.
    pub tau_max: f64,
    /// Distance factor of the ground effect: eq. (8) is evaluated at
    /// `d · ground_dist_scale`, which scales its coefficient `1/16` by
    /// `1 / ground_dist_scale²` (1 in the nominal model; see [`crate::uncertainty`]).
    pub ground_dist_scale: f64,
    /// Ground effect on.
    pub ground: bool,
    /// Ceiling effect on.
    pub ceiling: bool,
}

impl AeroModel {
    /// The model of a configuration and rotor radius.
    pub fn new(cfg: &AeroConfig, r: f64) -> Self {
        Self {
            r,
            k1: cfg.k1,
            k2_m: cfg.k2_m(),
            tau_max: cfg.tau_max,
            ground_dist_scale: 1.0,
            ground: cfg.ground,
            ceiling: cfg.ceiling,
        }
    }

    /// `(τ_side, non_flyable)` of a surface at distance `d` covering fraction `f`.
    #[inline(always)]
    fn side(&self, ground: bool, d: f64, f: f64) -> (f64, bool) {
        if f <= 0.0 {
            return (1.0, false);
        }
        let full = if ground {
            models::tau_ground(d * self.ground_dist_scale, self.r)
        } else {
            models::tau_ceiling(d, self.r, self.k1, self.k2_m)
        };
        if full > self.tau_max {
            (1.0 + f * (self.tau_max - 1.0), true)
        } else {
            (1.0 + f * (full - 1.0), false)
        }
    }

    /// `(τ_side, non_flyable)` of the surfaces below and above (1, false
    /// for a side without one or switched off).
    #[inline]
    fn sides(&self, below: Option<Surface>, above: Option<Surface>) -> [(f64, bool); 2] {
        let b = match below {
            Some(s) if self.ground => self.side(true, s.d, s.f),
            _ => (1.0, false),
        };
        let a = match above {
            Some(s) if self.ceiling => self.side(false, s.d, s.f),
            _ => (1.0, false),
        };
        [b, a]
    }

    /// [`AeroModel::combine`]'s `tau` alone (the same operations): what the
    /// τ-map's and the lanes' readings of the surfaces are tested against.
    #[cfg(test)]
    pub(crate) fn tau_of(&self, below: Option<Surface>, above: Option<Surface>) -> f64 {
        let [(tb, _), (ta, _)] = self.sides(below, above);
        tb * ta
    }

    /// Combines the two sides into a sample.
    #[inline]
    pub fn combine(&self, below: Option<Surface>, above: Option<Surface>) -> TauSample {
        let [(tb, nb), (ta, na)] = self.sides(below, above);
        TauSample {
            tau: tb * ta,
            tau_below: tb,
            tau_above: ta,
            non_flyable: nb || na,
            below,
            above,
        }
    }
}

/// The surface that sets one side's effect on a rotor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// Vertical distance from the rotor centre \[m\] (≤ 0: touching).
    pub d: f64,
    /// Covered fraction of the rotor disk, in `[0, 1]`.
    pub f: f64,
    /// Index of the surface in the scene's floor or ceiling list.
    pub id: u32,
}

/// τ at one rotor position, with what produced it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TauSample {
    /// Thrust ratio `τ = F_IAE / F_OAE` (eq. 7).
    pub tau: f64,
    /// Ground-effect factor.
    pub tau_below: f64,
    /// Ceiling-effect factor.
    pub tau_above: f64,
    /// In the non-flyable band (τ saturated there).
    pub non_flyable: bool,
    /// Nearest surface below.
    pub below: Option<Surface>,
    /// Nearest surface above.
    pub above: Option<Surface>,
}

/// A τ field over the plane: what the aerodynamic block reads (eq. 12).
pub trait TauField: Sync {
    /// τ at a rotor centre `(x, z)`.
    fn tau(&self, p: P2) -> f64;

    /// τ at both rotor centres, `(tau(l), tau(r))` bit for bit (a field may
    /// compute the two together).
    #[inline]
    fn tau_pair(&self, l: P2, r: P2) -> (f64, f64) {
        (self.tau(l), self.tau(r))
    }

    /// The per-rotor model when this field's τ is that model's eq. (8)-(9)
    /// of the nearest surfaces ([`TauField::surfaces`]), so that flights
    /// side by side can evaluate the formulas together; `None` (the
    /// default) for any other field.
    #[doc(hidden)]
    fn lane_model(&self) -> Option<&AeroModel> {
        None
    }

    /// The surfaces below and above a rotor at `p` that the
    /// [`TauField::lane_model`] `m` looks at, as [`lane_sides`] writes
    /// them: `tau(p)` is then `m.tau_of(below, above)` bit for bit. Only
    /// asked of fields with a lane model.
    #[doc(hidden)]
    fn lane_sides(&self, _p: P2) -> [f64; 4] {
        [1.0, 0.0, 1.0, 0.0]
    }
}

/// The surfaces `below` and `above` a rotor as the lanes' aerodynamic block
/// reads them: `[d_below, f_below, d_above, f_above]`, a side without a
/// surface as `(d, f) = (1, 0)` (whose factor is 1, as a side without a
/// surface has: [`AeroModel::side`] gives 1 for `f ≤ 0`).
#[inline(always)]
pub(crate) fn lane_sides(below: Option<Surface>, above: Option<Surface>) -> [f64; 4] {
    let [(db, fb), (da, fa)] = [below, above].map(|s| s.map_or((1.0, 0.0), |s| (s.d, s.f)));
    [db, fb, da, fa]
}

/// No aerodynamic effects (τ ≡ 1): the world of MP-ARM-DA.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoAero;

impl TauField for NoAero {
    #[inline]
    fn tau(&self, _p: P2) -> f64 {
        1.0
    }
}

/// A uniform τ everywhere (test fixture for disturbance rejection).
#[derive(Clone, Copy, Debug)]
pub struct UniformTau(pub f64);

impl TauField for UniformTau {
    #[inline]
    fn tau(&self, _p: P2) -> f64 {
        self.0
    }
}

/// Exact τ of a scene: every up/down-facing edge is examined.
#[derive(Clone, Debug)]
pub struct SceneTau {
    /// The per-rotor model.
    pub model: AeroModel,
    floors: Vec<FacingEdge>,
    ceilings: Vec<FacingEdge>,
}

/// Merges collinear horizontal edges at the same height that touch or
/// overlap, so that one flat surface is one span.
fn merge_flat(edges: Vec<FacingEdge>) -> Vec<FacingEdge> {
    let (mut flat, sloped): (Vec<_>, Vec<_>) = edges.into_iter().partition(|e| e.a[1] == e.b[1]);
    flat.sort_by(|p, q| {
        (p.a[1], p.a[0])
            .partial_cmp(&(q.a[1], q.a[0]))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut out: Vec<FacingEdge> = Vec::with_capacity(flat.len() + sloped.len());
    for e in flat {
        if let Some(last) = out.last_mut() {
            if last.a[1] == e.a[1] && e.a[0] <= last.b[0] {
                last.b[0] = last.b[0].max(e.b[0]);
                continue;
            }
        }
        out.push(e);
    }
    out.extend(sloped);
    out
}

impl SceneTau {
    /// τ model of `scene` with configuration `cfg` and rotor radius `r`.
    pub fn new(scene: &Scene, cfg: &AeroConfig, r: f64) -> Self {
        Self {
            model: AeroModel::new(cfg, r),
            floors: merge_flat(scene.floors().to_vec()),
            ceilings: merge_flat(scene.ceilings().to_vec()),
        }
    }

    /// Up-facing surfaces (after merging).
    pub fn floors(&self) -> &[FacingEdge] {
        &self.floors
    }

    /// Down-facing surfaces (after merging).
    pub fn ceilings(&self) -> &[FacingEdge] {
        &self.ceilings
    }

    /// Evaluates one surface for a rotor at `p`: `(d, f)` or `None` if it is
    /// not on the requested side or does not overlap the rotor.
    #[inline(always)]
    pub(crate) fn surface_at(&self, below: bool, id: u32, p: P2) -> Option<Surface> {
        let e = if below {
            &self.floors[id as usize]
        } else {
            &self.ceilings[id as usize]
        };
        let r = self.model.r;
        Some(Surface {
            d: edge_gap(e, r, below, p)?,
            f: models::coverage(p[0], r, e.a[0], e.b[0]),
            id,
        })
    }

    /// The height \[m\] of surface `id` on one side (`below`: a floor)
    /// when it is flat and covers the whole disk of every rotor centred at
    /// an abscissa in `xs` (with 1 nm to spare for the rounding of a cell
    /// lookup): there [`SceneTau::surface_at`] is the vertical gap alone,
    /// with coverage 1.
    pub(crate) fn flat_over(&self, below: bool, id: u32, xs: [f64; 2]) -> Option<f64> {
        let edges = if below { &self.floors } else { &self.ceilings };
        let (r, spare) = (self.model.r, 1e-9);
        let e = edges.get(id as usize)?;
        (e.a[1] == e.b[1] && e.a[0] <= xs[0] - r - spare && e.b[0] >= xs[1] + r + spare)
            .then_some(e.a[1])
    }

    /// Vertical gap from a rotor at `p` to the nearest surface on one side
    /// of it that overlaps its disk \[m\]: [`SceneTau::nearest`]'s `d`,
    /// without the disk's covered fraction.
    pub fn gap(&self, below: bool, p: P2) -> Option<f64> {
        let edges = if below { &self.floors } else { &self.ceilings };
        edges
            .iter()
            .filter_map(|e| edge_gap(e, self.model.r, below, p))
            .reduce(f64::min)
    }

    /// Nearest surface on one side of a rotor at `p`.
    pub fn nearest(&self, below: bool, p: P2) -> Option<Surface> {
        let n = if below {
            self.floors.len()
        } else {
            self.ceilings.len()
        };
        let mut best: Option<Surface> = None;
        for id in 0..n as u32 {
            if let Some(s) = self.surface_at(below, id, p) {
                if best.is_none_or(|b| s.d < b.d) {
                    best = Some(s);
                }
            }
        }
        best
    }

    /// Full exact sample at a rotor centre.
    pub fn sample(&self, p: P2) -> TauSample {
        self.sample_with(&self.model, p)
    }

    /// Exact sample of the same surfaces under another per-rotor model.
    pub fn sample_with(&self, m: &AeroModel, p: P2) -> TauSample {
        let (below, above) = self.surfaces_with(m, p);
        m.combine(below, above)
    }

    /// The nearest surfaces below and above a rotor at `p` that `m` looks at
    /// (none on a side whose effect is switched off).
    #[inline]
    pub(crate) fn surfaces_with(&self, m: &AeroModel, p: P2) -> (Option<Surface>, Option<Surface>) {
        let below = if m.ground {
            self.nearest(true, p)
        } else {
            None
        };
        let above = if m.ceiling {
            self.nearest(false, p)
        } else {
            None
        };
        (below, above)
    }
}

/// The vertical gap from a rotor of radius `r` at `p` to the facing edge
/// `e` on the requested side, when the edge overlaps the rotor's disk and
/// lies on that side (the edge's nearest point over the disk's span).
#[inline(always)]
fn edge_gap(e: &FacingEdge, r: f64, below: bool, p: P2) -> Option<f64> {
    let lo = e.a[0].max(p[0] - r);
    let hi = e.b[0].min(p[0] + r);
    if lo >= hi {
        return None;
    }
    let (h1, h2) = if e.a[1] == e.b[1] {
        (e.a[1], e.a[1])
    } else {
        (e.height_at(lo), e.height_at(hi))
    };
    if below {
        if h1.min(h2) >= p[1] {
            return None;
        }
        Some(p[1] - h1.max(h2))
    } else {
        if h1.max(h2) <= p[1] {
            return None;
        }
        Some(h1.min(h2) - p[1])
    }
}

impl TauField for SceneTau {
    fn tau(&self, p: P2) -> f64 {
        self.sample(p).tau
    }
    fn lane_model(&self) -> Option<&AeroModel> {
        Some(&self.model)
    }
    fn lane_sides(&self, p: P2) -> [f64; 4] {
        let (below, above) = self.surfaces_with(&self.model, p);
        lane_sides(below, above)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Limits, Obstacle};

    fn bridge_like() -> Scene {
        Scene::new(
            Limits {
                x: [-10.0, 10.0],
                z: [0.0, 10.0],
            },
            vec![
                Obstacle {
                    name: "deck".into(),
                    polygon: vec![[-5.0, 6.0], [5.0, 6.0], [5.0, 7.0], [-5.0, 7.0]],
                },
                Obstacle {
                    name: "ground".into(),
                    polygon: vec![[-10.0, -1.0], [10.0, -1.0], [10.0, 0.0], [-10.0, 0.0]],
                },
            ],
            0.2,
        )
        .unwrap()
    }

    #[test]
    fn full_coverage_reduces_to_the_single_rotor_models() {
        let s = bridge_like();
        let cfg = AeroConfig::default();
        let t = SceneTau::new(&s, &cfg, 0.19);
        // Under the deck centre, 0.3 m below it; ground 5.7 m below.
        let smp = t.sample([0.0, 5.7]);
        let ce = tau_ceiling(0.3, 0.19, cfg.k1, cfg.k2_m());
        let ge = tau_ground(5.7, 0.19);
        assert!((smp.tau_above - ce).abs() < 1e-12);
        assert!((smp.tau_below - ge).abs() < 1e-12);
        assert!((smp.tau - ce * ge).abs() < 1e-12);
        assert!(!smp.non_flyable);
        // Above the deck: ground effect of the deck top, nothing above.
        let smp = t.sample([1.0, 7.19]);
        assert!((smp.tau - tau_ground(0.19, 0.19)).abs() < 1e-12);
        assert!(smp.above.is_none());
    }

    #[test]
    fn the_gap_is_the_nearest_surface_s_distance() {
        let s = bridge_like();
        let t = SceneTau::new(&s, &AeroConfig::default(), 0.19);
        let mut seed = 7u64;
        let mut next = || crate::lcg_unit(&mut seed);
        let (mut above, mut below) = (0, 0);
        for _ in 0..20_000 {
            let p = [-7.0 + 14.0 * next(), 10.0 * next()];
            for side in [true, false] {
                let want = t.nearest(side, p).map(|x| x.d);
                assert_eq!(
                    t.gap(side, p).map(f64::to_bits),
                    want.map(f64::to_bits),
                    "{p:?}"
                );
                match (side, want) {
                    (true, Some(_)) => below += 1,
                    (false, Some(_)) => above += 1,
                    _ => {}
                }
            }
        }
        assert!(above > 1000 && below > 1000, "{above} {below}");
    }

    #[test]
    fn partial_overlap_is_continuous_and_weighted() {
        let s = bridge_like();
        let cfg = AeroConfig::default();
        let t = SceneTau::new(&s, &cfg, 0.19);
        let ce = tau_ceiling(0.3, 0.19, cfg.k1, cfg.k2_m());
        // Rotor centred on the deck edge: half covered.
        let smp = t.sample([5.0, 5.7]);
        assert!((smp.above.unwrap().f - 0.5).abs() < 1e-12);
        assert!((smp.tau_above - (1.0 + 0.5 * (ce - 1.0))).abs() < 1e-12);
        // Just past R beyond the edge: no ceiling effect; continuous in between.
        assert!(t.sample([5.0 + 0.19 + 1e-9, 5.7]).above.is_none());
        let mut last = smp.tau_above;
        for i in 1..=100 {
            let x = 5.0 + 0.19 * i as f64 / 100.0;
            let v = t.sample([x, 5.7]).tau_above;
            assert!(v <= last + 1e-15 && last - v < 0.01);
            last = v;
        }
        assert!((last - 1.0).abs() < 1e-12);
    }

    #[test]
    fn non_flyable_band_is_flagged() {
        let s = bridge_like();
        let cfg = AeroConfig::default();
        let t = SceneTau::new(&s, &cfg, 0.19);
        let smp = t.sample([0.0, 6.0 - 0.03]);
        assert!(smp.non_flyable);
        assert!((smp.tau_above - cfg.tau_max).abs() < 1e-12);
        let smp = t.sample([0.0, 0.04]);
        assert!(smp.non_flyable, "{smp:?}");
        assert!(!t.sample([0.0, 0.3]).non_flyable);
    }

    #[test]
    fn switches_turn_effects_off() {
        let s = bridge_like();
        let cfg = AeroConfig {
            ceiling: false,
            ..AeroConfig::default()
        };
        let t = SceneTau::new(&s, &cfg, 0.19);
        assert!((t.sample([0.0, 5.7]).tau - tau_ground(5.7, 0.19)).abs() < 1e-15);
    }

    #[test]
    fn flat_edges_merge() {
        // Two boxes side by side under one ceiling height form one surface.
        let s = Scene::new(
            Limits {
                x: [-10.0, 10.0],
                z: [0.0, 10.0],
            },
            vec![
                Obstacle {
                    name: "a".into(),
                    polygon: vec![[-2.0, 6.0], [0.0, 6.0], [0.0, 7.0], [-2.0, 7.0]],
                },
                Obstacle {
                    name: "b".into(),
                    polygon: vec![[0.0, 6.0], [2.0, 6.0], [2.0, 7.0], [0.0, 7.0]],
                },
            ],
            0.2,
        )
        .unwrap();
        let t = SceneTau::new(&s, &AeroConfig::default(), 0.19);
        assert_eq!(t.ceilings().len(), 1);
        assert!((t.sample([0.0, 5.7]).above.unwrap().f - 1.0).abs() < 1e-12);
    }
}
