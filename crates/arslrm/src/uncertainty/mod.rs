//! Perturbed worlds (beyond the paper): the flown world differs from the
//! planner's model in its plant parameters, its τ coefficients, wind and the
//! controller's feedback, as `[uncertainty]` ([`UncertaintyConfig`]) describes.
//!
//! * [`Perturbation::sample`] draws one world from `(seed, index)` alone (a
//!   ChaCha8 stream keyed by both), so run `i` of a study is the same world
//!   at any thread count and in any order.
//! * The controller keeps the nominal model it inverts; only the plant
//!   ([`PerturbedWorld::plant`]) changes. A flight starts in the perturbed
//!   plant's own steady hover (the integrators hold the difference), as a
//!   vehicle hovering before its mission would.
//! * Wind and noise are pure functions of time and step ([`Disturbance`]);
//!   see [`wind`] for the gust and drag models.

use crate::math;
mod drawn;
mod ensemble;
pub mod wind;

use crate::aero::map::TauMap;
use crate::aero::{AeroModel, TauField};
use crate::control::Controller;
use crate::dynamics::{Model, State};
use crate::geometry::P2;
use crate::params::{UncertaintyConfig, VehicleParams};
use crate::scenario::Start;
use crate::sim::{Disturbance, Drag, Outcome, SimState, Simulator, Trace};
use crate::trajectory::ReferenceSource;
use crate::trig::sin_cos;
use crate::world::World;
pub(crate) use drawn::Drawn;
pub(crate) use ensemble::MemberSim;
pub use ensemble::{ensemble_worlds, Ensemble};
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};
use std::sync::atomic::AtomicBool;
pub use wind::{Gusts, Wind};

/// SplitMix64's finaliser: a well-mixed 64-bit hash of `z`.
#[inline]
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform number in `[0, 1)` from 64 random bits.
#[inline]
pub(crate) fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Two independent standard normal numbers (Box-Muller) from 128 random
/// bits: `r (cos θ, sin θ)` with [`gauss_radius`] and [`gauss_angle`].
#[cfg(test)]
fn gauss_pair(a: u64, b: u64) -> (f64, f64) {
    let r = gauss_radius(a);
    let (s, c) = sin_cos(gauss_angle(b));
    (r * c, r * s)
}

/// Box-Muller's radius `√(-2 ln(1 - U))` from 64 random bits.
#[inline]
fn gauss_radius(a: u64) -> f64 {
    (-2.0 * math::ln(1.0 - unit(a))).sqrt()
}

/// Box-Muller's angle `2π U` from 64 random bits.
#[inline]
fn gauss_angle(b: u64) -> f64 {
    std::f64::consts::TAU * unit(b)
}

/// White Gaussian noise on the controller's feedback, drawn per step from a
/// hash of `(key, k)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    /// Standard deviations on `(q1, q3, q5, q7)` \[m, m, rad, rad\].
    pub sigma_q: [f64; 4],
    /// Standard deviations on `(u1, u3, u5, u7)` \[m/s, m/s, rad/s, rad/s\].
    pub sigma_u: [f64; 4],
    /// Stream key.
    pub key: u64,
}

impl Noise {
    /// The state the controller is fed at step `k`.
    #[inline]
    pub fn apply(&self, k: u64, x: &State) -> State {
        Self::add(&self.offsets(k), x)
    }

    /// The noise at step `k`: what is added to `q` and to `u`.
    #[inline]
    pub fn offsets(&self, k: u64) -> State {
        let h = mix64(self.key ^ k.wrapping_mul(0xD6E8_FEB8_6659_FD93));
        // Four Box-Muller pairs (`gauss_pair`), their sines and cosines
        // side by side.
        let bits: [(u64, u64); 4] =
            std::array::from_fn(|i| (mix64(h ^ (2 * i as u64 + 1)), mix64(h ^ (2 * i as u64 + 2))));
        let (s, c) = crate::trig::sin_cos4(&bits.map(|(_, b)| gauss_angle(b)));
        let mut d = State::default();
        for i in 0..4 {
            let r = gauss_radius(bits[i].0);
            d.q[i] = self.sigma_q[i] * (r * c[i]);
            d.u[i] = self.sigma_u[i] * (r * s[i]);
        }
        d
    }

    /// `x` with the noise `d` ([`Noise::offsets`]) added.
    #[inline]
    pub fn add(d: &State, x: &State) -> State {
        let mut out = *x;
        for i in 0..4 {
            out.q[i] += d.q[i];
            out.u[i] += d.u[i];
        }
        out
    }
}

/// One sampled world: how it differs from the nominal model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Perturbation {
    /// Run index it was drawn for (0 is a perturbed world too; the nominal
    /// world is [`Perturbation::nominal`]).
    pub index: u64,
    /// The plant's parameters (masses, inertias, `λ_b` perturbed).
    pub plant: VehicleParams,
    /// Factor on the ceiling fit's `k1`.
    pub k1_scale: f64,
    /// Factor on the ceiling fit's `k2`.
    pub k2_scale: f64,
    /// Factor on eq. (8)'s coefficient `1/16`.
    pub ground_scale: f64,
    /// Wind and drag.
    pub wind: Wind,
    /// Feedback noise.
    pub noise: Noise,
}

impl Perturbation {
    /// The nominal world as a perturbation: every factor 1, no wind, no drag, no noise.
    pub fn nominal(vehicle: &VehicleParams) -> Self {
        Self::sample(&UncertaintyConfig::none(), vehicle, 0, 0)
    }

    /// Draws world `index` of the study with seed `seed`.
    pub fn sample(u: &UncertaintyConfig, vehicle: &VehicleParams, seed: u64, index: u64) -> Self {
        let mut key = [0u8; 32];
        key[..8].copy_from_slice(&seed.to_le_bytes());
        key[8..16].copy_from_slice(&index.to_le_bytes());
        key[16..32].copy_from_slice(b"arslrm-perturbed");
        let mut rng = ChaCha8Rng::from_seed(key);
        let mut factor = |rel: f64| 1.0 + rel * (2.0 * unit(rng.next_u64()) - 1.0);
        let mut plant = *vehicle;
        plant.m_a *= factor(u.mass_rel);
        plant.m_b *= factor(u.mass_rel);
        plant.m_e *= factor(u.mass_rel);
        plant.i_a *= factor(u.inertia_rel);
        plant.i_b *= factor(u.inertia_rel);
        plant.lambda_b = (plant.lambda_b * factor(u.lambda_b_rel)).clamp(0.0, 1.0);
        let k1_scale = factor(u.tau_rel);
        let k2_scale = factor(u.tau_rel);
        let ground_scale = factor(u.tau_rel);
        let steady = u.wind_steady_max * (2.0 * unit(rng.next_u64()) - 1.0);
        let wind = Wind {
            steady: [steady, 0.0],
            gust_max: u.gust_max,
            gust_interval_s: u.gust_interval_s,
            gust_time_s: u.gust_time_s,
            rotor_drag: u.rotor_drag,
            drag_factor: 0.5 * u.air_density * u.drag_area_m2,
            mass: plant.total_mass(),
            key: rng.next_u64(),
            gusts: wind::Gusts::Random,
        };
        let (p, a, r) = (u.noise_position_m, u.noise_angle_rad, u.noise_rate);
        let noise = Noise {
            sigma_q: [p, p, a, a],
            sigma_u: [r; 4],
            key: rng.next_u64(),
        };
        Self {
            index,
            plant,
            k1_scale,
            k2_scale,
            ground_scale,
            wind,
            noise,
        }
    }

    /// Corner world `j` of `of` (MP-ARM-RADA's adversarial members): world
    /// `index` of the study `seed` (its plant, τ coefficients and noise)
    /// with no steady wind and the strongest, slowest gust pushing up
    /// (towards a deck above) every `gust_interval_s`, the `of` corner
    /// worlds' gusts spread evenly over that interval.
    pub fn corner(
        u: &UncertaintyConfig,
        vehicle: &VehicleParams,
        seed: u64,
        index: u64,
        j: usize,
        of: usize,
    ) -> Self {
        let mut p = Self::sample(u, vehicle, seed, index);
        p.wind.steady = [0.0, 0.0];
        p.wind.gusts = wind::Gusts::Periodic {
            direction: [0.0, 1.0],
            phase_s: u.gust_interval_s * j as f64 / of as f64,
        };
        p
    }

    /// The per-rotor τ model of this world, from the nominal one.
    pub fn aero_model(&self, nominal: &AeroModel) -> AeroModel {
        AeroModel {
            k1: nominal.k1 * self.k1_scale,
            k2_m: nominal.k2_m * self.k2_scale,
            ground_dist_scale: nominal.ground_dist_scale / self.ground_scale.sqrt(),
            ..*nominal
        }
    }

    /// The same world with one of its parts put back to nominal (what a
    /// worst case is re-flown with to find its cause).
    pub fn without(&self, part: PerturbedPart, vehicle: &VehicleParams) -> Self {
        let mut p = *self;
        match part {
            PerturbedPart::Plant => {
                p.plant = *vehicle;
                p.wind.mass = vehicle.total_mass();
            }
            PerturbedPart::Tau => (p.k1_scale, p.k2_scale, p.ground_scale) = (1.0, 1.0, 1.0),
            PerturbedPart::Wind => {
                p.wind.steady = [0.0, 0.0];
                p.wind.gust_max = 0.0;
            }
            PerturbedPart::Noise => (p.noise.sigma_q, p.noise.sigma_u) = ([0.0; 4], [0.0; 4]),
        }
        p
    }
}

/// The parts of a perturbed world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PerturbedPart {
    /// Masses, inertias, `λ_b`.
    Plant,
    /// τ coefficients.
    Tau,
    /// Steady wind and gusts.
    Wind,
    /// Feedback noise.
    Noise,
}

impl PerturbedPart {
    /// All parts.
    pub const ALL: [PerturbedPart; 4] = [
        PerturbedPart::Plant,
        PerturbedPart::Tau,
        PerturbedPart::Wind,
        PerturbedPart::Noise,
    ];
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            PerturbedPart::Plant => "plant",
            PerturbedPart::Tau => "tau",
            PerturbedPart::Wind => "wind",
            PerturbedPart::Noise => "noise",
        }
    }
}

impl Disturbance for Perturbation {
    #[inline]
    fn feedback(&self, k: u64, x: &State) -> State {
        self.noise.apply(k, x)
    }
    #[inline]
    fn force(&self, _k: u64, t: f64, x: &State) -> [f64; 2] {
        self.wind.force(t, x)
    }
    #[inline]
    fn drag(&self, _k: u64, t: f64) -> Option<Drag> {
        Some(self.wind.drag_law(self.wind.velocity(t)))
    }
}

/// The scene's τ under a perturbed per-rotor model (the nominal map's
/// geometry, other coefficients).
#[derive(Clone, Copy, Debug)]
pub struct PerturbedTau<'a> {
    /// The nominal τ-map (surfaces).
    pub map: &'a TauMap,
    /// The perturbed per-rotor model.
    pub model: AeroModel,
}

impl TauField for PerturbedTau<'_> {
    #[inline]
    fn tau(&self, p: P2) -> f64 {
        self.map.tau_with(&self.model, p)
    }
    #[inline(always)]
    fn tau_pair(&self, l: P2, r: P2) -> (f64, f64) {
        self.map.tau_pair_with(&self.model, l, r)
    }
    fn lane_model(&self) -> Option<&AeroModel> {
        Some(&self.model)
    }
    #[inline(always)]
    fn lane_sides(&self, p: P2) -> [f64; 4] {
        self.map.lane_sides_with(&self.model, p)
    }
}

/// A world of the study: the nominal [`World`] with one [`Perturbation`].
#[derive(Clone, Debug)]
pub struct PerturbedWorld<'w> {
    /// The nominal world (scene, controller, τ-map).
    pub world: &'w World,
    /// How this one differs.
    pub perturbation: Perturbation,
    /// The perturbed plant.
    pub plant: Model,
    /// Its τ field.
    pub tau: PerturbedTau<'w>,
}

impl<'w> PerturbedWorld<'w> {
    /// The world `p` of `world`'s study.
    pub fn new(world: &'w World, p: Perturbation) -> Self {
        let model = p.aero_model(&world.tau.exact().model);
        Self {
            world,
            perturbation: p,
            plant: Model::new(p.plant),
            tau: PerturbedTau {
                map: &world.tau,
                model,
            },
        }
    }

    /// Its closed loop (the nominal controller on the perturbed plant), with
    /// the minimum clearance resolved to 5 mm.
    pub fn simulator(&self) -> Simulator<'_, PerturbedTau<'w>, &Perturbation> {
        let mut sim = Simulator::new(
            &self.plant,
            &self.world.controller,
            &self.world.scene,
            &self.tau,
            self.world.sim,
        )
        .expect("a built world has a valid simulator")
        .with_disturbance(&self.perturbation);
        sim.min_clearance_resolution = Some(0.005);
        sim
    }

    /// The perturbed plant's steady hover at `start`, at step 0.
    pub fn hover_state(&self, start: &Start) -> SimState {
        let mut s = SimState::hover(&self.world.controller, start.q1, start.q3, start.q7);
        s.ctrl = hover_integrators(
            &self.world.controller,
            &self.world.model,
            &self.plant,
            &s.x.q,
        );
        s
    }

    /// Flies `reference` from `start` until `k_end`, recording when `trace` is given.
    pub fn fly<R: ReferenceSource>(
        &self,
        start: &Start,
        reference: &R,
        k_end: u64,
        trace: Option<&mut Trace>,
        cancel: Option<&AtomicBool>,
    ) -> (Outcome, SimState) {
        let mut s = self.hover_state(start);
        let out = self
            .simulator()
            .run(&mut s, reference, k_end, trace, cancel);
        (out, s)
    }
}

/// Integrators that hold a still hover of `plant` at `q` under a controller
/// built for `nominal` (equal to [`Controller::hover_state`] when they agree).
pub(crate) fn hover_integrators(
    c: &Controller,
    nominal: &Model,
    plant: &Model,
    q: &[f64; 4],
) -> crate::control::ControllerState {
    let mut st = c.hover_state(q);
    let g = nominal.params.g;
    let th = sin_cos(q[2] + q[3]).1;
    // z loop: m_nom (g + ki iz) = m_plant g.
    st.iz = g * (plant.total_mass() / nominal.total_mass() - 1.0) / c.gz.ki;
    // Arm loop: j77 ki i7 - k1_nom g cos θ = -k1_plant g cos θ.
    st.i7 =
        (nominal.arm_moment() - plant.arm_moment()) * g * th / (nominal.arm_inertia() * c.g7.ki);
    // Pitch loop: T2 = T7 = -k1_plant g cos θ = i_a,nom ki i5.
    st.i5 = -plant.arm_moment() * g * th / (nominal.params.i_a * c.g5.ki);
    st
}

#[cfg(test)]
mod tests;
