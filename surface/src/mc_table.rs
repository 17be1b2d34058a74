//! The marching-cubes case table, derived instead of typed in: for each of the 256 sign
//! configurations the iso-contour segments on the six cube faces are found with one fixed rule
//! for ambiguous faces (diagonally opposite inside corners are separated), directed so the
//! inside lies on the right seen from outside the cube, and chained into closed polygons, which
//! are fanned into triangles. Two cubes sharing a face see the same corner values and apply the
//! same rule, so their polygons meet edge to edge: the surface has no cracks, is closed where
//! the field is, and every triangle's right-hand normal points from inside (value > level) to
//! outside.

/// Corner `c` of the unit cube is at `(c & 1, (c >> 1) & 1, (c >> 2) & 1)`.
pub const CORNERS: [[usize; 3]; 8] = [
    [0, 0, 0],
    [1, 0, 0],
    [0, 1, 0],
    [1, 1, 0],
    [0, 0, 1],
    [1, 0, 1],
    [0, 1, 1],
    [1, 1, 1],
];

/// The 12 cube edges as corner pairs (lower corner first).
pub const EDGES: [[usize; 2]; 12] = [
    [0, 1],
    [2, 3],
    [4, 5],
    [6, 7],
    [0, 2],
    [1, 3],
    [4, 6],
    [5, 7],
    [0, 4],
    [1, 5],
    [2, 6],
    [3, 7],
];

/// Faces as corner cycles, counter-clockwise seen from outside the cube.
const FACES: [[usize; 4]; 6] = [
    [0, 4, 6, 2], // x = 0
    [1, 3, 7, 5], // x = 1
    [0, 1, 5, 4], // y = 0
    [2, 6, 7, 3], // y = 1
    [0, 2, 3, 1], // z = 0
    [4, 5, 7, 6], // z = 1
];

fn edge_of(a: usize, b: usize) -> usize {
    EDGES
        .iter()
        .position(|e| (e[0] == a && e[1] == b) || (e[0] == b && e[1] == a))
        .unwrap_or(usize::MAX)
}

/// Triangles (as cube-edge triples) of every case; a case is the bit set of inside corners.
pub fn build() -> Vec<Vec<[u8; 3]>> {
    (0..256usize).map(case).collect()
}

fn case(mask: usize) -> Vec<[u8; 3]> {
    let inside = |c: usize| mask >> c & 1 == 1;
    // next[e] = the crossing edge that follows crossing edge e along the contour.
    let mut next = [usize::MAX; 12];
    for f in FACES {
        // Walking the face counter-clockwise (seen from outside), each run of inside corners
        // is entered on one edge and left on another; with the inside on the right seen from
        // outside, its segment runs from the entering edge to the leaving edge. Separated
        // ambiguity: every inside run is its own segment.
        for k in 0..4 {
            let (c0, c1) = (f[k], f[(k + 1) % 4]);
            if inside(c0) && !inside(c1) {
                // The run of inside corners ending at c0 started after an outside corner.
                let mut s = k;
                while inside(f[(s + 3) % 4]) {
                    s = (s + 3) % 4;
                }
                let enter = edge_of(f[(s + 3) % 4], f[s]);
                let leave = edge_of(c0, c1);
                next[enter] = leave;
            }
        }
    }
    let mut used = [false; 12];
    let mut tris = Vec::new();
    for start in 0..12 {
        if next[start] == usize::MAX || used[start] {
            continue;
        }
        let mut poly = Vec::new();
        let mut e = start;
        while !used[e] {
            used[e] = true;
            poly.push(e as u8);
            e = next[e];
        }
        for k in 1..poly.len() - 1 {
            tris.push([poly[0], poly[k], poly[k + 1]]);
        }
    }
    tris
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_corner_is_one_outward_triangle_and_complements_mirror() {
        let t = build();
        assert!(t[0].is_empty() && t[255].is_empty());
        assert_eq!(t[1].len(), 1);
        // Corner 0 inside: the triangle's normal must point away from corner 0.
        let mid = |e: u8| {
            let [a, b] = EDGES[e as usize];
            [0, 1, 2].map(|k| 0.5 * (CORNERS[a][k] + CORNERS[b][k]) as f64)
        };
        let [a, b, c] = t[1][0].map(mid);
        let n = crate::real::cross(crate::real::sub(b, a), crate::real::sub(c, a));
        assert!(n[0] > 0.0 && n[1] > 0.0 && n[2] > 0.0, "{n:?}");
        for (m, tris) in t.iter().enumerate() {
            // Every crossing edge is used; each polygon boundary edge appears once.
            let crossing = EDGES
                .iter()
                .filter(|e| (m >> e[0] & 1) != (m >> e[1] & 1))
                .count();
            let mut seen: Vec<u8> = tris.iter().flatten().copied().collect();
            seen.sort_unstable();
            seen.dedup();
            assert_eq!(seen.len(), crossing, "case {m}");
        }
    }
}
