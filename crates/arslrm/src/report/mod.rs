//! Results as files: `plan.json` ([`json::PlanDocument`]), the executed
//! flight as CSV ([`crate::sim::Trace::to_csv`]) and `plan.svg` ([`svg`]).

pub mod json;
pub mod svg;

/// A CSV table: `header` then `rows`, each field quoted where it must be
/// (a comma, a quote, a line break: RFC 4180, by the `csv` crate), lines
/// ending in `\n`. What `campaign.csv`, `risk.csv` and `flight.csv` are.
pub fn csv_table<R, F>(header: &[&str], rows: R) -> String
where
    R: IntoIterator<Item = F>,
    F: IntoIterator,
    F::Item: AsRef<[u8]>,
{
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    // Writing into memory cannot fail; a row of another width is a bug.
    w.write_record(header)
        .expect("a CSV header writes to memory");
    for row in rows {
        w.write_record(row).expect("a CSV row writes to memory");
    }
    let bytes = w.into_inner().expect("a CSV table flushes to memory");
    String::from_utf8(bytes).expect("CSV of UTF-8 fields is UTF-8")
}

pub use json::{DocumentError, PlanDocument, SCHEMA_VERSION};
