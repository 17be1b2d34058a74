//! The physics passes of a step (docs/physics/), each a loop over the pair lists or the particles:
//! number density ([`density`]), equation of state ([`eos`]), the generalized wall boundary
//! condition ([`walls`]), momentum ([`forces`]), the particle shifting that keeps the
//! distribution regular ([`shifting`]), surface tension and wetting ([`surface_tension`]), the
//! mean-velocity forcing of a phase ([`forcing`]) and the time-step limits ([`timestep`]).

pub mod density;
pub mod eos;
pub mod forces;
pub mod forcing;
pub mod open_boundaries;
pub mod shifting;
pub mod surface_tension;
pub mod timestep;
pub mod walls;

use crate::math::{Real, Vector};

/// Case-level physical parameters shared by the passes.
#[derive(Clone, Debug)]
pub struct PhysicsParams<const D: usize> {
    /// Gravity plus any body force (an acceleration).
    pub body_acceleration: Vector<D>,
    /// Gravity is ramped smoothly from 0 over this time (0: applied at once).
    pub gravity_ramp_time: Real,
    /// Background pressure p_b of the Tait equations of state.
    pub background_pressure: Real,
    /// Pressures below this are clamped (free-surface flows use 0 to avoid tensile cohesion of
    /// surface particles with truncated kernel support); `None` keeps negative pressures.
    pub min_pressure: Option<Real>,
    /// Volume of one wall particle (1 / σ_lattice, like a lattice fluid particle); σ_w = 1 / V_w.
    pub wall_volume: Real,
    /// 1 / M of [`crate::kernel::lattice_gradient_moment`]: the kernel-gradient normalization.
    pub gradient_scale: Real,
    /// Particle shifting (coefficient 0: off).
    pub shifting: shifting::Shifting,
}

impl<const D: usize> PhysicsParams<D> {
    /// Body acceleration at time `t` including the ramp ξ(t) = ½ (sin((t/T − ½)π) + 1).
    pub fn body_acceleration_at(&self, t: Real) -> Vector<D> {
        let xi = if self.gravity_ramp_time > 0.0 && t < self.gravity_ramp_time {
            0.5 * ((t / self.gravity_ramp_time - 0.5) * std::f64::consts::PI).sin() + 0.5
        } else {
            1.0
        };
        std::array::from_fn(|d| self.body_acceleration[d] * xi)
    }
}
