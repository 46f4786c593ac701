//! A campaign as an OMPL benchmark log ("The benchmark logfile format" of
//! OMPL's `benchmark.md`): one experiment, one planner entry per strength,
//! one run per seed. `ompl_benchmark_statistics.py` turns it into the SQLite
//! database Planner Arena plots.

use super::{Campaign, RunSummary};
use crate::plan::CrashKind;
use std::fmt::Write;

/// The machine a campaign ran on, as the log's preamble names it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Host {
    /// Host name (one token: whitespace is replaced by `_`).
    pub name: String,
    /// CPU description (the log's optional `cpuinfo` block; empty: none).
    pub cpuinfo: String,
}

impl Host {
    /// This machine: the kernel's host name and the CPU model and count from
    /// `/proc` (`unknown` where they cannot be read).
    pub fn this_machine() -> Host {
        let name = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .ok()
            .or_else(|| std::env::var("HOSTNAME").ok())
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| "unknown".into());
        let model = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, m)| m.trim().to_string())
        });
        let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
        Host {
            name,
            cpuinfo: format!(
                "CPU: {}\nlogical cores: {cores}\nOS: {} {}",
                model.as_deref().unwrap_or("unknown"),
                std::env::consts::OS,
                std::env::consts::ARCH
            ),
        }
    }
}

/// OMPL's `PlannerStatus` values, in their numeric order (the log's `status` enum).
const STATUS: [&str; 10] = [
    "Unknown status",
    "Invalid start",
    "Invalid goal",
    "Unrecognized goal type",
    "Timeout",
    "Approximate solution",
    "Exact solution",
    "Crash",
    "Abort",
    "Infeasible",
];
const TIMEOUT: usize = 4;
const EXACT: usize = 6;

/// A run property: its name and type in the log, and its value for a run
/// (None: not measured, an empty field).
struct Property {
    name: &'static str,
    kind: &'static str,
    value: fn(&RunSummary) -> Option<String>,
}

fn real(x: Option<f64>) -> Option<String> {
    x.filter(|v| v.is_finite()).map(|v| v.to_string())
}

fn boolean(b: Option<bool>) -> Option<String> {
    b.map(|b| u8::from(b).to_string())
}

/// The run properties, in column order. `time`, `solved`, `status`,
/// `graph states` and `iterations` are OMPL's own names, so Planner Arena's
/// usual plots work; the rest are this project's measurements.
const PROPERTIES: [Property; 13] = [
    Property {
        name: "time",
        kind: "REAL",
        value: |r| real(Some(r.planning_time_s)),
    },
    Property {
        name: "solved",
        kind: "BOOLEAN",
        value: |r| boolean(Some(r.solved)),
    },
    Property {
        name: "status",
        kind: "ENUM",
        value: |r| Some(if r.solved { EXACT } else { TIMEOUT }.to_string()),
    },
    Property {
        name: "cost",
        kind: "REAL",
        value: |r| real(r.cost),
    },
    Property {
        name: "iterations",
        kind: "INTEGER",
        value: |r| Some(r.iterations.to_string()),
    },
    Property {
        name: "graph states",
        kind: "INTEGER",
        value: |r| Some(r.nodes.to_string()),
    },
    Property {
        name: "collision free in flight",
        kind: "BOOLEAN",
        value: |r| boolean(r.collided.map(|c| !c)),
    },
    Property {
        name: "aerodynamic crash",
        kind: "BOOLEAN",
        value: |r| boolean(r.collided.map(|_| r.crash == Some(CrashKind::Aerodynamic))),
    },
    Property {
        name: "flight min clearance",
        kind: "REAL",
        value: |r| real(r.min_clearance),
    },
    Property {
        name: "uav path length",
        kind: "REAL",
        value: |r| real(r.uav_path_length),
    },
    Property {
        name: "arm angular displacement",
        kind: "REAL",
        value: |r| real(r.arm_angular_displacement),
    },
    Property {
        name: "energy",
        kind: "REAL",
        value: |r| real(r.e_uav.zip(r.e_arm).map(|(u, a)| u + a)),
    },
    Property {
        name: "risk",
        kind: "REAL",
        value: |r| real(r.risk),
    },
];

/// `seconds` since 1970-01-01 UTC as `YYYY-MM-DDTHH:MM:SSZ` (the civil-from-days algorithm).
fn utc(seconds: f64) -> String {
    let s = seconds.max(0.0).floor() as i64;
    let (days, rem) = (s.div_euclid(86_400), s.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// A multi-line block: no line may close it early.
fn block(out: &mut String, text: &str) {
    out.push_str("<<<|\n");
    for line in text.lines() {
        if line.starts_with("|>>>") {
            out.push(' ');
        }
        out.push_str(line);
        out.push('\n');
    }
    out.push_str("|>>>\n");
}

impl Campaign {
    /// The campaign as an OMPL benchmark log: the experiment is the scenario,
    /// its setup the resolved scenario TOML, its random seed the first seed;
    /// one planner entry per strength (common properties: its `[planner]`
    /// table but the seed, which is the run's); one run per seed with its
    /// properties (`time`, `solved`, `status`, `cost`, `iterations`, `graph
    /// states`, the flight's and the risk's measures; empty where a run has
    /// no value, e.g. the cost of an unsolved run). The time limit is
    /// `planner.time_limit_s` (`inf` when none; the iteration budget is an
    /// experiment property); no memory limit (`inf`).
    pub fn to_ompl_log(&self, host: &Host) -> String {
        let mut s = String::new();
        let cfg = &self.scenario.planner;
        let _ = writeln!(s, "arslrm version {}", env!("CARGO_PKG_VERSION"));
        let _ = writeln!(
            s,
            "Experiment {}",
            self.scenario.name.replace(char::is_whitespace, "_")
        );
        let props: [(&str, &str, String); 4] = [
            ("iterations", "INTEGER", cfg.iterations.to_string()),
            (
                "safety_margin",
                "REAL",
                self.scenario.scene.safety_margin.to_string(),
            ),
            ("perturbed_flights", "INTEGER", self.perturb.to_string()),
            ("ensemble", "INTEGER", cfg.ensemble.members.to_string()),
        ];
        let _ = writeln!(s, "{} experiment properties", props.len());
        for (name, kind, value) in &props {
            let _ = writeln!(s, "{name} {kind} = {value}");
        }
        let _ = writeln!(
            s,
            "Running on {}",
            host.name.replace(char::is_whitespace, "_")
        );
        let _ = writeln!(s, "Starting at {}", utc(self.started_unix_s));
        block(&mut s, &self.scenario.to_toml_string());
        if !host.cpuinfo.is_empty() {
            block(&mut s, &host.cpuinfo);
        }
        let _ = writeln!(s, "{} is the random seed", self.first_seed);
        let limit = if cfg.time_limit_s > 0.0 {
            cfg.time_limit_s.to_string()
        } else {
            "inf".into()
        };
        let _ = writeln!(s, "{limit} seconds per run");
        let _ = writeln!(s, "inf MB per run");
        let _ = writeln!(s, "{} runs per planner", self.runs_per_planner);
        let _ = writeln!(s, "{} seconds spent to collect the data", self.total_time_s);
        let _ = writeln!(s, "1 enum types");
        let _ = writeln!(s, "status|{}", STATUS.join("|"));
        let _ = writeln!(s, "{} planners", self.aggregates.len());
        let settings = serde_json::to_value(cfg).unwrap_or_default();
        for a in &self.aggregates {
            let _ = writeln!(s, "{}", a.label().replace(" +", "-").to_uppercase());
            let common: Vec<String> = settings
                .as_object()
                .into_iter()
                .flatten()
                .filter(|(k, _)| k.as_str() != "seed")
                .map(|(k, v)| format!("planner.{k} = {v}"))
                .chain(std::iter::once(format!(
                    "edges = {}",
                    a.planner.description()
                )))
                .chain(std::iter::once(format!(
                    "trajectory = {}",
                    a.trajectory.name()
                )))
                .collect();
            let _ = writeln!(s, "{} common properties", common.len());
            for c in &common {
                let _ = writeln!(s, "{c}");
            }
            let _ = writeln!(s, "{} properties for each run", PROPERTIES.len());
            for p in &PROPERTIES {
                let _ = writeln!(s, "{} {}", p.name, p.kind);
            }
            let mine: Vec<&RunSummary> = self
                .runs
                .iter()
                .filter(|r| r.planner == a.planner && r.trajectory == a.trajectory)
                .collect();
            let _ = writeln!(s, "{} runs", mine.len());
            for r in mine {
                for p in &PROPERTIES {
                    s.push_str(&(p.value)(r).unwrap_or_default());
                    s.push_str("; ");
                }
                s.push('\n');
            }
            s.push_str(".\n");
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::utc;

    #[test]
    fn utc_dates_are_the_civil_calendar() {
        assert_eq!(utc(0.0), "1970-01-01T00:00:00Z");
        // 2000-02-29 12:34:56 UTC (a leap day of a century leap year).
        assert_eq!(utc(951_827_696.0), "2000-02-29T12:34:56Z");
        // 2026-12-14 00:00:00 UTC.
        assert_eq!(utc(1_797_206_400.0), "2026-12-14T00:00:00Z");
    }
}
