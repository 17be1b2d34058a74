//! The communication seam of the step: what a [`crate::sim::Simulation`] asks of the other
//! ranks of a run, as a trait with a serial implementation ([`Serial`], every call local) and
//! an MPI one ([`crate::parallel::Exchange`]). The step calls these at fixed points, in order:
//!
//! 1. before the compaction, [`Communicator::migrate`]: particles that left the sub-domain go
//!    to their owner (and the cuts may move); the compaction drops [`Communicator::dropped`];
//! 2. after the compaction, [`Communicator::add_halo`]: ghost copies from the neighbours,
//!    appended after the local periodic images; the `interior` work (the pairs and density of
//!    the particles the rank has) runs while the messages fly;
//! 3. at each ghost refresh, [`Communicator::update_ghosts`] (σ, ρ, p, v of the ghosts); the last
//!    one before the forces, [`Communicator::update_ghosts_overlapped`], runs the forces of the
//!    interior pairs while it flies;
//! 4. with surface tension, between the normal and the curvature pass,
//!    [`Communicator::refresh_normals`];
//! 5. sums and maxima over the ranks ([`Reduce`]): the Δt, the inlet/outlet bins, the forcing's
//!    phase means, the output totals.
//!
//! The physics modules see only [`Reduce`], never MPI, so the crate's layers stay acyclic:
//! `case` (specs) → `physics` → `sim` (through this trait) → `parallel` (its MPI side).

use crate::cells::CellList;
use crate::grid::Grid;
use crate::math::{Real, Vector};
use crate::particles::Particles;

/// Sums and maxima over the ranks of a run (identities on one rank).
pub trait Reduce {
    /// Replace each entry by its sum over the ranks (a collective call).
    fn sum_in_place(&self, values: &mut [Real]);
    /// Replace each count by its sum over the ranks (a collective call).
    fn sum_counts_in_place(&self, values: &mut [u64]);
    /// The maximum of `v` over the ranks (a collective call).
    fn max(&self, v: Real) -> Real;
    /// The sum of `v` over the ranks (a collective call).
    fn sum(&self, v: Real) -> Real {
        let mut a = [v];
        self.sum_in_place(&mut a);
        a[0]
    }
}

/// The interior work of a halo exchange: it gets the particles the rank has (owned and local
/// periodic images) and their cell list, while the remote ghosts are in flight.
pub type HaloInterior<'a, const D: usize> = dyn FnMut(&mut Particles<D>, &mut CellList) + 'a;

/// What one rank's step asks of the others (see the module doc for when each is called).
pub trait Communicator<const D: usize>: Reduce + std::fmt::Debug {
    /// Whether other ranks take part (the step then splits its pair build around the halo).
    fn is_parallel(&self) -> bool;
    /// Send the owned particles that left this rank's sub-domain to their owners (receiving
    /// theirs) and re-balance the cuts when due; `grid` becomes the new sub-domain's grid.
    fn migrate(&mut self, parts: &mut Particles<D>, grid: &mut Grid<D>, step: u64);
    /// The owned particles the last migration sent away (empty serially).
    fn dropped(&self) -> &[bool];
    /// Append the remote ghosts after the particles the rank has, running `interior` while the
    /// messages fly (serially: just `interior`).
    fn add_halo(
        &mut self,
        parts: &mut Particles<D>,
        grid: &Grid<D>,
        cells: &mut CellList,
        interior: &mut HaloInterior<'_, D>,
    );
    /// The index of the first remote ghost of this step (the particle count serially).
    fn halo_start(&self, parts: &Particles<D>) -> usize;
    /// Refresh σ, ρ, p, v of the ghosts (remote ones by message, then the local images).
    fn update_ghosts(&mut self, parts: &mut Particles<D>);
    /// The last refresh before the forces, with `interior` (the forces of the pairs among the
    /// particles the rank had before the halo) running while it flies.
    fn update_ghosts_overlapped(
        &mut self,
        parts: &mut Particles<D>,
        interior: &mut dyn FnMut(&mut Particles<D>),
    );
    /// The interface normals of the remote ghosts from their owners.
    fn refresh_normals(&mut self, normals: &mut [Vector<D>]);
    /// Log lines of the exchange (re-balancing) not yet printed.
    fn take_events(&mut self) -> Vec<String>;
    /// The process grid of the decomposition (all ones serially).
    fn process_grid(&self) -> [usize; D];
    /// Seconds spent in communication since the last [`Communicator::reset_comm_seconds`].
    fn comm_seconds(&self) -> f64;
    fn reset_comm_seconds(&self);
}

/// One rank alone: every exchange is local.
#[derive(Clone, Copy, Debug, Default)]
pub struct Serial;

impl Reduce for Serial {
    fn sum_in_place(&self, _: &mut [Real]) {}
    fn sum_counts_in_place(&self, _: &mut [u64]) {}
    fn max(&self, v: Real) -> Real {
        v
    }
}

impl<const D: usize> Communicator<D> for Serial {
    fn is_parallel(&self) -> bool {
        false
    }
    fn migrate(&mut self, _: &mut Particles<D>, _: &mut Grid<D>, _: u64) {}
    fn dropped(&self) -> &[bool] {
        &[]
    }
    fn add_halo(
        &mut self,
        parts: &mut Particles<D>,
        _: &Grid<D>,
        cells: &mut CellList,
        interior: &mut HaloInterior<'_, D>,
    ) {
        interior(parts, cells);
    }
    fn halo_start(&self, parts: &Particles<D>) -> usize {
        parts.len()
    }
    fn update_ghosts(&mut self, parts: &mut Particles<D>) {
        parts.update_ghosts();
    }
    fn update_ghosts_overlapped(
        &mut self,
        parts: &mut Particles<D>,
        interior: &mut dyn FnMut(&mut Particles<D>),
    ) {
        parts.update_ghosts();
        interior(parts);
    }
    fn refresh_normals(&mut self, _: &mut [Vector<D>]) {}
    fn take_events(&mut self) -> Vec<String> {
        Vec::new()
    }
    fn process_grid(&self) -> [usize; D] {
        [1; D]
    }
    fn comm_seconds(&self) -> f64 {
        0.0
    }
    fn reset_comm_seconds(&self) {}
}
