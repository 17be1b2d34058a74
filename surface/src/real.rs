//! This crate's numeric seam: the floating type and the point types of both dimensions.
//!
//! `Real` is the element type of the file schema's floating-point columns, so meshes are built
//! in the type the particles are stored in.

/// Floating type of every coordinate and metric in this crate.
pub use sph_h5part::schema::Real;
/// A point (or vector) in 3D.
pub type Point3 = [Real; 3];
/// A point (or vector) in 2D.
pub type Point2 = [Real; 2];

#[inline(always)]
pub(crate) fn sub(a: Point3, b: Point3) -> Point3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
pub(crate) fn dot(a: Point3, b: Point3) -> Real {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
pub(crate) fn cross(a: Point3, b: Point3) -> Point3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
pub(crate) fn norm2(a: Point3) -> Real {
    dot(a, a)
}
