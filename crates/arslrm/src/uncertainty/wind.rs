//! Wind on the vehicle: a steady horizontal component plus discrete 1-cosine
//! gusts, acting through rotor drag and body drag.
//!
//! * Gusts: time is cut into windows of `gust_interval_s`; window `w` holds
//!   one gust whose amplitude `V ∈ [0, gust_max]`, direction (uniform in the
//!   plane), gradient time `t_g` and start (anywhere it fits) come from a
//!   hash of `(key, w)`. Its speed is `(V/2)(1 - cos(π τ / t_g))` for
//!   `0 ≤ τ ≤ 2 t_g` after its start (EASA CS-25 § 25.341's discrete gust).
//!   MP-ARM-RADA's corner worlds ([`Gusts::Periodic`]) instead meet the
//!   strongest, slowest gust straight up once per window at a fixed phase.
//! * Drag: `F = m d v_rel + ½ ρ C_d A |v_rel| v_rel`, `v_rel = v_wind - v_UAV`
//!   (linear rotor drag plus quadratic body drag), at the UAV's centre; the
//!   arm's own drag is neglected. The field is uniform in space.

use super::{mix64, unit};
use crate::dynamics::State;
use crate::sim::Drag;

/// How the gusts of a [`Wind`] are placed in time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Gusts {
    /// One gust per window, drawn from the wind's key (the worlds a plan's
    /// risk is measured in).
    Random,
    /// A corner world of MP-ARM-RADA's ensemble: the strongest, slowest
    /// gust (`gust_max`, `t_g` = the longest gradient time) along
    /// `direction` (a unit vector), starting at `phase_s + n gust_interval_s`
    /// for n = 0, 1, 2, …
    Periodic {
        /// Unit direction `(x, z)` of the gusts.
        direction: [f64; 2],
        /// Start of the first gust \[s\].
        phase_s: f64,
    },
}

/// A sampled wind and the vehicle's drag.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wind {
    /// Steady wind `(x, z)` \[m/s\].
    pub steady: [f64; 2],
    /// Largest gust amplitude \[m/s\].
    pub gust_max: f64,
    /// Window holding one gust \[s\].
    pub gust_interval_s: f64,
    /// Range of the gradient time `t_g` \[s\].
    pub gust_time_s: [f64; 2],
    /// Mass-normalised linear rotor drag `d` \[1/s\].
    pub rotor_drag: f64,
    /// `½ ρ C_d A` \[kg/m\].
    pub drag_factor: f64,
    /// The plant's mass \[kg\] (for the rotor drag).
    pub mass: f64,
    /// Gust stream key.
    pub key: u64,
    /// Where the gusts fall.
    pub gusts: Gusts,
}

/// The 1-cosine gust of amplitude `amp` and gradient time `tg` at `tau`
/// after its start: `(amp/2)(1 - cos(π tau / tg))` on `[0, 2 tg]`, else 0.
#[inline]
fn one_minus_cosine(amp: f64, tg: f64, tau: f64) -> f64 {
    if (0.0..=2.0 * tg).contains(&tau) {
        0.5 * amp * (1.0 - crate::trig::sin_cos(std::f64::consts::PI * tau / tg).1)
    } else {
        0.0
    }
}

impl Wind {
    /// Wind velocity `(x, z)` \[m/s\] at time `t` \[s\].
    #[inline]
    pub fn velocity(&self, t: f64) -> [f64; 2] {
        let mut v = self.steady;
        if self.gust_max > 0.0 && t >= 0.0 {
            let (g, dir) = match self.gusts {
                Gusts::Random => match self.random_gust(t, v) {
                    Some(gust) => gust,
                    None => return v,
                },
                Gusts::Periodic { direction, phase_s } => {
                    let tg = self.gust_time_s[1];
                    let tau = if t < phase_s {
                        -1.0 // before the first gust
                    } else {
                        (t - phase_s) % self.gust_interval_s
                    };
                    (one_minus_cosine(self.gust_max, tg, tau), direction)
                }
            };
            v[0] += g * dir[0];
            v[1] += g * dir[1];
        }
        v
    }

    /// The gust speed at `t` and its direction, for [`Gusts::Random`];
    /// `None` between gusts when adding a zero gust would leave `v` as it is
    /// (no component of `v` is a zero, whose sign the addition could flip),
    /// so the direction need not be drawn.
    #[inline]
    fn random_gust(&self, t: f64, v: [f64; 2]) -> Option<(f64, [f64; 2])> {
        let w = (t / self.gust_interval_s).floor();
        let h = mix64(self.key ^ (w as u64).wrapping_mul(0xA076_1D64_78BD_642F));
        let [lo, hi] = self.gust_time_s;
        let tg = lo + (hi - lo) * unit(mix64(h ^ 3));
        let start = (self.gust_interval_s - 2.0 * tg) * unit(mix64(h ^ 4));
        let tau = t - w * self.gust_interval_s - start;
        let calm = !(0.0..=2.0 * tg).contains(&tau);
        if calm && v[0] != 0.0 && v[1] != 0.0 {
            return None;
        }
        let amp = self.gust_max * unit(mix64(h ^ 1));
        let (s, c) = crate::trig::sin_cos(std::f64::consts::TAU * unit(mix64(h ^ 2)));
        Some((one_minus_cosine(amp, tg, tau), [c, s]))
    }

    /// Drag force `(Fx, Fz)` \[N\] on a vehicle in state `x` at time `t`.
    #[inline]
    pub fn force(&self, t: f64, x: &State) -> [f64; 2] {
        self.drag(self.velocity(t), x)
    }

    /// Drag force `(Fx, Fz)` \[N\] on a vehicle in state `x` in wind of
    /// velocity `w` \[m/s\].
    #[inline]
    pub fn drag(&self, w: [f64; 2], x: &State) -> [f64; 2] {
        self.drag_law(w).force(&x.u)
    }

    /// The drag law in wind of velocity `w` \[m/s\]: linear rotor drag
    /// `mass · rotor_drag`, quadratic body drag `drag_factor`.
    #[inline]
    pub fn drag_law(&self, w: [f64; 2]) -> Drag {
        Drag {
            wind: w,
            linear: self.mass * self.rotor_drag,
            quadratic: self.drag_factor,
        }
    }
}
