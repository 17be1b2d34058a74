//! A series survives a kill at any point of its writing: a writer that commits tiny steps as
//! fast as it can (so that most kills land inside a commit) is killed with SIGKILL at
//! [`TRIALS`] seeded random moments; each time the series must open, hold steps 0…N without
//! a gap, every one readable whole, N at least the last step the writer reported, and h5py
//! must read the same. One growing HDF5 file fails this in about one kill in fifty (a root
//! group that cannot be listed), which this test would see with a probability above 98 %.
//!
//! The child is this test binary itself, re-run with [`CHILD`] naming the series to write.

use std::io::{BufRead, Write};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use sph_h5part::{Reader, Writer, WriterOptions};

const CHILD: &str = "SPH_H5PART_KILLED_SERIES";
const TEST: &str = "a_killed_writer_leaves_a_valid_series";
const TRIALS: u64 = 200;
const N: usize = 16;

/// The child: commit steps until killed, printing each committed index.
fn child(path: &Path) {
    let mut w = Writer::open_series(path, WriterOptions::default()).unwrap();
    w.set_attr("dx", 0.01).unwrap();
    let mut out = std::io::stdout().lock();
    for index in 0.. {
        let mut s = w.begin_step(index, index as f64, index).unwrap();
        s.write("id", &[index; N]).unwrap();
        s.write("x", &[index as f64; N]).unwrap();
        s.commit().unwrap();
        writeln!(out, "{index}").unwrap();
        out.flush().unwrap();
    }
}

/// The step index a line of the child reports (the test harness's own text comes first, on
/// the line of the first index).
fn committed(line: &str) -> Option<u64> {
    line.split_whitespace().last()?.parse().ok()
}

#[test]
fn a_killed_writer_leaves_a_valid_series() {
    if let Some(path) = std::env::var_os(CHILD) {
        child(Path::new(&path));
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut rng = 0x6b69_6c6c_5eed_u64;
    let mut files = Vec::new();
    for trial in 0..TRIALS {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        let path = dir.path().join(format!("t{trial}.h5part"));
        let mut child = Command::new(std::env::current_exe().unwrap())
            .args(["--exact", TEST, "--nocapture", "--test-threads=1"])
            .env(CHILD, &path)
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        let mut lines = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
        // The first commit, then a random moment within the next 0.1 s (tens of commits).
        let first = lines
            .by_ref()
            .map_while(|l| l.ok())
            .find_map(|l| committed(&l));
        assert_eq!(first, Some(0), "trial {trial}");
        std::thread::sleep(Duration::from_micros(rng % 100_000));
        child.kill().unwrap();
        child.wait().unwrap();
        let reported = lines
            .map_while(|l| l.ok())
            .filter_map(|l| committed(&l))
            .last()
            .unwrap_or(0);
        let reader = Reader::open(&path).unwrap_or_else(|e| panic!("trial {trial}: {e}"));
        let steps = reader
            .steps()
            .unwrap_or_else(|e| panic!("trial {trial}: {e}"));
        let newest = *steps.last().expect("a series holds a step");
        assert_eq!(steps, (0..=newest).collect::<Vec<_>>(), "trial {trial}");
        assert!(newest >= reported, "trial {trial}: {newest} < {reported}");
        for index in steps {
            let step = reader
                .step(index)
                .unwrap_or_else(|e| panic!("trial {trial}: {e}"));
            assert_eq!(
                step.read::<u64>("id").unwrap(),
                vec![index; N],
                "trial {trial}"
            );
            assert_eq!(step.read::<f64>("x").unwrap(), vec![index as f64; N]);
        }
        files.push((path, newest));
    }
    // h5py, one process for every file.
    let python = Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python");
    let script = "import h5py, sys\n\
                  for p in sys.argv[1:]:\n\
                  \x20   f = h5py.File(p, 'r')\n\
                  \x20   n = [int(k.split('#')[1]) for k in f]\n\
                  \x20   [f[k]['x'][:] for k in f]\n\
                  \x20   print(max(n))\n";
    let out = Command::new(&python)
        .args(["-c", script])
        .args(files.iter().map(|f| &f.0))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let newest: Vec<u64> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_eq!(newest, files.iter().map(|f| f.1).collect::<Vec<_>>());
}
