//! Smoothing kernels, chosen as a type parameter of the solver (never a run-time branch inside
//! the pair loop); their formulas, defaults and the lattice normalization: docs/physics/kernels.md.
//!
//! Both kernels are normalized in `D` dimensions. The pair loops need `W(r)` (density) and
//! `F(r) = W'(r) / r` (forces: `∇W = F(r) r_ij`, and the viscous term `W' v_ij / r = F v_ij`), so
//! the force pass never divides by `r`.

use crate::math::Real;
use std::f64::consts::PI;

/// A radially symmetric smoothing kernel with compact support.
pub trait Kernel<const D: usize>: Copy + Send + Sync + 'static {
    /// Name in case files and file attributes.
    const NAME: &'static str;
    /// Default smoothing length in units of dx.
    const DEFAULT_H_FACTOR: Real;
    /// Support radius in units of h.
    const SUPPORT: Real;
    fn new(h: Real) -> Self;
    fn h(&self) -> Real;
    /// Cut-off radius (support) in length units.
    fn cutoff(&self) -> Real {
        Self::SUPPORT * self.h()
    }
    /// W(r) for 0 ≤ r; zero beyond the support.
    fn w(&self, r: Real) -> Real;
    /// W'(r) / r (≤ 0), finite at r → 0; zero beyond the support.
    fn grad_factor(&self, r: Real) -> Real;
    /// The dimensionless shape of W'/r in `f32` at q = r/h: W'(r)/r =
    /// [`Kernel::grad_shape_scale`] × `grad_shape(r/h)`, for the `f32` force pass
    /// ([`crate::physics::forces`]). Of order one on the support, zero beyond it.
    fn grad_shape(&self, q: f32) -> f32;
    /// The dimensional factor of [`Kernel::grad_shape`] (−5 α / h² for both kernels).
    fn grad_shape_scale(&self) -> Real;
}

/// Wendland C2: W(q) = α_D (1 − q/2)⁴ (2q + 1), support 2h. Branch-free.
#[derive(Clone, Copy, Debug)]
pub struct Wendland {
    h: Real,
    inv_h: Real,
    alpha: Real,
    /// −5 α / h², the prefactor of W'/r.
    grad_prefactor: Real,
}

impl<const D: usize> Kernel<D> for Wendland {
    const NAME: &'static str = "wendland";
    const DEFAULT_H_FACTOR: Real = 1.3;
    const SUPPORT: Real = 2.0;

    fn new(h: Real) -> Self {
        let alpha = match D {
            2 => 7.0 / (4.0 * PI * h * h),
            3 => 21.0 / (16.0 * PI * h * h * h),
            _ => panic!("dimension {D} is not supported"),
        };
        Wendland {
            h,
            inv_h: 1.0 / h,
            alpha,
            grad_prefactor: -5.0 * alpha / (h * h),
        }
    }

    fn h(&self) -> Real {
        self.h
    }

    #[inline(always)]
    fn w(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        let t = (1.0 - 0.5 * q).max(0.0);
        let t2 = t * t;
        self.alpha * t2 * t2 * (2.0 * q + 1.0)
    }

    #[inline(always)]
    fn grad_factor(&self, r: Real) -> Real {
        // d/dq[(1 − q/2)⁴ (2q + 1)] = −5 q (1 − q/2)³, so W'/r = −5 α (1 − q/2)³ / h².
        let t = (1.0 - 0.5 * r * self.inv_h).max(0.0);
        self.grad_prefactor * t * t * t
    }

    #[inline(always)]
    fn grad_shape(&self, q: f32) -> f32 {
        let t = (1.0 - 0.5 * q).max(0.0);
        t * t * t
    }

    fn grad_shape_scale(&self) -> Real {
        self.grad_prefactor
    }
}

/// Quintic spline (Morris 1997): W(q) = α_D [(3−q)⁵₊ − 6(2−q)⁵₊ + 15(1−q)⁵₊], support 3h.
#[derive(Clone, Copy, Debug)]
pub struct Quintic {
    h: Real,
    inv_h: Real,
    alpha: Real,
}

impl<const D: usize> Kernel<D> for Quintic {
    const NAME: &'static str = "quintic";
    const DEFAULT_H_FACTOR: Real = 1.0;
    const SUPPORT: Real = 3.0;

    fn new(h: Real) -> Self {
        let alpha = match D {
            2 => 7.0 / (478.0 * PI * h * h),
            3 => 1.0 / (120.0 * PI * h * h * h),
            _ => panic!("dimension {D} is not supported"),
        };
        Quintic {
            h,
            inv_h: 1.0 / h,
            alpha,
        }
    }

    fn h(&self) -> Real {
        self.h
    }

    #[inline(always)]
    fn w(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        let a = (3.0 - q).max(0.0);
        let b = (2.0 - q).max(0.0);
        let c = (1.0 - q).max(0.0);
        let p5 = |x: Real| {
            let x2 = x * x;
            x2 * x2 * x
        };
        self.alpha * (p5(a) - 6.0 * p5(b) + 15.0 * p5(c))
    }

    #[inline(always)]
    fn grad_factor(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        let a = (3.0 - q).max(0.0);
        let b = (2.0 - q).max(0.0);
        let c = (1.0 - q).max(0.0);
        let p4 = |x: Real| {
            let x2 = x * x;
            x2 * x2
        };
        let dwdq = -5.0 * self.alpha * (p4(a) - 6.0 * p4(b) + 15.0 * p4(c));
        // The bracket vanishes like q at q → 0, so W'/r stays finite; guard the 0/0 at r = 0.
        if r > 0.0 {
            dwdq * self.inv_h / r
        } else {
            0.0
        }
    }

    #[inline(always)]
    fn grad_shape(&self, q: f32) -> f32 {
        let a = (3.0 - q).max(0.0);
        let b = (2.0 - q).max(0.0);
        let c = (1.0 - q).max(0.0);
        let p4 = |x: f32| {
            let x2 = x * x;
            x2 * x2
        };
        let bracket = p4(a) - 6.0 * p4(b) + 15.0 * p4(c);
        if q > 0.0 {
            bracket / q
        } else {
            0.0
        }
    }

    fn grad_shape_scale(&self) -> Real {
        -5.0 * self.alpha / (self.h * self.h)
    }
}

/// Σ_j W(|r_j|) over an infinite square (cubic) lattice of spacing `dx`, self included: the
/// number density of a particle inside a lattice-filled region. Masses m = ρ₀ / σ_lattice make
/// the initial lattice exactly at rest density (the plain ρ₀ dx^D would be off by the lattice
/// quadrature error of the kernel, ~0.1–1 %, which with the stiff Tait equation is a pressure of
/// the order of ρ g H).
pub fn lattice_number_density<const D: usize, K: Kernel<D>>(kernel: &K, dx: Real) -> Real {
    lattice_sum::<D, K>(kernel, dx, |r2| kernel.w(r2.sqrt()))
}

/// Σ_j term(|r_j|²) over the lattice points of spacing `dx` within the cut-off cube, self
/// included.
fn lattice_sum<const D: usize, K: Kernel<D>>(
    kernel: &K,
    dx: Real,
    term: impl Fn(Real) -> Real,
) -> Real {
    let n = (kernel.cutoff() / dx).ceil() as i64;
    let side = (2 * n + 1) as usize;
    let mut sum = 0.0;
    for k in 0..side.pow(D as u32) {
        let mut r2 = 0.0;
        let mut rest = k;
        for _ in 0..D {
            let o = (rest % side) as i64 - n;
            rest /= side;
            r2 += (o as Real * dx).powi(2);
        }
        sum += term(r2);
    }
    sum
}

/// M = −(1/D) Σ_j V F(r_j) r_j² over the lattice (V = 1/σ_lattice, F = W'/r): the factor by
/// which the discrete gradient and Laplacian operators on a lattice of spacing `dx` differ from
/// the exact ones (1 in the continuum; 0.964 for Wendland at h = 1.3 dx in 2D, 0.970 in 3D).
/// Dividing the kernel gradient by M makes pressure gradients and viscous stresses exact for
/// linear and quadratic fields on the lattice; without it a Poiseuille profile is 3.8 % fast and
/// hydrostatic pressure 3.8 % high at any resolution, since h/dx is fixed.
pub fn lattice_gradient_moment<const D: usize, K: Kernel<D>>(kernel: &K, dx: Real) -> Real {
    let volume = 1.0 / lattice_number_density::<D, K>(kernel, dx);
    let sum = lattice_sum::<D, K>(kernel, dx, |r2| volume * kernel.grad_factor(r2.sqrt()) * r2);
    -sum / D as Real
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ W dV over the support by the midpoint rule in radius (exact geometry factor).
    fn integral<const D: usize, K: Kernel<D>>(k: &K) -> Real {
        let n = 200_000;
        let rc = k.cutoff();
        let dr = rc / n as Real;
        (0..n)
            .map(|i| {
                let r = (i as Real + 0.5) * dr;
                let shell = if D == 2 {
                    2.0 * PI * r
                } else {
                    4.0 * PI * r * r
                };
                k.w(r) * shell * dr
            })
            .sum()
    }

    fn check_kernel<const D: usize, K: Kernel<D>>() {
        let h = 0.37;
        let k = K::new(h);
        let s = integral::<D, K>(&k);
        assert!((s - 1.0).abs() < 1e-9, "{} D={D}: ∫W = {s}", K::NAME);
        for i in 1..100 {
            let r = k.cutoff() * i as Real / 100.0;
            let e = 1e-6 * h;
            let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
            let analytic = k.grad_factor(r) * r;
            assert!(
                (fd - analytic).abs() < 1e-6 * k.w(0.0) / h,
                "{} D={D} r={r}: fd {fd} analytic {analytic}",
                K::NAME
            );
        }
        assert_eq!(k.w(k.cutoff() * 1.01), 0.0);
        assert_eq!(k.grad_factor(k.cutoff() * 1.01), 0.0);
        assert_eq!(k.grad_shape(K::SUPPORT as f32 * 1.01), 0.0);
    }

    /// The `f32` shape times its scale is W'/r to a few `f32` roundings (the arithmetic of a
    /// dozen operations, each within half an ulp) of the largest |W'/r| on the support,
    /// wherever a lattice neighbour can sit (q ≥ 0.2).
    fn check_grad_shape<const D: usize, K: Kernel<D>>() {
        let h = 0.37;
        let k = K::new(h);
        let peak = (0..=300)
            .map(|i| k.grad_factor(k.cutoff() * i as Real / 300.0).abs())
            .fold(0.0, Real::max);
        for i in 0..=300 {
            let q = 0.2 + (K::SUPPORT - 0.2) * i as Real / 300.0;
            let shaped = k.grad_shape_scale() * k.grad_shape(q as f32) as Real;
            let exact = k.grad_factor(q * h);
            assert!(
                (shaped - exact).abs() <= 64.0 * f32::EPSILON as Real * peak,
                "{} D={D} q={q}: f32 shape {shaped} against {exact}",
                K::NAME
            );
        }
    }

    #[test]
    fn f32_gradient_shapes_match_the_f64_gradient_factors() {
        check_grad_shape::<2, Wendland>();
        check_grad_shape::<3, Wendland>();
        check_grad_shape::<2, Quintic>();
        check_grad_shape::<3, Quintic>();
    }

    #[test]
    fn kernels_are_normalized_and_derivatives_match_finite_differences() {
        check_kernel::<2, Wendland>();
        check_kernel::<3, Wendland>();
        check_kernel::<2, Quintic>();
        check_kernel::<3, Quintic>();
    }

    #[test]
    fn lattice_gradient_moment_is_close_to_one() {
        let dx = 0.1;
        let m2 =
            lattice_gradient_moment::<2, Wendland>(&<Wendland as Kernel<2>>::new(1.3 * dx), dx);
        assert!((m2 - 0.9638).abs() < 1e-3, "{m2}");
        let m3 =
            lattice_gradient_moment::<3, Wendland>(&<Wendland as Kernel<3>>::new(1.3 * dx), dx);
        assert!((m3 - 0.9697).abs() < 1e-3, "{m3}");
    }

    #[test]
    fn lattice_density_is_close_to_one_over_cell_volume() {
        let dx = 0.1;
        let w = lattice_number_density::<2, Wendland>(&<Wendland as Kernel<2>>::new(1.3 * dx), dx);
        assert!((w * dx * dx - 1.0).abs() < 0.02, "{}", w * dx * dx);
        let q = lattice_number_density::<3, Quintic>(&<Quintic as Kernel<3>>::new(dx), dx);
        assert!(
            (q * dx * dx * dx - 1.0).abs() < 0.02,
            "{}",
            q * dx * dx * dx
        );
    }
}
