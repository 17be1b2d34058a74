//! The `[forcing]` table: hold a phase's mean velocity at a target, optionally relative to
//! another phase and in the frame of that phase ([`crate::physics::forcing`] says why and how).
//!
//! ```toml
//! [forcing]
//! phase = "air"                  # the driven phase (a uniform acceleration on its particles)
//! reference = "liquid"           # optional: the target is relative to this phase's mean
//! velocity = [1.0, 0.0, 0.0]     # target mean velocity of `phase` (relative to `reference`)
//! frame = "reference"            # "lab" (default) or "reference": follow the reference phase
//! relaxation_steps = 20          # an error decays by 1 − 1/relaxation_steps per step
//! ```
//!
//! `frame = "reference"` needs a `reference`, every axis periodic, and no walls, inlets or
//! outlets: only then is a uniform acceleration of every particle a change of frame.

// `!(x > 0.0)` is deliberate in value checks: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::domain::phase_slots;
use super::{Case, CaseError};
use crate::math::Real;
use serde::Deserialize;

/// The frame the stored velocities are in.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum FrameChoice {
    /// The case's own (inertial) frame.
    #[default]
    Lab,
    /// The frame of the reference phase's centre of mass.
    Reference,
}

fn d20() -> Real {
    20.0
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForcingSpec {
    pub phase: String,
    pub reference: Option<String>,
    pub velocity: Vec<Real>,
    #[serde(default)]
    pub frame: FrameChoice,
    #[serde(default = "d20")]
    pub relaxation_steps: Real,
}

impl Case {
    /// The forcing's (driven, reference) phase slots, if the case has a `[forcing]` table.
    pub fn forcing_slots(&self) -> Option<(u8, Option<u8>)> {
        let f = self.forcing.as_ref()?;
        let slots = phase_slots(self);
        let slot = |name: &str| {
            self.phases
                .iter()
                .position(|p| p.name == name)
                .map(|k| slots[k])
        };
        Some((slot(&f.phase)?, f.reference.as_deref().and_then(slot)))
    }

    pub(crate) fn check_forcing(&self) -> Result<(), CaseError> {
        let Some(f) = &self.forcing else {
            return Ok(());
        };
        let known = |n: &str| self.phases.iter().any(|p| p.name == n);
        if !known(&f.phase) {
            return Err(self.invalid("forcing.phase", format!("unknown phase {:?}", f.phase)));
        }
        if let Some(r) = &f.reference {
            if !known(r) {
                return Err(self.invalid("forcing.reference", format!("unknown phase {r:?}")));
            }
            if *r == f.phase {
                return Err(self.invalid(
                    "forcing.reference",
                    "must differ from forcing.phase (a phase relative to itself is always at rest)",
                ));
            }
        }
        let dim = self.dimension;
        if f.velocity.len() != dim || !f.velocity.iter().all(|v| v.is_finite()) {
            return Err(self.invalid("forcing.velocity", format!("needs {dim} finite components")));
        }
        if !(f.relaxation_steps >= 1.0 && f.relaxation_steps.is_finite()) {
            return Err(self.invalid("forcing.relaxation_steps", "must be a number ≥ 1"));
        }
        if f.frame == FrameChoice::Reference {
            let problem = if f.reference.is_none() {
                Some("needs forcing.reference (the phase whose frame to follow)")
            } else if !self.periodic_axes().iter().all(|&p| p) {
                Some("needs every axis periodic (a moving frame is exact only without fixed faces)")
            } else if !self.walls.is_empty() {
                Some("cannot be used with walls (they would have to move with the frame)")
            } else if !self.inlets.is_empty() || !self.outlets.is_empty() {
                Some("cannot be used with inlets or outlets (they are fixed in the lab frame)")
            } else {
                None
            };
            if let Some(p) = problem {
                return Err(self.invalid("forcing.frame", format!("\"reference\" {p}")));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::case::Case;
    use std::path::Path;

    const BOX: &str = r#"
name = "t"
dimension = 2
dx = 0.1
domain = { min = [0.0, 0.0], max = [1.0, 1.0], periodic = [true, true] }
time = { end_time = 1.0, output_interval = 0.1 }
[[phase]]
name = "air"
kind = "gas"
rest_density = 1.0
viscosity = 1e-3
gamma = 1.4
[[phase]]
name = "water"
kind = "liquid"
rest_density = 10.0
viscosity = 1e-3
gamma = 7.0
[[fluid]]
phase = "water"
shape = { type = "circle", centre = [0.5, 0.5], radius = 0.2 }
[[fluid]]
phase = "air"
shape = { type = "box", min = [0.0, 0.0], max = [1.0, 1.0] }
[forcing]
phase = "air"
reference = "water"
velocity = [1.0, 0.0]
frame = "reference"
"#;

    fn err(text: &str) -> String {
        Case::parse(text, Path::new("f.toml"))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn forcing_table_is_checked() {
        let case = Case::parse(BOX, Path::new("f.toml")).unwrap();
        assert_eq!(case.forcing_slots(), Some((0, Some(1))));
        let e = err(&BOX.replace("phase = \"air\"\nreference", "phase = \"oil\"\nreference"));
        assert!(
            e.contains("forcing.phase") && e.contains("oil") && e.contains("f.toml"),
            "{e}"
        );
        let e = err(&BOX.replace("reference = \"water\"", "reference = \"air\""));
        assert!(e.contains("forcing.reference"), "{e}");
        let e = err(&BOX.replace("velocity = [1.0, 0.0]\n", "velocity = [1.0]\n"));
        assert!(e.contains("forcing.velocity"), "{e}");
        let e = err(&BOX.replace(
            "frame = \"reference\"",
            "frame = \"reference\"\nrelaxation_steps = 0.5",
        ));
        assert!(e.contains("forcing.relaxation_steps"), "{e}");
        let e = err(&BOX.replace("reference = \"water\"\n", ""));
        assert!(
            e.contains("forcing.frame") && e.contains("reference"),
            "{e}"
        );
        let e = err(&BOX.replace("periodic = [true, true]", "periodic = [true, false]"));
        assert!(e.contains("forcing.frame") && e.contains("periodic"), "{e}");
        let e = err(&BOX.replace("frame = \"reference\"", "frame = \"drop\""));
        assert!(e.contains("drop"), "{e}");
        let lab = BOX
            .replace("frame = \"reference\"", "")
            .replace("periodic = [true, true]", "periodic = [true, false]");
        assert!(Case::parse(&lab, Path::new("f.toml")).is_ok());
    }
}
