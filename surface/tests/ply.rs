//! PLY files open in trimesh and meshio (the project's virtualenv) with the same content.

mod common;

use sph_surface::check::check_mesh;
use sph_surface::ply::{read_ply, write_ply, PlyOptions};
use sph_surface::{alpha_shape_3d, clouds, AlphaParams};

const LOAD: &str = r#"
import sys, json
import numpy as np, trimesh, meshio
path = sys.argv[1]
m = trimesh.load(path, process=False)
mi = meshio.read(path)
tri = [c.data for c in mi.cells if c.type == "triangle"]
print(json.dumps({
    "vertices": len(m.vertices), "faces": len(m.faces),
    "watertight": bool(m.is_watertight), "winding": bool(m.is_winding_consistent),
    "volume": float(m.volume), "area": float(m.area),
    "meshio_points": int(mi.points.shape[0]), "meshio_triangles": int(sum(len(t) for t in tri)),
    "meshio_point_data": sorted(mi.point_data.keys()),
    "first": [float(x) for x in m.vertices[0]],
}))
"#;

fn field<'a>(json: &'a str, key: &str) -> &'a str {
    let start = json.find(&format!("\"{key}\": ")).unwrap() + key.len() + 4;
    let rest = &json[start..];
    let end = if rest.starts_with('[') {
        rest.find(']').unwrap() + 1
    } else {
        rest.find([',', '}']).unwrap()
    };
    &rest[..end]
}

#[test]
fn binary_and_ascii_ply_load_in_trimesh_and_meshio() {
    let pts = clouds::ball(6.0, 1.0, 0.2, 3, [1.0, 2.0, 3.0]);
    let mut mesh = alpha_shape_3d(
        &pts,
        &AlphaParams {
            alpha: 1.5,
            dx: 1.0,
            blocks: 1,
        },
    )
    .unwrap();
    let ids: Vec<u32> = (0..pts.len() as u32).map(|i| i * 10).collect();
    let speed: Vec<f64> = pts.iter().map(|p| p[0]).collect();
    mesh.attach_uint("particle_id", &ids);
    mesh.attach_float("speed", &speed);
    let r = check_mesh(&mesh);
    assert!(r.is_valid_closed());
    let dir = tempfile::tempdir().unwrap();
    for ascii in [false, true] {
        let path = dir.path().join(if ascii { "a.ply" } else { "b.ply" });
        write_ply(
            &path,
            &mesh,
            &PlyOptions {
                ascii,
                normals: true,
            },
        )
        .unwrap();
        let out = common::run_python(LOAD, &[path.to_str().unwrap()]);
        assert_eq!(
            field(&out, "vertices"),
            mesh.vertices.len().to_string(),
            "{out}"
        );
        assert_eq!(
            field(&out, "faces"),
            mesh.triangles.len().to_string(),
            "{out}"
        );
        assert_eq!(
            field(&out, "meshio_points"),
            mesh.vertices.len().to_string()
        );
        assert_eq!(
            field(&out, "meshio_triangles"),
            mesh.triangles.len().to_string()
        );
        assert_eq!(field(&out, "watertight"), "true", "{out}");
        assert_eq!(field(&out, "winding"), "true", "{out}");
        let vol: f64 = field(&out, "volume").parse().unwrap();
        assert!(
            (vol - r.volume).abs() < 1e-9 * r.volume,
            "{vol} vs {}",
            r.volume
        );
        let pd = field(&out, "meshio_point_data");
        for name in ["particle_id", "speed", "nx"] {
            assert!(pd.contains(name), "{name} missing from {pd}");
        }
        let back = read_ply(&path).unwrap();
        assert_eq!(back.vertices, mesh.vertices);
        assert_eq!(back.triangles, mesh.triangles);
        let floats = |m: &sph_surface::Mesh, name: &str| -> Vec<f64> {
            let a = m.attributes.iter().find(|a| a.name == name);
            match a.map(|a| &a.data) {
                Some(sph_surface::mesh::AttrData::Float(v)) => v.clone(),
                Some(sph_surface::mesh::AttrData::UInt(v)) => v.iter().map(|&x| x as f64).collect(),
                None => panic!("no attribute {name}"),
            }
        };
        for name in ["speed", "particle_id"] {
            let (want, got) = (floats(&mesh, name), floats(&back, name));
            assert_eq!(want.len(), got.len(), "{name}");
            for (w, g) in want.iter().zip(&got) {
                assert!(
                    (w - g).abs() <= 1e-6 * w.abs().max(1.0),
                    "{name}: {w} vs {g}"
                );
            }
        }
        assert!(
            back.attributes.iter().all(|a| a.name != "nx"),
            "normals are not attributes"
        );
    }
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        2,
        "no temporary files left"
    );
}

#[test]
fn unreadable_ply_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("junk.ply");
    std::fs::write(&path, "not a ply").unwrap();
    let e = read_ply(&path).unwrap_err().to_string();
    assert!(e.contains("junk.ply"), "{e}");
    let e = read_ply(dir.path().join("missing.ply"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.ply"), "{e}");
}
