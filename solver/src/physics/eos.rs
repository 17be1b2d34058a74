//! Tait equation of state per phase with a shared background pressure
//! (docs/physics/density-and-eos.md).

use crate::math::Real;
use crate::particles::{Phase, PhaseTable};

/// Precomputed Tait constants of one phase.
#[derive(Clone, Copy, Debug)]
pub struct Tait {
    pub p0: Real,
    pub inv_rho0: Real,
    pub gamma: Real,
    /// γ as an integer when it is one (powi is much cheaper than powf).
    pub gamma_int: Option<i32>,
}

impl Tait {
    pub fn new(phase: &Phase) -> Tait {
        let g = phase.gamma;
        Tait {
            p0: phase.tait_p0(),
            inv_rho0: if phase.rest_density > 0.0 {
                1.0 / phase.rest_density
            } else {
                0.0
            },
            gamma: g,
            gamma_int: (g.fract() == 0.0 && g.abs() < 32.0).then_some(g as i32),
        }
    }

    /// p(ρ) = p₀((ρ/ρ₀)^γ − 1) + p_b.
    #[inline(always)]
    pub fn pressure(&self, rho: Real, background: Real) -> Real {
        let ratio = rho * self.inv_rho0;
        let pw = match self.gamma_int {
            Some(g) => ratio.powi(g),
            None => ratio.powf(self.gamma),
        };
        self.p0 * (pw - 1.0) + background
    }

    /// ρ/ρ₀ of pressure `p`: the inverse of [`Tait::pressure`]. A tension beyond what the
    /// equation of state can represent gives a vanishing (not negative) ratio.
    #[inline(always)]
    pub fn density_ratio(&self, p: Real, background: Real) -> Real {
        let base = ((p - background) / self.p0 + 1.0).max(Real::MIN_POSITIVE);
        match self.gamma_int {
            Some(1) => base,
            _ => base.powf(1.0 / self.gamma),
        }
    }
}

/// The Tait constants of every phase slot (unused and wall slots get harmless zeros).
pub fn tait_table(phases: &PhaseTable) -> Vec<Tait> {
    phases.phases.iter().map(Tait::new).collect()
}

/// The density and pressure stage of a step: ρ = m σ and p = p(ρ) (floored at `min_pressure`
/// where the case sets one) of the particles `is_owned_fluid` picks among `0..rho.len()`.
pub fn density_and_pressure(
    tait: &[Tait],
    background: Real,
    min_pressure: Option<Real>,
    is_owned_fluid: impl Fn(usize) -> bool,
    phase: &[u8],
    mass: &[Real],
    sigma: &[Real],
    rho: &mut [Real],
    p: &mut [Real],
) {
    for i in 0..rho.len() {
        if is_owned_fluid(i) {
            let r = mass[i] * sigma[i];
            let mut pi = tait[phase[i] as usize].pressure(r, background);
            if let Some(m) = min_pressure {
                pi = pi.max(m);
            }
            rho[i] = r;
            p[i] = pi;
        }
    }
}
