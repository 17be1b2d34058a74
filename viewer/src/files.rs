//! Overlays read from the outputs the other tools already wrote: α-shape meshes from
//! `sph-surface` (one PLY per step, named by a pattern with `{step}`) and the droplet table of
//! `sph-analysis droplets` (CSV). What is not given falls back to another [`Overlays`], usually
//! [`crate::ComputedOverlays`], so a pipeline computes each surface and droplet set only once.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use sph_analysis::read_csv;
use sph_h5part::{Reader, StepReader};
use sph_surface::mesh::AttrData;
use sph_surface::ply::read_ply;

use crate::computed::surface_mesh;
use crate::overlay::{DropletMarker, Overlays, SurfaceMesh};

/// Droplets per output step, from an `sph-analysis droplets` CSV.
#[derive(Clone, Debug, Default)]
pub struct DropletTable {
    path: PathBuf,
    by_step: HashMap<u64, Vec<DropletMarker>>,
}

impl DropletTable {
    /// Read the table. A step without rows has no droplets.
    pub fn read(path: &Path) -> Result<DropletTable, String> {
        let records = read_csv(path).map_err(|e| e.to_string())?;
        let mut by_step: HashMap<u64, Vec<DropletMarker>> = HashMap::new();
        for r in records {
            by_step.entry(r.step).or_default().push(DropletMarker {
                droplet_id: u64::from(r.droplet),
                center: r.centre,
                diameter: r.diameter,
                touches_wall: r.wall_contact,
            });
        }
        Ok(DropletTable {
            path: path.to_path_buf(),
            by_step,
        })
    }

    /// The droplets of `step` (none when the table has no row for it).
    pub fn step(&self, step: u64) -> Vec<DropletMarker> {
        self.by_step.get(&step).cloned().unwrap_or_default()
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Surfaces from PLY files and/or droplets from a table, the rest from `fallback`.
pub struct FileOverlays<O: Overlays> {
    /// Path pattern of the per-step meshes; `{step}` is replaced by the step index.
    pub meshes: Option<String>,
    pub droplets: Option<DropletTable>,
    pub fallback: O,
}

/// The mesh file of `step` for a pattern containing `{step}`.
pub fn mesh_path(pattern: &str, step: u64) -> PathBuf {
    PathBuf::from(pattern.replace("{step}", &step.to_string()))
}

/// A PLY mesh as the viewer draws it, coloured by its `speed` vertex property when present.
pub fn read_surface(path: &Path) -> Result<SurfaceMesh, String> {
    let mesh = read_ply(path).map_err(|e| e.to_string())?;
    let speeds = mesh
        .attributes
        .iter()
        .find(|a| a.name == "speed")
        .and_then(|a| match &a.data {
            AttrData::Float(v) => Some(v.iter().map(|&s| s as f32).collect()),
            AttrData::UInt(_) => None,
        })
        .unwrap_or_default();
    Ok(surface_mesh(&mesh, speeds))
}

impl<O: Overlays> Overlays for FileOverlays<O> {
    fn surface(
        &mut self,
        reader: &Reader,
        step: &StepReader,
    ) -> Result<Option<SurfaceMesh>, String> {
        match &self.meshes {
            Some(pattern) => read_surface(&mesh_path(pattern, step.index())).map(Some),
            None => self.fallback.surface(reader, step),
        }
    }

    fn droplets(
        &mut self,
        reader: &Reader,
        step: &StepReader,
    ) -> Result<Option<Vec<DropletMarker>>, String> {
        match &self.droplets {
            Some(table) => Ok(Some(table.step(step.index()))),
            None => self.fallback.droplets(reader, step),
        }
    }
}
