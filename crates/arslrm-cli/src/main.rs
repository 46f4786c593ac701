//! `arslrm`: check scenarios, plan with MP-ARM / MP-ARM-DA / MP-ARM-ADA,
//! execute the plan in the world with aerodynamics, fly saved plans again,
//! run campaigns, and fit the τ models to bench measurements. Every job is
//! the core's ([`arslrm::pipeline`], [`arslrm::aero::fit`]); this file
//! parses arguments, shows progress and prints.

use anyhow::{Context, Result};
use arslrm::aero::fit::{Effect, FitError, Measurements};
use arslrm::params::{LengthUnit, VehicleParams};
use arslrm::pipeline::{execution_summary, Host, OutputSet};
use arslrm::plan::StopReason;
use arslrm::{
    CampaignHooks, CampaignRequest, Hooks, PlanRequest, PlannerKind, Progress, ReplayRequest,
    RiskRequest, RunSummary, Scenario,
};
use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Exit code of a run that found no path (README: exit codes).
const EXIT_NO_SOLUTION: u8 = 2;
/// Exit code of a command line that does not parse.
const EXIT_USAGE: u8 = 64;
/// Exit code of a run stopped by Ctrl-C.
const EXIT_INTERRUPTED: u8 = 130;

#[derive(Parser)]
#[command(
    name = "arslrm",
    version,
    about = "Motion planning with (aero)dynamics awareness for aerial long-reach manipulators"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Options shared by the jobs that plan or fly.
#[derive(Args)]
struct RunOpts {
    /// Worker threads (0: all cores, the default).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    threads: usize,
    /// Output directory (default: out/<scenario>-<planner or campaign>/;
    /// for risk, the plan file's).
    #[arg(long)]
    out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

fn format_arg(s: &str) -> Result<arslrm::export::Format, String> {
    s.parse()
}

fn scheme_arg(s: &str) -> Result<arslrm::params::Scheme, String> {
    s.parse()
}

fn planner_arg(s: &str) -> Result<PlannerKind, String> {
    s.parse().map_err(|e: arslrm::UnknownPlanner| e.to_string())
}

fn effect_arg(s: &str) -> Result<Effect, String> {
    match s {
        "ceiling" => Ok(Effect::Ceiling),
        "ground" => Ok(Effect::Ground),
        _ => Err(format!("`{s}`: expected ceiling or ground")),
    }
}

fn unit_arg(s: &str) -> Result<LengthUnit, String> {
    match s {
        "m" => Ok(LengthUnit::M),
        "cm" => Ok(LengthUnit::Cm),
        "mm" => Ok(LengthUnit::Mm),
        _ => Err(format!("`{s}`: expected cm, m or mm")),
    }
}

/// Most bootstrap resamples `fit-tau` draws (a few seconds' work).
const MAX_BOOTSTRAP: usize = 100_000;

#[derive(Subcommand)]
enum Command {
    /// Validate a scenario file and say what is wrong, or that it is fine.
    Check {
        /// Scenario file (a bare name is also looked up in scenarios/).
        file: PathBuf,
    },
    /// Plan, execute the plan in the world with aerodynamics, write plan.json and plan.svg.
    Plan {
        /// Scenario file (a bare name is also looked up in scenarios/).
        file: PathBuf,
        /// Planner strength: mp-arm, da, ada or rada.
        #[arg(long, value_parser = planner_arg, default_value = "ada")]
        planner: PlannerKind,
        /// Perturbed worlds per edge for rada (default: the scenario's ensemble.members, 8).
        #[arg(long, allow_negative_numbers = true)]
        ensemble: Option<usize>,
        /// RNG seed (default: the scenario's planner.seed).
        #[arg(long, allow_negative_numbers = true)]
        seed: Option<u64>,
        /// Iteration budget, a hard one (default: the scenario's planner.iterations, which its
        /// planner.max_iterations may extend while unsolved).
        #[arg(long, allow_negative_numbers = true)]
        iterations: Option<usize>,
        /// Wall-clock limit in seconds (a time-limited run is not reproducible).
        #[arg(long, allow_negative_numbers = true)]
        time_limit: Option<f64>,
        #[command(flatten)]
        run: RunOpts,
    },
    /// The paper's validation: plan with every planner over many seeds and
    /// execute each plan with aerodynamics; writes campaign.json and campaign.csv.
    Campaign {
        /// Scenario file (a bare name is also looked up in scenarios/).
        file: PathBuf,
        /// Seeds per planner (seeds first-seed .. first-seed + runs - 1).
        #[arg(long, default_value_t = 10, allow_negative_numbers = true)]
        runs: u64,
        /// First seed.
        #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
        first_seed: u64,
        /// Planners to run, comma-separated.
        #[arg(long, value_parser = planner_arg, value_delimiter = ',', default_value = "mp-arm,da,ada")]
        planners: Vec<PlannerKind>,
        /// Also fly each plan in this many perturbed worlds ([uncertainty]) and report its risk.
        #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
        perturb: u64,
        /// Also write the campaign as an OMPL benchmark log to this file
        /// (for ompl_benchmark_statistics.py and Planner Arena).
        #[arg(long, value_name = "FILE")]
        ompl_log: Option<PathBuf>,
        #[command(flatten)]
        run: RunOpts,
    },
    /// Fly a saved plan.json again (with aerodynamics unless --no-aero).
    Simulate {
        /// A plan.json written by `arslrm plan`.
        plan: PathBuf,
        /// Fly in the world without aerodynamic effects.
        #[arg(long)]
        no_aero: bool,
        /// Fly the plan's reference in this scenario's world instead of its
        /// own (same step and start, the plan's scheme; the flight is
        /// labelled as such).
        #[arg(long, value_name = "FILE")]
        scenario: Option<PathBuf>,
        /// Fly at this integration step [s]: the plan's sim.dt divided by a
        /// whole number (the same reference, the controller at its own rate),
        /// to check the integration's accuracy (`flight-replay-dt-DT.csv`).
        #[arg(long, value_name = "DT")]
        dt: Option<f64>,
        /// Fly by this Runge-Kutta scheme (rk3 or rk4) instead of the
        /// plan's sim.scheme (`flight-replay-rk4.csv`): with --dt, the fine
        /// reference of an accuracy check by another scheme.
        #[arg(long, value_parser = scheme_arg)]
        scheme: Option<arslrm::params::Scheme>,
        /// Output directory for the flight CSV (default: next to the plan file).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Export a saved, validated plan for a flight stack, in the world frame
    /// of its scenario's [frame] table: px4 (TrajectorySetpoint, NED; CSV, or
    /// MCAP for a .mcap --out), ros2 (MCAP: trajectory messages and a
    /// Foxglove scene), poly (the polynomial pieces, JSON) or csv (every column).
    Export {
        /// A plan.json written by `arslrm plan`.
        plan: PathBuf,
        /// px4, ros2, poly or csv.
        #[arg(long, value_parser = format_arg)]
        format: arslrm::export::Format,
        /// Samples per second [Hz] (not for poly).
        #[arg(long, default_value_t = arslrm::export::DEFAULT_RATE_HZ, allow_negative_numbers = true)]
        rate: f64,
        /// Output file (default: next to the plan file, trajectory-<format>.<ext>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Export even a plan whose validated flight collided or is missing.
        #[arg(long = "unsafe")]
        unsafe_ok: bool,
    },
    /// The risk of a saved plan: fly it in perturbed worlds drawn from its
    /// scenario's [uncertainty] table; writes risk.json and risk.csv.
    Risk {
        /// A plan.json written by `arslrm plan`.
        plan: PathBuf,
        /// Perturbed flights.
        #[arg(long, default_value_t = 200, allow_negative_numbers = true)]
        runs: u64,
        /// Seed of the worlds (default: the plan's seed).
        #[arg(long, allow_negative_numbers = true)]
        seed: Option<u64>,
        #[command(flatten)]
        run: RunOpts,
    },
    /// Fit the ceiling (eq. 9) or ground (eq. 8) effect to bench measurements
    /// and print the fit with the [aero] / [uncertainty] lines a scenario can
    /// include (CSV format: docs/fit-tau.md).
    FitTau {
        /// Measurement CSV: distance [m], thrust, and free_thrust or free-air
        /// rows (empty or inf distance); optional radius [m], command.
        file: PathBuf,
        /// The effect measured: ceiling or ground.
        #[arg(long, value_parser = effect_arg)]
        effect: Effect,
        /// Rotor radius R [m] of rows without a radius cell (default: the vehicle's, 0.19).
        #[arg(long, allow_negative_numbers = true)]
        radius: Option<f64>,
        /// Unit of k2 in the output (the scenario's aero.k2_unit): cm, m or mm.
        #[arg(long, value_parser = unit_arg, default_value = "cm")]
        k2_unit: LengthUnit,
        /// Bootstrap resamples besides the covariance intervals (0: none).
        #[arg(long, default_value_t = 0)]
        bootstrap: usize,
        /// Seed of the bootstrap's resampling.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Also write the TOML lines alone to this file (atomically).
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_USAGE } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            if let Some(StdoutError(io)) = e.downcast_ref::<StdoutError>() {
                // A reader that closed the pipe (`| head`) wanted no more.
                if io.kind() == std::io::ErrorKind::BrokenPipe {
                    return ExitCode::SUCCESS;
                }
            }
            eprintln!("error: {e:#}");
            let interrupted = e
                .downcast_ref::<arslrm::Error>()
                .is_some_and(|e| matches!(e, arslrm::Error::Cancelled(_)));
            ExitCode::from(if interrupted { EXIT_INTERRUPTED } else { 1 })
        }
    }
}

/// Finds a scenario: as given, else in `scenarios/` of the working directory
/// or of this source tree (a bare name may leave out `.toml`).
fn resolve(file: &Path) -> PathBuf {
    if file.exists() || file.components().count() > 1 {
        return file.to_path_buf();
    }
    let mut names = vec![file.to_path_buf()];
    if file.extension().is_none() {
        names.push(file.with_extension("toml"));
    }
    let roots = [
        PathBuf::from("scenarios"),
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios"),
    ];
    for root in &roots {
        for n in &names {
            let p = root.join(n);
            if p.exists() {
                return p;
            }
        }
    }
    file.to_path_buf()
}

fn load(file: &Path) -> Result<Scenario> {
    Ok(Scenario::load(resolve(file))?)
}

fn cancel_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    // If a handler is already installed we simply run without one.
    // Ctrl-C, SIGTERM and SIGHUP alike (ctrlc's `termination`): the first
    // stops the job, which writes nothing; a second exits at once, after
    // removing any temporary file being written.
    let _ = ctrlc::set_handler(move || {
        if f.swap(true, Ordering::SeqCst) {
            OutputSet::abandon_temporaries();
            std::process::exit(EXIT_INTERRUPTED.into());
        }
        eprintln!("\ninterrupted: stopping (press Ctrl-C again to abort)");
    });
    flag
}

/// Progress on stderr: a bar on a terminal; otherwise (a log, CI) a plain
/// line every [`PLAIN_EVERY`]; nothing with `--quiet`.
struct Bar {
    bar: ProgressBar,
    plain: Option<std::sync::Mutex<std::time::Instant>>,
    label: &'static str,
    len: std::sync::atomic::AtomicU64,
}

/// Interval between two plain progress lines.
const PLAIN_EVERY: std::time::Duration = std::time::Duration::from_secs(5);

impl Bar {
    fn set(&self, pos: u64, msg: impl FnOnce() -> String) {
        if let Some(last) = &self.plain {
            let mut last = last.lock().unwrap_or_else(|e| e.into_inner());
            if last.elapsed() >= PLAIN_EVERY {
                *last = std::time::Instant::now();
                let len = self.len.load(Ordering::Relaxed);
                eprintln!("{} {pos}/{len} · {}", self.label, msg());
            }
        } else {
            self.bar.set_position(pos);
            self.bar.set_message(msg());
        }
    }

    /// A new total (a search extended past its budget while unsolved).
    fn set_len(&self, len: u64) {
        if self.len.swap(len, Ordering::Relaxed) != len {
            self.bar.set_length(len);
        }
    }

    fn finish(&self) {
        self.bar.finish();
    }
}

fn bar(quiet: bool, len: u64, label: &'static str, template: &str) -> Bar {
    use std::io::IsTerminal;
    let plain = !quiet && !std::io::stderr().is_terminal();
    let b = if quiet || plain {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(len);
        b.set_style(
            ProgressStyle::with_template(&template.replace("{label}", label))
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        b
    };
    Bar {
        bar: b,
        plain: plain.then(|| std::sync::Mutex::new(std::time::Instant::now())),
        label,
        len: len.into(),
    }
}

/// Standard output could not be written (a closed pipe, a full disk).
#[derive(Debug, thiserror::Error)]
#[error("cannot write to standard output: {0}")]
struct StdoutError(std::io::Error);

/// Prints to standard output; a closed pipe or a full disk is an error
/// (`StdoutError`), never a panic. Results are written to disk first, so a
/// lost terminal loses nothing.
fn say(text: impl std::fmt::Display) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    write!(out, "{text}")
        .and_then(|_| out.flush())
        .map_err(|e| StdoutError(e).into())
}

/// The (directory, file name) of a file to write by itself, checked before any work.
fn single_file_target(file: &Path) -> Result<(PathBuf, String)> {
    let name = file
        .file_name()
        .and_then(|n| n.to_str())
        .with_context(|| format!("{}: not a file name", file.display()))?
        .to_string();
    if file.is_dir() {
        anyhow::bail!("{}: is a directory, not a file", file.display());
    }
    let dir = match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    OutputSet::check_target(&dir)?;
    Ok((dir, name))
}

/// Writes the files, then says so.
fn write(set: &OutputSet, dir: &Path) -> Result<String> {
    set.write_to(dir)?;
    Ok(format!("wrote {}/{}\n", dir.display(), set.names()))
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Check { file } => {
            let scn = load(&file)?;
            say(format_args!(
                "{}: ok — scenario `{}`, {} obstacle(s), limits x {:?} z {:?}, margin {} m, goal {:?} ± {} m",
                resolve(&file).display(),
                scn.name,
                scn.scene.obstacles.len(),
                scn.scene.limits.x,
                scn.scene.limits.z,
                scn.scene.safety_margin,
                scn.goal.point,
                scn.goal.tolerance
            ))?;
            say("\n")?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Plan {
            file,
            planner,
            seed,
            iterations,
            ensemble,
            time_limit,
            run,
        } => {
            let scn = load(&file)?;
            let out = run.out.unwrap_or_else(|| {
                PathBuf::from("out").join(format!("{}-{}", scn.name, planner.name()))
            });
            OutputSet::check_target(&out)?;
            let mut req = PlanRequest::new(scn, planner);
            req.seed = seed;
            req.iterations = iterations;
            req.ensemble = ensemble;
            req.time_limit_s = time_limit;
            req.threads = Some(run.threads);
            let scn = req.resolved()?;
            let cancel = cancel_flag();
            let bar = bar(
                run.quiet,
                scn.planner.iterations as u64,
                planner.name(),
                "{spinner} {label} [{bar:30}] {pos}/{len} it · {msg} · {elapsed}",
            );
            let on_progress = |p: &Progress| {
                bar.set_len(p.iterations as u64);
                bar.set(p.iteration as u64, || {
                    if p.best_cost.is_finite() {
                        format!("{} nodes · best {:.1}", p.nodes, p.best_cost)
                    } else {
                        format!("{} nodes · no solution yet", p.nodes)
                    }
                });
            };
            let hooks = Hooks {
                cancel: Some(&cancel),
                progress: Some(&on_progress),
            };
            let result = req.run(&hooks);
            bar.finish();
            let planned = result.context("nothing written")?;
            if !planned.solved() {
                say(format_args!("{}\n", planned.summary()))?;
                let (within, more) = match planned.plan.stop {
                    StopReason::TimeLimit => (
                        format!("the time limit ({} iterations)", planned.plan.iterations),
                        "a longer --time-limit",
                    ),
                    _ => (
                        format!("{} iterations", planned.plan.iterations),
                        "more --iterations or planner.max_iterations",
                    ),
                };
                say(format_args!(
                    "no solution: no path reached the goal region within {within}; nothing written \
                     (try {more}, or check the goal with `arslrm check`)"
                ))?;
                say("\n")?;
                return Ok(ExitCode::from(EXIT_NO_SOLUTION));
            }
            let wrote = write(&planned.files()?, &out)?;
            say(format_args!("{}\n{wrote}", planned.summary()))?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Campaign {
            file,
            runs,
            first_seed,
            planners,
            perturb,
            ompl_log,
            run,
        } => {
            let scn = load(&file)?;
            let out = run
                .out
                .unwrap_or_else(|| PathBuf::from("out").join(format!("{}-campaign", scn.name)));
            OutputSet::check_target(&out)?;
            let ompl_log = ompl_log.map(|f| single_file_target(&f)).transpose()?;
            let req = CampaignRequest {
                scenario: scn,
                planners,
                runs,
                first_seed,
                threads: Some(run.threads),
                perturb,
            };
            req.validate()?;
            let cancel = cancel_flag();
            let bar = bar(
                run.quiet,
                runs * req.planners.len() as u64,
                "campaign",
                "{spinner} {label} [{bar:30}] {pos}/{len} runs · {msg} · {elapsed}",
            );
            let on_run = |done: usize, _total: usize, r: &RunSummary| {
                bar.set(done as u64, || {
                    format!("{} seed {}", r.planner.name(), r.seed)
                });
            };
            let hooks = CampaignHooks {
                cancel: Some(&cancel),
                on_run: Some(&on_run),
            };
            let result = req.run(&hooks);
            bar.finish();
            let campaign = result.context("nothing written")?;
            let mut wrote = write(&campaign.files(), &out)?;
            if let Some((dir, name)) = ompl_log {
                let mut set = OutputSet::default();
                set.add(&name, campaign.to_ompl_log(&Host::this_machine()));
                wrote += &write(&set, &dir)?;
            }
            say(format_args!("{}{wrote}", campaign.table()))?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Simulate {
            plan,
            no_aero,
            scenario,
            dt,
            scheme,
            out,
        } => {
            let mut req = ReplayRequest::load(&plan, !no_aero)?;
            if let Some(f) = scenario {
                let path = resolve(&f);
                let scn = Scenario::load(&path)?;
                req = req.in_world(scn, &path.display().to_string())?;
            }
            if let Some(dt) = dt {
                req = req.at_step(dt)?;
            }
            if let Some(s) = scheme {
                req = req.with_scheme(s);
            }
            let dir = out.unwrap_or_else(|| plan.parent().unwrap_or(Path::new(".")).to_path_buf());
            OutputSet::check_target(&dir)?;
            let cancel = cancel_flag();
            let exec = req.run(Some(&cancel)).context("nothing written")?;
            let mut set = OutputSet::default();
            set.add(&req.file_name(), exec.flight.trace.to_csv());
            let wrote = write(&set, &dir)?;
            say(format_args!(
                "flown in {}\n{}\n{wrote}",
                req.world_line(),
                execution_summary(&exec)
            ))?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Export {
            plan,
            format,
            rate,
            out,
            unsafe_ok,
        } => {
            let file = out.unwrap_or_else(|| {
                plan.parent()
                    .unwrap_or(Path::new("."))
                    .join(format.default_file())
            });
            let (dir, name) = single_file_target(&file)?;
            let mcap = name.ends_with(".mcap");
            let ex = arslrm::export::Export::load(&plan, unsafe_ok)?;
            let bytes = ex.write(format, rate, mcap)?;
            let mut set = OutputSet::default();
            set.add(&name, bytes);
            let wrote = write(&set, &dir)?;
            say(format_args!(
                "{} · {} · seed {} · {:.2} s · frame: heading {}°, facing {}\n{wrote}",
                ex.document.scenario,
                ex.document.planner.name(),
                ex.document.seed,
                ex.duration(),
                ex.frame.config.heading_deg,
                ex.frame.config.facing.name(),
            ))?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Risk {
            plan,
            runs,
            seed,
            run:
                RunOpts {
                    threads,
                    out,
                    quiet,
                },
        } => {
            let mut req = RiskRequest::load(&plan, runs)?;
            req.seed = seed;
            req.threads = Some(threads);
            req.validate()?;
            let dir = out.unwrap_or_else(|| plan.parent().unwrap_or(Path::new(".")).to_path_buf());
            OutputSet::check_target(&dir)?;
            let cancel = cancel_flag();
            let bar = bar(
                quiet,
                runs,
                "risk",
                "{spinner} {label} [{bar:30}] {pos}/{len} perturbed flights · {elapsed}",
            );
            let on_flight =
                |done: usize, _total: usize| bar.set(done as u64, || "perturbed flights".into());
            let result = req.run(Some(&cancel), Some(&on_flight));
            bar.finish();
            let report = result.context("nothing written")?;
            let wrote = write(&report.files(), &dir)?;
            say(format_args!(
                "{} · {} · plan seed {} · {} perturbed worlds (seed {})\n{}{wrote}",
                report.scenario,
                report.planner.name(),
                report.plan_seed,
                runs,
                report.risk.seed,
                report.risk.summary()
            ))?;
            Ok(ExitCode::SUCCESS)
        }
        Command::FitTau {
            file,
            effect,
            radius,
            k2_unit,
            bootstrap,
            seed,
            out,
        } => {
            let radius = radius.unwrap_or(VehicleParams::default().r);
            if !(radius.is_finite() && radius > 0.0) {
                anyhow::bail!("--radius: must be a finite number > 0 [m], got {radius}");
            }
            if bootstrap > MAX_BOOTSTRAP {
                anyhow::bail!("--bootstrap: at most {MAX_BOOTSTRAP} resamples, got {bootstrap}");
            }
            let out = out.map(|f| single_file_target(&f)).transpose()?;
            let in_file = |e: FitError| match e {
                FitError::Io { .. } => anyhow::Error::new(e),
                _ => anyhow::anyhow!("{}: {e}", file.display()),
            };
            let m = Measurements::load(&file, radius).map_err(in_file)?;
            let fit = arslrm::aero::fit::fit(&m, effect, bootstrap, seed).map_err(in_file)?;
            let summary = fit.summary(k2_unit);
            let snippet = match fit.snippet(k2_unit) {
                Ok(s) => s,
                Err(e) => {
                    say(&summary)?;
                    return Err(in_file(e).context("no snippet"));
                }
            };
            let mut wrote = String::new();
            if let Some((dir, name)) = out {
                let mut set = OutputSet::default();
                set.add(&name, snippet.as_str());
                wrote = write(&set, &dir)?;
            }
            say(format_args!("{summary}\n{snippet}{wrote}"))?;
            Ok(ExitCode::SUCCESS)
        }
    }
}
