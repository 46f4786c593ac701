//! Results as files: `plan.json` ([`json::PlanDocument`]), the executed
//! flight as CSV ([`crate::sim::Trace::to_csv`]) and `plan.svg` ([`svg`]).

pub mod json;
pub mod svg;

pub use json::{DocumentError, PlanDocument, SCHEMA_VERSION};
