//! Interaction pair lists, built once per step and used by every pass of the step.
//!
//! - `CellPairs` walks cell pairs of the search grid (a cell with itself, then with its half
//!   neighbourhood; Braun et al.'s cube-centred Fig. 2b, [`cell_pairs`]), so both particle
//!   streams advance through memory in runs of one cell; `ParticleCentred` walks particles and
//!   gathers their neighbour cells (the classic neighbour list); `CubeCentred` (the default)
//!   walks particles too, over half cells (below). Without symmetry `CubeCentred` walks cell
//!   pairs like `CellPairs`.
//! - `symmetric = true` stores each unordered pair once (the passes apply ± to both partners);
//!   `false` stores both orientations for owned fluid particles and each pass writes only to
//!   the first index.
//!
//! - The default build (`CubeCentred`, symmetric) runs on half cells of the search grid, walked
//!   as contiguous rows along x ([`build_pairs_with`]), and can hand each pair to a
//!   [`PairSink`] as it is found: the solver sums σ there ([`DensitySink`]), so the density needs
//!   no pass of its own. Each particle skips the parts of its rows beyond the cut-off, which
//!   cuts the candidates tested to about 2.5 per stored pair.
//! - Sinks see the pairs in runs of one first particle ([`PairSink::start_run`]), so σ_i (and
//!   the interface sink's phase of i) stay in registers over a run; the distances of a
//!   candidate range are computed in a loop of their own, which vectorizes, before the
//!   branch-free compaction; the trimming of a row's ends is two comparisons per end.
//!
//! - On threads the default build runs in slabs along the last axis ([`build_pairs_on_slabs`],
//!   module `slabs`): the same list, in the same order, built by one task per chunk of slabs,
//!   with the slabs and chunks recorded for the passes ([`PairList::chunk_tasks`]).
//!
//! Two lists come out: `fluid` (pairs with at least one owned fluid particle: density and forces)
//! and `wall` (`[wall, fluid]` with an owned wall particle: the wall boundary condition).
//! Ghost–ghost and wall–wall pairs are never stored. The fluid list comes in runs of one first
//! particle ([`PairList::runs`]), which the force pass walks run by run; the surface-tension
//! passes walk only the pairs near the interface ([`InterfacePairs`], gathered with a second
//! sink during the build and from the runs).

use crate::cells::CellList;
use crate::grid::{full_stencil, half_stencil, Grid};
use crate::kernel::Kernel;
use crate::math::{norm2, sub, Real, Vector};
use crate::particles::{Particles, PhaseTable};
use crate::threads::for_each_block;

mod cell_pairs;
mod half_cells;
mod interface;
mod slabs;

use half_cells::{FineGrid, Row};
pub use interface::{CrossPhaseSink, InterfacePairs};
use slabs::SlabPart;
pub use slabs::{build_pairs_on_slabs, MAX_CHUNKS};

/// Per-particle role bits used while building pairs.
pub const OWNED_FLUID: u8 = 1;
pub const OWNED_WALL: u8 = 2;
pub const FLUID: u8 = 4;

/// The traversal of a pair build. With `symmetric = true`: `CubeCentred` walks particle by
/// particle over the rows of half cells ([`half_cells`], the default), `ParticleCentred`
/// particle by particle over the search grid's cells, `CellPairs` cell pair by cell pair over
/// the search grid's cells (Braun et al.'s cube-centred Fig. 2b, [`cell_pairs`]). With
/// `symmetric = false`, `CubeCentred` and `CellPairs` both walk cell pairs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PairOrder {
    CubeCentred,
    ParticleCentred,
    CellPairs,
}

#[derive(Clone, Debug, Default)]
pub struct PairList {
    pub fluid: Vec<[u32; 2]>,
    pub wall: Vec<[u32; 2]>,
    pub symmetric: bool,
    /// The runs of `fluid` that share their first particle, in list order: (that particle,
    /// offset of the run's first pair); a run ends where the next begins (the last at the end
    /// of the list). The builds record one run per particle (the default build, the
    /// particle-centred ones) or per block of candidates (the others, the boundary pairs of a
    /// parallel step), which the passes walking by runs ([`PairList::runs_in`]) use to keep the
    /// first particle's data and sums in registers. A list made any other way gets them from
    /// [`PairList::index_runs`].
    pub runs: Vec<[u32; 2]>,
    /// The slabs of a build on threads ([`build_pairs_on_slabs`]): the index in `runs` of each
    /// slab's first run, then one past the last slab's; empty for the other builds. The pairs
    /// of the slabs come first in `fluid` (a boundary build may append more).
    pub slabs: Vec<u32>,
    /// The chunks of those slabs: the first slab of each, then the slab count (see
    /// [`build_pairs_on_slabs`]); empty for the other builds.
    pub chunks: Vec<u32>,
}

impl PairList {
    /// Offset in `fluid` of run `k` (the end of the list for `k = runs.len()`).
    fn run_start_offset(&self, k: usize) -> usize {
        self.runs.get(k).map_or(self.fluid.len(), |r| r[1] as usize)
    }

    /// Number of slabs of a build on threads (0 for the other builds).
    pub fn slab_count(&self) -> usize {
        self.slabs.len().saturating_sub(1)
    }

    /// The pairs of slab `s` in `fluid`: they touch particles of slabs s and s + 1 only.
    pub fn slab_range(&self, s: usize) -> std::ops::Range<usize> {
        self.run_start_offset(self.slabs[s] as usize)
            ..self.run_start_offset(self.slabs[s + 1] as usize)
    }

    /// The pairs of the tasks of `phase` of a build on threads, a task per chunk: 0, each chunk
    /// without its last slab; 1, the last slab of each chunk. The tasks of one phase touch
    /// disjoint particles.
    pub fn chunk_tasks(
        &self,
        phase: usize,
    ) -> impl ExactSizeIterator<Item = std::ops::Range<usize>> + '_ {
        let chunks = self.chunks.len().saturating_sub(1);
        (0..chunks).map(move |c| {
            let last = self.chunks[c + 1] as usize - 1;
            let (a, b) = if phase == 0 {
                (self.chunks[c] as usize, last)
            } else {
                (last, last + 1)
            };
            self.run_start_offset(self.slabs[a] as usize)
                ..self.run_start_offset(self.slabs[b] as usize)
        })
    }

    /// The pairs of all slabs: `0..` the end of the last one (empty without slabs).
    pub fn slabbed(&self) -> std::ops::Range<usize> {
        match self.slabs.last() {
            Some(&k) => 0..self.run_start_offset(k as usize),
            None => 0..0,
        }
    }

    /// Recompute `runs` from `fluid`: the maximal runs of one first particle.
    pub fn index_runs(&mut self) {
        self.runs.clear();
        for (k, &[i, _]) in self.fluid.iter().enumerate() {
            if self.runs.last().is_none_or(|r| r[0] != i) {
                self.runs.push([i, run_offset(k)]);
            }
        }
    }

    /// The runs of the pairs `range` of `fluid` as (first particle, its pairs), in list order.
    /// `range` must begin and end at run boundaries (the whole list, or the interior and the
    /// boundary parts of a parallel step, which are built separately).
    pub fn runs_in(
        &self,
        range: std::ops::Range<usize>,
    ) -> impl Iterator<Item = (usize, &[[u32; 2]])> + '_ {
        let runs = &self.runs;
        let first = runs.partition_point(|r| (r[1] as usize) < range.start);
        let last = runs.partition_point(|r| (r[1] as usize) < range.end);
        let end_of = move |k: usize| runs.get(k + 1).map_or(self.fluid.len(), |r| r[1] as usize);
        assert!(
            range.is_empty()
                || (first < last
                    && runs[first][1] as usize == range.start
                    && end_of(last - 1) == range.end),
            "pair runs do not cover the pairs {range:?} of {} (runs not recorded?)",
            self.fluid.len()
        );
        (first..last).map(move |k| {
            let start = runs[k][1] as usize;
            (runs[k][0] as usize, &self.fluid[start..end_of(k)])
        })
    }
}

/// A pair-list offset as stored in [`PairList::runs`].
fn run_offset(k: usize) -> u32 {
    u32::try_from(k).expect("more than 2^32 pairs on one rank")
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
    /// The rows of the half-cell build ([`build_pairs_with`]): offsets in {−2 … 2}^D with no
    /// step along x whose last non-zero component is positive (12 in 3D, 2 in 2D).
    fine_rows: Vec<[isize; D]>,
}

impl<const D: usize> Default for Stencils<D> {
    fn default() -> Self {
        let mut full = vec![[0isize; D]];
        full.extend(full_stencil::<D>());
        let half = half_stencil::<D>();
        let mut fine_rows = Vec::new();
        for k in 0..5usize.pow(D as u32 - 1) {
            let mut o = [0isize; D];
            let mut r = k;
            for c in o.iter_mut().skip(1) {
                *c = (r % 5) as isize - 2;
                r /= 5;
            }
            if o.iter().rev().find(|&&v| v != 0).is_some_and(|&v| v > 0) {
                fine_rows.push(o);
            }
        }
        Stencils {
            half,
            full,
            fine_rows,
        }
    }
}

/// What a build does with each stored fluid pair besides storing it (called in list order, with
/// the squared distance the hit test computed).
///
/// The pairs come in runs of one first particle: `start_run(i)`, the run's pairs (all with `i`
/// first), `end_run(i, count)`. Nothing but the run's own pairs touches i in between, so a sink
/// may keep what it sums for i in a register over the run.
pub trait PairSink {
    fn fluid_pair(&mut self, i: usize, j: usize, r2: Real, symmetric: bool);
    #[inline(always)]
    fn start_run(&mut self, _i: usize) {}
    /// The run of `i` ended after `count` pairs (possibly none).
    #[inline(always)]
    fn end_run(&mut self, _i: usize, _count: usize) {}
}

/// Store the pairs only.
pub struct NoSink;

impl PairSink for NoSink {
    #[inline(always)]
    fn fluid_pair(&mut self, _: usize, _: usize, _: Real, _: bool) {}
}

/// Two sinks, each handed every pair.
impl<A: PairSink, B: PairSink> PairSink for (A, B) {
    #[inline(always)]
    fn fluid_pair(&mut self, i: usize, j: usize, r2: Real, symmetric: bool) {
        self.0.fluid_pair(i, j, r2, symmetric);
        self.1.fluid_pair(i, j, r2, symmetric);
    }

    #[inline(always)]
    fn start_run(&mut self, i: usize) {
        self.0.start_run(i);
        self.1.start_run(i);
    }

    #[inline(always)]
    fn end_run(&mut self, i: usize, count: usize) {
        self.0.end_run(i, count);
        self.1.end_run(i, count);
    }
}

/// A sink that is there in some steps only (one predictable branch per pair).
impl<A: PairSink> PairSink for Option<A> {
    #[inline(always)]
    fn fluid_pair(&mut self, i: usize, j: usize, r2: Real, symmetric: bool) {
        if let Some(s) = self {
            s.fluid_pair(i, j, r2, symmetric);
        }
    }

    #[inline(always)]
    fn start_run(&mut self, i: usize) {
        if let Some(s) = self {
            s.start_run(i);
        }
    }

    #[inline(always)]
    fn end_run(&mut self, i: usize, count: usize) {
        if let Some(s) = self {
            s.end_run(i, count);
        }
    }
}

/// Add each fluid pair's kernel value to the number density σ while the pair is found (the
/// density pass fused into the build: σ needs only r, which the hit test has just computed, so
/// the separate pass over the list, with its second gather of both positions and its second
/// square root, is saved). `sigma` must hold W(0) for every particle before the build. σ of a
/// run's first particle is summed in a register over the run (loaded at its start, stored at
/// its end); the terms are added in list order all the same, so σ is bitwise that of
/// [`crate::physics::density::number_density`] over the same list.
pub struct DensitySink<'a, const D: usize, K: Kernel<D>> {
    pub kernel: &'a K,
    pub sigma: &'a mut [Real],
    /// σ of the current run's first particle.
    run_sigma: Real,
}

impl<'a, const D: usize, K: Kernel<D>> DensitySink<'a, D, K> {
    pub fn new(kernel: &'a K, sigma: &'a mut [Real]) -> Self {
        DensitySink {
            kernel,
            sigma,
            run_sigma: 0.0,
        }
    }
}

impl<const D: usize, K: Kernel<D>> PairSink for DensitySink<'_, D, K> {
    #[inline(always)]
    fn fluid_pair(&mut self, _: usize, j: usize, r2: Real, symmetric: bool) {
        let w = self.kernel.w(r2.sqrt());
        self.run_sigma += w;
        if symmetric {
            self.sigma[j] += w;
        }
    }

    #[inline(always)]
    fn start_run(&mut self, i: usize) {
        self.run_sigma = self.sigma[i];
    }

    #[inline(always)]
    fn end_run(&mut self, i: usize, _: usize) {
        self.sigma[i] = self.run_sigma;
    }
}

/// Hit test and classification of candidate pairs. Positions (one array per axis) and roles
/// are read from copies in cell order, so both candidate streams are contiguous slices whatever
/// the memory order of the particles (with `sorted = false` this gather is where the unsorted
/// order costs).
struct Builder<'a, const D: usize, S: PairSink> {
    xs: [&'a [Real]; D],
    flags: &'a [u8],
    /// Particle index of every cell-order slot (identity for the brute-force twin).
    order: &'a [u32],
    rc2: Real,
    out: &'a mut PairList,
    sink: &'a mut S,
    /// Squared distances of the current candidate range.
    r2: &'a mut Vec<Real>,
    /// Offsets of the hits in the current candidate range.
    hits: &'a mut Vec<u32>,
}

impl<const D: usize, S: PairSink> Builder<'_, D, S> {
    /// Squared distances of slot `a` to the slots `rb` into `self.r2`, and the offsets of those
    /// within the cut-off into `self.hits`; returns the hit count. The compaction is branch-free
    /// (every offset is written, the fill pointer advances on a hit), so the ~80 % misses cost
    /// no mispredicted branches.
    #[inline(always)]
    fn test(&mut self, a: usize, rb: &std::ops::Range<usize>) -> usize {
        let len = rb.len();
        if self.hits.len() <= len {
            self.r2.resize(len, 0.0);
            self.hits.resize(len + 1, 0);
        }
        let xa: [Real; D] = std::array::from_fn(|d| self.xs[d][a]);
        let xb: [&[Real]; D] = std::array::from_fn(|d| &self.xs[d][rb.clone()]);
        let r2 = &mut self.r2[..len];
        let hits = &mut self.hits[..len + 1];
        // Equal lengths stated up front let the compiler drop the bounds checks of the loop.
        assert!(xb.iter().all(|x| x.len() == len));
        // Two loops: the distances vectorize, the compaction does not.
        for k in 0..len {
            let mut s = 0.0;
            for d in 0..D {
                let t = xa[d] - xb[d][k];
                s += t * t;
            }
            r2[k] = s;
        }
        let (mut n, rc2) = (0, self.rc2);
        for (k, &s) in r2.iter().enumerate() {
            hits[n] = k as u32;
            n += (s < rc2) as usize;
        }
        n
    }

    /// Start a run of pairs with slot `a` first; returns its offset (see [`PairList::runs`]).
    #[inline(always)]
    fn run_start(&mut self, a: usize) -> usize {
        self.sink.start_run(self.order[a] as usize);
        self.out.fluid.len()
    }

    /// Record the fluid pairs stored since `start` (all with slot `a` first) as one run.
    #[inline(always)]
    fn end_run(&mut self, a: usize, start: usize) {
        let count = self.out.fluid.len() - start;
        self.sink.end_run(self.order[a] as usize, count);
        if count > 0 {
            self.out.runs.push([self.order[a], run_offset(start)]);
        }
    }

    /// Candidates of slot `a` against the slots `rb` (none of them `a`), each stored once.
    #[inline(always)]
    fn block(&mut self, a: usize, rb: std::ops::Range<usize>) {
        let n = self.test(a, &rb);
        let (fi, i) = (self.flags[a], self.order[a]);
        for h in 0..n {
            let k = self.hits[h] as usize;
            self.classify(fi, i, rb.start + k, self.r2[k]);
        }
    }

    /// Store a pair within the cut-off in the lists it belongs to: particle `i` (role `fi`)
    /// and slot `b`.
    #[inline(always)]
    fn classify(&mut self, fi: u8, i: u32, b: usize, r2: Real) {
        let (fj, j) = (self.flags[b], self.order[b]);
        if (fi | fj) & OWNED_FLUID != 0 {
            self.out.fluid.push([i, j]);
            self.sink.fluid_pair(i as usize, j as usize, r2, true);
        }
        // One test for the common case of no wall in the pair.
        if (fi | fj) & OWNED_WALL != 0 {
            if fi & OWNED_WALL != 0 && fj & FLUID != 0 {
                self.out.wall.push([i, j]);
            } else if fj & OWNED_WALL != 0 && fi & FLUID != 0 {
                self.out.wall.push([j, i]);
            }
        }
    }

    /// Ordered candidates of slot `a` against the range `rb` (which may contain `a`), stored
    /// for `a` only.
    #[inline(always)]
    fn block_full(&mut self, a: usize, rb: std::ops::Range<usize>) {
        let n = self.test(a, &rb);
        for h in 0..n {
            let k = self.hits[h] as usize;
            let b = rb.start + k;
            if b != a {
                self.classify_full(a, b, self.r2[k]);
            }
        }
    }

    #[inline(always)]
    fn classify_full(&mut self, a: usize, b: usize, r2: Real) {
        let (fi, fj) = (self.flags[a], self.flags[b]);
        let (i, j) = (self.order[a], self.order[b]);
        if fi & OWNED_FLUID != 0 {
            self.out.fluid.push([i, j]);
            self.sink.fluid_pair(i as usize, j as usize, r2, false);
        } else if fi & OWNED_WALL != 0 && fj & FLUID != 0 {
            self.out.wall.push([i, j]);
        }
    }
}

/// Scratch of the pair build: positions (one array per axis) and roles in cell order.
#[derive(Clone, Debug)]
pub struct PairScratch<const D: usize> {
    xs: [Vec<Real>; D],
    flags: Vec<u8>,
    r2: Vec<Real>,
    hits: Vec<u32>,
    /// Particle index of every slot ([`build_boundary_pairs`]).
    order: Vec<u32>,
    /// The neighbour rows of the current half cell.
    rows: Vec<Row<D>>,
    /// Half cell of every particle, first slot of every half cell, and the sort's fill
    /// pointers ([`FineGrid`]).
    fine_of: Vec<u32>,
    fine_start: Vec<u32>,
    fill: Vec<u32>,
    /// The per-slab lists and scratch of [`build_pairs_on_slabs`].
    slabs: Vec<SlabPart<D>>,
}

impl<const D: usize> Default for PairScratch<D> {
    fn default() -> Self {
        PairScratch {
            xs: std::array::from_fn(|_| Vec::new()),
            flags: Vec::new(),
            r2: Vec::new(),
            hits: Vec::new(),
            order: Vec::new(),
            rows: Vec::new(),
            fine_of: Vec::new(),
            fine_start: Vec::new(),
            fill: Vec::new(),
            slabs: Vec::new(),
        }
    }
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
    build_pairs_with(
        out,
        scratch,
        pos,
        flags,
        cells,
        grid,
        stencils,
        cutoff,
        order,
        symmetric,
        &mut NoSink,
    );
}

/// [`build_pairs`] handing every stored fluid pair to `sink` as it is found.
///
/// The `CubeCentred` symmetric build (the default) runs on its own cells of half the search
/// grid's edge (each grid cell split in 2 along every axis, so a cell is ≥ cut-off / 2 wide and
/// the neighbours of a particle lie within ±2 cells): the candidates of a particle fill
/// 62.5 half-cells³ in 3D instead of 13.5 grid cells³ (7.8 against 13.5 grid-cell volumes, −42 %;
/// 2D 12.5 against 4.5 × 4 = 18, −31 %). The positions are gathered into the half cells' order
/// by a counting sort (the particles' memory order stays the grid's). Cells adjacent along x are
/// adjacent in that order, so a neighbour row of five cells (x − 2 … x + 2) is one contiguous
/// slot range, and a particle is tested against 13 ranges in 3D (3 in 2D): its own cell's later
/// particles with the two +x cells, then the 12 (2) rows of the half neighbourhood.
#[allow(clippy::too_many_arguments)]
pub fn build_pairs_with<const D: usize, S: PairSink>(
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
    sink: &mut S,
) {
    out.fluid.clear();
    out.wall.clear();
    out.runs.clear();
    out.slabs.clear();
    out.chunks.clear();
    out.symmetric = symmetric;
    if order == PairOrder::CubeCentred && symmetric {
        let fine = FineGrid::new(grid);
        fine.sort(scratch, pos, cells, grid);
        gather(scratch, pos, flags);
        let mut b = Builder::<D, S> {
            xs: std::array::from_fn(|d| scratch.xs[d].as_slice()),
            flags: &scratch.flags,
            order: &scratch.order,
            rc2: cutoff * cutoff,
            out,
            sink,
            r2: &mut scratch.r2,
            hits: &mut scratch.hits,
        };
        fine.traverse(
            0..fine.count(),
            &scratch.fine_start,
            &stencils.fine_rows,
            &mut scratch.rows,
            &mut b,
        );
        return;
    }
    scratch.order.clear();
    scratch.order.extend_from_slice(&cells.order);
    gather(scratch, pos, flags);
    let range = |c: usize| cells.cell_start[c] as usize..cells.cell_start[c + 1] as usize;
    let mut b = Builder::<D, S> {
        xs: std::array::from_fn(|d| scratch.xs[d].as_slice()),
        flags: &scratch.flags,
        order: &scratch.order,
        rc2: cutoff * cutoff,
        out,
        sink,
        r2: &mut scratch.r2,
        hits: &mut scratch.hits,
    };
    let active = |f: u8| f & (OWNED_FLUID | OWNED_WALL) != 0;
    match (order, symmetric) {
        (PairOrder::CubeCentred, true) => unreachable!("the half-cell build above"),
        (PairOrder::CellPairs, true) => cell_pairs::traverse(cells, grid, stencils, &mut b),
        (PairOrder::CubeCentred | PairOrder::CellPairs, false) => {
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
                            let run = b.run_start(ka);
                            b.block_full(ka, rb.clone());
                            b.end_run(ka, run);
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
                let run = b.run_start(ka);
                if a_interior {
                    b.block(ka, ka + 1..range(a).end);
                }
                for o in &stencils.half {
                    let Some(cb) = grid.offset(&ca, o) else {
                        continue;
                    };
                    if !a_interior && !grid.is_interior(&cb) {
                        continue;
                    }
                    b.block(ka, range(grid.linear(&cb)));
                }
                b.end_run(ka, run);
            }
        }
        (PairOrder::ParticleCentred, false) => {
            for i in 0..pos.len() {
                let ka = cells.rank[i] as usize;
                if !active(b.flags[ka]) {
                    continue;
                }
                let ca = grid.coords(cells.cell_of[i] as usize);
                let run = b.run_start(ka);
                for o in &stencils.full {
                    let Some(cb) = grid.offset(&ca, o) else {
                        continue;
                    };
                    b.block_full(ka, range(grid.linear(&cb)));
                }
                b.end_run(ka, run);
            }
        }
    }
}

/// Positions and roles of the slots `scratch.order` into the scratch arrays.
fn gather<const D: usize>(scratch: &mut PairScratch<D>, pos: &[Vector<D>], flags: &[u8]) {
    let order = &scratch.order;
    for d in 0..D {
        scratch.xs[d].resize(order.len(), 0.0);
        for_each_block(&mut scratch.xs[d], |k0, block| {
            for (x, &i) in block.iter_mut().zip(&order[k0..]) {
                *x = pos[i as usize][d];
            }
        });
    }
    scratch.flags.clear();
    scratch
        .flags
        .extend(scratch.order.iter().map(|&i| flags[i as usize]));
}

/// Append to `out` the pairs of the `CubeCentred` symmetric build that touch a cell `fresh`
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
    build_boundary_pairs_with(
        out,
        scratch,
        pos,
        flags,
        cells,
        new_cells,
        start,
        grid,
        stencils,
        cutoff,
        fresh,
        &mut NoSink,
    );
}

/// [`build_boundary_pairs`] handing every new fluid pair to `sink`.
#[allow(clippy::too_many_arguments)]
pub fn build_boundary_pairs_with<const D: usize, S: PairSink>(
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
    sink: &mut S,
) {
    debug_assert!(out.symmetric && cells.order.len() == start);
    new_cells.cell_of.clear();
    new_cells.cell_of.extend_from_slice(&cells.cell_of[start..]);
    new_cells.build(grid.cell_count());
    // The interior build left the slots in half-cell order: back to the grid's.
    scratch.order.clear();
    scratch.order.extend_from_slice(&cells.order);
    gather(scratch, pos, flags);
    for &k in &new_cells.order {
        let i = start + k as usize;
        for d in 0..D {
            scratch.xs[d].push(pos[i][d]);
        }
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
    let mut b = Builder::<D, S> {
        xs: std::array::from_fn(|d| scratch.xs[d].as_slice()),
        flags: &scratch.flags,
        order: &scratch.order,
        rc2: cutoff * cutoff,
        out,
        sink,
        r2: &mut scratch.r2,
        hits: &mut scratch.hits,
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
                let rb = range(grid.linear(&cb));
                for k in ra.clone() {
                    let run = b.run_start(k);
                    b.block(k, rb.clone());
                    b.end_run(k, run);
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
    let mut out = PairList {
        symmetric,
        ..Default::default()
    };
    let n = pos.len();
    for i in 0..n {
        for j in 0..n {
            if i == j || norm2(&sub(&pos[i], &pos[j])) >= cutoff * cutoff {
                continue;
            }
            let (fi, fj) = (flags[i], flags[j]);
            let (pi, pj) = (i as u32, j as u32);
            if symmetric {
                if j < i {
                    continue;
                }
                if (fi | fj) & OWNED_FLUID != 0 {
                    out.fluid.push([pi, pj]);
                }
                if fi & OWNED_WALL != 0 && fj & FLUID != 0 {
                    out.wall.push([pi, pj]);
                } else if fj & OWNED_WALL != 0 && fi & FLUID != 0 {
                    out.wall.push([pj, pi]);
                }
            } else if fi & OWNED_FLUID != 0 {
                out.fluid.push([pi, pj]);
            } else if fi & OWNED_WALL != 0 && fj & FLUID != 0 {
                out.wall.push([pi, pj]);
            }
        }
    }
    out.index_runs();
    out
}

#[cfg(test)]
mod tests;
