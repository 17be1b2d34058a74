//! Building a `.rrd` recording from an H5Part series, one step at a time, so memory is bounded
//! by one step's selection whatever the length of the run.

use std::path::{Path, PathBuf};

use rerun::{Color, RecordingStream, RecordingStreamBuilder};
use sph_h5part::{Reader, StepSelection};

use crate::colormap::ColorScale;
use crate::error::{Error, Result};
use crate::overlay::{sauter_diameter, DropletMarker, Overlays, SurfaceMesh};
use crate::particles::{max_speed, read_step_particles, Layer, ParticleSelection};

/// Entity paths of a recording (other tools and tests rely on these names).
pub mod entity {
    pub const LIQUID_PARTICLES: &str = "liquid/particles";
    pub const LIQUID_SURFACE: &str = "liquid/surface";
    pub const GAS_SLICE: &str = "gas/slice";
    pub const WALLS: &str = "walls";
    pub const DROPLETS: &str = "droplets";
    pub const STATS_DROPLETS: &str = "stats/droplets";
    pub const STATS_D32: &str = "stats/d32";
    pub const STATS_LIQUID_VOLUME: &str = "stats/liquid_volume";
}

/// Timeline names: `step` (the solver step, a sequence) and `time` (simulated seconds).
pub mod timeline {
    pub const STEP: &str = "step";
    pub const TIME: &str = "time";
}

/// What to record, from which steps.
#[derive(Clone, Debug)]
pub struct RecordParams {
    pub input: PathBuf,
    pub output: PathBuf,
    /// The steps to record (`None`: every step).
    pub steps: Option<StepSelection>,
    /// Record every `stride`-th step of the selection.
    pub stride: usize,
    pub liquid_particles: bool,
    pub gas_slice: bool,
    pub walls: bool,
    pub selection: ParticleSelection,
    /// Upper end of the speed colour scale (`None`: the largest speed over the recorded steps).
    pub speed_max: Option<f64>,
    /// Drawn particle radius in units of the file's `dx` attribute.
    pub radius_dx: f64,
}

impl RecordParams {
    /// Defaults for `input` → `output`: every step, liquid, gas slice and walls.
    pub fn new(input: impl Into<PathBuf>, output: impl Into<PathBuf>) -> RecordParams {
        RecordParams {
            input: input.into(),
            output: output.into(),
            steps: None,
            stride: 1,
            liquid_particles: true,
            gas_slice: true,
            walls: true,
            selection: ParticleSelection::default(),
            speed_max: None,
            radius_dx: 0.5,
        }
    }
}

/// What a recording holds.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordSummary {
    pub output: PathBuf,
    /// The recorded step indices.
    pub steps: Vec<u64>,
    /// Droplet count logged per recorded step (empty without droplet overlays).
    pub droplet_counts: Vec<(u64, usize)>,
}

fn recording_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Recording {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Record `params.input` into `params.output`. `overlays` supplies surfaces and droplets per
/// step; `on_step(done, total)` reports progress. The `.rrd` is written under a temporary name
/// and appears under its final name only when complete.
pub fn record(
    params: &RecordParams,
    overlays: &mut dyn Overlays,
    on_step: &mut dyn FnMut(usize, usize),
) -> Result<RecordSummary> {
    let reader = Reader::open(&params.input)?;
    let input = params.input.as_path();
    let params_error = |message: String| Error::Params {
        path: input.to_path_buf(),
        message,
    };
    let available = reader.steps()?;
    let selected = match &params.steps {
        Some(selection) => selection.select(&available),
        None => available,
    };
    let steps: Vec<u64> = selected.into_iter().step_by(params.stride.max(1)).collect();
    if steps.is_empty() {
        let wanted = params
            .steps
            .as_ref()
            .map_or_else(|| "the file".to_string(), |s| format!("--steps {s}"));
        return Err(params_error(format!("no steps in {wanted}")));
    }
    if let Some(slab) = params.selection.slab {
        if slab.axis > 2 {
            return Err(params_error(format!(
                "slab axis {} is not 0, 1 or 2",
                slab.axis
            )));
        }
    }
    let dx = reader
        .attr_opt("dx")?
        .and_then(|v| v.as_f64())
        .ok_or_else(|| params_error("no `dx` file attribute".into()))?;
    let dimension = reader
        .attr_opt("dimension")?
        .and_then(|v| v.as_u64())
        .unwrap_or(3);
    let cell_volume = dx.powi(dimension as i32);
    let speed_scale = match params.speed_max {
        Some(max) => ColorScale::new(0.0, max),
        None => {
            let mut max: f64 = 0.0;
            for &s in &steps {
                max = max.max(max_speed(&reader.step(s)?)?);
            }
            ColorScale::new(0.0, max)
        }
    };
    let radius = (params.radius_dx * dx) as f32;

    let temp = params.output.with_file_name(format!(
        ".{}.tmp-{}",
        params
            .output
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        std::process::id()
    ));
    let out = params.output.as_path();
    let rec = RecordingStreamBuilder::new("sph-atomization")
        .save(&temp)
        .map_err(|e| recording_error(out, e))?;
    let result = record_steps(
        &rec,
        &reader,
        params,
        &steps,
        overlays,
        on_step,
        StepStyle {
            speed_scale,
            radius,
            cell_volume,
        },
    );
    let flushed = rec.flush_blocking().map_err(|e| recording_error(out, e));
    drop(rec);
    match result.and_then(|counts| flushed.map(|()| counts)) {
        Ok(droplet_counts) => {
            std::fs::rename(&temp, out).map_err(|source| Error::Io {
                path: out.to_path_buf(),
                source,
            })?;
            Ok(RecordSummary {
                output: out.to_path_buf(),
                steps,
                droplet_counts,
            })
        }
        Err(e) => {
            let _ = std::fs::remove_file(&temp);
            Err(e)
        }
    }
}

#[derive(Clone, Copy)]
struct StepStyle {
    speed_scale: ColorScale,
    radius: f32,
    cell_volume: f64,
}

fn record_steps(
    rec: &RecordingStream,
    reader: &Reader,
    params: &RecordParams,
    steps: &[u64],
    overlays: &mut dyn Overlays,
    on_step: &mut dyn FnMut(usize, usize),
    style: StepStyle,
) -> Result<Vec<(u64, usize)>> {
    let out = params.output.as_path();
    let log_err = |e: rerun::RecordingStreamError| recording_error(out, e);
    let mut droplet_counts = Vec::new();
    for (done, &index) in steps.iter().enumerate() {
        let step = reader.step(index)?;
        let time = step.time()?;
        let solver_step = step.solver_step()?.unwrap_or(index);
        rec.set_time_sequence(timeline::STEP, solver_step as i64);
        rec.set_duration_secs(timeline::TIME, time);
        let with_walls = params.walls && done == 0;
        let particles = read_step_particles(
            reader,
            &step,
            &params.selection,
            with_walls,
            style.cell_volume,
        )?;
        if with_walls {
            let grey = Color::from_rgb(150, 150, 150);
            let walls = rerun::Points3D::new(particles.walls.positions.iter().copied())
                .with_radii(std::iter::repeat_n(
                    style.radius,
                    particles.walls.positions.len(),
                ))
                .with_colors(std::iter::repeat_n(grey, particles.walls.positions.len()));
            rec.log_static(entity::WALLS, &walls).map_err(log_err)?;
        }
        if params.liquid_particles {
            rec.log(entity::LIQUID_PARTICLES, &points(&particles.liquid, &style))
                .map_err(log_err)?;
        }
        if params.gas_slice {
            rec.log(entity::GAS_SLICE, &points(&particles.gas_slice, &style))
                .map_err(log_err)?;
        }
        rec.log(
            entity::STATS_LIQUID_VOLUME,
            &rerun::Scalars::single(particles.liquid_volume),
        )
        .map_err(log_err)?;
        drop(particles);

        let overlay_err = |what: &'static str| {
            move |message: String| Error::Overlay {
                path: params.input.clone(),
                step: index,
                what,
                message,
            }
        };
        if let Some(mesh) = overlays
            .surface(reader, &step)
            .map_err(overlay_err("surface"))?
        {
            rec.log(entity::LIQUID_SURFACE, &surface(&mesh, &style))
                .map_err(log_err)?;
        }
        if let Some(droplets) = overlays
            .droplets(reader, &step)
            .map_err(overlay_err("droplets"))?
        {
            let detached = droplets.iter().filter(|d| !d.touches_wall).count();
            rec.log(entity::DROPLETS, &droplet_points(&droplets))
                .map_err(log_err)?;
            rec.log(
                entity::STATS_DROPLETS,
                &rerun::Scalars::single(detached as f64),
            )
            .map_err(log_err)?;
            if let Some(d32) = sauter_diameter(&droplets) {
                rec.log(entity::STATS_D32, &rerun::Scalars::single(d32))
                    .map_err(log_err)?;
            }
            droplet_counts.push((index, detached));
        }
        on_step(done + 1, steps.len());
    }
    Ok(droplet_counts)
}

fn points(layer: &Layer, style: &StepStyle) -> rerun::Points3D {
    let colors = layer.speeds.iter().map(|&s| {
        let [r, g, b, a] = style.speed_scale.color(f64::from(s));
        Color::from_unmultiplied_rgba(r, g, b, a)
    });
    rerun::Points3D::new(layer.positions.iter().copied())
        .with_radii(std::iter::repeat_n(style.radius, layer.positions.len()))
        .with_colors(colors)
}

fn surface(mesh: &SurfaceMesh, style: &StepStyle) -> rerun::Mesh3D {
    let mut m = rerun::Mesh3D::new(mesh.positions.iter().copied())
        .with_triangle_indices(mesh.triangles.iter().copied());
    if !mesh.normals.is_empty() {
        m = m.with_vertex_normals(mesh.normals.iter().copied());
    }
    if !mesh.speeds.is_empty() {
        m = m.with_vertex_colors(mesh.speeds.iter().map(|&s| {
            let [r, g, b, a] = style.speed_scale.color(f64::from(s));
            Color::from_unmultiplied_rgba(r, g, b, a)
        }));
    }
    m
}

fn droplet_points(droplets: &[DropletMarker]) -> rerun::Points3D {
    let d_max = droplets.iter().map(|d| d.diameter).fold(0.0, f64::max);
    let scale = ColorScale::new(0.0, d_max);
    rerun::Points3D::new(
        droplets
            .iter()
            .map(|d| [d.center[0] as f32, d.center[1] as f32, d.center[2] as f32]),
    )
    .with_radii(droplets.iter().map(|d| (0.5 * d.diameter) as f32))
    .with_colors(droplets.iter().map(|d| {
        let [r, g, b, a] = scale.color(d.diameter);
        Color::from_unmultiplied_rgba(r, g, b, a)
    }))
    .with_labels(
        droplets
            .iter()
            .map(|d| format!("#{} d={:.1} µm", d.droplet_id, d.diameter * 1e6)),
    )
}
