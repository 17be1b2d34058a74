//! The MPI benchmark: `sph-solve bench --mpi` times the 2D benchmark box (`bench.rs`, periodic,
//! random velocities, Wendland) on the ranks of the current job; `sph-solve bench --mpi-scaling`
//! runs that under `mpirun -n k --oversubscribe` for the strong-scaling (1, 2 ranks) and
//! weak-scaling (1, 2, 4, 8 ranks, fixed particles per rank) series and prints the tables.
//!
//! The one-rank time is the serial solver without any MPI call, so the efficiency
//! t₁ / (n·tₙ) charges the parallel layer with all of its cost. The communication share is the
//! time inside MPI calls (including the waiting for slower ranks) over the wall time of the
//! timed steps, averaged over ranks and at the worst rank.

use super::run::distributed_simulation;
use crate::bench::{periodic_box_case, CONFIGS};
use crate::case::Case;
use crate::kernel::Wendland;
use crate::sim::Simulation;
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// Figures of one benchmark job.
#[derive(Clone, Debug)]
pub struct JobFigures {
    pub ranks: usize,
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
            "mpi-bench ranks={} grid={:?} particles={} steps={} ms_per_step={:.3} comm_share_mean={:.4} comm_share_max={:.4} imbalance={:.4}",
            self.ranks,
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

/// Time `steps` steps of the `side`² box on the ranks of `world` (a collective call; the
/// figures are the same on every rank).
pub fn bench_job(
    world: &SimpleCommunicator,
    side: usize,
    steps: u64,
) -> Result<JobFigures, Box<dyn std::error::Error>> {
    let text = periodic_box_case(2, side, &CONFIGS[0]);
    let case = Case::parse(&text, Path::new("(benchmark case)"))?;
    let blow = |e: crate::sim::BlowUp| case.invalid("bench", e.to_string());
    let size = world.size() as usize;
    let mut sim: Simulation<2, Wendland> = if size == 1 {
        crate::driver::simulation_from_case(&case, None)?
    } else {
        distributed_simulation(world, &case, None).map_err(|e| e.to_string())?
    };
    sim.initialize().map_err(blow)?;
    for _ in 0..2 {
        sim.step().map_err(blow)?;
    }
    if let Some(ex) = &sim.par {
        ex.comm_seconds.set(0.0);
    }
    world.barrier();
    let t0 = Instant::now();
    for _ in 0..steps {
        sim.step().map_err(blow)?;
    }
    world.barrier();
    let wall = t0.elapsed().as_secs_f64();
    let comm = sim.par.as_ref().map_or(0.0, |ex| ex.comm_seconds.get()) / wall;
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
        process_grid: sim
            .par
            .as_ref()
            .map_or(vec![1, 1], |ex| ex.decomp.dims.to_vec()),
        particles: counts.iter().sum::<u64>() as usize,
        steps,
        seconds_per_step: wall_max / steps as f64,
        comm_share_mean: sum / size as f64,
        comm_share_max: max,
        imbalance: super::Decomposition::<2>::imbalance(&counts),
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

/// Run `exe bench --mpi` under `mpirun -n ranks --oversubscribe`.
pub fn spawn_job(
    exe: &Path,
    ranks: usize,
    side: usize,
    steps: u64,
) -> Result<JobFigures, Box<dyn std::error::Error>> {
    let mut cmd = Command::new("mpirun");
    // This process is an MPI singleton: its OpenMPI/PMIx variables must not leak into the job.
    for (key, _) in std::env::vars() {
        if ["OMPI_", "PMIX_", "OPAL_", "ORTE_"]
            .iter()
            .any(|p| key.starts_with(p))
        {
            cmd.env_remove(key);
        }
    }
    let out = cmd
        .args(["-n", &ranks.to_string(), "--oversubscribe"])
        .arg(exe)
        .args([
            "bench",
            "--mpi",
            "--side",
            &side.to_string(),
            "--steps",
            &steps.to_string(),
        ])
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

/// The strong- and weak-scaling series, printed as tables.
pub fn scaling(
    exe: &Path,
    side: usize,
    weak_side: usize,
    steps: u64,
) -> Result<(), Box<dyn std::error::Error>> {
    println!("strong scaling: {side}x{side} box, {steps} timed steps");
    println!("| ranks | grid | particles | ms/step | efficiency t1/(n tn) | comm share mean | comm share max | imbalance |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut t1 = None;
    for n in [1, 2] {
        let f = spawn_job(exe, n, side, steps)?;
        let t = *t1.get_or_insert(f.seconds_per_step);
        println!(
            "| {} | {:?} | {} | {:.1} | {:.1} % | {:.1} % | {:.1} % | {:.2} % |",
            n,
            f.process_grid,
            f.particles,
            1e3 * f.seconds_per_step,
            100.0 * t / (n as f64 * f.seconds_per_step),
            100.0 * f.comm_share_mean,
            100.0 * f.comm_share_max,
            100.0 * f.imbalance
        );
    }
    println!();
    println!("weak scaling: {weak_side}x{weak_side} particles per rank, {steps} timed steps (2 cores: above 2 ranks oversubscribed)");
    println!("| ranks | grid | particles | ms/step | t1/tn | comm share mean | comm share max |");
    println!("|---|---|---|---|---|---|---|");
    let mut t1 = None;
    for n in [1usize, 2, 4, 8] {
        let s = ((n * weak_side * weak_side) as f64).sqrt().round() as usize;
        let f = spawn_job(exe, n, s, steps)?;
        let t = *t1.get_or_insert(f.seconds_per_step);
        println!(
            "| {} | {:?} | {} | {:.1} | {:.3} | {:.1} % | {:.1} % |",
            n,
            f.process_grid,
            f.particles,
            1e3 * f.seconds_per_step,
            t / f.seconds_per_step,
            100.0 * f.comm_share_mean,
            100.0 * f.comm_share_max
        );
    }
    Ok(())
}
