//! Multiphase runs of the solver: the force split the validation's budgets read, and the coarse
//! and full atomizer samples.

use sph_solver::driver::simulation_from_case;
use sph_solver::kernel::Wendland;
use sph_solver::sim::Simulation;
use sph_solver::testing::sample;

/// The force split the oscillation budget reads adds up to the force the step used: with both
/// phases inviscid the remainder (`other`, the viscous part) vanishes to round-off, so the
/// recomputed pressure and surface-tension terms are the step's own, and the recomputation
/// leaves the next step bitwise as without it.
#[test]
fn force_terms_reproduce_the_step() {
    let mut case = sample("oscillating-droplet-2d", Some(0.04)).unwrap();
    for p in &mut case.phases {
        p.viscosity = 0.0;
    }
    let start = || {
        let mut sim = simulation_from_case::<2, Wendland>(&case, None).unwrap();
        sim.initialize().unwrap();
        sim
    };
    let (mut a, mut b) = (start(), start());
    for _ in 0..20 {
        a.step().unwrap();
        b.step().unwrap();
    }
    let terms = a.force_terms();
    let largest = |f: &[[f64; 2]]| f.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max);
    let (p, s, o) = (
        largest(&terms.pressure),
        largest(&terms.surface),
        largest(&terms.other),
    );
    println!("pressure {p:e}, surface {s:e}, other {o:e}");
    assert!(
        s > 0.0 && o <= 1e-9 * (p + s),
        "pressure {p:e}, surface {s:e}, other {o:e}"
    );
    a.step().unwrap();
    b.step().unwrap();
    assert_eq!(a.parts.pos, b.parts.pos);
    assert_eq!(a.parts.vel, b.parts.vel);
}

/// Smoke test of the coarse atomizer: it builds (film, air, prefilmer, channel walls), takes a
/// few steps without blow-up, and its inlets and outlet keep the mass balance exact.
#[test]
fn prefilmer_coarse_takes_steps_with_exact_mass_balance() {
    let case = sample("prefilmer-2d-coarse", None).unwrap();
    let mut sim = simulation_from_case::<2, Wendland>(&case, None).unwrap();
    sim.initialize().unwrap();
    let liquid = |s: &Simulation<2, Wendland>| {
        (0..s.parts.n_real)
            .filter(|&i| s.parts.phase[i] == 1)
            .count()
    };
    assert!(liquid(&sim) > 800, "{} film particles", liquid(&sim));
    let m0 = sim.boundaries.domain_mass(&sim.phases, &sim.parts);
    for _ in 0..30 {
        sim.step().unwrap();
    }
    let b = &sim.boundaries;
    assert!(b.inflow_count > 0 && b.outflow_count > 0);
    let m = b.domain_mass(&sim.phases, &sim.parts);
    let expected = m0 + b.inflow_mass - b.outflow_mass;
    assert!((m - expected).abs() <= 1e-12 * m0, "{m} vs {expected}");
    assert!(sim.max_speed() < 60.0, "max |v| = {}", sim.max_speed());
}

/// The full-resolution atomizer parses and has the paper's resolution.
#[test]
fn prefilmer_full_case_is_the_paper_resolution() {
    let case = sample("prefilmer-2d", None).unwrap();
    assert_eq!(case.dx, 5e-6);
}
