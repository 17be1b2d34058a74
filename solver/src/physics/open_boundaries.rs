//! Permeable boundaries (Braun et al. 2015): inlet and outlet buffers. The model, its reasons
//! and its references: docs/physics/open-boundaries.md.
//!
//! - **Inlet.** A buffer box upstream of the inlet face, filled with lattice particles by the
//!   case's fluid regions. Every fluid particle inside the box is a buffer particle: its velocity
//!   is prescribed (along the flow direction; constant, or piecewise-linear in the transverse
//!   coordinate from (position, speed) points, clamped beyond the end points) and its
//!   acceleration is zero, but it takes part in the density and force sums of its neighbours
//!   like any fluid particle. When a buffer particle crosses the inlet face during a drift it
//!   becomes an ordinary fluid particle (counted as *in*) and a new buffer particle of the same
//!   phase and mass is spawned one buffer length upstream (the length is a whole number of dx,
//!   so the lattice continues seamlessly), with a fresh particle id. Its pressure is
//!   extrapolated from the fluid of its own phase next to the face (zero gradient, `face`).
//! - **Relaxation zone.** Fluid within `relaxation_length` (default: the buffer length) past
//!   the inlet face, beside the box, gets the extra acceleration w (u_in − v) c / L, with the
//!   prescribed velocity u_in (profile speed along the flow, zero across it), its phase's sound
//!   speed c, the zone length L and the weight w = (1 − d/L)² at the distance d past the face.
//! - **Outlet.** A buffer box downstream of the outlet face. Particles inside have a prescribed
//!   pressure (`pressure`, default the background pressure) and the velocity extrapolated from
//!   the fluid next to the face (zero gradient), and zero acceleration; they are deleted
//!   (counted as *out*) once they pass the plane of its downstream face, or leave the box
//!   across the flow. No backflow: the velocity component against the flow is dropped in the
//!   buffer (the extrapolated one and a particle's own where no fluid of its phase lies ahead),
//!   so buffer particles never drift back into the domain.
//! - Both buffers must be at least two cut-offs long in the flow direction, so every buffer
//!   particle the fluid sees has a full kernel support.
//!
//! Membership is by position only, so a restart needs no extra state. Mass is then balanced
//! exactly: the fluid mass outside the inlet buffers changes only by the masses counted in and
//! out (each an exact sum of particle masses; [`PermeableBoundaries::domain_mass`] is the check).
//! Fluid that flows back across an inlet face into its buffer is deleted and counted as *out*;
//! the cumulative counts restart from zero in a restarted run. A particle spawned by the
//! crossing of particle `id` gets the id `id + 2³²` ([`SPAWN_STRIDE`]), unique and the same on
//! any number of ranks and after a restart. The initial ids must be below 2³².

mod face;

use crate::case::open_boundaries::{Direction, InletSpec, OutletSpec, Profile};
use crate::case::Case;
use crate::comm::Reduce;
use crate::math::{from_slice, Real, Vector};
use crate::particles::{Particles, PhaseTable};
use face::FaceBins;

/// Cumulative particle counts and masses through the permeable boundaries (of one rank, or
/// summed over all ranks by [`PermeableBoundaries::totals`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlowTotals {
    pub inflow_count: u64,
    pub outflow_count: u64,
    pub inflow_mass: Real,
    pub outflow_mass: Real,
}

impl FlowTotals {
    /// The step attributes an output step carries.
    pub fn attributes(&self) -> [(&'static str, sph_h5part::AttrValue); 4] {
        [
            ("inflow_particles", self.inflow_count.into()),
            ("outflow_particles", self.outflow_count.into()),
            ("inflow_mass", self.inflow_mass.into()),
            ("outflow_mass", self.outflow_mass.into()),
        ]
    }
}

/// Id offset of a spawned particle from the particle whose crossing spawned it.
pub const SPAWN_STRIDE: u64 = 1 << 32;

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

    /// Signed distance of `x` ahead of the upstream face along the flow direction.
    fn ahead_of_face(&self, x: &Vector<D>) -> Real {
        let a = self.direction.axis;
        if self.direction.positive {
            self.lo[a] - x[a]
        } else {
            x[a] - self.hi[a]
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

    /// Drop a velocity component against the flow direction (an outlet lets no fluid back in).
    fn hold_back(&self, v: &mut Vector<D>) {
        let a = self.direction.axis;
        if v[a] * self.sign() < 0.0 {
            v[a] = 0.0;
        }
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
    /// Length of the relaxation zone past the face (0: none).
    relaxation: Real,
    /// The fluid just downstream of the inlet face, one set of bins per phase slot.
    bins: Vec<FaceBins<D>>,
}

impl<const D: usize> Inlet<D> {
    /// The prescribed velocity at `x`: the profile speed along the flow direction.
    fn velocity(&self, x: &Vector<D>) -> Vector<D> {
        let mut v = [0.0; D];
        v[self.buffer.direction.axis] = self.profile.speed(x) * self.buffer.sign();
        v
    }
}

#[derive(Clone, Debug)]
struct Outlet<const D: usize> {
    buffer: Buffer<D>,
    pressure: Real,
    /// The fluid just upstream of the outlet face, one set of bins per phase slot.
    bins: Vec<FaceBins<D>>,
}

/// The inlets and outlets of a case and their running counts.
#[derive(Clone, Debug, Default)]
pub struct PermeableBoundaries<const D: usize> {
    inlets: Vec<Inlet<D>>,
    outlets: Vec<Outlet<D>>,
    /// Width of the fluid slab next to a face that the buffers extrapolate from.
    slab: Real,
    scratch: Vec<Real>,
    /// Particles (and their mass) that entered the domain through an inlet face.
    pub inflow_count: u64,
    pub inflow_mass: Real,
    /// Particles (and their mass) deleted behind an outlet.
    pub outflow_count: u64,
    pub outflow_mass: Real,
    keep: Vec<bool>,
}

impl<const D: usize> PermeableBoundaries<D> {
    /// The boundaries of `case`.
    pub fn new(case: &Case) -> Self {
        // Phase slots 0 gas, 1 liquid, 2 wall, further phases from 3 on (ARCHITECTURE.md).
        let slots = case.phases.len().max(2) + 1;
        let per_phase = |lo: &Vector<D>, hi: &Vector<D>, axis: usize| {
            vec![FaceBins::new(lo, hi, axis, case.dx); slots]
        };
        let inlets = case
            .inlets
            .iter()
            .map(|s: &InletSpec| {
                let a = s.direction.axis;
                let length = ((s.max[a] - s.min[a]) / case.dx).round() * case.dx;
                let (lo, hi) = (from_slice(&s.min), from_slice(&s.max));
                Inlet {
                    bins: per_phase(&lo, &hi, a),
                    buffer: Buffer {
                        lo,
                        hi,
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
                    relaxation: s.relaxation_length.unwrap_or(length),
                }
            })
            .collect();
        let outlets = case
            .outlets
            .iter()
            .map(|s: &OutletSpec| {
                let (lo, hi) = (from_slice(&s.min), from_slice(&s.max));
                Outlet {
                    bins: per_phase(&lo, &hi, s.direction.axis),
                    buffer: Buffer {
                        lo,
                        hi,
                        direction: s.direction,
                    },
                    pressure: s.pressure.unwrap_or(case.physics.background_pressure),
                }
            })
            .collect();
        PermeableBoundaries {
            inlets,
            outlets,
            slab: case.cutoff(),
            ..Default::default()
        }
    }

    /// The counts of this rank, summed over the ranks of the run (a collective call).
    pub fn totals(&self, reduce: &dyn Reduce) -> FlowTotals {
        let mut counts = [self.inflow_count, self.outflow_count];
        let mut masses = [self.inflow_mass, self.outflow_mass];
        reduce.sum_counts_in_place(&mut counts);
        reduce.sum_in_place(&mut masses);
        FlowTotals {
            inflow_count: counts[0],
            outflow_count: counts[1],
            inflow_mass: masses[0],
            outflow_mass: masses[1],
        }
    }

    pub fn is_active(&self) -> bool {
        !(self.inlets.is_empty() && self.outlets.is_empty())
    }

    /// The inlet whose relaxation zone holds `x`, and the weight (1 − d/L)² there at the
    /// distance d past its face (zone length L).
    fn relaxation_of(&self, x: &Vector<D>) -> Option<(&Inlet<D>, Real)> {
        self.inlets.iter().find_map(|inlet| {
            let d = inlet.buffer.past_face(x);
            (inlet.buffer.beside(x) && d > 0.0 && d < inlet.relaxation).then(|| {
                let r = 1.0 - d / inlet.relaxation;
                (inlet, r * r)
            })
        })
    }

    fn inlet_of(&self, x: &Vector<D>) -> Option<&Inlet<D>> {
        self.inlets.iter().find(|b| b.buffer.contains(x))
    }

    /// Is owned particle position `x` inside an inlet buffer?
    pub fn in_inlet(&self, x: &Vector<D>) -> bool {
        self.inlet_of(x).is_some()
    }

    /// Is `x` inside an inlet or outlet buffer?
    pub fn in_buffer(&self, x: &Vector<D>) -> bool {
        self.in_inlet(x) || self.outlets.iter().any(|o| o.buffer.contains(x))
    }

    /// After the equation of state (before the ghost refresh): the pressure of the inlet
    /// buffer particles from the fluid downstream of the face, the prescribed pressure and
    /// (with `set_velocity`, in a step but not at the initial force update, so a restart
    /// continues unchanged) the extrapolated velocity of the outlet buffer particles. A
    /// collective call: the bins are summed over the ranks.
    pub fn impose(
        &mut self,
        phases: &PhaseTable,
        parts: &mut Particles<D>,
        reduce: &dyn Reduce,
        set_velocity: bool,
    ) {
        for b in self.inlets.iter_mut().flat_map(|i| &mut i.bins) {
            b.clear();
        }
        for b in self.outlets.iter_mut().flat_map(|o| &mut o.bins) {
            b.clear();
        }
        let slab = self.slab;
        for i in 0..parts.n_real {
            let x = parts.pos[i];
            if !phases.get(parts.phase[i]).is_fluid() || self.in_buffer(&x) {
                continue;
            }
            let (p, v, ph) = (parts.p[i], parts.vel[i], parts.phase[i] as usize);
            let next = |d: Real| d > 0.0 && d <= slab;
            for inlet in &mut self.inlets {
                if inlet.buffer.beside(&x) && next(inlet.buffer.past_face(&x)) {
                    inlet.bins[ph].add(&x, p, &v);
                }
            }
            for outlet in &mut self.outlets {
                if outlet.buffer.beside(&x) && next(outlet.buffer.ahead_of_face(&x)) {
                    outlet.bins[ph].add(&x, p, &v);
                }
            }
        }
        self.scratch.clear();
        for b in self.inlets.iter().flat_map(|i| &i.bins) {
            self.scratch.extend_from_slice(&b.sums);
        }
        for b in self.outlets.iter().flat_map(|o| &o.bins) {
            self.scratch.extend_from_slice(&b.sums);
        }
        reduce.sum_in_place(&mut self.scratch);
        let mut k = 0;
        let bins = self
            .inlets
            .iter_mut()
            .flat_map(|i| &mut i.bins)
            .chain(self.outlets.iter_mut().flat_map(|o| &mut o.bins));
        for b in bins {
            let n = b.sums.len();
            b.sums.copy_from_slice(&self.scratch[k..k + n]);
            k += n;
        }
        for i in 0..parts.n_real {
            if !phases.get(parts.phase[i]).is_fluid() {
                continue;
            }
            let (x, ph) = (parts.pos[i], parts.phase[i] as usize);
            if let Some(inlet) = self.inlet_of(&x) {
                if let Some((p, _)) = inlet.bins[ph].value(&x) {
                    parts.p[i] = p;
                }
            } else if let Some(outlet) = self.outlets.iter().find(|o| o.buffer.contains(&x)) {
                parts.p[i] = outlet.pressure;
                if set_velocity {
                    if let Some((_, v)) = outlet.bins[ph].value(&x) {
                        parts.vel[i] = v;
                    }
                    outlet.buffer.hold_back(&mut parts.vel[i]);
                }
            }
        }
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
            let ph = phases.get(phase[i]);
            if !ph.is_fluid() {
                continue;
            }
            if let Some(inlet) = self.inlet_of(&pos[i]) {
                vel[i] = inlet.velocity(&pos[i]);
                acc[i] = [0.0; D];
            } else if self.outlets.iter().any(|o| o.buffer.contains(&pos[i])) {
                acc[i] = [0.0; D];
            } else if let Some((inlet, w)) = self.relaxation_of(&pos[i]) {
                let rate = w * ph.sound_speed / inlet.relaxation;
                let target = inlet.velocity(&pos[i]);
                for d in 0..D {
                    acc[i][d] += rate * (target[d] - vel[i][d]);
                }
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
                    let id = parts.particle_id[i] + SPAWN_STRIDE;
                    parts.push(y, v, parts.mass[i], parts.phase[i], id);
                    self.keep.push(true);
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
                    .any(|o| o.buffer.past_face(x) > 0.0 || o.buffer.escaped_across(x))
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
    use crate::particles::{Phase, PhaseKind};

    /// The one liquid phase the buffer tests move.
    fn oil() -> PhaseTable {
        PhaseTable {
            phases: vec![Phase {
                name: "oil".into(),
                kind: PhaseKind::Liquid,
                rest_density: 1.0,
                viscosity: 0.05,
                gamma: 7.0,
                sound_speed: 40.0,
                artificial_viscosity: 0.0,
            }],
        }
    }

    /// The channel sample's inlet (x ∈ [−0.03, 0], speed 1 m/s on the centre line) and outlet
    /// (x ∈ [0.3, 0.33]) against hand-placed particles on the centre line y = 0.05: one
    /// buffer column crosses the inlet face, a fluid particle flows back into the buffer and
    /// one leaves behind the outlet; the spawn sits one buffer length upstream with id + 2³²
    /// and the counted masses balance the domain mass exactly.
    #[test]
    fn crossing_spawns_upstream_and_leaving_deletes() {
        let case = crate::testing::sample("channel-inlet-outlet-2d", None).unwrap();
        let mut b = PermeableBoundaries::<2>::new(&case);
        let phases = oil();
        let mut parts = Particles::<2>::default();
        let dt = 0.003;
        let mut id = 0;
        let mut add = |parts: &mut Particles<2>, x: Real, u: Real| {
            // Stored after the drift by dt (exchange looks back along the velocity).
            parts.push([x + dt * u, 0.05], [u, 0.0], 2.5e-5, 0, id);
            id += 1;
        };
        for k in 0..6 {
            add(&mut parts, -0.0025 - 0.005 * k as Real, 1.0);
        }
        add(&mut parts, 0.002, -1.0);
        add(&mut parts, 0.1, 1.0);
        add(&mut parts, 0.329, 1.0);
        let (spawned, deleted) = b.exchange(&phases, &mut parts, dt);
        assert_eq!((spawned, deleted), (1, 2));
        assert_eq!(parts.n_real, 8);
        let new = parts
            .particle_id
            .iter()
            .position(|&i| i == SPAWN_STRIDE)
            .unwrap();
        assert!((parts.pos[new][0] - (0.0005 - 0.03)).abs() < 1e-15);
        assert_eq!(parts.vel[new], [1.0, 0.0]);
        assert!(!parts.particle_id.contains(&6) && !parts.particle_id.contains(&8));
        assert_eq!((b.inflow_count, b.outflow_count), (1, 2));
        let m = b.domain_mass(&phases, &parts);
        // Before the drift the domain (outside the inlet buffer) held the back-flowing
        // particle and the two downstream ones.
        let before = 3.0 * 2.5e-5;
        assert!((m - (before + b.inflow_mass - b.outflow_mass)).abs() < 1e-20);
        assert!((m - 2.0 * 2.5e-5).abs() < 1e-20);
    }

    /// The channel sample's outlet (x ∈ [0.3, 0.33], background pressure) behind fluid that
    /// flows back towards the domain at (−1, 0.2) m/s: its buffer particle takes the
    /// transverse velocity and the outlet pressure but no velocity against the flow; behind
    /// forward fluid at (2, 0.1) m/s it takes the extrapolated velocity unchanged.
    #[test]
    fn outlet_buffer_lets_no_fluid_back() {
        let case = crate::testing::sample("channel-inlet-outlet-2d", None).unwrap();
        let phases = oil();
        for (ahead, expect) in [([-1.0, 0.2], [0.0, 0.2]), ([2.0, 0.1], [2.0, 0.1])] {
            let mut b = PermeableBoundaries::<2>::new(&case);
            let mut parts = Particles::<2>::default();
            for (k, y) in [0.045, 0.05, 0.055].into_iter().enumerate() {
                parts.push([0.299, y], ahead, 2.5e-5, 0, k as u64);
                parts.p[k] = 7.0;
            }
            parts.push([0.31, 0.05], [1.0, 0.0], 2.5e-5, 0, 3);
            b.impose(&phases, &mut parts, &crate::comm::Serial, true);
            for d in 0..2 {
                assert!(
                    (parts.vel[3][d] - expect[d]).abs() < 1e-12,
                    "{:?}",
                    parts.vel[3]
                );
            }
            assert_eq!(parts.p[3], case.physics.background_pressure);
            assert_eq!(parts.vel[0], ahead);
        }
    }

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
