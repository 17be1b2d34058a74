//! The single-phase validation cases at CI size (the full-resolution runs are `sph-validate`,
//! which writes docs/validation/README.md). Tolerances are the report's bars unless a test's
//! doc comment justifies another at CI size.

use sph_solver::testing::sample;
use sph_validation::cases::{
    conservation, dambreak, hydrostatic, poiseuille, switches, taylor_green,
};

fn assert_passed(m: &sph_validation::Measurement) {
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

/// CI size dx = 0.02 m (5 000 water particles; the full size of `sph-validate` is
/// dx = 0.01 m), the 5 % bar. At dx = 0.04 m the blunt front lags the experiment by
/// 6.7 %: 25 particles across the column do not resolve the thin surge tip.
#[test]
fn dambreak_front_matches_the_experiment() {
    let case = sample("dambreak-2d", Some(0.02)).unwrap();
    assert_passed(&dambreak(&case, 0.05).unwrap());
}

/// The sample's own resolution (dx = 0.02 m, 50 layers), the report's bars. Coarser tanks miss
/// the pressure bar (2.2 % at dx = 0.025 m, 4 % at 0.05 m): the largest error sits where the
/// side walls meet the free surface, whose unresolved band is a larger share of the depth.
#[test]
fn hydrostatic_tank_pressure_and_rest() {
    let case = sample("hydrostatic-2d", None).unwrap();
    assert_passed(&hydrostatic(&case).unwrap());
}

/// CI size H/20 (20 particles across the gap); the 2 % bar holds at this size.
#[test]
fn poiseuille_profile_matches_the_parabola() {
    let case = sample("poiseuille-2d", Some(5e-5)).unwrap();
    assert_passed(&poiseuille(&case).unwrap());
}

/// The sample's own resolution (100 × 100 particles): at 50 × 50 the decay is 9.8 % too fast.
#[test]
fn taylor_green_energy_decay_rate() {
    let case = sample("taylor-green-2d", None).unwrap();
    assert_passed(&taylor_green(&case).unwrap());
}
