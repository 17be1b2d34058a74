//! The two-phase hydrostatic tank at density ratio 770: the flat interface must
//! not drift by more than 0.1 dx and no particle may enter the walls.

use super::*;

/// The fluid box of the first `[[wall]]` of the case (a box container), as (min, max).
fn tank_box(case: &Case) -> Option<([Real; 2], [Real; 2])> {
    use sph_solver::case::geometry::Shape;
    case.walls.first().and_then(|w| match &w.shape {
        Shape::Box { min, max } if min.len() == 2 => Some(([min[0], min[1]], [max[0], max[1]])),
        _ => None,
    })
}

/// Mean height of the flat liquid–gas interface of a tank (2D): on vertical lines one dx apart
/// and more than a kernel cut-off from the side walls (`lo`, `hi`: the tank's fluid box), the
/// first colour-½ crossing going up from the bottom (sampled every dx/8, linear interpolation
/// between the bracketing samples), averaged over the lines.
pub fn interface_height(sim: &Sim<2>, lo: [Real; 2], hi: [Real; 2], dx: Real) -> Real {
    let rc = Kernel::<2>::cutoff(&sim.kernel);
    let step = dx / 8.0;
    let colour = ColourField::new(sim);
    let (mut sum, mut n) = (0.0, 0usize);
    let mut x = lo[0] + 0.5 * dx;
    while x < hi[0] {
        if x - lo[0] > rc && hi[0] - x > rc {
            let mut prev = (lo[1], colour.at(&[x, lo[1]]));
            let mut y = lo[1] + step;
            let mut found = hi[1];
            while y <= hi[1] {
                let v = colour.at(&[x, y]);
                if prev.1 >= 0.5 && v < 0.5 {
                    found = prev.0 + (prev.1 - 0.5) / (prev.1 - v) * (y - prev.0);
                    break;
                }
                prev = (y, v);
                y += step;
            }
            sum += found;
            n += 1;
        }
        x += dx;
    }
    sum / n.max(1) as Real
}

/// Fluid particles that have entered the wall: a coordinate more than `tol` outside the tank's
/// fluid box (`lo`, `hi`; the first wall layer sits dx/2 outside it).
pub fn wall_penetrations(sim: &Sim<2>, lo: [Real; 2], hi: [Real; 2], tol: Real) -> usize {
    (0..sim.parts.n_real)
        .filter(|&i| {
            let x = sim.parts.pos[i];
            sim.phases.get(sim.parts.phase[i]).is_fluid()
                && (0..2).any(|d| x[d] < lo[d] - tol || x[d] > hi[d] + tol)
        })
        .count()
}

/// Two-phase hydrostatic tank (2D): liquid below gas in a closed box of wall particles, gravity
/// ramped in. Checks the drift of the colour-½ interface height ([`interface_height`]) from t = 0
/// to the end (bar 0.1 dx) and the largest number of fluid particles found inside the walls
/// (more than dx/4 outside the fluid box, i.e. past the midpoint to the first wall layer) at any
/// step (bar 0). Reports, as information, the slope of a least-squares line p(depth) through
/// the liquid below its top two layers against ρ_l g and the rms scatter about it.
pub fn two_phase_hydrostatic(case: &Case) -> Result<Measurement, ValidationError> {
    let t0 = Instant::now();
    let mut sim = start::<2>(case)?;
    let (lo, hi) = tank_box(case).ok_or_else(|| {
        ValidationError::Case(case.invalid("wall", "the tank case needs a box wall"))
    })?;
    let dx = case.dx;
    let y0 = interface_height(&sim, lo, hi, dx);
    let mut history = vec![(0.0, 0.0)];
    let mut penetrated = wall_penetrations(&sim, lo, hi, 0.25 * dx);
    let every = ((case.time.end_time / 30.0) / sim.next_time_step().0).ceil() as u64;
    advance(&mut sim, case, case.time.end_time, |s| {
        penetrated = penetrated.max(wall_penetrations(s, lo, hi, 0.25 * dx));
        if s.step % every.max(1) == 0 {
            history.push((s.time, (interface_height(s, lo, hi, dx) - y0) / dx));
        }
    })?;
    let y_end = interface_height(&sim, lo, hi, dx);
    history.push((sim.time, (y_end - y0) / dx));
    let g = norm(&sim.physics.body_acceleration);
    let rho_l = case
        .phases
        .iter()
        .find(|p| p.kind == sph_solver::case::FluidKind::Liquid)
        .map_or(Real::NAN, |p| p.rest_density);
    // Least-squares line p = p_i + k (y_i − y) through the liquid below its top two layers:
    // the slope k against ρ_l g and the rms scatter about the line (relative to ρ_l g H).
    let below: Vec<(Real, Real)> = (0..sim.parts.n_real)
        .filter(|&i| liquid(&sim, i) && y_end - sim.parts.pos[i][1] > 2.0 * dx)
        .map(|i| (y_end - sim.parts.pos[i][1], sim.parts.p[i]))
        .collect();
    let n = below.len().max(1) as Real;
    let (md, mp) = below
        .iter()
        .fold((0.0, 0.0), |a, &(d, p)| (a.0 + d / n, a.1 + p / n));
    let (sdp, sdd) = below.iter().fold((0.0, 0.0), |a, &(d, p)| {
        (a.0 + (d - md) * (p - mp), a.1 + (d - md) * (d - md))
    });
    let slope = sdp / sdd;
    let scale = rho_l * g * (y_end - lo[1]);
    let rms = (below
        .iter()
        .map(|&(d, p)| (p - mp - slope * (d - md)).powi(2))
        .sum::<Real>()
        / n)
        .sqrt()
        / scale;
    let slope_err = slope / (rho_l * g) - 1.0;
    Ok(Measurement {
        case: case.name.clone(),
        checks: vec![
            Check {
                quantity: format!(
                    "|y_i(t) − y_i(0)| of the colour-½ interface at t = {:.2} (y_i(0) = {y0:.4}; \
                     info: below the top two liquid layers dp/d(depth) = ρ_l g (1 {:+.2} %), \
                     rms scatter about that line {:.2} % of ρ_l g H)",
                    sim.time,
                    100.0 * slope_err,
                    100.0 * rms
                ),
                reference: "interface at rest".into(),
                bar: 0.1,
                measured: (y_end - y0).abs() / dx,
                unit: Unit::Dx,
            },
            Check {
                quantity: "max number of fluid particles more than dx/4 outside the fluid box \
                           (inside the walls) over all steps"
                    .into(),
                reference: "no wall penetration".into(),
                bar: 0.0,
                measured: penetrated as Real,
                unit: Unit::Relative,
            },
        ],
        resolution: format!(
            "dx = {dx:e} m, H_l/dx = {:.0}, {} fluid particles",
            (y0 - lo[1]) / dx,
            sim.fluid_count()
        ),
        wall_seconds: t0.elapsed().as_secs_f64(),
        plots: vec![Plot {
            title: format!("{}: interface drift over time", case.name),
            x_label: "time (s)".into(),
            y_label: "(y_i(t) − y_i(0)) / dx".into(),
            series: vec![
                Series {
                    label: "colour-½ interface".into(),
                    points: history,
                    markers: true,
                },
                Series {
                    label: "bar ± 0.1 dx".into(),
                    points: vec![(0.0, 0.1), (case.time.end_time, 0.1)],
                    markers: false,
                },
            ],
        }],
    })
}
