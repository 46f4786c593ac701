//! End-to-end: the `arslrm` binary on good and bad inputs.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_arslrm"))
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data")
        .join(name)
}

/// A scratch directory for one test, removed when the test ends (passed or failed).
struct TmpDir(PathBuf);

impl Drop for TmpDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

impl std::ops::Deref for TmpDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for TmpDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for TmpDir {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

fn tmp(name: &str) -> TmpDir {
    let d = std::env::temp_dir().join(format!("arslrm-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    TmpDir(d)
}

/// Starts `arslrm ARGS --out OUT` with stdout and stderr piped.
fn spawn_piped(args: &[&str], out: &Path) -> std::process::Child {
    use std::process::Stdio;
    bin()
        .args(args)
        .arg("--out")
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Runs `cmd` and asserts it succeeded; returns its output.
fn succeed(cmd: &mut Command) -> std::process::Output {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn check_accepts_the_shipped_scenarios() {
    for s in ["bridge.toml", "corridor.toml", "pipe_rack.toml"] {
        let out = bin().args(["check", s]).output().unwrap();
        assert!(
            out.status.success(),
            "{s}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(String::from_utf8_lossy(&out.stdout).contains("ok"));
    }
}

#[test]
fn bad_files_fail_cleanly_with_field_and_line() {
    let cases = [
        ("bad_syntax.toml", "bad_syntax.toml:14:"),
        ("bad_unknown_field.toml", "safety_marign"),
        ("bad_nan_vehicle.toml", "vehicle.m_a"),
        ("bad_polygon_self_intersecting.toml", "obstacles[1].polygon"),
        ("bad_start_collision.toml", "start"),
        ("bad_goal_far.toml", "goal.point"),
        ("bad_dt_rate.toml", "controller.rate_hz"),
        ("bad_huge_map.toml", "aero.map_resolution"),
    ];
    for (file, needle) in cases {
        for cmd in ["check", "plan"] {
            let out_dir = tmp(file);
            let out = bin()
                .args(
                    [cmd, data(file).to_str().unwrap(), "--quiet"]
                        .iter()
                        .take(if cmd == "plan" { 3 } else { 2 }),
                )
                .args(if cmd == "plan" {
                    vec!["--out", out_dir.to_str().unwrap()]
                } else {
                    vec![]
                })
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "{cmd} {file}: {err}");
            assert!(
                err.contains(needle),
                "{cmd} {file}: message `{err}` lacks `{needle}`"
            );
            assert!(!err.contains("panicked"), "{cmd} {file} panicked: {err}");
            assert!(
                !out_dir.exists(),
                "{cmd} {file}: output written for a bad file"
            );
        }
    }
}

#[test]
fn missing_file_and_bad_flags() {
    let out = bin().args(["check", "no_such_file.toml"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no_such_file.toml"));
    let out = bin()
        .args(["plan", "bridge.toml", "--time-limit", "nan", "--quiet"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let out = bin()
        .args(["plan", "bridge.toml", "--iterations", "0", "--quiet"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn plan_writes_the_outputs_and_simulate_replays_them() {
    let dir = tmp("plan");
    let out = bin()
        .args([
            "plan",
            data("planner_small.toml").to_str().unwrap(),
            "--planner",
            "da",
            "--quiet",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("planning: solved"));
    assert!(stdout.contains("executed with aerodynamics"));
    for f in ["plan.json", "plan.svg"] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    // The executed flight's columns are in plan.json alone.
    assert!(!dir.join("flight.csv").exists());
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("plan.json")).unwrap()).unwrap();
    assert_eq!(doc["planner"], "mp-arm-da");
    let ex = &doc["execution"];
    let n = ex["t"].as_array().unwrap().len();
    for c in [
        "q1",
        "q3",
        "q5",
        "q7",
        "u1",
        "f3_cmd",
        "t2",
        "tau_left",
        "tau_right",
        "clearance",
    ] {
        assert_eq!(ex[c].as_array().unwrap().len(), n, "column {c}");
    }
    assert!(ex["collided"].is_boolean());
    let r = bin()
        .arg("simulate")
        .arg(dir.join("plan.json"))
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    // The replay is the same flight: every CSV cell is plan.json's
    // execution column, bit for bit.
    let a = std::fs::read_to_string(dir.join("flight-replay.csv")).unwrap();
    let mut lines = a.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), n);
    for (j, name) in header.iter().enumerate() {
        let col = ex[*name]
            .as_array()
            .unwrap_or_else(|| panic!("column {name}"));
        for (i, row) in rows.iter().enumerate() {
            let want = col[i].as_f64().unwrap_or(f64::NAN);
            assert!(
                row[j].to_bits() == want.to_bits() || (row[j].is_nan() && want.is_nan()),
                "{name}[{i}]: replay {} vs plan.json {want}",
                row[j]
            );
        }
    }
    // At a finer step: its own file, ten times the rows (and the header).
    let r = bin()
        .arg("simulate")
        .arg(dir.join("plan.json"))
        .args(["--dt", "0.0005"])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let fine = std::fs::read_to_string(dir.join("flight-replay-dt-0.0005.csv")).unwrap();
    assert_eq!(fine.lines().count() - 1, 10 * (a.lines().count() - 2) + 1);
    let r = bin()
        .arg("simulate")
        .arg(dir.join("plan.json"))
        .args(["--dt", "0.0003"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(
        err.contains("dt: must be the plan's step 0.005 s divided by a whole number"),
        "{err}"
    );
    // By another scheme: its own file, the same rows, other values.
    let r = bin()
        .arg("simulate")
        .arg(dir.join("plan.json"))
        .args(["--dt", "0.0005", "--scheme", "rk4"])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let fine4 = std::fs::read_to_string(dir.join("flight-replay-dt-0.0005-rk4.csv")).unwrap();
    assert_eq!(fine4.lines().count(), fine.lines().count());
    assert_ne!(fine4, fine);
    let r = bin()
        .arg("simulate")
        .arg(dir.join("plan.json"))
        .args(["--scheme", "rk5"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(64), "a usage error: {err}");
    assert!(err.contains("expected rk3 or rk4"), "{err}");
}

#[test]
fn simulate_rejects_a_bad_plan_file() {
    let dir = tmp("badplan");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("plan.json");
    std::fs::write(&p, "{\"planner\": \"mp-arm\"}").unwrap();
    let r = bin().arg("simulate").arg(&p).output().unwrap();
    assert_eq!(r.status.code(), Some(1));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("plan.json") && err.contains("missing field"),
        "{err}"
    );
}

#[test]
fn usage_errors_have_their_own_exit_code_and_options_are_checked_before_work() {
    let small = data("planner_small.toml");
    let small = small.to_str().unwrap();
    for args in [
        vec![],
        vec!["plan", small, "--planner", "foo"],
        vec!["plan", small, "--seed", "-1"],
    ] {
        let r = bin().args(&args).output().unwrap();
        assert_eq!(r.status.code(), Some(64), "{args:?}");
    }
    let r = bin().args(["--help"]).output().unwrap();
    assert_eq!(r.status.code(), Some(0));
    let tmp_dir = std::env::temp_dir();
    let cases: [(&[&str], &str); 5] = [
        (
            &["campaign", small, "--planners", "mp-arm,mp-arm", "--quiet"],
            "listed twice",
        ),
        (
            &[
                "campaign",
                small,
                "--ompl-log",
                tmp_dir.to_str().unwrap(),
                "--quiet",
            ],
            "is a directory",
        ),
        (&["plan", small, "--threads", "10000", "--quiet"], "threads"),
        (
            &["plan", small, "--time-limit", "-1", "--quiet"],
            "planner.time_limit_s",
        ),
        (
            &["plan", small, "--iterations", "0", "--quiet"],
            "planner.iterations",
        ),
    ];
    for (args, needle) in cases {
        let dir = tmp("opts");
        let r = bin().args(args).arg("--out").arg(&dir).output().unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!dir.exists(), "{args:?} wrote output");
    }
}

#[test]
fn an_output_path_that_is_a_file_fails_before_planning() {
    let dir = tmp("outfile");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("taken");
    std::fs::write(&file, "x").unwrap();
    let r = bin()
        .args([
            "plan",
            data("planner_small.toml").to_str().unwrap(),
            "--quiet",
            "--out",
        ])
        .arg(&file)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(err.contains("not a directory"), "{err}");
    assert!(
        String::from_utf8_lossy(&r.stdout).is_empty(),
        "no planning happened"
    );
}

#[test]
fn a_bare_name_without_extension_is_looked_up() {
    let r = bin().args(["check", "corridor"]).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn campaign_runs_every_planner_and_writes_a_summary() {
    let dir = tmp("campaign");
    let out = bin()
        .args([
            "campaign",
            data("planner_small.toml").to_str().unwrap(),
            "--runs",
            "2",
            "--quiet",
            "--ompl-log",
        ])
        .arg(dir.join("logs").join("bench.log"))
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    for p in ["mp-arm ", "mp-arm-da", "mp-arm-ada"] {
        assert!(stdout.contains(p), "{p} missing from {stdout}");
    }
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("campaign.json")).unwrap()).unwrap();
    // Every plan flown along its rest-to-rest edges and its smooth trajectory.
    for p in ["mp-arm +smooth", "mp-arm-da +smooth", "mp-arm-ada +smooth"] {
        assert!(stdout.contains(p), "{p} missing from {stdout}");
    }
    assert_eq!(doc["runs"].as_array().unwrap().len(), 12);
    let csv = std::fs::read_to_string(dir.join("campaign.csv")).unwrap();
    assert_eq!(csv.lines().count(), 13);
    // The OMPL log: six planner entries of two runs (tests/ompl_log.rs reads it whole).
    let log = std::fs::read_to_string(dir.join("logs").join("bench.log")).unwrap();
    assert!(log.starts_with("arslrm version "), "{log}");
    assert!(log.contains("\n6 planners\nMP-ARM\n"), "{log}");
    assert!(log.contains("\nMP-ARM-ADA-SMOOTH\n"), "{log}");
    assert_eq!(log.matches("\n2 runs\n").count(), 6, "{log}");
    assert!(stdout.contains("bench.log"), "{stdout}");
}

#[test]
fn a_closed_stdout_loses_no_result_and_a_full_one_is_an_error() {
    // The reader goes away before anything is printed (`| head -0`).
    let dir = tmp("closed-pipe");
    let small = data("planner_small.toml");
    let mut child = spawn_piped(
        &[
            "plan",
            small.to_str().unwrap(),
            "--planner",
            "mp-arm",
            "--quiet",
        ],
        &dir,
    );
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for f in ["plan.json", "plan.svg"] {
        assert!(dir.join(f).is_file(), "{f} written before printing");
    }
    // A full device (Linux's /dev/full): a clean error, exit 1.
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full");
    let out = bin()
        .args(["check", "bridge.toml"])
        .stdout(full)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("cannot write to standard output"), "{err}");
}

#[test]
fn risk_reports_a_saved_plan_and_writes_its_files() {
    let dir = tmp("risk");
    succeed(
        bin()
            .args(["plan", data("planner_small.toml").to_str().unwrap()])
            .args(["--quiet", "--out"])
            .arg(&dir),
    );
    let plan = dir.join("plan.json");
    let out = bin()
        .args(["risk", plan.to_str().unwrap(), "--runs", "10", "--quiet"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("collision probability"), "{stdout}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("risk.json")).unwrap()).unwrap();
    assert_eq!(doc["risk"]["runs"], 10);
    assert_eq!(doc["risk"]["flights"].as_array().unwrap().len(), 10);
    let csv = std::fs::read_to_string(dir.join("risk.csv")).unwrap();
    assert_eq!(csv.lines().count(), 11);
    // Bad options are refused before any flight.
    let out = bin()
        .args(["risk", plan.to_str().unwrap(), "--runs", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("runs"));
}

#[test]
fn every_bad_scenario_is_refused_by_check_and_plan_with_a_line_and_no_output() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let p = entry.unwrap().path();
        if !p.file_name().unwrap().to_string_lossy().starts_with("bad_") {
            continue;
        }
        n += 1;
        let out_dir = tmp(&format!("corpus-{n}"));
        for cmd in ["check", "plan"] {
            let mut c = bin();
            c.arg(cmd).arg(&p);
            if cmd == "plan" {
                c.args(["--quiet", "--out"]).arg(&out_dir);
            }
            let out = c.output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            let name = p.display();
            assert_eq!(out.status.code(), Some(1), "{cmd} {name}: {err}");
            assert!(
                out.stdout.is_empty(),
                "{cmd} {name}: printed {:?}",
                out.stdout
            );
            assert!(!err.contains("panicked"), "{cmd} {name}: {err}");
            // "file:line:" or "file:line:column:" — except an unreadable file.
            let after = err.split(".toml:").nth(1).unwrap_or("");
            assert!(
                after.starts_with(|c: char| c.is_ascii_digit()),
                "{cmd} {name}: no line in {err}"
            );
            assert!(
                !out_dir.exists(),
                "{cmd} {name}: wrote {}",
                out_dir.display()
            );
        }
    }
    assert!(n >= 40, "{n} bad files");
}

/// Files of `dir` whose name marks them temporary (what a failed write could leave).
fn leftovers(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect()
}

#[test]
fn a_disk_that_fills_during_the_write_leaves_the_old_set_whole() {
    // The file-size limit (RLIMIT_FSIZE, SIGXFSZ ignored so writes fail with
    // EFBIG instead of killing the process) stands for a disk that fills up
    // while the set is written (the limit is per file, so the first large
    // file fails; a failure after some files are written is covered by the
    // output set's unit tests).
    let dir = tmp("disk-full");
    let scn = data("planner_small.toml");
    let run = |limit_blocks: Option<u32>, seed: &str| {
        let mut cmd = Command::new("bash");
        let ulimit = limit_blocks.map_or(String::new(), |b| format!("ulimit -f {b}; "));
        cmd.arg("-c")
            .arg(format!("{ulimit}trap '' XFSZ; exec \"$0\" \"$@\""))
            .arg(env!("CARGO_BIN_EXE_arslrm"))
            .args([
                "plan",
                scn.to_str().unwrap(),
                "--planner",
                "mp-arm",
                "--quiet",
            ])
            .args(["--seed", seed, "--out"])
            .arg(&dir);
        cmd.output().unwrap()
    };
    let first = run(None, "1");
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let read_set = || ["plan.json", "plan.svg"].map(|f| std::fs::read(dir.join(f)).unwrap());
    let old = read_set();
    assert!(
        old[0].len() > 128 * 512,
        "plan.json exceeds the limit below"
    );
    let failed = run(Some(128), "2");
    let err = String::from_utf8_lossy(&failed.stderr);
    assert_eq!(failed.status.code(), Some(1), "{err}");
    assert!(err.contains("plan.json: cannot write"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(read_set(), old, "the old set is untouched");
    assert_eq!(leftovers(&dir), Vec::<String>::new());
}

/// Every key path of a JSON value: `a.b`, `a.list[].c` for lists of objects
/// or lists (a list of scalars is a leaf); a non-null object is not a leaf,
/// a null is.
fn key_paths(v: &serde_json::Value, at: &str, out: &mut std::collections::BTreeSet<String>) {
    use serde_json::Value;
    let join = |k: &str| {
        if at.is_empty() {
            k.to_owned()
        } else {
            format!("{at}.{k}")
        }
    };
    match v {
        Value::Object(m) => m.iter().for_each(|(k, x)| key_paths(x, &join(k), out)),
        Value::Array(a) => match a.first() {
            Some(Value::Object(_)) => a.iter().for_each(|x| key_paths(x, &format!("{at}[]"), out)),
            Some(Value::Array(_)) => {
                out.insert(format!("{at}[]"));
            }
            _ => {
                out.insert(at.to_owned());
            }
        },
        _ => {
            out.insert(at.to_owned());
        }
    }
}

/// The field column of each table row under `## <heading>` of docs/output-files.md.
fn documented_fields(doc: &str, heading: &str) -> std::collections::BTreeSet<String> {
    let section = doc
        .split("\n## ")
        .find(|s| s.starts_with(heading))
        .unwrap_or_else(|| panic!("no section {heading}"));
    section
        .lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .map(|l| l.split('`').next().unwrap().to_owned())
        .collect()
}

#[test]
fn the_output_files_are_documented_field_by_field() {
    let dir = tmp("documented");
    // MP-ARM on the bridge crashes, so the crash and violation fields are present.
    succeed(
        bin()
            .args([
                "plan",
                "bridge.toml",
                "--planner",
                "mp-arm",
                "--quiet",
                "--out",
            ])
            .arg(&dir),
    );
    succeed(
        bin()
            .arg("risk")
            .arg(dir.join("plan.json"))
            .args(["--runs", "4", "--quiet", "--out"])
            .arg(&dir),
    );
    // A campaign with a crash (MP-ARM on the bridge, seed 3) and perturbed flights.
    succeed(
        bin()
            .args([
                "campaign",
                "bridge.toml",
                "--planners",
                "mp-arm",
                "--first-seed",
                "3",
                "--runs",
                "1",
                "--perturb",
                "2",
                "--quiet",
                "--out",
            ])
            .arg(&dir),
    );
    let doc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/output-files.md"),
    )
    .unwrap();
    for (file, heading) in [
        ("plan.json", "plan.json"),
        ("risk.json", "risk.json"),
        ("campaign.json", "campaign.json"),
    ] {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(file)).unwrap()).unwrap();
        if file == "plan.json" {
            assert!(!v["execution"]["crash"].is_null(), "the plan must crash");
        }
        if file == "campaign.json" {
            assert!(!v["runs"][0]["crash"].is_null(), "the run must crash");
            assert!(!v["aggregates"][0]["mean_risk"].is_null(), "with risk");
        }
        let mut emitted = std::collections::BTreeSet::new();
        key_paths(&v, "", &mut emitted);
        let documented = documented_fields(&doc, heading);
        let undocumented: Vec<_> = emitted.difference(&documented).collect();
        assert!(
            undocumented.is_empty(),
            "{file}: not in the docs: {undocumented:?}"
        );
        // A documented field the file lacks is a container of emitted fields
        // or lies under a container that is null here.
        let stale: Vec<_> = documented
            .difference(&emitted)
            .filter(|d| {
                let container = emitted.iter().any(|e| e.starts_with(&format!("{d}.")));
                let under_null = emitted.iter().any(|e| d.starts_with(&format!("{e}.")));
                !container && !under_null
            })
            .collect();
        assert!(
            stale.is_empty(),
            "{file}: documented but never written: {stale:?}"
        );
    }
}

#[cfg(unix)]
#[test]
fn sigterm_stops_a_job_like_ctrl_c_and_leaves_nothing_behind() {
    for signal in ["-TERM", "-INT", "-HUP"] {
        let dir = tmp(&format!("sigterm{signal}"));
        std::fs::create_dir_all(&dir).unwrap();
        // A job of tens of seconds, stopped half a second in.
        let child = spawn_piped(
            &[
                "campaign",
                "bridge.toml",
                "--runs",
                "20",
                "--planners",
                "rada",
                "--quiet",
            ],
            &dir,
        );
        std::thread::sleep(std::time::Duration::from_millis(500));
        let killed = Command::new("kill")
            .arg(signal)
            .arg(child.id().to_string())
            .status()
            .unwrap();
        assert!(killed.success());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(130), "{signal}: {err}");
        assert!(err.contains("interrupted"), "{signal}: {err}");
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert!(left.is_empty(), "{signal}: {left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn messages_say_what_to_do_and_stay_short() {
    let time_limit = tmp("time-limit");
    // A time-limit stop suggests more time, not more iterations.
    let out = bin()
        .args(["plan", data("minimal.toml").to_str().unwrap()])
        .args(["--planner", "mp-arm", "--time-limit", "0.000001", "--quiet"])
        .arg("--out")
        .arg(&time_limit)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(text.contains("within the time limit"), "{text}");
    assert!(text.contains("try a longer --time-limit"), "{text}");
    assert!(!text.contains("--iterations"), "{text}");
    assert!(!time_limit.exists(), "nothing written");
    // Huge numbers in scientific notation, not hundreds of digits.
    let dir = tmp("huge");
    std::fs::create_dir_all(&dir).unwrap();
    let minimal = std::fs::read_to_string(data("minimal.toml")).unwrap();
    for (from, to, needle) in [
        ("q1 = -3.0", "q1 = 1e300", "1e300"),
        ("safety_margin = 0.2", "safety_margin = 1e300", "1e300"),
        ("point = [2.0, 4.5]", "point = [2.0, -1e300]", "-1e300"),
    ] {
        let f = dir.join("huge.toml");
        std::fs::write(&f, minimal.replace(from, to)).unwrap();
        let out = bin().arg("check").arg(&f).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{to}: {err}");
        assert!(err.contains(needle) && err.len() < 400, "{to}: {err}");
    }
    // A campaign takes every seed a plan takes: its last run at 2^63 - 1.
    let seeds = tmp("seeds");
    let last = i64::MAX.to_string();
    for (first, runs, ok) in [
        (i64::MAX, "1", true),
        (i64::MAX - 1, "2", true),
        (i64::MAX, "2", false),
    ] {
        let out = bin()
            .args(["campaign", data("minimal.toml").to_str().unwrap()])
            .args(["--planners", "mp-arm", "--runs", runs, "--quiet"])
            .args(["--first-seed", &first.to_string()])
            .arg("--out")
            .arg(&seeds)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.success(), ok, "{first} + {runs}: {err}");
        // The refusal names the option and the largest seed.
        assert_eq!(
            err.contains("first_seed") && err.contains(&last),
            !ok,
            "{err}"
        );
    }
    let seed_max = tmp("seed-max");
    let out = bin()
        .args(["plan", data("minimal.toml").to_str().unwrap()])
        .args(["--planner", "mp-arm", "--quiet", "--seed", &last])
        .arg("--out")
        .arg(&seed_max)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[cfg(unix)]
#[test]
fn endless_and_oversized_inputs_are_refused_without_reading_them_whole() {
    for args in [
        vec!["check", "/dev/zero"],
        vec!["plan", "/dev/zero"],
        vec!["simulate", "/dev/zero"],
    ] {
        let out = bin().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("larger than"), "{args:?}: {err}");
    }
}

#[test]
fn export_writes_each_format_the_same_bytes_twice_and_refuses_bad_options() {
    let dir = tmp("export");
    succeed(
        bin()
            .args([
                "plan",
                data("planner_small.toml").to_str().unwrap(),
                "--planner",
                "ada",
                "--quiet",
                "--out",
            ])
            .arg(&dir),
    );
    let plan = dir.join("plan.json");
    let files: [(&str, &str, &[u8]); 4] = [
        (
            "px4",
            "trajectory-px4.csv",
            b"timestamp,position[0],position[1]",
        ),
        ("csv", "trajectory.csv", b"t,x,z,q7,vx"),
        ("poly", "trajectory-poly.json", b"{"),
        ("ros2", "trajectory-ros2.mcap", b"\x89MCAP0\r\n"),
    ];
    for (format, file, head) in files {
        let args = ["export", plan.to_str().unwrap(), "--format", format];
        let out = succeed(bin().args(args));
        assert!(String::from_utf8_lossy(&out.stdout).contains(file));
        let first = std::fs::read(dir.join(file)).unwrap();
        assert!(first.starts_with(head), "{format}");
        let other = dir.join(format!("again-{file}"));
        succeed(bin().args(args).arg("--out").arg(&other));
        assert_eq!(
            std::fs::read(&other).unwrap(),
            first,
            "{format}: same bytes"
        );
    }
    for (args, says) in [
        (vec!["--format", "px4", "--rate", "0"], "rate"),
        (vec!["--format", "csv", "--rate", "1e9"], "rate"),
        (vec!["--format", "kml"], "unknown format"),
    ] {
        let r = bin().arg("export").arg(&plan).args(&args).output().unwrap();
        assert!(!r.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
    }
    // An output path under a file fails before any work, and writes nothing.
    let r = bin()
        .arg("export")
        .arg(&plan)
        .args(["--format", "csv", "--out"])
        .arg(plan.join("x.csv"))
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(1));
}

#[test]
fn fit_tau_prints_and_writes_a_snippet_that_the_bridge_scenario_takes() {
    let dir = tmp("fit-tau");
    std::fs::create_dir_all(&dir).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let csv = root.join("scenarios/measurements/ceiling-synthetic.csv");
    let fit = |extra: &[&str]| {
        let mut cmd = bin();
        cmd.arg("fit-tau").arg(&csv).args(["--effect", "ceiling"]);
        let out = succeed(cmd.args(["--bootstrap", "200", "--seed", "7"]).args(extra));
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let file = dir.join("ceiling.toml");
    let text = fit(&["--out", file.to_str().unwrap()]);
    for needle in [
        "k1 = ",
        "k2_unit = \"cm\"",
        "tau_rel = ",
        "200 resamples (seed 7",
    ] {
        assert!(text.contains(needle), "{needle}: {text}");
    }
    let snippet = std::fs::read_to_string(&file).unwrap();
    assert!(
        snippet.starts_with("# arslrm fit-tau") && text.contains(&snippet),
        "{snippet}"
    );
    assert!(leftovers(&dir).is_empty());
    // The same seed gives the same report.
    assert_eq!(fit(&[]), fit(&[]));
    // Added to the bridge, the snippet makes a scenario that checks.
    let merged = dir.join("bridge-fit.toml");
    let bridge = std::fs::read_to_string(root.join("scenarios/bridge.toml")).unwrap();
    std::fs::write(&merged, format!("{bridge}\n{snippet}")).unwrap();
    succeed(bin().arg("check").arg(&merged));
    // The ground effect: c is reported, and only tau_rel goes into the snippet.
    let ground = dir.join("ground.csv");
    let rows: String = (0..12)
        .map(|i| {
            let z = 0.19 * (0.4 + 0.07 * i as f64);
            let tau = 1.0 / (1.0 - (0.19 / (4.0 * z)).powi(2)) * (1.0 + 0.01 * (i as f64).sin());
            format!("{z},{},10\n", 10.0 * tau)
        })
        .collect();
    std::fs::write(&ground, format!("Distance,Thrust,Free_Thrust\n{rows}")).unwrap();
    let out = succeed(
        bin()
            .arg("fit-tau")
            .arg(&ground)
            .args(["--effect", "ground"]),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("c = ") && text.contains("no key for c"),
        "{text}"
    );
    assert!(
        text.contains("[uncertainty]") && !text.contains("[aero]"),
        "{text}"
    );
    // Bad input: the file, line and column named, nothing written.
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "distance,thrust,free_thrust\n0.1,14,10\n0.2,-1,10\n").unwrap();
    let not_written = dir.join("bad.toml");
    let out = bin()
        .arg("fit-tau")
        .arg(&bad)
        .args(["--effect", "ceiling", "--out"])
        .arg(&not_written)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("bad.csv: line 3: thrust: must be"), "{err}");
    assert!(!not_written.exists());
}
