//! The closed-loop simulator (Fig. 13b): controller → aerodynamic block →
//! plant, integrated by fixed-step RK4.
//!
//! * The plant (eq. 3-5) is integrated with step `dt`; the controller is
//!   sampled every `period / dt` steps and its command held (zero-order hold).
//! * With each controller sample, τ is read at both rotor centres (eq. 11)
//!   and the command is passed through the aerodynamic block (eq. 10, 12);
//!   the resulting `(F3, T2, T7)` are held with the command (or renewed every
//!   step with `sim.aero_every_step`). A recorded row holds the state at `t`
//!   and exactly the forces that act over `[t, t + dt)`.
//! * Collisions: an exact footprint check (parry2d) gives a clearance budget;
//!   each step spends `dt · v_max`, where `v_max` bounds the speed of every
//!   footprint point, and a new exact check is made when it runs out. No
//!   state between checks can come closer than the margin unnoticed.
//! * The whole state — plant, controller integrators, held command, step
//!   counter, collision budget — is one `Copy` value ([`SimState`]), so a
//!   flight can be stopped at a tree node and continued bit-for-bit.

use crate::aero::{block, TauField};
use crate::control::{Command, Controller, ControllerState, Reference};
use crate::dynamics::{Inputs, Model, State};
use crate::geometry::{rotor_positions_trig, Footprint};
use crate::params::SimConfig;
use crate::scene::Scene;
use std::sync::atomic::{AtomicBool, Ordering};

/// A time-parameterized reference for `(q1, q3, q7)`, sampled at step `k`.
pub trait ReferenceSource {
    /// Reference at step `k` (time `k · dt`).
    fn at(&self, k: u64) -> Reference;
}

/// Minimum-jerk rest-to-rest motion from `from` to `from + delta` over steps
/// `[k0, k0 + n]`: `σ(s) = 10s³ - 15s⁴ + 6s⁵`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Segment {
    /// First step.
    pub k0: u64,
    /// Duration in steps (> 0).
    pub n: u64,
    /// Start `(x, z, q7)`.
    pub from: [f64; 3],
    /// Displacement `(Δx, Δz, Δq7)`.
    pub delta: [f64; 3],
}

impl Segment {
    /// Last step of the segment.
    pub fn k_end(&self) -> u64 {
        self.k0 + self.n
    }

    /// End point `from + delta`.
    pub fn to(&self) -> [f64; 3] {
        [
            self.from[0] + self.delta[0],
            self.from[1] + self.delta[1],
            self.from[2] + self.delta[2],
        ]
    }

    /// Reference at step `k`, clamped to the segment.
    #[inline]
    pub fn eval(&self, k: u64, dt: f64) -> Reference {
        let kk = k.clamp(self.k0, self.k_end()) - self.k0;
        let s = kk as f64 / self.n as f64;
        let tt = self.n as f64 * dt;
        let s2 = s * s;
        let s3 = s2 * s;
        let p = s3 * (10.0 - 15.0 * s + 6.0 * s2);
        let v = 30.0 * s2 * (1.0 - 2.0 * s + s2) / tt;
        let a = 60.0 * s * (1.0 - 3.0 * s + 2.0 * s2) / (tt * tt);
        let mut r = Reference::default();
        for i in 0..3 {
            r.q[i] = self.from[i] + self.delta[i] * p;
            r.v[i] = self.delta[i] * v;
            r.a[i] = self.delta[i] * a;
        }
        r
    }
}

/// A reference made of consecutive [`Segment`]s; before the first it holds the
/// start, after the last it holds the end.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PathReference {
    /// Integration step the step counts refer to \[s\].
    pub dt: f64,
    /// Segments in time order.
    pub segments: Vec<Segment>,
}

impl PathReference {
    /// Last step of the motion.
    pub fn k_end(&self) -> u64 {
        self.segments.last().map_or(0, |s| s.k_end())
    }
}

impl ReferenceSource for PathReference {
    #[inline]
    fn at(&self, k: u64) -> Reference {
        if self.segments.is_empty() {
            return Reference::default();
        }
        let i = self.segments.partition_point(|s| s.k_end() <= k);
        let i = i.min(self.segments.len() - 1);
        self.segments[i].eval(k, self.dt)
    }
}

/// One segment with its step length: the reference of a single tree edge.
#[derive(Clone, Copy, Debug)]
pub struct SegmentRef {
    /// The motion.
    pub seg: Segment,
    /// Step \[s\].
    pub dt: f64,
}

impl ReferenceSource for SegmentRef {
    #[inline]
    fn at(&self, k: u64) -> Reference {
        self.seg.eval(k, self.dt)
    }
}

/// The complete simulation state: everything needed to continue a flight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimState {
    /// Step counter (time = `k · dt`).
    pub k: u64,
    /// Plant state.
    pub x: State,
    /// Controller integrators.
    pub ctrl: ControllerState,
    /// Command held since the last controller sample.
    pub cmd: Command,
    /// Forces the plant receives (the command through the aerodynamic block), held likewise.
    pub inp: Inputs,
    /// τ at the left and right rotors when `inp` was computed.
    pub tau: (f64, f64),
    /// Clearance budget left before the next exact check \[m\] (< 0: check now).
    pub budget: f64,
    /// Smallest clearance seen by exact checks so far \[m\].
    pub min_clearance: f64,
}

impl SimState {
    /// A still hover at `q = (q1, q3, 0, q7)` at step 0, with the controller's
    /// integrators at their equilibrium values (a bumpless start in flight).
    pub fn hover(controller: &Controller, q1: f64, q3: f64, q7: f64) -> Self {
        let q = [q1, q3, 0.0, q7];
        SimState {
            k: 0,
            x: State { q, u: [0.0; 4] },
            ctrl: controller.hover_state(&q),
            cmd: Command::default(),
            inp: Inputs::default(),
            tau: (1.0, 1.0),
            budget: -1.0,
            min_clearance: f64::INFINITY,
        }
    }
}

/// Where and when a flight ended badly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Violation {
    /// Time \[s\].
    pub t: f64,
    /// Configuration at that time.
    pub q: [f64; 4],
    /// Clearance at that time \[m\].
    pub clearance: f64,
    /// Nearest obstacle (index in the scene).
    pub obstacle: Option<usize>,
    /// True when the footprint left the operational limits.
    pub out_of_limits: bool,
}

/// How a flight ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    /// The whole requested interval was flown without violation.
    Completed,
    /// The footprint violated the safety margin or the limits.
    Collision(Violation),
    /// The state became NaN or ran away.
    Divergence {
        /// Time \[s\].
        t: f64,
        /// Which check failed.
        reason: &'static str,
    },
    /// Stopped by the cancel flag.
    Cancelled {
        /// Time \[s\].
        t: f64,
    },
}

impl Outcome {
    /// True for [`Outcome::Completed`].
    pub fn is_completed(&self) -> bool {
        matches!(self, Outcome::Completed)
    }
}

/// Recorded columns of a flight (one row per step, plus the final state).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Trace {
    /// Time \[s\].
    pub t: Vec<f64>,
    /// Configuration columns `q1 q3 q5 q7`.
    pub q: [Vec<f64>; 4],
    /// Speed columns `u1 u3 u5 u7`.
    pub u: [Vec<f64>; 4],
    /// Commanded lift `F3,OAE` \[N\].
    pub f3_cmd: Vec<f64>,
    /// Commanded pitch torque `T2,OAE` \[N m\].
    pub t2_cmd: Vec<f64>,
    /// Arm torque \[N m\].
    pub t7: Vec<f64>,
    /// Lift the plant received \[N\].
    pub f3: Vec<f64>,
    /// Pitch torque the plant received \[N m\].
    pub t2: Vec<f64>,
    /// τ at the left rotor.
    pub tau_left: Vec<f64>,
    /// τ at the right rotor.
    pub tau_right: Vec<f64>,
    /// Exact clearance from the footprint to the scene \[m\].
    pub clearance: Vec<f64>,
    /// Pitch reference the controller computed \[rad\].
    pub pitch_ref: Vec<f64>,
}

impl Trace {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Column names in CSV order.
    pub const COLUMNS: [&'static str; 17] = [
        "t",
        "q1",
        "q3",
        "q5",
        "q7",
        "u1",
        "u3",
        "u5",
        "u7",
        "f3_cmd",
        "t2_cmd",
        "t7",
        "f3",
        "t2",
        "tau_left",
        "tau_right",
        "clearance",
    ];

    /// Column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        Some(match name {
            "t" => &self.t,
            "q1" => &self.q[0],
            "q3" => &self.q[1],
            "q5" => &self.q[2],
            "q7" => &self.q[3],
            "u1" => &self.u[0],
            "u3" => &self.u[1],
            "u5" => &self.u[2],
            "u7" => &self.u[3],
            "f3_cmd" => &self.f3_cmd,
            "t2_cmd" => &self.t2_cmd,
            "t7" => &self.t7,
            "f3" => &self.f3,
            "t2" => &self.t2,
            "tau_left" => &self.tau_left,
            "tau_right" => &self.tau_right,
            "clearance" => &self.clearance,
            "pitch_ref" => &self.pitch_ref,
            _ => return None,
        })
    }

    /// The trace as CSV text with a header row.
    pub fn to_csv(&self) -> String {
        let mut s = Trace::COLUMNS.join(",");
        s.push('\n');
        let cols: Vec<&[f64]> = Trace::COLUMNS
            .iter()
            .map(|c| self.column(c).unwrap_or(&[]))
            .collect();
        for i in 0..self.len() {
            for (j, c) in cols.iter().enumerate() {
                if j > 0 {
                    s.push(',');
                }
                s.push_str(&format!("{}", c[i]));
            }
            s.push('\n');
        }
        s
    }

    fn push(&mut self, t: f64, x: &State, cmd: &Command, inp: &Inputs, tau: (f64, f64), c: f64) {
        self.t.push(t);
        for i in 0..4 {
            self.q[i].push(x.q[i]);
            self.u[i].push(x.u[i]);
        }
        self.f3_cmd.push(cmd.f3);
        self.t2_cmd.push(cmd.t2);
        self.t7.push(cmd.t7);
        self.f3.push(inp.f3);
        self.t2.push(inp.t2);
        self.tau_left.push(tau.0);
        self.tau_right.push(tau.1);
        self.clearance.push(c);
        self.pitch_ref.push(cmd.pitch_ref);
    }
}

/// The closed loop over one scene and τ field. Cheap to share between threads.
#[derive(Clone, Copy, Debug)]
pub struct Simulator<'a, T: TauField> {
    /// Plant.
    pub model: &'a Model,
    /// Controller.
    pub controller: &'a Controller,
    /// Scene for collision checks.
    pub scene: &'a Scene,
    /// τ field (`NoAero` for the world without aerodynamics).
    pub tau: &'a T,
    /// Step and limits.
    pub cfg: SimConfig,
    ctrl_every: u64,
    body_radius: f64,
}

/// Error building a simulator.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The controller period is not a whole number of integration steps.
    #[error("controller period {period} s is not a whole multiple of dt = {dt} s")]
    Period {
        /// Controller period \[s\].
        period: f64,
        /// Step \[s\].
        dt: f64,
    },
    /// Bad simulator configuration.
    #[error("sim.{0}: {1}")]
    Config(&'static str, String),
}

impl<'a, T: TauField> Simulator<'a, T> {
    /// Assembles a simulator; the controller period must be `n · dt`.
    pub fn new(
        model: &'a Model,
        controller: &'a Controller,
        scene: &'a Scene,
        tau: &'a T,
        cfg: SimConfig,
    ) -> Result<Self, SimError> {
        cfg.validate().map_err(|(f, m)| SimError::Config(f, m))?;
        let ratio = controller.period() / cfg.dt;
        let n = ratio.round();
        if n < 1.0 || (ratio - n).abs() > 1e-9 * ratio {
            return Err(SimError::Period {
                period: controller.period(),
                dt: cfg.dt,
            });
        }
        Ok(Self {
            model,
            controller,
            scene,
            tau,
            cfg,
            ctrl_every: n as u64,
            body_radius: model.params.body_radius(),
        })
    }

    /// Steps between controller samples.
    pub fn ctrl_every(&self) -> u64 {
        self.ctrl_every
    }

    /// Steady hover at `q = (q1, q3, 0, q7)`, at step 0.
    pub fn hover_start(&self, q1: f64, q3: f64, q7: f64) -> SimState {
        SimState::hover(self.controller, q1, q3, q7)
    }

    /// Time of a state \[s\].
    pub fn time(&self, s: &SimState) -> f64 {
        s.k as f64 * self.cfg.dt
    }

    #[inline]
    fn speed_bound(&self, x: &State) -> f64 {
        let p = &self.model.params;
        (x.u[0] * x.u[0] + x.u[1] * x.u[1]).sqrt()
            + x.u[2].abs() * self.body_radius
            + (x.u[2] + x.u[3]).abs() * p.l_b
    }

    /// Exact footprint check of the current state: renews the clearance
    /// budget and the minimum clearance; returns the clearance and, when the
    /// state violates the margin or the limits, the violation.
    #[inline]
    fn exact_update(&self, s: &mut SimState, margin: f64) -> (f64, Option<Violation>) {
        let chk = self
            .scene
            .check(&Footprint::new(&self.model.params, &s.x.q));
        let c = chk.clearance.distance;
        s.min_clearance = s.min_clearance.min(c);
        s.budget = (c - margin).min(chk.limit_slack);
        let violation = (s.budget < 0.0).then(|| Violation {
            t: self.time(s),
            q: s.x.q,
            clearance: c,
            obstacle: chk.clearance.obstacle,
            out_of_limits: chk.limit_slack < 0.0,
        });
        (c, violation)
    }

    /// Flies from `s` until step `k_end` (or the first violation), following
    /// `reference`. Records every step into `trace` when given (then every
    /// step also gets an exact clearance). Allocation-free without a trace.
    pub fn run<R: ReferenceSource>(
        &self,
        s: &mut SimState,
        reference: &R,
        k_end: u64,
        mut trace: Option<&mut Trace>,
        cancel: Option<&AtomicBool>,
    ) -> Outcome {
        let dt = self.cfg.dt;
        let d1 = self.model.params.d1;
        let margin = self.scene.safety_margin;
        let recording = trace.is_some();
        // Steps until the next controller sample (k ≡ 0 mod ctrl_every), kept
        // as a countdown so the loop needs no division per step.
        let mut to_tick = (self.ctrl_every - s.k % self.ctrl_every) % self.ctrl_every;
        let mut v_now = self.speed_bound(&s.x);
        while s.k < k_end {
            let ticked = to_tick == 0;
            if ticked {
                to_tick = self.ctrl_every;
                if let Some(c) = cancel {
                    if s.k % (self.ctrl_every * 64) == 0 && c.load(Ordering::Relaxed) {
                        return Outcome::Cancelled { t: self.time(s) };
                    }
                }
                s.cmd = self
                    .controller
                    .update(&mut s.ctrl, &s.x, &reference.at(s.k));
            }
            // Collision monitor (before the step: the state at time k).
            let need_exact = recording || s.budget < 0.0;
            let mut clearance = f64::NAN;
            if need_exact {
                let (c, violation) = self.exact_update(s, margin);
                clearance = c;
                if let Some(v) = violation {
                    if let Some(tr) = trace.as_deref_mut() {
                        tr.push(self.time(s), &s.x, &s.cmd, &s.inp, s.tau, c);
                    }
                    return Outcome::Collision(v);
                }
            }
            let t5 = s.x.q[2].sin_cos();
            if ticked || self.cfg.aero_every_step {
                (s.inp, s.tau) = self.aero_block(&s.x, &s.cmd, d1, t5);
            }
            if let Some(tr) = trace.as_deref_mut() {
                tr.push(self.time(s), &s.x, &s.cmd, &s.inp, s.tau, clearance);
            }
            let v0 = v_now;
            s.x = self.model.rk4_step_trig(&s.x, &s.inp, dt, t5);
            s.k += 1;
            to_tick -= 1;
            let v1 = self.speed_bound(&s.x);
            v_now = v1;
            if v1.is_nan() || v1 >= self.cfg.max_speed * 4.0 {
                return Outcome::Divergence {
                    t: self.time(s),
                    reason: if v1.is_nan() {
                        "state is NaN"
                    } else {
                        "speed runaway"
                    },
                };
            }
            let fastest = s.x.u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if fastest > self.cfg.max_speed {
                return Outcome::Divergence {
                    t: self.time(s),
                    reason: "speed runaway",
                };
            }
            s.budget -= dt * v0.max(v1);
        }
        // The final state is covered by the budget (a lower bound on its slack);
        // a recorded flight also gets its exact clearance in the last row. The
        // check schedule depends only on the states, never on where a run was
        // split, so a flight continued from a stored state is bit-identical.
        if let Some(tr) = trace {
            let (c, violation) = self.exact_update(s, margin);
            tr.push(self.time(s), &s.x, &s.cmd, &s.inp, s.tau, c);
            if let Some(v) = violation {
                return Outcome::Collision(v);
            }
        }
        Outcome::Completed
    }

    /// The aerodynamic block (eq. 10-12): what the plant receives for `cmd`,
    /// with `sin_cos(q5)` of the state already known.
    #[inline]
    fn aero_block(
        &self,
        x: &State,
        cmd: &Command,
        d1: f64,
        t5: (f64, f64),
    ) -> (Inputs, (f64, f64)) {
        let (l, r) = rotor_positions_trig(&self.model.params, &x.q, t5);
        let tl = self.tau.tau(l);
        let tr = self.tau.tau(r);
        let (f3, t2) = block::apply(cmd.f3, cmd.t2, tl, tr, d1);
        (Inputs { f3, t2, t7: cmd.t7 }, (tl, tr))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::{NoAero, UniformTau};
    use crate::params::{ControllerConfig, VehicleParams};
    use crate::scene::Limits;

    fn world() -> (Model, Controller, Scene) {
        let m = Model::new(VehicleParams::default());
        let c = Controller::new(&m, ControllerConfig::default());
        let s = Scene::new(
            Limits {
                x: [-50.0, 50.0],
                z: [-50.0, 50.0],
            },
            vec![],
            0.2,
        )
        .unwrap();
        (m, c, s)
    }

    #[test]
    fn min_jerk_segment_is_rest_to_rest() {
        let seg = Segment {
            k0: 100,
            n: 1000,
            from: [1.0, 2.0, 3.0],
            delta: [2.0, -1.0, 0.5],
        };
        let a = seg.eval(100, 1e-3);
        let b = seg.eval(1100, 1e-3);
        assert_eq!(a.q, [1.0, 2.0, 3.0]);
        assert_eq!(b.q, seg.to());
        for i in 0..3 {
            assert_eq!(a.v[i], 0.0);
            assert!(b.v[i].abs() < 1e-12 && b.a[i].abs() < 1e-9);
        }
        // Velocity is the derivative of position (central difference).
        let dt = 1e-3;
        let m = seg.eval(500, dt);
        let p = seg.eval(501, dt);
        let n = seg.eval(499, dt);
        for i in 0..3 {
            assert!(((p.q[i] - n.q[i]) / (2.0 * dt) - m.v[i]).abs() < 1e-4);
            assert!(((p.v[i] - n.v[i]) / (2.0 * dt) - m.a[i]).abs() < 1e-3);
        }
    }

    #[test]
    fn closed_loop_hover_stays_put() {
        let (m, c, s) = world();
        let sim = Simulator::new(&m, &c, &s, &NoAero, SimConfig::default()).unwrap();
        let mut st = sim.hover_start(0.0, 0.0, 0.9);
        let r = PathReference {
            dt: 1e-3,
            segments: vec![Segment {
                k0: 0,
                n: 1,
                from: [0.0, 0.0, 0.9],
                delta: [0.0; 3],
            }],
        };
        assert!(sim.run(&mut st, &r, 5000, None, None).is_completed());
        for v in st.x.q.iter().zip([0.0, 0.0, 0.0, 0.9]) {
            assert!((v.0 - v.1).abs() < 1e-9, "{:?}", st.x.q);
        }
    }

    #[test]
    fn integral_action_rejects_ten_percent_extra_thrust() {
        let (m, c, s) = world();
        let tau = UniformTau(1.1);
        let sim = Simulator::new(&m, &c, &s, &tau, SimConfig::default()).unwrap();
        let mut st = sim.hover_start(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let r = PathReference {
            dt: 1e-3,
            segments: vec![Segment {
                k0: 0,
                n: 1,
                from: [0.0, 0.0, std::f64::consts::FRAC_PI_2],
                delta: [0.0; 3],
            }],
        };
        let mut tr = Trace::default();
        assert!(sim
            .run(&mut st, &r, 30_000, Some(&mut tr), None)
            .is_completed());
        let peak = tr.q[1].iter().fold(0.0f64, |a, v| a.max(*v));
        // Linear prediction: z'' = 1.1 a_cmd + 0.1 g with the PID on z, i.e.
        // the error obeys s³ + 1.1 (kd s² + kp s + ki) driven by the step 0.1 g.
        let g = c.gz;
        let (mut z, mut v, mut iz, mut lin_peak) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let h = 1e-4;
        for _ in 0..300_000 {
            let a = 1.1 * (-g.kd * v - g.kp * z - g.ki * iz) + 0.1 * 9.81;
            iz += h * z;
            z += h * v;
            v += h * a;
            lin_peak = lin_peak.max(z);
        }
        assert!(
            (peak - lin_peak).abs() < 0.15 * lin_peak,
            "peak {peak} vs linear {lin_peak}"
        );
        assert!(st.x.q[1].abs() < 2e-3, "final z error {}", st.x.q[1]);
        // The controller commanded the reduced thrust the plant needed.
        let f3 = *tr.f3_cmd.last().unwrap();
        assert!((f3 * 1.1 - m.total_mass() * 9.81).abs() < 0.05);
    }

    #[test]
    fn arm_swings_through_180_without_a_jump() {
        let (m, c, s) = world();
        let sim = Simulator::new(&m, &c, &s, &NoAero, SimConfig::default()).unwrap();
        let start = 2.8;
        let mut st = sim.hover_start(0.0, 0.0, start);
        // From 2.8 rad across ±π to -2.8 (= 3.48): a 0.68 rad move the short way.
        let delta = crate::control::wrap_angle(-2.8 - start);
        let r = PathReference {
            dt: 1e-3,
            segments: vec![Segment {
                k0: 0,
                n: 3000,
                from: [0.0, 0.0, start],
                delta: [0.0, 0.0, delta],
            }],
        };
        let mut tr = Trace::default();
        assert!(sim
            .run(&mut st, &r, 6000, Some(&mut tr), None)
            .is_completed());
        let max_step = tr.q[3]
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max);
        assert!(max_step < 0.01, "arm angle jumped by {max_step}");
        assert!(crate::control::wrap_angle(st.x.q[3] + 2.8).abs() < 0.01);
        let max_t7 = tr.t7.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(max_t7 < 3.0, "no violent torque: {max_t7}");
        // And a full turn the long way round (through the top and bottom).
        let mut st = sim.hover_start(0.0, 0.0, 0.0);
        let r = PathReference {
            dt: 1e-3,
            segments: vec![Segment {
                k0: 0,
                n: 8000,
                from: [0.0, 0.0, 0.0],
                delta: [0.0, 0.0, -std::f64::consts::TAU],
            }],
        };
        let mut tr = Trace::default();
        assert!(sim
            .run(&mut st, &r, 12_000, Some(&mut tr), None)
            .is_completed());
        let last = *tr.q[3].last().unwrap();
        assert!((last + std::f64::consts::TAU).abs() < 0.01, "{last}");
        let z_dev = tr.q[1].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(z_dev < 0.1, "UAV altitude held during the swing: {z_dev}");
    }

    #[test]
    fn continuation_is_bit_identical() {
        let (m, c, s) = world();
        let sim = Simulator::new(&m, &c, &s, &NoAero, SimConfig::default()).unwrap();
        let r = PathReference {
            dt: 1e-3,
            segments: vec![
                Segment {
                    k0: 0,
                    n: 1500,
                    from: [0.0, 0.0, 0.0],
                    delta: [1.0, 0.5, 1.0],
                },
                Segment {
                    k0: 1500,
                    n: 2000,
                    from: [1.0, 0.5, 1.0],
                    delta: [-2.0, 0.0, -2.0],
                },
            ],
        };
        let mut a = sim.hover_start(0.0, 0.0, 0.0);
        sim.run(&mut a, &r, 4000, None, None);
        let mut b = sim.hover_start(0.0, 0.0, 0.0);
        sim.run(&mut b, &r, 1500, None, None);
        sim.run(&mut b, &r, 4000, None, None);
        assert_eq!(a, b);
    }

    #[test]
    fn holding_tau_with_the_command_matches_evaluating_it_every_step() {
        // A pass under a ceiling, through its edge: the held aerodynamic block
        // and the per-step one give the same flight to well under a millimetre.
        let m = Model::new(VehicleParams::default());
        let c = Controller::new(&m, ControllerConfig::default());
        let scene = Scene::new(
            Limits {
                x: [-10.0, 10.0],
                z: [0.0, 10.0],
            },
            vec![crate::scene::Obstacle {
                name: "deck".into(),
                polygon: vec![[-10.0, 6.0], [0.0, 6.0], [0.0, 7.0], [-10.0, 7.0]],
            }],
            0.1,
        )
        .unwrap();
        let tau = crate::aero::SceneTau::new(&scene, &crate::params::AeroConfig::default(), 0.19);
        let r = PathReference {
            dt: 1e-3,
            segments: vec![Segment {
                k0: 0,
                n: 6000,
                from: [3.0, 5.3, 0.0],
                delta: [-5.0, 0.0, 0.0],
            }],
        };
        let mut ends = Vec::new();
        for every in [false, true] {
            let cfg = SimConfig {
                aero_every_step: every,
                ..SimConfig::default()
            };
            let sim = Simulator::new(&m, &c, &scene, &tau, cfg).unwrap();
            let mut st = sim.hover_start(3.0, 5.3, 0.0);
            assert!(sim.run(&mut st, &r, 8000, None, None).is_completed());
            ends.push(st.x.q);
        }
        for i in 0..4 {
            assert!((ends[0][i] - ends[1][i]).abs() < 2e-4, "{ends:?}");
        }
        // The deck really acted: the UAV was pulled up on entering.
        assert!(ends[0][1] > 5.3 + 1e-3, "{ends:?}");
    }

    #[test]
    fn bad_period_is_an_error() {
        let (m, _, s) = world();
        let c = Controller::new(
            &m,
            ControllerConfig {
                rate_hz: 300.0,
                ..ControllerConfig::default()
            },
        );
        let cfg = SimConfig {
            dt: 0.002,
            ..SimConfig::default()
        };
        assert!(matches!(
            Simulator::new(&m, &c, &s, &NoAero, cfg),
            Err(SimError::Period { .. })
        ));
    }
}
