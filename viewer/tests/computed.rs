//! `sph-view record` with overlays computed by sph-surface and sph-analysis: the recording's
//! surfaces are closed α-shapes and its droplet counts equal sph-analysis's on the same file;
//! with overlays read from PLY files and a droplet CSV it draws exactly those.

use std::path::Path;

use re_chunk::external::arrow::array::Array as _;
use re_chunk::Chunk;
use re_log_encoding::Decoder;
use re_log_types::LogMsg;
use sph_h5part::{Reader, Writer, WriterOptions};
use sph_viewer::{
    entity, record, ComputedOverlays, DropletTable, FileOverlays, NoOverlays, RecordParams,
    SurfaceKind,
};

/// Two lattice balls of liquid (radii 5 dx and 3 dx, 20 dx apart) in 3D, two steps.
fn write_balls(path: &Path) -> usize {
    let dx = 1e-5;
    let mut pts = vec![];
    for (center, radius) in [([0.0, 0.0, 0.0], 5.0), ([20.0, 0.0, 0.0], 3.0)] {
        let r = radius as i32 + 1;
        for i in -r..=r {
            for j in -r..=r {
                for k in -r..=r {
                    let p = [i as f64, j as f64, k as f64];
                    if (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() <= radius {
                        // A small deterministic jitter keeps the Delaunay free of ties.
                        let jitter = |a: i32| {
                            0.01 * (((a * 7919 + i * 31 + j * 17 + k * 13) % 13) as f64 / 13.0
                                - 0.5)
                        };
                        pts.push([
                            (center[0] + p[0] + jitter(1)) * dx,
                            (center[1] + p[1] + jitter(2)) * dx,
                            (center[2] + p[2] + jitter(3)) * dx,
                        ]);
                    }
                }
            }
        }
    }
    let n = pts.len();
    let mut w = Writer::create(path, WriterOptions::default()).unwrap();
    w.set_attr("dx", dx).unwrap();
    w.set_attr("dimension", 3u64).unwrap();
    for k in 0..2u64 {
        let mut s = w.begin_step(k, 1e-6 * k as f64, k).unwrap();
        for (d, name) in ["x", "y", "z"].iter().enumerate() {
            s.write(name, &pts.iter().map(|p| p[d]).collect::<Vec<_>>())
                .unwrap();
        }
        s.write("vx", &vec![1.0; n]).unwrap();
        s.write("vy", &vec![0.0; n]).unwrap();
        s.write("vz", &vec![0.0; n]).unwrap();
        s.write("phase", &vec![1u8; n]).unwrap();
        s.write("id", &(0..n as u64).collect::<Vec<_>>()).unwrap();
        s.commit().unwrap();
    }
    w.finish().unwrap();
    n
}

/// The α-shape (α = 1.5 dx) sph-surface computes for the liquid of step 0, and that liquid.
fn step0_alpha_shape(input: &Path) -> (sph_surface::Mesh, sph_surface::load::Liquid) {
    let liquid = sph_surface::load_liquid(input, 0, &sph_surface::load::Phase::Id(1)).unwrap();
    let mesh = sph_surface::alpha_shape_3d(
        &liquid.points,
        &sph_surface::AlphaParams {
            alpha: 1.5,
            dx: 1e-5,
            blocks: 0,
        },
    )
    .unwrap();
    (mesh, liquid)
}

#[test]
fn computed_surfaces_and_droplets_match_the_libraries() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("balls.h5part");
    write_balls(&input);
    let output = dir.path().join("balls.rrd");
    let mut overlays = ComputedOverlays {
        surface: SurfaceKind::Alpha { alpha: 1.5 },
        droplet_link: Some(1.5),
    };
    let summary = record(
        &RecordParams::new(&input, &output),
        &mut overlays,
        &mut |_, _| {},
    )
    .unwrap();

    // The droplet counts equal what sph-analysis finds on the same file.
    let reader = Reader::open(&input).unwrap();
    for &(step, count) in &summary.droplet_counts {
        let analysis =
            sph_analysis::analyze_step(&reader, step, &sph_analysis::Params::default()).unwrap();
        assert_eq!(count, analysis.records.len());
        assert_eq!(count, 2);
    }
    assert_eq!(summary.droplet_counts.len(), 2);

    // The recorded surface of each step is the α-shape sph-surface computes: closed, with
    // as many triangles.
    let (mesh, _) = step0_alpha_shape(&input);
    let report = sph_surface::check_mesh(&mesh);
    assert!(report.closed() && report.components == 2, "{report:?}");
    let triangle_rows = rows(&output, entity::LIQUID_SURFACE, "Mesh3D:triangle_indices");
    assert_eq!(
        triangle_rows,
        vec![(0, mesh.triangles.len()), (1, mesh.triangles.len())]
    );
}

/// (step, list length) of every logged row of `component` on `entity` in a recording, in step
/// order, decoded with rerun's own decoder.
fn rows(rrd: &Path, entity: &str, component: &str) -> Vec<(i64, usize)> {
    let file = std::io::BufReader::new(std::fs::File::open(rrd).unwrap());
    let mut out = vec![];
    for msg in Decoder::<LogMsg>::decode_lazy(file) {
        let LogMsg::ArrowMsg(_, arrow_msg) = msg.unwrap() else {
            continue;
        };
        let chunk = Chunk::from_arrow_msg(&arrow_msg).unwrap();
        if chunk.entity_path().to_string().trim_start_matches('/') != entity {
            continue;
        }
        let steps: Vec<i64> = chunk
            .timelines()
            .iter()
            .find(|(name, _)| name.as_str() == "step")
            .map(|(_, column)| column.times_raw().to_vec())
            .unwrap_or_default();
        for column in chunk.components().0.values() {
            if column.descriptor.component == component {
                for row in 0..column.list_array.len() {
                    out.push((steps[row], column.list_array.value_length(row) as usize));
                }
            }
        }
    }
    out.sort();
    out
}

#[test]
fn file_overlays_draw_the_written_meshes_and_droplet_table() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("balls.h5part");
    write_balls(&input);
    // Step 0: the α-shape with the particles' speeds, as `sph-surface alpha` writes it; step 1:
    // one triangle, so the recording can only show it if it read the file.
    let (mut ball, liquid) = step0_alpha_shape(&input);
    liquid.attach_attributes(&mut ball);
    let triangle = sph_surface::Mesh {
        vertices: vec![[0.0; 3], [1e-5, 0.0, 0.0], [0.0, 1e-5, 0.0]],
        triangles: vec![[0, 1, 2]],
        ..Default::default()
    };
    let pattern = dir.path().join("surface-{step}.ply");
    let pattern = pattern.to_str().unwrap();
    let options = sph_surface::ply::PlyOptions::default();
    for (step, mesh) in [(0, &ball), (1, &triangle)] {
        sph_surface::ply::write_ply(sph_viewer::mesh_path(pattern, step), mesh, &options).unwrap();
    }
    // A droplet table with rows for step 1 only: step 0 must show no droplets.
    let reader = Reader::open(&input).unwrap();
    let records = sph_analysis::analyze_step(&reader, 1, &sph_analysis::Params::default())
        .unwrap()
        .records;
    let csv = dir.path().join("droplets.csv");
    sph_analysis::write_csv(&csv, &records).unwrap();

    let output = dir.path().join("files.rrd");
    let mut overlays = FileOverlays {
        meshes: Some(pattern.to_string()),
        droplets: Some(DropletTable::read(&csv).unwrap()),
        fallback: NoOverlays,
    };
    record(
        &RecordParams::new(&input, &output),
        &mut overlays,
        &mut |_, _| {},
    )
    .unwrap();
    assert_eq!(
        rows(&output, entity::LIQUID_SURFACE, "Mesh3D:triangle_indices"),
        vec![(0, ball.triangles.len()), (1, 1)]
    );
    assert_eq!(
        rows(&output, entity::LIQUID_SURFACE, "Mesh3D:vertex_colors"),
        vec![(0, ball.vertices.len())],
        "step 0's mesh is coloured by its speed property, step 1's has none"
    );
    assert_eq!(
        rows(&output, entity::DROPLETS, "Points3D:positions"),
        vec![(0, 0), (1, records.len())]
    );
    assert_eq!(records.len(), 2);

    // A missing mesh file is an error that names it.
    let mut overlays = FileOverlays {
        meshes: Some(
            dir.path()
                .join("none-{step}.ply")
                .to_str()
                .unwrap()
                .to_string(),
        ),
        droplets: None,
        fallback: NoOverlays,
    };
    let e = record(
        &RecordParams::new(&input, dir.path().join("bad.rrd")),
        &mut overlays,
        &mut |_, _| {},
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("none-0.ply"), "{e}");
    assert!(!dir.path().join("bad.rrd").exists());
}
