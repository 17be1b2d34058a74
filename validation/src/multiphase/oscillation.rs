//! The oscillating droplet (2D, mode 2) and the period measurement it needs.
//!
//! The period is fitted, not read off zero crossings: the signal q(t) = I_xx − I_yy of a drop
//! started by a strain velocity carries, besides the damped mode 2, a slow drift of its mean
//! (the lattice drop relaxing towards a round one) and higher-mode wiggles from the vortex sheet
//! the start leaves at the interface, which shift and double the zero crossings. A
//! least-squares fit of q(t) ≈ e^{−βt} (A cos ωt + B sin ωt) + C₀ + C₁ t over the whole run uses
//! every sample and is insensitive to both.
//!
//! **The reference** is the linear viscous mode 2 of the drop in its periodic box
//! ([`super::normal_mode`]): Lamb's ω_L² = 6σ/((ρ_l + ρ_g) R³) with its exact viscous and image
//! corrections, at the drop's radius and liquid density as run (Σ V and Σ m of the liquid
//! averaged over the samples). Lamb's inviscid period damped at the fitted rate,
//! T_Lamb = 2π/√(ω_L² − β²), is printed beside it. At equal densities the two differ by several
//! per cent (the inner and outer potential flows slip past each other, so the vorticity layer's
//! correction is O(√Oh)), and the box's images lengthen the period further.
//!
//! **The mode's energy budget.** The check also reports the damping rate each force term
//! contributes: with q = ½ Σ m (x² − y²) of the liquid about its centre, q̈ = Σ_k Q_k + Σ m
//! (u² − v²) exactly, Q_k = Σ F_k·(x, −y) the generalized force of term k (pressure, surface
//! tension, the rest: viscosity; [`sph_solver::sim::Simulation::force_terms`]), and between two
//! passes of the drop through round (q = 0, where the conservative work cancels) a term
//! Q = −k q − 2β q̇ does the work −2β ∫ q̇² dt, so β_k = −∫ Q_k q̇ dt / (2 ∫ q̇² dt). The liquid's
//! budget is not the drop's at ratio 1 (the gas carries half the mode's inertia and reaches the
//! liquid only through the pressure), but a surface force that feeds the mode shows as a
//! negative β.
//!
//! **Interface closure.** A surface force that is not shared between the phases opens a void
//! between them, whose breathing feeds the mode. So that such a void cannot pass unseen, the
//! measurement has a second check at the end of the run ([`interface_gap`]): the median
//! distance from a liquid band particle to its nearest gas particle, bar 1.25 dx.

use super::normal_mode::{square_lattice_image, DropMode, Fluid};
use super::{advance, ValidationError};
use super::{
    drop_radius, drop_resolution, liquid, liquid_centre, offset, start, surface_tension_of,
};
use crate::{Check, Measurement, Plot, Series, Unit};
use sph_solver::case::{Case, FluidKind};
use sph_solver::math::{norm, Real};
use std::f64::consts::PI;
use std::time::Instant;

/// Liquid particles with a gas particle within this many dx make the interface band of
/// [`interface_gap`].
const GAP_BAND: Real = 1.8;
/// The interface-closure bar (in dx): a quarter spacing above the lattice's 1 dx. Closed
/// interfaces of the oscillating drops measure 1.02–1.15 dx; a void between the phases reads
/// about 1.7 dx.
const GAP_BAR: Real = 1.25;

/// The median, over the liquid particles with a gas particle within [`GAP_BAND`] dx, of the
/// distance to the nearest gas particle, and of the distance to the nearest other liquid
/// particle, both in dx (brute force over all pairs; infinite when no liquid particle is that
/// close to the gas, i.e. the void is wider than the band).
fn interface_gap(sim: &super::Sim<2>, dx: Real) -> (Real, Real) {
    let fluid = |i: usize| sim.phases.get(sim.parts.phase[i]).is_fluid();
    let n = sim.parts.n_real;
    let liquids: Vec<usize> = (0..n).filter(|&i| liquid(sim, i)).collect();
    let gases: Vec<usize> = (0..n).filter(|&i| fluid(i) && !liquid(sim, i)).collect();
    let nearest = |i: usize, among: &[usize]| {
        among
            .iter()
            .filter(|&&j| j != i)
            .map(|&j| norm(&offset(sim, &sim.parts.pos[j], &sim.parts.pos[i])))
            .fold(Real::INFINITY, Real::min)
    };
    let mut cross = Vec::new();
    let mut same = Vec::new();
    for &i in &liquids {
        let d = nearest(i, &gases) / dx;
        if d < GAP_BAND {
            cross.push(d);
            same.push(nearest(i, &liquids) / dx);
        }
    }
    (median(&mut cross), median(&mut same))
}

fn median(v: &mut [Real]) -> Real {
    if v.is_empty() {
        return Real::INFINITY;
    }
    v.sort_by(Real::total_cmp);
    v[v.len() / 2]
}

/// The drop's mode-2 coordinate q = ½ Σ m (x² − y²) of the liquid about its centre of mass, its
/// rate q̇ = Σ m (x u − y v), and the generalized forces Q = Σ F·(x, −y) of each force term
/// ([`sph_solver::sim::ForceTerms`]) with the kinetic part Σ m (u² − v²) (velocities relative to
/// the liquid's mean), so that q̈ = Q_pressure + Q_surface + Q_other + kinetic (exactly in
/// continuous time).
#[derive(Clone, Copy, Debug)]
struct ModeSample {
    t: Real,
    q: Real,
    rate: Real,
    pressure: Real,
    surface: Real,
    other: Real,
    kinetic: Real,
}

fn mode_sample(sim: &mut super::Sim<2>) -> ModeSample {
    let terms = sim.force_terms();
    let s = &*sim;
    let c = liquid_centre(s);
    let (mut m_sum, mut mean_v) = (0.0, [0.0; 2]);
    for i in 0..s.parts.n_real {
        if liquid(s, i) {
            m_sum += s.parts.mass[i];
            for d in 0..2 {
                mean_v[d] += s.parts.mass[i] * s.parts.vel[i][d];
            }
        }
    }
    let mean_v = [mean_v[0] / m_sum, mean_v[1] / m_sum];
    let mut out = ModeSample {
        t: s.time,
        q: 0.0,
        rate: 0.0,
        pressure: 0.0,
        surface: 0.0,
        other: 0.0,
        kinetic: 0.0,
    };
    let project = |f: &[Real; 2], phi: &[Real; 2]| f[0] * phi[0] + f[1] * phi[1];
    for i in 0..s.parts.n_real {
        if !liquid(s, i) {
            continue;
        }
        let o = offset(s, &s.parts.pos[i], &c);
        let phi = [o[0], -o[1]];
        let m = s.parts.mass[i];
        let v = [s.parts.vel[i][0] - mean_v[0], s.parts.vel[i][1] - mean_v[1]];
        out.q += 0.5 * m * (o[0] * o[0] - o[1] * o[1]);
        out.rate += m * project(&v, &phi);
        out.kinetic += m * (v[0] * v[0] - v[1] * v[1]);
        out.pressure += project(&terms.pressure[i], &phi);
        out.surface += project(&terms.surface[i], &phi);
        out.other += project(&terms.other[i], &phi);
    }
    out
}

/// The mode-2 damping rate each term contributes over the samples `window` (a budget of the
/// energy ½ q̇² + ½ ω² q²: a term Q = −ω² q − 2β q̇ does the work −2β ∫ q̇² dt over whole
/// periods), β = −∫ Q q̇ dt / (2 ∫ q̇² dt), for pressure, surface tension, the rest
/// (viscosity) and the kinetic part, in that order.
fn damping_budget(window: &[ModeSample]) -> [Real; 4] {
    let mut work = [0.0; 4];
    let mut norm = 0.0;
    for pair in window.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let dt = b.t - a.t;
        let term = |s: &ModeSample| [s.pressure, s.surface, s.other, s.kinetic].map(|q| q * s.rate);
        let (ta, tb) = (term(a), term(b));
        for k in 0..4 {
            work[k] += 0.5 * dt * (ta[k] + tb[k]);
        }
        norm += 0.5 * dt * (a.rate * a.rate + b.rate * b.rate);
    }
    work.map(|w| -w / (2.0 * norm.max(Real::MIN_POSITIVE)))
}

/// A damped oscillation fitted to a signal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DampedFit {
    pub omega: Real,
    pub damping: Real,
    /// √(A² + B²) of the fit.
    pub amplitude: Real,
    /// rms residual of the fit over the rms of the signal about its mean.
    pub residual: Real,
}

/// Least squares of e^{−βt}(A cos ωt + B sin ωt) + C₀ + C₁ t for fixed (ω, β): the squared
/// residual and (A, B).
fn linear_fit(samples: &[(Real, Real)], omega: Real, beta: Real) -> (Real, Real, Real) {
    const N: usize = 4;
    let mut m = [[0.0; N]; N];
    let mut rhs = [0.0; N];
    let basis = |t: Real| {
        let e = (-beta * t).exp();
        [e * (omega * t).cos(), e * (omega * t).sin(), 1.0, t]
    };
    for &(t, q) in samples {
        let b = basis(t);
        for i in 0..N {
            for j in 0..N {
                m[i][j] += b[i] * b[j];
            }
            rhs[i] += b[i] * q;
        }
    }
    // Gaussian elimination with partial pivoting (4 × 4).
    let mut x = rhs;
    for c in 0..N {
        let p = (c..N)
            .max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs()))
            .unwrap_or(c);
        m.swap(c, p);
        x.swap(c, p);
        if m[c][c].abs() < 1e-300 {
            return (Real::INFINITY, 0.0, 0.0);
        }
        for r in c + 1..N {
            let f = m[r][c] / m[c][c];
            for k in c..N {
                m[r][k] -= f * m[c][k];
            }
            x[r] -= f * x[c];
        }
    }
    for c in (0..N).rev() {
        for k in c + 1..N {
            x[c] -= m[c][k] * x[k];
        }
        x[c] /= m[c][c];
    }
    let res = samples
        .iter()
        .map(|&(t, q)| {
            let b = basis(t);
            let f: Real = (0..N).map(|i| b[i] * x[i]).sum();
            (q - f) * (q - f)
        })
        .sum();
    (res, x[0], x[1])
}

/// Fit a damped oscillation to `samples` (t, q): ω is searched on a grid over
/// [0.25, 4] × `omega_guess` (geometric, 1 ‰ steps), the damping rate β over
/// [0, ω_guess/2], then both refined by shrinking the grid around the best point.
pub fn fit_damped_oscillation(samples: &[(Real, Real)], omega_guess: Real) -> DampedFit {
    let mut best = (Real::INFINITY, omega_guess, 0.0);
    let n_beta = 16;
    let beta_max = 0.5 * omega_guess;
    let mut omega = 0.25 * omega_guess;
    while omega <= 4.0 * omega_guess {
        for k in 0..=n_beta {
            let beta = beta_max * k as Real / n_beta as Real;
            let (r, _, _) = linear_fit(samples, omega, beta);
            if r < best.0 {
                best = (r, omega, beta);
            }
        }
        omega *= 1.001;
    }
    let (mut dw, mut db) = (0.002 * best.1, beta_max / n_beta as Real);
    for _ in 0..30 {
        let (_, w0, b0) = best;
        for a in -2..=2 {
            for b in -2..=2 {
                let (w, bb) = (
                    w0 + a as Real * dw / 2.0,
                    (b0 + b as Real * db / 2.0).max(0.0),
                );
                let (r, _, _) = linear_fit(samples, w, bb);
                if r < best.0 {
                    best = (r, w, bb);
                }
            }
        }
        dw *= 0.5;
        db *= 0.5;
    }
    let (res, a, b) = linear_fit(samples, best.1, best.2);
    let mean = samples.iter().map(|s| s.1).sum::<Real>() / samples.len().max(1) as Real;
    let var: Real = samples.iter().map(|s| (s.1 - mean).powi(2)).sum();
    DampedFit {
        omega: best.1,
        damping: best.2,
        amplitude: a.hypot(b),
        residual: (res / var.max(Real::MIN_POSITIVE)).sqrt(),
    }
}

/// The mode-2 problem of a case: its liquid inside, its gas outside, the images of the box
/// when the domain is a periodic square (otherwise unbounded).
pub fn mode_of(case: &Case) -> Result<DropMode, ValidationError> {
    let fluid = |kind: FluidKind| {
        case.phases
            .iter()
            .find(|p| p.kind == kind)
            .map(|p| Fluid {
                density: p.rest_density,
                viscosity: p.viscosity,
            })
            .ok_or_else(|| {
                ValidationError::Case(case.invalid("phase", "the drop needs a liquid and a gas"))
            })
    };
    let d = &case.domain;
    let side = d.max[0] - d.min[0];
    let square = d.periodic.len() == 2
        && d.periodic.iter().all(|&p| p)
        && ((d.max[1] - d.min[1]) - side).abs() <= 1e-12 * side;
    Ok(DropMode {
        n: 2,
        radius: drop_radius(case),
        sigma: surface_tension_of(case),
        inner: fluid(FluidKind::Liquid)?,
        outer: fluid(FluidKind::Gas)?,
        image: if square {
            square_lattice_image(side)
        } else {
            0.0
        },
    })
}

/// Oscillating droplet (2D, mode 2), started by a planar strain velocity: the damped angular
/// frequency ω_d of I_xx − I_yy of the liquid, fitted as in the module doc, against the linear
/// viscous normal mode of the drop in its box ([`super::normal_mode`]) at the drop's R and ρ_l
/// as run; Lamb's ω_L² = 6σ / ((ρ_l + ρ_g) R³) damped at the fitted rate and the mode's energy
/// budget per force term are shown beside it. `bar`: 5 % at density ratio 1, 10 % at 770.
pub fn oscillating_droplet(case: &Case, bar: Real) -> Result<Measurement, ValidationError> {
    let t0 = Instant::now();
    let nominal = mode_of(case)?;
    let mut sim = start::<2>(case)?;
    let mut signal = Vec::new();
    let mut budget = Vec::new();
    // Σ V and Σ m of the liquid at every sample: the drop's actual radius and density.
    let (mut volume, mut mass) = (0.0, 0.0);
    let mut last = Real::NEG_INFINITY;
    // At most ~1000 samples: the fit's cost is linear in them, and the oscillation needs ≳ 50
    // per period.
    let every = case.time.end_time / 1000.0;
    advance(&mut sim, case, case.time.end_time, |s| {
        if s.time - last < every {
            return;
        }
        last = s.time;
        let sample = mode_sample(s);
        for i in 0..s.parts.n_real {
            if liquid(s, i) {
                volume += 1.0 / s.parts.sigma[i];
                mass += s.parts.mass[i];
            }
        }
        signal.push((s.time, 2.0 * sample.q));
        budget.push(sample);
    })?;
    let samples = signal.len().max(1) as Real;
    let mode = DropMode {
        radius: (volume / samples / PI).sqrt(),
        inner: Fluid {
            density: mass / volume,
            ..nominal.inner
        },
        ..nominal
    };
    let theory = mode.rate().ok_or_else(|| {
        ValidationError::Case(case.invalid(
            "surface_tension",
            "the linear theory of the drop has no oscillating mode 2",
        ))
    })?;
    let omega = mode.lamb_omega();
    let fit = fit_damped_oscillation(&signal, omega);
    let measured = 2.0 * PI / fit.omega;
    // Lamb's oscillator, damped at the rate the drop shows: ω_d² = ω_L² − β².
    let lamb = 2.0 * PI / (omega * omega - fit.damping * fit.damping).max(0.0).sqrt();
    let period = 2.0 * PI / theory.im;
    // The budget between the instants the drop passes through round (q changes sign), where
    // the surface energy is at its minimum so that the conservative work cancels, from the
    // first such instant on: before it lies the start, where the liquid hands about half its
    // momentum to the gas at rest through the pressure.
    let round: Vec<usize> = (1..budget.len())
        .filter(|&k| budget[k - 1].q * budget[k].q < 0.0)
        .collect();
    let whole = match (round.first(), round.last()) {
        (Some(&a), Some(&b)) if b > a => damping_budget(&budget[a..=b]),
        _ => [Real::NAN; 4],
    };
    // The budget per half period, plotted at each one's middle.
    let per_period: Vec<(Real, [Real; 4])> = round
        .windows(2)
        .map(|w| {
            let t = 0.5 * (budget[w[0]].t + budget[w[1]].t);
            (t / lamb, damping_budget(&budget[w[0]..=w[1]]))
        })
        .collect();
    let budget_series = |k: usize, label: &str| Series {
        label: label.into(),
        points: per_period.iter().map(|&(x, b)| (x, b[k])).collect(),
        markers: true,
    };
    let scale = signal.iter().map(|p| p.1.abs()).fold(0.0, Real::max);
    let (gap, spacing) = interface_gap(&sim, case.dx);
    let curve = |f: &dyn Fn(Real) -> Real| -> Vec<(Real, Real)> {
        (0..=400)
            .map(|k| {
                let t = case.time.end_time * k as Real / 400.0;
                (t / lamb, f(t))
            })
            .collect()
    };
    Ok(Measurement {
        case: case.name.clone(),
        checks: vec![
            Check {
                quantity: format!(
                    "|T − T_ref| / T_ref, T = 2π/ω_d = {measured:.4} from the damped-cosine fit \
                     of I_xx − I_yy over t ≤ {} (β = {:.3}, theory {:.3}; rms residual \
                     {:.1} %; {:+.2} % from Lamb's inviscid period at the fitted β, \
                     T_Lamb = 2π/√(ω_L² − β²) = {lamb:.4}; the mode's energy budget from its \
                     first pass through round to its last: damping rate {:+.3} from pressure, \
                     {:+.3} from surface tension, {:+.3} from viscosity, {:+.3} kinetic)",
                    case.time.end_time,
                    fit.damping,
                    -theory.re,
                    100.0 * fit.residual,
                    100.0 * (measured / lamb - 1.0),
                    whole[0],
                    whole[1],
                    whole[2],
                    whole[3],
                ),
                reference: format!(
                    "the linear viscous mode 2 of the drop in its periodic box: Lamb's \
                     ω_L² = 6σ/((ρ_l + ρ_g) R³) with its exact viscous and image corrections, \
                     at the drop's R = {:.4} and ρ_l = {:.4} as run: T_ref = {period:.4}",
                    mode.radius, mode.inner.density
                ),
                bar,
                measured: (measured - period).abs() / period,
                unit: Unit::Percent,
            },
            Check {
                quantity: format!(
                    "median distance from a liquid particle to the nearest gas particle over \
                     the liquid particles with one within {GAP_BAND} dx, at t = {} (the \
                     liquid's nearest liquid neighbour there: {spacing:.2} dx)",
                    case.time.end_time
                ),
                reference: "a closed interface, the phases as close as the lattice spacing (a \
                            void between them reads higher: 1.69 dx at ratio 770 with the \
                            density-weighted surface-force split)"
                    .into(),
                bar: GAP_BAR,
                measured: gap,
                unit: Unit::Dx,
            },
        ],
        resolution: drop_resolution(case, nominal.radius, &sim),
        wall_seconds: t0.elapsed().as_secs_f64(),
        plots: vec![
            Plot {
                title: format!("{}: (I_xx − I_yy) over time", case.name),
                x_label: "t / T_Lamb".into(),
                y_label: "(I_xx − I_yy) / max".into(),
                series: vec![
                    Series {
                        label: "simulation".into(),
                        points: signal.iter().map(|&(t, q)| (t / lamb, q / scale)).collect(),
                        markers: false,
                    },
                    Series {
                        label: "e^{−βt} sin(ω_d t), Lamb's ω damped at the fitted β".into(),
                        points: curve(&|t| (-fit.damping * t).exp() * (2.0 * PI * t / lamb).sin()),
                        markers: false,
                    },
                    Series {
                        label: "e^{−βt} sin(ω_d t), linear viscous theory in the box".into(),
                        points: curve(&|t| (theory.re * t).exp() * (theory.im * t).sin()),
                        markers: false,
                    },
                ],
            },
            Plot {
                title: format!(
                    "{}: mode-2 damping rate per term, per half period",
                    case.name
                ),
                x_label: "t / T_Lamb".into(),
                y_label: "β = −∫ Q q̇ dt / (2 ∫ q̇² dt)".into(),
                series: vec![
                    budget_series(0, "pressure"),
                    budget_series(1, "surface tension"),
                    budget_series(2, "viscosity"),
                    budget_series(3, "kinetic Σ m (u² − v²)"),
                    Series {
                        label: "sum".into(),
                        points: per_period
                            .iter()
                            .map(|&(x, b)| (x, b.iter().sum()))
                            .collect(),
                        markers: true,
                    },
                    Series {
                        label: "linear viscous theory".into(),
                        points: per_period.iter().map(|&(x, _)| (x, -theory.re)).collect(),
                        markers: false,
                    },
                ],
            },
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The budget of an exact damped oscillator q̈ = −ω₀² q − 2β q̇, the restoring part put in
    /// the pressure slot and the damping in the surface slot, between two passes through q = 0:
    /// the damping rate comes back in its slot, the conservative part cancels.
    #[test]
    fn budget_recovers_the_damping_of_each_term() {
        let (w0, beta): (Real, Real) = (13.86, 0.7);
        let wd = (w0 * w0 - beta * beta).sqrt();
        let samples: Vec<ModeSample> = (0..1500)
            .map(|k| {
                let t = 1e-3 * k as Real;
                let e = (-beta * t).exp();
                let q = e * (wd * t).sin();
                let rate = e * (wd * (wd * t).cos() - beta * (wd * t).sin());
                ModeSample {
                    t,
                    q,
                    rate,
                    pressure: -w0 * w0 * q,
                    surface: -2.0 * beta * rate,
                    other: 0.0,
                    kinetic: 0.0,
                }
            })
            .collect();
        let round: Vec<usize> = (1..samples.len())
            .filter(|&k| samples[k - 1].q * samples[k].q < 0.0)
            .collect();
        assert!(round.len() >= 4, "{round:?}");
        let b = damping_budget(&samples[round[0]..=round[3]]);
        assert!(b[0].abs() < 0.01, "{b:?}");
        assert!((b[1] - beta).abs() < 1e-3 * beta, "{b:?}");
        assert_eq!((b[2], b[3]), (0.0, 0.0), "{b:?}");
    }

    /// A known damped cosine with a drift and a higher-frequency wiggle is recovered.
    #[test]
    fn fit_recovers_a_damped_oscillation() {
        let (w, b) = (13.86, 0.4);
        let samples: Vec<(Real, Real)> = (0..800)
            .map(|k| {
                let t = 1.5 * k as Real / 800.0;
                let q = (-b * t).exp() * (0.7 * (w * t).cos() + 0.3 * (w * t).sin())
                    + 0.05
                    + 0.1 * t
                    + 0.08 * (5.3 * w * t).sin();
                (t, q)
            })
            .collect();
        let fit = fit_damped_oscillation(&samples, 0.8 * w);
        assert!((fit.omega - w).abs() < 2e-3 * w, "{fit:?}");
        assert!((fit.damping - b).abs() < 0.05, "{fit:?}");
        assert!((fit.amplitude - 0.7f64.hypot(0.3)).abs() < 0.01, "{fit:?}");
    }
}
