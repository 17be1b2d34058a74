//! Domain creation: fill the fluid regions and walls of a case with a lattice of spacing dx,
//! assign phases, masses, initial velocities and persistent particle ids, and derive the sound
//! speeds (see the module doc of [`crate::case`]).

// `!(x > 0.0)` is deliberate in value checks: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::{Case, CaseError, FluidKind, KernelChoice, VelocitySpec, WallSide};
use crate::kernel::{lattice_number_density, Kernel, Quintic, Wendland};
use crate::math::{Real, Vector};
use crate::particles::{Particles, Phase, PhaseKind, PhaseTable, WALL_PHASE};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The initial state of a case.
#[derive(Clone, Debug)]
pub struct Domain<const D: usize> {
    pub phases: PhaseTable,
    pub particles: Particles<D>,
}

/// Phase slot of every `[[phase]]` of the case, in declaration order.
pub fn phase_slots(case: &Case) -> Vec<u8> {
    let mut next = 3u8;
    let (mut gas, mut liquid) = (false, false);
    case.phases
        .iter()
        .map(|p| match p.kind {
            FluidKind::Gas if !gas => {
                gas = true;
                0
            }
            FluidKind::Liquid if !liquid => {
                liquid = true;
                1
            }
            _ => {
                next += 1;
                next - 1
            }
        })
        .collect()
}

/// The phase table of a case with the sound speeds still unset (0) where not given.
fn phase_table(case: &Case) -> PhaseTable {
    let slots = phase_slots(case);
    let len = slots.iter().copied().max().unwrap_or(0).max(WALL_PHASE) as usize + 1;
    let mut phases = vec![Phase::unused(); len];
    phases[WALL_PHASE as usize] = Phase {
        name: "wall".into(),
        kind: PhaseKind::Wall,
        ..Phase::unused()
    };
    for (spec, &slot) in case.phases.iter().zip(&slots) {
        phases[slot as usize] = Phase {
            name: spec.name.clone(),
            kind: match spec.kind {
                FluidKind::Gas => PhaseKind::Gas,
                FluidKind::Liquid => PhaseKind::Liquid,
            },
            rest_density: spec.rest_density,
            viscosity: spec.viscosity,
            gamma: spec.gamma,
            sound_speed: spec.sound_speed.unwrap_or(0.0),
            artificial_viscosity: 0.0,
        };
    }
    PhaseTable { phases }
}

/// Lattice indices k with origin + (k + ½) dx in [lo, hi] along one axis.
fn lattice_range(lo: Real, hi: Real, origin: Real, dx: Real, periodic: bool) -> (i64, i64) {
    let k0 = ((lo - origin) / dx - 0.5 - 1e-9).ceil() as i64;
    if periodic {
        let n = ((hi - lo) / dx).round() as i64;
        (k0, k0 + n - 1)
    } else {
        (k0, ((hi - origin) / dx - 0.5 + 1e-9).floor() as i64)
    }
}

fn taylor_green(p: &[Real; 3], amplitude: Real, length: Real) -> [Real; 3] {
    let k = 2.0 * std::f64::consts::PI / length;
    [
        -amplitude * (k * p[0]).cos() * (k * p[1]).sin(),
        amplitude * (k * p[0]).sin() * (k * p[1]).cos(),
        0.0,
    ]
}

/// The number density of a lattice particle for the case's kernel and h.
pub fn lattice_sigma<const D: usize>(case: &Case) -> Real {
    match case.kernel {
        KernelChoice::Wendland => {
            lattice_number_density::<D, Wendland>(&Kernel::<D>::new(case.h()), case.dx)
        }
        KernelChoice::Quintic => {
            lattice_number_density::<D, Quintic>(&Kernel::<D>::new(case.h()), case.dx)
        }
    }
}

/// Fill the case's regions with particles.
pub fn build_domain<const D: usize>(case: &Case) -> Result<Domain<D>, CaseError> {
    let mut phases = phase_table(case);
    let slots = phase_slots(case);
    let dx = case.dx;
    let periodic = case.periodic_axes();
    let origin = case.vector(&case.domain.lattice_origin);
    let ranges: Vec<(i64, i64)> = (0..D)
        .map(|d| {
            lattice_range(
                case.domain.min[d],
                case.domain.max[d],
                origin[d],
                dx,
                periodic[d],
            )
        })
        .collect();
    let default_layers = (case.cutoff() / dx - 1e-9).ceil() as usize;
    let thickness: Vec<Real> = case
        .walls
        .iter()
        .map(|w| w.layers.unwrap_or(default_layers) as Real * dx)
        .collect();
    let lattice_volume = 1.0 / lattice_sigma::<D>(case);
    let wall_mass = case.phases[0].rest_density * lattice_volume;
    let mut rngs: Vec<Option<ChaCha8Rng>> = case
        .fluids
        .iter()
        .map(|f| match f.velocity {
            Some(VelocitySpec::Random { seed, .. }) => Some(ChaCha8Rng::seed_from_u64(seed)),
            _ => None,
        })
        .collect();

    let mut parts = Particles::<D>::default();
    let mut next_id = 0u64;
    let mut k = [0i64; 3];
    for d in 0..D {
        k[d] = ranges[d].0;
    }
    let count: i64 = ranges.iter().map(|r| (r.1 - r.0 + 1).max(0)).product();
    for _ in 0..count {
        let mut p3 = [0.0; 3];
        for d in 0..D {
            p3[d] = origin[d] + (k[d] as Real + 0.5) * dx;
        }
        let x: Vector<D> = std::array::from_fn(|d| p3[d]);
        let is_wall = case.walls.iter().zip(&thickness).any(|(w, &t)| {
            let sd = w.shape.signed_distance(p3);
            match w.side {
                WallSide::Inside => sd < 0.0 && sd >= -t,
                WallSide::Outside => sd > 0.0 && sd <= t,
            }
        });
        if is_wall {
            parts.push(x, [0.0; D], wall_mass, WALL_PHASE, next_id);
            next_id += 1;
        } else if let Some(r) = case
            .fluids
            .iter()
            .position(|f| f.shape.signed_distance(p3) < 0.0)
        {
            let f = &case.fluids[r];
            let slot = slots[case
                .phases
                .iter()
                .position(|p| p.name == f.phase)
                .unwrap_or(0)];
            let v3 = match &f.velocity {
                None => [0.0; 3],
                Some(VelocitySpec::Uniform { value }) => {
                    std::array::from_fn(|d| value.get(d).copied().unwrap_or(0.0))
                }
                Some(VelocitySpec::TaylorGreen { amplitude, length }) => {
                    taylor_green(&p3, *amplitude, *length)
                }
                Some(VelocitySpec::Strain { centre, rate }) => {
                    [rate * (p3[0] - centre[0]), -rate * (p3[1] - centre[1]), 0.0]
                }
                Some(VelocitySpec::Profile {
                    axis,
                    profile_axis,
                    points,
                }) => {
                    let mut v = [0.0; 3];
                    v[*axis] = super::open_boundaries::Profile::PiecewiseLinear {
                        axis: *profile_axis,
                        points: points.clone(),
                    }
                    .speed(&p3);
                    v
                }
                Some(VelocitySpec::Random { amplitude, .. }) => {
                    let rng = rngs[r]
                        .as_mut()
                        .expect("random velocity regions own an rng");
                    let mut v = [0.0; 3];
                    for c in v.iter_mut().take(D) {
                        *c = rng.gen_range(-1.0..1.0) * amplitude;
                    }
                    v
                }
            };
            let rho0 = phases.get(slot).rest_density;
            parts.push(
                x,
                std::array::from_fn(|d| v3[d]),
                rho0 * lattice_volume,
                slot,
                next_id,
            );
            next_id += 1;
        }
        for d in 0..D {
            k[d] += 1;
            if k[d] <= ranges[d].1 {
                break;
            }
            k[d] = ranges[d].0;
        }
    }
    if !(0..parts.n_real).any(|i| parts.phase[i] != WALL_PHASE) {
        return Err(case.invalid(
            "fluid",
            "the fluid regions contain no lattice point inside the domain",
        ));
    }
    derive_sound_speeds(case, &mut phases, &parts)?;
    Ok(Domain {
        phases,
        particles: parts,
    })
}

fn derive_sound_speeds<const D: usize>(
    case: &Case,
    phases: &mut PhaseTable,
    parts: &Particles<D>,
) -> Result<(), CaseError> {
    let periodic = case.periodic_axes();
    let g = case.vector(&case.physics.gravity);
    let b = case.vector(&case.physics.body_force);
    let g_head: Vec<Real> = (0..D)
        .map(|d| if periodic[d] { 0.0 } else { g[d] + b[d] })
        .collect();
    let g_mag = g_head.iter().map(|v| v * v).sum::<Real>().sqrt();
    let (mut lo, mut hi) = (Real::INFINITY, Real::NEG_INFINITY);
    let mut u: Real = case.physics.reference_velocity.unwrap_or(0.0);
    for i in 0..parts.n_real {
        if parts.phase[i] == WALL_PHASE {
            continue;
        }
        if g_mag > 0.0 {
            let s: Real = (0..D).map(|d| parts.pos[i][d] * g_head[d]).sum::<Real>() / g_mag;
            lo = lo.min(s);
            hi = hi.max(s);
        }
        u = u.max(parts.vel[i].iter().map(|v| v * v).sum::<Real>().sqrt());
    }
    let head = if g_mag > 0.0 { hi - lo + case.dx } else { 0.0 };
    let u_gravity = (2.0 * g_mag * head).sqrt();
    let h = case.h();
    for (spec, slot) in case.phases.iter().zip(phase_slots(case)) {
        if let Some(c) = spec.sound_speed {
            phases.phases[slot as usize].sound_speed = c;
            continue;
        }
        let c = (10.0 * u)
            .max(10.0 * u_gravity)
            .max(10.0 * super::multiphase::capillary_velocity(case, &spec.name))
            .max(spec.viscosity / (spec.rest_density * h));
        if !(c > 0.0) {
            return Err(case.invalid(
                format!("phase.{}.sound_speed", spec.name),
                "no velocity scale to derive a sound speed from (no gravity, no initial velocity, no viscosity): set sound_speed or physics.reference_velocity",
            ));
        }
        phases.phases[slot as usize].sound_speed = c;
    }
    let alpha = case.physics.artificial_viscosity;
    for ph in phases.phases.iter_mut().filter(|p| p.is_fluid()) {
        ph.artificial_viscosity =
            alpha * ph.rest_density * ph.sound_speed * h / (2.0 * (D as Real + 2.0));
    }
    Ok(())
}
