//! `arslrm`: check scenarios, plan with MP-ARM / MP-ARM-DA / MP-ARM-ADA,
//! execute the plan in the world with aerodynamics, and fly saved plans again.

use anyhow::{bail, Context, Result};
use arslrm::plan::execute::{execute, Execution};
use arslrm::plan::rrt_star::{Hooks, Progress};
use arslrm::plan::{plan_scenario, PlanResult, PlanStatus, PlannerKind};
use arslrm::report;
use arslrm::scenario::Scenario;
use arslrm::world::World;
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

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

#[derive(Clone, Copy, ValueEnum)]
enum Planner {
    /// MP-ARM: geometric edge checks.
    #[value(name = "mp-arm")]
    MpArm,
    /// MP-ARM-DA: closed-loop edge checks, no aerodynamics.
    Da,
    /// MP-ARM-ADA: closed-loop edge checks with aerodynamics.
    Ada,
}

impl From<Planner> for PlannerKind {
    fn from(p: Planner) -> Self {
        match p {
            Planner::MpArm => PlannerKind::MpArm,
            Planner::Da => PlannerKind::Da,
            Planner::Ada => PlannerKind::Ada,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Validate a scenario file and say what is wrong, or that it is fine.
    Check {
        /// Scenario file (a bare name is also looked up in scenarios/).
        file: PathBuf,
    },
    /// Plan, execute the plan in the world with aerodynamics, write plan.json, flight.csv, plan.svg.
    Plan {
        /// Scenario file (a bare name is also looked up in scenarios/).
        file: PathBuf,
        /// Planner strength.
        #[arg(long, value_enum, default_value = "ada")]
        planner: Planner,
        /// RNG seed (default: the scenario's planner.seed).
        #[arg(long)]
        seed: Option<u64>,
        /// Iteration budget (default: the scenario's planner.iterations).
        #[arg(long)]
        iterations: Option<usize>,
        /// Wall-clock limit in seconds (a time-limited run is not reproducible).
        #[arg(long)]
        time_limit: Option<f64>,
        /// Worker threads for edge validation (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Output directory (default: out/<scenario>-<planner>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// The paper's validation: plan with every planner over many seeds and
    /// execute each plan with aerodynamics; writes campaign.json and campaign.csv.
    Campaign {
        /// Scenario file (a bare name is also looked up in scenarios/).
        file: PathBuf,
        /// Seeds per planner (seeds first-seed .. first-seed + runs - 1).
        #[arg(long, default_value_t = 10)]
        runs: u64,
        /// First seed.
        #[arg(long, default_value_t = 1)]
        first_seed: u64,
        /// Planners to run.
        #[arg(long, value_enum, value_delimiter = ',', default_values = ["mp-arm", "da", "ada"])]
        planners: Vec<Planner>,
        /// Worker threads for edge validation (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Output directory (default: out/<scenario>-campaign/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Fly a saved plan.json again (with aerodynamics unless --no-aero).
    Simulate {
        /// A plan.json written by `arslrm plan`.
        plan: PathBuf,
        /// Fly in the world without aerodynamic effects.
        #[arg(long)]
        no_aero: bool,
        /// Output directory for flight.csv (default: next to the plan file).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

/// Finds a scenario: as given, else in `scenarios/` of the working directory
/// or of this source tree.
fn resolve(file: &Path) -> PathBuf {
    if file.exists() || file.components().count() > 1 {
        return file.to_path_buf();
    }
    let local = Path::new("scenarios").join(file);
    if local.exists() {
        return local;
    }
    let tree = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(file);
    if tree.exists() {
        return tree;
    }
    file.to_path_buf()
}

fn load(file: &Path) -> Result<Scenario> {
    let path = resolve(file);
    Scenario::load(&path).map_err(|e| anyhow::anyhow!("{e}"))
}

fn cancel_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    // If a handler is already installed we simply run without one.
    let _ = ctrlc::set_handler(move || {
        if f.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\ninterrupted: stopping (press Ctrl-C again to abort)");
    });
    flag
}

/// Writes `contents` to `path` through a temporary file and a rename, so no
/// reader ever sees a partial file.
fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let tmp = dir.join(format!(
        ".{}.tmp",
        path.file_name().and_then(|s| s.to_str()).unwrap_or("out")
    ));
    std::fs::write(&tmp, contents).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Check { file } => {
            let scn = load(&file)?;
            println!(
                "{}: ok — scenario `{}`, {} obstacle(s), limits x {:?} z {:?}, margin {} m, goal {:?} ± {} m",
                resolve(&file).display(),
                scn.name,
                scn.scene.obstacles.len(),
                scn.scene.limits.x,
                scn.scene.limits.z,
                scn.scene.safety_margin,
                scn.goal.point,
                scn.goal.tolerance
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Plan {
            file,
            planner,
            seed,
            iterations,
            time_limit,
            threads,
            out,
            quiet,
        } => {
            let mut scn = load(&file)?;
            if let Some(s) = seed {
                scn.planner.seed = s;
            }
            if let Some(n) = iterations {
                if n == 0 {
                    bail!("--iterations must be at least 1");
                }
                scn.planner.iterations = n;
            }
            if let Some(t) = time_limit {
                if !(t.is_finite() && t > 0.0) {
                    bail!("--time-limit must be a positive number of seconds, got {t}");
                }
                scn.planner.time_limit_s = t;
            }
            let kind: PlannerKind = planner.into();
            let out = out.unwrap_or_else(|| {
                PathBuf::from("out").join(format!("{}-{}", scn.name, kind.name()))
            });
            let threads = threads.unwrap_or(0);
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .context("cannot start the worker threads")?;
            let cancel = cancel_flag();
            let bar = if quiet {
                ProgressBar::hidden()
            } else {
                let b = ProgressBar::new(scn.planner.iterations as u64);
                b.set_style(
                    ProgressStyle::with_template(
                        "{spinner} {prefix} [{bar:30}] {pos}/{len} it · {msg} · {elapsed}",
                    )
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
                );
                b.set_prefix(kind.name());
                b
            };
            let on_progress = |p: &Progress| {
                bar.set_position(p.iteration as u64);
                bar.set_message(if p.best_cost.is_finite() {
                    format!("{} nodes · best {:.1}", p.nodes, p.best_cost)
                } else {
                    format!("{} nodes · no solution yet", p.nodes)
                });
            };
            let hooks = Hooks {
                cancel: Some(&cancel),
                progress: Some(&on_progress),
            };
            let (world, result) = pool
                .install(|| plan_scenario(&scn, kind, &hooks))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            bar.finish_and_clear();
            if cancel.load(Ordering::SeqCst) {
                bail!(
                    "interrupted after {} iterations: nothing written",
                    result.iterations
                );
            }
            print_planning(&scn, &result, pool.current_num_threads());
            if result.status != PlanStatus::Solved {
                println!(
                    "no solution: no path reached the goal region within {} iterations; nothing written \
                     (try more --iterations, or check the goal with `arslrm check`)",
                    result.iterations
                );
                return Ok(ExitCode::from(2));
            }
            let exec = execute(&world, &result, scn.goal.point, true, Some(&cancel))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            if cancel.load(Ordering::SeqCst) {
                bail!("interrupted during execution: nothing written");
            }
            print_execution(&scn, &exec, "with aerodynamics");
            std::fs::create_dir_all(&out)
                .with_context(|| format!("cannot create {}", out.display()))?;
            let doc = report::plan_json(&scn, &result, Some(&exec));
            write_atomic(
                &out.join("plan.json"),
                serde_json::to_string(&doc)?.as_bytes(),
            )?;
            write_atomic(
                &out.join("flight.csv"),
                exec.flight.trace.to_csv().as_bytes(),
            )?;
            write_atomic(
                &out.join("plan.svg"),
                report::render_svg(&world, &scn, &result, Some(&exec)).as_bytes(),
            )?;
            println!(
                "wrote {}/{{plan.json, flight.csv, plan.svg}}",
                out.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Campaign {
            file,
            runs,
            first_seed,
            planners,
            threads,
            out,
            quiet,
        } => {
            let scn = load(&file)?;
            if runs == 0 || runs > 100_000 {
                bail!("--runs must be in [1, 100000], got {runs}");
            }
            if first_seed
                .checked_add(runs)
                .is_none_or(|e| e > i64::MAX as u64)
            {
                bail!("--first-seed + --runs must stay below 2^63");
            }
            let out =
                out.unwrap_or_else(|| PathBuf::from("out").join(format!("{}-campaign", scn.name)));
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads.unwrap_or(0))
                .build()
                .context("cannot start the worker threads")?;
            let cancel = cancel_flag();
            let kinds: Vec<PlannerKind> = planners.into_iter().map(Into::into).collect();
            let bar = if quiet {
                ProgressBar::hidden()
            } else {
                let b = ProgressBar::new(runs * kinds.len() as u64);
                b.set_style(
                    ProgressStyle::with_template(
                        "{spinner} campaign [{bar:30}] {pos}/{len} runs · {msg} · {elapsed}",
                    )
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
                );
                b
            };
            let mut all = Vec::new();
            for &kind in &kinds {
                for seed in first_seed..first_seed + runs {
                    bar.set_message(format!("{} seed {seed}", kind.name()));
                    let r = pool
                        .install(|| {
                            arslrm::plan::campaign::run_one(&scn, kind, seed, Some(&cancel))
                        })
                        .map_err(|e| anyhow::anyhow!("{e}"))?;
                    if cancel.load(Ordering::SeqCst) {
                        bail!("interrupted after {} runs: nothing written", all.len());
                    }
                    all.push(r);
                    bar.inc(1);
                }
            }
            bar.finish_and_clear();
            println!(
                "{} · {} runs per planner · seeds {}..{} · executed with aerodynamics",
                scn.name,
                runs,
                first_seed,
                first_seed + runs - 1
            );
            println!(
                "{:<11} {:>7} {:>15} {:>12} {:>13} {:>14} {:>14}",
                "planner",
                "solved",
                "collision-free",
                "median cost",
                "median plan s",
                "median UAV m",
                "median arm rad"
            );
            let fmt = |x: Option<f64>, p: usize| x.map_or("-".to_string(), |v| format!("{v:.p$}"));
            let mut aggs = Vec::new();
            for &kind in &kinds {
                let a = arslrm::plan::campaign::aggregate(kind, &all);
                println!(
                    "{:<11} {:>7} {:>15} {:>12} {:>13} {:>14} {:>14}",
                    a.planner,
                    format!("{}/{}", a.solved, a.runs),
                    format!("{}/{}", a.collision_free, a.solved),
                    fmt(a.median_cost, 2),
                    fmt(a.median_planning_time_s, 2),
                    fmt(a.median_uav_path_length, 2),
                    fmt(a.median_arm_angular_displacement, 2)
                );
                aggs.push(a);
            }
            std::fs::create_dir_all(&out)
                .with_context(|| format!("cannot create {}", out.display()))?;
            let doc = serde_json::json!({
                "scenario": scn.name, "runs": all, "aggregates": aggs,
                "scenario_toml": scn.to_toml_string(),
            });
            write_atomic(
                &out.join("campaign.json"),
                serde_json::to_string_pretty(&doc)?.as_bytes(),
            )?;
            let mut csv = String::from("planner,seed,solved,cost,planning_time_s,nodes,collided,violation_t,min_clearance,end_effector_error,uav_path_length,arm_angular_displacement\n");
            let o = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
            for r in &all {
                csv.push_str(&format!(
                    "{},{},{},{},{},{},{},{},{},{},{},{}\n",
                    r.planner,
                    r.seed,
                    r.solved,
                    o(r.cost),
                    r.planning_time_s,
                    r.nodes,
                    r.collided.map_or(String::new(), |c| c.to_string()),
                    o(r.violation_t),
                    o(r.min_clearance),
                    o(r.end_effector_error),
                    o(r.uav_path_length),
                    o(r.arm_angular_displacement)
                ));
            }
            write_atomic(&out.join("campaign.csv"), csv.as_bytes())?;
            println!("wrote {}/{{campaign.json, campaign.csv}}", out.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Simulate { plan, no_aero, out } => {
            let text = std::fs::read_to_string(&plan)
                .with_context(|| format!("cannot read {}", plan.display()))?;
            let saved = report::read_plan(&text, &plan.display().to_string())?;
            let world = World::new(&saved.scenario).map_err(|e| anyhow::anyhow!("{e}"))?;
            let cancel = cancel_flag();
            let flight = world
                .fly(&saved.reference, saved.k_end, !no_aero, Some(&cancel))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            if cancel.load(Ordering::SeqCst) {
                bail!("interrupted: nothing written");
            }
            let exec = arslrm::plan::execute::measure(
                &world,
                &saved.reference,
                saved.scenario.goal.point,
                flight,
            );
            print_execution(
                &saved.scenario,
                &exec,
                if no_aero {
                    "without aerodynamics"
                } else {
                    "with aerodynamics"
                },
            );
            let dir = out.unwrap_or_else(|| plan.parent().unwrap_or(Path::new(".")).to_path_buf());
            std::fs::create_dir_all(&dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
            let name = if no_aero {
                "flight-no-aero.csv"
            } else {
                "flight-replay.csv"
            };
            write_atomic(&dir.join(name), exec.flight.trace.to_csv().as_bytes())?;
            println!("wrote {}", dir.join(name).display());
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn print_planning(scn: &Scenario, r: &PlanResult, threads: usize) {
    println!(
        "{} · {} · seed {} · {} thread(s)",
        scn.name,
        r.planner.name(),
        r.seed,
        threads
    );
    println!(
        "planning: {} · cost {} (tree {}, {} shortcuts) · {} nodes · {} iterations · {:.2} s · {} validations · rewires {}/{} refused",
        if r.status == PlanStatus::Solved { "solved" } else { "NOT solved" },
        if r.cost.is_finite() { format!("{:.2}", r.cost) } else { "-".into() },
        if r.cost_tree.is_finite() {
            format!("{:.2}", r.cost_tree)
        } else {
            "-".into()
        },
        r.shortcuts,
        r.nodes,
        r.iterations,
        r.time_s,
        r.validations,
        r.rewires.0,
        r.rewires.1
    );
}

fn print_execution(scn: &Scenario, e: &Execution, world: &str) {
    let what = match (&e.violation, &e.divergence) {
        (Some(v), _) => format!(
            "COLLISION at t = {:.2} s, UAV at ({:.2}, {:.2}), clearance {:.3} m{}{}",
            v.t,
            v.q[0],
            v.q[1],
            v.clearance,
            v.obstacle
                .map(|i| format!(" to `{}`", scn.scene.obstacles[i].name))
                .unwrap_or_default(),
            if v.out_of_limits {
                " (outside the limits)"
            } else {
                ""
            }
        ),
        (None, Some((t, r))) => format!("DIVERGED at t = {t:.2} s ({r})"),
        _ => "collision-free".into(),
    };
    println!("executed {world}: {what}");
    println!(
        "  min clearance {:.3} m · end-effector error {:.3} m · tracking rms {:.3} m · UAV path {:.2} m · arm rotation {:.2} rad · {:.1} s",
        e.min_clearance,
        e.end_effector_error,
        e.tracking_rms,
        e.uav_path_length,
        e.arm_angular_displacement,
        e.duration
    );
}
