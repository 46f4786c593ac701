//! The risk of a plan (beyond the paper): its reference flown in many
//! perturbed worlds ([`crate::uncertainty`]), the collision probability with
//! a 95 % Wilson interval, the distribution of the minimum clearance, and the
//! worst case with what caused it. The CLI's `risk`, `campaign --perturb` and
//! Python's `Plan.risk` all run [`assess`].

use super::{with_threads, Error, OutputSet, Stats};
use crate::error::FieldError;
use crate::math;
use crate::params::UncertaintyConfig;
use crate::report::PlanDocument;
use crate::scenario::Scenario;
use crate::scene::VehiclePart;
use crate::sim::Outcome;
use crate::trajectory::PlanReference;
use crate::uncertainty::{Perturbation, PerturbedPart, PerturbedWorld};
use crate::world::World;
use rayon::prelude::*;
use std::fmt::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Most perturbed flights one assessment may ask for.
pub const MAX_RISK_RUNS: u64 = 1_000_000;

/// The 95 % Wilson score interval of `k` successes in `n` trials.
///
/// ```
/// let [lo, hi] = arslrm::pipeline::wilson_interval(0, 200);
/// assert_eq!(lo, 0.0);
/// assert!((hi - 0.01884).abs() < 1e-4);
/// ```
pub fn wilson_interval(k: u64, n: u64) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let z = 1.959_963_984_540_054_f64;
    let (n, p) = (n as f64, k as f64 / n as f64);
    let z2n = z * z / n;
    let centre = (p + 0.5 * z2n) / (1.0 + z2n);
    let half = z * (p * (1.0 - p) / n + z2n / (4.0 * n)).sqrt() / (1.0 + z2n);
    // Exactly 0 (1) at k = 0 (k = n), where rounding would leave ~1e-18.
    let lo = if k == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if k as f64 == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    [lo, hi]
}

/// One perturbed flight of a plan.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RiskRun {
    /// World index (with the seed, it fixes the world).
    pub index: u64,
    /// The flight violated the margin or the limits, or diverged.
    pub collided: bool,
    /// Minimum clearance \[m\] (within 5 mm; of a crash, up to the crash).
    pub min_clearance: f64,
    /// Time of the first violation or divergence \[s\].
    pub violation_t: Option<f64>,
    /// For a crash: the part that hit.
    pub part: Option<VehiclePart>,
    /// For a crash: the obstacle (None: the limits or a divergence).
    pub obstacle: Option<String>,
    /// The world: factor on `m_a`.
    pub m_a_scale: f64,
    /// Factor on `k1` (< 1: a stronger ceiling effect).
    pub k1_scale: f64,
    /// Factor on `k2`.
    pub k2_scale: f64,
    /// Factor on eq. (8)'s coefficient.
    pub ground_scale: f64,
    /// Steady wind \[m/s\].
    pub wind_steady: f64,
    /// Strongest gust met during the flight \[m/s\].
    pub gust_peak: f64,
}

impl RiskRun {
    /// The CSV header of [`RiskRun::csv_fields`].
    pub const CSV_HEADER: &'static str = "index,collided,min_clearance,violation_t,part,obstacle,m_a_scale,k1_scale,k2_scale,ground_scale,wind_steady,gust_peak";

    /// One CSV row's fields, in [`RiskRun::CSV_HEADER`]'s order (empty cells
    /// for missing values; [`Risk::to_csv`] quotes them).
    pub fn csv_fields(&self) -> Vec<String> {
        vec![
            self.index.to_string(),
            self.collided.to_string(),
            self.min_clearance.to_string(),
            self.violation_t.map_or(String::new(), |t| t.to_string()),
            self.part.map_or("", |p| p.name()).to_string(),
            self.obstacle.clone().unwrap_or_default(),
            self.m_a_scale.to_string(),
            self.k1_scale.to_string(),
            self.k2_scale.to_string(),
            self.ground_scale.to_string(),
            self.wind_steady.to_string(),
            self.gust_peak.to_string(),
        ]
    }
}

/// The worst perturbed flight and what caused it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WorstCase {
    /// The run: of the crashes (or, with none, of all flights) the one with
    /// the smallest clearance.
    pub run: RiskRun,
    /// The parts of its world that, each put back to nominal alone, make the
    /// flight clear (empty: no single part does).
    pub causes: Vec<PerturbedPart>,
}

/// The risk of one plan.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Risk {
    /// Seed of the worlds.
    pub seed: u64,
    /// The distributions the worlds were drawn from.
    pub uncertainty: UncertaintyConfig,
    /// Flights.
    pub runs: u64,
    /// Flights that collided (or diverged).
    pub collisions: u64,
    /// `collisions / runs`.
    pub probability: f64,
    /// 95 % Wilson interval of the probability.
    pub interval: [f64; 2],
    /// Minimum clearance over the flights \[m\].
    pub min_clearance: Option<Stats>,
    /// The worst case.
    pub worst: Option<WorstCase>,
    /// Every flight, in index order.
    pub flights: Vec<RiskRun>,
}

/// Called after each perturbed flight with `(flights done, flights in all)`.
pub type OnFlight<'a> = &'a (dyn Fn(usize, usize) + Sync);

/// Flies `reference` until `k_end` in worlds `0..runs` of the study `seed`
/// of `u`, in parallel on the calling thread's pool; same result at any
/// thread count.
#[allow(clippy::too_many_arguments)]
pub fn assess(
    world: &World,
    reference: &PlanReference,
    k_end: u64,
    u: &UncertaintyConfig,
    runs: u64,
    seed: u64,
    cancel: Option<&AtomicBool>,
    on_flight: Option<OnFlight<'_>>,
) -> Result<Risk, Error> {
    check_runs(runs)?;
    let done = AtomicUsize::new(0);
    let stopped = || cancel.is_some_and(|c| c.load(Ordering::SeqCst));
    let flights: Vec<RiskRun> = (0..runs)
        .into_par_iter()
        .map(|i| {
            if stopped() {
                return Err(Error::Cancelled(format!(
                    "after {} perturbed flights",
                    done.load(Ordering::SeqCst)
                )));
            }
            let p = Perturbation::sample(u, &world.model.params, seed, i);
            let r = fly_one(world, reference, k_end, p, cancel);
            let n = done.fetch_add(1, Ordering::SeqCst) + 1;
            if let Some(f) = on_flight {
                f(n, runs as usize);
            }
            Ok(r)
        })
        .collect::<Result<_, _>>()?;
    if stopped() {
        return Err(Error::Cancelled("during the perturbed flights".into()));
    }
    let collisions = flights.iter().filter(|r| r.collided).count() as u64;
    // The worst case: a crash before a clear flight, then the smallest clearance.
    let worst = flights
        .iter()
        .min_by(|a, b| {
            (!a.collided, a.min_clearance, a.index)
                .partial_cmp(&(!b.collided, b.min_clearance, b.index))
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .map(|w| {
            let p = Perturbation::sample(u, &world.model.params, seed, w.index);
            let causes = if w.collided {
                PerturbedPart::ALL
                    .into_iter()
                    .filter(|&part| {
                        let q = p.without(part, &world.model.params);
                        !fly_one(world, reference, k_end, q, cancel).collided
                    })
                    .collect()
            } else {
                vec![]
            };
            WorstCase {
                run: w.clone(),
                causes,
            }
        });
    Ok(Risk {
        seed,
        uncertainty: *u,
        runs,
        collisions,
        probability: collisions as f64 / runs as f64,
        interval: wilson_interval(collisions, runs),
        min_clearance: Stats::of(flights.iter().map(|r| r.min_clearance)),
        worst,
        flights,
    })
}

fn check_runs(runs: u64) -> Result<(), Error> {
    if runs == 0 || runs > MAX_RISK_RUNS {
        return Err(Error::Request(FieldError::new(
            "runs",
            format!("must be in [1, {MAX_RISK_RUNS}], got {runs}"),
        )));
    }
    Ok(())
}

/// One perturbed flight, measured (no trace: the clearance is resolved to 5 mm).
fn fly_one(
    world: &World,
    reference: &PlanReference,
    k_end: u64,
    p: Perturbation,
    cancel: Option<&AtomicBool>,
) -> RiskRun {
    let pw = PerturbedWorld::new(world, p);
    let (out, state) = pw.fly(&world.start, reference, k_end, None, cancel);
    let params = &world.model.params;
    let (collided, violation_t, part, obstacle) = match out {
        Outcome::Collision(v) => {
            let (c, name) = world.scene.violation_contact(params, &v.q, v.out_of_limits);
            (true, Some(v.t), Some(c.part), name)
        }
        Outcome::Divergence { t, .. } => (true, Some(t), None, None),
        _ => (false, None, None, None),
    };
    let t_end = violation_t.unwrap_or(k_end as f64 * world.sim.dt);
    let gust_peak = peak_gust(&p, t_end);
    RiskRun {
        index: p.index,
        collided,
        min_clearance: state.min_clearance,
        violation_t,
        part,
        obstacle,
        m_a_scale: p.plant.m_a / params.m_a,
        k1_scale: p.k1_scale,
        k2_scale: p.k2_scale,
        ground_scale: p.ground_scale,
        wind_steady: p.wind.steady[0],
        gust_peak,
    }
}

/// Strongest gust speed over `[0, t_end]`, sampled every 10 ms.
fn peak_gust(p: &Perturbation, t_end: f64) -> f64 {
    let w = &p.wind;
    let n = (t_end / 0.01).ceil() as usize;
    (0..=n)
        .map(|i| {
            let v = w.velocity(i as f64 * 0.01);
            math::hypot(v[0] - w.steady[0], v[1] - w.steady[1])
        })
        .fold(0.0, f64::max)
}

impl Risk {
    /// The report `risk` prints.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "collision probability {:.1} % ({} of {} perturbed flights) · 95 % interval [{:.1}, {:.1}] %\n",
            100.0 * self.probability,
            self.collisions,
            self.runs,
            100.0 * self.interval[0],
            100.0 * self.interval[1]
        );
        if let Some(m) = &self.min_clearance {
            let _ = writeln!(
                s,
                "min clearance [m]: min {:.3} · q1 {:.3} · median {:.3} · q3 {:.3} · max {:.3}",
                m.min, m.q1, m.median, m.q3, m.max
            );
        }
        if let Some(w) = &self.worst {
            let r = &w.run;
            let what = if r.collided {
                format!(
                    "world {} crashes at t = {:.2} s: {} hit {}",
                    r.index,
                    r.violation_t.unwrap_or(f64::NAN),
                    r.part.map_or("the vehicle (diverged)", |p| p.name()),
                    r.obstacle
                        .as_ref()
                        .map_or("the limits".to_string(), |o| format!("`{o}`"))
                )
            } else {
                format!("world {} comes closest, {:.3} m", r.index, r.min_clearance)
            };
            let _ = writeln!(
                s,
                "worst case: {what} · k1 ×{:.3}, k2 ×{:.3}, ground ×{:.3}, m_a ×{:.3}, steady wind {:+.2} m/s, gust peak {:.2} m/s",
                r.k1_scale, r.k2_scale, r.ground_scale, r.m_a_scale, r.wind_steady, r.gust_peak
            );
            if r.collided {
                let _ = writeln!(
                    s,
                    "  cause: {}",
                    if w.causes.is_empty() {
                        "no single part: clear only with several put back to nominal".to_string()
                    } else {
                        format!(
                            "clear with nominal {}",
                            w.causes
                                .iter()
                                .map(|c| c.name())
                                .collect::<Vec<_>>()
                                .join(" or nominal ")
                        )
                    }
                );
            }
        }
        s
    }

    /// `risk.csv`: one row per perturbed flight (fields quoted where they must be).
    pub fn to_csv(&self) -> String {
        let header: Vec<&str> = RiskRun::CSV_HEADER.split(',').collect();
        crate::report::csv_table(&header, self.flights.iter().map(RiskRun::csv_fields))
    }
}

/// `arslrm risk`: a saved plan flown in perturbed worlds.
#[derive(Clone, Debug)]
pub struct RiskRequest {
    /// The saved plan.
    pub document: PlanDocument,
    /// Its scenario (its `[uncertainty]` table gives the distributions).
    pub scenario: Scenario,
    /// Perturbed flights.
    pub runs: u64,
    /// Seed of the worlds (default: the plan's seed).
    pub seed: Option<u64>,
    /// Worker threads (0: all cores; `None`: the calling thread's pool).
    pub threads: Option<usize>,
}

/// A finished risk assessment of a saved plan.
#[derive(Clone, Debug)]
pub struct RiskReport {
    /// Scenario name.
    pub scenario: String,
    /// The plan's planner.
    pub planner: crate::plan::PlannerKind,
    /// The plan's seed.
    pub plan_seed: u64,
    /// The plan's `digests.reference`: which reference was assessed (a
    /// `risk.json` belongs to the `plan.json` with the same digest).
    pub plan_reference_digest: String,
    /// The assessment.
    pub risk: Risk,
}

impl RiskRequest {
    /// Reads a `plan.json` file (the plan must have a reference).
    pub fn load(path: &Path, runs: u64) -> Result<Self, Error> {
        let saved = super::ReplayRequest::load(path, true)?;
        Ok(Self {
            document: saved.document,
            scenario: saved.scenario,
            runs,
            seed: None,
            threads: None,
        })
    }

    /// Checks the options.
    pub fn validate(&self) -> Result<(), Error> {
        check_runs(self.runs)?;
        super::check_threads(self.threads)?;
        if self.document.reference.is_empty() {
            return Err(Error::Request(FieldError::new(
                "plan",
                "has no reference to fly (the planner found no solution)",
            )));
        }
        Ok(())
    }

    /// Flies the plan in the perturbed worlds.
    pub fn run(
        &self,
        cancel: Option<&AtomicBool>,
        on_flight: Option<OnFlight<'_>>,
    ) -> Result<RiskReport, Error> {
        self.validate()?;
        let world = World::new(&self.scenario)?;
        let r = &self.document.reference;
        let seed = self.seed.unwrap_or(self.document.seed);
        let (risk, _) = with_threads(self.threads, || {
            assess(
                &world,
                &r.reference(),
                r.k_end,
                &self.scenario.uncertainty,
                self.runs,
                seed,
                cancel,
                on_flight,
            )
        })?;
        Ok(RiskReport {
            scenario: self.document.scenario.clone(),
            planner: self.document.planner,
            plan_seed: self.document.seed,
            plan_reference_digest: self.document.digests.reference.clone(),
            risk: risk?,
        })
    }
}

impl RiskReport {
    /// `risk.json`.
    pub fn to_json(&self) -> String {
        let doc = serde_json::json!({
            "scenario": self.scenario,
            "planner": self.planner,
            "plan_seed": self.plan_seed,
            "plan_reference_digest": self.plan_reference_digest,
            "risk": self.risk,
        });
        serde_json::to_string_pretty(&doc).expect("a risk report serialises to JSON")
    }

    /// The files `arslrm risk` writes.
    pub fn files(&self) -> OutputSet {
        let mut out = OutputSet::default();
        out.add("risk.json", self.to_json());
        out.add("risk.csv", self.risk.to_csv());
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_matches_the_formula() {
        // k = 0: [0, z²/(n + z²)].
        let z2 = 1.959_963_984_540_054_f64.powi(2);
        let [lo, hi] = wilson_interval(0, 200);
        assert_eq!(lo, 0.0);
        assert!((hi - z2 / (200.0 + z2)).abs() < 1e-12);
        // Symmetric: k of n and n - k of n mirror each other.
        let a = wilson_interval(13, 50);
        let b = wilson_interval(37, 50);
        assert!((a[0] - (1.0 - b[1])).abs() < 1e-12 && (a[1] - (1.0 - b[0])).abs() < 1e-12);
        // 10 of 100: the textbook [0.0552, 0.1744].
        let c = wilson_interval(10, 100);
        assert!(
            (c[0] - 0.0552).abs() < 1e-4 && (c[1] - 0.1744).abs() < 1e-4,
            "{c:?}"
        );
    }
}
