//! Case keys of the multiphase physics: surface tension per phase pair, static contact angles
//! at walls, and permeable (inlet/outlet) boundaries.
//!
//! ```toml
//! [[surface_tension]]              # one table per phase pair
//! phases = ["water", "air"]
//! coefficient = 0.0275             # σ in N/m
//!
//! [[wetting]]                      # static contact angle at the walls, measured through `phase`
//! phase = "water"
//! contact_angle = 60.0             # degrees
//!
//! [[inlet]]                        # buffer box upstream of the inlet face
//! min = [-0.1, 0.0]
//! max = [0.0, 1.0]
//! direction = "+x"                 # flow direction; the inlet face is the downstream box face
//! velocity = 1.0                   # constant speed …
//! profile = [[0.0, 0.0], [0.5, 1.0]]   # … or (transverse position, speed) points, linear
//! profile_axis = 1                 # transverse axis of the profile (default: the next axis)
//! relaxation_length = 0.1          # fluid this far past the face relaxes towards the inlet
//!                                  # velocity (default: the buffer length; 0: off)
//!
//! [[outlet]]                       # buffer box downstream of the outlet face
//! min = [1.0, 0.0]
//! max = [1.1, 1.0]
//! direction = "+x"
//! pressure = 0.0                   # prescribed pressure in the buffer (default: background)
//! ```
//!
//! Inlet and outlet buffers are at least two cut-offs long in the flow direction
//! ([`crate::boundaries`] says why); an inlet's length is a whole number of dx.
//!
//! Choices made here:
//! - With exactly two fluid phases and one `[[wetting]]` entry, the other phase gets the
//!   supplementary angle 180° − θ (the same contact line seen from the other side). A phase
//!   without an angle keeps its uncorrected interface normal at walls.
//! - The capillary velocity scale of a phase in the derived sound speeds is √(σ / (ρ L)) with
//!   its own density ρ, the largest σ of the pairs it belongs to, and L =
//!   `physics.capillary_length` (default 10 dx, the smallest radius a case resolves
//!   reasonably): c ≥ 10 × that keeps the Laplace pressure σ/L a ≤ 1 % density change of that
//!   phase. Each phase needs it: the CSF jump sits in the heavy phase, but the light phase next
//!   to the interface must carry the pressure of the heavy one; with the heavy phase's (much
//!   lower) scale the gas is squeezed around a 770:1 droplet and its mode-2 period comes out
//!   26 % (dx = R/12.5) to 49 % (R/25) long.

// `!(x > 0.0)` is deliberate in value checks: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::domain::phase_slots;
use super::{Case, CaseError};
use crate::math::Real;
use crate::particles::WALL_PHASE;
use serde::Deserialize;

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceTensionSpec {
    pub phases: [String; 2],
    pub coefficient: Real,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WettingSpec {
    pub phase: String,
    /// Static contact angle in degrees, measured through `phase`.
    pub contact_angle: Real,
}

/// Flow direction of a permeable boundary: an axis and a sign, written `+x`, `-y`, `+z`, …
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Direction {
    pub axis: usize,
    pub positive: bool,
}

impl<'de> Deserialize<'de> for Direction {
    fn deserialize<De: serde::Deserializer<'de>>(d: De) -> Result<Self, De::Error> {
        let s = String::deserialize(d)?;
        let (sign, axis) = s.split_at(s.len().min(1));
        let positive = match sign {
            "+" => true,
            "-" => false,
            _ => {
                return Err(serde::de::Error::custom(format!(
                    "direction {s:?}: expected +x, -x, +y, -y, +z or -z"
                )))
            }
        };
        let axis = match axis {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => {
                return Err(serde::de::Error::custom(format!(
                    "direction {s:?}: expected +x, -x, +y, -y, +z or -z"
                )))
            }
        };
        Ok(Direction { axis, positive })
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InletSpec {
    pub min: Vec<Real>,
    pub max: Vec<Real>,
    pub direction: Direction,
    pub velocity: Option<Real>,
    #[serde(default)]
    pub profile: Vec<[Real; 2]>,
    pub profile_axis: Option<usize>,
    /// Length of the relaxation zone downstream of the face (default: the buffer length; 0
    /// turns it off).
    pub relaxation_length: Option<Real>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutletSpec {
    pub min: Vec<Real>,
    pub max: Vec<Real>,
    pub direction: Direction,
    /// Pressure of the outlet buffer (default: the background pressure).
    pub pressure: Option<Real>,
}

impl InletSpec {
    /// The transverse axis the profile runs along.
    pub fn profile_axis(&self, dimension: usize) -> usize {
        self.profile_axis
            .unwrap_or((self.direction.axis + 1) % dimension)
    }
}

fn slot_of(case: &Case, name: &str) -> Option<u8> {
    let slots = phase_slots(case);
    case.phases
        .iter()
        .position(|p| p.name == name)
        .map(|k| slots[k])
}

/// Number of phase slots of the case's phase table (walls included).
pub fn phase_slot_count(case: &Case) -> usize {
    phase_slots(case)
        .into_iter()
        .max()
        .unwrap_or(0)
        .max(WALL_PHASE) as usize
        + 1
}

/// σ of every ordered pair of phase slots (row-major, n × n; 0 where no tension is given).
pub fn surface_tension_table(case: &Case) -> Vec<Real> {
    let n = phase_slot_count(case);
    let mut t = vec![0.0; n * n];
    for st in &case.surface_tension {
        if let (Some(a), Some(b)) = (slot_of(case, &st.phases[0]), slot_of(case, &st.phases[1])) {
            t[a as usize * n + b as usize] = st.coefficient;
            t[b as usize * n + a as usize] = st.coefficient;
        }
    }
    t
}

/// Static contact angle (radians) of every phase slot, where one applies.
pub fn contact_angles(case: &Case) -> Vec<Option<Real>> {
    let n = phase_slot_count(case);
    let mut out = vec![None; n];
    for w in &case.wetting {
        if let Some(s) = slot_of(case, &w.phase) {
            out[s as usize] = Some(w.contact_angle.to_radians());
        }
    }
    if case.wetting.len() == 1 && case.phases.len() == 2 {
        let given = slot_of(case, &case.wetting[0].phase);
        for p in &case.phases {
            let s = slot_of(case, &p.name);
            if s != given {
                if let Some(s) = s {
                    out[s as usize] =
                        Some(std::f64::consts::PI - case.wetting[0].contact_angle.to_radians());
                }
            }
        }
    }
    out
}

/// The capillary velocity scale of phase `name`: the largest √(σ/(ρ L)) over the pairs it is
/// part of (0 without surface tension).
pub fn capillary_velocity(case: &Case, name: &str) -> Real {
    let length = case.physics.capillary_length.unwrap_or(10.0 * case.dx);
    let density = case
        .phases
        .iter()
        .find(|p| p.name == name)
        .map_or(0.0, |p| p.rest_density);
    case.surface_tension
        .iter()
        .filter(|st| st.phases.iter().any(|p| p == name))
        .map(|st| (st.coefficient / (density * length)).sqrt())
        .fold(0.0, Real::max)
}

impl Case {
    fn check_buffer_length(&self, key: &str, length: Real) -> Result<(), CaseError> {
        if length < 2.0 * self.cutoff() - 1e-12 {
            return Err(self.invalid(
                format!("{key}.max"),
                format!(
                    "the buffer must be at least two cut-offs ({}) long in the flow direction",
                    2.0 * self.cutoff()
                ),
            ));
        }
        Ok(())
    }

    pub(crate) fn check_multiphase(&self) -> Result<(), CaseError> {
        let dim = self.dimension;
        let known = |n: &str| self.phases.iter().any(|p| p.name == n);
        if let Some(l) = self.physics.capillary_length {
            if !(l > 0.0) {
                return Err(self.invalid("physics.capillary_length", "must be > 0"));
            }
        }
        for (k, st) in self.surface_tension.iter().enumerate() {
            for name in &st.phases {
                if !known(name) {
                    return Err(self.invalid(
                        format!("surface_tension[{k}].phases"),
                        format!("unknown phase {name:?}"),
                    ));
                }
            }
            if st.phases[0] == st.phases[1] {
                return Err(self.invalid(
                    format!("surface_tension[{k}].phases"),
                    "needs two different phases",
                ));
            }
            if self.surface_tension[..k].iter().any(|o| {
                (o.phases[0] == st.phases[0] && o.phases[1] == st.phases[1])
                    || (o.phases[0] == st.phases[1] && o.phases[1] == st.phases[0])
            }) {
                return Err(self.invalid(
                    format!("surface_tension[{k}].phases"),
                    "this phase pair already has a coefficient",
                ));
            }
            if !(st.coefficient >= 0.0 && st.coefficient.is_finite()) {
                return Err(self.invalid(
                    format!("surface_tension[{k}].coefficient"),
                    "must be a number ≥ 0",
                ));
            }
        }
        for (k, w) in self.wetting.iter().enumerate() {
            if !known(&w.phase) {
                return Err(self.invalid(
                    format!("wetting[{k}].phase"),
                    format!("unknown phase {:?}", w.phase),
                ));
            }
            if !(w.contact_angle > 0.0 && w.contact_angle < 180.0) {
                return Err(self.invalid(
                    format!("wetting[{k}].contact_angle"),
                    "must lie strictly between 0 and 180 degrees",
                ));
            }
        }
        let check_box = |key: String, min: &[Real], max: &[Real], dir: Direction| {
            if min.len() != dim || max.len() != dim {
                return Err(self.invalid(format!("{key}.min"), format!("needs {dim} components")));
            }
            if min.iter().zip(max).any(|(a, b)| !(a < b)) {
                return Err(self.invalid(format!("{key}.max"), "must exceed min on every axis"));
            }
            if dir.axis >= dim {
                return Err(self.invalid(
                    format!("{key}.direction"),
                    format!("axis {} does not exist in {dim}D", dir.axis),
                ));
            }
            if self.periodic_axes()[dir.axis] {
                return Err(self.invalid(
                    format!("{key}.direction"),
                    "a permeable boundary cannot face along a periodic axis",
                ));
            }
            Ok(())
        };
        for (k, inlet) in self.inlets.iter().enumerate() {
            let key = format!("inlet[{k}]");
            check_box(key.clone(), &inlet.min, &inlet.max, inlet.direction)?;
            match (inlet.velocity, inlet.profile.is_empty()) {
                (Some(v), true) if v > 0.0 => {}
                (None, false) => {
                    let axis = inlet.profile_axis(dim);
                    if axis >= dim || axis == inlet.direction.axis {
                        return Err(self.invalid(
                            format!("{key}.profile_axis"),
                            "must be an axis across the flow direction",
                        ));
                    }
                    if inlet.profile.windows(2).any(|w| !(w[0][0] < w[1][0])) {
                        return Err(self.invalid(
                            format!("{key}.profile"),
                            "positions must increase strictly",
                        ));
                    }
                    if inlet.profile.iter().any(|p| !(p[1] >= 0.0)) {
                        return Err(self.invalid(format!("{key}.profile"), "speeds must be ≥ 0"));
                    }
                }
                _ => {
                    return Err(self.invalid(
                        key,
                        "give either `velocity` (a positive speed) or `profile` points",
                    ))
                }
            }
            let length = inlet.max[inlet.direction.axis] - inlet.min[inlet.direction.axis];
            let layers = length / self.dx;
            if (layers - layers.round()).abs() > 1e-6 {
                return Err(self.invalid(
                    format!("{key}.max"),
                    "the buffer length in the flow direction must be a whole number of dx (new particles are spawned one buffer length upstream)",
                ));
            }
            self.check_buffer_length(&key, length)?;
            if let Some(l) = inlet.relaxation_length {
                if !(l >= 0.0 && l.is_finite()) {
                    return Err(self.invalid(
                        format!("{key}.relaxation_length"),
                        "must be a finite length ≥ 0",
                    ));
                }
            }
        }
        for (k, outlet) in self.outlets.iter().enumerate() {
            let key = format!("outlet[{k}]");
            check_box(key.clone(), &outlet.min, &outlet.max, outlet.direction)?;
            let a = outlet.direction.axis;
            self.check_buffer_length(&key, outlet.max[a] - outlet.min[a])?;
            if let Some(p) = outlet.pressure {
                if !p.is_finite() {
                    return Err(self.invalid(format!("{key}.pressure"), "must be a finite number"));
                }
            }
        }
        Ok(())
    }
}
