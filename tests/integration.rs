//! The core's integration tests, one module per file of `tests/`, in one
//! test binary (one link instead of one per file). Run one file's tests with
//! `cargo test -p arslrm --test integration -- smooth::`.

#[path = "architecture.rs"]
mod architecture;
#[path = "ceiling_band.rs"]
mod ceiling_band;
#[path = "control_poles.rs"]
mod control_poles;
#[path = "cost_weights.rs"]
mod cost_weights;
#[path = "crash_attribution.rs"]
mod crash_attribution;
#[path = "extension.rs"]
mod extension;
#[path = "footprint_fast.rs"]
mod footprint_fast;
#[path = "fuzz_corpus.rs"]
mod fuzz_corpus;
#[path = "ompl_log.rs"]
mod ompl_log;
#[path = "planner_contract.rs"]
mod planner_contract;
#[path = "properties.rs"]
mod properties;
#[path = "recorded_flight.rs"]
mod recorded_flight;
#[path = "risk.rs"]
mod risk;
#[path = "scenario_files.rs"]
mod scenario_files;
#[path = "smooth.rs"]
mod smooth;
#[path = "trust.rs"]
mod trust;
