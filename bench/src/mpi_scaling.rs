//! The MPI benchmark. `sph-bench solver --mpi` times one job on the ranks of the current
//! `mpirun`: the 2D benchmark box ([`periodic_box_case`], periodic, random velocities,
//! Wendland) or a case file (`--case`, e.g. the 2D atomizer), with the halo overlapped or
//! (`--blocking`) received before the interior work. `sph-bench mpi-scaling` spawns those jobs
//! under `mpirun -n k --oversubscribe`, `--repeat` times, alternating blocking and overlapped
//! jobs so a noisy machine disturbs both alike, and prints every job and the medians:
//! - strong scaling: the box (or `--case`) on 1 and 2 ranks, efficiency t₁ / (n·tₙ) with the
//!   t₁ of the same repetition;
//! - weak scaling: `--weak-side`² particles per rank on 1, 2, 4 and 8 ranks (above 2
//!   oversubscribed on this 2-core machine, which exposes the communication cost), t₁ / tₙ.
//!
//! The one-rank time is the serial solver without any MPI call, so the efficiency charges the
//! parallel layer with all of its cost. The communication share is the time inside MPI calls
//! (including the waiting for slower ranks, not the overlapped interior work) over the wall
//! time of the timed steps, averaged over ranks and at the worst rank.

use crate::solver::{periodic_box_case, CONFIGS};
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use sph_solver::case::Case;
use sph_solver::dispatch::{with_dimension_and_kernel, Typed};
use sph_solver::driver::simulation_from_case;
use sph_solver::kernel::Kernel;
use sph_solver::parallel::run::distributed_simulation;
use sph_solver::parallel::Decomposition;
use sph_solver::sim::{BlowUp, Simulation};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Figures of one benchmark job.
#[derive(Clone, Debug)]
pub struct JobFigures {
    pub ranks: usize,
    pub overlap: bool,
    pub process_grid: Vec<usize>,
    pub particles: usize,
    pub steps: u64,
    pub seconds_per_step: f64,
    pub comm_share_mean: f64,
    pub comm_share_max: f64,
    pub imbalance: f64,
}

impl std::fmt::Display for JobFigures {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "mpi-bench ranks={} overlap={} grid={:?} particles={} steps={} ms_per_step={:.3} comm_share_mean={:.4} comm_share_max={:.4} imbalance={:.4}",
            self.ranks,
            self.overlap,
            self.process_grid,
            self.particles,
            self.steps,
            1e3 * self.seconds_per_step,
            self.comm_share_mean,
            self.comm_share_max,
            self.imbalance
        )
    }
}

/// What a benchmark job runs.
#[derive(Clone, Debug)]
pub enum Workload {
    /// The 2D benchmark box of `side`² particles.
    Box { side: usize },
    /// A case file.
    Case(PathBuf),
}

impl Workload {
    fn args(&self) -> Vec<String> {
        match self {
            Workload::Box { side } => vec!["--side".into(), side.to_string()],
            Workload::Case(p) => vec!["--case".into(), p.display().to_string()],
        }
    }

    fn describe(&self) -> String {
        match self {
            Workload::Box { side } => format!("{side}x{side} periodic box"),
            Workload::Case(p) => format!("case {}", p.display()),
        }
    }
}

/// Time `steps` steps (after 2 untimed ones) of `what` on the ranks of `world`, with the halo
/// overlapped or not (a collective call; the figures are the same on every rank).
pub fn bench_job(
    world: &SimpleCommunicator,
    what: &Workload,
    steps: u64,
    overlap: bool,
) -> Result<JobFigures, Box<dyn std::error::Error>> {
    let mut case = match what {
        Workload::Box { side } => Case::parse(
            &periodic_box_case(2, *side, &CONFIGS[0]),
            Path::new("(benchmark case)"),
        )?,
        Workload::Case(path) => Case::load(path)?,
    };
    case.parallel.overlap = overlap;
    struct Timed<'a>(&'a SimpleCommunicator, &'a Case, u64);
    impl Typed for Timed<'_> {
        type Output = Result<JobFigures, Box<dyn std::error::Error>>;
        fn call<const D: usize, K: Kernel<D>>(self) -> Self::Output {
            timed::<D, K>(self.0, self.1, self.2)
        }
    }
    with_dimension_and_kernel(case.dimension, case.kernel, Timed(world, &case, steps))
}

fn timed<const D: usize, K: Kernel<D>>(
    world: &SimpleCommunicator,
    case: &Case,
    steps: u64,
) -> Result<JobFigures, Box<dyn std::error::Error>> {
    let blow = |e: BlowUp| case.invalid("bench", e.to_string());
    let size = world.size() as usize;
    let mut sim: Simulation<D, K> = if size == 1 {
        simulation_from_case(case, None)?
    } else {
        distributed_simulation(world, case, None).map_err(|e| e.to_string())?
    };
    sim.initialize().map_err(blow)?;
    for _ in 0..2 {
        sim.step().map_err(blow)?;
    }
    sim.comm().reset_comm_seconds();
    world.barrier();
    let t0 = Instant::now();
    for _ in 0..steps {
        sim.step().map_err(blow)?;
    }
    world.barrier();
    let wall = t0.elapsed().as_secs_f64();
    let comm = sim.comm().comm_seconds() / wall;
    let (mut sum, mut max) = (0.0, 0.0);
    world.all_reduce_into(&comm, &mut sum, SystemOperation::sum());
    world.all_reduce_into(&comm, &mut max, SystemOperation::max());
    let n = sim.parts.n_real as u64;
    let mut counts = vec![0u64; size];
    world.all_gather_into(&n, &mut counts[..]);
    let mut wall_max = 0.0;
    world.all_reduce_into(&wall, &mut wall_max, SystemOperation::max());
    Ok(JobFigures {
        ranks: size,
        overlap: case.parallel.overlap,
        process_grid: sim.comm().process_grid().to_vec(),
        particles: counts.iter().sum::<u64>() as usize,
        steps,
        seconds_per_step: wall_max / steps as f64,
        comm_share_mean: sum / size as f64,
        comm_share_max: max,
        imbalance: Decomposition::<D>::imbalance(&counts),
    })
}

fn parse(line: &str) -> Option<JobFigures> {
    let rest = line.strip_prefix("mpi-bench ")?;
    let get = |key: &str| -> Option<&str> {
        rest.split_whitespace()
            .find_map(|kv| kv.strip_prefix(key)?.strip_prefix('='))
    };
    let grid_start = rest.find("grid=[")? + 6;
    let grid_end = grid_start + rest[grid_start..].find(']')?;
    Some(JobFigures {
        ranks: get("ranks")?.parse().ok()?,
        overlap: get("overlap")?.parse().ok()?,
        process_grid: rest[grid_start..grid_end]
            .split(", ")
            .filter_map(|v| v.parse().ok())
            .collect(),
        particles: get("particles")?.parse().ok()?,
        steps: get("steps")?.parse().ok()?,
        seconds_per_step: get("ms_per_step")?.parse::<f64>().ok()? * 1e-3,
        comm_share_mean: get("comm_share_mean")?.parse().ok()?,
        comm_share_max: get("comm_share_max")?.parse().ok()?,
        imbalance: get("imbalance")?.parse().ok()?,
    })
}

/// Run `exe solver --mpi` under `mpirun -n ranks --oversubscribe`.
pub fn spawn_job(
    exe: &Path,
    ranks: usize,
    what: &Workload,
    steps: u64,
    overlap: bool,
) -> Result<JobFigures, Box<dyn std::error::Error>> {
    let mut cmd = Command::new("mpirun");
    // Variables of an MPI job this process may run in must not leak into the spawned job.
    for (key, _) in std::env::vars() {
        if ["OMPI_", "PMIX_", "OPAL_", "ORTE_"]
            .iter()
            .any(|p| key.starts_with(p))
        {
            cmd.env_remove(key);
        }
    }
    cmd.args(["-n", &ranks.to_string(), "--oversubscribe"])
        .arg(exe)
        .args(["solver", "--mpi", "--steps", &steps.to_string()])
        .args(what.args());
    if !overlap {
        cmd.arg("--blocking");
    }
    let out = cmd
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .output()
        .map_err(|e| format!("cannot run mpirun (OpenMPI): {e}"))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        return Err(format!(
            "mpirun -n {ranks} bench failed: {}",
            String::from_utf8_lossy(&out.stderr)
        )
        .into());
    }
    stdout.lines().find_map(parse).ok_or_else(|| {
        format!("no mpi-bench line in the output of mpirun -n {ranks}: {stdout}").into()
    })
}

/// Which series `scaling` runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Series {
    Strong,
    Weak,
    Both,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn mode(overlap: bool) -> &'static str {
    if overlap {
        "overlapped"
    } else {
        "blocking"
    }
}

/// The strong- and/or weak-scaling series, `repeat` times, printed as tables.
pub fn scaling(
    exe: &Path,
    strong: &Workload,
    weak_side: usize,
    steps: u64,
    repeat: usize,
    series: Series,
) -> Result<(), Box<dyn std::error::Error>> {
    if series != Series::Weak {
        println!(
            "strong scaling: {}, {steps} timed steps, {repeat} repetitions",
            strong.describe()
        );
        println!("| rep | ranks | halo | grid | particles | ms/step | efficiency t1/(n tn) | comm share mean | comm share max | imbalance |");
        println!("|---|---|---|---|---|---|---|---|---|---|");
        // Per mode: (efficiency, comm share mean, comm share max) of every repetition.
        let mut figures: [Vec<[f64; 3]>; 2] = [Vec::new(), Vec::new()];
        for rep in 0..repeat {
            let serial = spawn_job(exe, 1, strong, steps, true)?;
            let t1 = serial.seconds_per_step;
            println!(
                "| {rep} | 1 | - | {:?} | {} | {:.1} | 100.0 % | 0.0 % | 0.0 % | 0.00 % |",
                serial.process_grid,
                serial.particles,
                1e3 * t1
            );
            // Alternate which mode goes first, so a drift in the machine's load hits both.
            let order = if rep % 2 == 0 {
                [false, true]
            } else {
                [true, false]
            };
            for overlap in order {
                let f = spawn_job(exe, 2, strong, steps, overlap)?;
                let eff = t1 / (2.0 * f.seconds_per_step);
                println!(
                    "| {rep} | 2 | {} | {:?} | {} | {:.1} | {:.1} % | {:.1} % | {:.1} % | {:.2} % |",
                    mode(overlap),
                    f.process_grid,
                    f.particles,
                    1e3 * f.seconds_per_step,
                    100.0 * eff,
                    100.0 * f.comm_share_mean,
                    100.0 * f.comm_share_max,
                    100.0 * f.imbalance
                );
                figures[overlap as usize].push([eff, f.comm_share_mean, f.comm_share_max]);
            }
        }
        println!();
        println!("medians over {repeat} repetitions (2 ranks):");
        println!("| halo | efficiency | comm share mean | comm share max |");
        println!("|---|---|---|---|");
        for overlap in [false, true] {
            let col = |k: usize| median(figures[overlap as usize].iter().map(|f| f[k]).collect());
            println!(
                "| {} | {:.1} % | {:.1} % | {:.1} % |",
                mode(overlap),
                100.0 * col(0),
                100.0 * col(1),
                100.0 * col(2)
            );
        }
        println!();
    }
    if series != Series::Strong {
        println!("weak scaling: {weak_side}x{weak_side} particles per rank, {steps} timed steps, {repeat} repetitions (2 cores: above 2 ranks oversubscribed)");
        println!("| rep | ranks | halo | grid | particles | ms/step | t1/tn | comm share mean | comm share max |");
        println!("|---|---|---|---|---|---|---|---|---|");
        let ranks = [1usize, 2, 4, 8];
        // Per (mode, rank count): (t1/tn, comm share mean, comm share max) of every repetition.
        let mut figures = vec![vec![Vec::<[f64; 3]>::new(); ranks.len()]; 2];
        for rep in 0..repeat {
            let order = if rep % 2 == 0 {
                [false, true]
            } else {
                [true, false]
            };
            let mut t1 = None;
            for (k, &n) in ranks.iter().enumerate() {
                let side = ((n * weak_side * weak_side) as f64).sqrt().round() as usize;
                let what = Workload::Box { side };
                for overlap in order {
                    if n == 1 && overlap != order[0] {
                        continue;
                    }
                    let f = spawn_job(exe, n, &what, steps, overlap)?;
                    let t = *t1.get_or_insert(f.seconds_per_step);
                    println!(
                        "| {rep} | {n} | {} | {:?} | {} | {:.1} | {:.3} | {:.1} % | {:.1} % |",
                        if n == 1 { "-" } else { mode(overlap) },
                        f.process_grid,
                        f.particles,
                        1e3 * f.seconds_per_step,
                        t / f.seconds_per_step,
                        100.0 * f.comm_share_mean,
                        100.0 * f.comm_share_max
                    );
                    let row = [t / f.seconds_per_step, f.comm_share_mean, f.comm_share_max];
                    for m in [false, true] {
                        if n > 1 && m != overlap {
                            continue;
                        }
                        figures[m as usize][k].push(row);
                    }
                }
            }
        }
        println!();
        println!("medians over {repeat} repetitions:");
        println!("| ranks | halo | t1/tn | comm share mean | comm share max |");
        println!("|---|---|---|---|---|");
        for (k, &n) in ranks.iter().enumerate() {
            for overlap in [false, true] {
                if n == 1 && overlap {
                    continue;
                }
                let f = &figures[overlap as usize][k];
                let col = |c: usize| median(f.iter().map(|r| r[c]).collect());
                println!(
                    "| {n} | {} | {:.3} | {:.1} % | {:.1} % |",
                    if n == 1 { "-" } else { mode(overlap) },
                    col(0),
                    100.0 * col(1),
                    100.0 * col(2)
                );
            }
        }
    }
    Ok(())
}
