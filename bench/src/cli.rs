//! The `sph-bench` command line: one subcommand per benchmark, with the flags each benchmark
//! program takes.

use crate::mpi_scaling::{self, Series, Workload};
use crate::{analysis, dam_break, scale, solver, surface};
use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use mpi::traits::*;
use sph_solver::physics::forces::Precision;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "sph-bench",
    version,
    about = "Benchmarks of the SPH atomization suite (print figures)"
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Time the solver on periodic boxes (default configuration and each switch off).
    Solver(SolverArgs),
    /// PySPH's 3D dam break example beside ours, one thread each, and the ratio.
    DamBreak(dam_break::BenchArgs),
    /// Strong (1, 2 ranks) and weak (1, 2, 4, 8 ranks) scaling: spawns mpirun.
    MpiScaling(ScalingArgs),
    /// Benchmark α-shape, iso-surface and smoothing on synthetic clouds (prints figures).
    Surface(surface::BenchArgs),
    /// Benchmark CCL and records against SciPy (a program, prints figures).
    Analysis(analysis::BenchArgs),
    /// One measurement of the analysis benchmark in a fresh process (used by `analysis`).
    #[command(hide = true)]
    AnalysisCase(analysis::CaseArgs),
    /// A synthetic atomizer step written and post-processed by the suite's commands, with
    /// wall time, bytes read and peak memory per stage, against SciPy (a program, prints figures).
    Scale(scale::ScaleArgs),
    /// Write one synthetic atomizer step (f32, x-plane by x-plane) and its droplet table.
    AtomizerStep(scale::WriteArgs),
    /// A droplet table against an atomizer step's truth (used by `scale`).
    #[command(hide = true)]
    ScaleCheck(scale::CheckArgs),
}

#[derive(Args)]
struct SolverArgs {
    /// Smaller boxes and fewer steps (a smoke run, not the reference figures).
    #[arg(long)]
    quick: bool,
    /// Run only these configurations (comma-separated: default, unsorted, particle-centred,
    /// cell-pairs, non-symmetric, quintic, two-phase); the two-phase/default ratio needs both.
    #[arg(long, value_delimiter = ',', value_parser = clap::builder::PossibleValuesParser::new(solver::config_names()))]
    only: Vec<String>,
    /// Run only this dimension's boxes.
    #[arg(long, value_parser = clap::value_parser!(u8).range(2..=3))]
    dim: Option<u8>,
    /// The arithmetic of the pressure and viscous force pass of every line (the cases'
    /// `[numerics] precision`).
    #[arg(long, value_parser = ["f64", "f32"], default_value = "f64")]
    precision: String,
    /// Time the 2D box on the ranks of this job (run under mpirun) and print one line.
    #[arg(long)]
    mpi: bool,
    /// Particles per side of the 2D box (--mpi).
    #[arg(long, default_value_t = 512)]
    side: usize,
    /// Timed steps (--mpi).
    #[arg(long, default_value_t = 20)]
    steps: u64,
    /// Time this case instead of the box (--mpi).
    #[arg(long)]
    case: Option<PathBuf>,
    /// Receive the halo before the interior work instead of overlapping it (--mpi).
    #[arg(long)]
    blocking: bool,
}

#[derive(Args)]
struct ScalingArgs {
    /// Particles per side of the 2D box of the strong series.
    #[arg(long, default_value_t = 512)]
    side: usize,
    /// Particles per side per rank of the weak-scaling series.
    #[arg(long, default_value_t = 256)]
    weak_side: usize,
    /// Timed steps of every job.
    #[arg(long, default_value_t = 20)]
    steps: u64,
    /// Time this case instead of the box in the strong series.
    #[arg(long)]
    case: Option<PathBuf>,
    /// Repetitions of each job (alternating blocking and overlapped halos).
    #[arg(long, default_value_t = 1)]
    repeat: usize,
    /// Which series to run.
    #[arg(long, value_enum, default_value_t = Series::Both)]
    series: Series,
}

fn workload(case: Option<PathBuf>, side: usize) -> Workload {
    match case {
        Some(path) => Workload::Case(path),
        None => Workload::Box { side },
    }
}

/// Run one benchmark program.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Solver(args) if args.mpi => {
            mpi_job(&workload(args.case, args.side), args.steps, !args.blocking)
        }
        Command::Solver(args) => Ok(solver::run_benchmarks(&solver::Selection {
            quick: args.quick,
            only: args.only,
            dimension: args.dim.map(usize::from),
            precision: if args.precision == "f32" {
                Precision::F32
            } else {
                Precision::F64
            },
        })?),
        Command::MpiScaling(args) => {
            let exe = std::env::current_exe().context("locating sph-bench")?;
            let strong = workload(args.case, args.side);
            mpi_scaling::scaling(
                &exe,
                &strong,
                args.weak_side,
                args.steps,
                args.repeat.max(1),
                args.series,
            )
            .map_err(|e| anyhow::anyhow!("{e}"))
        }
        Command::DamBreak(args) => dam_break::run(&args),
        Command::Surface(args) => surface::run(&args),
        Command::Analysis(args) => analysis::run(&args),
        Command::AnalysisCase(args) => analysis::run_case(&args),
        Command::Scale(args) => scale::run(&args),
        Command::AtomizerStep(args) => scale::write(&args),
        Command::ScaleCheck(args) => scale::check(&args),
    }
}

/// One timed job on the ranks of this `mpirun`, its line printed by rank 0. A failing rank of
/// a parallel job prints its error and aborts the job, so no other rank waits forever.
fn mpi_job(what: &Workload, steps: u64, overlap: bool) -> Result<()> {
    let universe = mpi::initialize().context("MPI could not be initialized")?;
    let world = universe.world();
    match mpi_scaling::bench_job(&world, what, steps, overlap) {
        Ok(f) => {
            if world.rank() == 0 {
                println!("{f}");
            }
            Ok(())
        }
        Err(e) if world.size() > 1 => {
            eprintln!("sph-bench: error (rank {}): {e}", world.rank());
            world.abort(1)
        }
        Err(e) => Err(anyhow::anyhow!("{e}")),
    }
}
