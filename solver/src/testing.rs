//! Fixtures shared by the solver's tests, the validation suite and the benchmarks: the
//! repository's sample cases (optionally at another dx) and the two-phase periodic box. Built
//! for the crate's own unit tests and, behind the `testing` feature, for other crates; nothing
//! of the solver's runtime uses it, since the paths point into the source tree.

use crate::case::{Case, CaseError};
use crate::math::Real;
use std::path::PathBuf;

/// The repository's `samples/` directory.
fn samples_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../samples"))
}

/// A sample case, optionally at another dx.
pub fn sample(name: &str, dx: Option<Real>) -> Result<Case, CaseError> {
    let case = Case::load(&samples_dir().join(format!("{name}.toml")))?;
    match dx {
        Some(dx) => case.with_dx(dx),
        None => Ok(case),
    }
}

/// The case text of a periodic box of `n`^D particles (Wendland, default numerics) holding a
/// liquid slab over the middle third of the last axis and gas elsewhere, with surface tension
/// between them: Braun et al.'s Table I fluids (air 1 kg/m³ and 1.8e-5 Pa s, liquid
/// 770 kg/m³ and 1.56e-3 Pa s, σ = 0.0275 N/m), small random velocities. It exercises every
/// multiphase pass (density and pressure, colour gradients, curvature, CSF) with ghosts across
/// every face.
pub fn two_phase_box_case(dimension: usize, n: usize) -> String {
    let dx = 1.0 / n as f64;
    let v = |x: f64| vec![format!("{x:?}"); dimension].join(", ");
    let slab = |x: f64| {
        let mut c = vec!["-1.0".to_string(); dimension];
        c[dimension - 1] = format!("{x:?}");
        c.join(", ")
    };
    let slab_max = |x: f64| {
        let mut c = vec!["2.0".to_string(); dimension];
        c[dimension - 1] = format!("{x:?}");
        c.join(", ")
    };
    format!(
        r#"name = "bench-two-phase-{dimension}d"
dimension = {dimension}
dx = {dx:?}
kernel = "wendland"
domain = {{ min = [{zero}], max = [{one}], periodic = [{periodic}] }}
physics = {{ background_pressure = 1000.0 }}
time = {{ end_time = 1.0, output_interval = 1.0 }}
[[phase]]
name = "air"
kind = "gas"
rest_density = 1.0
viscosity = 1.8e-5
gamma = 1.4
[[phase]]
name = "liquid"
kind = "liquid"
rest_density = 770.0
viscosity = 1.56e-3
gamma = 7.0
[[surface_tension]]
phases = ["liquid", "air"]
coefficient = 0.0275
[[fluid]]
phase = "liquid"
shape = {{ type = "box", min = [{lo}], max = [{hi}] }}
velocity = {{ type = "random", amplitude = 0.1, seed = 42 }}
[[fluid]]
phase = "air"
shape = {{ type = "box", min = [{zero}], max = [{one}] }}
velocity = {{ type = "random", amplitude = 0.1, seed = 43 }}
"#,
        zero = v(0.0),
        one = v(1.0),
        periodic = vec!["true"; dimension].join(", "),
        lo = slab(1.0 / 3.0),
        hi = slab_max(2.0 / 3.0),
    )
}
