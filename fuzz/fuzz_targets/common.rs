// The fuzz targets' bodies, shared with the stable smoke test
// (tests/fuzz_corpus.rs includes this file): any input must give a value
// or a clean error, never a panic, and what loads must round-trip.

/// A scenario file: load it; a loaded scenario written back loads again, equal.
pub(crate) fn scenario(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(s) = arslrm::Scenario::from_toml_str(text, "fuzz.toml") {
        let again = s.to_toml_string();
        let b = arslrm::Scenario::from_toml_str(&again, "again.toml")
            .expect("a resolved scenario loads again");
        assert_eq!(again, b.to_toml_string(), "round trip");
    }
}

/// A plan.json text: read it; a read document's scenario loads or errs cleanly.
pub(crate) fn plan_json(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(doc) = arslrm::PlanDocument::from_json(text, "fuzz.json") {
        let _ = doc.scenario("fuzz.json");
        let _ = doc.reference.path();
    }
}
