//! The text formats: every column as CSV, PX4's `TrajectorySetpoint` as CSV,
//! and the polynomial pieces as JSON. Numbers are written in their shortest
//! round-trip form, so the same plan gives the same bytes on every machine.

use super::{Export, Row};
use std::fmt::Write;

/// The `csv` format's columns, in order (`lat`, `lon`, `alt` only for a
/// frame with a geodetic origin).
pub const CSV_COLUMNS: [&str; 46] = [
    "t",
    "x",
    "z",
    "q7",
    "vx",
    "vz",
    "v7",
    "ax",
    "az",
    "a7",
    "jx",
    "jz",
    "j7",
    "pitch",
    "pitch_rate",
    "pitch_acc",
    "f3_ff",
    "t2_ff",
    "t7_ff",
    "east",
    "north",
    "up",
    "v_east",
    "v_north",
    "v_up",
    "a_east",
    "a_north",
    "a_up",
    "j_east",
    "j_north",
    "j_up",
    "yaw_enu",
    "north_ned",
    "east_ned",
    "down_ned",
    "yaw_ned",
    "tau_left",
    "tau_right",
    "clearance",
    "flown_q1",
    "flown_q3",
    "flown_q5",
    "flown_q7",
    "lat",
    "lon",
    "alt",
];

/// PX4 `TrajectorySetpoint` fields (px4_msgs/msg/TrajectorySetpoint.msg),
/// arrays flattened as `ulog2csv` names them.
pub const PX4_COLUMNS: [&str; 15] = [
    "timestamp",
    "position[0]",
    "position[1]",
    "position[2]",
    "velocity[0]",
    "velocity[1]",
    "velocity[2]",
    "acceleration[0]",
    "acceleration[1]",
    "acceleration[2]",
    "jerk[0]",
    "jerk[1]",
    "jerk[2]",
    "yaw",
    "yawspeed",
];

/// Time \[s\] as PX4's microsecond timestamp.
pub fn micros(t: f64) -> u64 {
    (t * 1e6).round() as u64
}

fn line(out: &mut String, cells: impl IntoIterator<Item = f64>) {
    let mut first = true;
    for c in cells {
        if !first {
            out.push(',');
        }
        first = false;
        // Debug: shortest round-trip digits, with an exponent when small or large.
        let _ = write!(out, "{c:?}");
    }
    out.push('\n');
}

/// Every column ([`CSV_COLUMNS`]): the plane reference, feed-forward, ENU,
/// NED, WGS84 and the validated flight's prediction.
pub fn csv(ex: &Export, rows: &[Row]) -> String {
    let geo = ex.frame.config.geodetic_origin.is_some();
    // The last three columns (lat, lon, alt) only with a geodetic origin.
    let n = CSV_COLUMNS.len() - if geo { 0 } else { 3 };
    let mut out = CSV_COLUMNS[..n].join(",");
    out.push('\n');
    for r in rows {
        let mut cells = vec![r.t];
        for d in &r.d[..4] {
            cells.extend_from_slice(d);
        }
        // `d` is (position, velocity, acceleration, jerk) × (x, z, q7); the
        // columns are grouped per derivative.
        cells.extend_from_slice(&r.pitch);
        cells.extend_from_slice(&r.ff);
        for v in &r.enu {
            cells.extend_from_slice(v);
        }
        cells.push(ex.frame.yaw_enu);
        cells.extend_from_slice(&r.ned[0]);
        cells.push(ex.frame.yaw_ned);
        cells.extend_from_slice(&r.predicted);
        cells.extend_from_slice(&r.flown);
        if let Some(g) = r.geodetic {
            cells.extend_from_slice(&g);
        }
        line(&mut out, cells);
    }
    out
}

/// PX4's `TrajectorySetpoint` ([`PX4_COLUMNS`]): NED position, velocity,
/// acceleration and jerk, the NED yaw of the nose and a zero yaw rate
/// (the plane does not turn); timestamps in µs from the plan's start.
pub fn px4_csv(rows: &[Row], yaw_ned: f64) -> String {
    let mut out = PX4_COLUMNS.join(",");
    out.push('\n');
    for r in rows {
        let _ = write!(out, "{},", micros(r.t));
        let mut cells = Vec::with_capacity(14);
        for v in &r.ned {
            cells.extend_from_slice(v);
        }
        cells.push(yaw_ned);
        cells.push(0.0);
        line(&mut out, cells);
    }
    out
}

/// One axis' coefficients mapped to a world axis: `o + s · c`.
fn world_axis(o: f64, s: f64, c: &[f64; 6]) -> [f64; 6] {
    let mut w = c.map(|x| s * x);
    w[0] += o;
    w
}

/// The `poly` format: every piece's coefficients in the plane and in ENU and
/// NED, with the frame and units.
pub fn poly_json(ex: &Export) -> String {
    use serde_json::json;
    let f = &ex.frame;
    let o = f.origin_enu;
    let pieces: Vec<_> = ex
        .pieces
        .iter()
        .map(|p| {
            let [x, z, q7] = &p.c;
            let east = world_axis(o[0], f.x_enu[0], x);
            let north = world_axis(o[1], f.x_enu[1], x);
            let up = world_axis(o[2], 1.0, z);
            let down = up.map(|c| -c);
            json!({
                "t0": p.t0,
                "t1": p.t1,
                "duration": p.duration,
                "plane": { "x": x, "z": z, "q7": q7 },
                "enu": { "east": east, "north": north, "up": up },
                "ned": { "north": north, "east": east, "down": down },
            })
        })
        .collect();
    let doc = json!({
        "format": "arslrm-poly",
        "version": 1,
        "scenario": ex.document.scenario,
        "planner": ex.document.planner.name(),
        "seed": ex.document.seed,
        "kind": ex.document.reference.kind.name(),
        "polynomial": "p(tau) = sum_j c[j] tau^j, tau = t - t0 [s], j = 0..5; SI units (m, rad)",
        "frame": {
            "origin_enu_m": f.origin_enu,
            "geodetic_origin": f.config.geodetic_origin,
            "heading_deg": f.config.heading_deg,
            "facing": f.config.facing.name(),
            "plane_x_enu": f.x_enu,
            "plane_normal_enu": f.y_enu,
            "yaw_enu": f.yaw_enu,
            "yaw_ned": f.yaw_ned,
        },
        "duration": ex.duration(),
        "pieces": pieces,
    });
    let mut s = serde_json::to_string_pretty(&doc).expect("JSON of plain numbers and strings");
    s.push('\n');
    s
}
