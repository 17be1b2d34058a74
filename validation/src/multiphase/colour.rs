//! The Shepard-normalized liquid colour of a simulation's fluid particles at any point, for
//! the interface-tracing measurements (square droplet, contact angle, tank interface height).

use super::{liquid, offset, Sim};
use sph_solver::kernel::Kernel;
use sph_solver::math::{norm, Real, Vector};

/// The owned fluid particles binned in cells of at least the kernel cut-off, so a query visits
/// the 3^D cells about its point instead of every particle (a contact-angle reading traces
/// ~10⁴ points; brute force over 10⁴ particles made the full-resolution readings cost more
/// than the run).
pub struct ColourField<'a, const D: usize> {
    sim: &'a Sim<D>,
    cut_off: Real,
    bins: [usize; D],
    /// Particle indices by cell, cell after cell; `start[c]..start[c + 1]` is cell c.
    order: Vec<u32>,
    start: Vec<usize>,
}

impl<'a, const D: usize> ColourField<'a, D> {
    pub fn new(sim: &'a Sim<D>) -> Self {
        let cut_off = Kernel::<D>::cutoff(&sim.kernel);
        let g = &sim.grid;
        // Fewer than 3 cells on a periodic axis would visit a cell twice: one cell there.
        let bins: [usize; D] = std::array::from_fn(|d| {
            let n = ((g.length[d] / cut_off).floor() as usize).max(1);
            if g.periodic[d] && n < 3 {
                1
            } else {
                n
            }
        });
        let mut field = ColourField {
            sim,
            cut_off,
            bins,
            order: Vec::new(),
            start: Vec::new(),
        };
        let cells: usize = bins.iter().product();
        let fluid: Vec<(usize, u32)> = (0..sim.parts.n_real)
            .filter(|&i| sim.phases.get(sim.parts.phase[i]).is_fluid())
            .map(|i| (field.cell_of(&sim.parts.pos[i]), i as u32))
            .collect();
        let mut count = vec![0usize; cells + 1];
        for &(c, _) in &fluid {
            count[c + 1] += 1;
        }
        for c in 0..cells {
            count[c + 1] += count[c];
        }
        let mut fill = count.clone();
        field.order = vec![0; fluid.len()];
        for &(c, i) in &fluid {
            field.order[fill[c]] = i;
            fill[c] += 1;
        }
        field.start = count;
        field
    }

    fn coords(&self, x: &Vector<D>) -> [isize; D] {
        let g = &self.sim.grid;
        std::array::from_fn(|d| {
            let mut u = (x[d] - g.lo[d]) / g.length[d];
            if g.periodic[d] {
                u -= u.floor();
            }
            ((u * self.bins[d] as Real).floor() as isize).clamp(0, self.bins[d] as isize - 1)
        })
    }

    fn linear(&self, c: &[isize; D]) -> usize {
        (0..D).fold(0, |l, d| l * self.bins[d] + c[d] as usize)
    }

    fn cell_of(&self, x: &Vector<D>) -> usize {
        self.linear(&self.coords(x))
    }

    /// Σ_j c_j W(x − x_j) V_j / Σ_j W(x − x_j) V_j over the fluid particles (c = 1 liquid,
    /// 0 else; periodic), or 0 where no fluid particle is within the cut-off.
    pub fn at(&self, x: &Vector<D>) -> Real {
        let sim = self.sim;
        let g = &sim.grid;
        let home = self.coords(x);
        let (mut num, mut den) = (0.0, 0.0);
        let reach: [isize; D] = std::array::from_fn(|d| {
            // Cells are at least a cut-off wide, so the neighbours ±1 cover the support.
            if self.bins[d] == 1 {
                0
            } else {
                1
            }
        });
        let span: usize = reach.iter().map(|&r| 2 * r as usize + 1).product();
        'cells: for k in 0..span {
            let mut rest = k;
            let mut c = [0isize; D];
            for d in (0..D).rev() {
                let w = 2 * reach[d] as usize + 1;
                let mut v = home[d] + (rest % w) as isize - reach[d];
                rest /= w;
                let n = self.bins[d] as isize;
                if v < 0 || v >= n {
                    if !g.periodic[d] {
                        continue 'cells;
                    }
                    v = v.rem_euclid(n);
                }
                c[d] = v;
            }
            let l = self.linear(&c);
            for &i in &self.order[self.start[l]..self.start[l + 1]] {
                let i = i as usize;
                let r = norm(&offset(sim, &sim.parts.pos[i], x));
                if r < self.cut_off {
                    let w = Kernel::<D>::w(&sim.kernel, r) / sim.parts.sigma[i];
                    den += w;
                    if liquid(sim, i) {
                        num += w;
                    }
                }
            }
        }
        if den > 0.0 {
            num / den
        } else {
            0.0
        }
    }
}
