//! Shared fixtures of the benchmarks: the bridge scenario and seeded input
//! generators (ChaCha8, so every run measures the same inputs).

// Each bench binary uses only some of these helpers.
#![allow(dead_code)]

use arslrm::dynamics::{Inputs, State};
use arslrm::geometry::{rotor_positions, Footprint, P2};
use arslrm::scenario::Scenario;
use arslrm::trajectory::{PathReference, Segment};
use arslrm::world::World;
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};

/// The bridge scenario of the repository, read when the benches compile (so
/// that a path this package's move breaks fails `cargo clippy`, not a run).
const BRIDGE: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../scenarios/bridge.toml"
));

/// Loads and validates `scenarios/bridge.toml`.
pub(crate) fn bridge() -> Scenario {
    Scenario::from_toml_str(BRIDGE, "scenarios/bridge.toml")
        .unwrap_or_else(|e| panic!("scenarios/bridge.toml: {e}"))
}

/// The bridge world (model, controller, scene, τ-map).
pub(crate) fn bridge_world() -> World {
    World::new(&bridge()).expect("bridge world")
}

/// A small seeded generator of uniform numbers.
pub(crate) struct Gen(ChaCha8Rng);

impl Gen {
    pub(crate) fn new(seed: u64) -> Self {
        Gen(ChaCha8Rng::seed_from_u64(seed))
    }

    /// Uniform in `[0, 1)`.
    pub(crate) fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub(crate) fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// `n` random plant states and inputs around flight conditions: any pose,
/// moderate speeds, lift around the vehicle's weight.
pub(crate) fn random_states(n: usize, seed: u64) -> Vec<(State, Inputs)> {
    let mut g = Gen::new(seed);
    (0..n)
        .map(|_| {
            let s = State {
                q: [
                    g.range(-5.0, 5.0),
                    g.range(0.0, 12.0),
                    g.range(-0.4, 0.4),
                    g.range(-3.2, 3.2),
                ],
                u: [
                    g.range(-2.0, 2.0),
                    g.range(-2.0, 2.0),
                    g.range(-1.5, 1.5),
                    g.range(-2.0, 2.0),
                ],
            };
            let inp = Inputs {
                f3: g.range(40.0, 80.0),
                t2: g.range(-3.0, 3.0),
                t7: g.range(-3.0, 3.0),
                ..Default::default()
            };
            (s, inp)
        })
        .collect()
}

/// `n` rotor centres of random collision-free configurations of the vehicle
/// in `world` (both rotors of each configuration), i.e. the positions the
/// closed-loop simulation actually queries.
pub(crate) fn random_rotor_points(world: &World, n: usize, seed: u64) -> Vec<P2> {
    let mut g = Gen::new(seed);
    let l = world.scene().limits;
    let p = &world.model().params;
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let q = [
            g.range(l.x[0], l.x[1]),
            g.range(l.z[0], l.z[1]),
            g.range(-0.3, 0.3),
            g.range(-std::f64::consts::PI, std::f64::consts::PI),
        ];
        if world.scene().is_collision(&Footprint::new(p, &q)) {
            continue;
        }
        let (a, b) = rotor_positions(p, &q);
        out.push(a);
        if out.len() < n {
            out.push(b);
        }
    }
    out
}

/// Hover-and-move reference of the bridge: 0.2 s hover at the start, then a
/// 0.8 s minimum-jerk move of (+0.3 m, -0.1 m, -0.3 rad) over the deck (the
/// rotors stay about 1.1 m above it, in its ground effect).
pub(crate) fn hover_and_move(world: &World) -> PathReference {
    hover_and_move_at(world, world.sim().dt)
}

/// [`hover_and_move`] sampled at step `dt` \[s\].
pub(crate) fn hover_and_move_at(world: &World, dt: f64) -> PathReference {
    let from = world.start().config();
    let (hover, moving) = ((0.2 / dt).round() as u64, (0.8 / dt).round() as u64);
    PathReference {
        dt,
        segments: vec![
            Segment {
                k0: 0,
                n: hover,
                from,
                delta: [0.0; 3],
            },
            Segment {
                k0: hover,
                n: moving,
                from,
                delta: [0.3, -0.1, -0.3],
            },
        ],
    }
}
