//! From a case to a running simulation: dimension and kernel are chosen here, once, and the
//! rest of the run talks to the monomorphized simulation through the [`Solver`] trait.
//! [`run`] is the library entry point of `sph-solve init|run`.

use crate::case::{build_domain, Case, CaseError, KernelChoice, PairsChoice};
use crate::grid::Grid;
use crate::io::output::{open_series, series_path, write_step};
use crate::io::restart::{find_series, read_state, stored_case, RestartError, StoredState};
use crate::io::IoError;
use crate::kernel::{Kernel, Quintic, Wendland};
use crate::math::{from_slice, Real};
use crate::pairs::PairOrder;
use crate::physics::timestep::{Limit, TimeStepFactors};
use crate::physics::PhysicsParams;
use crate::sim::{BlowUp, Integration, Simulation, StepInfo, Switches, Timers};
use sph_h5part::Writer;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, thiserror::Error)]
pub enum SolverError {
    #[error(transparent)]
    Case(#[from] CaseError),
    #[error(transparent)]
    Io(#[from] IoError),
    #[error(transparent)]
    Restart(#[from] RestartError),
    #[error("{blow_up}; {}", match .last_output { Some(i) => format!("the last good output is step {i} in {}", .series.display()), None => "no output was written".to_string() })]
    BlowUp {
        blow_up: Box<BlowUp>,
        last_output: Option<u64>,
        series: PathBuf,
    },
}

/// What a run reports at each output step (the log line).
#[derive(Clone, Debug)]
pub struct OutputReport {
    pub index: u64,
    pub step: u64,
    pub time: Real,
    pub dt: Real,
    /// The criterion that set `dt`.
    pub limit: Limit,
    pub particles: usize,
    pub max_speed: Real,
    pub max_density_error: Real,
    /// Particle-steps per wall-clock second since the previous output.
    pub rate: Real,
    /// Particles that entered through inlets and left through outlets since the run started.
    pub inflow: u64,
    pub outflow: u64,
}

impl std::fmt::Display for OutputReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "output {:>4}  step {:>8}  t {:.6e}  dt {:.3e} ({})  particles {}  max|v| {:.4e}  max density error {:.3}%  {:.3e} particle-steps/s  in {}  out {}",
            self.index,
            self.step,
            self.time,
            self.dt,
            self.limit.name(),
            self.particles,
            self.max_speed,
            100.0 * self.max_density_error,
            self.rate,
            self.inflow,
            self.outflow
        )
    }
}

/// A simulation of any dimension and kernel.
pub trait Solver {
    fn initialize(&mut self) -> Result<(), BlowUp>;
    fn step(&mut self) -> Result<StepInfo, BlowUp>;
    fn time(&self) -> Real;
    fn solver_step(&self) -> u64;
    fn particle_count(&self) -> usize;
    fn max_speed(&self) -> Real;
    fn max_density_error(&self) -> Real;
    fn write(&self, w: &mut Writer, index: u64) -> Result<(), IoError>;
    fn timers(&self) -> &Timers;
    fn timers_mut(&mut self) -> &mut Timers;
    /// Cumulative (in, out) particle counts of the permeable boundaries.
    fn flow_counts(&self) -> (u64, u64);
}

impl<const D: usize, K: Kernel<D>> Solver for Simulation<D, K> {
    fn initialize(&mut self) -> Result<(), BlowUp> {
        Simulation::initialize(self)
    }
    fn step(&mut self) -> Result<StepInfo, BlowUp> {
        Simulation::step(self)
    }
    fn time(&self) -> Real {
        self.time
    }
    fn solver_step(&self) -> u64 {
        self.step
    }
    fn particle_count(&self) -> usize {
        self.parts.n_real
    }
    fn max_speed(&self) -> Real {
        Simulation::max_speed(self)
    }
    fn max_density_error(&self) -> Real {
        Simulation::max_density_error(self)
    }
    fn write(&self, w: &mut Writer, index: u64) -> Result<(), IoError> {
        let flow = self.boundaries.totals(None).attributes();
        write_step(
            w,
            index,
            self.time,
            self.step,
            &self.parts,
            &self.phases,
            &flow,
        )
    }
    fn timers(&self) -> &Timers {
        &self.timers
    }
    fn timers_mut(&mut self) -> &mut Timers {
        &mut self.timers
    }
    fn flow_counts(&self) -> (u64, u64) {
        (self.boundaries.inflow_count, self.boundaries.outflow_count)
    }
}

/// A simulation of `case` in `D` dimensions with kernel `K`, from its initial lattice or from a
/// stored state. A fresh state still needs [`Simulation::initialize`].
pub fn simulation_from_case<const D: usize, K: Kernel<D>>(
    case: &Case,
    stored: Option<StoredState<D>>,
) -> Result<Simulation<D, K>, CaseError> {
    let domain = build_domain::<D>(case)?;
    let kernel = K::new(case.h());
    let periodic = case.periodic_axes();
    let grid = Grid::new(
        from_slice(&case.domain.min),
        from_slice(&case.domain.max),
        std::array::from_fn(|d| periodic[d]),
        kernel.cutoff(),
    );
    let g = case.vector(&case.physics.gravity);
    let b = case.vector(&case.physics.body_force);
    let physics = PhysicsParams {
        body_acceleration: std::array::from_fn(|d| g[d] + b[d]),
        gravity_ramp_time: case.physics.gravity_ramp_time,
        background_pressure: case.physics.background_pressure,
        min_pressure: case.physics.min_pressure,
        wall_volume: 1.0 / crate::case::lattice_sigma::<D>(case),
        gradient_scale: 1.0 / crate::kernel::lattice_gradient_moment::<D, K>(&kernel, case.dx),
        shifting: crate::physics::shifting::Shifting {
            coefficient: case.physics.shifting,
            surface_ratio: case.physics.shifting_surface_ratio,
        },
    };
    let factors = TimeStepFactors {
        cfl: case.time.cfl,
        viscous: case.time.viscous,
        gravity: case.time.gravity,
        surface_tension: case.time.surface_tension,
    };
    let dt_floor = case
        .time
        .dt_floor
        .unwrap_or(1e-3 * factors.cfl * case.h() / domain.phases.max_sound_speed());
    let switches = Switches {
        sorted: case.numerics.sorted,
        pairs: match case.numerics.pairs {
            PairsChoice::CubeCentred => PairOrder::CubeCentred,
            PairsChoice::ParticleCentred => PairOrder::ParticleCentred,
        },
        symmetric: case.numerics.symmetric,
    };
    let (parts, time, step) = match stored {
        Some(s) => (s.particles, s.time, s.solver_step),
        None => (domain.particles, 0.0, 0),
    };
    for (i, &ph) in parts.phase.iter().enumerate() {
        if ph as usize >= domain.phases.phases.len()
            || domain.phases.get(ph).kind == crate::particles::PhaseKind::Unused
        {
            return Err(case.invalid(
                "phase",
                format!(
                    "particle {} has phase {ph}, which the case does not define",
                    parts.particle_id[i]
                ),
            ));
        }
    }
    let surface = crate::physics::surface_tension::SurfaceTension::new(
        &domain.phases,
        crate::case::multiphase::surface_tension_table(case),
        &crate::case::multiphase::contact_angles(case),
    );
    let mut sim = Simulation::new(
        kernel,
        grid,
        domain.phases,
        physics,
        Integration { factors, dt_floor },
        switches,
        parts,
        time,
        step,
    );
    sim.surface = surface;
    sim.boundaries = crate::boundaries::PermeableBoundaries::new(case);
    sim.forcing = case
        .forcing_slots()
        .zip(case.forcing.as_ref())
        .map(|((d, r), f)| {
            let u = case.vector(&f.velocity);
            crate::physics::forcing::Forcing::new(
                d,
                r,
                std::array::from_fn(|k| u[k]),
                f.frame == crate::case::forcing::FrameChoice::Reference,
                f.relaxation_steps,
            )
        });
    Ok(sim)
}

fn boxed<const D: usize, K: Kernel<D>>(
    case: &Case,
    restart: Option<(&Path, u64)>,
) -> Result<Box<dyn Solver>, SolverError> {
    let stored = match restart {
        Some((series, index)) => Some(read_state::<D>(series, index)?),
        None => None,
    };
    Ok(Box::new(simulation_from_case::<D, K>(case, stored)?))
}

/// The solver for `case`, fresh (`restart = None`) or from step `index` of a series.
pub fn make_solver(
    case: &Case,
    restart: Option<(&Path, u64)>,
) -> Result<Box<dyn Solver>, SolverError> {
    match (case.dimension, case.kernel) {
        (2, KernelChoice::Wendland) => boxed::<2, Wendland>(case, restart),
        (2, KernelChoice::Quintic) => boxed::<2, Quintic>(case, restart),
        (3, KernelChoice::Wendland) => boxed::<3, Wendland>(case, restart),
        (_, KernelChoice::Quintic) => boxed::<3, Quintic>(case, restart),
        (_, KernelChoice::Wendland) => boxed::<3, Wendland>(case, restart),
    }
}

/// How far a run goes. With neither limit the case's end time applies.
#[derive(Clone, Copy, Debug, Default)]
pub struct RunLimits {
    /// Steps to take in this invocation.
    pub steps: Option<u64>,
    pub end_time: Option<Real>,
}

/// Where a run starts.
pub enum Start<'a> {
    /// A fresh run of a case into an output directory (an old series of the case there is replaced).
    Fresh { case: &'a Case, out_dir: &'a Path },
    /// Continue the series in `dir` from its output step `from_step` (`case`: override the stored case).
    Restart {
        dir: &'a Path,
        from_step: u64,
        case: Option<&'a Case>,
    },
}

/// Summary of a finished run.
#[derive(Clone, Debug)]
pub struct RunSummary {
    pub series: PathBuf,
    pub outputs: Vec<OutputReport>,
    pub steps: u64,
    pub wall_seconds: Real,
}

/// Write only the initial state (Step#0) of a case (`sph-solve init`).
pub fn init(case: &Case, out_dir: &Path) -> Result<PathBuf, SolverError> {
    let mut solver = make_solver(case, None)?;
    let series = series_path(out_dir, case);
    solver.initialize().map_err(|blow_up| SolverError::BlowUp {
        blow_up: Box::new(blow_up),
        last_output: None,
        series: series.clone(),
    })?;
    remove_old(&series)?;
    let mut w = open_series(out_dir, case, &solver_phases_of(case)?)?;
    solver.write(&mut w, 0)?;
    w.finish().map_err(IoError::from)?;
    Ok(series)
}

fn solver_phases_of(case: &Case) -> Result<crate::particles::PhaseTable, CaseError> {
    Ok(match case.dimension {
        2 => build_domain::<2>(case)?.phases,
        _ => build_domain::<3>(case)?.phases,
    })
}

fn remove_old(series: &Path) -> Result<(), IoError> {
    if series.exists() {
        std::fs::remove_file(series).map_err(|source| IoError::Directory {
            path: series.to_path_buf(),
            source,
        })?;
    }
    Ok(())
}

/// Run a case (`sph-solve run`), calling `on_output` after each output step and `on_step` after
/// every step (progress display).
pub fn run(
    start: Start<'_>,
    limits: RunLimits,
    on_output: &mut dyn FnMut(&OutputReport),
    on_step: &mut dyn FnMut(Real, u64),
) -> Result<RunSummary, SolverError> {
    let (case, series, mut solver, mut index, mut writer);
    match start {
        Start::Fresh { case: c, out_dir } => {
            case = c.clone();
            series = series_path(out_dir, &case);
            solver = make_solver(&case, None)?;
            solver.initialize().map_err(|blow_up| SolverError::BlowUp {
                blow_up: Box::new(blow_up),
                last_output: None,
                series: series.clone(),
            })?;
            remove_old(&series)?;
            writer = open_series(out_dir, &case, &solver_phases_of(&case)?)?;
            index = 0;
            solver.write(&mut writer, index)?;
        }
        Start::Restart {
            dir,
            from_step,
            case: over,
        } => {
            series = find_series(dir)?;
            case = match over {
                Some(c) => c.clone(),
                None => stored_case(&series)?,
            };
            solver = make_solver(&case, Some((&series, from_step)))?;
            writer = Writer::open_series(&series, Default::default()).map_err(IoError::from)?;
            writer
                .remove_steps_after(from_step)
                .map_err(IoError::from)?;
            index = from_step;
        }
    }
    let interval = case.time.output_interval;
    let next_after = |t: Real| ((t / interval).floor() + 1.0) * interval;
    let mut next_output = next_after(solver.time());
    let end_time = match (limits.steps, limits.end_time) {
        (_, Some(t)) => t,
        (Some(_), None) => Real::INFINITY,
        (None, None) => case.time.end_time,
    };
    let stop_step = limits.steps.map(|n| solver.solver_step() + n);
    let started = Instant::now();
    let first_step = solver.solver_step();
    let mut last_written_step = solver.solver_step();
    let mut mark = (Instant::now(), solver.solver_step());
    let mut outputs = Vec::new();
    let mut last_dt = 0.0;
    loop {
        let done_steps = stop_step.is_some_and(|s| solver.solver_step() >= s);
        if done_steps || solver.time() >= end_time {
            break;
        }
        let info = solver.step().map_err(|blow_up| SolverError::BlowUp {
            blow_up: Box::new(blow_up),
            last_output: Some(index),
            series: series.clone(),
        })?;
        last_dt = info.dt;
        on_step(solver.time(), solver.solver_step());
        let finishing =
            stop_step.is_some_and(|s| solver.solver_step() >= s) || solver.time() >= end_time;
        if solver.time() >= next_output || finishing {
            index += 1;
            solver.write(&mut writer, index)?;
            last_written_step = solver.solver_step();
            next_output = next_after(solver.time());
            let elapsed = mark.0.elapsed().as_secs_f64().max(1e-9);
            let report = OutputReport {
                index,
                step: solver.solver_step(),
                time: solver.time(),
                dt: info.dt,
                limit: info.limit,
                particles: solver.particle_count(),
                max_speed: solver.max_speed(),
                max_density_error: solver.max_density_error(),
                rate: (solver.solver_step() - mark.1) as Real * solver.particle_count() as Real
                    / elapsed,
                inflow: solver.flow_counts().0,
                outflow: solver.flow_counts().1,
            };
            mark = (Instant::now(), solver.solver_step());
            on_output(&report);
            outputs.push(report);
        }
    }
    debug_assert!(last_written_step == solver.solver_step() || last_dt == 0.0);
    writer.finish().map_err(IoError::from)?;
    Ok(RunSummary {
        series,
        outputs,
        steps: solver.solver_step() - first_step,
        wall_seconds: started.elapsed().as_secs_f64(),
    })
}
