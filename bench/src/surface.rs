//! `sph-bench surface`: α-shape (single block and block-parallel), iso-surface and smoothing of
//! jittered lattice clouds (a ligament with droplets), with wall time and peak memory per phase,
//! and the peers measured in the same run on the same cloud: pysplashsurf's iso-surface at the
//! same grid spacing and, for small clouds, GUDHI's (CGAL) α-complex.

use anyhow::{Context, Result};
use clap::Args;
use sph_surface::alpha3::regularized_facets;
use sph_surface::check::check_mesh;
use sph_surface::iso::{iso_surface, IsoParams};
use sph_surface::repair::{nonmanifold_edges, repair};
use sph_surface::smooth::{taubin, SmoothParams};
use sph_surface::{alpha_shape_3d, clouds, AlphaParams, Point3};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct BenchArgs {
    /// Cloud sizes (particles).
    #[arg(long, value_delimiter = ',', default_values_t = [100_000.0, 1_000_000.0])]
    sizes: Vec<f64>,
    /// α in units of dx.
    #[arg(long, default_value_t = 1.5)]
    alpha: f64,
    /// Iso-surface cell size in units of dx.
    #[arg(long, default_value_t = 0.5)]
    cell: f64,
    /// Threads of the parallel runs.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Run GUDHI's α-complex (the CGAL peer) on clouds up to this size.
    #[arg(long, default_value_t = 100_000.0)]
    gudhi_max: f64,
    /// Skip the Python peers.
    #[arg(long)]
    no_peers: bool,
}

/// Peak resident set size since the last reset (VmHWM), in MiB.
fn peak_mib() -> f64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// Reset VmHWM to the current RSS so each phase reports its own peak.
fn reset_peak() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// A ligament (cylinder of length 16 r) holding half the particles and droplets of radius
/// r/2 … beside it holding the other half; spacing 1, jitter 0.25 dx.
fn spray(n: usize) -> Vec<Point3> {
    let r = (n as f64 / 2.0 / (16.0 * std::f64::consts::PI)).cbrt();
    let mut pts = clouds::cylinder(r, 8.0 * r, 1.0, 0.25, 1);
    let rb = (r / 2.0).max(2.0);
    let mut x = -8.0 * r + rb;
    let mut y = 1.5 * r + rb + 2.0;
    let mut seed = 2;
    while pts.len() < n {
        pts.extend(clouds::ball(rb, 1.0, 0.25, seed, [x, y, 0.0]));
        seed += 1;
        x += 2.0 * rb + 3.0;
        if x > 8.0 * r - rb {
            x = -8.0 * r + rb;
            y += 2.0 * rb + 3.0;
        }
    }
    pts
}

/// User + system CPU seconds of this process (all threads) from /proc/self/stat.
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the parenthesized command name; utime and stime are fields 14 and 15.
    let rest = s.rsplit_once(')').map_or("", |r| r.1);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok());
    // Clock ticks: USER_HZ is 100 on Linux.
    tick(11)
        .zip(tick(12))
        .map_or(f64::NAN, |(u, s)| (u + s) / 100.0)
}

/// Wall time, CPU time and peak memory of one phase. Wall time is what the goals are about;
/// CPU time shows how much of it was this process when the machine is shared.
fn timed<T>(f: impl FnOnce() -> T) -> (T, [f64; 3]) {
    reset_peak();
    let c = cpu_seconds();
    let t = Instant::now();
    let v = f();
    (
        v,
        [t.elapsed().as_secs_f64(), cpu_seconds() - c, peak_mib()],
    )
}

const SPLASH: &str = r#"
import sys, time, resource
import numpy as np
import pysplashsurf
pts = np.fromfile(sys.argv[1], dtype='<f8').reshape(-1, 3)
cell = float(sys.argv[2])
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t, c = time.perf_counter(), time.process_time()
# particle_radius: the sphere of volume dx³, so the normalized density is 1 in the bulk.
r = pysplashsurf.reconstruct_surface(pts, particle_radius=(3 / (4 * np.pi)) ** (1 / 3), rest_density=1000.0,
    smoothing_length=1.2, cube_size=cell, iso_surface_threshold=0.5, multi_threading=True)
dt, dc = time.perf_counter() - t, time.process_time() - c
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
m = r.mesh
print(f"{dt:.3f} {dc:.3f} {peak / 1024:.1f} {(peak - base) / 1024:.1f} {len(m.triangles)}")
"#;

const GUDHI: &str = r#"
import sys, time, resource
import numpy as np, gudhi
pts = np.fromfile(sys.argv[1], dtype='<f8').reshape(-1, 3)
a2 = float(sys.argv[2]) ** 2
t, c = time.perf_counter(), time.process_time()
st = gudhi.AlphaComplex(points=pts).create_simplex_tree(max_alpha_square=a2)
dt, dc = time.perf_counter() - t, time.process_time() - c
print(f"{dt:.3f} {dc:.3f} {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.1f} {st.num_simplices()}")
"#;

fn python(code: &str, args: &[String], threads: usize) -> Result<String> {
    let py = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.venv/bin/python"));
    let out = std::process::Command::new(&py)
        .arg("-c")
        .arg(code)
        .args(args)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .env("OMP_NUM_THREADS", threads.to_string())
        .output()
        .with_context(|| format!("running {}", py.display()))?;
    if !out.status.success() {
        anyhow::bail!("{}", String::from_utf8_lossy(&out.stderr).trim());
    }
    Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

pub fn run(args: &BenchArgs) -> Result<()> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()
        .context("thread pool")?;
    println!(
        "# sph-bench surface: alpha = {} dx, cell = {} dx, {} threads for the parallel runs",
        args.alpha, args.cell, args.threads
    );
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("# load average before the run: {}", load.trim());
    println!(
        "{:<36}{:>10}{:>10}{:>10}{:>12}  notes",
        "phase", "N", "wall [s]", "cpu [s]", "peak [MiB]"
    );
    let row = |name: &str, n: usize, m: [f64; 3], note: String| {
        println!(
            "{name:<36}{n:>10}{:>10.3}{:>10.3}{:>12.1}  {note}",
            m[0], m[1], m[2]
        );
    };
    for &size in &args.sizes {
        let pts = spray(size as usize);
        let n = pts.len();
        let single = AlphaParams {
            alpha: args.alpha,
            dx: 1.0,
            blocks: 1,
        };
        let (mesh, m) = timed(|| alpha_shape_3d(&pts, &single));
        let mesh = mesh?;
        let r = check_mesh(&mesh);
        row(
            "alpha-shape, 1 block, 1 thread",
            n,
            m,
            format!(
                "{} triangles, {} components, closed {}, non-manifold edges {}",
                r.triangles,
                r.components,
                r.closed(),
                r.nonmanifold_edges
            ),
        );
        let multi = AlphaParams {
            blocks: 0,
            ..single
        };
        let (pm, m) = timed(|| pool.install(|| alpha_shape_3d(&pts, &multi)));
        let pm = pm?;
        let same = pm.canonical_facets() == mesh.canonical_facets();
        let blocks = pool.install(|| sph_surface::blocks::block_count(n, 0));
        row(
            &format!("alpha-shape, ≤{blocks} slabs, {} threads", args.threads),
            n,
            m,
            {
                let r = check_mesh(&pm);
                format!(
                    "equals single block: {same}, non-manifold edges {}, vertices {}",
                    r.nonmanifold_edges, r.nonmanifold_vertices
                )
            },
        );
        // The repair alone, on the exact α-shape's facets.
        let mut facets = pool.install(|| regularized_facets(&pts, &multi))?;
        let before = nonmanifold_edges(&facets).len();
        let (rep, m) = timed(|| pool.install(|| repair(&pts, args.alpha, 1.0, &mut facets)));
        let rep = rep?;
        row(
            "  of which the repair",
            n,
            m,
            format!(
                "exact α-shape: {before} non-manifold edges; {} pinched edges and {} vertices cut, {} zero-volume shells dropped, {} pinches left",
                rep.pinched_edges, rep.pinched_vertices, rep.dropped_shells, rep.remaining
            ),
        );
        let iso_p = IsoParams {
            cell: args.cell,
            ..IsoParams::default()
        };
        let (iso, m) = timed(|| pool.install(|| iso_surface(&pts, None, &iso_p)));
        let iso = iso?;
        let ri = check_mesh(&iso);
        row(
            &format!("iso-surface, {} threads", args.threads),
            n,
            m,
            format!(
                "{} triangles, closed {}, volume/N dx³ {:.4}",
                ri.triangles,
                ri.closed(),
                ri.volume / n as f64
            ),
        );
        let mut sm = mesh.clone();
        let (res, m) = timed(|| taubin(&mut sm, &SmoothParams::default()));
        res?;
        let rs = check_mesh(&sm);
        row(
            "Taubin 10 iterations (alpha mesh)",
            n,
            m,
            format!(
                "volume change {:+.3} %",
                100.0 * (rs.volume - r.volume) / r.volume
            ),
        );
        if args.no_peers {
            continue;
        }
        let mut f = tempfile::NamedTempFile::new()?;
        {
            let mut w = std::io::BufWriter::new(f.as_file_mut());
            for p in &pts {
                for c in p {
                    w.write_all(&c.to_le_bytes())?;
                }
            }
        }
        let path = f.path().to_string_lossy().to_string();
        match python(SPLASH, &[path.clone(), args.cell.to_string()], args.threads) {
            Ok(s) => {
                let v: Vec<&str> = s.split_whitespace().collect();
                let m = [v[0].parse()?, v[1].parse()?, v[3].parse()?];
                row(
                    &format!("pysplashsurf iso, {} threads", args.threads),
                    n,
                    m,
                    format!(
                        "{} triangles; peak is above the interpreter's {} MiB total",
                        v[4], v[2]
                    ),
                );
            }
            Err(e) => println!("pysplashsurf: not measured ({e})"),
        }
        if size <= args.gudhi_max {
            match python(GUDHI, &[path, args.alpha.to_string()], 1) {
                Ok(s) => {
                    let v: Vec<&str> = s.split_whitespace().collect();
                    row(
                        "GUDHI AlphaComplex (CGAL)",
                        n,
                        [v[0].parse()?, v[1].parse()?, v[2].parse()?],
                        format!("{} simplices, peak is the whole interpreter", v[3]),
                    );
                }
                Err(e) => println!("gudhi: not measured ({e})"),
            }
        }
    }
    Ok(())
}
