//! Smooth trajectories (`planner.smooth`), checked from outside the planner:
//! what a plan flies is continuous in velocity and acceleration, within its
//! limits at every integration step, starts and ends at rest at the path's
//! ends, is what its validator accepted (the closed-loop planners' executed
//! flight is the validated one, bit for bit; MP-ARM's level footprint keeps
//! the margin at every step), and survives `plan.json`.

use arslrm::geometry::Footprint;
use arslrm::trajectory::{PlanReference, ReferenceSource, SmoothReference, TrajectoryKind};
use arslrm::{Hooks, PlanDocument, PlanRequest, PlanResult, PlanStatus, PlannerKind, Scenario};

fn small() -> Scenario {
    Scenario::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/planner_small.toml"
    ))
    .unwrap()
}

fn bridge() -> Scenario {
    Scenario::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/bridge.toml"
    ))
    .unwrap()
}

fn plan(scn: &Scenario, kind: PlannerKind, execute: bool) -> arslrm::PlanRun {
    let mut req = PlanRequest::new(scn.clone(), kind);
    req.execute = execute;
    req.run(&Hooks::default()).unwrap()
}

fn smooth_of(p: &PlanResult) -> &SmoothReference {
    match &p.reference {
        PlanReference::Smooth(s) => s,
        PlanReference::RestToRest(_) => panic!(
            "{:?} flies its rest-to-rest edges: {:?}",
            p.planner, p.smoothing
        ),
    }
}

/// Velocity and acceleration are continuous and consistent with position
/// (central differences agree to the jerk's `dt²` terms), at every step.
fn assert_c2(r: &SmoothReference) {
    let dt = r.dt;
    let end = r.k_end();
    let mut jmax = 0.0f64;
    for k in 0..=end {
        jmax = jmax.max(r.sample(k).3.iter().fold(0.0, |m, x| m.max(x.abs())));
    }
    for k in 1..end {
        let (q0, v0, a0, _) = r.sample(k - 1);
        let (_, v1, a1, _) = r.sample(k);
        let (q2, v2, a2, _) = r.sample(k + 1);
        for i in 0..3 {
            // v ≈ (q2 - q0) / 2dt to O(j dt²); a ≈ (v2 - v0) / 2dt likewise.
            let dv = (q2[i] - q0[i]) / (2.0 * dt) - v1[i];
            let da = (v2[i] - v0[i]) / (2.0 * dt) - a1[i];
            assert!(
                dv.abs() < jmax * dt * dt + 1e-9,
                "step {k} axis {i}: dv {dv}"
            );
            assert!(da.abs() < jmax * dt + 1e-9, "step {k} axis {i}: da {da}");
            // No jump from one step to the next beyond what the jerk allows.
            assert!((a2[i] - a0[i]).abs() <= 2.0 * jmax * dt + 1e-9, "step {k}");
        }
    }
    let (_, v, a, _) = r.sample(0);
    assert_eq!((v, a), ([0.0; 3], [0.0; 3]), "starts at rest");
    let (_, v, a, _) = r.sample(end);
    assert!(
        v.iter().chain(&a).all(|x| x.abs() < 1e-9),
        "ends at rest: {v:?} {a:?}"
    );
}

#[test]
fn every_planner_flies_a_smooth_trajectory_within_its_limits() {
    let scn = small();
    for kind in PlannerKind::ALL {
        let run = plan(&scn, kind, true);
        let p = &run.plan;
        assert_eq!(p.status, PlanStatus::Solved, "{kind:?}");
        let report = p.smoothing.as_ref().expect("planner.smooth is on");
        let r = smooth_of(p);
        assert!(report.applied && report.reason.is_none(), "{report:?}");
        assert_c2(r);
        // Within the limits at every step (with the rounding of a sample).
        let lim = report.limits;
        let (pk, _) = r.step_peaks(&lim, &[]);
        for (x, l, name) in [
            (pk.v, lim.v, "v"),
            (pk.a, lim.a, "a"),
            (pk.j, lim.j, "j"),
            (pk.w, lim.w, "w"),
            (pk.alpha, lim.alpha, "alpha"),
        ] {
            assert!(x <= l * (1.0 + 1e-12), "{kind:?}: {name} {x} > {l}");
        }
        assert_eq!(report.peaks.v, pk.v);
        // From the start to the goal pose the tree reached.
        let (first, last) = (r.knots[0], r.knots[r.knots.len() - 1]);
        let (w0, wn) = (p.waypoints[0], *p.waypoints.last().unwrap());
        assert_eq!(first.q, w0, "{kind:?}");
        assert_eq!(&last.q[..2], &wn[..2], "{kind:?}");
        assert!((arslrm::angles::wrap_angle(last.q[2] - wn[2])).abs() < 1e-12);
        let hold = (scn.sim.hold_s / scn.sim.dt).round() as u64;
        assert_eq!(p.k_end, r.k_end() + hold);
        // Shorter and cheaper than the rest-to-rest edges it replaced.
        let rr = p.rest_to_rest.as_ref().expect("the edges' figures");
        assert!(p.cost < rr.cost && p.k_end < rr.k_end, "{kind:?}");
        assert!(p.reference.k_end() < p.edges.k_end());
        // The executed flight is clear (the small scene is forgiving) and
        // lasts what the reference does.
        let e = run.execution.as_ref().unwrap();
        assert!(!e.collided, "{kind:?}: {}", e.verdict());
        assert!((e.duration - p.k_end as f64 * r.dt).abs() < 1e-9);
    }
}

#[test]
fn closed_loop_planners_execute_the_validated_smooth_flight_bit_for_bit() {
    let scn = small();
    for kind in [PlannerKind::Ada, PlannerKind::Rada] {
        let run = plan(&scn, kind, false);
        let p = &run.plan;
        smooth_of(p);
        let v = p.validated_end.expect("closed loop");
        let f = run.world.fly(&p.reference, p.k_end, true, None).unwrap();
        assert!(f.outcome.is_completed(), "{kind:?} {:?}", f.outcome);
        assert_eq!(f.state.k, v.k);
        assert_eq!(f.state.x, v.x, "{kind:?}: plant state");
        assert_eq!(f.state.ctrl, v.ctrl, "{kind:?}: controller state");
        assert_eq!(f.state.cmd, v.cmd);
    }
    // MP-ARM-DA validates without aerodynamics: that flight is the validated one.
    let run = plan(&scn, PlannerKind::Da, false);
    let p = &run.plan;
    smooth_of(p);
    let v = p.validated_end.unwrap();
    let f = run.world.fly(&p.reference, p.k_end, false, None).unwrap();
    assert!(f.outcome.is_completed());
    assert_eq!((f.state.x, f.state.ctrl), (v.x, v.ctrl));
}

#[test]
fn mp_arm_s_smooth_path_keeps_the_margin_at_every_step() {
    // The bridge, where the geometric plans hug the deck: the level
    // footprint along the smooth reference, checked at every integration step.
    let scn = bridge();
    let run = plan(&scn, PlannerKind::MpArm, false);
    let p = &run.plan;
    let r = smooth_of(p);
    for k in 0..=r.k_end() {
        let q = r.at(k).q;
        let fp = Footprint::new(&scn.vehicle, &[q[0], q[1], 0.0, q[2]]);
        assert!(!scn.scene.is_collision(&fp), "step {k}: {q:?}");
    }
}

#[test]
fn smoothing_off_flies_the_rest_to_rest_edges() {
    let mut scn = small();
    scn.planner.smooth = false;
    let p = plan(&scn, PlannerKind::Ada, false).plan;
    assert!(p.smoothing.is_none() && p.rest_to_rest.is_none());
    assert_eq!(p.reference.kind(), TrajectoryKind::RestToRest);
    assert_eq!(p.reference, PlanReference::RestToRest(p.edges.clone()));
    // The same search as with smoothing on: the same edges, and the smoothed
    // plan's rest-to-rest view is this plan.
    scn.planner.smooth = true;
    let s = plan(&scn, PlannerKind::Ada, false).plan;
    assert_eq!(s.edges, p.edges);
    let back = s.rest_to_rest();
    assert_eq!(back.reference, p.reference);
    assert_eq!(back.cost.to_bits(), p.cost.to_bits());
    assert_eq!(back.k_end, p.k_end);
    assert_eq!(back.validated_end, p.validated_end);
    assert_eq!((back.e_uav, back.e_arm), (p.e_uav, p.e_arm));
}

#[test]
fn a_smooth_plan_survives_plan_json_and_replays_the_same_flight() {
    let scn = small();
    let run = plan(&scn, PlannerKind::Ada, true);
    let text = run.document().unwrap().to_json();
    let doc = PlanDocument::from_json(&text, "plan.json").unwrap();
    assert_eq!(doc.reference.kind, TrajectoryKind::Smooth);
    assert_eq!(doc.reference.reference(), run.plan.reference);
    assert_eq!(doc.reference.path(), run.plan.edges);
    // The columns are the reference's own samples.
    let r = smooth_of(&run.plan);
    for k in [0u64, 1, 777, r.k_end() / 2, r.k_end(), doc.reference.k_end] {
        let (q, v, a, _) = r.sample(k);
        let i = k as usize;
        assert_eq!(
            [
                doc.reference.q1[i],
                doc.reference.q3[i],
                doc.reference.q7[i]
            ],
            q
        );
        assert_eq!(
            [
                doc.reference.v1[i],
                doc.reference.v3[i],
                doc.reference.v7[i]
            ],
            v
        );
        assert_eq!(
            [
                doc.reference.a1[i],
                doc.reference.a3[i],
                doc.reference.a7[i]
            ],
            a
        );
    }
    let replay = arslrm::ReplayRequest::from_json(&text, "plan.json", true)
        .unwrap()
        .run(None)
        .unwrap();
    let e = run.execution.unwrap();
    assert_eq!(replay.flight.state, e.flight.state);
    assert_eq!(replay.flight.trace, e.flight.trace);
}

#[test]
fn plan_json_refuses_knots_that_do_not_make_a_reference() {
    let run = plan(&small(), PlannerKind::MpArm, false);
    let text = run.document().unwrap().to_json();
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    type Edit = fn(&mut serde_json::Value);
    let cases: [(&str, Edit); 5] = [
        ("not after", |d| {
            d["reference"]["knots"][2]["k"] = d["reference"]["knots"][1]["k"].clone()
        }),
        ("must be 0", |d| d["reference"]["knots"][0]["k"] = 5.into()),
        ("at rest", |d| {
            let n = d["reference"]["knots"].as_array().unwrap().len();
            d["reference"]["knots"][n - 1]["v"][0] = 0.5.into()
        }),
        ("at least two", |d| {
            let first = d["reference"]["knots"][0].clone();
            d["reference"]["knots"] = serde_json::Value::Array(vec![first])
        }),
        ("finite", |d| {
            d["reference"]["knots"][1]["a"][1] = serde_json::Value::Null;
        }),
    ];
    for (want, edit) in cases {
        let mut d = doc.clone();
        edit(&mut d);
        let t = serde_json::to_string(&d).unwrap();
        let err = match PlanDocument::from_json(&t, "plan.json") {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted a plan whose knots are {want}"),
        };
        assert!(
            err.contains(want) || err.contains("not a plan document"),
            "{want}: {err}"
        );
    }
}
