//! `[numerics] precision = "f32"` against `"f64"`: the same case run at both precisions of the
//! pressure and viscous force pass, the states compared against bounds derived from the `f32`
//! unit roundoff u = 2⁻²⁴ and the step count.
//!
//! **Per pair.** The `f32` pass evaluates (K h / σ_s²) ĝ(q) [−(P_a + P_b) r̂ + η̃ (I_a + I_b)
//! v_ab] (`sph_solver::physics::forces::Frame32`; Wendland, ĝ = t³, t = 1 − q/2). Its
//! roundings, to first order in u: P, I, η̃ and each velocity component rounded to `f32` once
//! (u each); P_a + P_b, I_a + I_b and v_a − v_b once more (so the sums err by at most
//! 2u (|P_a| + |P_b|), 2u (|v_a| + |v_b|) per component, whatever their cancellation); r̂ from
//! the exact integer difference of the truncated fixed-point positions (off by at most 2q ≤
//! 2⁻²⁸ cut-offs, below u r for any r > h/6) by a conversion and a product with the rounded
//! q/h (4u in all);
//! q = |r̂| through D products, D − 1 sums and a square root (at most 4.5u more); t = 1 − q/2
//! errs by at most u + (q/2)(7.5u) ≤ 8.5u absolutely, so t³ (two products) by at most
//! 3 t² (8.5u) + 2u t³ ≤ 28u t²; the products pt r̂ and vt v and their sum, 4u. So every
//! pair's force errs by at most c u M_ab with c = 40 and
//! M_ab = |g K| t² [(|p/σ²|_a + |p/σ²|_b) r + η̄ (1/σ²_a + 1/σ²_b) (|v_a| + |v_b|)],
//! g the gradient scale and η̄ the largest viscosity of the case (t² ≥ t³ bounds the shape,
//! and its rounding near the support's edge, where t → 0). The sum over the pairs is in `f64`
//! (its rounding is 2⁻⁵³-relative, nothing at this scale). A particle's acceleration therefore
//! errs by at most A_i = c u Σ_b M_ib / m_i, plus the `f64` rounding of a = F/m + g,
//! 2⁻⁵² (|a| + 2|g|), which is all that remains where the pair forces vanish.
//!
//! **Over N steps.** Each kick–drift–kick step adds at most Δt A to a velocity and Δt times the
//! velocity difference to a position. The two runs also respond to each other's differences:
//! run below its CFL limit the scheme carries an acoustic error without amplifying it, while
//! neighbouring trajectories separate at most at the rate of the velocity gradient, λ = max
//! |v_a − v_b| / r_ab over the pairs. So an error made at step k has grown by at most
//! G = exp(Σ_k λ_k Δt_k) by step N, and |δv| ≤ B_v = G Σ_k Δt_k A_k, |δx| ≤ B_x = Σ_k Δt_k B_v,k,
//! with A_k the largest A_i of step k (the velocities of M taken as the end-of-step ones plus
//! Δt |a|, which covers the half-step velocities the pass used; Δt itself differs between the
//! runs by the relative velocity difference over the sound speed, a contribution far below
//! these). The density is a kernel sum over the positions, so
//! |δρ_i|/ρ_i ≤ 2 B_x Σ_b |W'(r_ib)| / σ_i.
//!
//! The bounds are first-order worst cases, so the differences measured fall well below them;
//! what the test guards is that the `f32` pass carries no error beyond its rounding (a wrong
//! frame, a lost factor or a sum in `f32` would exceed them by orders of magnitude).

use sph_solver::case::Case;
use sph_solver::driver::simulation_from_case;
use sph_solver::kernel::{Kernel, Wendland};
use sph_solver::math::{norm, Real, Vector};
use sph_solver::physics::forces::Precision;
use sph_solver::sim::Simulation;
use sph_solver::testing::sample;
use std::path::Path;

/// The unit roundoff of `f32`.
const U: Real = f32::EPSILON as Real / 2.0;
/// The roundings of one pair force, in units of u (module doc).
const PAIR_ROUNDINGS: Real = 40.0;
const STEPS: usize = 20;

fn start<const D: usize>(case: &Case, precision: Precision) -> Simulation<D, Wendland> {
    let mut case = case.clone();
    case.numerics.precision = precision;
    let mut sim = simulation_from_case::<D, Wendland>(&case, None).unwrap();
    sim.initialize().unwrap();
    sim
}

/// Per owned fluid particle: the bound A_i of its acceleration difference (module doc), and
/// Σ_b |W'(r_ib)| / σ_i; and λ, the largest |v_a − v_b| / r_ab. Brute force over the particles
/// and ghosts of the last force pass; `dt` is the step just taken (0 at the initial update).
fn bounds<const D: usize>(sim: &Simulation<D, Wendland>, dt: Real) -> (Vec<Real>, Vec<Real>, Real) {
    let k = &sim.kernel;
    let (h, cutoff) = (Kernel::<D>::h(k), Kernel::<D>::cutoff(k));
    let scale = (sim.physics.gradient_scale * Kernel::<D>::grad_shape_scale(k)).abs();
    let eta = sim
        .phases
        .phases
        .iter()
        .map(|p| p.effective_viscosity())
        .fold(0.0, Real::max);
    let g = norm(&sim.physics.body_acceleration);
    let p = &sim.parts;
    let speed = |b: usize| norm(&p.vel[b]) + dt * norm(&p.acc[b]);
    let mut acc_bound = vec![0.0; p.n_real];
    let mut slope = vec![0.0; p.n_real];
    let mut lambda: Real = 0.0;
    for a in 0..p.n_real {
        if !sim.phases.get(p.phase[a]).is_fluid() {
            continue;
        }
        let (ps_a, is_a) = (
            p.p[a] / (p.sigma[a] * p.sigma[a]),
            1.0 / (p.sigma[a] * p.sigma[a]),
        );
        let (mut m, mut w) = (0.0, 0.0);
        for b in 0..p.len() {
            let r = norm(&std::array::from_fn::<Real, D, _>(|d| {
                p.pos[a][d] - p.pos[b][d]
            }));
            if b == a || r >= cutoff {
                continue;
            }
            let (ps_b, is_b) = (
                p.p[b] / (p.sigma[b] * p.sigma[b]),
                1.0 / (p.sigma[b] * p.sigma[b]),
            );
            let t = 1.0 - 0.5 * r / h;
            m += scale
                * t
                * t
                * ((ps_a.abs() + ps_b.abs()) * r + eta * (is_a + is_b) * (speed(a) + speed(b)));
            w += (Kernel::<D>::grad_factor(k, r) * r).abs();
            lambda = lambda.max(difference(&p.vel[a], &p.vel[b]) / r);
        }
        // Plus the f64 rounding of a = F/m + g (|F/m| ≤ |a| + |g|).
        acc_bound[a] =
            PAIR_ROUNDINGS * U * m / p.mass[a] + Real::EPSILON * (norm(&p.acc[a]) + 2.0 * g);
        slope[a] = w / p.sigma[a];
    }
    (acc_bound, slope, lambda)
}

fn difference<const D: usize>(a: &Vector<D>, b: &Vector<D>) -> Real {
    norm(&std::array::from_fn::<Real, D, _>(|d| a[d] - b[d]))
}

/// Runs `case` at both precisions and checks, per owned fluid particle, the initial
/// accelerations against A_i and, after each of [`STEPS`] steps, the velocities, positions and
/// densities against B_v, B_x and the density bound. Returns the largest ratios of the
/// measured differences to their bounds (acceleration, velocity, position, density).
fn compare<const D: usize>(name: &str, case: Case) -> [Real; 4] {
    let mut wide = start::<D>(&case, Precision::F64);
    let mut narrow = start::<D>(&case, Precision::F32);
    let n = wide.parts.n_real;
    assert_eq!(n, narrow.parts.n_real);
    // The two runs compact into cell order separately: pair the particles by id.
    let partner = |wide: &Simulation<D, Wendland>, narrow: &Simulation<D, Wendland>| {
        let mut by_id = std::collections::HashMap::new();
        for j in 0..n {
            by_id.insert(narrow.parts.particle_id[j], j);
        }
        (0..n)
            .filter(|&i| wide.phases.get(wide.parts.phase[i]).is_fluid())
            .map(|i| (i, by_id[&wide.parts.particle_id[i]]))
            .collect::<Vec<_>>()
    };
    let mut worst = [0.0; 4];
    let (acc_bound, _, _) = bounds(&wide, 0.0);
    let mut differs = false;
    for (i, j) in partner(&wide, &narrow) {
        let da = difference(&wide.parts.acc[i], &narrow.parts.acc[j]);
        differs |= da > 0.0;
        assert!(
            da <= acc_bound[i],
            "{name}: initial |δa| of particle {i} {da:e} above its bound {:e}",
            acc_bound[i]
        );
        worst[0] = Real::max(worst[0], da / acc_bound[i]);
    }
    assert!(differs, "{name}: the f32 pass gave the f64 accelerations");
    let (mut kicks, mut growth, mut bound_v, mut bound_x) = (0.0, 0.0, 0.0, 0.0);
    for step in 1..=STEPS {
        let dt = wide.step().unwrap().dt;
        narrow.step().unwrap();
        let (acc_bound, slope, lambda) = bounds(&wide, dt);
        let pairs = partner(&wide, &narrow);
        let largest = pairs
            .iter()
            .map(|&(i, _)| acc_bound[i])
            .fold(0.0, Real::max);
        kicks += dt * largest;
        growth += lambda * dt;
        bound_v = Real::exp(growth) * kicks;
        bound_x += dt * bound_v;
        let (w, f) = (&wide.parts, &narrow.parts);
        for (i, j) in pairs {
            let dv = difference(&w.vel[i], &f.vel[j]);
            let dx = difference(&w.pos[i], &f.pos[j]);
            let drho = (w.rho[i] - f.rho[j]).abs() / w.rho[i];
            let bound_rho = 2.0 * bound_x * slope[i];
            assert!(
                dv <= bound_v && dx <= bound_x && drho <= bound_rho,
                "{name}: step {step}, particle {i}: |δv| {dv:e} (bound {bound_v:e}), \
                 |δx| {dx:e} (bound {bound_x:e}), |δρ|/ρ {drho:e} (bound {bound_rho:e})"
            );
            worst[1] = Real::max(worst[1], dv / bound_v);
            worst[2] = Real::max(worst[2], dx / bound_x);
            worst[3] = Real::max(worst[3], drho / bound_rho);
        }
    }
    println!(
        "{name} ({} pairs): largest difference / bound: a {:.2e}, v {:.2e}, x {:.2e}, ρ {:.2e} \
         (after {STEPS} steps: B_v {bound_v:.2e}, B_x {bound_x:.2e}, G {:.2})",
        wide.pair_count(),
        worst[0],
        worst[1],
        worst[2],
        worst[3],
        Real::exp(growth)
    );
    worst
}

/// The 2D dam break at dx = 0.025 (4 416 particles with the walls): gravity, walls, a free
/// surface, the pressure floor.
#[test]
fn dam_break_2d_f32_forces_stay_within_their_rounding() {
    compare::<2>("dam break 2D", sample("dambreak-2d", Some(0.025)).unwrap());
}

/// The periodic 3D box at 16³ (random velocities, a background pressure: pressure terms that
/// nearly cancel, the viscous term at work).
#[test]
fn periodic_box_3d_f32_forces_stay_within_their_rounding() {
    compare::<3>("box 3D", sample("periodic-box-3d", Some(0.0625)).unwrap());
}

/// The same box with each pair evaluated from both sides (the loop without the ± update).
#[test]
fn non_symmetric_periodic_box_3d_f32_forces_stay_within_their_rounding() {
    let mut case = sample("periodic-box-3d", Some(0.0625)).unwrap();
    case.numerics.symmetric = false;
    compare::<3>("box 3D, non-symmetric", case);
}

/// The oscillating droplet at dx = 0.025: two phases and surface tension (the surface-tension
/// pass stays `f64` and sees the `f32` pass only through the trajectories).
#[test]
fn oscillating_droplet_f32_forces_stay_within_their_rounding() {
    compare::<2>(
        "oscillating droplet",
        sample("oscillating-droplet-2d", Some(0.025)).unwrap(),
    );
}

/// The key takes "f64" and "f32" and nothing else.
#[test]
fn precision_key_is_parsed_and_checked() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../samples/periodic-box-3d.toml"),
    )
    .unwrap();
    let with = |value: &str| format!("{text}\n[numerics]\nprecision = \"{value}\"\n");
    let parse = |t: &str| Case::parse(t, Path::new("(test)"));
    assert_eq!(
        parse(&text).unwrap().numerics.precision,
        Precision::F64,
        "default"
    );
    assert_eq!(
        parse(&with("f32")).unwrap().numerics.precision,
        Precision::F32
    );
    assert_eq!(
        parse(&with("f64")).unwrap().numerics.precision,
        Precision::F64
    );
    let e = parse(&with("f16")).unwrap_err().to_string();
    assert!(e.contains("f16") && e.contains("f32"), "{e}");
}
