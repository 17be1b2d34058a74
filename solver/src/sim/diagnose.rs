//! The blow-up guard's diagnosis: which particle, where, and which term went wrong.

use super::Simulation;
use crate::kernel::Kernel;
use crate::math::{Real, Vector};
use crate::physics::forces::pair_force_parts;
use crate::physics::timestep::Limit;

/// A run stopped by the blow-up guard.
#[derive(Clone, Debug, thiserror::Error)]
#[error(
    "blow-up at step {step}, t = {time:.6e}: particle id {particle_id} at {position:?}: {term} ({detail})"
)]
pub struct BlowUp {
    pub step: u64,
    pub time: Real,
    pub particle_id: u64,
    pub position: Vec<Real>,
    /// The term that failed: "number density", "pressure (equation of state)", "pressure force",
    /// "viscous force", "velocity", "left the domain", "time step".
    pub term: String,
    pub detail: String,
}

impl<const D: usize, K: Kernel<D>> Simulation<D, K> {
    fn blow_up(&self, i: usize, term: &str, detail: String) -> BlowUp {
        BlowUp {
            step: self.step,
            time: self.time,
            particle_id: self.parts.particle_id[i],
            position: self.parts.pos[i].to_vec(),
            term: term.to_string(),
            detail,
        }
    }

    /// Owned fluid particle `i` has a non-finite acceleration: find the first failing term.
    pub(super) fn diagnose_particle(&self, i: usize) -> BlowUp {
        let p = &self.parts;
        if !p.sigma[i].is_finite() || p.sigma[i] <= 0.0 {
            return self.blow_up(i, "number density", format!("σ = {}", p.sigma[i]));
        }
        if !p.p[i].is_finite() {
            return self.blow_up(
                i,
                "pressure (equation of state)",
                format!("ρ = {}, p = {}", p.rho[i], p.p[i]),
            );
        }
        if !p.vel[i].iter().all(|v| v.is_finite()) {
            return self.blow_up(i, "velocity", format!("v = {:?}", p.vel[i]));
        }
        let mut pressure: Vector<D> = [0.0; D];
        let mut viscous: Vector<D> = [0.0; D];
        let ps2 = &self.ws.factors.p_over_sigma2;
        let is2 = &self.ws.factors.inv_sigma2;
        let n_ph = self.phases.phases.len();
        for &[a, b] in &self.ws.pairs.fluid {
            let (a, b) = (a as usize, b as usize);
            let (j, sign) = if a == i {
                (b, 1.0)
            } else if b == i && self.ws.pairs.symmetric {
                (a, -1.0)
            } else {
                continue;
            };
            let (fp, fv) = pair_force_parts(
                &self.kernel,
                i,
                j,
                &p.pos,
                &p.vel,
                &p.phase,
                n_ph,
                &self.eta_pair,
                ps2,
                is2,
            );
            for d in 0..D {
                pressure[d] += sign * fp[d];
                viscous[d] += sign * fv[d];
            }
        }
        if !pressure.iter().all(|v| v.is_finite()) {
            self.blow_up(
                i,
                "pressure force",
                format!("Σ pressure force = {pressure:?}"),
            )
        } else if !viscous.iter().all(|v| v.is_finite()) {
            self.blow_up(i, "viscous force", format!("Σ viscous force = {viscous:?}"))
        } else {
            self.blow_up(i, "acceleration", format!("a = {:?}", p.acc[i]))
        }
    }

    pub(super) fn diagnose_escape(&self, i: usize) -> BlowUp {
        let x = &self.parts.pos[i];
        if !x.iter().all(|c| c.is_finite()) {
            return self.blow_up(i, "velocity", format!("position became {x:?}"));
        }
        self.blow_up(
            i,
            "left the domain",
            format!(
                "box {:?}..{:?}, velocity {:?}",
                self.grid.domain.lo, self.grid.domain.hi, self.parts.vel[i]
            ),
        )
    }

    pub(super) fn diagnose_time_step(&self, dt: Real, limit: Limit) -> BlowUp {
        let mut fastest = 0;
        let mut v2 = -1.0;
        for i in 0..self.parts.n_real {
            if self.phases.get(self.parts.phase[i]).is_fluid() {
                let s = crate::math::norm2(&self.parts.vel[i]);
                if s > v2 || s.is_nan() {
                    v2 = s;
                    fastest = i;
                }
            }
        }
        self.blow_up(
            fastest,
            "time step",
            format!(
                "Δt = {dt:e} below the floor {:e} ({} limit); fastest particle |v| = {:e}",
                self.integration.dt_floor,
                limit.name(),
                v2.sqrt()
            ),
        )
    }
}
