//! Synthetic particle clouds shared by the integration tests.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Structure-of-arrays cloud.
#[derive(Clone, Default)]
pub struct Cloud {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
}

impl Cloud {
    pub fn push(&mut self, p: [f64; 3]) {
        self.x.push(p[0]);
        self.y.push(p[1]);
        self.z.push(p[2]);
    }
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn positions(&self, dim: sph_analysis::Dim) -> sph_analysis::Positions<'_> {
        sph_analysis::Positions {
            dim,
            x: &self.x,
            y: &self.y,
            z: &self.z,
        }
    }
}

/// `n` uniform points in the unit box (z = 0 in 2D).
pub fn random_cloud(n: usize, three_d: bool, seed: u64) -> Cloud {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut c = Cloud::default();
    for _ in 0..n {
        let z = if three_d { rng.gen::<f64>() } else { 0.0 };
        c.push([rng.gen(), rng.gen(), z]);
    }
    c
}

/// Lattice points (spacing dx) strictly inside a ball (disc in 2D) of radius r about c.
pub fn lattice_ball(c: [f64; 3], r: f64, dx: f64, three_d: bool) -> Cloud {
    let m = (r / dx).ceil() as i64 + 1;
    let mut out = Cloud::default();
    let kz = if three_d { m } else { 0 };
    for i in -m..=m {
        for j in -m..=m {
            for k in -kz..=kz {
                let d = [i as f64 * dx, j as f64 * dx, k as f64 * dx];
                if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < r * r {
                    out.push([c[0] + d[0], c[1] + d[1], c[2] + d[2]]);
                }
            }
        }
    }
    out
}

/// Appends `b` to `a`.
pub fn concat(a: &mut Cloud, b: &Cloud) {
    a.x.extend_from_slice(&b.x);
    a.y.extend_from_slice(&b.y);
    a.z.extend_from_slice(&b.z);
}

/// A fixed random permutation of `0..n`.
pub fn permutation(n: usize, seed: u64) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut p: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.gen_range(0..=i);
        p.swap(i, j);
    }
    p
}
