//! `scripts/demo` (what `make demo` runs after its build) finds the binaries where Cargo put
//! them: under `$CARGO_TARGET_DIR` when it is set.

use std::process::Command;

#[test]
fn the_demo_looks_for_the_binaries_in_the_cargo_target_dir() {
    let root = sph_tests::workspace_root();
    let target = tempfile::tempdir().unwrap();
    let out = Command::new("bash")
        .arg(root.join("scripts/demo"))
        .current_dir(&root)
        .env("CARGO_TARGET_DIR", target.path())
        .env_remove("BIN")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    // The directory is empty, so the script stops at its first check, naming where it looked.
    assert!(!out.status.success(), "{err}");
    let expected = target.path().join("release/sph-solve");
    assert!(
        err.contains(&format!("{} is missing", expected.display())),
        "{err}"
    );
}
