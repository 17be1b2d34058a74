//! Spatial insertion order: a biased randomized insertion order (BRIO, Amenta–Choi–Rote) whose
//! rounds are each sorted along a 3D Hilbert curve. Random rounds keep the expected cost of
//! incremental construction optimal; the Hilbert order inside a round keeps point location walks
//! short (the walk starts at the last created tetrahedron) and memory access local.

use crate::real::Point3;
use rand::seq::SliceRandom;
use rand::SeedableRng;

/// Bits per axis of the Hilbert key (3 × 16 = 48 bits). The key costs time linear in the bits
/// (3 % of a triangulation at 21 bits); 2^16 cells per axis resolve 10⁷-particle clouds to a
/// few hundredths of their spacing, far finer than the ordering needs.
const BITS: u32 = 16;
/// Rounds smaller than this are merged into the first one.
const MIN_ROUND: usize = 1024;

/// Hilbert index of integer coordinates `x` (each < 2^BITS), Skilling's transpose algorithm.
pub fn hilbert_key(mut x: [u32; 3]) -> u64 {
    let m = 1u32 << (BITS - 1);
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    for i in 1..3 {
        x[i] ^= x[i - 1];
    }
    let mut t = 0;
    q = m;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for v in &mut x {
        *v ^= t;
    }
    let mut h = 0u64;
    for b in (0..BITS).rev() {
        for v in &x {
            h = (h << 1) | ((v >> b) & 1) as u64;
        }
    }
    h
}

/// Hilbert keys of points quantized in their bounding box.
fn keys(points: &[Point3]) -> Vec<u64> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let ext = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    let scale = if ext > 0.0 {
        ((1u64 << BITS) - 1) as f64 / ext
    } else {
        0.0
    };
    points
        .iter()
        .map(|p| {
            let q = |k: usize| ((p[k] - lo[k]) * scale) as u32;
            hilbert_key([q(0), q(1), q(2)])
        })
        .collect()
}

/// Insertion order of `points`: BRIO rounds (sizes doubling up to n/2), each Hilbert-sorted.
/// Deterministic for given input (fixed seed).
pub fn brio_hilbert(points: &[Point3]) -> Vec<u32> {
    let key = keys(points);
    let mut idx: Vec<u32> = (0..points.len() as u32).collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x5eed_a1fa);
    idx.shuffle(&mut rng);
    let mut end = idx.len();
    let mut bounds = vec![end];
    while end / 2 >= MIN_ROUND {
        end -= end / 2;
        bounds.push(end);
    }
    bounds.push(0);
    bounds.reverse();
    for w in bounds.windows(2) {
        idx[w[0]..w[1]].sort_unstable_by_key(|&i| key[i as usize]);
    }
    idx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hilbert_curve_visits_neighbours_consecutively() {
        // On a 2^BITS grid restricted to an 8³ corner, consecutive Hilbert indices must be
        // face-adjacent cells: sort the 512 cells by key and check unit steps.
        let mut cells: Vec<([u32; 3], u64)> = Vec::new();
        let shift = BITS - 3;
        for x in 0..8u32 {
            for y in 0..8u32 {
                for z in 0..8u32 {
                    let c = [x << shift, y << shift, z << shift];
                    cells.push(([x, y, z], hilbert_key(c)));
                }
            }
        }
        cells.sort_by_key(|c| c.1);
        for w in cells.windows(2) {
            let d: u32 = (0..3).map(|k| w[0].0[k].abs_diff(w[1].0[k])).sum();
            assert_eq!(d, 1, "{:?} -> {:?}", w[0].0, w[1].0);
        }
    }

    #[test]
    fn brio_is_a_permutation() {
        let pts: Vec<Point3> = (0..5000)
            .map(|i| [(i % 17) as f64, (i % 13) as f64, i as f64])
            .collect();
        let mut o = brio_hilbert(&pts);
        o.sort_unstable();
        assert!(o.iter().enumerate().all(|(i, &v)| i as u32 == v));
    }
}
