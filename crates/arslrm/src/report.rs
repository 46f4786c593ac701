//! Results as files: `plan.json` (planning, reference, execution, resolved
//! scenario), the executed flight as CSV, and `plan.svg`, the scene with the
//! planned and executed paths and the vehicle at labelled instants
//! (Fig. 16-21).

use crate::geometry::{end_effector, rotor_positions, Footprint};
use crate::plan::execute::Execution;
use crate::plan::{PlanResult, PlannerKind};
use crate::scenario::Scenario;
use crate::sim::{PathReference, ReferenceSource};
use crate::world::World;
use serde_json::{json, Value};

/// Version of the `plan.json` layout.
pub const SCHEMA_VERSION: u32 = 1;

/// Errors reading a saved plan.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// Not JSON, or a field is missing or of the wrong type.
    #[error("plan file: {0}")]
    Format(String),
    /// The embedded scenario does not load.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
}

/// The reference sampled at every `every`-th step of `0..=k_end`: time and
/// `(q1, q3, q5, q7)` columns, with `q5 = 0` (the planner leaves pitch to the
/// controller).
pub fn reference_columns(r: &PathReference, k_end: u64, every: u64) -> (Vec<f64>, [Vec<f64>; 4]) {
    let mut t = Vec::new();
    let mut cols: [Vec<f64>; 4] = Default::default();
    let mut k = 0;
    while k <= k_end {
        let s = r.at(k);
        t.push(k as f64 * r.dt);
        cols[0].push(s.q[0]);
        cols[1].push(s.q[1]);
        cols[2].push(0.0);
        cols[3].push(s.q[2]);
        k += every.max(1);
    }
    (t, cols)
}

/// The `plan.json` document.
pub fn plan_json(scn: &Scenario, plan: &PlanResult, exec: Option<&Execution>) -> Value {
    let planning = json!({
        "solved": plan.status == crate::plan::PlanStatus::Solved,
        "status": plan.status,
        "stop": plan.stop,
        "iterations": plan.iterations,
        "nodes": plan.nodes,
        "time_s": plan.time_s,
        "cost": if plan.cost.is_finite() { json!(plan.cost) } else { Value::Null },
        "cost_tree": finite_or_null(plan.cost_tree),
        "shortcuts": plan.shortcuts,
        "e_uav": plan.e_uav,
        "e_arm": plan.e_arm,
        "validations": plan.validations,
        "rewires": plan.rewires.0,
        "rewires_refused": plan.rewires.1,
        "cost_history": plan.history,
        "waypoints": plan.waypoints,
    });
    let (t, [q1, q3, q5, q7]) = reference_columns(&plan.reference, plan.k_end, 1);
    let mut reference = json!({ "t": t, "q1": q1, "q3": q3, "q5": q5, "q7": q7 });
    reference["segments"] = json!(plan.reference.segments);
    reference["dt"] = json!(plan.reference.dt);
    reference["k_end"] = json!(plan.k_end);
    let execution = exec.map(|e| {
        let tr = &e.flight.trace;
        let mut v = json!({});
        for c in crate::sim::Trace::COLUMNS {
            v[c] = json!(tr.column(c).unwrap_or(&[]));
        }
        v["pitch_ref"] = json!(tr.pitch_ref);
        v["collided"] = json!(e.collided);
        v["min_clearance"] = json!(finite_or_null(e.min_clearance));
        v["end_effector_error"] = json!(e.end_effector_error);
        v["tracking_rms"] = json!(e.tracking_rms);
        v["tracking_max"] = json!(e.tracking_max);
        v["energy_uav"] = json!(e.energy_uav);
        v["energy_arm"] = json!(e.energy_arm);
        v["uav_path_length"] = json!(e.uav_path_length);
        v["arm_angular_displacement"] = json!(e.arm_angular_displacement);
        v["duration"] = json!(e.duration);
        v["first_violation"] = match e.violation {
            Some(x) => json!({
                "t": x.t, "q": x.q, "clearance": x.clearance,
                "obstacle": x.obstacle.map(|i| scn.scene.obstacles[i].name.clone()),
                "out_of_limits": x.out_of_limits,
            }),
            None => Value::Null,
        };
        v["divergence"] = match e.divergence {
            Some((t, reason)) => json!({ "t": t, "reason": reason }),
            None => Value::Null,
        };
        v
    });
    json!({
        "schema_version": SCHEMA_VERSION,
        "arslrm_version": env!("CARGO_PKG_VERSION"),
        "scenario": scn.name,
        "planner": plan.planner.name(),
        "seed": plan.seed,
        "planning": planning,
        "reference": reference,
        "execution": execution.unwrap_or(Value::Null),
        "scenario_toml": scn.to_toml_string(),
    })
}

fn finite_or_null(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// A saved plan read back: its scenario, planner, reference and end step.
#[derive(Debug, Clone)]
pub struct SavedPlan {
    /// The resolved scenario embedded in the file.
    pub scenario: Scenario,
    /// Planner that made it.
    pub planner: PlannerKind,
    /// The validated reference segments.
    pub reference: PathReference,
    /// Last step to fly.
    pub k_end: u64,
}

/// Reads a `plan.json` text.
pub fn read_plan(text: &str, origin: &str) -> Result<SavedPlan, ReportError> {
    let v: Value = serde_json::from_str(text)
        .map_err(|e| ReportError::Format(format!("{origin}: not valid JSON: {e}")))?;
    let field = |name: &str| {
        v.get(name)
            .ok_or_else(|| ReportError::Format(format!("{origin}: missing field `{name}`")))
    };
    let toml = field("scenario_toml")?
        .as_str()
        .ok_or_else(|| ReportError::Format(format!("{origin}: `scenario_toml` is not a string")))?;
    let scenario = Scenario::from_toml_str(toml, &format!("{origin} (scenario_toml)"))?;
    let planner: PlannerKind = serde_json::from_value(field("planner")?.clone())
        .map_err(|e| ReportError::Format(format!("{origin}: `planner`: {e}")))?;
    let r = field("reference")?;
    let reference = PathReference {
        dt: serde_json::from_value(r.get("dt").cloned().unwrap_or(Value::Null))
            .map_err(|e| ReportError::Format(format!("{origin}: `reference.dt`: {e}")))?,
        segments: serde_json::from_value(r.get("segments").cloned().unwrap_or(Value::Null))
            .map_err(|e| ReportError::Format(format!("{origin}: `reference.segments`: {e}")))?,
    };
    let k_end: u64 = serde_json::from_value(r.get("k_end").cloned().unwrap_or(Value::Null))
        .map_err(|e| ReportError::Format(format!("{origin}: `reference.k_end`: {e}")))?;
    if reference.dt != scenario.sim.dt {
        return Err(ReportError::Format(format!(
            "{origin}: reference.dt = {} differs from the scenario's sim.dt = {}",
            reference.dt, scenario.sim.dt
        )));
    }
    for (i, s) in reference.segments.iter().enumerate() {
        let ok = s.n > 0
            && s.from.iter().chain(s.delta.iter()).all(|x| x.is_finite())
            && (i == 0 || s.k0 == reference.segments[i - 1].k_end());
        if !ok {
            return Err(ReportError::Format(format!(
                "{origin}: reference.segments[{i}] is malformed or not contiguous"
            )));
        }
    }
    if k_end > 100_000_000 || k_end < reference.k_end() {
        return Err(ReportError::Format(format!(
            "{origin}: reference.k_end = {k_end} is out of range"
        )));
    }
    Ok(SavedPlan {
        scenario,
        planner,
        reference,
        k_end,
    })
}

/// Colours of a planner's paths: (planned, executed), after the paper's figures.
fn colours(kind: PlannerKind) -> (&'static str, &'static str) {
    match kind {
        PlannerKind::MpArm => ("#8fb8e8", "#1f4e9c"),
        PlannerKind::Da => ("#9fd8a0", "#1e7b34"),
        PlannerKind::Ada => ("#f6c08a", "#c25e00"),
    }
}

/// `plan.svg`: scene, margins, limits, τ-effect zone, planned (dashed,
/// light) and executed (solid, dark) paths of the UAV centre and the end
/// effector, and the vehicle at instants 0, i1…i4, f.
pub fn render_svg(
    world: &World,
    scn: &Scenario,
    plan: &PlanResult,
    exec: Option<&Execution>,
) -> String {
    let l = world.scene.limits;
    let pad = 1.0;
    let (x0, x1, z0, z1) = (l.x[0] - pad, l.x[1] + pad, l.z[0] - pad, l.z[1] + pad);
    let scale = 900.0 / (x1 - x0);
    let width = 900.0;
    let height = (z1 - z0) * scale;
    let px = |x: f64| (x - x0) * scale;
    let pz = |z: f64| (z1 - z) * scale;
    let mut s = String::new();
    s.push_str(&format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{:.0}\" viewBox=\"0 0 {width:.1} {:.1}\" font-family=\"sans-serif\">\n",
        height + 48.0,
        height + 48.0
    ));
    s.push_str("<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
    // Obstacles, with the safety margin drawn as a dashed offset outline.
    let m = world.scene.safety_margin;
    for ob in &world.scene.obstacles {
        let pts: String = ob
            .polygon
            .iter()
            .map(|p| format!("{:.1},{:.1} ", px(p[0]), pz(p[1])))
            .collect();
        s.push_str(&format!(
            "<polygon points=\"{pts}\" fill=\"#8c8c8c\" stroke=\"#444\" stroke-width=\"1\"><title>{}</title></polygon>\n",
            xml(&ob.name)
        ));
        let (lo, hi) = ob.polygon.iter().fold(
            ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
            |(lo, hi), p| {
                (
                    [lo[0].min(p[0]), lo[1].min(p[1])],
                    [hi[0].max(p[0]), hi[1].max(p[1])],
                )
            },
        );
        s.push_str(&format!(
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" rx=\"{:.1}\" fill=\"none\" stroke=\"black\" stroke-dasharray=\"4 3\" stroke-width=\"0.8\"/>\n",
            px(lo[0] - m), pz(hi[1] + m), (hi[0] - lo[0] + 2.0 * m) * scale, (hi[1] - lo[1] + 2.0 * m) * scale, m * scale
        ));
    }
    // Operational limits.
    s.push_str(&format!(
        "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"red\" stroke-width=\"1.5\"/>\n",
        px(l.x[0]), pz(l.z[1]), (l.x[1] - l.x[0]) * scale, (l.z[1] - l.z[0]) * scale
    ));
    // Goal.
    s.push_str(&format!(
        "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{:.1}\" fill=\"red\" fill-opacity=\"0.5\" stroke=\"red\"><title>viewing point</title></circle>\n",
        px(scn.goal.point[0]), pz(scn.goal.point[1]), (scn.goal.tolerance * scale).max(3.0)
    ));
    let (light, dark) = colours(plan.planner);
    let poly = |pts: &[[f64; 2]], colour: &str, dash: &str, w: f64| {
        let d: String = pts
            .iter()
            .map(|p| format!("{:.1},{:.1} ", px(p[0]), pz(p[1])))
            .collect();
        format!(
            "<polyline points=\"{d}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"{w}\" stroke-dasharray=\"{dash}\"/>\n"
        )
    };
    let p = &world.model.params;
    // Planned paths (UAV centre and end effector, pitch 0).
    let every = 20;
    let mut uav_ref = Vec::new();
    let mut ee_ref = Vec::new();
    let mut k = 0;
    while k <= plan.k_end {
        let r = plan.reference.at(k);
        uav_ref.push([r.q[0], r.q[1]]);
        ee_ref.push(end_effector(p, &[r.q[0], r.q[1], 0.0, r.q[2]]));
        k += every;
    }
    s.push_str(&poly(&uav_ref, light, "8 5", 2.5));
    s.push_str(&poly(&ee_ref, light, "2 4", 2.0));
    if let Some(e) = exec {
        let tr = &e.flight.trace;
        let n = tr.len();
        let uav: Vec<[f64; 2]> = (0..n)
            .step_by(every as usize)
            .chain(n.checked_sub(1))
            .map(|i| [tr.q[0][i], tr.q[1][i]])
            .collect();
        let ee: Vec<[f64; 2]> = (0..n)
            .step_by(every as usize)
            .chain(n.checked_sub(1))
            .map(|i| end_effector(p, &[tr.q[0][i], tr.q[1][i], tr.q[2][i], tr.q[3][i]]))
            .collect();
        s.push_str(&poly(&uav, dark, "none", 2.0));
        s.push_str(&poly(&ee, dark, "1 2", 1.5));
        // Vehicle snapshots at 0, i1..i4, f.
        if n > 0 {
            let labels = ["0", "i1", "i2", "i3", "i4", "f"];
            for (j, lab) in labels.iter().enumerate() {
                let i = ((n - 1) * j) / 5;
                let q = [tr.q[0][i], tr.q[1][i], tr.q[2][i], tr.q[3][i]];
                let fp = Footprint::new(p, &q);
                let c = fp.corners();
                let pts: String = c
                    .iter()
                    .map(|v| format!("{:.1},{:.1} ", px(v[0]), pz(v[1])))
                    .collect();
                s.push_str(&format!("<polygon points=\"{pts}\" fill=\"{dark}\" fill-opacity=\"0.25\" stroke=\"{dark}\" stroke-width=\"1.2\"/>\n"));
                s.push_str(&format!(
                    "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{dark}\" stroke-width=\"2.5\"/>\n",
                    px(q[0]), pz(q[1]), px(fp.tip[0]), pz(fp.tip[1])
                ));
                let (rl, rr) = rotor_positions(p, &q);
                for r in [rl, rr] {
                    s.push_str(&format!(
                        "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"2\" fill=\"{dark}\"/>\n",
                        px(r[0]),
                        pz(r[1])
                    ));
                }
                s.push_str(&format!(
                    "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"13\" fill=\"{dark}\">{lab}</text>\n",
                    px(c[2][0]) + 3.0,
                    pz(c[2][1]) - 3.0
                ));
            }
        }
        if let Some(v) = e.violation {
            let fp = Footprint::new(p, &v.q);
            s.push_str(&format!(
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"9\" fill=\"none\" stroke=\"red\" stroke-width=\"2.5\"><title>first violation t = {:.2} s</title></circle>\n",
                px(fp.centre[0]), pz(fp.centre[1]), v.t
            ));
        }
    }
    let head = format!(
        "{}: {} seed {} — cost {:.1}",
        scn.name,
        plan.planner.name(),
        plan.seed,
        plan.cost
    );
    let line2 = match exec {
        Some(e) => format!(
            "executed with aerodynamics: {} — min clearance {:.3} m — end-effector error {:.3} m",
            match (e.violation, e.divergence) {
                (Some(v), _) => format!("COLLISION at t = {:.2} s", v.t),
                (None, Some((t, _))) => format!("DIVERGED at t = {t:.2} s"),
                _ => "collision-free".to_string(),
            },
            e.min_clearance,
            e.end_effector_error
        ),
        None => "not executed".to_string(),
    };
    s.push_str(&format!(
        "<text x=\"10\" y=\"{:.1}\" font-size=\"14\">{}</text>\n<text x=\"10\" y=\"{:.1}\" font-size=\"14\">{}</text>\n",
        height + 20.0,
        xml(&head),
        height + 38.0,
        xml(&line2)
    ));
    s.push_str("</svg>\n");
    s
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
