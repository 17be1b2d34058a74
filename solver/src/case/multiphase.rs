//! Case keys of the multiphase physics: surface tension per phase pair and static contact
//! angles at walls (the inlet and outlet keys: [`super::open_boundaries`]).
//!
//! ```toml
//! [[surface_tension]]              # one table per phase pair
//! phases = ["water", "air"]
//! coefficient = 0.0275             # σ in N/m
//!
//! [[wetting]]                      # static contact angle at the walls, measured through `phase`
//! phase = "water"
//! contact_angle = 60.0             # degrees
//! ```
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
    pub(crate) fn check_multiphase(&self) -> Result<(), CaseError> {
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
        Ok(())
    }
}
