//! `campaign --ompl-log`: the log is read back by a reader written from the
//! EBNF of OMPL's "benchmark logfile format" (doc/markdown/benchmark.md), not
//! from the writer, and every run's values are the campaign's own.

use arslrm::pipeline::Host;
use arslrm::trajectory::TrajectoryKind;
use arslrm::{CampaignHooks, CampaignRequest, PlannerKind, RunSummary, Scenario};

/// One planner's data in the log.
#[derive(Debug)]
struct PlannerData {
    name: String,
    common: Vec<(String, String)>,
    properties: Vec<(String, String)>,
    runs: Vec<Vec<Option<f64>>>,
}

/// The experiment preamble and the planners' data.
#[derive(Debug)]
struct Log {
    library: String,
    version: String,
    experiment: String,
    exp_properties: Vec<(String, String, String)>,
    host: String,
    date: String,
    setup: String,
    cpuinfo: Option<String>,
    seed: u64,
    time_limit: f64,
    memory_limit: f64,
    runs_per_planner: Option<u64>,
    total_time: f64,
    enums: Vec<Vec<String>>,
    planners: Vec<PlannerData>,
}

/// A line cursor with the grammar's terminals.
struct Lines<'a> {
    lines: Vec<&'a str>,
    at: usize,
}

impl<'a> Lines<'a> {
    fn next(&mut self) -> &'a str {
        let l = self
            .lines
            .get(self.at)
            .unwrap_or_else(|| panic!("log ends early at line {}", self.at + 1));
        self.at += 1;
        l
    }
    fn peek(&self) -> Option<&'a str> {
        self.lines.get(self.at).copied()
    }
    /// `num " " suffix EOL` (an `int` or a `float`).
    fn number<T: std::str::FromStr>(&mut self, suffix: &str) -> T {
        let l = self.next();
        let n = l
            .strip_suffix(suffix)
            .unwrap_or_else(|| panic!("line {}: {l:?} should end with {suffix:?}", self.at));
        n.trim()
            .parse()
            .unwrap_or_else(|_| panic!("line {}: {l:?}", self.at))
    }
    /// `"<<<|" EOL strings "|>>>" EOL`.
    fn multi_line(&mut self) -> String {
        assert_eq!(self.next(), "<<<|");
        let mut s = String::new();
        loop {
            let l = self.next();
            if l.starts_with("|>>>") {
                return s;
            }
            s.push_str(l);
            s.push('\n');
        }
    }
}

/// `data ::= num | "inf" | "nan" | ""`.
fn data(field: &str) -> Option<f64> {
    match field {
        "" => None,
        "inf" => Some(f64::INFINITY),
        "nan" => Some(f64::NAN),
        x => Some(
            x.parse()
                .unwrap_or_else(|_| panic!("{x:?} is not a number")),
        ),
    }
}

fn parse(text: &str) -> Log {
    assert!(text.ends_with('\n'), "every line ends with EOL");
    let mut l = Lines {
        lines: text.lines().collect(),
        at: 0,
    };
    // version ::= library_name " version " version_number EOL
    let (library, version) = l.next().split_once(" version ").expect("a version line");
    let experiment = l
        .next()
        .strip_prefix("Experiment ")
        .expect("Experiment")
        .to_string();
    let mut exp_properties = Vec::new();
    if l.peek()
        .is_some_and(|s| s.ends_with(" experiment properties"))
    {
        for _ in 0..l.number::<u64>(" experiment properties") {
            // exp_property ::= name property_type "=" num EOL
            let line = l.next();
            let (lhs, value) = line.split_once('=').expect("name type = value");
            let mut words = lhs.split_whitespace();
            let name = words.next().expect("a name").to_string();
            let kind = words.next().expect("a type").to_string();
            assert_eq!(words.next(), None, "{line:?}: the name has no spaces");
            exp_properties.push((name, kind, value.trim().to_string()));
        }
    }
    let host = l
        .next()
        .strip_prefix("Running on ")
        .expect("Running on")
        .to_string();
    let date = l
        .next()
        .strip_prefix("Starting at ")
        .expect("Starting at")
        .to_string();
    let setup = l.multi_line();
    let cpuinfo = (l.peek() == Some("<<<|")).then(|| l.multi_line());
    let seed = l.number::<u64>(" is the random seed");
    let time_limit = l.number::<f64>(" seconds per run");
    let memory_limit = l.number::<f64>(" MB per run");
    let runs_per_planner = l
        .peek()
        .is_some_and(|s| s.ends_with(" runs per planner"))
        .then(|| l.number::<u64>(" runs per planner"));
    let total_time = l.number::<f64>(" seconds spent to collect the data");
    let mut enums = Vec::new();
    if l.peek().is_some_and(|s| s.contains(" enum type")) {
        let line = l.next();
        let n: usize = line.split_whitespace().next().unwrap().parse().unwrap();
        for _ in 0..n {
            enums.push(l.next().split('|').map(str::to_string).collect());
        }
    }
    let n_planners = l.number::<u64>(" planners");
    let mut planners = Vec::new();
    for _ in 0..n_planners {
        let name = l.next().to_string();
        let common = (0..l.number::<u64>(" common properties"))
            .map(|_| {
                let (k, v) = l.next().split_once(" = ").expect("property = value");
                (k.to_string(), v.to_string())
            })
            .collect();
        let properties: Vec<(String, String)> = (0..l.number::<u64>(" properties for each run"))
            .map(|_| {
                // property ::= property_name " " property_type EOL (the name may have spaces)
                let (n, t) = l.next().rsplit_once(' ').expect("name type");
                (n.to_string(), t.to_string())
            })
            .collect();
        let runs = (0..l.number::<u64>(" runs"))
            .map(|_| {
                // run_measurement ::= data "; " | data "; " run_measurement
                let line = l.next();
                let body = line.strip_suffix("; ").expect("a run ends with \"; \"");
                let fields: Vec<Option<f64>> = body.split("; ").map(data).collect();
                assert_eq!(fields.len(), properties.len(), "{line:?}");
                fields
            })
            .collect();
        assert_eq!(l.next(), ".", "a planner's data ends with a dot line");
        planners.push(PlannerData {
            name,
            common,
            properties,
            runs,
        });
    }
    assert_eq!(l.peek(), None, "nothing after the last planner");
    Log {
        library: library.to_string(),
        version: version.to_string(),
        experiment,
        exp_properties,
        host,
        date,
        setup,
        cpuinfo,
        seed,
        time_limit,
        memory_limit,
        runs_per_planner,
        total_time,
        enums,
        planners,
    }
}

fn column(p: &PlannerData, name: &str) -> Vec<Option<f64>> {
    let i = p
        .properties
        .iter()
        .position(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no property {name:?}"));
    p.runs.iter().map(|r| r[i]).collect()
}

fn small() -> Scenario {
    Scenario::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/planner_small.toml"
    ))
    .unwrap()
}

/// A budget too small for some seeds of the small scene.
const BUDGET: usize = 40;

#[test]
fn a_campaign_log_reads_back_by_the_format_s_grammar() {
    let mut scn = small();
    // A budget too small for some seeds, so the log has unsolved runs (empty fields).
    scn.planner.iterations = BUDGET;
    let req = CampaignRequest {
        scenario: scn,
        planners: vec![PlannerKind::MpArm, PlannerKind::Da],
        runs: 6,
        first_seed: 3,
        threads: Some(2),
        perturb: 4,
    };
    let campaign = req.run(&CampaignHooks::default()).unwrap();
    let host = Host {
        name: "test host".into(),
        cpuinfo: "CPU: a test\ncores: 2".into(),
    };
    let log = parse(&campaign.to_ompl_log(&host));
    assert_eq!(
        (log.library.as_str(), log.version.as_str()),
        ("arslrm", env!("CARGO_PKG_VERSION"))
    );
    assert_eq!(log.experiment, campaign.scenario.name);
    assert_eq!(log.host, "test_host");
    assert_eq!(log.cpuinfo.as_deref(), Some("CPU: a test\ncores: 2\n"));
    assert!(
        log.date.starts_with("20") && log.date.ends_with('Z'),
        "{}",
        log.date
    );
    // The setup is the resolved scenario: it loads back to the same problem.
    let back = Scenario::from_toml_str(&log.setup, "setup").unwrap();
    assert_eq!(back.to_toml_string(), campaign.scenario.to_toml_string());
    assert_eq!(back.planner.iterations, BUDGET);
    assert_eq!(log.seed, 3);
    assert!(log.time_limit.is_infinite() && log.memory_limit.is_infinite());
    assert_eq!(log.runs_per_planner, Some(6));
    assert_eq!(log.total_time, campaign.total_time_s);
    assert!(log.total_time > 0.0);
    let props: Vec<(&str, &str)> = log
        .exp_properties
        .iter()
        .map(|(n, t, _)| (n.as_str(), t.as_str()))
        .collect();
    assert!(props.contains(&("iterations", "INTEGER")), "{props:?}");
    let perturbed = log
        .exp_properties
        .iter()
        .find(|p| p.0 == "perturbed_flights")
        .unwrap();
    assert_eq!(perturbed.2, "4");
    // The status enum is OMPL's PlannerStatus, in its order.
    assert_eq!(log.enums.len(), 1);
    assert_eq!(log.enums[0][0], "status");
    assert_eq!(log.enums[0][5], "Timeout");
    assert_eq!(log.enums[0][7], "Exact solution");

    // One planner entry per planner and trajectory: the rest-to-rest edges
    // and the smooth trajectory of the same plans.
    assert_eq!(log.planners.len(), 4);
    assert_eq!(campaign.aggregates.len(), 4);
    let mut unsolved = 0;
    for (p, a) in log.planners.iter().zip(&campaign.aggregates) {
        let (kind, traj) = (a.planner, a.trajectory);
        let want = match traj {
            TrajectoryKind::RestToRest => kind.name().to_uppercase(),
            TrajectoryKind::Smooth => format!("{}-SMOOTH", kind.name().to_uppercase()),
        };
        assert_eq!(p.name, want);
        assert!(p
            .common
            .iter()
            .any(|(k, v)| k == "trajectory" && v == traj.name()));
        assert!(p
            .common
            .iter()
            .any(|(k, v)| k == "planner.iterations" && *v == BUDGET.to_string()));
        assert!(
            !p.common.iter().any(|(k, _)| k == "planner.seed"),
            "the seed is per run"
        );
        for (_, t) in &p.properties {
            assert!(
                ["BOOLEAN", "INTEGER", "REAL", "ENUM"].contains(&t.as_str()),
                "{t}"
            );
        }
        let mine: Vec<&RunSummary> = campaign
            .runs
            .iter()
            .filter(|r| r.planner == kind && r.trajectory == traj)
            .collect();
        assert_eq!(p.runs.len(), mine.len());
        let opt = |x: Option<f64>| x.filter(|v| v.is_finite());
        let b = |x: Option<bool>| x.map(|v| f64::from(u8::from(v)));
        for (i, r) in mine.iter().enumerate() {
            assert_eq!(column(p, "time")[i], Some(r.planning_time_s));
            assert_eq!(column(p, "solved")[i], b(Some(r.solved)));
            assert_eq!(
                column(p, "status")[i],
                Some(if r.solved { 6.0 } else { 4.0 })
            );
            assert_eq!(column(p, "cost")[i], opt(r.cost));
            assert_eq!(column(p, "iterations")[i], Some(r.iterations as f64));
            assert_eq!(column(p, "graph states")[i], Some(r.nodes as f64));
            assert_eq!(
                column(p, "collision free in flight")[i],
                b(r.collided.map(|c| !c))
            );
            assert_eq!(column(p, "flight min clearance")[i], opt(r.min_clearance));
            assert_eq!(column(p, "risk")[i], opt(r.risk));
            if r.solved {
                assert!(r.risk.is_some() && r.cost.is_some());
            } else {
                unsolved += 1;
                assert_eq!(column(p, "cost")[i], None);
                assert_eq!(column(p, "collision free in flight")[i], None);
            }
            assert!(
                r.iterations > 0 && r.iterations <= BUDGET + 32,
                "{}",
                r.iterations
            );
        }
    }
    assert!(
        unsolved > 0 && unsolved < 24 && unsolved % 2 == 0,
        "the budget solves some seeds, not all (each unsolved seed in both rows): {unsolved} unsolved"
    );
}
