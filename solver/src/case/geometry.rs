//! Geometry primitives as signed distance functions (negative inside): boxes and polygons in
//! 2D; boxes, capped cylinders, spheres and polygons extruded along z in 3D. Fluid regions take
//! the lattice points inside a shape; wall regions take the points within the wall thickness
//! of its surface, on the chosen side. Plain signed distances are exact for these shapes and
//! need no dependency.

// `!(x > 0.0)` is deliberate in value checks: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::math::Real;
use serde::Deserialize;

/// A shape of a case file, tagged by `type`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Shape {
    /// Axis-aligned box (2 or 3 components).
    Box { min: Vec<Real>, max: Vec<Real> },
    /// Simple polygon in the xy plane (2D only), vertices in order.
    Polygon { points: Vec<[Real; 2]> },
    /// Capped cylinder from `start` to `end` (3D).
    Cylinder {
        start: [Real; 3],
        end: [Real; 3],
        radius: Real,
    },
    /// Sphere (3D).
    Sphere { centre: [Real; 3], radius: Real },
    /// Disc (2D).
    Circle { centre: [Real; 2], radius: Real },
    /// Polygon in the xy plane extruded from `z_min` to `z_max` (3D).
    ExtrudedPolygon {
        points: Vec<[Real; 2]>,
        z_min: Real,
        z_max: Real,
    },
}

/// Combine an outward distance pair into the exact distance of an intersection of two slabs.
fn combine(a: Real, b: Real) -> Real {
    let outside = (a.max(0.0).powi(2) + b.max(0.0).powi(2)).sqrt();
    outside + a.max(b).min(0.0)
}

fn polygon_distance(points: &[[Real; 2]], p: [Real; 2]) -> Real {
    let mut d2 = Real::INFINITY;
    let mut inside = false;
    let n = points.len();
    for k in 0..n {
        let a = points[k];
        let b = points[(k + 1) % n];
        let e = [b[0] - a[0], b[1] - a[1]];
        let w = [p[0] - a[0], p[1] - a[1]];
        let t = ((w[0] * e[0] + w[1] * e[1]) / (e[0] * e[0] + e[1] * e[1])).clamp(0.0, 1.0);
        let q = [w[0] - t * e[0], w[1] - t * e[1]];
        d2 = d2.min(q[0] * q[0] + q[1] * q[1]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    if inside {
        -d2.sqrt()
    } else {
        d2.sqrt()
    }
}

impl Shape {
    /// Human-readable type name (as in the case file).
    pub fn type_name(&self) -> &'static str {
        match self {
            Shape::Box { .. } => "box",
            Shape::Polygon { .. } => "polygon",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Sphere { .. } => "sphere",
            Shape::Circle { .. } => "circle",
            Shape::ExtrudedPolygon { .. } => "extruded-polygon",
        }
    }

    /// Problems with this shape in a `dimension`-D case, as (sub-key, message).
    pub fn check(&self, dimension: usize) -> Result<(), (String, String)> {
        let fail = |k: &str, m: String| Err((k.to_string(), m));
        match self {
            Shape::Box { min, max } => {
                if min.len() != dimension || max.len() != dimension {
                    return fail(
                        "min",
                        format!("a box needs {dimension} components in min and max"),
                    );
                }
                if min.iter().zip(max).any(|(a, b)| !(a < b)) {
                    return fail("max", "box max must exceed min on every axis".into());
                }
            }
            Shape::Polygon { points } => {
                if dimension != 2 {
                    return fail(
                        "type",
                        "polygon is a 2D shape (use extruded-polygon in 3D)".into(),
                    );
                }
                if points.len() < 3 {
                    return fail("points", "a polygon needs at least 3 points".into());
                }
            }
            Shape::Cylinder { start, end, radius } => {
                if dimension != 3 {
                    return fail("type", "cylinder is a 3D shape".into());
                }
                if !(*radius > 0.0) || start == end {
                    return fail(
                        "radius",
                        "a cylinder needs radius > 0 and start ≠ end".into(),
                    );
                }
            }
            Shape::Sphere { radius, .. } => {
                if dimension != 3 {
                    return fail("type", "sphere is a 3D shape".into());
                }
                if !(*radius > 0.0) {
                    return fail("radius", "radius must be > 0".into());
                }
            }
            Shape::Circle { radius, .. } => {
                if dimension != 2 {
                    return fail("type", "circle is a 2D shape (use sphere in 3D)".into());
                }
                if !(*radius > 0.0) {
                    return fail("radius", "radius must be > 0".into());
                }
            }
            Shape::ExtrudedPolygon {
                points,
                z_min,
                z_max,
            } => {
                if dimension != 3 {
                    return fail("type", "extruded-polygon is a 3D shape".into());
                }
                if points.len() < 3 {
                    return fail("points", "a polygon needs at least 3 points".into());
                }
                if !(z_min < z_max) {
                    return fail("z_max", "z_max must exceed z_min".into());
                }
            }
        }
        Ok(())
    }

    /// Signed distance of `p` (3 components; 2D cases pass z = 0) to the surface.
    pub fn signed_distance(&self, p: [Real; 3]) -> Real {
        match self {
            Shape::Box { min, max } => {
                let mut outside2 = 0.0;
                let mut inside = Real::NEG_INFINITY;
                for d in 0..min.len() {
                    let c = 0.5 * (min[d] + max[d]);
                    let q = (p[d] - c).abs() - 0.5 * (max[d] - min[d]);
                    outside2 += q.max(0.0).powi(2);
                    inside = inside.max(q);
                }
                outside2.sqrt() + inside.min(0.0)
            }
            Shape::Polygon { points } => polygon_distance(points, [p[0], p[1]]),
            Shape::Sphere { centre, radius } => {
                let d: Real = (0..3).map(|k| (p[k] - centre[k]).powi(2)).sum();
                d.sqrt() - radius
            }
            Shape::Circle { centre, radius } => {
                ((p[0] - centre[0]).powi(2) + (p[1] - centre[1]).powi(2)).sqrt() - radius
            }
            Shape::Cylinder { start, end, radius } => {
                let a: [Real; 3] = std::array::from_fn(|k| end[k] - start[k]);
                let len = (a.iter().map(|v| v * v).sum::<Real>()).sqrt();
                let w: [Real; 3] = std::array::from_fn(|k| p[k] - start[k]);
                let t = (0..3).map(|k| w[k] * a[k]).sum::<Real>() / len;
                let radial2 = (w.iter().map(|v| v * v).sum::<Real>() - t * t).max(0.0);
                combine(radial2.sqrt() - radius, (-t).max(t - len))
            }
            Shape::ExtrudedPolygon {
                points,
                z_min,
                z_max,
            } => combine(
                polygon_distance(points, [p[0], p[1]]),
                (z_min - p[2]).max(p[2] - z_max),
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_distances_of_the_primitives() {
        let b = Shape::Box {
            min: vec![0.0, 0.0],
            max: vec![2.0, 1.0],
        };
        assert!((b.signed_distance([1.0, 0.5, 0.0]) + 0.5).abs() < 1e-15);
        assert!((b.signed_distance([3.0, 2.0, 0.0]) - 2.0f64.sqrt()).abs() < 1e-15);
        let sq = Shape::Polygon {
            points: vec![[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]],
        };
        for p in [
            [1.0, 0.5, 0.0],
            [3.0, 2.0, 0.0],
            [-0.5, 0.2, 0.0],
            [1.9, 0.9, 0.0],
        ] {
            assert!(
                (sq.signed_distance(p) - b.signed_distance(p)).abs() < 1e-14,
                "{p:?}"
            );
        }
        let c = Shape::Cylinder {
            start: [0.0, 0.0, 0.0],
            end: [0.0, 0.0, 2.0],
            radius: 1.0,
        };
        assert!((c.signed_distance([0.0, 0.0, 1.0]) + 1.0).abs() < 1e-15);
        assert!((c.signed_distance([3.0, 0.0, 1.0]) - 2.0).abs() < 1e-15);
        assert!((c.signed_distance([0.0, 0.0, 3.0]) - 1.0).abs() < 1e-15);
        assert!((c.signed_distance([4.0, 0.0, 6.0]) - 5.0).abs() < 1e-12);
        let s = Shape::Sphere {
            centre: [1.0, 1.0, 1.0],
            radius: 0.5,
        };
        assert!((s.signed_distance([1.0, 1.0, 2.0]) - 0.5).abs() < 1e-15);
        let e = Shape::ExtrudedPolygon {
            points: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            z_min: 0.0,
            z_max: 1.0,
        };
        assert!(e.signed_distance([0.2, 0.2, 0.5]) < 0.0);
        assert!((e.signed_distance([0.2, 0.2, 2.0]) - 1.0).abs() < 1e-15);
    }
}
