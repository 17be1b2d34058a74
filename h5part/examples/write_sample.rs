//! Write a small two-phase sample series (a liquid disc falling through gas above a wall) with
//! the crate, the file `make demo` inspects until the solver's own output replaces it.

use std::f64::consts::PI;

use sph_h5part::schema::{
    self, ID, M, PHASE, PHASE_GAS, PHASE_LIQUID, PHASE_NAMES, PHASE_WALL, RHO, VX, VY, VZ, X, Y, Z,
};
use sph_h5part::{Writer, WriterOptions};

fn main() -> anyhow::Result<()> {
    let out = std::env::args()
        .nth(1)
        .ok_or_else(|| anyhow::anyhow!("usage: write_sample OUT.h5part"))?;
    let dx = 0.05;
    let n = 40;
    let mut writer = Writer::create(&out, WriterOptions::default())?;
    writer.set_attr("case", "sample-disc-2d")?;
    writer.set_attr("dimension", 2u64)?;
    writer.set_attr("dx", dx)?;
    let names: Vec<String> = PHASE_NAMES.iter().map(|n| n.to_string()).collect();
    writer.set_attr(schema::PHASE_NAMES_ATTR, names)?;
    writer.set_attr("phase_rest_density", vec![1.0, 770.0, 770.0])?;
    for k in 0..5u64 {
        let t = 0.1 * k as f64;
        let drop_y = 1.4 - 0.5 * 9.81 * t * t;
        let (mut x, mut y, mut vy, mut phase) = (vec![], vec![], vec![], vec![]);
        for i in 0..n {
            for j in 0..n {
                let (px, py) = ((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx);
                let in_drop = (px - 1.0).hypot(py - drop_y) < 0.3;
                let is_wall = j < 3;
                x.push(px);
                y.push(py);
                vy.push(if in_drop { -9.81 * t } else { 0.0 });
                phase.push(match (is_wall, in_drop) {
                    (true, _) => PHASE_WALL,
                    (false, true) => PHASE_LIQUID,
                    (false, false) => PHASE_GAS,
                });
            }
        }
        let count = x.len();
        let mut step = writer.begin_step(k, t, 100 * k)?;
        step.write(X, &x)?;
        step.write(Y, &y)?;
        step.write(Z, &vec![0.0; count])?;
        step.write(VX, &vec![0.0; count])?;
        step.write(VY, &vy)?;
        step.write(VZ, &vec![0.0; count])?;
        let rho: Vec<f64> = phase
            .iter()
            .map(|&p| if p == PHASE_GAS { 1.0 } else { 770.0 })
            .collect();
        step.write(M, &rho.iter().map(|r| r * dx * dx).collect::<Vec<_>>())?;
        step.write(RHO, &rho)?;
        step.write(PHASE, &phase)?;
        step.write(ID, &(0..count as u64).collect::<Vec<_>>())?;
        step.commit()?;
    }
    writer.finish()?;
    println!("wrote {out}: 5 steps, disc of area {:.4}", PI * 0.09);
    Ok(())
}
