//! The step's fast paths (the force pass by runs of one first particle, the surface-tension
//! loops over the gathered interface pairs) against its slow twin
//! ([`Simulation::whole_list_passes`]: every pass walks the whole fluid list pair by pair, the
//! code before the fast paths) on two-phase cases with surface tension.

use super::Simulation;
use crate::case::Case;
use crate::driver::simulation_from_case;
use crate::kernel::Wendland;
use crate::math::{norm, Real, Vector};
use crate::testing::two_phase_box_case;
use std::path::Path;

/// max_i |a_i − b_i| / max_i |b_i| (0 when both are zero, as the velocities of a start from
/// rest).
fn relative_difference<const D: usize>(a: &[Vector<D>], b: &[Vector<D>]) -> Real {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().map(norm).fold(0.0, Real::max);
    let diff = a
        .iter()
        .zip(b)
        .map(|(x, y)| norm(&std::array::from_fn::<Real, D, _>(|d| x[d] - y[d])))
        .fold(0.0, Real::max);
    if diff == 0.0 {
        0.0
    } else {
        diff / scale
    }
}

/// The accelerations, velocities, positions and curvatures of the fast and the slow step agree
/// to 1e-12 of their largest values after the initialization and after each of `steps` steps.
fn fast_equals_slow<const D: usize>(text: &str, steps: usize) {
    let case = Case::parse(text, Path::new("(test)")).unwrap();
    let mut fast: Simulation<D, Wendland> = simulation_from_case(&case, None).unwrap();
    let mut slow: Simulation<D, Wendland> = simulation_from_case(&case, None).unwrap();
    slow.whole_list_passes = true;
    assert!(fast.surface.is_active());
    fast.initialize().unwrap();
    slow.initialize().unwrap();
    for step in 0..=steps {
        if step > 0 {
            fast.step().unwrap();
            slow.step().unwrap();
        }
        let n = fast.parts.n_real;
        assert_eq!(n, slow.parts.n_real);
        let (f, s) = (&fast.parts, &slow.parts);
        let da = relative_difference(&f.acc[..n], &s.acc[..n]);
        let dv = relative_difference(&f.vel[..n], &s.vel[..n]);
        let dx = relative_difference(&f.pos[..n], &s.pos[..n]);
        let (kf, ks) = (fast.surface.curvature(), slow.surface.curvature());
        let curved = ks[..n].iter().filter(|&&k| k != 0.0).count();
        let k_scale = ks[..n].iter().map(|k| k.abs()).fold(0.0, Real::max);
        let dk = (0..n).map(|i| (kf[i] - ks[i]).abs()).fold(0.0, Real::max) / k_scale;
        assert!(
            curved > n / 50,
            "step {step}: only {curved} of {n} particles carry a curvature"
        );
        assert!(
            da <= 1e-12 && dv <= 1e-12 && dx <= 1e-12 && dk <= 1e-12,
            "step {step}: relative differences a {da:e}, v {dv:e}, x {dx:e}, κ {dk:e}"
        );
    }
}

/// The benchmark's two-phase box (periodic, Table I fluids, σ on; ghosts across every face).
#[test]
fn two_phase_box_fast_passes_equal_the_whole_list_passes() {
    fast_equals_slow::<3>(&two_phase_box_case(3, 12), 3);
    fast_equals_slow::<2>(&two_phase_box_case(2, 32), 3);
}

/// The contact-angle sample at a coarse dx: walls (fluid–wall pairs in the colour gradients)
/// and the normal filter of the wetting correction.
#[test]
fn contact_angle_fast_passes_equal_the_whole_list_passes() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../samples/contact-angle-2d.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains("\ndx = 0.01\n"));
    fast_equals_slow::<2>(&text.replace("\ndx = 0.01\n", "\ndx = 0.0125\n"), 3);
}

/// A step with the cube-centred pair traversal (`pairs = "cell-pairs"`) follows the default
/// (particle-centred over half cells) on the two-phase box with surface tension: the two lists
/// hold the same pairs in another order, so the states differ by the roundoff of the sums'
/// order only: ≤ 1e-11 of the largest value after 3 steps (7e-13 measured for the 3D
/// accelerations; the order's roundoff, 1e-16 per term, grows through the steps).
#[test]
fn cell_pairs_step_follows_the_default_step() {
    cell_pairs_follow_default::<3>(&two_phase_box_case(3, 12), 3);
    cell_pairs_follow_default::<2>(&two_phase_box_case(2, 32), 3);
}

fn cell_pairs_follow_default<const D: usize>(text: &str, steps: usize) {
    let time_line = "time = { end_time = 1.0, output_interval = 1.0 }\n";
    assert!(text.contains(time_line));
    let cell_pairs = text.replace(
        time_line,
        &format!("{time_line}numerics = {{ pairs = \"cell-pairs\" }}\n"),
    );
    let start = |text: &str| {
        let case = Case::parse(text, Path::new("(test)")).unwrap();
        let mut sim: Simulation<D, Wendland> = simulation_from_case(&case, None).unwrap();
        sim.initialize().unwrap();
        for _ in 0..steps {
            sim.step().unwrap();
        }
        sim
    };
    let (cube, default) = (start(&cell_pairs), start(text));
    assert_eq!(cube.switches.pairs, crate::pairs::PairOrder::CellPairs);
    let n = cube.parts.n_real;
    let (c, d) = (&cube.parts, &default.parts);
    let da = relative_difference(&c.acc[..n], &d.acc[..n]);
    let dv = relative_difference(&c.vel[..n], &d.vel[..n]);
    let dx = relative_difference(&c.pos[..n], &d.pos[..n]);
    assert!(
        da <= 1e-11 && dv <= 1e-11 && dx <= 1e-11,
        "D = {D}: relative differences a {da:e}, v {dv:e}, x {dx:e}"
    );
}

/// A run is bitwise the same on 1, 2 and 3 threads: the two-phase box with surface tension
/// (2D and 3D) and the contact-angle sample (walls, wetting), 5 steps each.
#[test]
fn steps_are_bitwise_the_same_on_any_thread_count() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../samples/contact-angle-2d.toml"
    );
    let wetting = std::fs::read_to_string(path)
        .unwrap()
        .replace("\ndx = 0.01\n", "\ndx = 0.0125\n");
    same_on_threads::<3>(&two_phase_box_case(3, 12), 5);
    same_on_threads::<2>(&two_phase_box_case(2, 32), 5);
    same_on_threads::<2>(&wetting, 5);
}

fn same_on_threads<const D: usize>(text: &str, steps: usize) {
    let case = Case::parse(text, Path::new("(test)")).unwrap();
    // x, v and a of the owned particles as bits, after `steps` steps on `threads` threads.
    let run = |threads: usize| -> [Vec<u64>; 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sim: Simulation<D, Wendland> = simulation_from_case(&case, None).unwrap();
            sim.initialize().unwrap();
            for _ in 0..steps {
                sim.step().unwrap();
            }
            assert!(
                sim.ws.pairs.chunks.len() >= 3,
                "one chunk: nothing runs at once"
            );
            let n = sim.parts.n_real;
            let bits = |v: &[Vector<D>]| -> Vec<u64> {
                v[..n].iter().flatten().map(|x| x.to_bits()).collect()
            };
            [
                bits(&sim.parts.pos),
                bits(&sim.parts.vel),
                bits(&sim.parts.acc),
            ]
        })
    };
    let one = run(1);
    for threads in [2, 3] {
        let other = run(threads);
        for (name, a, b) in [
            ("x", &one[0], &other[0]),
            ("v", &one[1], &other[1]),
            ("a", &one[2], &other[2]),
        ] {
            assert!(
                a == b,
                "D = {D}: {name} on {threads} threads differs from 1 thread"
            );
        }
    }
}
