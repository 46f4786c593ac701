//! `plan.svg`: the scene with the planned and executed paths and the
//! vehicle at labelled instants (Fig. 16-21).

use crate::geometry::{end_effector, rotor_positions, Footprint};
use crate::math;
use crate::plan::{Execution, PlanResult, PlannerKind};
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
    let f = Frame::new(l.x, l.z);
    let (px, pz, scale) = (|x: f64| f.px(x), |z: f64| f.pz(z), f.scale);
    let height = f.bottom() + LEGEND_H + SUMMARY_H;
    let mut s = String::new();
    s.push_str(&format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{height:.0}\" viewBox=\"0 0 {w:.1} {height:.1}\" font-family=\"sans-serif\">\n",
        w = f.width()
    ));
    s.push_str("<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
    s.push_str(&f.axes());
    // The scene, clipped to the frame (obstacles reach beyond it).
    s.push_str(&format!(
        "<clipPath id=\"scene\"><rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\"/></clipPath>\n<g clip-path=\"url(#scene)\">\n",
        px(f.x0),
        pz(f.z1),
        PLOT_W,
        (f.z1 - f.z0) * scale
    ));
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
    // A strength of one's own in greys.
    let (light, dark) = plan
        .planner
        .map_or(("#c8c8c8", "#505050"), PlannerKind::colours);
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
        "{}: {} seed {} — {} — cost {:.1}",
        scn.name,
        plan.strength,
        plan.seed,
        match plan.reference.kind() {
            crate::trajectory::TrajectoryKind::Smooth => "smooth trajectory",
            crate::trajectory::TrajectoryKind::RestToRest => "rest-to-rest edges",
        },
        plan.cost
    );
    // The verdict and the measurements on lines of their own: a verdict
    // with its violation is long enough to fill the width by itself.
    let mut lines: Vec<(String, u32)> = vec![(head, 14)];
    match exec {
        Some(e) => {
            lines.push((format!("executed {}: {}", e.world_name(), e.verdict()), 14));
            lines.push((
                format!(
                    "min clearance {:.3} m — end-effector error {:.3} m",
                    e.min_clearance, e.end_effector_error
                ),
                12,
            ));
            if let Some(c) = &e.crash {
                lines.push((c.line(), 11));
            }
        }
        None => lines.push(("not executed".to_string(), 14)),
    }
    s.push_str("</g>\n");
    let violation = exec.is_some_and(|e| e.violation.is_some());
    s.push_str(&f.scale_bar());
    s.push_str(&legend(f.bottom(), f.width(), light, dark, violation));
    let mut y = f.bottom() + LEGEND_H;
    for (text, size) in lines {
        y += f64::from(size) + 4.0;
        s.push_str(&format!(
            "<text class=\"summary\" x=\"10\" y=\"{y:.1}\" font-size=\"{size}\">{}</text>\n",
            xml(&text)
        ));
    }
    s.push_str("</svg>\n");
    s
}

/// Left margin (z tick labels and axis title) \[px\].
const LEFT: f64 = 62.0;
/// Top margin \[px\].
const TOP: f64 = 12.0;
/// Width of the scene \[px\].
const PLOT_W: f64 = 900.0;
/// Below the scene: x tick labels and axis title \[px\].
const X_AXIS_H: f64 = 42.0;
/// One legend row \[px\].
const LEGEND_ROW_H: f64 = 18.0;
/// The legend's block: two rows \[px\].
const LEGEND_H: f64 = 2.0 * LEGEND_ROW_H + 8.0;
/// The summary lines (up to 14 + 14 + 12 + 11 px, each with 4 px of leading) \[px\].
const SUMMARY_H: f64 = 74.0;
/// Scene padding around the operational limits \[m\].
const PAD: f64 = 1.0;

/// The map from metres to SVG pixels, equal in x and z (so a reader can
/// measure on the drawing), and the axes that label it.
struct Frame {
    x0: f64,
    x1: f64,
    z0: f64,
    z1: f64,
    scale: f64,
}

impl Frame {
    fn new(x: [f64; 2], z: [f64; 2]) -> Self {
        let (x0, x1) = (x[0] - PAD, x[1] + PAD);
        Self {
            x0,
            x1,
            z0: z[0] - PAD,
            z1: z[1] + PAD,
            scale: PLOT_W / (x1 - x0),
        }
    }
    fn px(&self, x: f64) -> f64 {
        LEFT + (x - self.x0) * self.scale
    }
    fn pz(&self, z: f64) -> f64 {
        TOP + (self.z1 - z) * self.scale
    }
    fn width(&self) -> f64 {
        LEFT + PLOT_W + 16.0
    }
    /// Bottom of the x axis block \[px\].
    fn bottom(&self) -> f64 {
        self.pz(self.z0) + X_AXIS_H
    }

    /// Tick spacing \[m\]: the same in x and z.
    fn step(&self) -> f64 {
        tick_step((self.x1 - self.x0).max(self.z1 - self.z0))
    }

    /// Frame, ticks every [`Frame::step`] metres with grid lines, and axis titles.
    fn axes(&self) -> String {
        let mut s = String::from("<g class=\"axes\" font-size=\"12\">\n");
        let (left, right, top, bottom) = (
            self.px(self.x0),
            self.px(self.x1),
            self.pz(self.z1),
            self.pz(self.z0),
        );
        let step = self.step();
        for v in ticks(self.x0, self.x1, step) {
            let x = self.px(v);
            s.push_str(&format!(
                "<line class=\"grid\" x1=\"{x:.1}\" y1=\"{top:.1}\" x2=\"{x:.1}\" y2=\"{bottom:.1}\" stroke=\"#e4e4e4\" stroke-width=\"0.6\"/>\n<line class=\"tick-x\" x1=\"{x:.1}\" y1=\"{bottom:.1}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"black\"/>\n<text class=\"tick-x\" x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>\n",
                bottom + 5.0,
                bottom + 18.0,
                num(v)
            ));
        }
        for v in ticks(self.z0, self.z1, step) {
            let z = self.pz(v);
            s.push_str(&format!(
                "<line class=\"grid\" x1=\"{left:.1}\" y1=\"{z:.1}\" x2=\"{right:.1}\" y2=\"{z:.1}\" stroke=\"#e4e4e4\" stroke-width=\"0.6\"/>\n<line class=\"tick-z\" x1=\"{:.1}\" y1=\"{z:.1}\" x2=\"{left:.1}\" y2=\"{z:.1}\" stroke=\"black\"/>\n<text class=\"tick-z\" x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>\n",
                left - 5.0,
                left - 8.0,
                z + 4.0,
                num(v)
            ));
        }
        s.push_str(&format!(
            "<rect class=\"frame\" x=\"{left:.1}\" y=\"{top:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"black\" stroke-width=\"0.8\"/>\n",
            right - left,
            bottom - top
        ));
        s.push_str(&format!(
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\" font-size=\"13\">x [m]</text>\n<text x=\"16\" y=\"{:.1}\" text-anchor=\"middle\" font-size=\"13\" transform=\"rotate(-90 16 {:.1})\">z [m]</text>\n",
            0.5 * (left + right),
            bottom + 34.0,
            0.5 * (top + bottom),
            0.5 * (top + bottom)
        ));
        s.push_str("</g>\n");
        s
    }
}

impl Frame {
    /// A scale bar one tick step long, labelled, under the frame's right
    /// end (outside the scene, so that no obstacle hides it).
    fn scale_bar(&self) -> String {
        let step = self.step();
        let len = step * self.scale;
        let right = self.px(self.x1);
        let by = self.pz(self.z0) + 30.0;
        let bx = right - 40.0 - len;
        format!(
            "<g class=\"scale-bar\" font-size=\"12\"><line x1=\"{bx:.1}\" y1=\"{by:.1}\" x2=\"{:.1}\" y2=\"{by:.1}\" stroke=\"black\" stroke-width=\"3\"/><line x1=\"{bx:.1}\" y1=\"{:.1}\" x2=\"{bx:.1}\" y2=\"{:.1}\" stroke=\"black\"/><line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"black\"/><text x=\"{:.1}\" y=\"{:.1}\">{} m</text></g>\n",
            bx + len,
            by - 5.0,
            by + 5.0,
            bx + len,
            by - 5.0,
            bx + len,
            by + 5.0,
            bx + len + 6.0,
            by + 4.0,
            num(step)
        )
    }
}

/// A tick spacing of 1, 2 or 5 times a power of ten giving 5 to 12 ticks over `span` metres.
fn tick_step(span: f64) -> f64 {
    let raw = span / 10.0;
    let p = math::powf(10.0, math::log10(raw).floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&s| s >= raw)
        .unwrap_or(10.0 * p)
}

/// Multiples of `step` in `[lo, hi]`.
fn ticks(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

/// A tick value without trailing zeros.
fn num(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// Width of one legend character at 11 px \[px\] (DejaVu Sans' widest
/// lowercase average, so that entries never run into each other).
const LEGEND_CHAR_W: f64 = 6.6;

/// The legend at `y`, in rows no wider than `width`: what each stroke of
/// the drawing is; the first violation's circle only when there is one.
fn legend(y: f64, width: f64, light: &str, dark: &str, violation: bool) -> String {
    let items: [(&str, &str, &str, f64); 7] = [
        (light, "8 5", "planned UAV centre", 2.5),
        (light, "2 4", "planned end effector", 2.0),
        (dark, "none", "executed UAV centre", 2.0),
        (dark, "1 2", "executed end effector", 1.5),
        ("black", "4 3", "safety margin", 0.8),
        ("red", "none", "operational limits", 1.5),
        ("red", "none", "first violation (circle)", 2.5),
    ];
    let mut s =
        format!("<g class=\"legend\" font-size=\"11\" transform=\"translate(0 {y:.1})\">\n");
    let (mut x, mut row) = (10.0, 0.0);
    for (colour, dash, label, w) in items.into_iter().take(if violation { 7 } else { 6 }) {
        let item_w = 30.0 + LEGEND_CHAR_W * label.chars().count() as f64;
        if x > 10.0 && x + item_w > width - 10.0 {
            x = 10.0;
            row += LEGEND_ROW_H;
        }
        s.push_str(&format!(
            "<line x1=\"{x:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{colour}\" stroke-width=\"{w}\" stroke-dasharray=\"{dash}\"/><text x=\"{:.1}\" y=\"{:.1}\">{label}</text>\n",
            row + 12.0,
            x + 26.0,
            row + 12.0,
            x + 30.0,
            row + 16.0
        ));
        x += item_w + 14.0;
    }
    s.push_str("</g>\n");
    s
}

/// Text for XML content and attributes: the five markup characters escaped,
/// and any character XML 1.0 does not allow (control characters; names are
/// refused with them at load time, `scene::name_problem`) left out.
fn xml(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(c),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => {}
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::PlanRequest;
    use crate::plan::PlannerKind;

    /// Every `<tag class="class" ...>` element's attribute `attr` and text.
    fn elements(svg: &str, tag: &str, class: &str, attr: &str) -> Vec<(f64, String)> {
        let open = format!("<{tag} class=\"{class}\"");
        svg.match_indices(&open)
            .map(|(i, _)| {
                let rest = &svg[i..];
                let end = rest.find('>').unwrap();
                let head = &rest[..end];
                let key = format!(" {attr}=\"");
                let a = head.find(&key).unwrap() + key.len();
                let v: f64 = head[a..a + head[a..].find('"').unwrap()].parse().unwrap();
                let text = rest[end + 1..].split('<').next().unwrap().to_string();
                (v, text)
            })
            .collect()
    }

    fn obstacle_points(svg: &str, name: &str) -> Vec<[f64; 2]> {
        let title = format!("<title>{name}</title>");
        let at = svg.find(&title).unwrap();
        let start = svg[..at].rfind("points=\"").unwrap() + 8;
        let pts = &svg[start..start + svg[start..].find('"').unwrap()];
        pts.split_whitespace()
            .map(|p| {
                let (x, z) = p.split_once(',').unwrap();
                [x.parse().unwrap(), z.parse().unwrap()]
            })
            .collect()
    }

    #[test]
    fn text_is_escaped_for_xml_content_and_attributes() {
        assert_eq!(
            xml("a \"b\" <c> & 'd'"),
            "a &quot;b&quot; &lt;c&gt; &amp; &apos;d&apos;"
        );
        // Characters XML 1.0 refuses are left out (names with them are
        // refused at load time; this keeps any other text well-formed).
        assert_eq!(xml("x\u{1b}[31my\u{0}z\tw"), "x[31myz\tw");
        assert_eq!(xml("Überbau 橋"), "Überbau 橋");
    }

    #[test]
    fn tick_steps_are_round() {
        assert_eq!(tick_step(12.0), 2.0);
        assert_eq!(tick_step(8.0), 1.0);
        assert_eq!(tick_step(40.0), 5.0);
        assert_eq!(ticks(-2.5, 9.5, 2.0), vec![-2.0, 0.0, 2.0, 4.0, 6.0, 8.0]);
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(2.5), "2.5");
    }

    #[test]
    fn legend_rows_fit_and_list_a_violation_only_when_there_is_one() {
        for violation in [false, true] {
            let svg = legend(0.0, 962.0, "#aaa", "#333", violation);
            assert_eq!(svg.contains("first violation"), violation);
            // (x, y, label length) of each entry's text: none passes the
            // width, and on one row each starts after the previous one's end.
            let entries: Vec<(f64, f64, usize)> = svg
                .split("<text ")
                .skip(1)
                .map(|part| {
                    let attr = |k: &str| -> f64 {
                        let a = part.find(k).unwrap() + k.len();
                        part[a..a + part[a..].find('"').unwrap()].parse().unwrap()
                    };
                    let label = &part[part.find('>').unwrap() + 1..part.find('<').unwrap()];
                    (attr("x=\""), attr("y=\""), label.chars().count())
                })
                .collect();
            assert_eq!(entries.len(), if violation { 7 } else { 6 });
            for &(x, _, len) in &entries {
                assert!(x + LEGEND_CHAR_W * len as f64 <= 962.0 - 10.0);
            }
            let same_row: Vec<_> = entries.windows(2).filter(|w| w[0].1 == w[1].1).collect();
            assert!(same_row.len() >= 4, "{entries:?}");
            for w in same_row {
                let ((px, _, plen), (x, _, _)) = (w[0], w[1]);
                assert!(x - 30.0 >= px + LEGEND_CHAR_W * plen as f64, "{w:?}");
            }
        }
    }

    #[test]
    fn ticks_scale_bar_and_obstacles_share_one_transform() {
        let scn = crate::scenario::Scenario::from_toml_str(
            include_str!("../../../../scenarios/bridge.toml"),
            "bridge.toml",
        )
        .unwrap();
        let mut req = PlanRequest::new(scn, PlannerKind::MpArm);
        req.iterations = Some(400);
        let svg = req.run(&crate::Hooks::default()).unwrap().svg();
        // The deck is x in [-3, 6], z in [8, 9]: its right edge lies on the
        // tick labelled 6 and its soffit on the tick labelled 8.
        let deck = obstacle_points(&svg, "deck");
        let right = deck.iter().map(|p| p[0]).fold(f64::MIN, f64::max);
        let soffit = deck.iter().map(|p| p[1]).fold(f64::MIN, f64::max);
        let xt = elements(&svg, "text", "tick-x", "x");
        let zt = elements(&svg, "line", "tick-z", "y1");
        let x6 = xt
            .iter()
            .find(|(_, t)| t == "6")
            .expect("an x tick at 6 m")
            .0;
        assert!((x6 - right).abs() < 0.11, "{x6} vs {right}");
        let labels: Vec<String> = elements(&svg, "text", "tick-z", "y")
            .into_iter()
            .map(|(_, t)| t)
            .collect();
        let i8 = labels
            .iter()
            .position(|t| t == "8")
            .expect("a z tick at 8 m");
        assert!((zt[i8].0 - soffit).abs() < 0.11, "{} vs {soffit}", zt[i8].0);
        // Ticks are evenly spaced with equal metres per pixel in x and z.
        let dx = xt[1].0 - xt[0].0;
        let dz = zt[0].0 - zt[1].0;
        assert!((dx - dz).abs() < 0.11, "{dx} vs {dz}");
        // The scale bar is one tick step long.
        let bar = &svg[svg.find("class=\"scale-bar\"").unwrap()..];
        let bar = &bar[..bar.find("</g>").unwrap()];
        let xs: Vec<f64> = ["x1=\"", "x2=\""]
            .iter()
            .map(|k| {
                let a = bar.find(k).unwrap() + k.len();
                bar[a..a + bar[a..].find('"').unwrap()].parse().unwrap()
            })
            .collect();
        assert!(((xs[1] - xs[0]) - dx).abs() < 0.11);
        assert!(bar.contains(">2 m</text>"));
        for label in [
            "x [m]",
            "z [m]",
            "planned UAV centre",
            "executed UAV centre",
            "safety margin",
        ] {
            assert!(svg.contains(&format!(">{label}</text>")), "{label}");
        }
        assert!(svg.contains("class=\"summary\""));
    }
}
