//! Mean-velocity forcing: hold the mass-mean velocity of one phase (the *driven* phase, e.g. the
//! gas) at a target, optionally relative to the mass-mean velocity of another (the *reference*
//! phase, e.g. the liquid), and optionally follow the reference phase in a co-moving frame. The
//! model, its reasons and its properties: docs/physics/forcing.md.
//!
//! Each step, after the pair forces, a uniform acceleration `b_driven` is added to every
//! particle of the driven phase, so that the driven phase's mean acceleration relative to the
//! reference phase is exactly cancelled (the drag the phases exchange) plus a relaxation of the
//! remaining error:
//!
//! ```text
//! b_driven = −(A_d − A_r) + (U − (V_d − V_r)) / τ
//! ```
//!
//! with V_p, A_p the mass-mean velocity and acceleration of phase p over the owned fluid
//! particles (sums over all MPI ranks, one allreduce of 4D + 2 numbers per step), U the target,
//! τ = `relaxation_steps` × Δt (the relaxation is off in the force evaluation of a fresh start,
//! which has no Δt). Without a reference phase V_r = A_r = 0 (a channel at a fixed flow rate).
//!
//! With `frame = "reference"` every fluid particle also gets the uniform acceleration
//! `b_frame = −A_r − V_r / τ`, the fictitious force of a frame that moves with the reference
//! phase's centre of mass; exact in a fully periodic box without walls or permeable boundaries,
//! which the case check requires.
//!
//! The momentum the forcing adds is booked in [`Forcing::impulse`] (∫ F dt with F = M_all
//! b_frame + M_d b_driven, integrated with the same half-kicks as the particles), so a test
//! can check that the total momentum changes by exactly that.

use crate::comm::Reduce;
use crate::math::{Real, Vector};

/// The forcing of a case (see the module doc).
#[derive(Clone, Debug)]
pub struct Forcing<const D: usize> {
    /// Phase slot of the driven phase.
    pub driven: u8,
    /// Phase slot of the reference phase (`None`: absolute target).
    pub reference: Option<u8>,
    /// Target mean velocity of the driven phase (relative to the reference phase).
    pub target: Vector<D>,
    /// Move with the reference phase's centre of mass.
    pub follow_reference: bool,
    /// τ / Δt of the relaxation towards the target.
    pub relaxation_steps: Real,
    /// Momentum the forcing has added since the simulation was built (global, every rank).
    pub impulse: Vector<D>,
    /// The mean velocities of the last force evaluation.
    pub last: Means<D>,
    /// Global force (Σ m b) of the last evaluation, for the impulse's next half-kick.
    last_force: Vector<D>,
}

/// Mass-mean velocities (over all ranks) of the last force evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Means<const D: usize> {
    pub driven: Vector<D>,
    pub reference: Vector<D>,
}

impl<const D: usize> Default for Means<D> {
    fn default() -> Self {
        Means {
            driven: [0.0; D],
            reference: [0.0; D],
        }
    }
}

/// Sums of one phase: mass, momentum Σ m v and force Σ m a.
#[derive(Clone, Copy)]
struct Sums<const D: usize> {
    mass: Real,
    momentum: Vector<D>,
    force: Vector<D>,
}

impl<const D: usize> Sums<D> {
    fn mean_velocity(&self) -> Vector<D> {
        self.mean(&self.momentum)
    }
    fn mean_acceleration(&self) -> Vector<D> {
        self.mean(&self.force)
    }
    fn mean(&self, v: &Vector<D>) -> Vector<D> {
        if self.mass > 0.0 {
            std::array::from_fn(|d| v[d] / self.mass)
        } else {
            [0.0; D]
        }
    }
}

impl<const D: usize> Forcing<D> {
    /// A forcing of phase slot `driven` towards `target` (relative to `reference`).
    pub fn new(
        driven: u8,
        reference: Option<u8>,
        target: Vector<D>,
        follow_reference: bool,
        relaxation_steps: Real,
    ) -> Self {
        Forcing {
            driven,
            reference,
            target,
            follow_reference: follow_reference && reference.is_some(),
            relaxation_steps,
            impulse: [0.0; D],
            last: Means::default(),
            last_force: [0.0; D],
        }
    }

    /// The driven phase's mean velocity relative to the reference's at the last evaluation.
    pub fn relative_velocity(&self) -> Vector<D> {
        std::array::from_fn(|d| self.last.driven[d] - self.last.reference[d])
    }

    /// Add the forcing to the accelerations `acc` (per unit mass) of the owned fluid particles
    /// (`is_fluid(i)` for i < `vel.len()`), for a step of size `dt` (0: a fresh start, no
    /// relaxation). A collective call: the phase sums are taken over the ranks of the run.
    pub fn apply(
        &mut self,
        dt: Real,
        phase: &[u8],
        mass: &[Real],
        vel: &[Vector<D>],
        acc: &mut [Vector<D>],
        is_fluid: impl Fn(usize) -> bool,
        reduce: &dyn Reduce,
    ) {
        let zero = Sums {
            mass: 0.0,
            momentum: [0.0; D],
            force: [0.0; D],
        };
        let (mut driven, mut reference) = (zero, zero);
        let mut fluid_mass = 0.0;
        for i in (0..vel.len()).filter(|&i| is_fluid(i)) {
            let m = mass[i];
            fluid_mass += m;
            for (s, slot) in [
                (&mut driven, Some(self.driven)),
                (&mut reference, self.reference),
            ] {
                if slot == Some(phase[i]) {
                    s.mass += m;
                    for d in 0..D {
                        s.momentum[d] += m * vel[i][d];
                        s.force[d] += m * acc[i][d];
                    }
                }
            }
        }
        // Both phases' mass, momentum and force, then the fluid mass (4D + 3 ≤ 15 values).
        let mut sums = [0.0; 15];
        let sums = &mut sums[..4 * D + 3];
        let mut k = 0;
        for s in [&driven, &reference] {
            sums[k] = s.mass;
            sums[k + 1..k + 1 + D].copy_from_slice(&s.momentum);
            sums[k + 1 + D..k + 1 + 2 * D].copy_from_slice(&s.force);
            k += 2 * D + 1;
        }
        sums[k] = fluid_mass;
        reduce.sum_in_place(sums);
        let mut k = 0;
        for s in [&mut driven, &mut reference] {
            s.mass = sums[k];
            s.momentum.copy_from_slice(&sums[k + 1..k + 1 + D]);
            s.force.copy_from_slice(&sums[k + 1 + D..k + 1 + 2 * D]);
            k += 2 * D + 1;
        }
        fluid_mass = sums[k];
        let (vd, ad) = (driven.mean_velocity(), driven.mean_acceleration());
        let (vr, ar) = (reference.mean_velocity(), reference.mean_acceleration());
        self.last = Means {
            driven: vd,
            reference: vr,
        };
        let inv_tau = if dt > 0.0 {
            1.0 / (self.relaxation_steps * dt)
        } else {
            0.0
        };
        let b_frame: Vector<D> = if self.follow_reference {
            std::array::from_fn(|d| -ar[d] - vr[d] * inv_tau)
        } else {
            [0.0; D]
        };
        let b_driven: Vector<D> = if driven.mass > 0.0 {
            std::array::from_fn(|d| -(ad[d] - ar[d]) + (self.target[d] - (vd[d] - vr[d])) * inv_tau)
        } else {
            [0.0; D]
        };
        for i in (0..vel.len()).filter(|&i| is_fluid(i)) {
            let own = phase[i] == self.driven;
            let a = &mut acc[i];
            for d in 0..D {
                a[d] += b_frame[d] + if own { b_driven[d] } else { 0.0 };
            }
        }
        let force: Vector<D> =
            std::array::from_fn(|d| fluid_mass * b_frame[d] + driven.mass * b_driven[d]);
        for d in 0..D {
            self.impulse[d] += 0.5 * dt * (self.last_force[d] + force[d]);
        }
        self.last_force = force;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two gas and two liquid particles with arbitrary forces: after the forcing the mean
    /// accelerations are exactly those the module doc states.
    #[test]
    fn forced_means_are_the_relaxation() {
        let phase = [0u8, 0, 1, 1];
        let mass = [1.0, 2.0, 10.0, 30.0];
        let vel = [[0.9, 0.1], [1.2, -0.1], [0.1, 0.0], [0.0, 0.05]];
        let mut acc = [[0.5, 1.0], [-2.0, 0.3], [0.2, -0.1], [0.4, 0.0]];
        let mut f = Forcing::new(0, Some(1), [1.0, 0.0], true, 10.0);
        let dt = 0.01;
        f.apply(
            dt,
            &phase,
            &mass,
            &vel,
            &mut acc,
            |_| true,
            &crate::comm::Serial,
        );
        let mean = |sel: u8, v: &[[Real; 2]]| -> [Real; 2] {
            let m: Real = (0..4).filter(|&i| phase[i] == sel).map(|i| mass[i]).sum();
            std::array::from_fn(|d| {
                (0..4)
                    .filter(|&i| phase[i] == sel)
                    .map(|i| mass[i] * v[i][d])
                    .sum::<Real>()
                    / m
            })
        };
        let (vg, vl) = (mean(0, &vel), mean(1, &vel));
        let (ag, al) = (mean(0, &acc), mean(1, &acc));
        let tau = 10.0 * dt;
        for d in 0..2 {
            let rel_target = ([1.0, 0.0][d] - (vg[d] - vl[d])) / tau;
            assert!((ag[d] - al[d] - rel_target).abs() < 1e-12, "axis {d}");
            assert!((al[d] + vl[d] / tau).abs() < 1e-12, "axis {d}");
        }
        assert_eq!(f.relative_velocity(), [vg[0] - vl[0], vg[1] - vl[1]]);
    }
}
