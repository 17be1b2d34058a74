//! Droplet records: one summary per cluster and step (the droplet table of ARCHITECTURE.md).
//!
//! Choices made here:
//! - Per-particle volume is `m/ρ` when both columns exist, otherwise `dx^D`. Mass is `Σ m`,
//!   otherwise rest density × volume when the file names one, otherwise NaN.
//! - Centre, velocity and gyration tensor are weighted by mass when `m` exists, else by volume.
//! - Positions are taken relative to the cluster's first particle (in input order) with the
//!   minimum image on periodic axes, so a droplet crossing a periodic face has its true centre
//!   (wrapped back into the box); this assumes a droplet spans less than half a period. The
//!   bounding box is in those unwrapped coordinates and may reach outside the box.
//! - The gyration tensor is the exact second moment of the union of the particles' cells (a
//!   particle of volume V is a cube of edge V^(1/D), adding edge²/12 per axis), so a single
//!   particle or a lattice ball is isotropic. Deformation index = √(λ_max / λ_min), the aspect
//!   ratio of the equivalent ellipsoid: 1 for a sphere, ≥ 1 otherwise.
//! - Equivalent diameter: (6V/π)^(1/3) in 3D, area-equivalent √(4A/π) in 2D.
//! - Accumulation is sequential in input order, so the in-memory and the streamed paths give
//!   bit-identical records.

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;
use sph_h5part::ParticleSet;

use crate::ccl::{Clusters, Images, Positions};
use crate::eigen::{symmetric_eigenvalues2, symmetric_eigenvalues3};
use crate::math::{distance2, Dim, Periodic, Real};

/// One droplet (cluster) at one step.
#[derive(Clone, Debug, PartialEq)]
pub struct DropletRecord {
    /// Output step index (`Step#N`).
    pub step: u64,
    /// Simulated time of the step.
    pub time: Real,
    /// Droplet label within the step (0 = largest).
    pub droplet: u32,
    pub particles: u64,
    pub mass: Real,
    /// Σ m/ρ (area in 2D).
    pub volume: Real,
    /// Equivalent diameter.
    pub diameter: Real,
    /// Centre of gravity.
    pub centre: [Real; 3],
    pub bbox_min: [Real; 3],
    pub bbox_max: [Real; 3],
    /// Mass-weighted mean velocity (NaN without velocity columns).
    pub velocity: [Real; 3],
    /// √(λ_max / λ_min) of the gyration tensor; 1 for a sphere.
    pub deformation: Real,
    /// Some particle lies within the link length of a wall particle (attached liquid).
    pub wall_contact: bool,
    /// Smallest particle id of the droplet (its persistent name for tracking).
    pub min_particle_id: u64,
}

/// What the records need besides the particles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordParams {
    pub dim: Dim,
    /// Particle spacing (volume `dx^D` per particle without `m`/`rho`).
    pub dx: Real,
    pub periodic: Periodic,
    /// Rest density of the selected phase, used for the mass when `m` is absent.
    pub rest_density: Option<Real>,
}

/// Records of every cluster of one step. `wall_contact[i]` flags particle `i` (see
/// [`wall_contact`]); `None` means no walls.
pub fn droplet_records(
    particles: &ParticleSet,
    clusters: &Clusters,
    wall_contact: Option<&[bool]>,
    params: &RecordParams,
    step: u64,
    time: Real,
) -> Vec<DropletRecord> {
    let mut acc = RecordAccumulator::new(clusters.count(), params);
    for i in 0..particles.len() {
        acc.add(
            clusters.labels[i],
            [
                particles.x[i],
                particles.y[i],
                particles.z.get(i).copied().unwrap_or(0.0),
            ],
            particles
                .velocity
                .as_ref()
                .map(|v| [v[0][i], v[1][i], v[2][i]]),
            particles.mass.as_ref().map(|m| m[i]),
            particles.density.as_ref().map(|r| r[i]),
            wall_contact.is_some_and(|w| w[i]),
        );
    }
    acc.finish(step, time, &clusters.min_particle_id)
}

#[derive(Clone, Copy, Default)]
struct Moments {
    particles: u64,
    reference: [Real; 3],
    weight: Real,
    mass: Real,
    volume: Real,
    first: [Real; 3],
    second: [Real; 6],
    cell: Real,
    lo: [Real; 3],
    hi: [Real; 3],
    momentum: [Real; 3],
    contact: bool,
}

/// Sums per cluster, fed one particle at a time (in memory or streamed).
pub(crate) struct RecordAccumulator {
    params: RecordParams,
    lengths: [Real; 3],
    moments: Vec<Moments>,
    has_mass: bool,
    has_velocity: bool,
}

impl RecordAccumulator {
    pub(crate) fn new(count: usize, params: &RecordParams) -> RecordAccumulator {
        RecordAccumulator {
            params: *params,
            lengths: params.periodic.lengths::<3>(),
            moments: vec![Moments::default(); count],
            has_mass: true,
            has_velocity: true,
        }
    }

    #[inline]
    pub(crate) fn add(
        &mut self,
        label: u32,
        position: [Real; 3],
        velocity: Option<[Real; 3]>,
        mass: Option<Real>,
        density: Option<Real>,
        contact: bool,
    ) {
        let d_count = self.params.dim.count();
        let volume = match (mass, density) {
            (Some(m), Some(rho)) => m / rho,
            _ => self.params.dx.powi(d_count as i32),
        };
        self.has_mass &= mass.is_some();
        self.has_velocity &= velocity.is_some();
        let w = mass.unwrap_or(volume);
        let m = &mut self.moments[label as usize];
        let p: [Real; 3] = std::array::from_fn(|a| self.params.periodic.wrap(a, position[a]));
        if m.particles == 0 {
            m.reference = p;
            m.lo = [Real::INFINITY; 3];
            m.hi = [Real::NEG_INFINITY; 3];
        }
        m.particles += 1;
        m.weight += w;
        m.mass += mass.unwrap_or(0.0);
        m.volume += volume;
        let d: [Real; 3] =
            std::array::from_fn(|a| Periodic::diff(self.lengths[a], m.reference[a], p[a]));
        for a in 0..3 {
            m.first[a] += w * d[a];
            m.lo[a] = m.lo[a].min(d[a]);
            m.hi[a] = m.hi[a].max(d[a]);
        }
        let pairs = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];
        for (s, (a, b)) in pairs.iter().enumerate() {
            m.second[s] += w * d[*a] * d[*b];
        }
        let edge = volume.powf(1.0 / d_count as Real);
        m.cell += w * edge * edge / 12.0;
        if let Some(v) = velocity {
            for a in 0..3 {
                m.momentum[a] += w * v[a];
            }
        }
        m.contact |= contact;
    }

    pub(crate) fn finish(self, step: u64, time: Real, min_ids: &[u64]) -> Vec<DropletRecord> {
        let dim = self.params.dim;
        let d_count = dim.count();
        self.moments
            .iter()
            .enumerate()
            .map(|(label, m)| {
                let w = m.weight;
                let c: [Real; 3] = std::array::from_fn(|a| m.first[a] / w);
                let centre: [Real; 3] = std::array::from_fn(|a| {
                    if a < d_count {
                        self.params.periodic.wrap(a, m.reference[a] + c[a])
                    } else {
                        m.reference[a] + c[a]
                    }
                });
                let g = |s: usize, a: usize, b: usize| {
                    m.second[s] / w - c[a] * c[b] + if a == b { m.cell / w } else { 0.0 }
                };
                let (lmin, lmax) = match dim {
                    Dim::Two => {
                        let e = symmetric_eigenvalues2(g(0, 0, 0), g(3, 0, 1), g(1, 1, 1));
                        (e[0], e[1])
                    }
                    Dim::Three => {
                        let (xx, yy, zz) = (g(0, 0, 0), g(1, 1, 1), g(2, 2, 2));
                        let (xy, xz, yz) = (g(3, 0, 1), g(4, 0, 2), g(5, 1, 2));
                        let e = symmetric_eigenvalues3([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]);
                        (e[0], e[2])
                    }
                };
                let diameter = match dim {
                    Dim::Two => (4.0 * m.volume / std::f64::consts::PI).sqrt(),
                    Dim::Three => (6.0 * m.volume / std::f64::consts::PI).cbrt(),
                };
                let mass = if self.has_mass {
                    m.mass
                } else {
                    self.params
                        .rest_density
                        .map_or(Real::NAN, |rho| rho * m.volume)
                };
                let velocity = if self.has_velocity {
                    std::array::from_fn(|a| m.momentum[a] / w)
                } else {
                    [Real::NAN; 3]
                };
                DropletRecord {
                    step,
                    time,
                    droplet: label as u32,
                    particles: m.particles,
                    mass,
                    volume: m.volume,
                    diameter,
                    centre,
                    bbox_min: std::array::from_fn(|a| m.reference[a] + m.lo[a]),
                    bbox_max: std::array::from_fn(|a| m.reference[a] + m.hi[a]),
                    velocity,
                    deformation: (lmax / lmin).sqrt(),
                    wall_contact: m.contact,
                    min_particle_id: min_ids[label],
                }
            })
            .collect()
    }
}

/// For each liquid particle: whether a wall particle is strictly closer than `link_length`
/// (kd-tree over the walls, parallel over the liquid).
pub fn wall_contact(
    liquid: &Positions<'_>,
    walls: &Positions<'_>,
    link_length: Real,
    periodic: &Periodic,
) -> Vec<bool> {
    match liquid.dim {
        Dim::Two => wall_contact_k::<2>(liquid, walls, link_length, periodic),
        Dim::Three => wall_contact_k::<3>(liquid, walls, link_length, periodic),
    }
}

fn wall_contact_k<const K: usize>(
    liquid: &Positions<'_>,
    walls: &Positions<'_>,
    link: Real,
    periodic: &Periodic,
) -> Vec<bool> {
    if walls.is_empty() {
        return vec![false; liquid.len()];
    }
    let wall_points: Vec<[Real; K]> = (0..walls.len())
        .into_par_iter()
        .map(|i| walls.point::<K>(periodic, i))
        .collect();
    let tree: ImmutableKdTree<Real, K> = ImmutableKdTree::new_from_slice(&wall_points)
        .expect("u32 items cover < 2^32 - 1 particles");
    let lengths = periodic.lengths::<K>();
    let r2 = link * link;
    (0..liquid.len())
        .into_par_iter()
        .map_init(Images::<K>::default, |images, i| {
            let p = liquid.point::<K>(periodic, i);
            images.fill(&p, periodic, link);
            let mut touching = false;
            for q in images.as_slice() {
                tree.query(q)
                    .within::<SquaredEuclidean<Real>>(r2 * (1.0 + crate::ccl::CANDIDATE_SLACK))
                    .unsorted()
                    .visit(|hit| {
                        touching |= distance2(&p, &wall_points[hit.item as usize], &lengths) < r2;
                    });
            }
            touching
        })
        .collect()
}

/// Brute-force twin of [`wall_contact`]. For tests.
pub fn wall_contact_brute_force(
    liquid: &Positions<'_>,
    walls: &Positions<'_>,
    link_length: Real,
    periodic: &Periodic,
) -> Vec<bool> {
    match liquid.dim {
        Dim::Two => wall_contact_brute_k::<2>(liquid, walls, link_length, periodic),
        Dim::Three => wall_contact_brute_k::<3>(liquid, walls, link_length, periodic),
    }
}

fn wall_contact_brute_k<const K: usize>(
    liquid: &Positions<'_>,
    walls: &Positions<'_>,
    link: Real,
    periodic: &Periodic,
) -> Vec<bool> {
    let lengths = periodic.lengths::<K>();
    (0..liquid.len())
        .map(|i| {
            let p = liquid.point::<K>(periodic, i);
            (0..walls.len())
                .any(|j| distance2(&p, &walls.point::<K>(periodic, j), &lengths) < link * link)
        })
        .collect()
}
