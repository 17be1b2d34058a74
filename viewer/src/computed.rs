//! Overlays computed from the particles with the suite's own libraries: the liquid surface by
//! `sph-surface` (α-shape or iso-surface) and the droplets by `sph-analysis` (kd-tree
//! friends-of-friends), so `sph-view record` needs nothing but the H5Part series.

use sph_analysis::{analyze_step, Params as DropletParams};
use sph_h5part::schema::PHASE_LIQUID;
use sph_h5part::{Reader, StepReader};
use sph_surface::iso::iso_memory;
use sph_surface::load::Phase;
use sph_surface::{alpha_shape_3d, iso_surface, load_liquid, AlphaParams, IsoParams, Mesh};

use crate::overlay::{DropletMarker, Overlays, SurfaceMesh};

/// Which surface to draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SurfaceKind {
    /// No surface.
    None,
    /// Regularized α-shape with α in units of dx (the paper's method).
    Alpha { alpha: f64 },
    /// Marching-cubes iso-surface of the colour field, grid cell in units of dx.
    Iso { cell: f64 },
}

/// Surfaces and droplets computed per step. Surfaces are drawn for 3D files only (a 2D
/// α-shape is a polyline, not a mesh).
pub struct ComputedOverlays {
    pub surface: SurfaceKind,
    /// Droplets labelled with this link length in dx (`None`: no droplets).
    pub droplet_link: Option<f64>,
}

impl Overlays for ComputedOverlays {
    fn surface(
        &mut self,
        reader: &Reader,
        step: &StepReader,
    ) -> Result<Option<SurfaceMesh>, String> {
        if self.surface == SurfaceKind::None {
            return Ok(None);
        }
        let liquid = load_liquid(reader.path(), step.index(), &Phase::Id(PHASE_LIQUID))
            .map_err(|e| e.to_string())?;
        // A step without liquid has no surface: data, not an error.
        if liquid.dimension != 3 || liquid.points.is_empty() {
            return Ok(None);
        }
        let dx = liquid
            .dx
            .ok_or_else(|| "no `dx` file attribute".to_string())?;
        let mesh = match self.surface {
            SurfaceKind::None => return Ok(None),
            SurfaceKind::Alpha { alpha } => alpha_shape_3d(
                &liquid.points,
                &AlphaParams {
                    alpha,
                    dx,
                    blocks: 0,
                },
            ),
            SurfaceKind::Iso { cell } => {
                let params = IsoParams {
                    dx,
                    cell,
                    ..IsoParams::default()
                };
                let cap = sph_cli::available_memory().unwrap_or(1 << 40);
                let needed = iso_memory(&liquid.points, &params, cap);
                sph_cli::check_memory(
                    &format!("--cell {cell}: the iso-surface grid"),
                    needed,
                    None,
                )
                .map_err(|e| e.to_string())?;
                iso_surface(&liquid.points, None, &params)
            }
        }
        .map_err(|e| e.to_string())?;
        let speeds = source_speeds(&mesh, liquid.velocity.as_ref());
        Ok(Some(surface_mesh(&mesh, speeds)))
    }

    fn droplets(
        &mut self,
        reader: &Reader,
        step: &StepReader,
    ) -> Result<Option<Vec<DropletMarker>>, String> {
        let Some(link) = self.droplet_link else {
            return Ok(None);
        };
        let params = DropletParams {
            link,
            ..DropletParams::default()
        };
        match analyze_step(reader, step.index(), &params) {
            Ok(analysis) => Ok(Some(
                analysis
                    .records
                    .iter()
                    .map(|r| DropletMarker {
                        droplet_id: u64::from(r.droplet),
                        center: r.centre,
                        diameter: r.diameter,
                        touches_wall: r.wall_contact,
                    })
                    .collect(),
            )),
            Err(e) => Err(e.to_string()),
        }
    }
}

/// The speed of the source particle at each vertex of an α-shape (empty for iso-surfaces,
/// whose vertices have no source particle).
fn source_speeds(mesh: &Mesh, velocity: Option<&[Vec<f64>; 3]>) -> Vec<f32> {
    match velocity {
        Some([vx, vy, vz]) if mesh.source.len() == mesh.vertices.len() => mesh
            .source
            .iter()
            .map(|&i| {
                let i = i as usize;
                (vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i]).sqrt() as f32
            })
            .collect(),
        _ => Vec::new(),
    }
}

/// The viewer's mesh of a surface: f32 positions, vertex normals and per-vertex speeds (empty:
/// one colour).
pub(crate) fn surface_mesh(mesh: &Mesh, speeds: Vec<f32>) -> SurfaceMesh {
    let to_f32 = |p: &[f64; 3]| [p[0] as f32, p[1] as f32, p[2] as f32];
    SurfaceMesh {
        positions: mesh.vertices.iter().map(to_f32).collect(),
        triangles: mesh.triangles.clone(),
        normals: mesh.vertex_normals().iter().map(to_f32).collect(),
        speeds,
    }
}
