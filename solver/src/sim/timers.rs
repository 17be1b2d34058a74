//! Wall-clock time per phase of the step, for the log and the benchmark breakdown.

use std::time::{Duration, Instant};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Kicks, drift, periodic wrap and the escape check.
    Integrate,
    /// Compaction into cell order.
    Compact,
    /// Ghosts, cell list, role flags.
    CellList,
    /// Pair-list construction.
    Pairs,
    /// Number density and equation of state.
    Density,
    /// Generalized wall boundary condition.
    Walls,
    /// Momentum equation (pressure and viscous pair terms, gravity).
    Forces,
    /// Surface tension: colour gradients, normals, curvature, CSF force.
    SurfaceTension,
    /// Particle shifting.
    Shifting,
}

impl Phase {
    pub const ALL: [Phase; 9] = [
        Phase::Integrate,
        Phase::Compact,
        Phase::CellList,
        Phase::Pairs,
        Phase::Density,
        Phase::Walls,
        Phase::Forces,
        Phase::SurfaceTension,
        Phase::Shifting,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Phase::Integrate => "integrate",
            Phase::Compact => "compact-sort",
            Phase::CellList => "ghosts-cells",
            Phase::Pairs => "pairs",
            Phase::Density => "density-eos",
            Phase::Walls => "walls",
            Phase::Forces => "forces",
            Phase::SurfaceTension => "surface-tension",
            Phase::Shifting => "shifting",
        }
    }
}

#[derive(Clone, Debug, Default)]
pub struct Timers {
    totals: [Duration; Phase::ALL.len()],
}

impl Timers {
    pub fn start(&self) -> Instant {
        Instant::now()
    }

    pub fn stop(&mut self, phase: Phase, start: Instant) {
        self.totals[phase as usize] += start.elapsed();
    }

    pub fn get(&self, phase: Phase) -> Duration {
        self.totals[phase as usize]
    }

    pub fn total(&self) -> Duration {
        self.totals.iter().sum()
    }

    pub fn reset(&mut self) {
        self.totals = Default::default();
    }
}
