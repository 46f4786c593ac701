//! A perturbed world's feedback noise and wind, drawn once per controller
//! sample and kept: MP-ARM-RADA's members fly the same sample times over and
//! over (every edge out of the nodes reached at one step crosses the same
//! ones), and the draw (hashes, four logarithms, four sines and cosines, the
//! gust's window) costs more than the rest of a member's controller sample.
//!
//! [`Drawn`] gives exactly what its [`Perturbation`] gives, bit for bit: the
//! table holds the same values ([`Noise::offsets`](super::Noise::offsets),
//! [`Wind::velocity`](super::Wind::velocity)), added to the state by the
//! same operations. The table fills lazily, a chunk of samples at a time
//! (thread-safe), over the first hour of flight; later steps, and steps
//! between samples, are drawn as before.

use super::Perturbation;
use crate::dynamics::State;
use crate::sim::{Disturbance, Drag};
use std::sync::{Arc, OnceLock};

/// Controller samples per chunk of the table.
const CHUNK: u64 = 512;
/// Flight time the table covers \[s\].
const COVERED_S: f64 = 3600.0;

/// What is drawn at one controller sample.
#[derive(Clone, Copy, Debug)]
struct Entry {
    /// Noise added to `q` and `u`.
    noise: State,
    /// Wind velocity `(x, z)` \[m/s\].
    wind: [f64; 2],
}

/// The draws of one world, by controller sample.
#[derive(Debug)]
struct Table {
    /// Steps per controller sample.
    every: u64,
    /// Step \[s\] (sample `j` is at step `k = j · every`, time `k · dt`).
    dt: f64,
    chunks: Box<[OnceLock<Box<[Entry]>>]>,
}

/// A [`Perturbation`] with its draws kept (see the module doc). Cheap to
/// clone (the table is shared).
#[derive(Clone, Debug)]
pub(crate) struct Drawn<'a> {
    p: &'a Perturbation,
    table: Arc<Table>,
}

impl<'a> Drawn<'a> {
    /// `p` with a table for a closed loop sampled every `every` steps of `dt`.
    pub(crate) fn new(p: &'a Perturbation, every: u64, dt: f64) -> Self {
        let every = every.max(1);
        let samples = (COVERED_S / (dt * every as f64)).ceil() as u64;
        let chunks = samples.div_ceil(CHUNK) as usize;
        Self {
            p,
            table: Arc::new(Table {
                every,
                dt,
                chunks: (0..chunks).map(|_| OnceLock::new()).collect(),
            }),
        }
    }

    /// The draws at step `k`, when it is a controller sample the table covers.
    #[inline(always)]
    fn entry(&self, k: u64) -> Option<&Entry> {
        let t = &*self.table;
        // One step per sample (the default) needs no division.
        let j = if t.every == 1 {
            k
        } else if k.is_multiple_of(t.every) {
            k / t.every
        } else {
            return None;
        };
        let chunk = t.chunks.get((j / CHUNK) as usize)?;
        let c = match chunk.get() {
            Some(c) => c,
            None => self.fill(chunk, j),
        };
        Some(&c[(j % CHUNK) as usize])
    }

    /// The chunk of the table holding sample `j`, drawn (once, whichever
    /// thread gets there first).
    #[cold]
    #[inline(never)]
    fn fill<'c>(&self, chunk: &'c OnceLock<Box<[Entry]>>, j: u64) -> &'c [Entry] {
        let t = &*self.table;
        chunk.get_or_init(|| {
            let first = j - j % CHUNK;
            (first..first + CHUNK)
                .map(|j| {
                    let k = j * t.every;
                    Entry {
                        noise: self.p.noise.offsets(k),
                        wind: self.p.wind.velocity(k as f64 * t.dt),
                    }
                })
                .collect()
        })
    }
}

impl Disturbance for Drawn<'_> {
    #[inline(always)]
    fn feedback(&self, k: u64, x: &State) -> State {
        match self.entry(k) {
            Some(e) => super::Noise::add(&e.noise, x),
            None => undrawn_feedback(self.p, k, x),
        }
    }

    #[inline(always)]
    fn force(&self, k: u64, t: f64, x: &State) -> [f64; 2] {
        match self.drag(k, t) {
            Some(d) => d.force(&x.u),
            None => undrawn_force(self.p, k, t, x),
        }
    }

    #[inline(always)]
    fn drag(&self, k: u64, t: f64) -> Option<Drag> {
        match self.entry(k) {
            // The table's time of step `k` is the caller's.
            Some(e) if t == k as f64 * self.table.dt => Some(self.p.wind.drag_law(e.wind)),
            _ => None,
        }
    }
}

/// The noise of a step the table does not hold, drawn (out of line).
#[cold]
#[inline(never)]
fn undrawn_feedback(p: &Perturbation, k: u64, x: &State) -> State {
    p.feedback(k, x)
}

/// The force at a step the table does not hold, drawn (out of line).
#[cold]
#[inline(never)]
fn undrawn_force(p: &Perturbation, k: u64, t: f64, x: &State) -> [f64; 2] {
    p.force(k, t, x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{UncertaintyConfig, VehicleParams};

    /// Noise and force at every step of the first chunks and around the end
    /// of the table, from several threads at once: bit for bit those of the
    /// perturbation itself.
    #[test]
    fn kept_draws_are_the_perturbations_bit_for_bit() {
        let v = VehicleParams::default();
        let u = UncertaintyConfig::default();
        for run in 0..3 {
            let p = Perturbation::sample(&u, &v, 7, run);
            assert!(p.wind.gust_max > 0.0 && p.noise.sigma_q[0] > 0.0);
            let d = Drawn::new(&p, 5, 1e-3);
            let end = (COVERED_S / 1e-3) as u64;
            let steps: Vec<u64> = (0..6000).chain(end - 3000..end + 3000).collect();
            std::thread::scope(|s| {
                for part in steps.chunks(steps.len() / 4 + 1) {
                    let d = d.clone();
                    let p = &p;
                    s.spawn(move || {
                        for &k in part {
                            let x = State {
                                q: [1.0, 8.0, 0.1 * (k % 7) as f64, -0.4],
                                u: [0.3, -0.2 * (k % 3) as f64, 0.05, 0.0],
                            };
                            let t = k as f64 * 1e-3;
                            assert_eq!(d.feedback(k, &x), p.feedback(k, &x), "noise, step {k}");
                            assert_eq!(d.force(k, t, &x), p.force(k, t, &x), "force, step {k}");
                        }
                    });
                }
            });
            // The draws were kept (the table filled where it covers).
            assert!(d.table.chunks[0].get().is_some());
        }
    }
}
