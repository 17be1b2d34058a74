//! A series survives a crash at any point of its writing. `sph-solve run` on a small case that
//! writes an output step at every solver step is killed (SIGKILL, nothing runs after it) at
//! [`TRIALS`] seeded random moments; each time the series must open in h5py (every dataset of
//! every step read) and in `h5part inspect`, hold every step the run reported before the kill
//! and only whole steps, numbered without a gap, and `sph-solve run --restart
//! DIR --from-step K --out NEW` must continue from K, the newest step it holds. [`PARAVIEW`] of
//! the killed files (one pvpython start is seconds) must open in ParaView's own H5Part reader
//! with every step, its time and its particles.
//!
//! A parallel run's manifest confirms each step as soon as every piece holds it: an
//! `mpirun -n 2` job killed right after it reported an output step restarts from that step.
//! SIGINT and SIGTERM end a two-rank run with a final output step the manifest confirms,
//! whether they reach the ranks (exit 130 / 143) or mpirun (Ctrl-C: mpirun turns it into
//! SIGTERM for the ranks and exits 1).

use std::collections::BTreeMap;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use sph_tests::{
    binary, box_case, mpirun, python, run, workspace_root, BOX_PARTICLES as PARTICLES,
};

const TRIALS: u64 = 60;
/// How many of the killed files ParaView opens.
const PARAVIEW: usize = 4;
const LIMIT: Duration = Duration::from_secs(60);

/// Deterministic kill delays (xorshift64), so a failing trial can be replayed.
struct Rng(u64);

impl Rng {
    fn below(&mut self, n: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % n
    }
}

/// Start `cmd` with its stdout going to the file `log` (not a pipe: the OpenMPI daemon a
/// singleton run starts inherits stdout, and a pipe would stay open after the run is killed).
fn spawn_logging(cmd: &mut Command, log: &Path) -> Child {
    let file = std::fs::File::create(log).unwrap();
    cmd.stdin(Stdio::null())
        .stdout(file)
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {cmd:?}: {e}"))
}

/// Wait (polling every millisecond) until `ready` holds; the child must still be running.
fn wait_until(child: &mut Child, what: &str, mut ready: impl FnMut() -> bool) {
    let start = Instant::now();
    while !ready() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before {what}"
        );
        assert!(start.elapsed() < LIMIT, "no {what} within {LIMIT:?}");
        std::thread::sleep(Duration::from_millis(1));
    }
}

fn lines(log: &Path) -> Vec<String> {
    std::fs::read_to_string(log)
        .unwrap_or_default()
        .lines()
        .map(str::to_string)
        .collect()
}

/// The index of the newest `output N` line, if any.
fn last_reported(lines: &[String]) -> Option<u64> {
    lines.iter().rev().find_map(|l| {
        l.strip_prefix("output ")?
            .split_whitespace()
            .next()?
            .parse()
            .ok()
    })
}

/// `h5part inspect FILE`: the step indices with their `TimeValue` text, in file order.
fn inspect(file: &Path) -> Vec<(u64, String)> {
    let out = run(
        "h5part inspect",
        Command::new(binary("h5part")).arg("inspect").arg(file),
        LIMIT,
    );
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .filter_map(|l| {
            let rest = l.strip_prefix("Step#")?;
            let (index, rest) = rest.split_once(' ')?;
            let time = rest.strip_prefix("TimeValue=")?.split(' ').next()?;
            Some((index.parse().ok()?, time.to_string()))
        })
        .collect()
}

/// h5py on every file at once: the sorted step indices of each, after reading every dataset of
/// every step and every file attribute.
fn h5py_steps(files: &[PathBuf]) -> BTreeMap<PathBuf, Vec<u64>> {
    let script = r##"
import h5py, sys
for path in sys.argv[1:]:
    with h5py.File(path, "r") as f:
        dict(f.attrs)
        steps = []
        for name, group in f.items():
            dict(group.attrs)
            for d in group.values():
                d[()]
            steps.append(int(name.split("#")[1]))
    print(path, *sorted(steps))
"##;
    let out = run(
        "h5py",
        Command::new(python()).arg("-c").arg(script).args(files),
        LIMIT,
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| {
            let mut words = l.split(' ');
            let path = PathBuf::from(words.next().unwrap());
            (path, words.map(|w| w.parse().unwrap()).collect())
        })
        .collect()
}

/// ParaView's H5Part reader (`scripts/check-paraview`, one pvpython for all `files`): per file,
/// each step's time and point count, in the reader's order. `None` (with the reason printed)
/// when pvpython is not installed.
fn paraview_steps(files: &[PathBuf]) -> Option<BTreeMap<PathBuf, Vec<(f64, usize)>>> {
    if Command::new("pvpython").arg("--version").output().is_err() {
        eprintln!(
            "pvpython is not installed (scripts/setup installs paraview): ParaView not checked"
        );
        return None;
    }
    let out = run(
        "scripts/check-paraview",
        Command::new(workspace_root().join("scripts/check-paraview")).args(files),
        Duration::from_secs(300),
    );
    let mut read: BTreeMap<PathBuf, Vec<(f64, usize)>> = BTreeMap::new();
    let mut current = None;
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        if let Some(rest) = line.strip_prefix("file ") {
            let (path, _) = rest.rsplit_once(": ").expect("file PATH: N steps");
            current = Some(PathBuf::from(path));
            read.insert(PathBuf::from(path), Vec::new());
        } else if let Some(rest) = line.strip_prefix("time ") {
            let (time, rest) = rest.split_once(": points=").expect("time T: points=N …");
            let points = rest.split(' ').next().unwrap().parse().unwrap();
            let file = current.as_ref().expect("a time line follows a file line");
            read.get_mut(file)
                .unwrap()
                .push((time.parse().unwrap(), points));
        }
    }
    Some(read)
}

/// A series a trial left: its path and its steps (index and `TimeValue` as `h5part inspect`
/// prints it).
type Series = (PathBuf, Vec<(u64, String)>);

/// One trial: run the case into `dir/t<trial>`, kill it, check the series with `h5part
/// inspect` and continue it with a restart. Returns the series and its steps (index and
/// `TimeValue`), or `None` when the kill came before the first step was complete.
fn kill_and_restart(trial: u64, case: &Path, dir: &Path) -> Option<Series> {
    let solve = binary("sph-solve");
    let mut rng = Rng(0x5eed_c0ff_ee00_0025 ^ (trial + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let out = dir.join(format!("t{trial}"));
    let log = dir.join(format!("t{trial}.log"));
    let mut child = spawn_logging(
        Command::new(&solve)
            .arg("run")
            .arg(case)
            .arg("--out")
            .arg(&out),
        &log,
    );
    // A quarter of the kills fall into the first step's writing (the file is created after
    // MPI's start-up, which a kill must not interrupt: OpenMPI's daemon would then hang), the
    // others after a random output step. Then a random delay within the next step or two;
    // waiting for the run's progress, not for wall time, keeps the kills inside the run on a
    // loaded machine.
    if trial.is_multiple_of(4) {
        wait_until(&mut child, "the series file", || {
            std::fs::read_dir(&out).is_ok_and(|mut d| d.next().is_some())
        });
    } else {
        let after = 1 + rng.below(12);
        wait_until(&mut child, "an output step", || {
            last_reported(&lines(&log)).is_some_and(|i| i >= after)
        });
    }
    std::thread::sleep(Duration::from_micros(rng.below(4000)));
    child.kill().unwrap();
    child.wait().unwrap();
    let reported = last_reported(&lines(&log));
    let series = out.join("box-2d.h5part");
    if !series.exists() {
        // Killed before its first step was complete: nothing under the final name.
        assert_eq!(reported, None, "trial {trial}");
        return None;
    }
    let steps = inspect(&series);
    let indices: Vec<u64> = steps.iter().map(|s| s.0).collect();
    let newest = *indices.last().expect("a series holds a step");
    assert_eq!(indices, (0..=newest).collect::<Vec<_>>(), "trial {trial}");
    // Every reported step. The progress lines are printed by a thread of their own, which
    // never holds up the time loop, so on a loaded machine the log may lag the commits by
    // more than the step being written.
    let reported = reported.unwrap_or(0);
    assert!(
        newest >= reported,
        "trial {trial}: {newest} in the file, {reported} reported"
    );
    // The restart continues from the newest step: its Step#0 is that state.
    let next = dir.join(format!("t{trial}.restart"));
    run(
        "sph-solve run --restart",
        Command::new(&solve)
            .args(["run", "--restart"])
            .arg(&out)
            .args(["--from-step", &newest.to_string(), "--steps", "1", "--out"])
            .arg(&next),
        LIMIT,
    );
    let restarted = inspect(&next.join("box-2d.h5part"));
    assert_eq!(restarted.len(), 2, "trial {trial}: {restarted:?}");
    assert_eq!(restarted[0].1, steps[newest as usize].1, "trial {trial}");
    Some((series, steps))
}

#[test]
fn a_killed_run_leaves_every_reported_step_readable_and_restartable() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("case.toml");
    std::fs::write(&case, box_case()).unwrap();
    binary("sph-solve");
    let started = Instant::now();
    // Trials run WORKERS at a time: each waits mostly on MPI's start-up, not on a core.
    const WORKERS: u64 = 3;
    let trials: Vec<(u64, Series)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..WORKERS)
            .map(|w| {
                let (case, dir) = (&case, dir.path());
                scope.spawn(move || {
                    (w..TRIALS)
                        .step_by(WORKERS as usize)
                        .filter_map(|t| kill_and_restart(t, case, dir).map(|s| (t, s)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap())
            .collect()
    });
    assert!(
        trials.len() as u64 >= TRIALS * 3 / 4,
        "only {} of {TRIALS} kills left a series",
        trials.len()
    );
    let files: Vec<PathBuf> = trials.iter().map(|t| t.1 .0.clone()).collect();
    let read = h5py_steps(&files);
    for (trial, (series, steps)) in &trials {
        let indices: Vec<u64> = steps.iter().map(|s| s.0).collect();
        assert_eq!(read.get(series), Some(&indices), "trial {trial}: h5py");
    }
    // ParaView on a few of them, spread over the trials.
    let some: Vec<&(u64, Series)> = trials
        .iter()
        .step_by((trials.len() / PARAVIEW).max(1))
        .take(PARAVIEW)
        .collect();
    let files: Vec<PathBuf> = some
        .iter()
        .map(|t| std::fs::canonicalize(&t.1 .0).unwrap())
        .collect();
    let mut paraview = "ParaView not run".to_string();
    if let Some(read) = paraview_steps(&files) {
        paraview = format!(
            "ParaView read {} steps of {} files",
            read.values().map(Vec::len).sum::<usize>(),
            read.len()
        );
        for ((trial, (_, steps)), file) in some.iter().zip(&files) {
            let got = read.get(file).map(Vec::as_slice).unwrap_or_default();
            let times: Vec<f64> = steps.iter().map(|s| s.1.parse().unwrap()).collect();
            assert!(
                got.len() == times.len()
                    && got.iter().zip(&times).all(|(&(t, points), &time)| {
                        points == PARTICLES && (t - time).abs() <= 1e-5 * time.abs()
                    }),
                "trial {trial}: ParaView read {got:?} from {}, h5part inspect {times:?}",
                file.display()
            );
        }
    }
    eprintln!(
        "{TRIALS} kills, {} with a series, in {:.1} s; {paraview}",
        trials.len(),
        started.elapsed().as_secs_f64()
    );
}

/// The steps the piece manifest of the two-rank run in `out` confirms (and the manifest's
/// text), after checking that both pieces hold each of them.
fn confirmed_steps(out: &Path) -> (Vec<u64>, String) {
    let manifest = std::fs::read_to_string(out.join("box-2d-ranks.pieces.toml")).unwrap();
    let confirmed: Vec<u64> = manifest
        .lines()
        .find_map(|l| l.strip_prefix("complete_steps = "))
        .map(|v| {
            v.trim_matches(['[', ']'])
                .split(',')
                .map(|s| s.trim().parse().unwrap())
                .collect()
        })
        .unwrap_or_default();
    for piece in ["0000", "0001"] {
        let file = out.join(format!("box-2d-ranks.piece-{piece}-of-0002.h5part"));
        let held: Vec<u64> = inspect(&file).iter().map(|s| s.0).collect();
        assert!(
            confirmed.iter().all(|s| held.contains(s)),
            "{}: {held:?}, manifest: {manifest}",
            file.display()
        );
    }
    (confirmed, manifest)
}

/// How a two-rank run of [`start_parallel`] is ended.
#[derive(Clone, Copy)]
enum Grace {
    /// mpirun's default `odls_base_sigkill_timeout` (1 s).
    Default,
    /// [`GRACE`] between mpirun's SIGCONT and its SIGTERM, and as long again to its SIGKILL,
    /// so that the ranks' stop does not hinge on their being scheduled within 1 s.
    Long,
}

/// The `odls_base_sigkill_timeout` of [`Grace::Long`].
const GRACE: Duration = Duration::from_secs(5);

/// The serial case on two ranks, one piece each, written to `dir/case.toml`.
fn parallel_case(dir: &Path) -> PathBuf {
    let case = dir.join("case.toml");
    let text = box_case().replace("box-2d", "box-2d-ranks") + "[parallel]\noutput = \"per-rank\"\n";
    std::fs::write(&case, text).unwrap();
    case
}

/// `mpirun -n 2 sph-solve run CASE --out DIR/out` in a process group of its own, as a shell's
/// job is (Open MPI starts each rank in a process group of its own, so a signal to the group
/// reaches mpirun only), its stdout in `DIR/run.log`, after it reported output step 2 (the
/// ranks are then in their time loop). Returns the job and the step it reported.
fn start_parallel(dir: &Path, session: &Path, grace: Grace) -> (Child, u64) {
    let case = parallel_case(dir);
    let mut cmd = mpirun(2, &binary("sph-solve"), session);
    if let Grace::Long = grace {
        cmd.env(
            "OMPI_MCA_odls_base_sigkill_timeout",
            GRACE.as_secs().to_string(),
        );
    }
    cmd.arg("run")
        .arg(&case)
        .arg("--out")
        .arg(dir.join("out"))
        .process_group(0);
    let log = dir.join("run.log");
    let mut child = spawn_logging(&mut cmd, &log);
    let mut reported = 0;
    wait_until(&mut child, "output step 2", || {
        reported = last_reported(&lines(&log)).unwrap_or(0);
        reported >= 2
    });
    (child, reported)
}

/// `mpirun -n 2 sph-solve run --restart OUT --from-step STEP --steps 1 --out NEXT` must
/// succeed and confirm both of its steps (the state it started from and one more).
fn restart_parallel(out: &Path, step: u64, next: &Path) {
    let session = tempfile::tempdir().unwrap();
    run(
        "mpirun sph-solve run --restart",
        mpirun(2, &binary("sph-solve"), session.path())
            .args(["run", "--restart"])
            .arg(out)
            .args(["--from-step", &step.to_string(), "--steps", "1", "--out"])
            .arg(next),
        Duration::from_secs(120),
    );
    let restarted = std::fs::read_to_string(next.join("box-2d-ranks.pieces.toml")).unwrap();
    assert!(restarted.contains("complete_steps = [0, 1]"), "{restarted}");
}

/// Wait for a signalled job to end (within [`LIMIT`]); its exit code.
fn wait_ended(child: &mut Child) -> Option<i32> {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status.code();
        }
        if start.elapsed() > LIMIT {
            let _ = child.kill();
            panic!("the signalled job did not end within {LIMIT:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The `stopped by SIGNAL after N steps: output step K …` line of a stopped run's log, and K.
fn stopped_line(log: &Path, signal: &str) -> (String, u64) {
    let all = lines(log);
    let line = all
        .iter()
        .find(|l| l.starts_with(&format!("stopped by {signal} after ")))
        .unwrap_or_else(|| panic!("no `stopped by {signal}` line in {all:?}"))
        .clone();
    let step = line
        .split_once(": output step ")
        .and_then(|(_, rest)| rest.split(' ').next()?.parse().ok())
        .unwrap_or_else(|| panic!("no output step in {line}"));
    (line, step)
}

/// SIGINT or SIGTERM to the ranks of a two-rank run (as a batch system signals a job's tasks):
/// they finish the step they are taking, write it as an output step that the piece manifest
/// confirms, say so, and the job exits 130 / 143; a restart on two ranks continues from that
/// step.
#[test]
fn a_signal_to_the_ranks_ends_a_parallel_run_with_a_final_step() {
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let dir = tempfile::tempdir().unwrap();
        let session = tempfile::tempdir().unwrap();
        let (mut child, reported) = start_parallel(dir.path(), session.path(), Grace::Default);
        // The ranks are mpirun's own children.
        let sent = Command::new("pkill")
            .args([&format!("-{signal}"), "-P", &child.id().to_string(), "-x"])
            .arg("sph-solve")
            .status()
            .unwrap();
        assert!(sent.success(), "pkill found no rank of {}", child.id());
        let status = wait_ended(&mut child);
        let log = dir.path().join("run.log");
        assert_eq!(status, Some(code), "SIG{signal}: {:?}", lines(&log));
        let (line, last) = stopped_line(&log, &format!("SIG{signal}"));
        let out = dir.path().join("out");
        let (confirmed, manifest) = confirmed_steps(&out);
        assert!(
            last > reported && confirmed.last() == Some(&last),
            "{line}: {reported} reported before the signal, manifest: {manifest}"
        );
        assert!(
            line.ends_with(&format!("--restart {} --from-step {last}", out.display())),
            "{line}"
        );
        if signal == "INT" {
            restart_parallel(&out, last, &dir.path().join("next"));
        }
    }
}

/// SIGINT to mpirun's process group (Ctrl-C in a terminal). Open MPI's mpirun forwards neither
/// SIGINT nor SIGTERM: it sends the ranks SIGCONT, SIGTERM `odls_base_sigkill_timeout` seconds
/// later and SIGKILL as long again after that, and exits 1 itself. It also stops relaying the
/// ranks' stdout at the SIGINT, so a run that prints a line every step fills the pipe within
/// that time; the ranks still end before the SIGKILL, with their newest step written and
/// confirmed in the manifest. (The `stopped by` line is then left in rank 0's queue: mpirun
/// shows what the pipe held.)
#[test]
fn ctrl_c_on_mpirun_ends_a_parallel_run_with_a_final_step() {
    let dir = tempfile::tempdir().unwrap();
    let session = tempfile::tempdir().unwrap();
    let (mut child, reported) = start_parallel(dir.path(), session.path(), Grace::Long);
    let ranks = || {
        Command::new("pgrep")
            .args(["-P", &child.id().to_string(), "-x", "sph-solve"])
            .output()
            .unwrap()
            .status
            .success()
    };
    assert!(ranks(), "no rank of mpirun {}", child.id());
    let sent = Command::new("kill")
        .args(["-INT", "--", &format!("-{}", child.id())])
        .status()
        .unwrap();
    assert!(sent.success());
    let signalled = Instant::now();
    while ranks() {
        assert!(
            signalled.elapsed() < 2 * GRACE,
            "the ranks were still running at mpirun's SIGKILL"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let ended = signalled.elapsed();
    let status = wait_ended(&mut child);
    let log = dir.path().join("run.log");
    assert_eq!(status, Some(1), "mpirun's own code: {:?}", lines(&log));
    assert!(
        ended > GRACE,
        "the ranks ended {ended:?} after the SIGINT, before mpirun's SIGTERM"
    );
    let (confirmed, manifest) = confirmed_steps(&dir.path().join("out"));
    assert!(
        confirmed.last() > Some(&reported),
        "{reported} reported before the signal, manifest: {manifest}"
    );
}

#[test]
fn a_killed_parallel_run_restarts_from_its_newest_reported_step() {
    let dir = tempfile::tempdir().unwrap();
    let session = tempfile::tempdir().unwrap();
    let (mut child, mut reported) = start_parallel(dir.path(), session.path(), Grace::Default);
    let (out, log) = (dir.path().join("out"), dir.path().join("run.log"));
    let killed = Command::new("kill")
        .args(["-KILL", "--", &format!("-{}", child.id())])
        .status()
        .unwrap();
    assert!(killed.success());
    child.wait().unwrap();
    // mpirun relays the ranks' output with a delay and loses what it holds when killed, so
    // the log shows a prefix of the reported steps. What counts: every step reported is
    // confirmed, and every confirmed step is in both pieces.
    reported = reported.max(last_reported(&lines(&log)).unwrap());
    let (confirmed, manifest) = confirmed_steps(&out);
    let newest = *confirmed.last().unwrap();
    assert!(
        newest >= reported,
        "{reported} reported, manifest: {manifest}"
    );
    restart_parallel(&out, newest, &dir.path().join("next"));
}
