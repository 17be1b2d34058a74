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

/// Hit test and classification of candidate pairs. Positions and roles are read from copies
/// in cell order, so both candidate streams are contiguous slices whatever the memory order of
/// the particles (with `sorted = false` this gather is where the unsorted order costs).
struct Builder<'a, const D: usize> {
    pos: &'a [Vector<D>],
    flags: &'a [u8],
    /// Particle index of every cell-order slot (identity for the brute-force twin).
    order: &'a [u32],
    rc2: Real,
    out: &'a mut PairList,
}

impl<const D: usize> Builder<'_, D> {
    /// Candidate pair of cell-order slots `a`, `b` (stored once).
    #[inline(always)]
    fn half(&mut self, a: usize, b: usize) {
        if norm2(&sub(&self.pos[a], &self.pos[b])) < self.rc2 {
            self.classify(a, b);
        }
    }

    /// Store a pair within the cut-off in the lists it belongs to.
    #[inline(always)]
    fn classify(&mut self, a: usize, b: usize) {
        let (fi, fj) = (self.flags[a], self.flags[b]);
        let (i, j) = (self.order[a], self.order[b]);
        if (fi | fj) & OWNED_FLUID != 0 {
            self.out.fluid.push([i, j]);
        }
        if fi & OWNED_WALL != 0 && fj & FLUID != 0 {
            self.out.wall.push([i, j]);
        } else if fj & OWNED_WALL != 0 && fi & FLUID != 0 {
            self.out.wall.push([j, i]);
        }
    }

    /// Candidate ordered pair (stored for `a` only).
    #[inline(always)]
    fn full(&mut self, a: usize, b: usize) {
        if norm2(&sub(&self.pos[a], &self.pos[b])) < self.rc2 {
            self.classify_full(a, b);
        }
    }

    #[inline(always)]
    fn classify_full(&mut self, a: usize, b: usize) {
        let (fi, fj) = (self.flags[a], self.flags[b]);
        let (i, j) = (self.order[a], self.order[b]);
        if fi & OWNED_FLUID != 0 {
            self.out.fluid.push([i, j]);
        } else if fi & OWNED_WALL != 0 && fj & FLUID != 0 {
            self.out.wall.push([i, j]);
        }
    }

    /// All candidates between slot ranges `ra` and `rb` (disjoint cells), stored once. The
    /// distance test is branch-free: every candidate's slot is written to `hits` and the fill
    /// pointer advances only on a hit, so the ~85 % misses cost no mispredicted branches.
    #[inline(always)]
    fn half_block(
        &mut self,
        ra: std::ops::Range<usize>,
        rb: std::ops::Range<usize>,
        hits: &mut Vec<u32>,
    ) {
        hits.clear();
        hits.resize(rb.len() + 1, 0);
        let block = &self.pos[rb.clone()];
        for a in ra {
            let xa = self.pos[a];
            let mut n = 0;
            for (k, xb) in block.iter().enumerate() {
                let mut r2 = 0.0;
                for d in 0..D {
                    let t = xa[d] - xb[d];
                    r2 += t * t;
                }
                hits[n] = k as u32;
                n += (r2 < self.rc2) as usize;
            }
            for h in 0..n {
                self.classify(a, rb.start + hits[h] as usize);
            }
        }
    }

    /// Ordered candidates of slot `a` against the range `rb` (which may contain `a`).
    #[inline(always)]
    fn full_block(&mut self, a: usize, rb: std::ops::Range<usize>, hits: &mut Vec<u32>) {
        hits.clear();
        hits.resize(rb.len() + 1, 0);
        let xa = self.pos[a];
        let mut n = 0;
        for (k, xb) in self.pos[rb.clone()].iter().enumerate() {
            let mut r2 = 0.0;
            for d in 0..D {
                let t = xa[d] - xb[d];
                r2 += t * t;
            }
            hits[n] = k as u32;
            n += (r2 < self.rc2) as usize;
        }
        for h in 0..n {
            let b = rb.start + hits[h] as usize;
            if b != a {
                self.classify_full(a, b);
            }
        }
    }
}

/// Scratch of the pair build: positions and roles in cell order.
#[derive(Clone, Debug, Default)]
pub struct PairScratch<const D: usize> {
    pos: Vec<Vector<D>>,
    flags: Vec<u8>,
    hits: Vec<u32>,
    /// Particle index of every slot ([`build_boundary_pairs`]).
    order: Vec<u32>,
}

/// Build the pair lists for the current positions and cell list.
pub fn build_pairs<const D: usize>(
    out: &mut PairList,
    scratch: &mut PairScratch<D>,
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
    scratch.pos.clear();
    scratch
        .pos
        .extend(cells.order.iter().map(|&i| pos[i as usize]));
    scratch.flags.clear();
    scratch
        .flags
        .extend(cells.order.iter().map(|&i| flags[i as usize]));
    let range = |c: usize| cells.cell_start[c] as usize..cells.cell_start[c + 1] as usize;
    let mut b = Builder {
        pos: &scratch.pos,
        flags: &scratch.flags,
        order: &cells.order,
        rc2: cutoff * cutoff,
        out,
    };
    let active = |f: u8| f & (OWNED_FLUID | OWNED_WALL) != 0;
    match (order, symmetric) {
        (PairOrder::CubeCentred, true) => {
            for a in 0..grid.cell_count() {
                let ra = range(a);
                if ra.is_empty() {
                    continue;
                }
                let ca = grid.coords(a);
                let a_interior = grid.is_interior(&ca);
                if a_interior {
                    for k in ra.clone() {
                        b.half_block(k..k + 1, k + 1..ra.end, &mut scratch.hits);
                    }
                }
                for o in &stencils.half {
                    let Some(cb) = grid.offset(&ca, o) else {
                        continue;
                    };
                    if !a_interior && !grid.is_interior(&cb) {
                        continue;
                    }
                    b.half_block(ra.clone(), range(grid.linear(&cb)), &mut scratch.hits);
                }
            }
        }
        (PairOrder::CubeCentred, false) => {
            for a in 0..grid.cell_count() {
                let ca = grid.coords(a);
                if !grid.is_interior(&ca) {
                    continue;
                }
                let ra = range(a);
                for o in &stencils.full {
                    let Some(cb) = grid.offset(&ca, o) else {
                        continue;
                    };
                    let rb = range(grid.linear(&cb));
                    for ka in ra.clone() {
                        if active(b.flags[ka]) {
                            b.full_block(ka, rb.clone(), &mut scratch.hits);
                        }
                    }
                }
            }
        }
        (PairOrder::ParticleCentred, true) => {
            for i in 0..pos.len() {
                let a = cells.cell_of[i] as usize;
                let ka = cells.rank[i] as usize;
                let ca = grid.coords(a);
                let a_interior = grid.is_interior(&ca);
                if a_interior {
                    b.half_block(ka..ka + 1, ka + 1..range(a).end, &mut scratch.hits);
                }
                for o in &stencils.half {
                    let Some(cb) = grid.offset(&ca, o) else {
                        continue;
                    };
                    if !a_interior && !grid.is_interior(&cb) {
                        continue;
                    }
                    b.half_block(ka..ka + 1, range(grid.linear(&cb)), &mut scratch.hits);
                }
            }
        }
        (PairOrder::ParticleCentred, false) => {
            for i in 0..pos.len() {
                let ka = cells.rank[i] as usize;
                if !active(b.flags[ka]) {
                    continue;
                }
                let ca = grid.coords(cells.cell_of[i] as usize);
                for o in &stencils.full {
                    let Some(cb) = grid.offset(&ca, o) else {
                        continue;
                    };
                    b.full_block(ka, range(grid.linear(&cb)), &mut scratch.hits);
                }
            }
        }
    }
}

/// Append to `out` the pairs of the cube-centred symmetric build that touch a cell `fresh`
/// selects, after [`build_pairs`] made `out` from `cells` and `scratch`: the particles
/// `start..` arrived since (the MPI halo copies and their periodic images), all in fresh cells
/// (`cells.cell_of` has their cells; no earlier particle is in a fresh cell). Only the new
/// particles are sorted (into `new_cells`) and the cell order of the others is reused, so the
/// cost is that of the boundary layer. The pairs come in the traversal order of
/// [`build_pairs`]; the two lists together hold every pair of a build over all particles
/// exactly once.
#[allow(clippy::too_many_arguments)]
pub fn build_boundary_pairs<const D: usize>(
    out: &mut PairList,
    scratch: &mut PairScratch<D>,
    pos: &[Vector<D>],
    flags: &[u8],
    cells: &CellList,
    new_cells: &mut CellList,
    start: usize,
    grid: &Grid<D>,
    stencils: &Stencils<D>,
    cutoff: Real,
    fresh: impl Fn(&[usize; D]) -> bool,
) {
    debug_assert!(out.symmetric && scratch.pos.len() == start && cells.order.len() == start);
    new_cells.cell_of.clear();
    new_cells.cell_of.extend_from_slice(&cells.cell_of[start..]);
    new_cells.build(grid.cell_count());
    scratch.order.clear();
    scratch.order.extend_from_slice(&cells.order);
    for &k in &new_cells.order {
        let i = start + k as usize;
        scratch.pos.push(pos[i]);
        scratch.flags.push(flags[i]);
        scratch.order.push(i as u32);
    }
    let range = |c: usize| {
        let old = cells.cell_start[c] as usize..cells.cell_start[c + 1] as usize;
        if old.is_empty() {
            start + new_cells.cell_start[c] as usize..start + new_cells.cell_start[c + 1] as usize
        } else {
            old
        }
    };
    let mut b = Builder {
        pos: &scratch.pos,
        flags: &scratch.flags,
        order: &scratch.order,
        rc2: cutoff * cutoff,
        out,
    };
    for a in 0..grid.cell_count() {
        let ra = range(a);
        if ra.is_empty() {
            continue;
        }
        let ca = grid.coords(a);
        let a_interior = grid.is_interior(&ca);
        let a_fresh = !a_interior && fresh(&ca);
        for o in &stencils.half {
            let Some(cb) = grid.offset(&ca, o) else {
                continue;
            };
            let b_interior = grid.is_interior(&cb);
            if !a_interior && !b_interior {
                continue;
            }
            if a_fresh || (!b_interior && fresh(&cb)) {
                b.half_block(ra.clone(), range(grid.linear(&cb)), &mut scratch.hits);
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
    let identity: Vec<u32> = (0..pos.len() as u32).collect();
    let mut b = Builder {
        pos,
        flags,
        order: &identity,
        rc2: cutoff * cutoff,
        out: &mut out,
    };
    let n = pos.len();
    for i in 0..n {
        for j in 0..n {
            if symmetric && j > i {
                b.half(i, j);
            } else if !symmetric && i != j && flags[i] & (OWNED_FLUID | OWNED_WALL) != 0 {
                b.full(i, j);
            }
        }
    }
    out.symmetric = symmetric;
    out
}
