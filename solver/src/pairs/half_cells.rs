//! The half-cell grid of the default pair build (see the parent module): counting sort of the
//! particles into half cells and the walk over their contiguous x-rows.

use super::{Builder, PairScratch, PairSink};
use crate::cells::CellList;
use crate::grid::Grid;
use crate::math::{Real, Vector};

/// The half cells of the default build: every search-grid cell split in 2 along each axis.
/// Half-cell coordinate f along an axis lies in grid cell f / 2; the interior half cells are
/// 2 ..= 2n + 1.
pub(super) struct FineGrid<const D: usize> {
    dims: [usize; D],
    strides: [usize; D],
    /// Last interior half cell per axis (2n + 1).
    last_interior: [usize; D],
    /// Lower corner of half cell 0 and the half-cell edge: half cell f spans
    /// [origin + f s, origin + (f + 1) s] along each axis.
    origin: Vector<D>,
    edge: Vector<D>,
}

/// One neighbour row of the current half cell: its cells x + m for m in `lo..=hi` (of −2 … 2)
/// start at slot `start[base + m]`; `plane` and `side` give its distance from a point along the
/// other axes (`side[d] (plane[d] − x[d])`, clamped at 0; `side` 0 for the cell's own row).
#[derive(Clone, Debug)]
pub struct Row<const D: usize> {
    base: usize,
    lo: isize,
    hi: isize,
    plane: Vector<D>,
    side: Vector<D>,
}

impl<const D: usize> FineGrid<D> {
    pub(super) fn new(grid: &Grid<D>) -> Self {
        let dims: [usize; D] = std::array::from_fn(|d| 2 * grid.dims[d]);
        let mut strides = [1usize; D];
        for d in 1..D {
            strides[d] = strides[d - 1] * dims[d - 1];
        }
        let edge: Vector<D> = std::array::from_fn(|d| 0.5 * grid.cell_size[d]);
        FineGrid {
            dims,
            strides,
            last_interior: std::array::from_fn(|d| 2 * grid.n[d] + 1),
            origin: std::array::from_fn(|d| grid.lo[d] - 2.0 * edge[d]),
            edge,
        }
    }

    pub(super) fn count(&self) -> usize {
        self.dims.iter().product()
    }

    /// Counting sort of the particles by half cell into `scratch.order` and
    /// `scratch.fine_start`. A particle's half cell is the half of its grid cell (from
    /// `cells.cell_of`, so ghosts stay in the halo cells the halo code put them in) on its
    /// side of the cell's midpoint.
    pub(super) fn sort(
        &self,
        scratch: &mut PairScratch<D>,
        pos: &[Vector<D>],
        cells: &CellList,
        grid: &Grid<D>,
    ) {
        let n_fine = self.count();
        let fine_of = &mut scratch.fine_of;
        fine_of.clear();
        fine_of.extend(cells.cell_of.iter().zip(pos).map(|(&c, x)| {
            let c = grid.coords(c as usize);
            let mut l = 0;
            for d in 0..D {
                let mid = grid.lo[d] + (c[d] as Real - 0.5) * grid.cell_size[d];
                l += (2 * c[d] + (x[d] >= mid) as usize) * self.strides[d];
            }
            l as u32
        }));
        let start = &mut scratch.fine_start;
        start.clear();
        start.resize(n_fine + 1, 0);
        for &f in fine_of.iter() {
            start[f as usize + 1] += 1;
        }
        for f in 0..n_fine {
            start[f + 1] += start[f];
        }
        scratch.fill.clear();
        scratch.fill.extend_from_slice(&start[..n_fine]);
        scratch.order.clear();
        scratch.order.resize(fine_of.len(), 0);
        for (i, &f) in fine_of.iter().enumerate() {
            let slot = &mut scratch.fill[f as usize];
            scratch.order[*slot as usize] = i as u32;
            *slot += 1;
        }
    }

    /// Slabs of the threaded build ([`super::slabs`]): one grid cell (two half cells) thick
    /// along the last axis, halo cells included.
    pub(super) fn slab_count(&self) -> usize {
        self.dims[D - 1] / 2
    }

    /// The half cells of slab `s`, a range of linear indices (the last axis is the slowest).
    pub(super) fn slab_cells(&self, s: usize) -> std::ops::Range<usize> {
        let layer = self.strides[D - 1];
        2 * s * layer..(2 * s + 2) * layer
    }

    fn is_interior(&self, f: &[usize; D]) -> bool {
        (0..D).all(|d| f[d] >= 2 && f[d] <= self.last_interior[d])
    }

    /// Every pair of slots in half cells at most 2 apart per axis with the first in the half
    /// cells `cells` (all of them: `0..count()`), once, except pairs of two halo particles
    /// (ghost–ghost), tested for the cut-off. The second half cell of a pair is never more than
    /// 2 half cells past the first along the last axis.
    ///
    /// Each particle skips the rows, and trims the ends of the rows, that lie entirely beyond
    /// the cut-off from it (its distance to a row's cells along every axis is known from the
    /// half-cell bounds): in 3D about a fifth of the rows of the corners and a third of the outer
    /// cells drop out. The test keeps a relative margin of 1e-9 on r_c², so a pair within the
    /// cut-off is never skipped by the rounding of the bounds; the pairs stored are exactly those
    /// of the untrimmed rows.
    pub(super) fn traverse<S: PairSink>(
        &self,
        cells: std::ops::Range<usize>,
        start: &[u32],
        row_offsets: &[[isize; D]],
        rows: &mut Vec<Row<D>>,
        b: &mut Builder<'_, D, S>,
    ) {
        let (dx_last, x_last_in) = (self.dims[0] as isize - 1, self.last_interior[0] as isize);
        let rc2 = b.rc2 * (1.0 + 1e-9);
        let s0 = self.edge[0];
        for a in cells {
            let ra = start[a] as usize..start[a + 1] as usize;
            if ra.is_empty() {
                continue;
            }
            let mut fa = [0usize; D];
            let mut rest = a;
            for d in 0..D {
                fa[d] = rest % self.dims[d];
                rest /= self.dims[d];
            }
            let a_interior = self.is_interior(&fa);
            let rows_interior =
                |f: &[usize; D]| (1..D).all(|d| f[d] >= 2 && f[d] <= self.last_interior[d]);
            let fx = fa[0] as isize;
            // The x cells a row may hold: all from an interior cell, only interior ones from a
            // halo cell (ghost–ghost pairs are not needed).
            let (m_lo, m_hi) = if a_interior {
                ((-fx).max(-2), (dx_last - fx).min(2))
            } else {
                ((2 - fx).max(-2), (x_last_in - fx).min(2))
            };
            rows.clear();
            for o in row_offsets {
                let mut fb = fa;
                let mut on_grid = true;
                for d in 1..D {
                    let v = fa[d] as isize + o[d];
                    on_grid &= v >= 0 && v < self.dims[d] as isize;
                    fb[d] = v as usize;
                }
                if !on_grid || (!a_interior && !rows_interior(&fb)) || m_lo > m_hi {
                    continue;
                }
                let base: usize = (0..D).map(|d| fb[d] * self.strides[d]).sum();
                let mut plane = [0.0; D];
                let mut side = [0.0; D];
                for d in 1..D {
                    let lower = self.origin[d] + fa[d] as Real * self.edge[d];
                    if o[d] > 0 {
                        plane[d] = lower + o[d] as Real * self.edge[d];
                        side[d] = 1.0;
                    } else if o[d] < 0 {
                        plane[d] = lower + (o[d] + 1) as Real * self.edge[d];
                        side[d] = -1.0;
                    }
                }
                rows.push(Row {
                    base,
                    lo: m_lo,
                    hi: m_hi,
                    plane,
                    side,
                });
            }
            // The own row: the cell's later particles (interior cells), then the +x cells.
            let own_ok = a_interior || rows_interior(&fa);
            let own_hi = if own_ok { m_hi } else { 0 };
            let x_lower = self.origin[0] + fx as Real * s0;
            let slot = |base: usize, m: isize| start[(base as isize + m) as usize] as usize;
            for k in ra.clone() {
                let xk: [Real; D] = std::array::from_fn(|d| b.xs[d][k]);
                // Squared distances along x to the cells x − 2 … x + 2 (0 for the own cell).
                let below = (xk[0] - x_lower).max(0.0);
                let above = (x_lower + s0 - xk[0]).max(0.0);
                let dist2 = [
                    (below + s0) * (below + s0),
                    below * below,
                    0.0,
                    above * above,
                    (above + s0) * (above + s0),
                ];
                // The cells lo..=hi of a row with their x distance within `room`: dist2 falls
                // towards the own cell (index 2, distance 0) from both ends, so the first and
                // last such cells follow from two comparisons each, without branches.
                let trim = |lo: isize, hi: isize, room: Real| {
                    let far = |k: usize| (dist2[k] >= room) as isize;
                    let l = lo.max(-2 + far(0) + far(1));
                    let h = hi.min(2 - far(4) - far(3));
                    (l, h)
                };
                let run = b.run_start(k);
                let (_, h) = trim(0, own_hi, rc2);
                if a_interior {
                    b.block(k, k + 1..slot(a, h + 1));
                } else {
                    let l = m_lo.max(1);
                    if h >= l {
                        b.block(k, slot(a, l)..slot(a, h + 1));
                    }
                }
                for r in rows.iter() {
                    let mut g2 = 0.0;
                    for d in 1..D {
                        let g = (r.side[d] * (r.plane[d] - xk[d])).max(0.0);
                        g2 += g * g;
                    }
                    if g2 >= rc2 {
                        continue;
                    }
                    let (l, h) = trim(r.lo, r.hi, rc2 - g2);
                    if h >= l {
                        b.block(k, slot(r.base, l)..slot(r.base, h + 1));
                    }
                }
                b.end_run(k, run);
            }
        }
    }
}
