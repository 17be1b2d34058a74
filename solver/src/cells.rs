//! Cell-linked list and the end-of-step compaction.
//!
//! The compaction that drops ghosts (and migrated particles, [`Compactor::compact_dropping`]) writes the kept
//! particles into fresh arrays in cell order: a counting sort by cell that the deletion pass pays
//! for anyway (Braun et al.'s "sorted for free"). With `sorted = false` the data keep their order
//! and only the index list `order` is sorted, which is the ablation the benchmark measures.

use crate::grid::Grid;
use crate::math::{Real, Vector};
use crate::particles::Particles;

/// Particles grouped by cell: `order[cell_start[c]..cell_start[c + 1]]` are the indices of the
/// particles in cell `c`, ascending within a cell.
#[derive(Clone, Debug, Default)]
pub struct CellList {
    pub cell_start: Vec<u32>,
    pub order: Vec<u32>,
    /// Linear cell index of every particle (owned and ghost).
    pub cell_of: Vec<u32>,
    /// Position of every particle inside `order`.
    pub rank: Vec<u32>,
    fill: Vec<u32>,
}

impl CellList {
    /// Counting sort of all particle indices by `cell_of`.
    pub fn build(&mut self, n_cells: usize) {
        let n = self.cell_of.len();
        self.cell_start.clear();
        self.cell_start.resize(n_cells + 1, 0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..n_cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.order.clear();
        self.order.resize(n, 0);
        self.rank.clear();
        self.rank.resize(n, 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.cell_start[..n_cells]);
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.fill[c as usize];
            self.order[*slot as usize] = i as u32;
            self.rank[i] = *slot;
            *slot += 1;
        }
    }

    #[inline(always)]
    pub fn cell(&self, c: usize) -> &[u32] {
        &self.order[self.cell_start[c] as usize..self.cell_start[c + 1] as usize]
    }
}

/// Scratch buffers of the compaction, kept between steps so a step allocates nothing.
#[derive(Clone, Debug, Default)]
pub struct Compactor<const D: usize> {
    counts: Vec<u32>,
    perm: Vec<u32>,
    cells: Vec<u32>,
    vectors: Vec<Vector<D>>,
    reals: Vec<Real>,
    bytes: Vec<u8>,
    ids: Vec<u64>,
}

fn gather<T: Copy>(data: &mut Vec<T>, scratch: &mut Vec<T>, perm: &[u32]) {
    scratch.clear();
    scratch.extend(perm.iter().map(|&k| data[k as usize]));
    std::mem::swap(data, scratch);
}

impl<const D: usize> Compactor<D> {
    /// Drop ghosts, compute the cell of every owned particle and (if `sorted`) reorder the owned
    /// particles into cell order. Leaves the owned particles' cells in `cells.cell_of`.
    pub fn compact(
        &mut self,
        parts: &mut Particles<D>,
        grid: &Grid<D>,
        sorted: bool,
        cells: &mut CellList,
    ) {
        self.compact_dropping(parts, grid, sorted, cells, &[]);
    }

    /// [`Compactor::compact`] that also drops the owned particles `i` with `dropped[i]` (the
    /// particles that migrated to another rank; `dropped` is empty or one flag per owned
    /// particle), in the same gather.
    pub fn compact_dropping(
        &mut self,
        parts: &mut Particles<D>,
        grid: &Grid<D>,
        sorted: bool,
        cells: &mut CellList,
        dropped: &[bool],
    ) {
        parts.truncate_ghosts();
        debug_assert!(dropped.is_empty() || dropped.len() == parts.n_real);
        if !sorted && dropped.contains(&true) {
            self.perm.clear();
            self.perm
                .extend((0..parts.n_real as u32).filter(|&i| !dropped[i as usize]));
            self.gather_owned(parts);
        }
        self.cells.clear();
        self.cells.extend(
            parts
                .pos
                .iter()
                .map(|x| grid.linear(&grid.interior_coords(x)) as u32),
        );
        cells.cell_of.clear();
        if !sorted {
            cells.cell_of.extend_from_slice(&self.cells);
            return;
        }
        let dropped = if dropped.contains(&true) {
            dropped
        } else {
            &[]
        };
        let n_cells = grid.cell_count();
        self.counts.clear();
        self.counts.resize(n_cells + 1, 0);
        let kept = |i: usize| dropped.is_empty() || !dropped[i];
        for (i, &c) in self.cells.iter().enumerate() {
            self.counts[c as usize + 1] += kept(i) as u32;
        }
        for c in 0..n_cells {
            self.counts[c + 1] += self.counts[c];
        }
        self.perm.clear();
        self.perm.resize(self.counts[n_cells] as usize, 0);
        for (i, &c) in self.cells.iter().enumerate() {
            if kept(i) {
                let slot = &mut self.counts[c as usize];
                self.perm[*slot as usize] = i as u32;
                *slot += 1;
            }
        }
        self.gather_owned(parts);
        cells
            .cell_of
            .extend(self.perm.iter().map(|&k| self.cells[k as usize]));
    }

    /// Replace the owned particles by those listed in `self.perm`, in that order (no ghosts).
    fn gather_owned(&mut self, parts: &mut Particles<D>) {
        gather(&mut parts.pos, &mut self.vectors, &self.perm);
        gather(&mut parts.vel, &mut self.vectors, &self.perm);
        gather(&mut parts.acc, &mut self.vectors, &self.perm);
        gather(&mut parts.mass, &mut self.reals, &self.perm);
        gather(&mut parts.phase, &mut self.bytes, &self.perm);
        gather(&mut parts.particle_id, &mut self.ids, &self.perm);
        let n = self.perm.len();
        parts.sigma.resize(n, 0.0);
        parts.rho.resize(n, 0.0);
        parts.p.resize(n, 0.0);
        parts.n_real = n;
    }
}
