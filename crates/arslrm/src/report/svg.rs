//! `plan.svg`: the scene with the planned and executed paths and the
//! vehicle at labelled instants (Fig. 16-21).

use crate::geometry::{end_effector, rotor_positions, Footprint};
use crate::plan::{Execution, PlanResult};
use crate::scenario::Scenario;
use crate::trajectory::ReferenceSource;
use crate::world::World;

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
        height + 66.0,
        height + 66.0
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
    let (light, dark) = plan.planner.colours();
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
        if let Some(v) = &e.violation {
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
            "executed {}: {} — min clearance {:.3} m — end-effector error {:.3} m",
            e.world_name(),
            e.verdict(),
            e.min_clearance,
            e.end_effector_error
        ),
        None => "not executed".to_string(),
    };
    let line3 = exec
        .and_then(|e| e.crash.as_ref())
        .map(|c| c.line())
        .unwrap_or_default();
    s.push_str(&format!(
        "<text x=\"10\" y=\"{:.1}\" font-size=\"14\">{}</text>\n<text x=\"10\" y=\"{:.1}\" font-size=\"14\">{}</text>\n",
        height + 20.0,
        xml(&head),
        height + 38.0,
        xml(&line2)
    ));
    if !line3.is_empty() {
        s.push_str(&format!(
            "<text x=\"10\" y=\"{:.1}\" font-size=\"11\">{}</text>\n",
            height + 56.0,
            xml(&line3)
        ));
    }
    s.push_str("</svg>\n");
    s
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
