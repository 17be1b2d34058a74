//! Interaction pair lists, built once per step and used by every pass of the step.
//!
//! - `CubeCentred` walks cell pairs (a cell with itself, then with its half neighbourhood), so
//!   both particle streams advance through memory in runs of one cell; `ParticleCentred` walks
//!   particles and gathers their neighbour cells (the classic neighbour list).
//! - `symmetric = true` stores each unordered pair once (the passes apply ± to both partners);
//!   `false` stores both orientations for owned fluid particles and each pass writes only to
//!   the first index.
//!
//! Two lists come out: `fluid` (pairs with at least one owned fluid particle: density and forces)
//! and `wall` (`[wall, fluid]` with an owned wall particle: the wall boundary condition).
//! Ghost–ghost and wall–wall pairs are never stored.

use crate::cells::CellList;
use crate::grid::{full_stencil, half_stencil, Grid};
use crate::math::{norm2, sub, Real, Vector};
use crate::particles::{Particles, PhaseTable};

/// Per-particle role bits used while building pairs.
pub const OWNED_FLUID: u8 = 1;
pub const OWNED_WALL: u8 = 2;
pub const FLUID: u8 = 4;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PairOrder {
    CubeCentred,
    ParticleCentred,
}

#[derive(Clone, Debug, Default)]
pub struct PairList {
    pub fluid: Vec<[u32; 2]>,
    pub wall: Vec<[u32; 2]>,
    pub symmetric: bool,
}

/// Role bits of every particle (owned and ghost).
pub fn role_flags<const D: usize>(parts: &Particles<D>, phases: &PhaseTable, out: &mut Vec<u8>) {
    out.clear();
    out.extend(parts.phase.iter().enumerate().map(|(i, &ph)| {
        let owned = i < parts.n_real;
        let fluid = phases.get(ph).is_fluid();
        match (owned, fluid) {
            (true, true) => OWNED_FLUID | FLUID,
            (true, false) => OWNED_WALL,
            (false, true) => FLUID,
            (false, false) => 0,
        }
    }));
}

/// Cached neighbourhood stencils of one dimension.
#[derive(Clone, Debug)]
pub struct Stencils<const D: usize> {
    half: Vec<[isize; D]>,
    full: Vec<[isize; D]>,
}

impl<const D: usize> Default for Stencils<D> {
    fn default() -> Self {
        let mut full = vec![[0isize; D]];
        full.extend(full_stencil::<D>());
        Stencils {
            half: half_stencil::<D>(),
            full,
        }
    }
}

struct Builder<'a, const D: usize> {
    pos: &'a [Vector<D>],
    flags: &'a [u8],
    rc2: Real,
    out: &'a mut PairList,
}

impl<const D: usize> Builder<'_, D> {
    #[inline(always)]
    fn half(&mut self, i: u32, j: u32) {
        let (iu, ju) = (i as usize, j as usize);
        if norm2(&sub(&self.pos[iu], &self.pos[ju])) >= self.rc2 {
            return;
        }
        let (fi, fj) = (self.flags[iu], self.flags[ju]);
        if (fi | fj) & OWNED_FLUID != 0 {
            self.out.fluid.push([i, j]);
        }
        if fi & OWNED_WALL != 0 && fj & FLUID != 0 {
            self.out.wall.push([i, j]);
        } else if fj & OWNED_WALL != 0 && fi & FLUID != 0 {
            self.out.wall.push([j, i]);
        }
    }

    #[inline(always)]
    fn full(&mut self, i: u32, j: u32) {
        let (iu, ju) = (i as usize, j as usize);
        if norm2(&sub(&self.pos[iu], &self.pos[ju])) >= self.rc2 {
            return;
        }
        let (fi, fj) = (self.flags[iu], self.flags[ju]);
        if fi & OWNED_FLUID != 0 {
            self.out.fluid.push([i, j]);
        } else if fi & OWNED_WALL != 0 && fj & FLUID != 0 {
            self.out.wall.push([i, j]);
        }
    }
}

/// Build the pair lists for the current positions and cell list.
pub fn build_pairs<const D: usize>(
    out: &mut PairList,
    pos: &[Vector<D>],
    flags: &[u8],
    cells: &CellList,
    grid: &Grid<D>,
    stencils: &Stencils<D>,
    cutoff: Real,
    order: PairOrder,
    symmetric: bool,
) {
    out.fluid.clear();
    out.wall.clear();
    out.symmetric = symmetric;
    let mut b = Builder {
        pos,
        flags,
        rc2: cutoff * cutoff,
        out,
    };
    match (order, symmetric) {
        (PairOrder::CubeCentred, true) => {
            for a in 0..grid.cell_count() {
                let ca = grid.coords(a);
                let a_interior = grid.is_interior(&ca);
                let pa = cells.cell(a);
                if pa.is_empty() {
                    continue;
                }
                if a_interior {
                    for (k, &i) in pa.iter().enumerate() {
                        for &j in &pa[k + 1..] {
                            b.half(i, j);
                        }
                    }
                }
                for o in &stencils.half {
                    let Some(cb) = grid.offset(&ca, o) else {
                        continue;
                    };
                    if !a_interior && !grid.is_interior(&cb) {
                        continue;
                    }
                    let pb = cells.cell(grid.linear(&cb));
                    for &i in pa {
                        for &j in pb {
                            b.half(i, j);
                        }
                    }
                }
            }
        }
        (PairOrder::CubeCentred, false) => {
            for a in 0..grid.cell_count() {
                let ca = grid.coords(a);
                if !grid.is_interior(&ca) {
                    continue;
                }
                let pa = cells.cell(a);
                if pa.is_empty() {
                    continue;
                }
                for o in &stencils.full {
                    let Some(cb) = grid.offset(&ca, o) else {
                        continue;
                    };
                    let pb = cells.cell(grid.linear(&cb));
                    for &i in pa {
                        if flags[i as usize] & (OWNED_FLUID | OWNED_WALL) == 0 {
                            continue;
                        }
                        for &j in pb {
                            if i != j {
                                b.full(i, j);
                            }
                        }
                    }
                }
            }
        }
        (PairOrder::ParticleCentred, true) => {
            for i in 0..pos.len() {
                let a = cells.cell_of[i] as usize;
                let ca = grid.coords(a);
                let a_interior = grid.is_interior(&ca);
                if a_interior {
                    let pa = cells.cell(a);
                    for &j in &pa[(cells.rank[i] - cells.cell_start[a]) as usize + 1..] {
                        b.half(i as u32, j);
                    }
                }
                for o in &stencils.half {
                    let Some(cb) = grid.offset(&ca, o) else {
                        continue;
                    };
                    if !a_interior && !grid.is_interior(&cb) {
                        continue;
                    }
                    for &j in cells.cell(grid.linear(&cb)) {
                        b.half(i as u32, j);
                    }
                }
            }
        }
        (PairOrder::ParticleCentred, false) => {
            for i in 0..pos.len() {
                if flags[i] & (OWNED_FLUID | OWNED_WALL) == 0 {
                    continue;
                }
                let ca = grid.coords(cells.cell_of[i] as usize);
                for o in &stencils.full {
                    let Some(cb) = grid.offset(&ca, o) else {
                        continue;
                    };
                    for &j in cells.cell(grid.linear(&cb)) {
                        if j as usize != i {
                            b.full(i as u32, j);
                        }
                    }
                }
            }
        }
    }
}

/// The slow, obviously correct twin of [`build_pairs`]: every pair of particles tested.
pub fn brute_force_pairs<const D: usize>(
    pos: &[Vector<D>],
    flags: &[u8],
    cutoff: Real,
    symmetric: bool,
) -> PairList {
    let mut out = PairList::default();
    let mut b = Builder {
        pos,
        flags,
        rc2: cutoff * cutoff,
        out: &mut out,
    };
    let n = pos.len() as u32;
    for i in 0..n {
        for j in 0..n {
            if symmetric && j > i {
                b.half(i, j);
            } else if !symmetric && i != j && flags[i as usize] & (OWNED_FLUID | OWNED_WALL) != 0 {
                b.full(i, j);
            }
        }
    }
    out.symmetric = symmetric;
    out
}
