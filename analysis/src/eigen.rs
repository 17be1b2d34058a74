//! Eigenvalues of small symmetric matrices (gyration tensors).

use crate::math::Real;

/// Eigenvalues of a symmetric 3×3 matrix, ascending (cyclic Jacobi rotations).
pub fn symmetric_eigenvalues3(m: [[Real; 3]; 3]) -> [Real; 3] {
    let mut a = m;
    for _sweep in 0..50 {
        let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        let diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
        if off <= Real::EPSILON * Real::EPSILON * diag || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A ← Jᵀ A J with the rotation J in the (p, q) plane.
            for k in 0..3 {
                let akp = a[k][p];
                let akq = a[k][q];
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let apk = a[p][k];
                let aqk = a[q][k];
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
        }
    }
    let mut e = [a[0][0], a[1][1], a[2][2]];
    e.sort_by(Real::total_cmp);
    e
}

/// Eigenvalues of the symmetric 2×2 matrix `[[a, b], [b, c]]`, ascending.
pub fn symmetric_eigenvalues2(a: Real, b: Real, c: Real) -> [Real; 2] {
    let mean = 0.5 * (a + c);
    let r = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    [mean - r, mean + r]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotated_diagonal_matrix_recovers_its_eigenvalues() {
        // R diag(1, 4, 9) Rᵀ for a rotation about (1, 1, 1)/√3 by 0.7 rad.
        let (s, c) = (0.7f64).sin_cos();
        let u = [1.0 / 3f64.sqrt(); 3];
        let mut r = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                let cross = match (i, j) {
                    (0, 1) => -u[2],
                    (0, 2) => u[1],
                    (1, 0) => u[2],
                    (1, 2) => -u[0],
                    (2, 0) => -u[1],
                    (2, 1) => u[0],
                    _ => 0.0,
                };
                r[i][j] = if i == j { c } else { 0.0 } + (1.0 - c) * u[i] * u[j] + s * cross;
            }
        }
        let d = [1.0, 4.0, 9.0];
        let mut m = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = (0..3).map(|k| r[i][k] * d[k] * r[j][k]).sum();
            }
        }
        let e = symmetric_eigenvalues3(m);
        for k in 0..3 {
            assert!((e[k] - d[k]).abs() < 1e-12, "{e:?}");
        }
        let e2 = symmetric_eigenvalues2(2.0, 1.0, 2.0);
        assert!((e2[0] - 1.0).abs() < 1e-15 && (e2[1] - 3.0).abs() < 1e-15);
    }
}
