//! The film inlet of the prefilming atomizer at CI size: the coarse sample's 80 µm film
//! (dx = 20 µm, half-parabola profile of mean 0.617 m/s, ratio 770, σ = 0.0275 N/m, 60° walls)
//! entering a 0.6 mm long channel under an air layer, for 1.2e-4 s (~3700 steps, ~1800
//! particles). The bar: the liquid within two dx past the inlet face moves with the inlet
//! profile to within 10 % of the mean film speed (rms of |v − u_in|), with no liquid flowing
//! back towards the buffer faster than that same 10 % (a sample with v_x < −0.1 × the mean
//! speed). The tolerance is there because of the wall row, whose inlet speed is 0.22 m/s: a
//! wall-row particle past the face may stall (|v_x| ~ 1 % of the mean speed), a stall in the
//! noise the rms bar allows, not the reverse flow this guards against. Without the relaxation
//! zone (`relaxation_length = 0`) the same run must miss that bar, so the test shows the defect
//! the zone removes: the liquid next to the face rings with the film's acoustic noise, and in
//! the full atomizer it is pulled onto the buffer's wall row until the run blows up
//! (docs/physics/open-boundaries.md). Mass stays balanced exactly either way.

use sph_solver::case::open_boundaries::Profile;
use sph_solver::case::Case;
use sph_solver::driver::simulation_from_case;
use sph_solver::kernel::Wendland;
use std::path::Path;

const FILM: &str = "[[0.0, 0.0], [1.0e-05, 0.2169], [2.0e-05, 0.4049], [3.0e-05, 0.564], \
    [4.0e-05, 0.6941], [5.0e-05, 0.7954], [6.0e-05, 0.8677], [7.0e-05, 0.911], [8.0e-05, 0.9255]]";
const AIR: &str = "[[8.0e-05, 0.9255], [2.4e-04, 20.0], [4.0e-04, 0.0]]";
const MEAN_FILM_SPEED: f64 = 0.617;
/// The speed tolerance of the face flow: 10 % of the mean film speed.
const BAR: f64 = 0.1 * MEAN_FILM_SPEED;
const END_TIME: f64 = 1.2e-4;

fn case_text() -> String {
    format!(
        r#"
name = "film-inlet"
dimension = 2
dx = 20e-6
kernel = "wendland"

[domain]
min = [-0.12e-3, -0.12e-3]
max = [0.72e-3, 0.52e-3]

[physics]
background_pressure = 5000.0

[time]
end_time = {END_TIME}
output_interval = 1.0e-5

[[phase]]
name = "air"
kind = "gas"
rest_density = 1.0
viscosity = 1.8e-5
gamma = 1.4
sound_speed = 150.0

[[phase]]
name = "liquid"
kind = "liquid"
rest_density = 770.0
viscosity = 1.56e-3
gamma = 7.0
sound_speed = 50.0

[[surface_tension]]
phases = ["liquid", "air"]
coefficient = 0.0275

[[wetting]]
phase = "liquid"
contact_angle = 60.0

[[fluid]]
phase = "liquid"
shape = {{ type = "box", min = [-1.0e-3, 0.0], max = [1.0e-3, 0.08e-3] }}
velocity = {{ type = "profile", axis = 0, profile_axis = 1, points = {FILM} }}

[[fluid]]
phase = "air"
shape = {{ type = "box", min = [-1.0e-3, -1.0e-2], max = [1.0e-3, 1.0e-2] }}
velocity = {{ type = "profile", axis = 0, profile_axis = 1, points = {AIR} }}

[[wall]]
shape = {{ type = "box", min = [-1.0e-3, -1.0e-2], max = [1.0e-3, 0.0] }}
side = "inside"
layers = 6

[[wall]]
shape = {{ type = "box", min = [-1.0e-3, 0.4e-3], max = [1.0e-3, 1.0e-2] }}
side = "inside"
layers = 6

[[inlet]]
min = [-0.12e-3, 0.0]
max = [0.0, 0.08e-3]
direction = "+x"
profile = {FILM}

[[inlet]]
min = [-0.12e-3, 0.0]
max = [0.0, 0.4e-3]
direction = "+x"
profile = {AIR}

[[outlet]]
min = [0.6e-3, -0.12e-3]
max = [0.72e-3, 0.52e-3]
direction = "+x"
"#
    )
}

/// What the liquid next to the inlet face did over the run.
struct FaceFlow {
    /// rms of |v − u_in(y)| over the liquid within two dx past the face, sampled every 20 steps
    /// after the first 2e-5 s.
    rms_deviation: f64,
    /// Samples with the liquid there moving upstream faster than [`BAR`].
    backflow: usize,
    samples: usize,
}

fn run(relaxation_length: Option<f64>) -> FaceFlow {
    let mut case = Case::parse(&case_text(), Path::new("film-inlet.toml")).unwrap();
    for inlet in &mut case.inlets {
        inlet.relaxation_length = relaxation_length;
    }
    let film = Profile::PiecewiseLinear {
        axis: 1,
        points: case.inlets[0].profile.clone(),
    };
    let reach = 2.0 * case.dx;
    let mut sim = simulation_from_case::<2, Wendland>(&case, None).unwrap();
    sim.initialize().unwrap();
    let m0 = sim.boundaries.domain_mass(&sim.phases, &sim.parts);
    let (mut sum, mut samples, mut backflow) = (0.0, 0, 0);
    while sim.time < END_TIME {
        sim.step().unwrap();
        if sim.time < 2e-5 || !sim.step.is_multiple_of(20) {
            continue;
        }
        let p = &sim.parts;
        for i in 0..p.n_real {
            let x = p.pos[i];
            if p.phase[i] != 1 || !(x[0] > 0.0 && x[0] < reach) {
                continue;
            }
            let v = p.vel[i];
            sum += (v[0] - film.speed(&x)).powi(2) + v[1] * v[1];
            samples += 1;
            backflow += usize::from(v[0] < -BAR);
        }
    }
    let b = &sim.boundaries;
    let m = b.domain_mass(&sim.phases, &sim.parts);
    let expected = m0 + b.inflow_mass - b.outflow_mass;
    assert!((m - expected).abs() <= 1e-12 * m0, "mass {m} vs {expected}");
    assert!(samples > 1000, "{samples} samples");
    FaceFlow {
        rms_deviation: (sum / samples as f64).sqrt(),
        backflow,
        samples,
    }
}

#[test]
fn film_inlet_relaxation_zone_keeps_the_liquid_at_the_face_on_the_inlet_profile() {
    let with = run(None);
    let without = run(Some(0.0));
    println!(
        "liquid within 2 dx of the face: rms |v - u_in| {:.4} m/s with the zone, {:.4} m/s \
         without (bar {BAR:.4}); back-flow in {}/{} and {}/{} samples",
        with.rms_deviation,
        without.rms_deviation,
        with.backflow,
        with.samples,
        without.backflow,
        without.samples
    );
    assert!(
        without.rms_deviation > BAR,
        "without the zone the face flow should miss the bar: {}",
        without.rms_deviation
    );
    assert!(with.rms_deviation < BAR, "{}", with.rms_deviation);
    assert_eq!(with.backflow, 0);
}
