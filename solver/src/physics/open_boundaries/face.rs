//! Zero-gradient extrapolation across a buffer face (the open-boundary treatment of Tafuni et
//! al. 2018, reduced to its zeroth order): the fluid particles in the slab one cut-off wide on
//! the fluid side of a face are binned by their transverse position (cloud-in-cell weights on
//! bins dx wide), and a buffer particle reads the weighted mean pressure and velocity of the
//! bins at its own transverse position. The bins are plain sums, so under MPI one `allreduce`
//! makes them global, independent of the rank count up to reassociation.

use crate::math::{Real, Vector};

/// Entries per bin: weight, pressure, then the D velocity components.
const fn stride(d: usize) -> usize {
    d + 2
}

/// Transverse bins of one face.
#[derive(Clone, Debug)]
pub(super) struct FaceBins<const D: usize> {
    /// The axes across the flow direction (D − 1 of them).
    axes: Vec<usize>,
    lo: Vec<Real>,
    count: Vec<usize>,
    width: Real,
    /// `stride(D)` sums per bin, bins row-major over `axes`.
    pub(super) sums: Vec<Real>,
}

impl<const D: usize> FaceBins<D> {
    /// Bins `width` wide over the transverse extent of the box `lo..hi` of a face across
    /// `flow_axis`.
    pub(super) fn new(lo: &Vector<D>, hi: &Vector<D>, flow_axis: usize, width: Real) -> Self {
        let axes: Vec<usize> = (0..D).filter(|&d| d != flow_axis).collect();
        let count: Vec<usize> = axes
            .iter()
            .map(|&d| (((hi[d] - lo[d]) / width).ceil() as usize).max(1))
            .collect();
        let bins: usize = count.iter().product();
        FaceBins {
            lo: axes.iter().map(|&d| lo[d]).collect(),
            axes,
            count,
            width,
            sums: vec![0.0; bins * stride(D)],
        }
    }

    pub(super) fn clear(&mut self) {
        self.sums.iter_mut().for_each(|s| *s = 0.0);
    }

    /// Calls `f(bin, weight)` for the (up to 2^(D−1)) bins whose centres surround `x`.
    fn corners(&self, x: &Vector<D>, mut f: impl FnMut(usize, Real)) {
        let k = self.axes.len();
        let mut base = [0usize; 3];
        let mut frac = [0.0; 3];
        for j in 0..k {
            let n = self.count[j];
            let t = ((x[self.axes[j]] - self.lo[j]) / self.width - 0.5).clamp(0.0, (n - 1) as Real);
            let i0 = (t.floor() as usize).min(n.saturating_sub(2));
            base[j] = i0;
            frac[j] = if n > 1 { t - i0 as Real } else { 0.0 };
        }
        for mask in 0..(1usize << k) {
            let (mut index, mut weight, mut scale) = (0, 1.0, 1);
            for j in (0..k).rev() {
                let up = mask >> j & 1;
                index += (base[j] + up).min(self.count[j] - 1) * scale;
                scale *= self.count[j];
                weight *= if up == 1 { frac[j] } else { 1.0 - frac[j] };
            }
            if weight > 0.0 {
                f(index, weight);
            }
        }
    }

    /// Add a fluid particle at `x` with pressure `p` and velocity `v`.
    pub(super) fn add(&mut self, x: &Vector<D>, p: Real, v: &Vector<D>) {
        let mut sums = std::mem::take(&mut self.sums);
        self.corners(x, |b, w| {
            let s = &mut sums[b * stride(D)..(b + 1) * stride(D)];
            s[0] += w;
            s[1] += w * p;
            for d in 0..D {
                s[2 + d] += w * v[d];
            }
        });
        self.sums = sums;
    }

    /// The weighted mean (pressure, velocity) of the bins around `x`, or `None` where less
    /// than a quarter of a particle's weight lies there (no fluid next to the face).
    pub(super) fn value(&self, x: &Vector<D>) -> Option<(Real, Vector<D>)> {
        let mut acc = [0.0; 5];
        self.corners(x, |b, w| {
            let s = &self.sums[b * stride(D)..(b + 1) * stride(D)];
            for (a, v) in acc.iter_mut().zip(s) {
                *a += w * v;
            }
        });
        if acc[0] < 0.25 {
            return None;
        }
        let inv = 1.0 / acc[0];
        Some((acc[1] * inv, std::array::from_fn(|d| acc[2 + d] * inv)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear field across the face is reproduced exactly between bin centres, and a
    /// transverse position without fluid gives nothing.
    #[test]
    fn bins_reproduce_a_linear_profile() {
        let mut b = FaceBins::<2>::new(&[0.0, 0.0], &[0.1, 1.0], 0, 0.1);
        for k in 0..100 {
            let y = 0.005 + 0.01 * k as Real;
            if y < 0.8 {
                b.add(&[0.05, y], 2.0 * y, &[3.0 * y, 1.0]);
            }
        }
        let (p, v) = b.value(&[0.0, 0.4]).unwrap();
        assert!((p - 0.8).abs() < 1e-12, "{p}");
        assert!((v[0] - 1.2).abs() < 1e-12 && (v[1] - 1.0).abs() < 1e-12);
        assert!(b.value(&[0.0, 0.97]).is_none());
    }

    /// In 3D the bins span both transverse axes: a bilinear field comes back exactly.
    #[test]
    fn bins_span_both_transverse_axes_in_3d() {
        let mut b = FaceBins::<3>::new(&[0.0, 0.0, 0.0], &[1.0, 1.0, 0.1], 2, 0.1);
        for i in 0..50 {
            for j in 0..50 {
                let (x, y) = (0.01 + 0.02 * i as Real, 0.01 + 0.02 * j as Real);
                b.add(&[x, y, 0.05], x + 2.0 * y, &[x, y, 0.0]);
            }
        }
        let (p, v) = b.value(&[0.35, 0.55, 0.1]).unwrap();
        assert!((p - 1.45).abs() < 1e-12, "{p}");
        assert!((v[0] - 0.35).abs() < 1e-12 && (v[1] - 0.55).abs() < 1e-12);
    }
}
