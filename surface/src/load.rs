//! Reading the particles of one phase of an H5Part step through `sph-h5part`.
//!
//! Only `x`, `y`, `z` and `phase` are required; `id`, `vx`, `vy`, `vz` are read when present
//! (for per-vertex attributes). The phase column is streamed chunk by chunk into a mask and the
//! coordinates are read through it, so memory is O(selected particles + chunk).

use crate::real::{Point3, Real};
use crate::{Error, Result};
use sph_h5part::{Reader, DEFAULT_READ_CHUNK};
use std::path::{Path, PathBuf};

/// Which particles to keep.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Phase {
    /// By name: the file's `phase_names` attribute, else the convention gas = 0, liquid = 1,
    /// wall = 2.
    Name(String),
    /// By numeric phase id.
    Id(u8),
}

impl std::str::FromStr for Phase {
    type Err = std::convert::Infallible;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        Ok(match s.parse::<u8>() {
            Ok(id) => Phase::Id(id),
            Err(_) => Phase::Name(s.to_string()),
        })
    }
}

/// The selected particles of one step.
#[derive(Clone, Debug, Default)]
pub struct Liquid {
    pub points: Vec<Point3>,
    /// Particle ids (`id` dataset) when the file has them.
    pub ids: Option<Vec<u64>>,
    /// Velocities when the file has `vx`, `vy`, `vz`.
    pub velocity: Option<Vec<Point3>>,
    /// The file's `dx` attribute, if any.
    pub dx: Option<Real>,
    /// The file's `dimension` attribute (3 when absent).
    pub dimension: u64,
    /// The step's `TimeValue`.
    pub time: Real,
    pub step: u64,
}

fn phase_id(reader: &Reader, phase: &Phase) -> Result<u8> {
    let name = match phase {
        Phase::Id(id) => return Ok(*id),
        Phase::Name(n) => n,
    };
    let names: Vec<String> = match reader.attr_opt("phase_names")? {
        Some(v) => v.as_strs().map(|s| s.to_vec()).unwrap_or_default(),
        None => Vec::new(),
    };
    // The file's own names first (e.g. "water"), then the suite's convention (ARCHITECTURE.md).
    let conventional = ["gas", "liquid", "wall"];
    names
        .iter()
        .position(|n| n.eq_ignore_ascii_case(name))
        .or_else(|| {
            conventional
                .iter()
                .position(|n| n.eq_ignore_ascii_case(name))
        })
        .map(|i| i as u8)
        .ok_or_else(|| Error::Input {
            path: reader.path().to_path_buf(),
            message: format!(
                "unknown phase '{name}' (the file's phases are {names:?}; conventional names \
                 are {conventional:?}; or give a numeric id)"
            ),
        })
}

/// Steps of an H5Part file in numeric order.
pub fn steps(path: impl AsRef<Path>) -> Result<Vec<u64>> {
    Ok(Reader::open(path)?.steps()?)
}

/// Read the particles of `phase` in `step` of the H5Part file at `path`.
///
/// Errors name the file and step: missing datasets, no particle of that phase, non-finite
/// coordinates.
pub fn load_liquid(path: impl AsRef<Path>, step: u64, phase: &Phase) -> Result<Liquid> {
    let path = path.as_ref();
    let reader = Reader::open(path)?;
    let id = phase_id(&reader, phase)?;
    let s = reader.step(step)?;
    let mut mask = Vec::with_capacity(s.len()?);
    s.for_each_chunk::<u8>("phase", DEFAULT_READ_CHUNK, |_, c| {
        mask.extend(c.iter().map(|&p| p == id));
        Ok(())
    })?;
    let count = mask.iter().filter(|&&m| m).count();
    let input = |message: String| Error::Input {
        path: PathBuf::from(path),
        message,
    };
    if count == 0 {
        return Err(input(format!(
            "step {step}: no particles of phase {phase:?} (id {id}) among {}",
            mask.len()
        )));
    }
    let x = s.read_masked::<f64>("x", &mask)?;
    let y = s.read_masked::<f64>("y", &mask)?;
    let z = s.read_masked::<f64>("z", &mask)?;
    let points: Vec<Point3> = (0..count).map(|i| [x[i], y[i], z[i]]).collect();
    if let Some(i) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(input(format!(
            "step {step}: selected particle {i} has a non-finite position {:?}",
            points[i]
        )));
    }
    let ids = if s.has("id") {
        Some(s.read_masked::<u64>("id", &mask)?)
    } else {
        None
    };
    let velocity = if s.has("vx") && s.has("vy") && s.has("vz") {
        let (vx, vy, vz) = (
            s.read_masked::<f64>("vx", &mask)?,
            s.read_masked::<f64>("vy", &mask)?,
            s.read_masked::<f64>("vz", &mask)?,
        );
        Some((0..count).map(|i| [vx[i], vy[i], vz[i]]).collect())
    } else {
        None
    };
    let dx = reader.attr_opt("dx")?.and_then(|v| v.as_f64());
    let dimension = reader
        .attr_opt("dimension")?
        .and_then(|v| v.as_u64())
        .unwrap_or(3);
    Ok(Liquid {
        points,
        ids,
        velocity,
        dx,
        dimension,
        time: s.time()?,
        step,
    })
}

impl Liquid {
    /// The `dx` to use: `override_dx` if given, else the file's attribute.
    pub fn spacing(&self, override_dx: Option<Real>, path: &Path) -> Result<Real> {
        let dx = override_dx.or(self.dx).ok_or_else(|| Error::Input {
            path: path.to_path_buf(),
            message: "no `dx` file attribute: pass --dx".into(),
        })?;
        if !(dx.is_finite() && dx > 0.0) {
            return Err(Error::BadDx(dx));
        }
        Ok(dx)
    }

    /// Attach particle id (when it fits 32 bits), velocity and speed to an α-shape's vertices.
    pub fn attach_attributes(&self, mesh: &mut crate::mesh::Mesh) {
        if let Some(ids) = &self.ids {
            if ids.iter().all(|&i| i <= u32::MAX as u64) {
                let ids: Vec<u32> = ids.iter().map(|&i| i as u32).collect();
                mesh.attach_uint("particle_id", &ids);
            }
        }
        if let Some(v) = &self.velocity {
            for (k, name) in ["vx", "vy", "vz"].iter().enumerate() {
                let c: Vec<Real> = v.iter().map(|w| w[k]).collect();
                mesh.attach_float(name, &c);
            }
            let s: Vec<Real> = v.iter().map(|w| crate::real::norm2(*w).sqrt()).collect();
            mesh.attach_float("speed", &s);
        }
    }
}
