//! The error every configuration check returns: which field, and what is
//! wrong with it. The scenario reader attaches the file and line.

/// A field with a bad value: `field` is a dotted path (`planner.iterations`,
/// `obstacles[1].polygon`), `message` says what is wrong and what is allowed.
///
/// ```
/// use arslrm::params::VehicleParams;
/// let bad = VehicleParams { m_a: -1.0, ..Default::default() };
/// let e = bad.validate().unwrap_err().within("vehicle");
/// assert_eq!(e.field, "vehicle.m_a");
/// assert_eq!(e.to_string(), "vehicle.m_a: must be > 0, got -1");
/// ```
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct FieldError {
    /// Dotted path of the field.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl FieldError {
    /// An error on `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The same error with its field placed inside `table` (`m_a` → `vehicle.m_a`).
    pub fn within(mut self, table: &str) -> Self {
        self.field = if self.field.is_empty() {
            table.to_string()
        } else {
            format!("{table}.{}", self.field)
        };
        self
    }
}

/// Reads a text file of at most `cap` bytes: a larger file (or an endless
/// one, such as `/dev/zero`) is refused after `cap + 1` bytes, not read
/// until memory runs out. The error is the message to show.
pub fn read_text(path: &std::path::Path, cap: u64) -> Result<String, String> {
    use std::io::Read;
    let f = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut bytes = Vec::new();
    f.take(cap + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > cap {
        return Err(format!(
            "larger than {} MiB: not a file of this kind",
            cap >> 20
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        )
    })
}

/// A number for a message: plain decimal in `[1e-4, 1e15)`, else scientific
/// (`1e308`, not 309 digits).
pub fn num(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A number for a message with `digits` decimals: fixed in `[1e-4, 1e15)`,
/// else scientific.
pub fn num_p(v: f64, digits: usize) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{v:.digits$}")
    } else {
        format!("{v:.digits$e}")
    }
}

/// Checks that `value` is finite and in `[lo, hi]`.
pub(crate) fn in_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), FieldError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!("must be in [{}, {}], got {}", num(lo), num(hi), num(value)),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_and_nesting() {
        let e = FieldError::new("m_a", "must be > 0, got -1").within("vehicle");
        assert_eq!(e.field, "vehicle.m_a");
        assert_eq!(e.to_string(), "vehicle.m_a: must be > 0, got -1");
        assert!(in_range("x", f64::NAN, 0.0, 1.0).is_err());
        assert!(in_range("x", 1.0, 0.0, 1.0).is_ok());
        assert_eq!(num(1e308), "1e308");
        assert_eq!(num(1e-320), "1e-320");
        assert_eq!(num(0.01), "0.01");
        assert_eq!(num(-2.5), "-2.5");
        let e = in_range("x", 1e308, 0.0, 1.0).unwrap_err();
        assert_eq!(e.message, "must be in [0, 1], got 1e308");
    }
}
