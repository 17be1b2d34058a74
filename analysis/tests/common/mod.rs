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

/// Columns of one synthetic H5Part step.
#[derive(Clone, Default)]
pub struct StepData {
    pub time: f64,
    pub cloud: Cloud,
    pub phase: Vec<u8>,
    pub id: Vec<u64>,
    pub velocity: Option<[Vec<f64>; 3]>,
}

impl StepData {
    /// Adds `cloud` with one phase and consecutive ids from `first_id`.
    pub fn add(&mut self, cloud: &Cloud, phase: u8, first_id: u64) {
        concat(&mut self.cloud, cloud);
        self.phase.extend(std::iter::repeat_n(phase, cloud.len()));
        self.id.extend(first_id..first_id + cloud.len() as u64);
    }
}

/// Writes an H5Part file with `dx`, `dimension` and, per step, x y z vx vy vz m rho phase id
/// (m = 1000 dx^D, rho = 1000; velocity = (1, 2, 3) unless given).
pub fn write_h5part(path: &std::path::Path, dx: f64, dim: u64, steps: &[StepData]) {
    let mut w = sph_h5part::Writer::create(path, Default::default()).unwrap();
    w.set_attr("dx", dx).unwrap();
    w.set_attr("dimension", dim).unwrap();
    w.set_attr("phase_rest_density", vec![1.2, 1000.0, 1000.0])
        .unwrap();
    for (k, s) in steps.iter().enumerate() {
        let n = s.cloud.len();
        let mut st = w.begin_step(k as u64, s.time, 10 * k as u64).unwrap();
        st.write("x", &s.cloud.x).unwrap();
        st.write("y", &s.cloud.y).unwrap();
        st.write("z", &s.cloud.z).unwrap();
        let v = s
            .velocity
            .clone()
            .unwrap_or_else(|| [vec![1.0; n], vec![2.0; n], vec![3.0; n]]);
        st.write("vx", &v[0]).unwrap();
        st.write("vy", &v[1]).unwrap();
        st.write("vz", &v[2]).unwrap();
        st.write("m", &vec![1000.0 * dx.powi(dim as i32); n])
            .unwrap();
        st.write("rho", &vec![1000.0; n]).unwrap();
        st.write("phase", &s.phase).unwrap();
        st.write("id", &s.id).unwrap();
        st.commit().unwrap();
    }
    w.finish().unwrap();
}

/// The project's Python (fails, does not skip, when missing).
pub fn python() -> std::path::PathBuf {
    let p = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.venv/bin/python"));
    assert!(
        p.exists(),
        "{} missing: run scripts/setup (make test does)",
        p.display()
    );
    p
}
