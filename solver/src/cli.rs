//! The `sph-solve` command line: its arguments and what each command does with the library's
//! entry points (progress bar, printed reports). The binary parses, initializes MPI and calls
//! [`run`]; an error goes back to it, which prints it once and ends the job.

use crate::case::Case;
use crate::driver::{init, OutputReport, RunLimits};
use crate::parallel::run::{Callbacks, Start};
use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use mpi::traits::*;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(Parser)]
#[command(
    name = "sph-solve",
    version,
    about = "Weakly compressible multiphase SPH solver"
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Fill the case's regions with particles and write the initial state as Step#0, streamed
    /// in blocks of lattice slabs (memory of one block and its halo, whatever the case's size).
    Init {
        case: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// Replace the case's output already in --out (refused without it).
        #[arg(long)]
        overwrite: bool,
        /// Particles per block of slabs (at least one slab); memory is proportional to a block
        /// and its halo.
        #[arg(long, default_value_t = crate::streamed_init::DEFAULT_BLOCK_PARTICLES, value_parser = sph_cli::positive::<usize>)]
        block_particles: usize,
    },
    /// Run a case (or continue a run with --restart DIR --from-step N).
    Run {
        /// The case file (optional with --restart: the series stores its case).
        case: Option<PathBuf>,
        /// Output directory (with --restart: continue into this new directory, e.g. on another
        /// rank count; its series is numbered from Step#0, the state it starts from).
        #[arg(long, required_unless_present = "restart")]
        out: Option<PathBuf>,
        /// Number of steps to take (default: up to the end time).
        #[arg(long, value_parser = sph_cli::positive::<u64>)]
        steps: Option<u64>,
        /// Simulated time to stop at, a finite number > 0 like the case's `time.end_time`
        /// (default: the case's end_time).
        #[arg(long, value_parser = sph_cli::positive_finite)]
        end_time: Option<f64>,
        /// Output directory of the run to continue.
        #[arg(long, requires = "from_step")]
        restart: Option<PathBuf>,
        /// Output step index to continue from.
        #[arg(long, requires = "restart")]
        from_step: Option<u64>,
        /// Replace the case's output already in --out (refused without it).
        #[arg(long)]
        overwrite: bool,
        /// Threads per rank for the pair build and the force pass (default: RAYON_NUM_THREADS,
        /// else the node's cores shared among the job's ranks on it). Results are bitwise the
        /// same on any number of threads.
        #[arg(long, value_parser = sph_cli::positive::<usize>)]
        threads: Option<usize>,
    },
    /// Split a stored step into the per-rank pieces of a run on --ranks ranks (the solver's own
    /// decomposition; streamed), with their manifest: `run --restart OUT --from-step STEP`
    /// starts from them, `h5part merge` recombines them.
    Decompose {
        /// A series file (e.g. the Step#0 that `sph-solve init` writes).
        input: PathBuf,
        #[arg(long, value_parser = sph_cli::positive::<usize>)]
        ranks: usize,
        #[arg(long)]
        out: PathBuf,
        /// The output step to split.
        #[arg(long, default_value_t = 0)]
        step: u64,
        /// Pieces open (and written) at a time; each group of pieces is one pass over the input.
        #[arg(long, default_value_t = sph_h5part::DEFAULT_MAX_OPEN, value_parser = sph_cli::positive::<usize>)]
        max_open: usize,
        /// Rows read at a time (memory is proportional to it).
        #[arg(long, default_value_t = sph_h5part::DEFAULT_READ_CHUNK, value_parser = sph_cli::positive::<usize>)]
        chunk: usize,
        /// Replace the case's output already in --out (refused without it).
        #[arg(long)]
        overwrite: bool,
    },
    /// Extrude a 2D output step into a 3D slab periodic in z (layers dx apart, fresh ids).
    Extrude {
        /// The 2D series.
        input: PathBuf,
        /// Output step index to extrude.
        #[arg(long)]
        step: u64,
        /// Slab depth (a multiple of the case's dx).
        #[arg(long, value_parser = sph_cli::positive_finite)]
        depth: f64,
        /// The 3D file to write (one step, index 0).
        #[arg(long)]
        out: PathBuf,
        /// Particles per streamed chunk.
        #[arg(long, default_value_t = 65536, value_parser = sph_cli::positive::<usize>)]
        chunk: usize,
    },
}

fn load(path: impl AsRef<std::path::Path>) -> Result<Case> {
    Ok(Case::load(path.as_ref())?)
}

/// A usage error when `dir` already holds output of case `name` and `overwrite` is not set:
/// an earlier run's series is never replaced by accident.
fn refuse_old_output(dir: &std::path::Path, name: &str, overwrite: bool) -> Result<()> {
    let old = crate::parallel::pieces::old_output(dir, name)?;
    if overwrite || old.is_empty() {
        return Ok(());
    }
    Err(sph_cli::usage(format!(
        "{} already holds output of case {name} ({}): pass --overwrite to replace it, or choose another --out",
        dir.display(),
        sph_cli::path_list(&old)
    )))
}

/// The threads of this rank's rayon pool: `requested`, else `RAYON_NUM_THREADS` (rayon's own
/// default), else the node's cores divided among the ranks of `world` on it (rounded down, at
/// least one), so that a job of one rank per core runs one thread per rank.
fn set_threads(requested: Option<usize>, world: &mpi::topology::SimpleCommunicator) -> Result<()> {
    let node_ranks = world.split_shared(world.rank()).size().max(1) as usize;
    let threads = match requested {
        Some(n) => n,
        None if std::env::var_os("RAYON_NUM_THREADS").is_some() => return Ok(()),
        None => {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            (cores / node_ranks).max(1)
        }
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
        .context("cannot start the threads of the run")?;
    Ok(())
}

/// Run one command on the ranks of `world` (a singleton without mpirun); the exit code of a
/// run that a signal stopped is the shell's for that signal (130 for SIGINT, 143 for SIGTERM).
pub fn run(cli: Cli, world: &mpi::topology::SimpleCommunicator) -> Result<ExitCode> {
    let root = world.rank() == 0;
    // Commands other than `run` are serial: under mpirun, rank 0 does them.
    if !matches!(cli.command, Command::Run { .. }) && !root {
        return Ok(ExitCode::SUCCESS);
    }
    match cli.command {
        Command::Init {
            case,
            out,
            overwrite,
            block_particles,
        } => {
            let case = load(&case)?;
            refuse_old_output(&out, &case.name, overwrite)?;
            let series = init(&case, &out, block_particles).context("initialization failed")?;
            println!("wrote {}", series.display());
        }
        Command::Run {
            case,
            out,
            steps,
            end_time,
            restart,
            from_step,
            overwrite,
            threads,
        } => {
            set_threads(threads, world)?;
            let case = case.as_ref().map(load).transpose()?;
            let start = match (&restart, from_step) {
                (Some(dir), Some(n)) => Start::Restart {
                    dir,
                    from_step: n,
                    case: case.as_ref(),
                    out_dir: out.as_deref(),
                },
                _ => Start::Fresh {
                    case: case
                        .as_ref()
                        .context("a case file is needed without --restart")?,
                    out_dir: out.as_ref().context("--out is needed without --restart")?,
                },
            };
            // Rank 0 looks before any rank writes, and every rank follows its verdict.
            let mut refused = 0u8;
            if let (true, Some(dir)) = (root, start.new_output_dir()) {
                let name = start.case()?.name;
                if let Err(e) = refuse_old_output(dir, &name, overwrite) {
                    if world.size() == 1 {
                        return Err(e);
                    }
                    eprintln!("sph-solve: error: {}", sph_cli::one_line(&e));
                    refused = 1;
                }
            }
            world.process_at_rank(0).broadcast_into(&mut refused);
            if refused != 0 {
                return Ok(ExitCode::from(sph_cli::EXIT_USAGE));
            }
            let termination =
                sph_cli::Termination::catch().context("cannot catch SIGINT and SIGTERM")?;
            let limits = RunLimits {
                steps,
                end_time,
                termination: Some(termination),
            };
            let bar = if root && std::io::stderr().is_terminal() {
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
            let lines = std::cell::RefCell::new(sph_cli::lines::Lines::stdout());
            let mut on_output = |r: &OutputReport| match &bar {
                Some(b) => b.println(r.to_string()),
                None => lines.borrow_mut().line(r.to_string()),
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
            let mut on_log = |line: &str| match &bar {
                Some(b) => b.println(line),
                None => lines.borrow_mut().line(line),
            };
            let callbacks = Callbacks {
                on_output: &mut on_output,
                on_step: &mut on_step,
                on_log: &mut on_log,
            };
            let summary =
                crate::parallel::run::run(world, start, limits, callbacks).context("run failed")?;
            if let Some(b) = &bar {
                b.finish_and_clear();
            }
            let mut lines = lines.into_inner();
            if let Some(signal) = summary.interrupted {
                if root {
                    let last = summary.outputs.last().map_or(0, |r| r.index);
                    let dir = summary.series.parent().unwrap_or(std::path::Path::new("."));
                    lines.line(format!(
                        "stopped by {} after {} steps: output step {last} and the restart data are in {}; continue with --restart {} --from-step {last}",
                        sph_cli::Termination::name(signal),
                        summary.steps,
                        summary.series.display(),
                        dir.display()
                    ));
                }
                // A reader that stopped reading (mpirun ending the job) gets a second.
                lines.finish(Duration::from_secs(1));
                return Ok(ExitCode::from(sph_cli::Termination::exit_code(signal)));
            }
            if root {
                lines.line(format!(
                    "done: {} steps in {:.1} s, output {}",
                    summary.steps,
                    summary.wall_seconds,
                    summary.series.display()
                ));
            }
            lines.finish(Duration::from_secs(60));
        }
        Command::Decompose {
            input,
            ranks,
            out,
            step,
            max_open,
            chunk,
            overwrite,
        } => {
            let case = crate::io::restart::stored_case(&input)?;
            refuse_old_output(&out, &case.name, overwrite)?;
            let streaming = crate::parallel::decompose::Streaming { chunk, max_open };
            let d = crate::parallel::decompose::decompose(&input, step, ranks, &out, streaming)
                .with_context(|| format!("decomposition of {} failed", input.display()))?;
            let (min, max) = (
                d.counts.iter().min().copied().unwrap_or(0),
                d.counts.iter().max().copied().unwrap_or(0),
            );
            println!(
                "wrote {}: {ranks} pieces, process grid {:?}, {min} to {max} particles a piece",
                d.manifest.display(),
                d.dims
            );
        }
        Command::Extrude {
            input,
            step,
            depth,
            out,
            chunk,
        } => {
            let e = crate::io::extrude::extrude(&input, step, depth, &out, chunk)
                .with_context(|| format!("extrusion of {} failed", input.display()))?;
            println!(
                "wrote {}: {} particles × {} layers, mass {:.12e} (2D {:.12e} per unit depth)",
                out.display(),
                e.particles_2d,
                e.layers,
                e.mass_3d,
                e.mass_2d
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    /// Arbitrary command lines parse, or fail with clap's exit code 0 or 2, without a panic.
    #[test]
    fn arbitrary_command_lines_parse_or_fail_as_usage() {
        sph_cli::argv::check_parser::<super::Cli>(20_000, 0x5eed);
    }
}
