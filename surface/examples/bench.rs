fn main() {
    let n: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(1e5);
    let blocks: usize = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(1);
    let r = (3.0 * n / (4.0 * std::f64::consts::PI)).cbrt();
    let pts = sph_surface::clouds::ball(r, 1.0, 0.25, 1, [0.0; 3]);
    let t = std::time::Instant::now();
    let d = sph_surface::Delaunay3::new(&pts).unwrap();
    println!(
        "n {} delaunay {:.3}s tets {}",
        pts.len(),
        t.elapsed().as_secs_f64(),
        d.num_slots()
    );
    drop(d);
    let t = std::time::Instant::now();
    let m = sph_surface::alpha_shape_3d(
        &pts,
        &sph_surface::AlphaParams {
            alpha: 1.5,
            dx: 1.0,
            blocks,
        },
    )
    .unwrap();
    println!(
        "alpha {:.3}s tris {}",
        t.elapsed().as_secs_f64(),
        m.triangles.len()
    );
}
