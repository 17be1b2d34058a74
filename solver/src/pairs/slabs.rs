//! The default pair build on threads: the half cells of [`super::half_cells`] in slabs one grid
//! cell thick along the last axis, the slabs in chunks of consecutive slabs, each chunk built by
//! one task.
//!
//! A pair found from slab s has its second particle in slab s or s + 1 (the half-cell rows
//! reach 2 half cells ahead along the last axis). So the chunks, each at least 2 slabs, can
//! run at once without their last slabs: chunk c then writes σ of its own slabs only
//! ([`crate::disjoint`]). The last slabs of the chunks follow, again at once (each writes its
//! own slab and the first of the next chunk). Within a chunk the slabs run in order, so a
//! particle's data read from the slab below is still in the cache when its own slab runs.
//!
//! Each slab stores its pairs in lists of its own, joined in slab order; the half cells are the
//! serial build's, in its order, so the joined list is exactly the one
//! [`super::build_pairs_with`] stores. Only σ is summed in another order where a chunk's last
//! slab meets the next chunk. The chunks depend on the particles' distribution over the slabs,
//! not on the threads, so a run is bitwise the same on 1 thread and on many.
//!
//! The force pass walks the same chunks ([`PairList::chunk_tasks`],
//! [`crate::physics::forces::add_pair_forces_on_slabs`]).

use super::half_cells::{FineGrid, Row};
use super::{gather, Builder, InterfacePairs, PairList, PairScratch, PairSink, Stencils};
use crate::cells::CellList;
use crate::disjoint::Disjoint;
use crate::grid::Grid;
use crate::kernel::Kernel;
use crate::math::{Real, Vector};
use crate::threads::for_each_task;

/// What one slab's task builds, kept between steps for its capacity.
#[derive(Clone, Debug, Default)]
pub struct SlabPart<const D: usize> {
    list: PairList,
    cross_phase: Vec<[u32; 2]>,
    r2: Vec<Real>,
    hits: Vec<u32>,
    rows: Vec<Row<D>>,
}

/// σ summed during a slab's build (the [`super::DensitySink`] of a slab).
struct SlabDensity<'a, 'b, const D: usize, K: Kernel<D>> {
    kernel: &'a K,
    sigma: &'a Disjoint<'b, Real>,
    run_sigma: Real,
}

impl<const D: usize, K: Kernel<D>> PairSink for SlabDensity<'_, '_, D, K> {
    #[inline(always)]
    fn fluid_pair(&mut self, _: usize, j: usize, r2: Real, _: bool) {
        let w = self.kernel.w(r2.sqrt());
        self.run_sigma += w;
        // SAFETY: j lies in this slab or the next (module doc); no task of this parity runs
        // on either, and the reference ends here.
        unsafe { *self.sigma.get(j) += w };
    }

    #[inline(always)]
    fn start_run(&mut self, i: usize) {
        // SAFETY: i lies in this slab (as for `fluid_pair`).
        self.run_sigma = unsafe { *self.sigma.get(i) };
    }

    #[inline(always)]
    fn end_run(&mut self, i: usize, _: usize) {
        // SAFETY: as in `start_run`.
        unsafe { *self.sigma.get(i) = self.run_sigma };
    }
}

/// The cross-phase pairs of a slab (the [`super::CrossPhaseSink`] of a slab).
struct SlabCrossPhase<'a> {
    phase: &'a [u8],
    out: &'a mut Vec<[u32; 2]>,
    run_phase: u8,
}

impl PairSink for SlabCrossPhase<'_> {
    #[inline(always)]
    fn fluid_pair(&mut self, i: usize, j: usize, _: Real, _: bool) {
        if self.phase[j] != self.run_phase {
            self.out.push([i as u32, j as u32]);
        }
    }

    #[inline(always)]
    fn start_run(&mut self, i: usize) {
        self.run_phase = self.phase[i];
    }
}

/// The default build ([`super::build_pairs_with`] with `CubeCentred`, symmetric) on the
/// threads of the current rayon pool, summing σ into `sigma` (which must hold W(0) for every
/// particle) and, when `interface` is given (with the phase of every particle), gathering its
/// cross-phase pairs. The list is the serial build's; it records its slabs
/// ([`PairList::slab_range`]).
#[allow(clippy::too_many_arguments)]
pub fn build_pairs_on_slabs<const D: usize, K: Kernel<D> + Sync>(
    out: &mut PairList,
    scratch: &mut PairScratch<D>,
    pos: &[Vector<D>],
    flags: &[u8],
    cells: &CellList,
    grid: &Grid<D>,
    stencils: &Stencils<D>,
    kernel: &K,
    sigma: &mut [Real],
    mut interface: Option<(&[u8], &mut InterfacePairs)>,
) {
    out.fluid.clear();
    out.wall.clear();
    out.runs.clear();
    out.slabs.clear();
    out.chunks.clear();
    out.symmetric = true;
    let fine = FineGrid::new(grid);
    fine.sort(scratch, pos, cells, grid);
    gather(scratch, pos, flags);
    let n_slabs = fine.slab_count();
    let PairScratch {
        xs,
        flags: slot_flags,
        order,
        fine_start,
        slabs,
        ..
    } = scratch;
    slabs.resize_with(n_slabs, SlabPart::default);
    let xs: [&[Real]; D] = std::array::from_fn(|d| xs[d].as_slice());
    let (slot_flags, order, fine_start) = (&*slot_flags, &*order, &*fine_start);
    let rc2 = kernel.cutoff() * kernel.cutoff();
    let phase = interface.as_ref().map(|(phase, _)| *phase);
    let weight = |s: usize| {
        let cells = fine.slab_cells(s);
        (fine_start[cells.end] - fine_start[cells.start]) as usize
    };
    chunk_slabs(n_slabs, weight, &mut out.chunks);
    let mut chunk_parts: Vec<&mut [SlabPart<D>]> = Vec::with_capacity(out.chunks.len());
    let mut rest = slabs.as_mut_slice();
    for w in out.chunks.windows(2) {
        let (head, tail) = rest.split_at_mut((w[1] - w[0]) as usize);
        chunk_parts.push(head);
        rest = tail;
    }
    let first = out.chunks[..out.chunks.len() - 1]
        .iter()
        .map(|&s| s as usize);
    let sigma = Disjoint::new(sigma);
    let build_slab = |s: usize, part: &mut SlabPart<D>| {
        let SlabPart {
            list,
            cross_phase,
            r2,
            hits,
            rows,
        } = part;
        list.fluid.clear();
        list.wall.clear();
        list.runs.clear();
        cross_phase.clear();
        let mut sink = (
            SlabDensity {
                kernel,
                sigma: &sigma,
                run_sigma: 0.0,
            },
            phase.map(|phase| SlabCrossPhase {
                phase,
                out: cross_phase,
                run_phase: 0,
            }),
        );
        let mut b = Builder {
            xs,
            flags: slot_flags,
            order,
            rc2,
            out: list,
            sink: &mut sink,
            r2,
            hits,
        };
        fine.traverse(
            fine.slab_cells(s),
            fine_start,
            &stencils.fine_rows,
            rows,
            &mut b,
        );
    };
    // The chunks without their last slabs, then the last slabs (module doc).
    let mut tasks: Vec<(usize, &mut [SlabPart<D>])> = first.into_iter().zip(chunk_parts).collect();
    for_each_task(&mut tasks, |(s0, parts)| {
        let n = parts.len() - 1;
        for (k, part) in parts[..n].iter_mut().enumerate() {
            build_slab(*s0 + k, part);
        }
    });
    for_each_task(&mut tasks, |(s0, parts)| {
        let n = parts.len() - 1;
        build_slab(*s0 + n, &mut parts[n]);
    });
    // The slabs' lists joined in slab order: offsets first, then the copies on the threads.
    let mut fluid_len = 0;
    let mut runs_len = 0;
    for part in slabs.iter() {
        out.slabs.push(super::run_offset(runs_len));
        out.wall.extend_from_slice(&part.list.wall);
        if let Some((_, interface)) = interface.as_mut() {
            interface.append(&part.cross_phase, part.list.fluid.len());
        }
        fluid_len += part.list.fluid.len();
        runs_len += part.list.runs.len();
    }
    out.slabs.push(super::run_offset(runs_len));
    out.fluid.resize(fluid_len, [0; 2]);
    out.runs.resize(runs_len, [0; 2]);
    let mut copies = Vec::with_capacity(slabs.len());
    let (mut fluid, mut runs) = (out.fluid.as_mut_slice(), out.runs.as_mut_slice());
    let mut base = 0;
    for part in slabs.iter() {
        let (f, f_rest) = fluid.split_at_mut(part.list.fluid.len());
        let (r, r_rest) = runs.split_at_mut(part.list.runs.len());
        copies.push((part, f, r, super::run_offset(base)));
        base += part.list.fluid.len();
        (fluid, runs) = (f_rest, r_rest);
    }
    for_each_task(&mut copies, |(part, f, r, base)| {
        f.copy_from_slice(&part.list.fluid);
        for (to, &[i, k]) in r.iter_mut().zip(&part.list.runs) {
            *to = [i, *base + k];
        }
    });
}

/// The chunks of `n_slabs` slabs into `chunks` (the first slab of each, then `n_slabs`): at
/// most [`MAX_CHUNKS`], each of at least 2 slabs (one chunk when there are fewer than 4), with
/// about equal sums of `weight` (the particles of a slab).
fn chunk_slabs(n_slabs: usize, weight: impl Fn(usize) -> usize, chunks: &mut Vec<u32>) {
    chunks.clear();
    chunks.push(0);
    let count = (n_slabs / MIN_CHUNK_SLABS).clamp(1, MAX_CHUNKS);
    let total: usize = (0..n_slabs).map(&weight).sum();
    let mut sum = 0;
    let mut start = 0;
    for s in 0..n_slabs {
        sum += weight(s);
        let done = chunks.len();
        let left = n_slabs - s - 1;
        if done < count && s + 1 - start >= 2 && left >= 2 && sum * count >= done * total.max(1) {
            chunks.push(s as u32 + 1);
            start = s + 1;
        }
    }
    chunks.push(n_slabs as u32);
}

/// Chunks of the build at most: a task per chunk, enough for the threads of a desktop; more
/// threads than chunks idle.
pub const MAX_CHUNKS: usize = 16;

/// Slabs per chunk at least, where the slabs allow (2 is what the writes need; more keeps more
/// of each slab's reads in the cache).
const MIN_CHUNK_SLABS: usize = 3;
