//! Case keys of the permeable (inlet and outlet) boundaries, and the inlet velocity profile.
//!
//! ```toml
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
//! ([`crate::physics::open_boundaries`] says why); an inlet's length is a whole number of dx.

// `!(x > 0.0)` is deliberate in value checks: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::{Case, CaseError};
use crate::math::Real;
use serde::Deserialize;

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

/// Prescribed inflow speed.
#[derive(Clone, Debug)]
pub enum Profile {
    Constant(Real),
    /// (transverse position, speed) points along `axis`, linear in between.
    PiecewiseLinear {
        axis: usize,
        points: Vec<[Real; 2]>,
    },
}

impl Profile {
    /// Speed at transverse position `s`, clamped to the end values outside the points.
    pub fn speed(&self, x: &[Real]) -> Real {
        match self {
            Profile::Constant(u) => *u,
            Profile::PiecewiseLinear { axis, points } => {
                let s = x[*axis];
                let k = points.partition_point(|p| p[0] <= s);
                if k == 0 {
                    points[0][1]
                } else if k == points.len() {
                    points[k - 1][1]
                } else {
                    let (a, b) = (points[k - 1], points[k]);
                    a[1] + (s - a[0]) / (b[0] - a[0]) * (b[1] - a[1])
                }
            }
        }
    }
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

    pub(crate) fn check_open_boundaries(&self) -> Result<(), CaseError> {
        let dim = self.dimension;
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
