//! Flying without planning: a saved plan again ([`ReplayRequest`], the CLI's
//! `simulate`) or a list of waypoints ([`FlightRequest`], Python's `fly`).

use super::Error;
use crate::error::FieldError;
use crate::params::Scheme;
use crate::plan::execute::{attribute, execute, measure};
use crate::plan::Execution;
use crate::report::PlanDocument;
use crate::scenario::{Scenario, Start};
use crate::trajectory::{PathReference, Segment};
use crate::world::World;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// Longest flight a [`FlightRequest`] may ask for \[s of simulated time\]
/// (a recorded step takes ~150 B).
pub const MAX_FLIGHT_S: f64 = 600.0;

pub use crate::report::json::MAX_PLAN_JSON_BYTES;

/// Fly a saved plan again, in the world with or without aerodynamics: its
/// own scenario's, or on purpose another's (`simulate --scenario FILE`).
#[derive(Clone, Debug)]
pub struct ReplayRequest {
    /// The saved plan.
    pub document: PlanDocument,
    /// The world to fly it in: its own scenario (from `scenario_toml`) or
    /// the one of [`ReplayRequest::other_world`].
    pub scenario: Scenario,
    /// Fly with aerodynamic effects.
    pub aero: bool,
    /// Where `scenario` came from when it is not the plan's own (None: the
    /// plan's): the flight is labelled as flown in another world.
    pub other_world: Option<String>,
    /// Integration steps per step of the plan (1: the plan's own `sim.dt`;
    /// `m`: `sim.dt / m`, the same reference flown at a finer step, for
    /// checking the integration's accuracy; see [`ReplayRequest::at_step`]).
    pub refine: u64,
    /// The Runge-Kutta scheme when it was set to another than the
    /// scenario's `sim.scheme` (None: the scenario's; see
    /// [`ReplayRequest::with_scheme`]).
    pub scheme: Option<Scheme>,
}

/// Reads and checks a `plan.json` file (at most [`MAX_PLAN_JSON_BYTES`]);
/// errors name the path.
pub fn read_plan(path: &Path) -> Result<PlanDocument, Error> {
    PlanDocument::read(path, |path, message| Error::Io { path, message })
}

impl ReplayRequest {
    /// Reads a `plan.json` file and its embedded scenario.
    pub fn load(path: &Path, aero: bool) -> Result<Self, Error> {
        Self::new(read_plan(path)?, &path.display().to_string(), aero)
    }

    /// Reads a `plan.json` text; `origin` names it in errors.
    pub fn from_json(text: &str, origin: &str, aero: bool) -> Result<Self, Error> {
        Self::new(PlanDocument::from_json(text, origin)?, origin, aero)
    }

    /// A read plan, to be flown in its own scenario at its own step;
    /// `origin` names the plan in errors.
    pub fn new(document: PlanDocument, origin: &str, aero: bool) -> Result<Self, Error> {
        let scenario = document.scenario(origin)?;
        Ok(Self {
            document,
            scenario,
            aero,
            other_world: None,
            refine: 1,
            scheme: None,
        })
    }

    /// The same plan flown at the integration step `dt` \[s\]: the plan's
    /// step divided by a whole number `m` (the reference is a function of
    /// time; its steps are counted `m` times finer), with the controller
    /// still sampling at `controller.rate_hz`. Nothing else changes, so the
    /// difference to the plan's own flight is the integration error.
    pub fn at_step(mut self, dt: f64) -> Result<Self, Error> {
        let bad = |m: String| Error::Request(FieldError::new("dt", m));
        let plan_dt = self.document.reference.dt;
        let m = plan_dt / dt;
        if !(dt.is_finite() && dt > 0.0 && m.is_finite()) {
            return Err(bad(format!(
                "must be a positive number of seconds, got {}",
                crate::error::num(dt)
            )));
        }
        let whole = m.round();
        if whole < 1.0 || (m - whole).abs() > 1e-9 * m || whole > 1e4 {
            return Err(bad(format!(
                "must be the plan's step {} s divided by a whole number from 1 to 10000, got {} s",
                crate::error::num(plan_dt),
                crate::error::num(dt)
            )));
        }
        let m = whole as u64;
        let mut scn = self.scenario.clone();
        scn.sim.dt = plan_dt / m as f64;
        crate::params::controller_steps(&scn.controller, &scn.sim)
            .map_err(|e| Error::Request(e.within("sim")))?;
        super::check_flight_rows(self.document.reference.k_end * m, scn.sim.dt, "dt")?;
        self.scenario = scn;
        self.refine = m;
        Ok(self)
    }

    /// The same plan flown by another Runge-Kutta scheme (with
    /// [`ReplayRequest::at_step`], a fine reference flight by another
    /// scheme than the plan's, e.g. RK4 at 0.1 ms against RK3 at 5 ms).
    pub fn with_scheme(mut self, scheme: Scheme) -> Self {
        if scheme != self.scenario.sim.scheme {
            self.scenario.sim.scheme = scheme;
            self.scheme = Some(scheme);
        }
        self
    }

    /// The same plan, flown on purpose in the world of `scenario` (from
    /// `origin`, a file name): it must take the same step and start at the
    /// same pose, and the reference must lie inside its limits. The world
    /// changes, not the integration: the flight keeps the plan's scheme.
    pub fn in_world(self, mut scenario: Scenario, origin: &str) -> Result<Self, Error> {
        self.document.fits(&scenario, origin)?;
        scenario.sim.scheme = self.scenario.sim.scheme;
        Ok(Self {
            scenario,
            other_world: Some(origin.to_string()),
            ..self
        })
    }

    /// The name of the flight file `simulate` writes next to the plan
    /// (`-in-<scenario>` when flown in another world, `-dt-DT` at another
    /// step, `-rk4` / `-rk3` by another scheme).
    pub fn file_name(&self) -> String {
        let base = if self.aero {
            "flight-replay"
        } else {
            "flight-no-aero"
        };
        let world = match &self.other_world {
            None => String::new(),
            Some(_) => format!("-in-{}", self.scenario.name.replace(' ', "_")),
        };
        let step = match self.refine {
            1 => String::new(),
            _ => format!("-dt-{}", crate::error::num(self.scenario.sim.dt)),
        };
        let scheme = match self.scheme {
            None => String::new(),
            Some(s) => format!("-{}", s.name()),
        };
        format!("{base}{world}{step}{scheme}.csv")
    }

    /// Which world the plan is flown in, in words (for the summary).
    pub fn world_line(&self) -> String {
        match &self.other_world {
            None => format!("the plan's own scenario `{}`", self.scenario.name),
            Some(o) => format!(
                "ANOTHER world: scenario `{}` from {o}, not the plan's own `{}`",
                self.scenario.name, self.document.scenario
            ),
        }
    }

    /// Flies the plan's reference from the scenario's start and measures it.
    pub fn run(&self, cancel: Option<&AtomicBool>) -> Result<Execution, Error> {
        let world = World::new(&self.scenario)?;
        let r = &self.document.reference;
        let (path, k_end) = match self.refine {
            1 => (r.reference(), r.k_end),
            m => (r.reference().refined(m), r.k_end * m),
        };
        let mut e = execute(
            &world,
            &path,
            k_end,
            self.scenario.goal.point,
            self.aero,
            cancel,
        )?;
        attribute(&world, &world.start, &path, k_end, &mut e, cancel)?;
        if cancel.is_some_and(|c| c.load(Ordering::SeqCst)) {
            return Err(Error::Cancelled("during the flight".into()));
        }
        Ok(e)
    }
}

/// Fly through waypoints `(q1, q3, q7)`, starting in a hover at the first,
/// each move a rest-to-rest minimum-jerk segment (the arm turns literally
/// from one angle to the next, no wrapping), then hold the last.
#[derive(Clone, Debug, PartialEq)]
pub struct FlightRequest {
    /// Waypoints, the first is the start.
    pub waypoints: Vec<[f64; 3]>,
    /// Duration of each move \[s\] (rounded up to whole controller periods);
    /// `None`: timed like the planner's edges (`planner.v_max`, `w_max`).
    pub durations: Option<Vec<f64>>,
    /// Fly with aerodynamic effects.
    pub aero: bool,
    /// Hover at the end \[s\] (default `sim.hold_s`).
    pub hold_s: Option<f64>,
}

impl FlightRequest {
    /// Checks the waypoints, durations and hover; errors name the field.
    pub fn validate(&self) -> Result<(), FieldError> {
        if self.waypoints.is_empty() {
            return Err(FieldError::new(
                "waypoints",
                "must hold at least one (q1, q3, q7)",
            ));
        }
        for (i, w) in self.waypoints.iter().enumerate() {
            if let Some(j) = w.iter().position(|x| !x.is_finite()) {
                return Err(FieldError::new(
                    format!("waypoints[{i}][{j}]"),
                    format!("must be a finite number, got {}", w[j]),
                ));
            }
        }
        if let Some(d) = &self.durations {
            let moves = self.waypoints.len() - 1;
            if d.len() != moves {
                return Err(FieldError::new(
                    "durations",
                    format!(
                        "must have one entry per move (len(waypoints) - 1 = {moves}), got {}",
                        d.len()
                    ),
                ));
            }
            for (i, x) in d.iter().enumerate() {
                if !(x.is_finite() && *x > 0.0 && *x <= MAX_FLIGHT_S) {
                    return Err(FieldError::new(
                        format!("durations[{i}]"),
                        format!(
                            "must be in (0, {MAX_FLIGHT_S}] s, got {}",
                            crate::error::num(*x)
                        ),
                    ));
                }
            }
        }
        if let Some(h) = self.hold_s {
            if !(h.is_finite() && (0.0..=MAX_FLIGHT_S).contains(&h)) {
                return Err(FieldError::new(
                    "hold_s",
                    format!(
                        "must be in [0, {MAX_FLIGHT_S}] s, got {}",
                        crate::error::num(h)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The reference through the waypoints in `world` (timed by its planner
    /// settings, held for its `sim.hold_s` unless `hold_s` says otherwise)
    /// and the last step to fly.
    pub fn reference(&self, world: &World) -> Result<(PathReference, u64), Error> {
        self.validate().map_err(Error::Request)?;
        let dt = world.sim.dt;
        let cost = &world.energy;
        let ctrl_every = cost.ctrl_every();
        let wps = &self.waypoints;
        let mut segments = Vec::with_capacity(wps.len());
        let mut k = 0u64;
        for (i, pair) in wps.windows(2).enumerate() {
            let (a, b) = (pair[0], pair[1]);
            let delta = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let n = match &self.durations {
                Some(d) => {
                    let steps = (d[i] / dt).round().max(1.0) as u64;
                    steps.div_ceil(ctrl_every).max(1) * ctrl_every
                }
                None => cost.steps(&delta),
            };
            segments.push(Segment {
                k0: k,
                n,
                from: a,
                delta,
            });
            k += n;
        }
        if segments.is_empty() {
            // A hover: one still segment (the reference holds its end).
            segments.push(Segment {
                k0: 0,
                n: ctrl_every,
                from: wps[0],
                delta: [0.0; 3],
            });
        }
        let hold = self.hold_s.unwrap_or(world.sim.hold_s);
        let k_end = k + (hold / dt).round() as u64;
        let total = k_end as f64 * dt;
        if total > MAX_FLIGHT_S {
            return Err(Error::Request(FieldError::new(
                "durations",
                format!("the flight would last {total} s, more than the {MAX_FLIGHT_S} s allowed"),
            )));
        }
        super::check_flight_rows(k_end, dt, "durations")?;
        Ok((PathReference { dt, segments }, k_end))
    }

    /// Flies the waypoints in `world` (built from `scn`) and measures the
    /// flight against the scenario's goal.
    pub fn run(
        &self,
        scn: &Scenario,
        world: &World,
        cancel: Option<&AtomicBool>,
    ) -> Result<Execution, Error> {
        let (reference, k_end) = self.reference(world)?;
        let start = Start::from_config(self.waypoints[0]);
        let flight = world.fly_from(&start, &reference, k_end, self.aero, cancel)?;
        if cancel.is_some_and(|c| c.load(Ordering::SeqCst)) {
            return Err(Error::Cancelled("during the flight".into()));
        }
        let mut e = measure(world, &reference, scn.goal.point, flight, self.aero);
        attribute(world, &start, &reference, k_end, &mut e, cancel)?;
        Ok(e)
    }
}
