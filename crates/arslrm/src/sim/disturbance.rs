//! What a perturbed world adds to the closed loop: an external force and
//! feedback noise. The paper's world has neither ([`Calm`]); the sampled
//! worlds of [`crate::uncertainty`] have both.

use crate::dynamics::State;

/// Wind and sensing errors, as pure functions of time and step (no state of
/// their own, so a flight continued from a stored [`super::SimState`] is
/// bit-identical to one flown whole).
pub trait Disturbance: Sync {
    /// What the controller is fed at step `k` when the plant is at `x`.
    fn feedback(&self, k: u64, x: &State) -> State;
    /// External force `(Fx, Fz)` \[N\] at the UAV's centre at step `k`,
    /// time `t = k dt` \[s\].
    fn force(&self, k: u64, t: f64, x: &State) -> [f64; 2];
}

/// No disturbance: exact feedback, no external force (the paper's world).
#[derive(Clone, Copy, Debug, Default)]
pub struct Calm;

impl Disturbance for Calm {
    #[inline(always)]
    fn feedback(&self, _k: u64, x: &State) -> State {
        *x
    }
    #[inline(always)]
    fn force(&self, _k: u64, _t: f64, _x: &State) -> [f64; 2] {
        [0.0, 0.0]
    }
}

impl<D: Disturbance> Disturbance for &D {
    #[inline(always)]
    fn feedback(&self, k: u64, x: &State) -> State {
        (**self).feedback(k, x)
    }
    #[inline(always)]
    fn force(&self, k: u64, t: f64, x: &State) -> [f64; 2] {
        (**self).force(k, t, x)
    }
}
