//! Case files (TOML): the description of a run, parsed with unknown keys rejected and checked
//! for consistency; every error names the file and the key.
//!
//! Choices made here:
//! - Phases are `[[phase]]` tables with a `kind` (`liquid` or `gas`). Phase indices follow the
//!   H5Part schema (ARCHITECTURE.md): the first gas is 0, the first liquid 1, walls are 2, further
//!   phases 3, 4, … in declaration order; unused slots are named `unused` in the file's phase
//!   table.
//! - The sound speed of a phase, unless given, is c = max(10 U, 10 √(2 |g⊥| H), η/(ρ₀ h)):
//!   U the larger of `physics.reference_velocity` and the largest initial speed, g⊥ the body
//!   acceleration on the non-periodic axes and H the fluid's extent along it (hydrostatic and
//!   dam-break velocity scales), η/(ρ₀ h) the viscous velocity scale.
//! - Lattice points sit at `lattice_origin + (k + ½) dx` inside the domain box; on a periodic
//!   axis dx must tile the box exactly.
//! - Walls are `[[wall]]` shapes filled on their `inside` (solid obstacles) or `outside`
//!   (containers) within `layers` lattice spacings of the surface; the default
//!   `layers = ⌈cut-off / dx⌉` makes the wall at least one cut-off thick. A point claimed by a
//!   wall is never fluid; among fluid regions the first that contains a point wins.
//! - Particle masses are ρ₀ / σ_lattice (σ_lattice the kernel sum over the lattice), so the
//!   initial lattice is exactly at rest density; wall particles have the volume 1 / σ_lattice.
//! - `physics.artificial_viscosity = α` adds the dynamic viscosity α ρ₀ c h / (2(D + 2)) to each
//!   fluid phase (Monaghan's ν = α c h / 8 in 2D, / 10 in 3D) in the physical viscous term: the
//!   dissipation wall-bounded, nearly inviscid cases need against acoustic noise that the
//!   generalized wall condition feeds (a closed tank at rest otherwise gains kinetic energy).
//! - `time.dt_floor` defaults to 10⁻³ × the acoustic Δt of the case at rest.
//! - `physics.shifting = C` turns on the particle shifting of [`crate::physics::shifting`] with
//!   the transport pressure C ρ₀ c² (0, the default, leaves it off; 1 is Adami et al.'s
//!   strength); particles whose number density is below `physics.shifting_surface_ratio`
//!   (default 0.95) of the lattice's mark a free surface, near which nothing is shifted.

//! - `[numerics]`: `sorted` (compaction into cell order, default true), `pairs`
//!   (`cube-centred`, the default, `particle-centred` or `cell-pairs`), `symmetric` (each pair
//!   evaluated once and applied ±, default true) and `precision = "f64" | "f32"` (default
//!   `"f64"`): the arithmetic of the pressure and viscous pair-force pass. At `"f32"` the pass
//!   reads 32-byte records (positions in 32-bit fixed point, velocities and p/σ², 1/σ² in
//!   `f32`), evaluates each pair in `f32` and sums the pairs of a particle in `f64`
//!   ([`crate::physics::forces::ForceInput32`]); every other pass, the state and the output
//!   stay `f64`. The two differ by the `f32` rounding of the pair forces (bounded in
//!   `solver/tests/force_precision.rs`), so `"f32"` runs are not bitwise those of `"f64"`.
//! - The multiphase keys (`[[surface_tension]]`, `[[wetting]]`, `[[inlet]]`, `[[outlet]]`,
//!   `physics.capillary_length`) and their choices are documented in [`multiphase`]; the
//!   `circle` shape and the `strain` and `profile` initial velocities serve the droplet and
//!   channel cases.
//! - The `[forcing]` table (a phase's mean velocity held at a target, relative to another phase
//!   and in its frame) is documented in [`forcing`].
//! - The `[output]` table (`precision = "f64" | "f32"`, the stored type of the floating-point
//!   columns) is documented in [`output`]; `[parallel]` (the process grid, the output split)
//!   in [`parallel`].

// `!(x > 0.0)` is deliberate in value checks: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod domain;
pub mod forcing;
pub mod geometry;
pub mod lattice;
pub mod multiphase;
pub mod open_boundaries;
pub mod output;
pub mod parallel;

pub use domain::{build_domain, case_phases, lattice_sigma, Domain, SpeedScales};

use crate::math::Real;
use geometry::Shape;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A case file that could not be used.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    #[error("cannot read case file {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("case file {path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("case file {path}: key `{key}`: {problem}")]
    Invalid {
        path: PathBuf,
        key: String,
        problem: String,
    },
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum KernelChoice {
    #[default]
    Wendland,
    Quintic,
}

impl KernelChoice {
    pub fn name(self) -> &'static str {
        match self {
            KernelChoice::Wendland => "wendland",
            KernelChoice::Quintic => "quintic",
        }
    }

    pub fn default_h_factor(self) -> Real {
        match self {
            KernelChoice::Wendland => 1.3,
            KernelChoice::Quintic => 1.0,
        }
    }

    /// Support radius in units of h.
    pub fn support(self) -> Real {
        match self {
            KernelChoice::Wendland => 2.0,
            KernelChoice::Quintic => 3.0,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum PairsChoice {
    #[default]
    CubeCentred,
    ParticleCentred,
    CellPairs,
}

/// The `[units]` table of a dimensionless case: the names of its scales of length, velocity
/// and density (e.g. the drop diameter `D`, the gas speed `U`, the gas density `ρ_g`). Without
/// it a case is in SI units. The output files carry them ([`sph_h5part::schema::UnitSystem`]),
/// so post-processors label lengths `0.98 D` rather than in metres.
#[derive(Clone, Debug, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct UnitsSpec {
    pub length: String,
    pub velocity: String,
    pub density: String,
    /// A name for the unit of time, length/velocity (e.g. `t_σ` when the scales make it the
    /// capillary time); default `length/velocity`.
    pub time: Option<String>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    pub min: Vec<Real>,
    pub max: Vec<Real>,
    #[serde(default)]
    pub periodic: Vec<bool>,
    #[serde(default)]
    pub lattice_origin: Vec<Real>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSpec {
    #[serde(default)]
    pub gravity: Vec<Real>,
    /// An extra body acceleration (e.g. the driving force of Poiseuille flow).
    #[serde(default)]
    pub body_force: Vec<Real>,
    #[serde(default)]
    pub background_pressure: Real,
    pub min_pressure: Option<Real>,
    #[serde(default)]
    pub gravity_ramp_time: Real,
    /// Monaghan α of an artificial viscosity added to every fluid phase (0: none).
    #[serde(default)]
    pub artificial_viscosity: Real,
    pub reference_velocity: Option<Real>,
    /// Length scale L of the capillary velocity √(σ/(ρ L)) in the derived sound speeds.
    pub capillary_length: Option<Real>,
    /// Particle-shifting coefficient C (0: off).
    #[serde(default)]
    pub shifting: Real,
    #[serde(default = "d095")]
    pub shifting_surface_ratio: Real,
}

fn d095() -> Real {
    0.95
}

impl Default for PhysicsSpec {
    fn default() -> Self {
        PhysicsSpec {
            gravity: Vec::new(),
            body_force: Vec::new(),
            background_pressure: 0.0,
            min_pressure: None,
            gravity_ramp_time: 0.0,
            artificial_viscosity: 0.0,
            reference_velocity: None,
            capillary_length: None,
            shifting: 0.0,
            shifting_surface_ratio: d095(),
        }
    }
}

fn d025() -> Real {
    0.25
}
fn d0125() -> Real {
    0.125
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    pub end_time: Real,
    pub output_interval: Real,
    #[serde(default = "d025")]
    pub cfl: Real,
    #[serde(default = "d0125")]
    pub viscous: Real,
    #[serde(default = "d025")]
    pub gravity: Real,
    #[serde(default = "d025")]
    pub surface_tension: Real,
    pub dt_floor: Option<Real>,
}

fn yes() -> bool {
    true
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NumericsSpec {
    #[serde(default = "yes")]
    pub sorted: bool,
    #[serde(default)]
    pub pairs: PairsChoice,
    #[serde(default = "yes")]
    pub symmetric: bool,
    /// The arithmetic of the pressure and viscous pair-force pass (`"f64"` or `"f32"`).
    #[serde(default)]
    pub precision: crate::physics::forces::Precision,
}

impl Default for NumericsSpec {
    fn default() -> Self {
        NumericsSpec {
            sorted: true,
            pairs: PairsChoice::CubeCentred,
            symmetric: true,
            precision: crate::physics::forces::Precision::F64,
        }
    }
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum FluidKind {
    Liquid,
    Gas,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpec {
    pub name: String,
    pub kind: FluidKind,
    pub rest_density: Real,
    pub viscosity: Real,
    pub gamma: Real,
    pub sound_speed: Option<Real>,
}

/// Initial velocity of a fluid region.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum VelocitySpec {
    Uniform {
        value: Vec<Real>,
    },
    /// u = −U cos(2πx/L) sin(2πy/L), v = U sin(2πx/L) cos(2πy/L).
    TaylorGreen {
        amplitude: Real,
        length: Real,
    },
    /// Each component uniform in [−amplitude, amplitude], reproducible from `seed`.
    Random {
        amplitude: Real,
        seed: u64,
    },
    /// Planar strain about `centre`: u = rate (x − x_c), v = −rate (y − y_c) (divergence-free;
    /// the mode-2 start of an oscillating droplet).
    Strain {
        centre: Vec<Real>,
        rate: Real,
    },
    /// Speed along `axis` piecewise-linear in the coordinate `profile_axis` from (position,
    /// speed) points, clamped beyond the ends (the developed state of an inlet profile).
    Profile {
        axis: usize,
        profile_axis: usize,
        points: Vec<[Real; 2]>,
    },
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidSpec {
    pub phase: String,
    pub shape: Shape,
    pub velocity: Option<VelocitySpec>,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum WallSide {
    #[default]
    Inside,
    Outside,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    pub shape: Shape,
    #[serde(default)]
    pub side: WallSide,
    pub layers: Option<usize>,
}

/// A parsed and checked case file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub name: String,
    pub dimension: usize,
    pub dx: Real,
    #[serde(default)]
    pub kernel: KernelChoice,
    /// h / dx; the kernel's default (Wendland 1.3, quintic 1.0) if absent.
    pub h_factor: Option<Real>,
    pub domain: DomainSpec,
    #[serde(default)]
    pub physics: PhysicsSpec,
    pub time: TimeSpec,
    #[serde(default)]
    pub numerics: NumericsSpec,
    #[serde(rename = "phase")]
    pub phases: Vec<PhaseSpec>,
    #[serde(default, rename = "fluid")]
    pub fluids: Vec<FluidSpec>,
    #[serde(default, rename = "wall")]
    pub walls: Vec<WallSpec>,
    #[serde(default, rename = "surface_tension")]
    pub surface_tension: Vec<multiphase::SurfaceTensionSpec>,
    #[serde(default, rename = "wetting")]
    pub wetting: Vec<multiphase::WettingSpec>,
    #[serde(default, rename = "inlet")]
    pub inlets: Vec<open_boundaries::InletSpec>,
    #[serde(default, rename = "outlet")]
    pub outlets: Vec<open_boundaries::OutletSpec>,
    #[serde(default)]
    pub parallel: parallel::ParallelSpec,
    #[serde(default)]
    pub output: output::OutputSpec,
    pub forcing: Option<forcing::ForcingSpec>,
    pub units: Option<UnitsSpec>,
    /// The file text (stored in every output file), and where it came from.
    #[serde(skip)]
    pub source_text: String,
    #[serde(skip)]
    pub source_path: PathBuf,
}

/// A TOML error as one line: where (`line L, column C`, from the error's span) and what
/// (`invalid array; expected `]``), without the quoted source lines of its own display.
fn toml_message(e: &toml::de::Error, text: &str) -> String {
    let what = e
        .message()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ");
    match e.span() {
        Some(span) => {
            // An error at the end of the text points after its last character, not at the
            // line its trailing newline starts.
            let start = span.start.min(text.trim_end().len());
            let before = text.get(..start).unwrap_or(text);
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().unwrap_or("").chars().count() + 1;
            format!("line {line}, column {column}: {what}")
        }
        None => what,
    }
}

impl Case {
    /// The units the case's numbers are in.
    pub fn unit_system(&self) -> sph_h5part::schema::UnitSystem {
        match &self.units {
            None => sph_h5part::schema::UnitSystem::Si,
            Some(u) => sph_h5part::schema::UnitSystem::Scaled {
                length: u.length.clone(),
                velocity: u.velocity.clone(),
                density: u.density.clone(),
                time: u
                    .time
                    .clone()
                    .unwrap_or_else(|| format!("{}/{}", u.length, u.velocity)),
            },
        }
    }

    /// Read and check a case file.
    pub fn load(path: &Path) -> Result<Case, CaseError> {
        let text = std::fs::read_to_string(path).map_err(|source| CaseError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Case::parse(&text, path)
    }

    /// Parse and check case text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Case, CaseError> {
        let mut case: Case = toml::from_str(text).map_err(|e| CaseError::Parse {
            path: path.to_path_buf(),
            message: toml_message(&e, text),
        })?;
        case.source_text = text.to_string();
        case.source_path = path.to_path_buf();
        case.check()?;
        Ok(case)
    }

    pub fn invalid(&self, key: impl Into<String>, problem: impl Into<String>) -> CaseError {
        CaseError::Invalid {
            path: self.source_path.clone(),
            key: key.into(),
            problem: problem.into(),
        }
    }

    pub fn h(&self) -> Real {
        self.h_factor.unwrap_or(self.kernel.default_h_factor()) * self.dx
    }

    pub fn cutoff(&self) -> Real {
        self.kernel.support() * self.h()
    }

    pub fn periodic_axes(&self) -> Vec<bool> {
        (0..self.dimension)
            .map(|d| self.domain.periodic.get(d).copied().unwrap_or(false))
            .collect()
    }

    /// A component list of a vector key, padded with zeros to the dimension.
    pub fn vector(&self, v: &[Real]) -> Vec<Real> {
        (0..self.dimension)
            .map(|d| v.get(d).copied().unwrap_or(0.0))
            .collect()
    }

    /// The same case at another resolution (validation runs at CI and full size).
    pub fn with_dx(mut self, dx: Real) -> Result<Case, CaseError> {
        self.dx = dx;
        self.check()?;
        Ok(self)
    }

    fn check(&self) -> Result<(), CaseError> {
        let dim = self.dimension;
        if dim != 2 && dim != 3 {
            return Err(self.invalid("dimension", format!("must be 2 or 3, not {dim}")));
        }
        if !(self.dx > 0.0 && self.dx.is_finite()) {
            return Err(self.invalid("dx", "must be a positive number"));
        }
        if let Some(f) = self.h_factor {
            if !(f > 0.5 && f < 4.0) {
                return Err(self.invalid("h_factor", "must lie in (0.5, 4)"));
            }
        }
        let d = &self.domain;
        if d.min.len() != dim || d.max.len() != dim {
            return Err(self.invalid(
                "domain.min",
                format!("domain.min and domain.max need {dim} components"),
            ));
        }
        if !d.periodic.is_empty() && d.periodic.len() != dim {
            return Err(self.invalid("domain.periodic", format!("needs {dim} entries")));
        }
        if !d.lattice_origin.is_empty() && d.lattice_origin.len() != dim {
            return Err(self.invalid("domain.lattice_origin", format!("needs {dim} components")));
        }
        for k in 0..dim {
            if !(d.max[k] - d.min[k] >= self.cutoff()) {
                return Err(self.invalid(
                    "domain.max",
                    format!(
                        "axis {k}: the box must be at least one cut-off ({}) long",
                        self.cutoff()
                    ),
                ));
            }
        }
        for (k, &p) in self.periodic_axes().iter().enumerate() {
            if p {
                let cells = (d.max[k] - d.min[k]) / self.dx;
                let origin = d.lattice_origin.get(k).copied().unwrap_or(0.0);
                let shift = (d.min[k] - origin) / self.dx;
                if (cells - cells.round()).abs() > 1e-6 || (shift - shift.round()).abs() > 1e-6 {
                    return Err(self.invalid(
                        "domain.periodic",
                        format!("axis {k} is periodic, so dx must tile domain.min..domain.max from the lattice origin"),
                    ));
                }
            }
        }
        for (key, v) in [
            ("physics.gravity", &self.physics.gravity),
            ("physics.body_force", &self.physics.body_force),
        ] {
            if !v.is_empty() && v.len() != dim {
                return Err(self.invalid(key, format!("needs {dim} components")));
            }
        }
        if let Some(u) = self.physics.reference_velocity {
            if !(u >= 0.0) {
                return Err(self.invalid("physics.reference_velocity", "must be ≥ 0"));
            }
        }
        if !(self.physics.artificial_viscosity >= 0.0 && self.physics.artificial_viscosity < 10.0) {
            return Err(self.invalid("physics.artificial_viscosity", "must lie in [0, 10)"));
        }
        if !(self.physics.shifting >= 0.0 && self.physics.shifting <= 10.0) {
            return Err(self.invalid("physics.shifting", "must lie in [0, 10]"));
        }
        if !(self.physics.shifting_surface_ratio > 0.0
            && self.physics.shifting_surface_ratio <= 1.0)
        {
            return Err(self.invalid("physics.shifting_surface_ratio", "must lie in (0, 1]"));
        }
        if !(self.physics.gravity_ramp_time >= 0.0) {
            return Err(self.invalid("physics.gravity_ramp_time", "must be ≥ 0"));
        }
        let t = &self.time;
        // The same rule as `sph-solve run --end-time` (an infinite end time never stops).
        if !(t.end_time > 0.0 && t.end_time.is_finite()) {
            return Err(self.invalid("time.end_time", "must be a finite number > 0"));
        }
        if !(t.output_interval > 0.0) {
            return Err(self.invalid("time.output_interval", "must be > 0"));
        }
        for (key, f) in [
            ("time.cfl", t.cfl),
            ("time.viscous", t.viscous),
            ("time.gravity", t.gravity),
            ("time.surface_tension", t.surface_tension),
        ] {
            if !(f > 0.0 && f.is_finite()) {
                return Err(self.invalid(key, "a Δt factor must be a positive number"));
            }
        }
        if let Some(f) = t.dt_floor {
            if !(f > 0.0) {
                return Err(self.invalid("time.dt_floor", "must be > 0"));
            }
        }
        if self.phases.is_empty() {
            return Err(self.invalid("phase", "at least one [[phase]] is needed"));
        }
        for (k, ph) in self.phases.iter().enumerate() {
            let key = |s: &str| format!("phase[{k}].{s}");
            if self.phases[..k].iter().any(|o| o.name == ph.name) {
                return Err(
                    self.invalid(key("name"), format!("duplicate phase name {:?}", ph.name))
                );
            }
            if ph.name == "wall" || ph.name == "unused" {
                return Err(self.invalid(key("name"), format!("{:?} is reserved", ph.name)));
            }
            if !(ph.rest_density > 0.0) {
                return Err(self.invalid(key("rest_density"), "must be > 0"));
            }
            if !(ph.viscosity >= 0.0) {
                return Err(self.invalid(key("viscosity"), "must be ≥ 0"));
            }
            if !(ph.gamma >= 1.0) {
                return Err(self.invalid(key("gamma"), "must be ≥ 1"));
            }
            if let Some(c) = ph.sound_speed {
                if !(c > 0.0) {
                    return Err(self.invalid(key("sound_speed"), "must be > 0"));
                }
            }
        }
        if self.phases.len() > 250 {
            return Err(self.invalid("phase", "too many phases"));
        }
        if self.fluids.is_empty() {
            return Err(self.invalid("fluid", "at least one [[fluid]] region is needed"));
        }
        for (k, f) in self.fluids.iter().enumerate() {
            if !self.phases.iter().any(|p| p.name == f.phase) {
                return Err(self.invalid(
                    format!("fluid[{k}].phase"),
                    format!("unknown phase {:?}", f.phase),
                ));
            }
            f.shape
                .check(dim)
                .map_err(|(sub, m)| self.invalid(format!("fluid[{k}].shape.{sub}"), m))?;
            match &f.velocity {
                Some(VelocitySpec::Uniform { value }) if value.len() != dim => {
                    return Err(self.invalid(
                        format!("fluid[{k}].velocity.value"),
                        format!("needs {dim} components"),
                    ));
                }
                Some(VelocitySpec::TaylorGreen { length, .. }) if !(*length > 0.0) => {
                    return Err(self.invalid(format!("fluid[{k}].velocity.length"), "must be > 0"));
                }
                Some(VelocitySpec::Random { amplitude, .. }) if !(*amplitude >= 0.0) => {
                    return Err(
                        self.invalid(format!("fluid[{k}].velocity.amplitude"), "must be ≥ 0")
                    );
                }
                Some(VelocitySpec::Profile {
                    axis,
                    profile_axis,
                    points,
                }) if *axis >= dim
                    || *profile_axis >= dim
                    || points.is_empty()
                    || points.windows(2).any(|w| !(w[0][0] < w[1][0])) =>
                {
                    return Err(self.invalid(
                        format!("fluid[{k}].velocity"),
                        "a profile needs axes below the dimension and points with increasing positions",
                    ));
                }
                Some(VelocitySpec::Strain { centre, .. }) if centre.len() != dim => {
                    return Err(self.invalid(
                        format!("fluid[{k}].velocity.centre"),
                        format!("needs {dim} components"),
                    ));
                }
                _ => {}
            }
        }
        for (k, w) in self.walls.iter().enumerate() {
            w.shape
                .check(dim)
                .map_err(|(sub, m)| self.invalid(format!("wall[{k}].shape.{sub}"), m))?;
            if let Some(l) = w.layers {
                let needed = (self.cutoff() / self.dx - 1e-9).ceil() as usize;
                if l < needed {
                    return Err(self.invalid(
                        format!("wall[{k}].layers"),
                        format!(
                            "{l} layers are thinner than the cut-off; at least {needed} are needed"
                        ),
                    ));
                }
            }
        }
        self.check_multiphase()?;
        self.check_open_boundaries()?;
        self.check_forcing()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
name = "t"
dimension = 2
dx = 0.1
domain = { min = [0.0, 0.0], max = [1.0, 1.0] }
time = { end_time = 1.0, output_interval = 0.1 }
[[phase]]
name = "water"
kind = "liquid"
rest_density = 1000.0
viscosity = 1e-3
gamma = 7.0
sound_speed = 10.0
[[fluid]]
phase = "water"
shape = { type = "box", min = [0.0, 0.0], max = [0.5, 0.5] }
"#;

    fn err(text: &str) -> String {
        Case::parse(text, Path::new("x.toml"))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn errors_name_the_key() {
        assert!(Case::parse(GOOD, Path::new("x.toml")).is_ok());
        let e = err(&GOOD.replace("gamma = 7.0", "gamma = 7.0\ngama = 1"));
        assert!(e.contains("gama") && e.contains("x.toml"), "{e}");
        let e = err(&GOOD.replace("dx = 0.1", "dx = -0.1"));
        assert!(e.contains("`dx`"), "{e}");
        let e = err(&GOOD.replace("phase = \"water\"", "phase = \"oil\""));
        assert!(e.contains("fluid[0].phase") && e.contains("oil"), "{e}");
        let e = err(&GOOD.replace("type = \"box\", min", "type = \"box\", radius = 1, min"));
        assert!(e.contains("radius"), "{e}");
        let e = err(&GOOD.replace("type = \"box\"", "type = \"sphere\""));
        assert!(e.contains("line 16") && e.contains("`min`"), "{e}");
        let e = err(&GOOD.replace("output_interval = 0.1", "output_interval = 0.0"));
        assert!(e.contains("time.output_interval"), "{e}");
    }
}
