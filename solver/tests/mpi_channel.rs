//! Inlets and outlets across ranks: the channel sample (`samples/channel-inlet-outlet-2d.toml`)
//! under `mpirun -n 1/2/4 --oversubscribe` for 300 steps, long enough that buffer particles
//! cross the inlet face and spawn new ones and particles leave through the outlet. The states
//! match the serial run particle by particle (matched by id, so the spawned particles must get
//! the same ids on every rank count; 1e-9 relative to each field's largest magnitude, the bar of
//! issue 5), the step attributes carry the in/out counts and masses summed over the ranks (equal
//! for every rank count), and mass(t) = mass(0) + in − out holds to round-off in every run.

use sph_h5part::Reader;
use sph_solver::particles::WALL_PHASE;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_sph-solve");
const SAMPLE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../samples/channel-inlet-outlet-2d.toml"
);
const STEPS: &str = "300";

fn mpirun(n: usize, case: &Path, out: &Path) {
    let start = Instant::now();
    let mut child = Command::new("mpirun")
        .args(["-n", &n.to_string(), "--oversubscribe", BIN, "run"])
        .arg(case)
        .arg("--out")
        .arg(out)
        .args(["--steps", STEPS])
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("mpirun (OpenMPI) must be installed: scripts/setup installs it");
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(180) {
            child.kill().unwrap();
            panic!("mpirun -n {n} did not end within 180 s (a hang)");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let o = child.wait_with_output().unwrap();
    assert!(
        o.status.success(),
        "mpirun -n {n} failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The `.h5part` files of an output directory (one series or the pieces of a parallel run).
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "h5part"))
        .collect();
    v.sort();
    v
}

const FIELDS: [&str; 6] = ["x", "y", "vx", "vy", "p", "m"];

/// Output step `index` over all files, sorted by id, and its flow attributes
/// (in count, out count, in mass, out mass), which every piece must carry alike.
struct State {
    ids: Vec<u64>,
    phase: Vec<u8>,
    fields: Vec<Vec<f64>>,
    flow: (u64, u64, f64, f64),
}

fn state(dir: &Path, index: u64) -> State {
    let (mut ids, mut phase, mut fields) = (Vec::new(), Vec::new(), vec![Vec::new(); 6]);
    let mut flow = None;
    for p in files(dir) {
        let r = Reader::open(&p).unwrap();
        let s = r.step(index).unwrap();
        ids.extend(s.read::<u64>("id").unwrap());
        phase.extend(s.read::<u8>("phase").unwrap());
        for (f, name) in fields.iter_mut().zip(FIELDS) {
            f.extend(s.read::<f64>(name).unwrap());
        }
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
    let mut order: Vec<usize> = (0..ids.len()).collect();
    order.sort_by_key(|&i| ids[i]);
    State {
        ids: order.iter().map(|&i| ids[i]).collect(),
        phase: order.iter().map(|&i| phase[i]).collect(),
        fields: fields
            .iter()
            .map(|f| order.iter().map(|&i| f[i]).collect())
            .collect(),
        flow: flow.unwrap(),
    }
}

/// Fluid mass outside the inlet buffer box `lo..hi` (what in − out balances).
fn domain_mass(s: &State, lo: [f64; 2], hi: [f64; 2]) -> f64 {
    (0..s.ids.len())
        .filter(|&i| s.phase[i] != WALL_PHASE)
        .filter(|&i| {
            let (x, y) = (s.fields[0][i], s.fields[1][i]);
            !(x >= lo[0] && x <= hi[0] && y >= lo[1] && y <= hi[1])
        })
        .map(|i| s.fields[5][i])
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
    let case_path = dir.path().join("channel.toml");
    std::fs::write(&case_path, &text).unwrap();
    let out = |n: usize| dir.path().join(format!("n{n}"));
    for n in [1, 2, 4] {
        mpirun(n, &case_path, &out(n));
    }
    let serial = state(&out(1), 1);
    let (inflow, outflow, _, _) = serial.flow;
    assert!(
        inflow > 0 && outflow > 0,
        "{STEPS} steps must see particles enter and leave ({inflow} in, {outflow} out)"
    );
    for n in [1, 2, 4] {
        let s0 = state(&out(n), 0);
        let s = state(&out(n), 1);
        let (_, _, m_in, m_out) = s.flow;
        let m0 = domain_mass(&s0, lo, hi);
        let m = domain_mass(&s, lo, hi);
        assert!(
            (m - (m0 + m_in - m_out)).abs() <= 1e-12 * m0,
            "{n} ranks: mass {m} vs mass(0) + in − out = {}",
            m0 + m_in - m_out
        );
        println!(
            "{n} ranks: {} in, {} out, |mass − (mass(0) + in − out)| / mass(0) = {:e}",
            s.flow.0,
            s.flow.1,
            (m - (m0 + m_in - m_out)).abs() / m0
        );
        if n == 1 {
            continue;
        }
        assert_eq!(s.flow.0, inflow, "{n} ranks: in count");
        assert_eq!(s.flow.1, outflow, "{n} ranks: out count");
        assert_eq!(
            s.ids, serial.ids,
            "{n} ranks: different particle sets (ids)"
        );
        assert_eq!(s.phase, serial.phase, "{n} ranks: different phases");
        for (k, name) in FIELDS.iter().enumerate() {
            let group = match k {
                0 | 1 => 0..2,
                2 | 3 => 2..4,
                _ => k..k + 1,
            };
            let scale = serial.fields[group]
                .iter()
                .flatten()
                .fold(0.0f64, |a, v| a.max(v.abs()));
            let diff = s.fields[k]
                .iter()
                .zip(&serial.fields[k])
                .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
            println!("{n} ranks: {name} max |Δ| / scale = {:e}", diff / scale);
            assert!(
                diff <= 1e-9 * scale,
                "{n} ranks: field {name} differs by {diff:e} (scale {scale:e})"
            );
        }
    }
}
