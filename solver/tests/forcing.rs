//! The `[forcing]` table (crate::physics::forcing): a liquid drop at rest in a periodic box of
//! gas moving at U = 1 (density ratio 10, 3D, 24 × 16 × 16 particles, the bag-breakup sample in
//! miniature).
//!
//! References and tolerances:
//! - With the forcing the mass-mean velocities obey exactly d(V_g − V_l)/dt = (U − V_rel)/τ and
//!   (frame = "reference") dV_l/dt = −V_l/τ, so a run that starts on target stays on it to
//!   round-off: 1e-10 of U after the run (the sums of ~6 000 terms per step lose ~1e-15 each).
//!   Without the forcing the drag changes V_rel by ≳ 1e-3 in the same steps (checked, so the
//!   test can fail).
//! - An initial error e decays by the exact recurrence of KDK with the forced means,
//!   e_{k+1} = e_k (1 − (1 + Δt_{k+1}/Δt_k) / (2n)), n = `relaxation_steps` (module doc of
//!   crate::physics::forcing), to 1e-9 relative.
//! - Momentum bookkeeping: the total momentum changes by exactly the impulse the forcing
//!   books, to 1e-12 of M U (pair forces are antisymmetric; no surface tension here, whose
//!   continuum force is not).
//! - On 2 MPI ranks the held velocities are the same and the states match the serial run
//!   (1e-9 of each field's scale, as in tests/mpi.rs).

mod common;

use common::*;
use sph_solver::case::Case;
use sph_solver::driver::simulation_from_case;
use sph_solver::kernel::Wendland;
use sph_solver::sim::Simulation;
use std::path::Path;

/// The drop-in-gas box; `forcing` is the `[forcing]` table's body ("" for none), `gas_speed`
/// the initial gas velocity and `tension` the surface tension coefficient (0: none).
fn drop_box(forcing: &str, gas_speed: f64, tension: f64) -> String {
    let mut text = format!(
        r#"name = "forced-drop"
dimension = 3
dx = 0.0625
domain = {{ min = [0.0, 0.0, 0.0], max = [1.5, 1.0, 1.0], periodic = [true, true, true] }}
physics = {{ background_pressure = 2.0, reference_velocity = 1.0 }}
time = {{ end_time = 1.0, output_interval = 0.02 }}
[[phase]]
name = "air"
kind = "gas"
rest_density = 1.0
viscosity = 0.005
gamma = 1.4
[[phase]]
name = "liquid"
kind = "liquid"
rest_density = 10.0
viscosity = 0.01
gamma = 7.0
[[fluid]]
phase = "liquid"
shape = {{ type = "sphere", centre = [0.5, 0.5, 0.5], radius = 0.25 }}
[[fluid]]
phase = "air"
shape = {{ type = "box", min = [0.0, 0.0, 0.0], max = [1.5, 1.0, 1.0] }}
velocity = {{ type = "uniform", value = [{gas_speed}, 0.0, 0.0] }}
"#
    );
    if tension > 0.0 {
        text += &format!(
            "[[surface_tension]]\nphases = [\"liquid\", \"air\"]\ncoefficient = {tension}\n"
        );
    }
    if !forcing.is_empty() {
        text += &format!("[forcing]\n{forcing}\n");
    }
    text
}

const FRAME: &str = r#"phase = "air"
reference = "liquid"
velocity = [1.0, 0.0, 0.0]
frame = "reference""#;

type Sim = Simulation<3, Wendland>;

fn simulation(text: &str) -> Sim {
    let case = Case::parse(text, Path::new("forced-drop.toml")).unwrap();
    let mut sim = simulation_from_case::<3, Wendland>(&case, None).unwrap();
    sim.initialize().unwrap();
    sim
}

/// Mass-mean velocities (gas, liquid) and total momentum of the owned particles.
fn means(sim: &Sim) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let p = &sim.parts;
    let (mut mg, mut ml) = (0.0, 0.0);
    let (mut pg, mut pl) = ([0.0; 3], [0.0; 3]);
    for i in 0..p.n_real {
        let (m, acc) = match p.phase[i] {
            0 => (&mut mg, &mut pg),
            1 => (&mut ml, &mut pl),
            _ => continue,
        };
        *m += p.mass[i];
        for d in 0..3 {
            acc[d] += p.mass[i] * p.vel[i][d];
        }
    }
    (
        pg.map(|v| v / mg),
        pl.map(|v| v / ml),
        std::array::from_fn(|d| pg[d] + pl[d]),
    )
}

#[test]
fn relative_velocity_is_held_and_the_drop_stays_at_rest() {
    let steps = 60;
    let mut forced = simulation(&drop_box(FRAME, 1.0, 0.05));
    let mut free = simulation(&drop_box("", 1.0, 0.05));
    for _ in 0..steps {
        forced.step().unwrap();
        free.step().unwrap();
    }
    let (vg, vl, _) = means(&forced);
    assert!(
        (vg[0] - vl[0] - 1.0).abs() < 1e-10,
        "V_rel = {}",
        vg[0] - vl[0]
    );
    for d in 0..3 {
        assert!(vl[d].abs() < 1e-10, "liquid mean velocity {vl:?}");
        if d > 0 {
            assert!((vg[d] - vl[d]).abs() < 1e-10, "transverse {vg:?} {vl:?}");
        }
    }
    let (fg, fl, _) = means(&free);
    assert!(
        1.0 - (fg[0] - fl[0]) > 1e-3,
        "without the forcing the drag must slow the relative speed (V_rel = {})",
        fg[0] - fl[0]
    );
    let f = forced.forcing.as_ref().unwrap();
    assert!((f.relative_velocity()[0] - 1.0).abs() < 1e-10);
}

#[test]
fn an_initial_error_decays_by_the_kdk_recurrence() {
    let n = 10.0;
    let text = drop_box(&format!("{FRAME}\nrelaxation_steps = {n}"), 0.8, 0.0);
    let mut sim = simulation(&text);
    let error = |s: &Sim| 1.0 - s.forcing.as_ref().unwrap().relative_velocity()[0];
    let mut e = error(&sim);
    assert!((e - 0.2).abs() < 1e-12, "initial error {e}");
    let mut last_dt: Option<f64> = None;
    for k in 0..30 {
        let dt = sim.step().unwrap().dt;
        let expected = match last_dt {
            // The fresh start's forces carry no relaxation, so the first step keeps the error.
            None => e,
            Some(prev) => e * (1.0 - (1.0 + dt / prev) / (2.0 * n)),
        };
        let got = error(&sim);
        assert!(
            (got - expected).abs() <= 1e-9 * expected.abs(),
            "step {k}: error {got}, recurrence {expected}"
        );
        e = got;
        last_dt = Some(dt);
    }
    assert!(e < 0.2 * 0.9f64.powi(25), "decayed to {e}");
}

#[test]
fn momentum_changes_by_the_booked_impulse() {
    // The lab frame and no reference phase: the forcing holds the gas's absolute mean velocity
    // and so adds the momentum the drag takes from the gas.
    let text = drop_box("phase = \"air\"\nvelocity = [1.0, 0.0, 0.0]", 1.0, 0.0);
    let mut sim = simulation(&text);
    let (_, _, p0) = means(&sim);
    let mass: f64 = sim.parts.mass[..sim.parts.n_real].iter().sum();
    for _ in 0..40 {
        sim.step().unwrap();
    }
    let (vg, vl, p1) = means(&sim);
    let impulse = sim.forcing.as_ref().unwrap().impulse;
    assert!((vg[0] - 1.0).abs() < 1e-10, "gas mean {vg:?}");
    assert!(vl[0] > 1e-4, "the drag accelerates the drop ({vl:?})");
    assert!(
        impulse[0] > 0.0,
        "the forcing replaces the gas's lost momentum"
    );
    for d in 0..3 {
        assert!(
            (p1[d] - p0[d] - impulse[d]).abs() < 1e-12 * mass,
            "axis {d}: ΔP = {}, booked {}",
            p1[d] - p0[d],
            impulse[d]
        );
    }
}

/// The mass-mean x velocities (gas, liquid) of output step `index` of a run.
fn stored_means(dir: &Path, index: u64) -> (f64, f64) {
    let s = state(dir, index);
    let (mut m, mut p) = ([0.0; 2], [0.0; 2]);
    for (k, &ph) in s.phase.iter().enumerate() {
        if ph < 2 {
            m[ph as usize] += s.fields[8][k];
            p[ph as usize] += s.fields[8][k] * s.fields[3][k];
        }
    }
    (p[0] / m[0], p[1] / m[1])
}

#[test]
fn forcing_is_the_same_on_1_and_2_ranks() {
    let dir = tempfile::tempdir().unwrap();
    let case = write(dir.path(), "drop.toml", &drop_box(FRAME, 1.0, 0.05));
    let jobs = run_jobs(dir.path(), &case, &[1, 2], 30);
    for job in &jobs {
        for index in 0..=last_index(&job.out) {
            let (vg, vl) = stored_means(&job.out, index);
            assert!(
                (vg - vl - 1.0).abs() < 1e-10 && vl.abs() < 1e-10,
                "{} ranks, output {index}: V_g = {vg}, V_l = {vl}",
                job.ranks
            );
        }
    }
    assert_jobs_match("forced drop", &jobs, 30);
}
