//! `sph-bench solver`: microseconds per particle-step on periodic boxes with small random
//! velocities (Wendland, h = 1.3 dx unless the configuration says quintic), for the default
//! configuration and with each of the paper's optimizations switched off.
//!
//! The initial particle order is shuffled (seeded) for every configuration, standing in for the
//! memory order of a long run; the sorted configurations restore cell order at the first
//! compaction, the unsorted one keeps the scattered order, which is the ablation.
//!
//! The `two-phase` line times the default configuration on the same box holding a liquid slab
//! (the middle third along the last axis) in gas ([`two_phase_box_case`], Braun et al.'s
//! Table I fluids), so it adds the multiphase density and pressure, the colour gradients,
//! curvature and CSF passes of `sph_solver::physics::surface_tension`. Two flat interfaces in an
//! n-particle-wide box put about 4 × 2.6 / n of the particles in the resolved interface band
//! (16 % at n = 64), many more than an atomizer run has, so the figure is an upper bound of the
//! surface-tension cost. The `two-phase/default` ratio is printed from the same run.

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sph_solver::case::{Case, CaseError};
use sph_solver::dispatch::{with_dimension_and_kernel, Typed};
use sph_solver::driver::simulation_from_case;
use sph_solver::kernel::Kernel;
use sph_solver::physics::forces::Precision;
use sph_solver::sim::{BlowUp, Simulation, TimerPhase};
use sph_solver::testing::two_phase_box_case;
use std::path::Path;
use std::time::Instant;

/// One benchmark configuration.
pub struct Config {
    pub name: &'static str,
    pub sorted: bool,
    pub pairs: &'static str,
    pub symmetric: bool,
    pub quintic: bool,
}

pub const CONFIGS: [Config; 6] = [
    Config {
        name: "default",
        sorted: true,
        pairs: "cube-centred",
        symmetric: true,
        quintic: false,
    },
    Config {
        name: "unsorted",
        sorted: false,
        pairs: "cube-centred",
        symmetric: true,
        quintic: false,
    },
    Config {
        name: "particle-centred",
        sorted: true,
        pairs: "particle-centred",
        symmetric: true,
        quintic: false,
    },
    Config {
        name: "cell-pairs",
        sorted: true,
        pairs: "cell-pairs",
        symmetric: true,
        quintic: false,
    },
    Config {
        name: "non-symmetric",
        sorted: true,
        pairs: "cube-centred",
        symmetric: false,
        quintic: false,
    },
    Config {
        name: "quintic",
        sorted: true,
        pairs: "cube-centred",
        symmetric: true,
        quintic: true,
    },
];

/// The case text of a periodic box of `n`^D particles.
pub fn periodic_box_case(dimension: usize, n: usize, config: &Config) -> String {
    let dx = 1.0 / n as f64;
    let v = |x: f64| vec![format!("{x:?}"); dimension].join(", ");
    format!(
        r#"name = "bench-box-{dimension}d"
dimension = {dimension}
dx = {dx:?}
kernel = "{kernel}"
domain = {{ min = [{zero}], max = [{one}], periodic = [{periodic}] }}
physics = {{ background_pressure = 1000.0 }}
time = {{ end_time = 1.0, output_interval = 1.0 }}
numerics = {{ sorted = {sorted}, pairs = "{pairs}", symmetric = {symmetric} }}
[[phase]]
name = "liquid"
kind = "liquid"
rest_density = 1000.0
viscosity = 1e-3
gamma = 7.0
[[fluid]]
phase = "liquid"
shape = {{ type = "box", min = [{zero}], max = [{one}] }}
velocity = {{ type = "random", amplitude = 0.1, seed = 42 }}
"#,
        kernel = if config.quintic {
            "quintic"
        } else {
            "wendland"
        },
        zero = v(0.0),
        one = v(1.0),
        periodic = vec!["true"; dimension].join(", "),
        sorted = config.sorted,
        pairs = config.pairs,
        symmetric = config.symmetric,
    )
}

fn shuffle<const D: usize, K: Kernel<D>>(sim: &mut Simulation<D, K>) {
    let p = &mut sim.parts;
    let mut perm: Vec<usize> = (0..p.n_real).collect();
    perm.shuffle(&mut ChaCha8Rng::seed_from_u64(7));
    p.pos = perm.iter().map(|&k| p.pos[k]).collect();
    p.vel = perm.iter().map(|&k| p.vel[k]).collect();
    p.mass = perm.iter().map(|&k| p.mass[k]).collect();
    p.phase = perm.iter().map(|&k| p.phase[k]).collect();
    p.particle_id = perm.iter().map(|&k| p.particle_id[k]).collect();
}

/// Result of one configuration.
pub struct BenchResult {
    pub particles: usize,
    /// Owned fluid particles (the rest are walls).
    pub fluid_particles: usize,
    pub steps: u64,
    pub us_per_particle_step: f64,
    /// (phase name, µs per particle-step) of the timed steps.
    pub breakdown: Vec<(&'static str, f64)>,
    pub pairs_per_particle: f64,
}

fn time_sim<const D: usize, K: Kernel<D>>(
    case: &Case,
    steps: u64,
    shuffled: bool,
) -> Result<BenchResult, CaseError> {
    let mut sim = simulation_from_case::<D, K>(case, None)?;
    if shuffled {
        shuffle(&mut sim);
    }
    let blow = |e: BlowUp| case.invalid("bench", e.to_string());
    sim.initialize().map_err(blow)?;
    sim.step().map_err(blow)?;
    sim.timers.reset();
    let t0 = Instant::now();
    for _ in 0..steps {
        sim.step().map_err(blow)?;
    }
    let wall = t0.elapsed().as_secs_f64();
    let n = sim.parts.n_real;
    let per = |s: f64| s * 1e6 / (n as f64 * steps as f64);
    let fluid_particles = (0..n)
        .filter(|&i| sim.phases.get(sim.parts.phase[i]).is_fluid())
        .count();
    Ok(BenchResult {
        particles: n,
        fluid_particles,
        steps,
        us_per_particle_step: per(wall),
        breakdown: TimerPhase::ALL
            .iter()
            .map(|&ph| (ph.name(), per(sim.timers.get(ph).as_secs_f64())))
            .collect(),
        pairs_per_particle: sim.pair_count() as f64 / n as f64,
    })
}

/// Time one configuration on a `n`^D box with the force pass at `precision`.
pub fn bench_config(
    dimension: usize,
    n: usize,
    steps: u64,
    config: &Config,
    precision: Precision,
) -> Result<BenchResult, CaseError> {
    let text = periodic_box_case(dimension, n, config);
    let mut case = Case::parse(&text, Path::new("(benchmark case)"))?;
    case.numerics.precision = precision;
    timed_case(&case, steps, true)
}

/// Time the two-phase box (surface tension on) of `n`^D particles with the force pass at
/// `precision`.
pub fn bench_two_phase(
    dimension: usize,
    n: usize,
    steps: u64,
    precision: Precision,
) -> Result<BenchResult, CaseError> {
    let text = two_phase_box_case(dimension, n);
    let mut case = Case::parse(&text, Path::new("(two-phase benchmark case)"))?;
    case.numerics.precision = precision;
    timed_case(&case, steps, true)
}

/// `steps` timed steps of `case` after one untimed step, one thread of the current pool;
/// `shuffled`: the initial particle order shuffled (seeded) first.
pub fn timed_case(case: &Case, steps: u64, shuffled: bool) -> Result<BenchResult, CaseError> {
    struct Timed<'a>(&'a Case, u64, bool);
    impl Typed for Timed<'_> {
        type Output = Result<BenchResult, CaseError>;
        fn call<const D: usize, K: Kernel<D>>(self) -> Self::Output {
            time_sim::<D, K>(self.0, self.1, self.2)
        }
    }
    with_dimension_and_kernel(case.dimension, case.kernel, Timed(case, steps, shuffled))
}

fn print_result(name: &str, dim: usize, r: &BenchResult) {
    println!(
        "bench {name} dim={dim} particles={} steps={} us_per_particle_step={:.4}",
        r.particles, r.steps, r.us_per_particle_step
    );
    let parts: Vec<String> = r
        .breakdown
        .iter()
        .map(|(name, us)| format!("{name}={us:.4}"))
        .collect();
    println!(
        "  breakdown us_per_particle_step: {} (pairs per particle {:.1})",
        parts.join(" "),
        r.pairs_per_particle
    );
}

/// Which lines [`run_benchmarks`] runs.
#[derive(Clone, Debug, Default)]
pub struct Selection {
    /// Smaller boxes and fewer steps (a smoke run).
    pub quick: bool,
    /// Configuration names to run (`default`, …, `two-phase`); empty: all.
    pub only: Vec<String>,
    /// Dimension to run (2 or 3); `None`: both.
    pub dimension: Option<usize>,
    /// The arithmetic of the force pass (`[numerics] precision`) of every line.
    pub precision: Precision,
}

impl Selection {
    fn wants(&self, name: &str) -> bool {
        self.only.is_empty() || self.only.iter().any(|n| n == name)
    }
}

/// Every configuration name [`run_benchmarks`] knows.
pub fn config_names() -> Vec<&'static str> {
    CONFIGS
        .iter()
        .map(|c| c.name)
        .chain(std::iter::once("two-phase"))
        .collect()
}

/// The selected configurations in 3D and 2D, then the two-phase box of each dimension, printed
/// in the `bench …` line format plus the breakdown and (when the default ran too) the
/// two-phase/default ratio.
pub fn run_benchmarks(selection: &Selection) -> Result<(), CaseError> {
    let (n3, n2, steps) = if selection.quick {
        (24, 128, 10)
    } else {
        (64, 512, 50)
    };
    for (dim, n) in [(3, n3), (2, n2)] {
        if selection.dimension.is_some_and(|d| d != dim) {
            continue;
        }
        let mut default_us = None;
        for config in CONFIGS.iter().filter(|c| selection.wants(c.name)) {
            let r = bench_config(dim, n, steps, config, selection.precision)?;
            print_result(config.name, dim, &r);
            if config.name == "default" {
                default_us = Some(r.us_per_particle_step);
            }
        }
        if selection.wants("two-phase") {
            let r = bench_two_phase(dim, n, steps, selection.precision)?;
            print_result("two-phase", dim, &r);
            if let Some(default_us) = default_us {
                println!(
                    "  two-phase/default = {:.2}",
                    r.us_per_particle_step / default_us
                );
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two-phase box holds a liquid third (by particle count) with surface tension on, and
    /// the timed steps run.
    #[test]
    fn two_phase_box_has_a_liquid_slab_with_surface_tension() {
        let n = 12;
        let case = Case::parse(&two_phase_box_case(3, n), Path::new("(test)")).unwrap();
        let sim = simulation_from_case::<3, sph_solver::kernel::Wendland>(&case, None).unwrap();
        assert!(sim.surface.is_active());
        let liquid = (0..sim.parts.n_real)
            .filter(|&i| sim.parts.phase[i] == 1)
            .count();
        assert_eq!(sim.parts.n_real, n * n * n);
        assert_eq!(liquid, n * n * n / 3);
        let r = bench_two_phase(3, n, 2, Precision::F64).unwrap();
        assert_eq!((r.particles, r.steps), (n * n * n, 2));
        assert!(r.us_per_particle_step > 0.0);
    }
}
