//! The MPI layer of the solver (DESIGN.md §4, issue 5): Cartesian domain decomposition
//! ([`decomp`]), migration, halo and ghost refresh ([`exchange`]), parallel output pieces and
//! their manifest ([`pieces`]) and the parallel run loop with restart on any rank count
//! ([`run`]).
//!
//! A [`Simulation`] runs serially unless an [`Exchange`] is attached
//! ([`Simulation::attach_exchange`]); the attached exchange makes its grid the search grid of
//! the rank's sub-domain and hooks these calls into the step:
//! 1. before the compaction: `migrate` — particles that left the sub-domain go to their
//!    owner (and, when the imbalance exceeds `parallel.rebalance_threshold`, the cuts move);
//!    the compaction drops the departed in the gather that sorts the rest into cell order;
//! 2. after the compaction: `add_halo` — ghost copies from the neighbours (shifted across
//!    split periodic axes) appended to the ghost region after the local periodic images of the
//!    owned particles; while they fly the rank builds the pairs and density among what it has
//!    (the interior), then the pairs touching the remote ghosts (the boundary layer,
//!    [`crate::pairs::build_boundary_pairs`]) and their density terms are added;
//! 3. at each ghost refresh: `update_ghosts` — σ, ρ, p, v of remote ghosts by message, then
//!    the local images; the last refresh before the forces (`update_ghosts_overlapped`) flies
//!    while the interior pairs add their forces;
//! 4. in the Δt: `global_max` of the fastest speed, so every rank takes the same Δt;
//! 5. with surface tension, between the normal and the curvature pass: `refresh_normals` —
//!    the unit interface normals of the remote ghosts (the curvature of a particle near a cut
//!    is the divergence of its neighbours' normals).
//!
//! Periodic axes that are not split keep the serial local images (`halo.rs`). A rank that fails
//! stops the job with `MPI_Abort` after printing its message (`sph-solve`'s `main`), so a
//! failure never hangs the other ranks in a collective.
//!
//! Fields a future physics module adds to [`Particles`] must be carried by [`exchange`]'s
//! migration and halo records as they are by the compaction.

pub mod decomp;
pub mod exchange;
pub mod pieces;
pub mod run;
pub mod spec;

pub use decomp::{choose_process_grid, Decomposition};
pub use spec::{OutputSplit, ParallelSpec};

use crate::cells::CellList;
use crate::grid::Grid;
use crate::kernel::Kernel;
use crate::math::Real;
use crate::particles::{Particles, WALL_PHASE};
use crate::sim::Simulation;
use exchange::Buffers;
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::cell::Cell;

/// A decomposition that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum DecompositionError {
    #[error("case file {case}: {problem}")]
    Grid { case: String, problem: String },
}

/// One rank's share of the parallel machinery: communicator, decomposition, buffers, timing.
pub struct Exchange<const D: usize> {
    world: SimpleCommunicator,
    rank: usize,
    pub decomp: Decomposition<D>,
    domain: Grid<D>,
    cutoff: Real,
    threshold: Real,
    interval: u64,
    last_rebalance: u64,
    overlap: bool,
    buffers: Buffers,
    hist: [Vec<u64>; D],
    /// Seconds spent in MPI calls of the step (messages and the waiting they include).
    pub comm_seconds: Cell<f64>,
    /// Re-balancing log lines not yet printed.
    pub events: Vec<String>,
    /// Whether any rank holds wall particles (otherwise the refresh after the wall pass has
    /// nothing to send).
    walls_anywhere: bool,
}

impl<const D: usize> std::fmt::Debug for Exchange<D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Exchange")
            .field("rank", &self.rank)
            .field("decomp", &self.decomp)
            .finish_non_exhaustive()
    }
}

impl<const D: usize> Exchange<D> {
    /// The exchange of `world` for a domain `domain` (the serial grid of the case), with cuts
    /// balanced over the particles the ranks hold now (`parts`, any distribution).
    pub fn new(
        world: SimpleCommunicator,
        domain: &Grid<D>,
        cutoff: Real,
        spec: &ParallelSpec,
        case_name: &str,
        parts: &Particles<D>,
        step: u64,
    ) -> Result<Self, DecompositionError> {
        let size = world.size() as usize;
        let length = domain.domain.length;
        let err = |problem: String| DecompositionError::Grid {
            case: case_name.to_string(),
            problem,
        };
        let dims: [usize; D] = match &spec.process_grid {
            Some(g) => {
                if g.len() != D || g.iter().product::<usize>() != size {
                    return Err(err(format!(
                        "parallel.process_grid {g:?} needs {D} entries whose product is the rank count {size}"
                    )));
                }
                std::array::from_fn(|d| g[d])
            }
            None => choose_process_grid(size, &length, cutoff).ok_or_else(|| {
                err(format!(
                    "{size} ranks cannot split the domain {length:?} into sub-domains at least one cut-off ({cutoff}) wide"
                ))
            })?,
        };
        for d in 0..D {
            if length[d] / (dims[d] as Real) < cutoff * (1.0 + 1e-9) {
                return Err(err(format!(
                    "parallel.process_grid: {} ranks along axis {d} make sub-domains narrower than the cut-off {cutoff}",
                    dims[d]
                )));
            }
        }
        let mut ex = Exchange {
            rank: world.rank() as usize,
            world,
            decomp: Decomposition::uniform(dims, &domain.domain.lo, &domain.domain.hi),
            domain: domain.clone(),
            cutoff,
            threshold: spec.rebalance_threshold,
            interval: spec.rebalance_interval,
            last_rebalance: step,
            overlap: spec.overlap,
            buffers: Buffers::default(),
            hist: std::array::from_fn(|_| Vec::new()),
            comm_seconds: Cell::new(0.0),
            events: Vec::new(),
            walls_anywhere: true,
        };
        let walls = (0..parts.n_real).any(|i| parts.phase[i] == WALL_PHASE) as u64;
        let mut any = 0u64;
        ex.world
            .all_reduce_into(&walls, &mut any, SystemOperation::max());
        ex.walls_anywhere = any > 0;
        ex.decomp = ex.balanced(parts);
        Ok(ex)
    }

    pub fn rank(&self) -> usize {
        self.rank
    }

    pub fn world(&self) -> &SimpleCommunicator {
        &self.world
    }

    fn add_time(&self, s: f64) {
        self.comm_seconds.set(self.comm_seconds.get() + s);
    }

    /// Cuts balancing the particle counts of all ranks (a collective call).
    fn balanced(&mut self, parts: &Particles<D>) -> Decomposition<D> {
        let (lo, hi) = (self.domain.domain.lo, self.domain.domain.hi);
        let bins = Decomposition::<D>::bins(&lo, &hi, self.cutoff);
        Decomposition::histogram(&parts.pos[..parts.n_real], &lo, &hi, &bins, &mut self.hist);
        let t0 = std::time::Instant::now();
        let global: [Vec<u64>; D] = std::array::from_fn(|d| {
            let mut g = vec![0u64; bins[d]];
            self.world
                .all_reduce_into(&self.hist[d][..], &mut g[..], SystemOperation::sum());
            g
        });
        self.add_time(t0.elapsed().as_secs_f64());
        // A hair above the cut-off, so the local grid's floor(width / cut-off) is never 0.
        let min_width = self.cutoff * (1.0 + 1e-9);
        Decomposition::balanced(self.decomp.dims, &lo, &hi, &global, min_width)
    }

    /// The search grid of this rank's sub-domain.
    pub fn local_grid(&self) -> Grid<D> {
        let (lo, hi) = self.decomp.sub_box(self.rank);
        let imaged = std::array::from_fn(|d| self.domain.periodic[d] && self.decomp.dims[d] == 1);
        self.domain.sub_grid(lo, hi, imaged, self.cutoff)
    }

    /// Owned-particle counts of all ranks (a collective call).
    pub fn counts(&self, n: usize) -> Vec<u64> {
        let mut all = vec![0u64; self.decomp.size()];
        self.world.all_gather_into(&(n as u64), &mut all[..]);
        all
    }

    /// Sum over ranks (a collective call).
    pub fn sum(&self, v: Real) -> Real {
        let mut out = 0.0;
        self.world
            .all_reduce_into(&v, &mut out, SystemOperation::sum());
        out
    }
}

impl<const D: usize, K: Kernel<D>> Simulation<D, K> {
    /// Run this simulation as one rank of `exchange`: the grid becomes the search grid of the
    /// rank's sub-domain; particles move to their owners at the next force update.
    pub fn attach_exchange(&mut self, exchange: Exchange<D>) {
        self.grid = exchange.local_grid();
        self.par = Some(exchange);
    }
}

/// Hook 1: migration (and re-balancing) before the compaction.
pub(crate) fn migrate<const D: usize>(
    par: &mut Option<Exchange<D>>,
    parts: &mut Particles<D>,
    grid: &mut Grid<D>,
    step: u64,
) {
    let Some(ex) = par else {
        return;
    };
    let s = exchange::migrate(&ex.world, &ex.decomp, ex.rank, parts, &mut ex.buffers);
    ex.add_time(s);
    if step < ex.last_rebalance + ex.interval {
        return;
    }
    let leaving = ex.buffers.dropped.iter().filter(|&&d| d).count();
    let t0 = std::time::Instant::now();
    let before = Decomposition::<D>::imbalance(&ex.counts(parts.n_real - leaving));
    ex.add_time(t0.elapsed().as_secs_f64());
    if before <= ex.threshold {
        return;
    }
    ex.last_rebalance = step;
    exchange::remove_dropped(parts, &mut ex.buffers);
    let new = ex.balanced(parts);
    if new == ex.decomp {
        return;
    }
    ex.decomp = new;
    let s = exchange::migrate(&ex.world, &ex.decomp, ex.rank, parts, &mut ex.buffers);
    ex.add_time(s);
    *grid = ex.local_grid();
    let leaving = ex.buffers.dropped.iter().filter(|&&d| d).count();
    let t0 = std::time::Instant::now();
    let after = Decomposition::<D>::imbalance(&ex.counts(parts.n_real - leaving));
    ex.add_time(t0.elapsed().as_secs_f64());
    ex.events.push(format!(
        "step {step}: re-balanced, particle imbalance (max/mean - 1) {:.1}% -> {:.1}%, cuts {:?}",
        100.0 * before,
        100.0 * after,
        ex.decomp.cuts
    ));
}

/// The owned particles the compaction drops (migrated away); empty in a serial run.
pub(crate) fn dropped<const D: usize>(par: &Option<Exchange<D>>) -> &[bool] {
    par.as_ref().map_or(&[], |ex| &ex.buffers.dropped)
}

/// Hook 2: remote ghosts after the compaction, appended after the particles the rank has;
/// `interior` runs while the messages fly ([`exchange::halo`]). Serially it just runs.
pub(crate) fn add_halo<const D: usize, R>(
    par: &mut Option<Exchange<D>>,
    parts: &mut Particles<D>,
    grid: &Grid<D>,
    cells: &mut CellList,
    interior: impl FnOnce(&mut Particles<D>, &mut CellList) -> R,
) -> R {
    let Some(ex) = par else {
        return interior(parts, cells);
    };
    let (r, s) = exchange::halo(
        &ex.world,
        &ex.decomp,
        ex.rank,
        &ex.domain.domain.length,
        &ex.domain.domain.periodic,
        ex.cutoff,
        parts,
        grid,
        cells,
        &mut ex.buffers,
        ex.overlap,
        interior,
    );
    ex.add_time(s);
    r
}

/// The index of the first remote ghost of this step (the particle count in a serial run).
pub(crate) fn halo_start<const D: usize>(par: &Option<Exchange<D>>, parts: &Particles<D>) -> usize {
    par.as_ref().map_or(parts.len(), |ex| ex.buffers.halo_base)
}

/// Hook 3: refresh of the ghosts' σ, ρ, p, v before the wall pass (remote by message when
/// some rank has walls, then the local images); without walls anywhere the refresh of
/// [`update_ghosts_overlapped`] is the only one a step needs.
pub(crate) fn update_ghosts<const D: usize>(
    par: &mut Option<Exchange<D>>,
    parts: &mut Particles<D>,
) {
    if let Some(ex) = par.as_mut().filter(|ex| ex.walls_anywhere) {
        let s = exchange::refresh(&ex.world, parts, &mut ex.buffers);
        ex.add_time(s);
    }
    parts.update_ghosts();
}

/// Hook 3b: the last refresh of σ, ρ, p, v before the forces, with `interior` (the forces of
/// the pairs among the particles the rank had before the halo) running while it flies
/// ([`exchange::refresh_overlapped`]); serially: the local images, then `interior`.
pub(crate) fn update_ghosts_overlapped<const D: usize>(
    par: &mut Option<Exchange<D>>,
    parts: &mut Particles<D>,
    interior: impl FnOnce(&mut Particles<D>),
) {
    let Some(ex) = par else {
        parts.update_ghosts();
        interior(parts);
        return;
    };
    let s = exchange::refresh_overlapped(&ex.world, parts, &mut ex.buffers, ex.overlap, interior);
    ex.add_time(s);
}

/// Hook 4: the maximum over all ranks.
pub(crate) fn global_max<const D: usize>(par: &Option<Exchange<D>>, v: Real) -> Real {
    let Some(ex) = par else {
        return v;
    };
    let t0 = std::time::Instant::now();
    let mut out = 0.0;
    ex.world
        .all_reduce_into(&v, &mut out, SystemOperation::max());
    ex.add_time(t0.elapsed().as_secs_f64());
    out
}

/// Hook 5 (surface tension): the interface normals of the remote ghosts from their owners,
/// between the normal and the curvature pass.
pub(crate) fn refresh_normals<const D: usize>(
    par: &mut Option<Exchange<D>>,
    normals: &mut [crate::math::Vector<D>],
) {
    if let Some(ex) = par {
        let s = exchange::refresh_vectors(&ex.world, normals, &mut ex.buffers);
        ex.add_time(s);
    }
}

#[cfg(test)]
mod tests;
