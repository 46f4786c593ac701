//! The same plan on every machine: SHA-256 digests of the `plan.json` of
//! MP-ARM, MP-ARM-DA, MP-ARM-ADA and MP-ARM-RADA on each shipped scenario
//! (a reduced budget, executed), and of a risk assessment, against the
//! digests committed in `tests/data/golden-digests.txt`.
//!
//! The wall-clock fields (`planning.time_s`, `planning.smoothing.time_s`,
//! `planning.cost_history[].time_s`) and the count of validations (ADD
//! checks later candidates speculatively on idle threads, so it depends on
//! timing) are removed first; everything else, every column of the
//! reference and of the executed flight included, is digested bit for bit.
//! `scripts/test-all` runs this once more with `ARSLRM_NO_AVX2=1` (the
//! portable lanes): the digests must not change.
//!
//! `cargo test -p arslrm --test golden -- --ignored bless` rewrites the file
//! (after a change that is meant to change plans; say why in the commit).

use arslrm::{PlanRequest, PlannerKind, Scenario};
use sha2::{Digest, Sha256};

const FILE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/data/golden-digests.txt"
);

fn scenario(name: &str) -> Scenario {
    Scenario::load(format!(
        "{}/../../scenarios/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// The plan.json text without its wall-clock and timing-dependent fields,
/// in a canonical form (serde_json's maps are sorted by key).
fn canonical(plan_json: &str) -> String {
    let mut v: serde_json::Value = serde_json::from_str(plan_json).unwrap();
    let p = v["planning"].as_object_mut().unwrap();
    for k in ["time_s", "validations"] {
        assert!(p.remove(k).is_some(), "planning.{k} is in plan.json");
    }
    if let Some(s) = p.get_mut("smoothing").and_then(|s| s.as_object_mut()) {
        s.remove("time_s");
    }
    for c in p["cost_history"].as_array_mut().unwrap() {
        c.as_object_mut().unwrap().remove("time_s");
    }
    serde_json::to_string(&v).unwrap()
}

fn digest(text: &str) -> String {
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// `(label, digest)` of every golden case, in file order.
fn cases() -> Vec<(String, String)> {
    let mut out = Vec::new();
    for name in ["bridge", "corridor", "pipe_rack"] {
        let scn = scenario(name);
        // (planner, iterations, extended up to): solved or not, the digest
        // covers the search; a solved one also its smoothing and flight.
        for (kind, iterations, most) in [
            (PlannerKind::MpArm, 1500, 20_000),
            (PlannerKind::Da, 300, 5000),
            (PlannerKind::Ada, 300, 5000),
            (PlannerKind::Rada, 120, 1500),
        ] {
            // A small budget, extended to the first solution.
            let mut scn = scn.clone();
            scn.planner.iterations = iterations;
            scn.planner.max_iterations = most;
            let mut req = PlanRequest::new(scn, kind);
            req.seed = Some(1);
            req.ensemble = Some(4);
            req.threads = Some(2);
            let run = req.run(&Default::default()).unwrap();
            let text = canonical(&run.document().unwrap().to_json());
            out.push((format!("{name} {}", kind.name()), digest(&text)));
            if name == "bridge" && kind == PlannerKind::Ada {
                // The perturbed worlds: noise, wind, gusts, masses, τ.
                let risk = run.risk(24, 7, None).unwrap().unwrap();
                out.push((
                    format!("{name} {} risk", kind.name()),
                    digest(&format!("{risk:?}")),
                ));
            }
        }
    }
    out
}

fn digests_text() -> String {
    cases().iter().map(|(l, d)| format!("{l} {d}\n")).collect()
}

/// Rewrites the committed digests (not a check; run on purpose).
#[test]
#[ignore = "rewrites tests/data/golden-digests.txt"]
fn bless() {
    std::fs::write(FILE, digests_text()).unwrap();
}

#[test]
fn plans_flights_and_risks_have_their_committed_digests() {
    let text = digests_text();
    let want = std::fs::read_to_string(FILE).unwrap();
    let diff: Vec<String> = want
        .lines()
        .zip(text.lines())
        .filter(|(w, g)| w != g)
        .map(|(w, g)| format!("  committed {w}\n  computed  {g}"))
        .collect();
    assert!(
        diff.is_empty() && want.lines().count() == text.lines().count(),
        "the plans differ from the committed digests (ARSLRM_NO_AVX2 = {:?}):\n{}",
        std::env::var_os("ARSLRM_NO_AVX2"),
        diff.join("\n")
    );
}
