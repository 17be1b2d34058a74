//! `sph-solve`: the command-line shell over the `sph_solver` library.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use sph_solver::case::Case;
use sph_solver::driver::{init, run, RunLimits, Start};
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "sph-solve",
    version,
    about = "Weakly compressible multiphase SPH solver"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Fill the case's regions with particles and write the initial state as Step#0.
    Init {
        case: PathBuf,
        #[arg(long)]
        out: PathBuf,
    },
    /// Run a case (or continue a run with --restart DIR --from-step N).
    Run {
        /// The case file (optional with --restart: the series stores its case).
        case: Option<PathBuf>,
        #[arg(long, required_unless_present = "restart", conflicts_with = "restart")]
        out: Option<PathBuf>,
        /// Number of steps to take (default: up to the end time).
        #[arg(long)]
        steps: Option<u64>,
        /// Simulated time to stop at (default: the case's end_time).
        #[arg(long)]
        end_time: Option<f64>,
        /// Output directory of the run to continue.
        #[arg(long, requires = "from_step")]
        restart: Option<PathBuf>,
        /// Output step index to continue from.
        #[arg(long, requires = "restart")]
        from_step: Option<u64>,
    },
    /// Time the solver on periodic boxes (default configuration and each switch off).
    Bench {
        /// Smaller boxes and fewer steps (a smoke run, not the reference figures).
        #[arg(long)]
        quick: bool,
    },
    /// Run every validation case at full resolution and write the report and plots.
    Validate {
        /// Where README.md and the plots go.
        #[arg(long, default_value = "docs/validation")]
        out: PathBuf,
        /// CI-size cases instead of full resolution (a smoke run of the report).
        #[arg(long)]
        quick: bool,
    },
}

fn load(path: impl AsRef<std::path::Path>) -> Result<Case> {
    Ok(Case::load(path.as_ref())?)
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("sph-solve: error: {e:#}");
        std::process::exit(1);
    }
}

fn real_main() -> Result<()> {
    match Cli::parse().command {
        Command::Init { case, out } => {
            let case = load(&case)?;
            let series = init(&case, &out).context("initialization failed")?;
            println!("wrote {}", series.display());
        }
        Command::Run {
            case,
            out,
            steps,
            end_time,
            restart,
            from_step,
        } => {
            let case = case.as_ref().map(load).transpose()?;
            let start = match (&restart, from_step) {
                (Some(dir), Some(n)) => Start::Restart {
                    dir,
                    from_step: n,
                    case: case.as_ref(),
                },
                _ => Start::Fresh {
                    case: case
                        .as_ref()
                        .context("a case file is needed without --restart")?,
                    out_dir: out.as_ref().context("--out is needed without --restart")?,
                },
            };
            let limits = RunLimits { steps, end_time };
            let bar = if std::io::stderr().is_terminal() {
                let b = ProgressBar::new(steps.unwrap_or(1000));
                b.set_style(
                    ProgressStyle::with_template(
                        "{bar:40} {percent:>3}% {msg} [{elapsed_precise} < {eta_precise}]",
                    )
                    .context("progress bar template")?,
                );
                Some(b)
            } else {
                None
            };
            let end = end_time.or(case.as_ref().map(|c| c.time.end_time));
            let mut on_output = |r: &sph_solver::driver::OutputReport| match &bar {
                Some(b) => b.println(r.to_string()),
                None => println!("{r}"),
            };
            let mut first_step = None;
            let mut on_step = |t: f64, step: u64| {
                if let Some(b) = &bar {
                    let s0 = *first_step.get_or_insert(step.saturating_sub(1));
                    match (steps, end) {
                        (Some(_), _) => b.set_position(step - s0),
                        (None, Some(e)) => b.set_position((1000.0 * t / e).min(1000.0) as u64),
                        _ => {}
                    }
                    b.set_message(format!("t {t:.4e} step {step}"));
                }
            };
            let summary = run(start, limits, &mut on_output, &mut on_step).context("run failed")?;
            if let Some(b) = &bar {
                b.finish_and_clear();
            }
            println!(
                "done: {} steps in {:.1} s, output {}",
                summary.steps,
                summary.wall_seconds,
                summary.series.display()
            );
        }
        Command::Bench { quick } => sph_solver::bench::run_benchmarks(quick)?,
        Command::Validate { out, quick } => sph_solver::validation::run_all(&out, quick)?,
    }
    Ok(())
}
