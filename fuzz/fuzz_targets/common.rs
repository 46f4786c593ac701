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

/// A plan.json text: read it. What reads is bounded (a flight of at most
/// `MAX_FLIGHT_ROWS` rows) and whole (it writes back to a text that reads
/// again, to the same text); its scenario loads or errs cleanly, and a
/// loaded one fits the plan or errs cleanly.
pub(crate) fn plan_json(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(doc) = arslrm::PlanDocument::from_json(text, "fuzz.json") else {
        return;
    };
    assert!(doc.reference.k_end < arslrm::report::json::MAX_FLIGHT_ROWS);
    let again = doc.to_json();
    let back = arslrm::PlanDocument::from_json(&again, "again.json")
        .unwrap_or_else(|e| panic!("a read plan reads again: {e}"));
    assert_eq!(back.to_json(), again, "round trip");
    if let Ok(scn) = doc.scenario("fuzz.json") {
        let _ = doc.fits(&scn, "fuzz.json");
    }
    let _ = doc.reference.path();
}
