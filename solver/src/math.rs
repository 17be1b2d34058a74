//! This crate's numeric seam: the real type and the fixed-size vectors of dimension `D`.
//!
//! Every module takes the spatial dimension as a const generic `D` (2 or 3) and stores vectors as
//! `Vector<D> = [Real; D]`; the compiler unrolls the component loops, so a 2D run never pays for
//! a third component. Nothing else in the crate spells `f64` or `[f64; 3]` for physics values.
//! The output writes `Real` columns as they are, so `Real` is the file schema's
//! [`sph_h5part::schema::Real`] (checked at compile time in [`crate::io::output`]).

/// The floating-point type of every physical quantity.
pub type Real = f64;

/// A point or vector in `D` dimensions.
pub type Vector<const D: usize> = [Real; D];

/// The zero vector.
#[inline(always)]
pub fn zero<const D: usize>() -> Vector<D> {
    [0.0; D]
}

#[inline(always)]
pub fn sub<const D: usize>(a: &Vector<D>, b: &Vector<D>) -> Vector<D> {
    std::array::from_fn(|d| a[d] - b[d])
}

#[inline(always)]
pub fn add<const D: usize>(a: &Vector<D>, b: &Vector<D>) -> Vector<D> {
    std::array::from_fn(|d| a[d] + b[d])
}

#[inline(always)]
pub fn scale<const D: usize>(a: &Vector<D>, s: Real) -> Vector<D> {
    std::array::from_fn(|d| a[d] * s)
}

#[inline(always)]
pub fn dot<const D: usize>(a: &Vector<D>, b: &Vector<D>) -> Real {
    let mut s = 0.0;
    for d in 0..D {
        s += a[d] * b[d];
    }
    s
}

#[inline(always)]
pub fn norm2<const D: usize>(a: &Vector<D>) -> Real {
    dot(a, a)
}

#[inline(always)]
pub fn norm<const D: usize>(a: &Vector<D>) -> Real {
    norm2(a).sqrt()
}

/// `D` components of a 3-vector given in a case file or a file (the trailing ones are ignored).
pub fn from_slice<const D: usize>(v: &[Real]) -> Vector<D> {
    std::array::from_fn(|d| v.get(d).copied().unwrap_or(0.0))
}

/// Volume of a lattice cell of spacing `dx` (area in 2D).
pub fn cell_volume<const D: usize>(dx: Real) -> Real {
    dx.powi(D as i32)
}
