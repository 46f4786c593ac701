//! The closed-form footprint queries (`Scene::clearance`, `check`,
//! `is_collision`, `contact`) against the parry2d reference they replaced
//! (`*_reference`): on random states over every scenario of `scenarios/`
//! (the bridge with ≥ 100 000, many of them in contact or grazing), and on
//! scenes of random convex and non-convex polygons and rectangles.
//!
//! Equal means: clearance within 1e-12 (absolute, or relative above 1 m),
//! the same nearest obstacle, bit-identical limit slack, the same collision
//! verdict; for contacts the same obstacle and vehicle part.

use arslrm::geometry::{Footprint, P2};
use arslrm::params::VehicleParams;
use arslrm::scene::{Limits, Obstacle, Scene};
use arslrm::Scenario;
use parry2d_f64::math::{Isometry, Point};
use parry2d_f64::query;
use parry2d_f64::shape::Segment;
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};
use std::f64::consts::PI;

struct Gen(ChaCha8Rng);

impl Gen {
    fn new(seed: u64) -> Self {
        Gen(ChaCha8Rng::seed_from_u64(seed))
    }
    fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

fn scenario(name: &str) -> Scenario {
    let path = format!("{}/../../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scenario::load(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

const TOL: f64 = 1e-12;

/// parry2d's GJK tolerance, `√(10 ε)`, with a little room.
const GJK_REL: f64 = 5e-8;

/// Exact distance and nearest obstacle by brute force over the convex
/// pieces: 0 when a footprint vertex lies in a piece or a piece vertex in the
/// box, else the least segment–segment distance (parry2d's closed form)
/// between the footprint's five segments and the piece's edges.
fn exact(scene: &Scene, fp: &Footprint) -> (f64, Option<usize>) {
    let seg = |a: P2, b: P2| Segment::new(Point::new(a[0], a[1]), Point::new(b[0], b[1]));
    let k = fp.corners();
    let mine = [
        seg(k[0], k[1]),
        seg(k[1], k[2]),
        seg(k[2], k[3]),
        seg(k[3], k[0]),
        seg(fp.centre, fp.tip),
    ];
    let (s, c) = fp.pitch.sin_cos();
    let in_box = |v: P2| {
        let d = [v[0] - fp.centre[0], v[1] - fp.centre[1]];
        (d[0] * c - d[1] * s).abs() <= fp.half_extents[0]
            && (d[0] * s + d[1] * c).abs() <= fp.half_extents[1]
    };
    let mut best = (f64::INFINITY, None);
    for (ob, vs) in scene.convex_pieces() {
        let n = vs.len();
        let edge = |i: usize| (vs[i], vs[(i + 1) % n]);
        let in_piece = |x: P2| {
            (0..n).all(|i| {
                let (p, q) = edge(i);
                (q[0] - p[0]) * (x[1] - p[1]) - (q[1] - p[1]) * (x[0] - p[0]) >= 0.0
            })
        };
        let d = if k.iter().chain([&fp.tip]).any(|&x| in_piece(x)) || vs.iter().any(|&v| in_box(v))
        {
            0.0
        } else {
            let id = Isometry::identity();
            (0..n)
                .flat_map(|i| {
                    let (p, q) = edge(i);
                    let e = seg(p, q);
                    mine.iter()
                        .map(move |m| query::distance(&id, m, &id, &e).unwrap())
                })
                .fold(f64::INFINITY, f64::min)
        };
        if d < best.0 {
            best = (d, Some(ob));
        }
    }
    best
}

/// What the comparisons saw.
#[derive(Default, Debug)]
struct Tally {
    states: usize,
    overlapping: usize,
    grazing: usize,
    collisions: usize,
    /// Largest difference from parry2d within [`TOL`].
    worst: f64,
    /// States where parry2d's GJK stopped short (beyond [`TOL`]) and the
    /// exact distance decided.
    gjk_inexact: usize,
    worst_gjk: f64,
}

/// Compares every query on one configuration; panics on a difference.
fn compare(scene: &Scene, p: &VehicleParams, q: &[f64; 4], t: &mut Tally) {
    let fp = Footprint::new(p, q);
    let (new, old) = (scene.check(&fp), scene.check_reference(&fp));
    let (a, b) = (new.clearance.distance, old.clearance.distance);
    let err = if a == b { 0.0 } else { (a - b).abs() };
    assert_eq!(
        new.limit_slack.to_bits(),
        old.limit_slack.to_bits(),
        "q = {q:?}"
    );
    assert_eq!(scene.clearance(&fp), new.clearance, "q = {q:?}");
    let hit = scene.is_collision(&fp);
    if err <= TOL * b.abs().max(1.0) {
        t.worst = t.worst.max(err);
        assert_eq!(
            new.clearance.obstacle, old.clearance.obstacle,
            "q = {q:?}: nearest obstacle ({a:e} vs {b:e})"
        );
        assert_eq!(hit, scene.is_collision_reference(&fp), "q = {q:?}: verdict");
    } else {
        // parry2d's GJK stops once its bounds agree to √(10 ε) ≈ 4.7e-8
        // relative (`gjk::closest_points`, `eps_rel`) and returns its upper
        // bound: judge by the exact edge-wise distance, and check that the
        // reference is off by no more than that.
        let (x, ob) = exact(scene, &fp);
        let e = (a - x).abs();
        assert!(
            e <= TOL * x.max(1.0),
            "q = {q:?}: clearance {a:e} vs exact {x:e} ({e:e}; parry2d {b:e})"
        );
        assert!(
            b >= x - TOL && b - x <= GJK_REL * x + TOL,
            "q = {q:?}: parry2d {b:e} vs exact {x:e}"
        );
        assert_eq!(new.clearance.obstacle, ob, "q = {q:?}: nearest obstacle");
        assert_eq!(
            hit,
            x < scene.safety_margin || new.limit_slack < 0.0,
            "q = {q:?}: verdict"
        );
        t.gjk_inexact += 1;
        t.worst_gjk = t.worst_gjk.max(b - x);
    }
    assert_eq!(hit, new.is_collision(scene.safety_margin), "q = {q:?}");
    let (cn, co) = (scene.contact(p, q), scene.contact_reference(p, q));
    assert_eq!(
        (cn.obstacle, cn.part),
        (co.obstacle, co.part),
        "q = {q:?}: contact"
    );
    assert_eq!(
        cn.distance, a,
        "q = {q:?}: the contact's distance is the clearance"
    );
    t.states += 1;
    t.overlapping += usize::from(b == 0.0);
    t.grazing += usize::from(b > 0.0 && b < 1e-6);
    t.collisions += usize::from(hit);
}

/// A random configuration over `limits` (and half a metre beyond), any pitch.
fn random_q(g: &mut Gen, l: &Limits) -> [f64; 4] {
    [
        g.range(l.x[0] - 0.5, l.x[1] + 0.5),
        g.range(l.z[0] - 0.5, l.z[1] + 0.5),
        if g.unit() < 0.5 {
            g.range(-0.4, 0.4)
        } else {
            g.range(-PI, PI)
        },
        g.range(-PI, PI),
    ]
}

/// Configurations on the way from `a` (clear) to `b` (overlapping) whose
/// clearance is tiny: bisection on the reference clearance, then the last
/// clear points (distances from about 1e-6 m down to rounding).
fn grazing(scene: &Scene, p: &VehicleParams, a: [f64; 4], b: [f64; 4], out: &mut Vec<[f64; 4]>) {
    let at = |s: f64| std::array::from_fn::<f64, 4, _>(|i| a[i] + s * (b[i] - a[i]));
    let d = |s: f64| {
        scene
            .clearance_reference(&Footprint::new(p, &at(s)))
            .distance
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    for k in 0..60 {
        let mid = 0.5 * (lo + hi);
        if d(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if k >= 20 && k % 8 == 0 {
            out.push(at(lo));
        }
    }
    out.push(at(lo));
    out.push(at(hi));
}

/// Random states over a scene; one in eight clear ones is also walked into
/// contact with the next overlapping one.
fn sweep(scene: &Scene, p: &VehicleParams, n: usize, seed: u64) -> Tally {
    let mut g = Gen::new(seed);
    let mut t = Tally::default();
    let mut clear: Option<[f64; 4]> = None;
    let mut extra = Vec::new();
    for i in 0..n {
        let q = random_q(&mut g, &scene.limits);
        compare(scene, p, &q, &mut t);
        let d = scene.clearance_reference(&Footprint::new(p, &q)).distance;
        match clear {
            Some(a) if d == 0.0 => {
                grazing(scene, p, a, q, &mut extra);
                clear = None;
            }
            None if d > 0.0 && d.is_finite() && i % 8 == 0 => clear = Some(q),
            _ => {}
        }
    }
    for q in &extra {
        compare(scene, p, q, &mut t);
    }
    t
}

#[test]
fn bridge_random_states_match_parry() {
    let scn = scenario("bridge");
    let t = sweep(&scn.scene, &scn.vehicle, 100_000, 11);
    eprintln!("bridge: {t:?}");
    assert!(t.states >= 100_000);
    // The sample reaches every regime: overlap, grazing contact, collisions
    // by the margin or the limits, and clear states.
    assert!(t.overlapping > 5_000, "{t:?}");
    assert!(t.grazing > 1_000, "{t:?}");
    assert!(
        t.collisions > t.overlapping && t.collisions < t.states,
        "{t:?}"
    );
}

#[test]
fn other_scenarios_match_parry() {
    for name in ["corridor", "pipe_rack"] {
        let scn = scenario(name);
        let t = sweep(&scn.scene, &scn.vehicle, 30_000, 12);
        eprintln!("{name}: {t:?}");
        assert!(t.overlapping > 100 && t.grazing > 100, "{name}: {t:?}");
    }
}

/// Exact contacts: the box resting on a floor, flush against a wall, a
/// corner on a corner, the arm along an edge.
#[test]
fn touching_states_match_parry() {
    let p = VehicleParams::default();
    let scn = scenario("bridge");
    let (hx, hz) = (0.5 * p.w, 0.5 * p.h);
    let mut t = Tally::default();
    for q in [
        [3.0, 8.0 - hz, 0.0, 1.0],          // box top on the soffit
        [3.0, 9.0 + hz, 0.0, -1.0],         // box bottom on the deck
        [hx, 7.0, 0.0, 0.5],                // box side on the pillar face
        [hx, 8.0 - hz, 0.0, 0.7],           // box corner in the junction
        [6.0 + hx, 9.0 + hz, 0.0, 2.0],     // box corner on the deck's corner
        [3.0, 8.0 - p.l_b, 0.0, -PI / 2.0], // tip on the soffit
        [p.l_b, 7.0, 0.0, PI],              // tip on the pillar face
        [3.0, 9.0 + hz, 0.0, 0.0],          // arm along the deck
        [p.l_b + 0.5, 8.0 - hz, 0.0, 0.0],  // arm level with the box, under the soffit
    ] {
        compare(&scn.scene, &p, &q, &mut t);
    }
    assert_eq!(t.states, 9);
}

/// A simple polygon with `n` vertices around `centre`: convex (on an
/// ellipse) or star-shaped with random radii (non-convex, ear-clipped).
fn random_polygon(g: &mut Gen, centre: P2, n: usize, convex: bool) -> Vec<P2> {
    let mut angles: Vec<f64> = (0..n).map(|_| g.range(0.0, 2.0 * PI)).collect();
    angles.sort_by(f64::total_cmp);
    let (rx, rz) = (g.range(0.3, 2.0), g.range(0.3, 2.0));
    angles
        .iter()
        .map(|&a| {
            let r = if convex { 1.0 } else { g.range(0.3, 1.0) };
            [centre[0] + r * rx * a.cos(), centre[1] + r * rz * a.sin()]
        })
        .collect()
}

#[test]
fn random_polygons_match_parry() {
    let p = VehicleParams::default();
    let mut g = Gen::new(13);
    let limits = Limits {
        x: [-4.0, 4.0],
        z: [-4.0, 4.0],
    };
    let mut total = Tally::default();
    let mut scenes = 0;
    while scenes < 60 {
        let k = 1 + (g.unit() * 4.0) as usize;
        let obstacles: Vec<Obstacle> = (0..k)
            .map(|i| {
                let centre = [g.range(-3.0, 3.0), g.range(-3.0, 3.0)];
                let n = 3 + (g.unit() * 9.0) as usize;
                let polygon = match i % 3 {
                    0 => random_polygon(&mut g, centre, n, true),
                    1 => random_polygon(&mut g, centre, n, false),
                    _ => {
                        let (w, h) = (g.range(0.1, 3.0), g.range(0.1, 3.0));
                        let [x, z] = centre;
                        vec![[x, z], [x + w, z], [x + w, z + h], [x, z + h]]
                    }
                };
                Obstacle {
                    name: format!("o{i}"),
                    polygon,
                }
            })
            .collect();
        // Random vertex sets can be degenerate (coincident, zero area): skip.
        let Ok(scene) = Scene::new(limits, obstacles, g.range(0.0, 0.4)) else {
            continue;
        };
        let t = sweep(&scene, &p, 2_000, scenes);
        total.states += t.states;
        total.overlapping += t.overlapping;
        total.grazing += t.grazing;
        total.collisions += t.collisions;
        total.worst = total.worst.max(t.worst);
        total.gjk_inexact += t.gjk_inexact;
        total.worst_gjk = total.worst_gjk.max(t.worst_gjk);
        scenes += 1;
    }
    eprintln!("random polygons: {total:?}");
    assert!(
        total.overlapping > 1_000 && total.grazing > 1_000,
        "{total:?}"
    );
}
