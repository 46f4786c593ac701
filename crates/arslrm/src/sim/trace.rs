//! The recorded columns of a flight and their CSV form.

use crate::control::Command;
use crate::dynamics::{Inputs, State};

/// Recorded columns of a flight (one row per step, plus the final state).
///
/// Serialised (in `plan.json`) as one array per column, keyed by the names
/// of [`Trace::COLUMNS`]; a non-finite value is written as `null` and read
/// back as NaN.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Time \[s\].
    pub t: Vec<f64>,
    /// Configuration columns `q1 q3 q5 q7`.
    pub q: [Vec<f64>; 4],
    /// Speed columns `u1 u3 u5 u7`.
    pub u: [Vec<f64>; 4],
    /// Commanded lift `F3,OAE` \[N\].
    pub f3_cmd: Vec<f64>,
    /// Commanded pitch torque `T2,OAE` \[N m\].
    pub t2_cmd: Vec<f64>,
    /// Arm torque \[N m\].
    pub t7: Vec<f64>,
    /// Lift the plant received \[N\].
    pub f3: Vec<f64>,
    /// Pitch torque the plant received \[N m\].
    pub t2: Vec<f64>,
    /// τ at the left rotor.
    pub tau_left: Vec<f64>,
    /// τ at the right rotor.
    pub tau_right: Vec<f64>,
    /// Exact clearance from the footprint to the scene \[m\].
    pub clearance: Vec<f64>,
    /// Pitch reference the controller computed \[rad\].
    pub pitch_ref: Vec<f64>,
}

impl Trace {
    /// An empty trace with room for `rows` rows.
    pub fn with_capacity(rows: usize) -> Self {
        let col = || Vec::with_capacity(rows);
        Trace {
            t: col(),
            q: [col(), col(), col(), col()],
            u: [col(), col(), col(), col()],
            f3_cmd: col(),
            t2_cmd: col(),
            t7: col(),
            f3: col(),
            t2: col(),
            tau_left: col(),
            tau_right: col(),
            clearance: col(),
            pitch_ref: col(),
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Column names in CSV order.
    pub const COLUMNS: [&'static str; 18] = [
        "t",
        "q1",
        "q3",
        "q5",
        "q7",
        "u1",
        "u3",
        "u5",
        "u7",
        "f3_cmd",
        "t2_cmd",
        "t7",
        "f3",
        "t2",
        "tau_left",
        "tau_right",
        "clearance",
        "pitch_ref",
    ];

    /// Column by name, mutable.
    fn column_mut(&mut self, name: &str) -> Option<&mut Vec<f64>> {
        Some(match name {
            "t" => &mut self.t,
            "q1" => &mut self.q[0],
            "q3" => &mut self.q[1],
            "q5" => &mut self.q[2],
            "q7" => &mut self.q[3],
            "u1" => &mut self.u[0],
            "u3" => &mut self.u[1],
            "u5" => &mut self.u[2],
            "u7" => &mut self.u[3],
            "f3_cmd" => &mut self.f3_cmd,
            "t2_cmd" => &mut self.t2_cmd,
            "t7" => &mut self.t7,
            "f3" => &mut self.f3,
            "t2" => &mut self.t2,
            "tau_left" => &mut self.tau_left,
            "tau_right" => &mut self.tau_right,
            "clearance" => &mut self.clearance,
            "pitch_ref" => &mut self.pitch_ref,
            _ => return None,
        })
    }

    /// Column by name (one of [`Trace::COLUMNS`]).
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        Some(match name {
            "t" => &self.t,
            "q1" => &self.q[0],
            "q3" => &self.q[1],
            "q5" => &self.q[2],
            "q7" => &self.q[3],
            "u1" => &self.u[0],
            "u3" => &self.u[1],
            "u5" => &self.u[2],
            "u7" => &self.u[3],
            "f3_cmd" => &self.f3_cmd,
            "t2_cmd" => &self.t2_cmd,
            "t7" => &self.t7,
            "f3" => &self.f3,
            "t2" => &self.t2,
            "tau_left" => &self.tau_left,
            "tau_right" => &self.tau_right,
            "clearance" => &self.clearance,
            "pitch_ref" => &self.pitch_ref,
            _ => return None,
        })
    }

    /// Every column in [`Trace::COLUMNS`] order.
    pub fn columns(&self) -> impl Iterator<Item = (&'static str, &[f64])> {
        Trace::COLUMNS
            .iter()
            .map(move |c| (*c, self.column(c).unwrap_or(&[])))
    }

    /// The trace as CSV text with a header row.
    pub fn to_csv(&self) -> String {
        use std::fmt::Write;
        let mut s = Trace::COLUMNS.join(",");
        s.push('\n');
        let cols: Vec<&[f64]> = self.columns().map(|(_, c)| c).collect();
        for i in 0..self.len() {
            for (j, c) in cols.iter().enumerate() {
                if j > 0 {
                    s.push(',');
                }
                let _ = write!(s, "{}", c[i]);
            }
            s.push('\n');
        }
        s
    }

    pub(crate) fn push(
        &mut self,
        t: f64,
        x: &State,
        cmd: &Command,
        inp: &Inputs,
        tau: (f64, f64),
        c: f64,
    ) {
        self.t.push(t);
        for i in 0..4 {
            self.q[i].push(x.q[i]);
            self.u[i].push(x.u[i]);
        }
        self.f3_cmd.push(cmd.f3);
        self.t2_cmd.push(cmd.t2);
        self.t7.push(cmd.t7);
        self.f3.push(inp.f3);
        self.t2.push(inp.t2);
        self.tau_left.push(tau.0);
        self.tau_right.push(tau.1);
        self.clearance.push(c);
        self.pitch_ref.push(cmd.pitch_ref);
    }
}

impl serde::Serialize for Trace {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(Trace::COLUMNS.len()))?;
        for (name, col) in self.columns() {
            m.serialize_entry(name, col)?;
        }
        m.end()
    }
}

impl<'de> serde::Deserialize<'de> for Trace {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let map: std::collections::BTreeMap<String, Vec<Option<f64>>> =
            serde::Deserialize::deserialize(d)?;
        let mut tr = Trace::default();
        let mut rows = None;
        for name in Trace::COLUMNS {
            let col = map
                .get(name)
                .ok_or_else(|| D::Error::custom(format!("missing column `{name}`")))?;
            if *rows.get_or_insert(col.len()) != col.len() {
                return Err(D::Error::custom(format!(
                    "column `{name}` has {} rows, `t` has {}",
                    col.len(),
                    rows.unwrap_or(0)
                )));
            }
            if let Some(dst) = tr.column_mut(name) {
                *dst = col.iter().map(|v| v.unwrap_or(f64::NAN)).collect();
            }
        }
        if let Some(k) = map.keys().find(|k| tr.column(k).is_none()) {
            return Err(D::Error::custom(format!("unknown column `{k}`")));
        }
        Ok(tr)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_round_trip_and_csv_header() {
        let mut tr = Trace::default();
        for name in Trace::COLUMNS {
            tr.column_mut(name).unwrap().extend([1.0, 2.5]);
        }
        let text = serde_json::to_string(&tr).unwrap();
        let back: Trace = serde_json::from_str(&text).unwrap();
        assert_eq!(back, tr);
        let csv = tr.to_csv();
        assert_eq!(csv.lines().next().unwrap(), Trace::COLUMNS.join(","));
        assert_eq!(csv.lines().count(), 3);
        let short = text.replacen("[1.0,2.5]", "[1.0]", 1);
        assert!(serde_json::from_str::<Trace>(&short).is_err());
    }
}
