//! Synthetic liquid clouds for tests and benchmarks: jittered cubic lattices (spacing dx) cut to
//! balls, tori and cylinders, as SPH initial conditions are. Deterministic for a given seed.

use crate::real::{Point3, Real};
use rand::{Rng, SeedableRng};

/// Lattice points `dx·(i, j, k)` inside `inside`, each moved by a uniform jitter in
/// `[−jitter·dx, jitter·dx]³`; `half` ranges over `−half..=half` lattice steps per axis.
pub fn jittered_lattice(
    half: [i64; 3],
    dx: Real,
    jitter: Real,
    seed: u64,
    inside: impl Fn(Point3) -> bool,
) -> Vec<Point3> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    for i in -half[0]..=half[0] {
        for j in -half[1]..=half[1] {
            for k in -half[2]..=half[2] {
                let p = [i as Real * dx, j as Real * dx, k as Real * dx];
                if inside(p) {
                    let mut q = p;
                    if jitter > 0.0 {
                        for c in &mut q {
                            *c += rng.gen_range(-jitter..jitter) * dx;
                        }
                    }
                    out.push(q);
                }
            }
        }
    }
    out
}

/// Lattice ball of radius `r·dx` (lattice points with |p| ≤ r dx), centred at `center`.
pub fn ball(r: Real, dx: Real, jitter: Real, seed: u64, center: Point3) -> Vec<Point3> {
    let h = r.ceil() as i64 + 1;
    let r2 = (r * dx) * (r * dx);
    let mut pts = jittered_lattice([h; 3], dx, jitter, seed, |p| {
        p[0] * p[0] + p[1] * p[1] + p[2] * p[2] <= r2
    });
    for p in &mut pts {
        for k in 0..3 {
            p[k] += center[k];
        }
    }
    pts
}

/// Lattice torus around the z axis: tube radius `r_tube·dx` at distance `r_ring·dx`.
pub fn torus(r_ring: Real, r_tube: Real, dx: Real, jitter: Real, seed: u64) -> Vec<Point3> {
    let hx = (r_ring + r_tube).ceil() as i64 + 1;
    let hz = r_tube.ceil() as i64 + 1;
    let (rr, rt) = (r_ring * dx, r_tube * dx);
    jittered_lattice([hx, hx, hz], dx, jitter, seed, |p| {
        let q = (p[0] * p[0] + p[1] * p[1]).sqrt() - rr;
        q * q + p[2] * p[2] <= rt * rt
    })
}

/// Lattice cylinder (a ligament) along x: radius `r·dx`, length `2·half_len·dx`.
pub fn cylinder(r: Real, half_len: Real, dx: Real, jitter: Real, seed: u64) -> Vec<Point3> {
    let h = r.ceil() as i64 + 1;
    let rr = r * dx;
    jittered_lattice([half_len.ceil() as i64, h, h], dx, jitter, seed, |p| {
        p[1] * p[1] + p[2] * p[2] <= rr * rr && p[0].abs() <= half_len * dx
    })
}
