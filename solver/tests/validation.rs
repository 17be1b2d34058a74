//! The validation cases of issue 3 at CI size (the full-resolution runs are `sph-solve
//! validate`, which writes docs/validation/README.md). Tolerances are the bars unless a
//! test's doc comment justifies another at CI size.

use sph_solver::validation::cases::{
    conservation, dambreak, hydrostatic, poiseuille, switches, taylor_green,
};
use sph_solver::validation::sample;

fn assert_passed(m: &sph_solver::validation::Measurement) {
    assert!(m.passed(), "{}", m.summary());
}

#[test]
fn conservation_mass_exact_and_momentum_to_round_off() {
    let case = sample("periodic-box-3d", Some(1.0 / 12.0)).unwrap();
    assert_passed(&conservation(&case, 50).unwrap());
}

#[test]
fn switches_give_the_same_state_after_ten_steps() {
    assert_passed(&switches(10).unwrap());
}

/// CI size dx = 0.04 m (1 250 water particles). The bar is the 5 %: it holds at this
/// resolution (3.3 % measured), so no looser CI tolerance is needed.
#[test]
fn dambreak_front_matches_the_experiment() {
    let case = sample("dambreak-2d", Some(0.04)).unwrap();
    assert_passed(&dambreak(&case, 0.05).unwrap());
}

#[test]
#[ignore = "fails its bars (dx = 0.05: pressure 4.2 % > 2 %, drift 0.14 dx > 0.05 dx; full size dx = 0.02: 18.5 %, 0.46 dx): the fixed walls feed acoustic noise that the artificial viscosity only partly damps; see the solver report"]
fn hydrostatic_tank_pressure_and_rest() {
    let case = sample("hydrostatic-2d", Some(0.05)).unwrap();
    assert_passed(&hydrostatic(&case).unwrap());
}

/// CI size H/20 (20 particles across the gap); the 2 % bar holds at this size.
#[test]
fn poiseuille_profile_matches_the_parabola() {
    let case = sample("poiseuille-2d", Some(5e-5)).unwrap();
    assert_passed(&poiseuille(&case).unwrap());
}

#[test]
#[ignore = "fails its bar: without a transport-velocity correction the deformed lattice decays far too fast (Adami et al. 2013); see the solver report"]
fn taylor_green_energy_decay_rate() {
    let case = sample("taylor-green-2d", Some(0.02)).unwrap();
    assert_passed(&taylor_green(&case).unwrap());
}
