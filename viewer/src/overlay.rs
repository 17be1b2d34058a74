//! What a recording draws on top of the particles — the liquid surface and the droplets —
//! computed per step by whoever drives the recording (the CLI uses `sph-surface` and
//! `sph-analysis`), so this crate stays free of geometry and labelling code.

use sph_h5part::{Reader, StepReader};

/// A triangle mesh of the liquid interface of one step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SurfaceMesh {
    pub positions: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// Unit vertex normals (empty: the viewer computes none and shades flat).
    pub normals: Vec<[f32; 3]>,
    /// Speed at each vertex, for colouring (empty: one colour).
    pub speeds: Vec<f32>,
}

/// One droplet of one step, as the viewer draws it: a sphere of its equivalent diameter.
#[derive(Clone, Debug, PartialEq)]
pub struct DropletMarker {
    pub droplet_id: u64,
    pub center: [f64; 3],
    pub diameter: f64,
    /// Whether the liquid touches a wall (attached film rather than a detached droplet).
    pub touches_wall: bool,
}

/// Per-step overlays. Either may be absent for a recording (`None`).
pub trait Overlays {
    /// The liquid surface of `step`, or `None` when surfaces are not recorded.
    fn surface(
        &mut self,
        reader: &Reader,
        step: &StepReader,
    ) -> Result<Option<SurfaceMesh>, String>;
    /// The droplets of `step`, or `None` when droplets are not recorded.
    fn droplets(
        &mut self,
        reader: &Reader,
        step: &StepReader,
    ) -> Result<Option<Vec<DropletMarker>>, String>;
}

/// Overlays that draw nothing: particles and their time series only.
pub struct NoOverlays;

impl Overlays for NoOverlays {
    fn surface(&mut self, _: &Reader, _: &StepReader) -> Result<Option<SurfaceMesh>, String> {
        Ok(None)
    }
    fn droplets(
        &mut self,
        _: &Reader,
        _: &StepReader,
    ) -> Result<Option<Vec<DropletMarker>>, String> {
        Ok(None)
    }
}

/// Sauter mean diameter D32 = Σd³ / Σd² of detached droplets, `None` without any.
pub fn sauter_diameter(droplets: &[DropletMarker]) -> Option<f64> {
    let (d3, d2) = droplets
        .iter()
        .filter(|d| !d.touches_wall)
        .fold((0.0, 0.0), |(a, b), d| {
            (a + d.diameter.powi(3), b + d.diameter.powi(2))
        });
    (d2 > 0.0).then(|| d3 / d2)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drop(d: f64, touches_wall: bool) -> DropletMarker {
        DropletMarker {
            droplet_id: 0,
            center: [0.0; 3],
            diameter: d,
            touches_wall,
        }
    }

    #[test]
    fn sauter_diameter_of_a_hand_computed_set() {
        // (1 + 8 + 27) / (1 + 4 + 9) = 36/14; the wall-attached film is not a droplet.
        let set = [
            drop(1.0, false),
            drop(2.0, false),
            drop(3.0, false),
            drop(50.0, true),
        ];
        assert!((sauter_diameter(&set).unwrap() - 36.0 / 14.0).abs() < 1e-15);
        assert_eq!(sauter_diameter(&[drop(5.0, true)]), None);
    }
}
