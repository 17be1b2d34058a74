//! From one H5Part step to droplet records: streaming phase filter, labelling, records.
//!
//! Memory: the `phase` column is streamed in chunks into one boolean mask of
//! the full length; positions, velocities, masses, densities and ids are read only for the
//! selected particles (`read_masked`), so memory is O(N bytes for the mask + selection + chunk).
//! Wall particles are streamed in chunks too and only those within the link length of the
//! liquid's bounding box are kept. With [`Params::slabs`] set, the labelling and the records run
//! out of core (see [`crate::slabs`]): only one slab's positions are in memory at a time.

use sph_h5part::{Reader, StepReader};

use crate::ccl::{label_clusters, CclParams, Clusters, Positions};
use crate::error::{Error, Result};
use crate::math::{Dim, Periodic, Real};
use crate::particles::ParticleSet;
use crate::records::{droplet_records, wall_contact, DropletRecord, RecordParams};

/// Phase numbers of the H5Part schema (ARCHITECTURE.md).
pub const PHASE_LIQUID: u8 = 1;
pub const PHASE_WALL: u8 = 2;

/// Parameters of the per-step analysis.
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    /// Link length in units of dx (particles closer than `link × dx` are connected).
    pub link: Real,
    /// Particle spacing; `None` takes the file attribute `dx`.
    pub dx: Option<Real>,
    /// Dimension; `None` takes the file attribute `dimension`, or 3 when it is absent.
    pub dim: Option<Dim>,
    /// Phases analysed as droplets.
    pub phases: Vec<u8>,
    /// Phases that count as walls for the wall-contact flag.
    pub wall_phases: Vec<u8>,
    pub periodic: Periodic,
    /// Elements per streamed read.
    pub chunk_len: usize,
    /// Out-of-core labelling with this many slabs along `slab_axis`; `None` = in memory.
    pub slabs: Option<usize>,
    pub slab_axis: usize,
    /// Return the particle ids of the selection (tracking needs them).
    pub keep_particle_ids: bool,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            link: 1.5,
            dx: None,
            dim: None,
            phases: vec![PHASE_LIQUID],
            wall_phases: vec![PHASE_WALL],
            periodic: Periodic::none(),
            chunk_len: 1 << 18,
            slabs: None,
            slab_axis: 0,
            keep_particle_ids: false,
        }
    }
}

/// Parameters resolved against a file's attributes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resolved {
    pub dim: Dim,
    pub dx: Real,
    pub ccl: CclParams,
    pub records: RecordParams,
}

/// Resolves dimension, dx and rest density from the file where the parameters leave them open.
pub fn resolve(reader: &Reader, params: &Params) -> Result<Resolved> {
    let path = reader.path().to_path_buf();
    let bad = |problem: String| Error::BadParameter {
        path: path.clone(),
        problem,
    };
    let dim = match params.dim {
        Some(d) => d,
        None => match reader.attr_opt("dimension")? {
            Some(v) => v
                .as_u64()
                .and_then(Dim::from_count)
                .ok_or_else(|| bad(format!("attribute `dimension` is {v}, not 2 or 3")))?,
            None => Dim::Three,
        },
    };
    let dx = match params.dx {
        Some(dx) => dx,
        None => reader
            .attr_opt("dx")?
            .and_then(|v| v.as_f64())
            .ok_or(Error::NoDx { path: path.clone() })?,
    };
    if !(dx.is_finite() && dx > 0.0) {
        return Err(bad(format!("dx must be positive, got {dx}")));
    }
    if !(params.link.is_finite() && params.link > 0.0) {
        return Err(bad(format!("link must be positive, got {}", params.link)));
    }
    if params.phases.is_empty() {
        return Err(bad("no phase selected".into()));
    }
    if params.slab_axis >= dim.count() {
        return Err(bad(format!(
            "slab axis {} outside the dimension",
            params.slab_axis
        )));
    }
    let rest_density = match (
        params.phases.as_slice(),
        reader.attr_opt("phase_rest_density")?,
    ) {
        ([phase], Some(v)) => v.as_f64s().and_then(|d| d.get(*phase as usize).copied()),
        _ => None,
    };
    Ok(Resolved {
        dim,
        dx,
        ccl: CclParams {
            link_length: params.link * dx,
            periodic: params.periodic,
        },
        records: RecordParams {
            dim,
            dx,
            periodic: params.periodic,
            rest_density,
        },
    })
}

/// Result of analysing one step.
#[derive(Clone, Debug, PartialEq)]
pub struct StepAnalysis {
    pub step: u64,
    pub time: Real,
    pub records: Vec<DropletRecord>,
    /// Labels of the selected particles, in file order.
    pub clusters: Clusters,
    /// Ids of the selected particles (when the file has `id` and they were kept).
    pub particle_ids: Option<Vec<u64>>,
}

/// Analyses step `step` of `reader`: filter, label, records.
pub fn analyze_step(reader: &Reader, step: u64, params: &Params) -> Result<StepAnalysis> {
    let resolved = resolve(reader, params)?;
    analyze_step_resolved(reader, step, params, &resolved)
}

/// [`analyze_step`] with parameters already resolved (once per file).
pub fn analyze_step_resolved(
    reader: &Reader,
    step: u64,
    params: &Params,
    resolved: &Resolved,
) -> Result<StepAnalysis> {
    let s = reader.step(step)?;
    let time = s.time()?;
    // Also the length check: every dataset of the step must have the same length.
    let n = s.len()?;
    let (mask, selected, walls) = phase_mask(&s, n, params)?;
    if selected == 0 {
        return Err(Error::NoSelectedParticles {
            path: reader.path().to_path_buf(),
            step,
            phases: params.phases.clone(),
        });
    }
    if params.slabs.is_some() {
        return crate::slabs::analyze_out_of_core(&s, &mask, params, resolved, time);
    }
    let particles = read_selection(&s, &mask, resolved.dim)?;
    let labelling = |source| Error::Labelling {
        path: reader.path().to_path_buf(),
        step,
        source,
    };
    let positions = particles.positions(resolved.dim);
    let clusters = label_clusters(&positions, particles.particle_id.as_deref(), &resolved.ccl)
        .map_err(labelling)?;
    let contact = if walls > 0 {
        let wall_set = read_walls_near(&s, &positions, params, resolved)?;
        Some(wall_contact(
            &positions,
            &wall_set.positions(resolved.dim),
            resolved.ccl.link_length,
            &params.periodic,
        ))
    } else {
        None
    };
    let records = droplet_records(
        &particles,
        &clusters,
        contact.as_deref(),
        &resolved.records,
        step,
        time,
    );
    Ok(StepAnalysis {
        step,
        time,
        records,
        clusters,
        particle_ids: particles.particle_id,
    })
}

/// Streams `phase`: the selection mask, its count and the number of wall particles.
pub(crate) fn phase_mask(
    s: &StepReader,
    n: usize,
    params: &Params,
) -> Result<(Vec<bool>, usize, usize)> {
    let mut mask = vec![false; n];
    let mut selected = 0;
    let mut walls = 0;
    let mut lut = [0u8; 256];
    for &p in &params.phases {
        lut[p as usize] = 1;
    }
    for &p in &params.wall_phases {
        lut[p as usize] |= 2;
    }
    s.for_each_chunk::<u8>("phase", params.chunk_len, |start, chunk| {
        for (k, &p) in chunk.iter().enumerate() {
            let class = lut[p as usize];
            let liquid = class & 1 != 0;
            mask[start + k] = liquid;
            selected += usize::from(liquid);
            walls += usize::from(class & 2 != 0);
        }
        Ok(())
    })?;
    Ok((mask, selected, walls))
}

/// Reads every column of the selected particles (masked, streamed reads).
fn read_selection(s: &StepReader, mask: &[bool], dim: Dim) -> Result<ParticleSet> {
    let opt = |name: &str| -> Result<Option<Vec<Real>>> {
        Ok(if s.has(name) {
            Some(s.read_masked::<Real>(name, mask)?)
        } else {
            None
        })
    };
    let x = s.read_masked::<Real>("x", mask)?;
    let y = s.read_masked::<Real>("y", mask)?;
    let z = match dim {
        Dim::Three => s.read_masked::<Real>("z", mask)?,
        Dim::Two => Vec::new(),
    };
    let velocity = match (opt("vx")?, opt("vy")?, opt("vz")?) {
        (Some(vx), Some(vy), Some(vz)) => Some([vx, vy, vz]),
        _ => None,
    };
    Ok(ParticleSet {
        x,
        y,
        z,
        velocity,
        mass: opt("m")?,
        density: opt("rho")?,
        particle_id: if s.has("id") {
            Some(s.read_masked::<u64>("id", mask)?)
        } else {
            None
        },
    })
}

/// Streams the wall particles and keeps those within the link length of the box around
/// `liquid` (only those can touch it).
fn read_walls_near(
    s: &StepReader,
    liquid: &Positions<'_>,
    params: &Params,
    resolved: &Resolved,
) -> Result<ParticleSet> {
    let k = resolved.dim.count();
    let axes = [liquid.x, liquid.y, liquid.z];
    let reach = resolved.ccl.link_length * (1.0 + 1e-6);
    let mut lo = [Real::NEG_INFINITY; 3];
    let mut hi = [Real::INFINITY; 3];
    for a in 0..k {
        if params.periodic.axes[a].is_some() {
            continue;
        }
        lo[a] = axes[a].iter().fold(Real::INFINITY, |m, &v| m.min(v)) - reach;
        hi[a] = axes[a].iter().fold(Real::NEG_INFINITY, |m, &v| m.max(v)) + reach;
    }
    let mut walls = ParticleSet::default();
    let n = s.len()?;
    let mut start = 0;
    while start < n {
        let end = (start + params.chunk_len).min(n);
        let phase = s.read_range::<u8>("phase", start..end)?;
        if phase.iter().any(|p| params.wall_phases.contains(p)) {
            let cols: Vec<Vec<Real>> = ["x", "y", "z"][..k]
                .iter()
                .map(|name| s.read_range::<Real>(name, start..end))
                .collect::<std::result::Result<_, _>>()?;
            for (i, p) in phase.iter().enumerate() {
                if !params.wall_phases.contains(p) {
                    continue;
                }
                if (0..k).all(|a| cols[a][i] >= lo[a] && cols[a][i] <= hi[a]) {
                    walls.x.push(cols[0][i]);
                    walls.y.push(cols[1][i]);
                    if k == 3 {
                        walls.z.push(cols[2][i]);
                    }
                }
            }
        }
        start = end;
    }
    Ok(walls)
}
