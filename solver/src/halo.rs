//! Ghost particles in the halo cells. Periodic axes are served by shifted images of the owned
//! particles in the first and last interior cell layer; MPI halos append their
//! received copies to the same region the same way, so the pair loop treats every ghost alike.
//!
//! Axes are processed one after another and images of images are made along later axes, which
//! fills the edge and corner halo cells. In a parallel step the images of the owned particles
//! are made before the MPI halo arrives and those of the halo copies after it
//! ([`add_periodic_ghosts_from`]); together they are the same set of images.

use crate::cells::CellList;
use crate::grid::Grid;
use crate::particles::Particles;

/// Append periodic images of the owned particles (after [`crate::cells::Compactor::compact`]),
/// extending `cells.cell_of` with the halo cell of every image.
pub fn add_periodic_ghosts<const D: usize>(
    parts: &mut Particles<D>,
    grid: &Grid<D>,
    cells: &mut CellList,
) {
    add_periodic_ghosts_from(parts, grid, cells, 0);
}

/// Append periodic images of the particles `start..` (and of their images along earlier axes)
/// only: the images of the MPI halo copies, which arrive after those of the owned particles.
pub fn add_periodic_ghosts_from<const D: usize>(
    parts: &mut Particles<D>,
    grid: &Grid<D>,
    cells: &mut CellList,
    start: usize,
) {
    for d in 0..D {
        if !grid.periodic[d] {
            continue;
        }
        let n = grid.n[d];
        let count = parts.len();
        for k in start..count {
            let c = grid.coords(cells.cell_of[k] as usize);
            let src = if k < parts.n_real {
                k
            } else {
                parts.ghost_source[k - parts.n_real] as usize
            };
            if c[d] == 1 {
                let mut x = parts.pos[k];
                x[d] += grid.length[d];
                let mut cg = c;
                cg[d] = n + 1;
                parts.push_ghost(src, x);
                cells.cell_of.push(grid.linear(&cg) as u32);
            }
            if c[d] == n {
                let mut x = parts.pos[k];
                x[d] -= grid.length[d];
                let mut cg = c;
                cg[d] = 0;
                parts.push_ghost(src, x);
                cells.cell_of.push(grid.linear(&cg) as u32);
            }
        }
    }
}
