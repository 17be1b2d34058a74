//! From a case to a running simulation, and the time loop of every run: [`simulation_from_case`]
//! builds the typed [`Simulation`] of a case (dimension and kernel chosen once, in
//! [`crate::dispatch`]); [`time_loop`] steps it and writes its output through a [`StepOutput`]
//! (the serial series here, the pieces of [`crate::parallel::run`]). [`init`] and [`run`] are
//! the serial entry points of `sph-solve init|run`.

use crate::case::{build_domain, case_phases, Case, CaseError, PairsChoice};
use crate::dispatch::{with_dimension_and_kernel, Typed};
use crate::grid::Grid;
use crate::io::output::{open_series, series_path, write_step, writer_options};
use crate::io::restart::{find_series, read_state, stored_case, RestartError, StoredState};
use crate::io::IoError;
use crate::kernel::Kernel;
use crate::math::{from_slice, Real};
use crate::pairs::PairOrder;
use crate::particles::PhaseTable;
use crate::physics::open_boundaries::FlowTotals;
use crate::physics::timestep::{Limit, TimeStepFactors};
use crate::physics::PhysicsParams;
use crate::sim::{BlowUp, Integration, Simulation, Switches};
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

/// A simulation of `case` in `D` dimensions with kernel `K`, from its initial lattice or from a
/// stored state (whose phase table comes from a pass over the lattice that keeps no particle).
/// A fresh state still needs [`Simulation::initialize`].
pub fn simulation_from_case<const D: usize, K: Kernel<D>>(
    case: &Case,
    stored: Option<StoredState<D>>,
) -> Result<Simulation<D, K>, CaseError> {
    let (phases, state) = match stored {
        Some(s) => (case_phases::<D>(case)?, s),
        None => {
            let domain = build_domain::<D>(case)?;
            let state = StoredState {
                particles: domain.particles,
                time: 0.0,
                solver_step: 0,
            };
            (domain.phases, state)
        }
    };
    simulation_from_state(case, phases, state)
}

/// A simulation of `case` from particles and the case's phase table (with derived sound
/// speeds): a stored state, one rank's share of the lattice, one window of it.
pub fn simulation_from_state<const D: usize, K: Kernel<D>>(
    case: &Case,
    phases: PhaseTable,
    state: StoredState<D>,
) -> Result<Simulation<D, K>, CaseError> {
    let kernel = K::new(case.h());
    let grid = case_grid::<D>(case, kernel.cutoff());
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
        .unwrap_or(1e-3 * factors.cfl * case.h() / phases.max_sound_speed());
    let switches = Switches {
        sorted: case.numerics.sorted,
        pairs: match case.numerics.pairs {
            PairsChoice::CubeCentred => PairOrder::CubeCentred,
            PairsChoice::ParticleCentred => PairOrder::ParticleCentred,
            PairsChoice::CellPairs => PairOrder::CellPairs,
        },
        symmetric: case.numerics.symmetric,
        precision: case.numerics.precision,
    };
    let (parts, time, step) = (state.particles, state.time, state.solver_step);
    for (i, &ph) in parts.phase.iter().enumerate() {
        if ph as usize >= phases.phases.len()
            || phases.get(ph).kind == crate::particles::PhaseKind::Unused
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
        &phases,
        crate::case::multiphase::surface_tension_table(case),
        &crate::case::multiphase::contact_angles(case),
    );
    let mut sim = Simulation::new(
        kernel,
        grid,
        phases,
        physics,
        Integration { factors, dt_floor },
        switches,
        parts,
        time,
        step,
    );
    sim.surface = surface;
    sim.boundaries = crate::physics::open_boundaries::PermeableBoundaries::new(case);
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

/// The case's search grid over its whole domain.
pub fn case_grid<const D: usize>(case: &Case, cutoff: Real) -> Grid<D> {
    let periodic = case.periodic_axes();
    Grid::new(
        from_slice(&case.domain.min),
        from_slice(&case.domain.max),
        std::array::from_fn(|d| periodic[d]),
        cutoff,
    )
}

/// How far a run goes. With neither limit the case's end time applies.
#[derive(Clone, Default)]
pub struct RunLimits {
    /// Steps to take in this invocation.
    pub steps: Option<u64>,
    pub end_time: Option<Real>,
    /// SIGINT/SIGTERM: when one arrives, the run finishes the step it is taking, writes it as
    /// an output step and ends ([`RunSummary::interrupted`]).
    pub termination: Option<sph_cli::Termination>,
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
    /// The signal that stopped the run early, if one did.
    pub interrupted: Option<i32>,
}

/// Callbacks of a run (called on rank 0 only).
pub struct Callbacks<'a> {
    pub on_output: &'a mut dyn FnMut(&OutputReport),
    pub on_step: &'a mut dyn FnMut(Real, u64),
    /// Log lines of the parallel machinery (re-balancing).
    pub on_log: &'a mut dyn FnMut(&str),
}

/// Where a run's output steps go: the serial series ([`Writer`]) or the pieces of a parallel
/// run ([`crate::parallel::pieces`]).
pub trait StepOutput<const D: usize> {
    /// Write the state of `sim` as output step `index` (a collective call in a parallel run);
    /// returns the inflow/outflow totals it stored.
    fn write<K: Kernel<D>>(
        &mut self,
        index: u64,
        sim: &Simulation<D, K>,
    ) -> Result<FlowTotals, IoError>;
    /// Close the series (a collective call in a parallel run).
    fn finish(self) -> Result<(), IoError>;
}

impl<const D: usize> StepOutput<D> for Writer {
    fn write<K: Kernel<D>>(
        &mut self,
        index: u64,
        sim: &Simulation<D, K>,
    ) -> Result<FlowTotals, IoError> {
        let flow = sim.boundaries.totals(sim.reduce());
        write_step(
            self,
            index,
            sim.time,
            sim.step,
            &sim.parts,
            &sim.phases,
            &flow.attributes(),
        )?;
        Ok(flow)
    }

    fn finish(self) -> Result<(), IoError> {
        Writer::finish(self).map_err(IoError::from)
    }
}

/// The time loop of every run, serial or parallel: step until the limits, write an output step
/// at every output interval and at the end (numbered on from `index`, the step the state
/// came from), report each on rank 0 (`root`).
pub fn time_loop<const D: usize, K: Kernel<D>>(
    sim: &mut Simulation<D, K>,
    mut output: impl StepOutput<D>,
    mut index: u64,
    case: &Case,
    limits: RunLimits,
    series: PathBuf,
    root: bool,
    cb: Callbacks<'_>,
) -> Result<RunSummary, SolverError> {
    let interval = case.time.output_interval;
    let next_after = |t: Real| ((t / interval).floor() + 1.0) * interval;
    let mut next_output = next_after(sim.time);
    let end_time = match (limits.steps, limits.end_time) {
        (_, Some(t)) => t,
        (Some(_), None) => Real::INFINITY,
        (None, None) => case.time.end_time,
    };
    let stop_step = limits.steps.map(|n| sim.step + n);
    let started = Instant::now();
    let first_step = sim.step;
    let mut mark = (Instant::now(), sim.step);
    let mut outputs = Vec::new();
    let mut interrupted = None;
    loop {
        if stop_step.is_some_and(|s| sim.step >= s) || sim.time >= end_time {
            break;
        }
        let info = sim.step().map_err(|b| SolverError::BlowUp {
            blow_up: Box::new(b),
            last_output: Some(index),
            series: series.clone(),
        })?;
        for e in sim.take_events() {
            if root {
                (cb.on_log)(&e);
            }
        }
        if root {
            (cb.on_step)(sim.time, sim.step);
        }
        // The largest signal number any rank received, so every rank stops after the same step.
        let signal = limits
            .termination
            .as_ref()
            .and_then(|t| t.requested())
            .unwrap_or(0);
        if signal != 0 || limits.termination.is_some() {
            interrupted = Some(sim.reduce().max(Real::from(signal)) as i32).filter(|&s| s != 0);
        }
        let finishing = stop_step.is_some_and(|s| sim.step >= s)
            || sim.time >= end_time
            || interrupted.is_some();
        if sim.time >= next_output || finishing {
            index += 1;
            let flow = output.write(index, sim)?;
            next_output = next_after(sim.time);
            let reduce = sim.reduce();
            let particles = reduce.sum(sim.parts.n_real as Real) as usize;
            let elapsed = mark.0.elapsed().as_secs_f64().max(1e-9);
            let report = OutputReport {
                index,
                step: sim.step,
                time: sim.time,
                dt: info.dt,
                limit: info.limit,
                particles,
                max_speed: reduce.max(sim.max_speed()),
                max_density_error: reduce.max(sim.max_density_error()),
                rate: (sim.step - mark.1) as Real * particles as Real / elapsed,
                inflow: flow.inflow_count,
                outflow: flow.outflow_count,
            };
            mark = (Instant::now(), sim.step);
            if root {
                (cb.on_output)(&report);
            }
            outputs.push(report);
        }
        if interrupted.is_some() {
            break;
        }
    }
    output.finish()?;
    Ok(RunSummary {
        series,
        outputs,
        steps: sim.step - first_step,
        wall_seconds: started.elapsed().as_secs_f64(),
        interrupted,
    })
}

fn blow_up_at_start(series: &Path) -> impl FnOnce(BlowUp) -> SolverError + '_ {
    move |b| SolverError::BlowUp {
        blow_up: Box::new(b),
        last_output: None,
        series: series.to_path_buf(),
    }
}

/// Write only the initial state (Step#0) of a case (`sph-solve init`): streamed block by block
/// ([`crate::streamed_init`]), or in memory for a case with `[forcing]` (whose correction at
/// t = 0 is a mean over the whole domain).
pub fn init(case: &Case, out_dir: &Path, block_particles: usize) -> Result<PathBuf, SolverError> {
    if case.forcing.is_some() {
        return init_in_memory(case, out_dir);
    }
    Ok(crate::streamed_init::init_streamed(case, out_dir, block_particles)?.series)
}

/// Step#0 of a case from the whole lattice in memory, in the cell order of the whole domain.
pub fn init_in_memory(case: &Case, out_dir: &Path) -> Result<PathBuf, SolverError> {
    struct Init<'a>(&'a Case, &'a Path);
    impl Typed for Init<'_> {
        type Output = Result<PathBuf, SolverError>;
        fn call<const D: usize, K: Kernel<D>>(self) -> Self::Output {
            let Init(case, out_dir) = self;
            let mut sim = simulation_from_case::<D, K>(case, None)?;
            let series = series_path(out_dir, case);
            sim.initialize().map_err(blow_up_at_start(&series))?;
            remove_old(&series)?;
            let mut w = open_series(out_dir, case, &sim.phases)?;
            StepOutput::<D>::write(&mut w, 0, &sim)?;
            StepOutput::<D>::finish(w)?;
            Ok(series)
        }
    }
    with_dimension_and_kernel(case.dimension, case.kernel, Init(case, out_dir))
}

pub(crate) fn remove_old(series: &Path) -> Result<(), IoError> {
    sph_h5part::remove_series(series).map_err(|source| IoError::Directory {
        path: series.to_path_buf(),
        source,
    })
}

/// Run a case on one rank (what `sph-solve run` does without MPI peers), calling the
/// callbacks after each output step and after every step.
pub fn run(
    start: Start<'_>,
    limits: RunLimits,
    cb: Callbacks<'_>,
) -> Result<RunSummary, SolverError> {
    let case = match &start {
        Start::Fresh { case, .. } => (*case).clone(),
        Start::Restart { dir, case, .. } => match case {
            Some(c) => (*c).clone(),
            None => stored_case(&find_series(dir)?)?,
        },
    };
    struct Serial<'a, 'c> {
        case: &'a Case,
        start: Start<'a>,
        limits: RunLimits,
        cb: Callbacks<'c>,
    }
    impl Typed for Serial<'_, '_> {
        type Output = Result<RunSummary, SolverError>;
        fn call<const D: usize, K: Kernel<D>>(self) -> Self::Output {
            let case = self.case;
            let (mut sim, writer, index, series) = match self.start {
                Start::Fresh { out_dir, .. } => {
                    let series = series_path(out_dir, case);
                    let mut sim = simulation_from_case::<D, K>(case, None)?;
                    sim.initialize().map_err(blow_up_at_start(&series))?;
                    remove_old(&series)?;
                    let mut w = open_series(out_dir, case, &sim.phases)?;
                    StepOutput::<D>::write(&mut w, 0, &sim)?;
                    (sim, w, 0, series)
                }
                Start::Restart { dir, from_step, .. } => {
                    let series = find_series(dir)?;
                    let stored = read_state::<D>(&series, from_step)?;
                    let sim = simulation_from_case::<D, K>(case, Some(stored))?;
                    let mut w = Writer::open_series(&series, writer_options(case))
                        .map_err(IoError::from)?;
                    w.remove_steps_after(from_step).map_err(IoError::from)?;
                    (sim, w, from_step, series)
                }
            };
            time_loop(
                &mut sim,
                writer,
                index,
                case,
                self.limits,
                series,
                true,
                self.cb,
            )
        }
    }
    with_dimension_and_kernel(
        case.dimension,
        case.kernel,
        Serial {
            case: &case,
            start,
            limits,
            cb,
        },
    )
}
