//! The messages of failed commands, as the README documents them: one line on stderr,
//! `COMMAND: error: …`, naming the file, the step, the dataset or the flag and what was
//! expected, without Rust's debug text; exit 1 for bad input, 2 for bad usage. One test per
//! class of message, each over every command it concerns (`sph_cli::check::failure`).

use std::path::{Path, PathBuf};
use std::process::Command;

use sph_cli::check::{failure, run_ok};
use sph_tests::{binary, box_case, python};

/// The files the tests feed the commands: a series of steps 0:2 written by `sph-solve run`
/// (in `dir/run`, as a restart reads it), the same with `x` removed from `Step#1`, a file that
/// is not HDF5, and a missing one.
struct Files {
    dir: tempfile::TempDir,
    good: PathBuf,
    no_x: PathBuf,
    not_hdf5: PathBuf,
    missing: PathBuf,
}

fn files() -> Files {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("case.toml");
    std::fs::write(&case, box_case()).unwrap();
    run_ok(
        Command::new(binary("sph-solve"))
            .arg("run")
            .arg(&case)
            .args(["--steps", "2", "--out"])
            .arg(dir.path().join("run")),
    );
    let good = dir.path().join("run/box-2d.h5part");
    // A whole file of the series' steps (a series' index alone names step files beside it).
    let no_x = dir.path().join("no-x.h5part");
    run_ok(
        Command::new(binary("h5part"))
            .arg("merge")
            .arg(&no_x)
            .arg(&good),
    );
    run_ok(
        Command::new(python())
            .args([
                "-c",
                "import h5py, sys\nwith h5py.File(sys.argv[1], 'a') as f: del f['Step#1/x']",
            ])
            .arg(&no_x),
    );
    let not_hdf5 = dir.path().join("notes.h5part");
    std::fs::write(&not_hdf5, "dx = 0.04\n").unwrap();
    let missing = dir.path().join("missing.h5part");
    Files {
        good,
        no_x,
        not_hdf5,
        missing,
        dir,
    }
}

fn text(path: &Path) -> String {
    path.display().to_string()
}

/// `PROGRAM SUBCOMMAND` on `input` with the arguments it requires, its outputs in `out`.
fn command(program: &str, sub: &str, input: &Path, out: &Path) -> Command {
    let mut cmd = Command::new(binary(program));
    cmd.arg(sub);
    match sub {
        "merge" => cmd.arg(out.join("m.h5part")).arg(input),
        "alpha" => cmd
            .arg(input)
            .args(["--alpha", "1.5", "-o"])
            .arg(out.join("a{step}.ply")),
        "iso" => cmd.arg(input).arg("-o").arg(out.join("i{step}.ply")),
        "droplets" => cmd
            .arg(input)
            .args(["--quiet", "-o"])
            .arg(out.join("d.csv")),
        "track" => cmd
            .arg(input)
            .args(["--quiet", "--output-dir"])
            .arg(out.join("track")),
        "record" => cmd.arg(input).arg("--output").arg(out.join("r.rrd")),
        "run" => cmd.arg(input).arg("--out").arg(out.join("o")),
        _ => cmd.arg(input),
    };
    cmd
}

/// The commands that read a series, each given `input`, with outputs in `out` (the
/// iso-surface last: it takes 3D files only).
fn readers(input: &Path, out: &Path) -> Vec<Command> {
    [
        ("sph-surface", "alpha"),
        ("sph-analysis", "droplets"),
        ("sph-analysis", "track"),
        ("sph-view", "record"),
        ("sph-surface", "iso"),
    ]
    .map(|(program, sub)| command(program, sub, input, out))
    .into()
}

/// A file that is missing or not HDF5: exit 1, the file named with the problem.
#[test]
fn a_bad_file_is_named_with_its_problem() {
    let f = files();
    for (input, problem) in [
        (&f.missing, "No such file"),
        (&f.not_hdf5, "not an HDF5 file"),
    ] {
        let mut commands = readers(input, f.dir.path());
        for sub in ["inspect", "merge"] {
            commands.push(command("h5part", sub, input, f.dir.path()));
        }
        for mut cmd in commands {
            failure(&mut cmd, 1, &[&text(input), problem]);
        }
    }
    // A case file that is not TOML, and one with a value out of range.
    let case = f.dir.path().join("bad.toml");
    for (text_of_case, names) in [
        ("dx = [\n".to_string(), ["line 1, column 7", "expected `]`"]),
        (
            box_case().replace("dx = 0.04", "dx = -0.04"),
            ["`dx`", "positive"],
        ),
    ] {
        std::fs::write(&case, text_of_case).unwrap();
        let mut run = command("sph-solve", "run", &case, f.dir.path());
        failure(&mut run, 1, &[&text(&case), names[0], names[1]]);
    }
}

/// A step selection that matches no step of the file: exit 1, the file, the selection and the
/// steps the file has.
#[test]
fn a_bad_step_is_named_with_the_steps_there_are() {
    let f = files();
    for mut cmd in readers(&f.good, f.dir.path()) {
        cmd.args(["--steps", "7"]);
        failure(&mut cmd, 1, &[&text(&f.good), "--steps 7", "0:2"]);
    }
    let run = f.dir.path().join("run");
    failure(
        Command::new(binary("sph-solve"))
            .args(["run", "--restart"])
            .arg(&run)
            .args(["--from-step", "9", "--steps", "1", "--out"])
            .arg(f.dir.path().join("next")),
        1,
        &[&text(&f.good), "step 9", "0:2"],
    );
    failure(
        Command::new(binary("sph-solve"))
            .arg("extrude")
            .arg(&f.good)
            .args(["--step", "9", "--depth", "0.08", "--out"])
            .arg(f.dir.path().join("slab.h5part")),
        1,
        &[&text(&f.good), "step 9", "0:2"],
    );
}

/// A step without a dataset every reader needs (`x`): exit 1, the file, the step and the
/// dataset.
#[test]
fn a_missing_dataset_is_named_with_its_file_and_step() {
    let f = files();
    let mut commands = readers(&f.no_x, f.dir.path());
    commands.pop();
    for mut cmd in commands {
        failure(&mut cmd, 1, &[&text(&f.no_x), "Step#1", "`x`"]);
    }
}

/// A flag's value out of range or not of the flag's kind, or a flag misspelt: exit 2, the flag
/// and what it takes.
#[test]
fn a_bad_flag_value_is_named_with_what_the_flag_takes() {
    let f = files();
    let cases = [
        (
            "sph-analysis",
            "droplets",
            "--slabs",
            "0",
            ["--slabs", "at least 1"],
        ),
        (
            "sph-analysis",
            "droplets",
            "--periodic",
            "q=1:2",
            ["--periodic q=1:2", "AXIS=LO:HI"],
        ),
        (
            "sph-analysis",
            "droplets",
            "--slab",
            "2",
            ["--slab", "--slabs"],
        ),
        ("sph-surface", "iso", "--cell", "nan", ["--cell", "finite"]),
        (
            "sph-surface",
            "iso",
            "--memory",
            "12Q",
            ["--memory", "K, M, G or T"],
        ),
        (
            "sph-solve",
            "run",
            "--end-time",
            "nan",
            ["--end-time", "finite"],
        ),
        (
            "sph-view",
            "record",
            "--stride",
            "0",
            ["--stride", "at least 1"],
        ),
        (
            "sph-view",
            "record",
            "--slab",
            "x:0",
            ["--slab", "AXIS:CENTER:WIDTH"],
        ),
        ("h5part", "merge", "--chunk", "0", ["--chunk", "at least 1"]),
    ];
    for (program, sub, flag, value, names) in cases {
        let mut cmd = command(program, sub, &f.good, f.dir.path());
        failure(cmd.args([flag, value]), 2, &names);
    }
}
