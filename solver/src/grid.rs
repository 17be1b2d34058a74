//! The search grid: cells of edge ≥ cut-off over the domain box, plus one halo layer of cells
//! on every side that holds ghost particles (periodic images and MPI halo particles).
//!
//! Cell coordinates run 0..=n+1 per axis: 0 and n+1 are halo cells, 1..=n interior. Because a
//! cell is at least one cut-off wide, every neighbour of a particle lies in its own cell or one
//! of the 3^D − 1 adjacent cells.

use crate::math::{Real, Vector};

#[derive(Clone, Debug)]
pub struct Grid<const D: usize> {
    pub lo: Vector<D>,
    pub hi: Vector<D>,
    pub length: Vector<D>,
    pub periodic: [bool; D],
    /// Interior cells per axis.
    pub n: [usize; D],
    /// Cells per axis including the two halo layers (n + 2).
    pub dims: [usize; D],
    pub cell_size: Vector<D>,
    inv_cell_size: Vector<D>,
    strides: [usize; D],
    /// The whole domain box, which [`Grid::wrap`] and [`Grid::contains`] refer to: the grid's own
    /// box, or the global box when the grid covers one rank's sub-domain ([`Grid::sub_grid`]).
    pub domain: DomainBox<D>,
}

/// The simulation box: bounds and periodic axes.
#[derive(Clone, Debug)]
pub struct DomainBox<const D: usize> {
    pub lo: Vector<D>,
    pub hi: Vector<D>,
    pub length: Vector<D>,
    pub periodic: [bool; D],
}

impl<const D: usize> Grid<D> {
    /// Grid over `[lo, hi]` with cells no smaller than `cutoff`.
    pub fn new(lo: Vector<D>, hi: Vector<D>, periodic: [bool; D], cutoff: Real) -> Self {
        let length: Vector<D> = std::array::from_fn(|d| hi[d] - lo[d]);
        let n: [usize; D] = std::array::from_fn(|d| ((length[d] / cutoff).floor() as usize).max(1));
        let dims: [usize; D] = std::array::from_fn(|d| n[d] + 2);
        let cell_size: Vector<D> = std::array::from_fn(|d| length[d] / n[d] as Real);
        let inv_cell_size = std::array::from_fn(|d| 1.0 / cell_size[d]);
        let mut strides = [1usize; D];
        for d in 1..D {
            strides[d] = strides[d - 1] * dims[d - 1];
        }
        Grid {
            lo,
            hi,
            length,
            periodic,
            n,
            dims,
            cell_size,
            inv_cell_size,
            strides,
            domain: DomainBox {
                lo,
                hi,
                length,
                periodic,
            },
        }
    }

    /// The search grid of the sub-box `[lo, hi]` of this grid's domain (one rank's sub-domain):
    /// `imaged[d]` says which axes keep local periodic images (periodic axes not split among
    /// ranks). Wrapping and containment still refer to the whole domain.
    pub fn sub_grid(&self, lo: Vector<D>, hi: Vector<D>, imaged: [bool; D], cutoff: Real) -> Self {
        let mut g = Grid::new(lo, hi, imaged, cutoff);
        g.domain = self.domain.clone();
        g
    }

    pub fn cell_count(&self) -> usize {
        self.dims.iter().product()
    }

    /// Interior cell coordinates of a point inside the box (clamped onto the interior, so a
    /// point exactly on `hi` belongs to the last interior cell).
    #[inline(always)]
    pub fn interior_coords(&self, x: &Vector<D>) -> [usize; D] {
        std::array::from_fn(|d| {
            let c = ((x[d] - self.lo[d]) * self.inv_cell_size[d]).floor();
            (c.max(0.0) as usize).min(self.n[d] - 1) + 1
        })
    }

    #[inline(always)]
    pub fn linear(&self, c: &[usize; D]) -> usize {
        let mut l = 0;
        for d in 0..D {
            l += c[d] * self.strides[d];
        }
        l
    }

    #[inline(always)]
    pub fn coords(&self, mut l: usize) -> [usize; D] {
        let mut c = [0usize; D];
        for d in 0..D {
            c[d] = l % self.dims[d];
            l /= self.dims[d];
        }
        c
    }

    #[inline(always)]
    pub fn is_interior(&self, c: &[usize; D]) -> bool {
        (0..D).all(|d| c[d] >= 1 && c[d] <= self.n[d])
    }

    /// The neighbour of cell `c` at `offset`, if it lies on the grid.
    #[inline(always)]
    pub fn offset(&self, c: &[usize; D], offset: &[isize; D]) -> Option<[usize; D]> {
        let mut out = [0usize; D];
        for d in 0..D {
            let v = c[d] as isize + offset[d];
            if v < 0 || v >= self.dims[d] as isize {
                return None;
            }
            out[d] = v as usize;
        }
        Some(out)
    }

    /// Is `x` inside the box along every non-periodic axis?
    pub fn contains(&self, x: &Vector<D>) -> bool {
        let b = &self.domain;
        (0..D).all(|d| b.periodic[d] || (x[d] >= b.lo[d] && x[d] <= b.hi[d]))
    }

    /// Wrap a position into `[lo, hi)` along the periodic axes.
    #[inline(always)]
    pub fn wrap(&self, x: &mut Vector<D>) {
        let b = &self.domain;
        for d in 0..D {
            if b.periodic[d] && (x[d] < b.lo[d] || x[d] >= b.hi[d]) {
                let mut v = b.lo[d] + (x[d] - b.lo[d]).rem_euclid(b.length[d]);
                if v >= b.hi[d] {
                    v -= b.length[d];
                }
                x[d] = v;
            }
        }
    }
}

/// All offsets in {−1, 0, 1}^D except zero.
pub fn full_stencil<const D: usize>() -> Vec<[isize; D]> {
    let mut out = Vec::new();
    let total = 3usize.pow(D as u32);
    for k in 0..total {
        let mut o = [0isize; D];
        let mut r = k;
        for d in 0..D {
            o[d] = (r % 3) as isize - 1;
            r /= 3;
        }
        if o.iter().any(|&v| v != 0) {
            out.push(o);
        }
    }
    out
}

/// The half neighbourhood: offsets whose last non-zero component is positive (4 in 2D, 13 in
/// 3D). Together with the cell itself, each unordered pair of adjacent cells appears once.
pub fn half_stencil<const D: usize>() -> Vec<[isize; D]> {
    full_stencil::<D>()
        .into_iter()
        .filter(|o| o.iter().rev().find(|&&v| v != 0).is_some_and(|&v| v > 0))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_stencil_sizes_and_antisymmetry() {
        assert_eq!(half_stencil::<2>().len(), 4);
        assert_eq!(half_stencil::<3>().len(), 13);
        let h = half_stencil::<3>();
        for o in &h {
            let neg = o.map(|v| -v);
            assert!(!h.contains(&neg));
        }
    }

    #[test]
    fn wrap_and_cells() {
        let g = Grid::<2>::new([0.0, 0.0], [1.0, 2.0], [true, false], 0.3);
        assert_eq!(g.n, [3, 6]);
        let mut x = [1.25, 0.5];
        g.wrap(&mut x);
        assert!((x[0] - 0.25).abs() < 1e-15);
        let mut y = [-0.25, 0.5];
        g.wrap(&mut y);
        assert!((y[0] - 0.75).abs() < 1e-15);
        assert_eq!(g.interior_coords(&[1.0, 2.0]), [3, 6]);
        let c = g.interior_coords(&[0.5, 1.0]);
        assert_eq!(g.coords(g.linear(&c)), c);
    }
}
