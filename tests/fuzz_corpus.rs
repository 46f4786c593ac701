//! The fuzz targets' bodies over their committed corpus, on stable: the smoke
//! CI runs (`fuzz/` holds the libFuzzer targets, run with `cargo +nightly fuzz`).

#[allow(dead_code)]
mod targets {
    include!("../fuzz/fuzz_targets/common.rs");
}

fn corpus(name: &str) -> Vec<Vec<u8>> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fuzz/corpus/").to_string() + name;
    let files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .map(|e| std::fs::read(e.unwrap().path()).unwrap())
        .collect();
    assert!(files.len() >= 5, "{dir}: {} inputs", files.len());
    files
}

#[test]
fn the_scenario_corpus_loads_or_fails_cleanly() {
    for data in corpus("scenario") {
        targets::scenario(&data);
        // Truncations and byte flips of every input too.
        for cut in [data.len() / 3, data.len() / 2, data.len().saturating_sub(7)] {
            targets::scenario(&data[..cut]);
        }
        for i in (0..data.len()).step_by(97) {
            let mut d = data.clone();
            d[i] ^= 0x5a;
            targets::scenario(&d);
        }
    }
}

#[test]
fn the_plan_json_corpus_reads_or_fails_cleanly() {
    for data in corpus("plan_json") {
        targets::plan_json(&data);
        for cut in [data.len() / 3, data.len() / 2, data.len().saturating_sub(7)] {
            targets::plan_json(&data[..cut]);
        }
        for i in (0..data.len()).step_by(997) {
            let mut d = data.clone();
            d[i] ^= 0x5a;
            targets::plan_json(&d);
        }
    }
}

#[test]
fn edited_plans_in_the_corpus_are_refused_by_name() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fuzz/corpus/plan_json/");
    let read = |f: &str| {
        let text = std::fs::read_to_string(format!("{dir}{f}")).unwrap();
        arslrm::PlanDocument::from_json(&text, f).map(|_| ())
    };
    for f in [
        "mp-arm.json",
        "da.json",
        "ada.json",
        "rada.json",
        "not_executed.json",
    ] {
        read(f).unwrap_or_else(|e| panic!("{f}: {e}"));
    }
    for (f, names) in [
        ("bad_schema.json", "schema_version = 3"),
        ("swapped_scene.json", "digests.scenario"),
        ("edited_segment.json", "reference"),
        ("huge_k_end.json", "reference.k_end"),
        ("edited_column.json", "reference"),
    ] {
        let e = read(f).expect_err(f).to_string();
        assert!(e.contains(names), "{f}: {e}");
    }
}
