//! Inlets and outlets across ranks: the channel sample (`samples/channel-inlet-outlet-2d.toml`)
//! under `mpirun -n 1/2/4 --oversubscribe` for 300 steps, long enough that buffer particles cross
//! the inlet face and spawn new ones and particles leave through the outlet. The states match the
//! serial run particle by particle (matched by id, so the spawned particles must get the same ids
//! on every rank count; 1e-9 relative to each field's largest magnitude, the bar of the MPI tests),
//! the step attributes carry the in/out counts and masses summed over the ranks (equal for every
//! rank count), and mass(t) = mass(0) + in − out holds to round-off in every run.

mod common;

use common::{assert_same, pieces, run_ok, state, State, FIELDS};
use sph_h5part::Reader;
use sph_solver::particles::WALL_PHASE;
use std::path::Path;

const SAMPLE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../samples/channel-inlet-outlet-2d.toml"
);
const STEPS: &str = "300";

/// The flow attributes of output step `index` (in count, out count, in mass, out mass), which
/// every piece must carry alike.
fn flow(dir: &Path, index: u64) -> (u64, u64, f64, f64) {
    let mut flow = None;
    for p in pieces(dir) {
        let r = Reader::open(&p).unwrap();
        let s = r.step(index).unwrap();
        let a = |n: &str| s.attr_opt(n).unwrap().unwrap_or_else(|| panic!("no {n}"));
        let here = (
            a("inflow_particles").as_u64().unwrap(),
            a("outflow_particles").as_u64().unwrap(),
            a("inflow_mass").as_f64().unwrap(),
            a("outflow_mass").as_f64().unwrap(),
        );
        assert!(
            flow.is_none_or(|f| f == here),
            "pieces disagree on the flow attributes"
        );
        flow = Some(here);
    }
    flow.unwrap()
}

/// Fluid mass outside the inlet buffer box `lo..hi` (what in − out balances).
fn domain_mass(s: &State, lo: [f64; 2], hi: [f64; 2]) -> f64 {
    let field = |name: &str| &s.fields[FIELDS.iter().position(|f| *f == name).unwrap()];
    let (x, y, m) = (field("x"), field("y"), field("m"));
    (0..s.ids.len())
        .filter(|&i| s.phase[i] != WALL_PHASE)
        .filter(|&i| !(x[i] >= lo[0] && x[i] <= hi[0] && y[i] >= lo[1] && y[i] <= hi[1]))
        .map(|i| m[i])
        .sum()
}

#[test]
fn channel_inlet_outlet_is_the_same_on_1_2_4_ranks_with_exact_mass_balance() {
    let text = std::fs::read_to_string(SAMPLE).unwrap();
    let case: toml::Value = toml::from_str(&text).unwrap();
    let corner = |k: &str| -> [f64; 2] {
        let v = case["inlet"][0][k].as_array().unwrap();
        [v[0].as_float().unwrap(), v[1].as_float().unwrap()]
    };
    let (lo, hi) = (corner("min"), corner("max"));
    let dir = tempfile::tempdir().unwrap();
    let out = |n: usize| dir.path().join(format!("n{n}"));
    for n in [1, 2, 4] {
        let o = out(n);
        run_ok(
            n,
            &[
                "run",
                SAMPLE,
                "--out",
                o.to_str().unwrap(),
                "--steps",
                STEPS,
            ],
        );
    }
    let serial = state(&out(1), 1);
    let (inflow, outflow, _, _) = flow(&out(1), 1);
    assert!(
        inflow > 0 && outflow > 0,
        "{STEPS} steps must see particles enter and leave ({inflow} in, {outflow} out)"
    );
    for n in [1, 2, 4] {
        let (n_in, n_out, m_in, m_out) = flow(&out(n), 1);
        let m0 = domain_mass(&state(&out(n), 0), lo, hi);
        let s = state(&out(n), 1);
        let m = domain_mass(&s, lo, hi);
        assert!(
            (m - (m0 + m_in - m_out)).abs() <= 1e-12 * m0,
            "{n} ranks: mass {m} vs mass(0) + in − out = {}",
            m0 + m_in - m_out
        );
        println!(
            "{n} ranks: {n_in} in, {n_out} out, |mass − (mass(0) + in − out)| / mass(0) = {:e}",
            (m - (m0 + m_in - m_out)).abs() / m0
        );
        if n == 1 {
            continue;
        }
        assert_eq!((n_in, n_out), (inflow, outflow), "{n} ranks: in/out counts");
        assert_same(&serial, &s, &format!("{n} ranks vs serial"));
    }
}
