//! Permeable boundaries (Braun et al. 2015; DESIGN.md §3): inlet and outlet buffers.
//!
//! - **Inlet.** A buffer box upstream of the inlet face, filled with lattice particles by the
//!   case's fluid regions. Every fluid particle inside the box is a buffer particle: its velocity
//!   is prescribed (along the flow direction; constant, or piecewise-linear in the transverse
//!   coordinate from (position, speed) points, clamped beyond the end points) and its
//!   acceleration is zero, but it takes part in the density and force sums of its neighbours
//!   like any fluid particle. When a buffer particle crosses the inlet face during a drift it
//!   becomes an ordinary fluid particle (counted as *in*) and a new buffer particle of the same
//!   phase and mass is spawned one buffer length upstream (the length is a whole number of dx,
//!   so the lattice continues seamlessly), with a fresh particle id.
//! - **Outlet.** A buffer box downstream of the outlet face. Particles inside keep their
//!   velocity (zero acceleration, so the truncated support at the end of the buffer does not
//!   suck or push the flow) and are deleted (counted as *out*) once they pass the plane of its
//!   downstream face, or leave the box across the flow (a particle that drifts into a wall
//!   inside the outlet no longer feels the wall; letting it go would stop the run as an escape).
//!   Zeroing only the along-flow acceleration instead let the outlet particles rearrange: the
//!   channel's outlet profile error rose from 5.3 % to 21 %.
//!
//! Membership is by position only, so a restart needs no extra state. Mass is then balanced
//! exactly: the fluid mass outside the inlet buffers changes only by the masses counted in and
//! out (each an exact sum of particle masses; [`PermeableBoundaries::domain_mass`] is the check).
//! Choices: fluid that flows back across an inlet face into its buffer is deleted and counted
//! as *out* (as a buffer particle it would be spawned twice); the
//! cumulative counts restart from zero in a restarted run (the step attributes of the earlier
//! run keep theirs); new ids continue from the largest id of the initial state (single rank).

use crate::case::multiphase::{Direction, InletSpec, OutletSpec};
use crate::case::Case;
use crate::math::{from_slice, Real, Vector};
use crate::particles::{Particles, PhaseTable};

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

#[derive(Clone, Debug)]
struct Buffer<const D: usize> {
    lo: Vector<D>,
    hi: Vector<D>,
    direction: Direction,
}

impl<const D: usize> Buffer<D> {
    fn contains(&self, x: &Vector<D>) -> bool {
        (0..D).all(|d| x[d] >= self.lo[d] && x[d] <= self.hi[d])
    }

    /// Signed distance of `x` past the downstream face along the flow direction.
    fn past_face(&self, x: &Vector<D>) -> Real {
        let a = self.direction.axis;
        if self.direction.positive {
            x[a] - self.hi[a]
        } else {
            self.lo[a] - x[a]
        }
    }

    /// Is `x` within the transverse extent of the box?
    fn beside(&self, x: &Vector<D>) -> bool {
        (0..D)
            .filter(|&d| d != self.direction.axis)
            .all(|d| x[d] >= self.lo[d] && x[d] <= self.hi[d])
    }

    /// Has `x` left the box across the flow while within its along-flow extent?
    fn escaped_across(&self, x: &Vector<D>) -> bool {
        let a = self.direction.axis;
        x[a] >= self.lo[a] && x[a] <= self.hi[a] && !self.beside(x)
    }

    fn sign(&self) -> Real {
        if self.direction.positive {
            1.0
        } else {
            -1.0
        }
    }
}

#[derive(Clone, Debug)]
struct Inlet<const D: usize> {
    buffer: Buffer<D>,
    profile: Profile,
    /// Buffer length along the flow direction.
    length: Real,
}

/// The inlets and outlets of a case and their running counts.
#[derive(Clone, Debug, Default)]
pub struct PermeableBoundaries<const D: usize> {
    inlets: Vec<Inlet<D>>,
    outlets: Vec<Buffer<D>>,
    next_id: u64,
    /// Particles (and their mass) that entered the domain through an inlet face.
    pub inflow_count: u64,
    pub inflow_mass: Real,
    /// Particles (and their mass) deleted behind an outlet.
    pub outflow_count: u64,
    pub outflow_mass: Real,
    keep: Vec<bool>,
}

impl<const D: usize> PermeableBoundaries<D> {
    /// The boundaries of `case`; new ids start after the largest id in `parts`.
    pub fn new(case: &Case, parts: &Particles<D>) -> Self {
        let inlets = case
            .inlets
            .iter()
            .map(|s: &InletSpec| {
                let a = s.direction.axis;
                let length = ((s.max[a] - s.min[a]) / case.dx).round() * case.dx;
                Inlet {
                    buffer: Buffer {
                        lo: from_slice(&s.min),
                        hi: from_slice(&s.max),
                        direction: s.direction,
                    },
                    profile: match s.velocity {
                        Some(u) => Profile::Constant(u),
                        None => Profile::PiecewiseLinear {
                            axis: s.profile_axis(case.dimension),
                            points: s.profile.clone(),
                        },
                    },
                    length,
                }
            })
            .collect();
        let outlets = case
            .outlets
            .iter()
            .map(|s: &OutletSpec| Buffer {
                lo: from_slice(&s.min),
                hi: from_slice(&s.max),
                direction: s.direction,
            })
            .collect();
        PermeableBoundaries {
            inlets,
            outlets,
            next_id: parts.particle_id.iter().max().map_or(0, |m| m + 1),
            ..Default::default()
        }
    }

    pub fn is_active(&self) -> bool {
        !(self.inlets.is_empty() && self.outlets.is_empty())
    }

    fn inlet_of(&self, x: &Vector<D>) -> Option<&Inlet<D>> {
        self.inlets.iter().find(|b| b.buffer.contains(x))
    }

    /// Is owned particle position `x` inside an inlet buffer?
    pub fn in_inlet(&self, x: &Vector<D>) -> bool {
        self.inlet_of(x).is_some()
    }

    /// Prescribe the buffer particles after the force pass: inlet particles get the profile
    /// velocity, inlet and outlet particles zero acceleration.
    pub fn prescribe(
        &self,
        phases: &PhaseTable,
        phase: &[u8],
        pos: &[Vector<D>],
        vel: &mut [Vector<D>],
        acc: &mut [Vector<D>],
        n_real: usize,
    ) {
        for i in 0..n_real {
            if !phases.get(phase[i]).is_fluid() {
                continue;
            }
            if let Some(inlet) = self.inlet_of(&pos[i]) {
                let u = inlet.profile.speed(&pos[i]) * inlet.buffer.sign();
                vel[i] = [0.0; D];
                vel[i][inlet.buffer.direction.axis] = u;
                acc[i] = [0.0; D];
            } else if self.outlets.iter().any(|b| b.contains(&pos[i])) {
                acc[i] = [0.0; D];
            }
        }
    }

    /// After the drift by `dt` (ghosts are dropped here): spawn upstream of every buffer
    /// particle that crossed an inlet face, delete particles that left an outlet. Returns the
    /// number of particles (spawned, deleted) of this step.
    pub fn exchange(
        &mut self,
        phases: &PhaseTable,
        parts: &mut Particles<D>,
        dt: Real,
    ) -> (u64, u64) {
        parts.truncate_ghosts();
        let n = parts.n_real;
        self.keep.clear();
        self.keep.resize(n, true);
        let (mut spawned, mut deleted) = (0, 0);
        for i in 0..n {
            if !phases.get(parts.phase[i]).is_fluid() {
                continue;
            }
            let x = parts.pos[i];
            let v = parts.vel[i];
            for inlet in &self.inlets {
                let b = &inlet.buffer;
                let a = b.direction.axis;
                if !b.beside(&x) {
                    continue;
                }
                let mut before = x;
                before[a] -= dt * v[a];
                let crossed_out = b.past_face(&x) >= 0.0 && b.past_face(&before) < 0.0;
                let crossed_back = b.past_face(&x) < 0.0 && b.past_face(&before) >= 0.0;
                if crossed_out && b.contains(&before) {
                    let mut y = x;
                    y[a] -= b.sign() * inlet.length;
                    parts.push(y, v, parts.mass[i], parts.phase[i], self.next_id);
                    self.keep.push(true);
                    self.next_id += 1;
                    self.inflow_count += 1;
                    self.inflow_mass += parts.mass[i];
                    spawned += 1;
                    break;
                }
                if crossed_back && b.contains(&x) {
                    self.keep[i] = false;
                    self.outflow_count += 1;
                    self.outflow_mass += parts.mass[i];
                    deleted += 1;
                    break;
                }
            }
        }
        for i in 0..n {
            let x = &parts.pos[i];
            if self.keep[i]
                && phases.get(parts.phase[i]).is_fluid()
                && self
                    .outlets
                    .iter()
                    .any(|b| b.past_face(x) > 0.0 || b.escaped_across(x))
            {
                self.keep[i] = false;
                self.outflow_count += 1;
                self.outflow_mass += parts.mass[i];
                deleted += 1;
            }
        }
        if deleted > 0 {
            retain(parts, &self.keep);
        }
        (spawned, deleted)
    }

    /// Mass of the owned fluid particles outside the inlet buffers (what the mass balance
    /// mass(t) = mass(0) + in − out counts).
    pub fn domain_mass(&self, phases: &PhaseTable, parts: &Particles<D>) -> Real {
        (0..parts.n_real)
            .filter(|&i| phases.get(parts.phase[i]).is_fluid() && !self.in_inlet(&parts.pos[i]))
            .map(|i| parts.mass[i])
            .sum()
    }
}

/// Keep the owned particles with `keep[i]` (no ghosts may exist), in order.
fn retain<const D: usize>(parts: &mut Particles<D>, keep: &[bool]) {
    fn go<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
        let mut k = 0;
        v.retain(|_| {
            k += 1;
            keep[k - 1]
        });
    }
    go(&mut parts.pos, keep);
    go(&mut parts.vel, keep);
    go(&mut parts.acc, keep);
    go(&mut parts.mass, keep);
    go(&mut parts.phase, keep);
    go(&mut parts.particle_id, keep);
    go(&mut parts.sigma, keep);
    go(&mut parts.rho, keep);
    go(&mut parts.p, keep);
    parts.n_real = parts.pos.len();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn piecewise_linear_profile_interpolates_and_clamps() {
        let p = Profile::PiecewiseLinear {
            axis: 1,
            points: vec![[0.0, 0.0], [1.0, 10.0], [3.0, 10.0], [4.0, 0.0]],
        };
        assert_eq!(p.speed(&[9.0, -1.0]), 0.0);
        assert!((p.speed(&[0.0, 0.25]) - 2.5).abs() < 1e-12);
        assert!((p.speed(&[0.0, 2.0]) - 10.0).abs() < 1e-12);
        assert!((p.speed(&[0.0, 3.5]) - 5.0).abs() < 1e-12);
        assert_eq!(p.speed(&[0.0, 7.0]), 0.0);
    }
}
