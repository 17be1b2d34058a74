//! The split neighbour search of a parallel step against the brute-force pair twin: interior
//! pairs before the halo copies arrive plus the boundary pairs after them are every pair
//! within the cut-off exactly once.

use crate::cells::{CellList, Compactor};
use crate::grid::Grid;
use crate::halo::{add_periodic_ghosts, add_periodic_ghosts_from};
use crate::math::{Real, Vector};
use crate::pairs::{
    brute_force_pairs, build_boundary_pairs, build_pairs, role_flags, PairList, PairOrder,
    PairScratch, Stencils,
};
use crate::particles::{Particles, Phase, PhaseKind, PhaseTable, WALL_PHASE};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn phases() -> PhaseTable {
    let liquid = Phase {
        name: "liquid".into(),
        kind: PhaseKind::Liquid,
        ..Phase::unused()
    };
    let wall = Phase {
        name: "wall".into(),
        kind: PhaseKind::Wall,
        ..Phase::unused()
    };
    PhaseTable {
        phases: vec![Phase::unused(), liquid, wall],
    }
}

fn sorted(list: &[[u32; 2]]) -> Vec<[u32; 2]> {
    let mut v: Vec<[u32; 2]> = list
        .iter()
        .map(|&[i, j]| if i > j { [j, i] } else { [i, j] })
        .collect();
    v.sort_unstable();
    v
}

/// A sub-domain `lo..hi` split along the axes where `imaged` is false (halo copies arrive
/// there, one cut-off deep) and periodic with local images along the others.
fn check<const D: usize>(lo: Vector<D>, hi: Vector<D>, imaged: [bool; D], n: usize, seed: u64) {
    let cutoff: Real = 0.13;
    let phases = phases();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut parts = Particles::<D>::default();
    let phase = |rng: &mut ChaCha8Rng| if rng.gen_bool(0.25) { WALL_PHASE } else { 1 };
    for k in 0..n {
        let x: Vector<D> = std::array::from_fn(|d| rng.gen_range(lo[d]..hi[d]));
        let ph = phase(&mut rng);
        parts.push(x, [0.0; D], 1.0, ph, k as u64);
    }
    let grid = Grid::new(lo, hi, imaged, cutoff);
    let mut cells = CellList::default();
    Compactor::default().compact(&mut parts, &grid, true, &mut cells);
    // Interior: what the rank has while the halo is in flight.
    add_periodic_ghosts(&mut parts, &grid, &mut cells);
    cells.build(grid.cell_count());
    let mut flags = Vec::new();
    role_flags(&parts, &phases, &mut flags);
    let (stencils, mut scratch) = (Stencils::<D>::default(), PairScratch::default());
    let mut pairs = PairList::default();
    build_pairs(
        &mut pairs,
        &mut scratch,
        &parts.pos,
        &flags,
        &cells,
        &grid,
        &stencils,
        cutoff,
        PairOrder::CubeCentred,
        true,
    );
    // Halo copies in the band one cut-off outside the split faces, as `exchange::halo` appends.
    let start = parts.len();
    for _ in 0..n / 2 {
        let x: Vector<D> = std::array::from_fn(|d| {
            if imaged[d] {
                rng.gen_range(lo[d]..hi[d])
            } else {
                rng.gen_range(lo[d] - cutoff..hi[d] + cutoff)
            }
        });
        if (0..D).all(|d| imaged[d] || (x[d] >= lo[d] && x[d] < hi[d])) {
            continue;
        }
        let g = parts.len();
        parts.pos.push(x);
        parts.vel.push([0.0; D]);
        parts.acc.push([0.0; D]);
        parts.mass.push(1.0);
        parts.phase.push(phase(&mut rng));
        parts.particle_id.push(g as u64);
        parts.sigma.push(0.0);
        parts.rho.push(0.0);
        parts.p.push(0.0);
        parts.ghost_source.push(g as u32);
        let c: [usize; D] = std::array::from_fn(|d| {
            let f = ((x[d] - grid.lo[d]) / grid.cell_size[d]).floor() + 1.0;
            (f.max(0.0) as usize).min(grid.n[d] + 1)
        });
        cells.cell_of.push(grid.linear(&c) as u32);
    }
    assert!(parts.len() > start + n / 8, "halo copies made");
    add_periodic_ghosts_from(&mut parts, &grid, &mut cells, start);
    let interior_flags = flags.clone();
    role_flags(&parts, &phases, &mut flags);
    assert_eq!(
        flags[..start],
        interior_flags[..],
        "roles of the particles the rank had"
    );
    let interior = pairs.fluid.len();
    build_boundary_pairs(
        &mut pairs,
        &mut scratch,
        &parts.pos,
        &flags,
        &cells,
        &mut CellList::default(),
        start,
        &grid,
        &stencils,
        cutoff,
        |c: &[usize; D]| (0..D).any(|d| !imaged[d] && (c[d] == 0 || c[d] == grid.n[d] + 1)),
    );
    assert!(pairs.fluid.len() > interior, "boundary pairs found");
    let brute = brute_force_pairs(&parts.pos, &flags, cutoff, true);
    assert_eq!(sorted(&pairs.fluid), sorted(&brute.fluid), "fluid pairs");
    let mut wall = pairs.wall.clone();
    wall.sort_unstable();
    let mut brute_wall = brute.wall;
    brute_wall.sort_unstable();
    assert_eq!(wall, brute_wall, "wall pairs");
}

#[test]
fn interior_and_boundary_pairs_are_all_pairs_once_2d() {
    check::<2>([0.2, 0.0], [0.9, 0.65], [false, true], 900, 1);
    check::<2>([0.2, 0.1], [0.9, 0.65], [false, false], 900, 2);
}

#[test]
fn interior_and_boundary_pairs_are_all_pairs_once_3d() {
    check::<3>(
        [0.0, 0.3, 0.0],
        [0.52, 0.9, 0.4],
        [true, false, true],
        1500,
        3,
    );
    check::<3>(
        [0.1, 0.3, 0.0],
        [0.52, 0.9, 0.4],
        [false, false, true],
        1500,
        4,
    );
}
