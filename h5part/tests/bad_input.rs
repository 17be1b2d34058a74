//! Bad input gives one typed error naming the file (and step and dataset), never a panic.

mod common;

use std::path::Path;

use common::write_file;
use sph_h5part::{Error, Reader};

/// A raw HDF5 file with H5Part-like groups, built directly with the HDF5 library so the
/// malformed layouts our writer refuses to produce can still be tested.
fn raw_file(path: &Path, build: impl FnOnce(&hdf5::File)) {
    let file = hdf5::File::create(path).unwrap();
    build(&file);
}

fn step_with(file: &hdf5::File, name: &str) -> hdf5::Group {
    let g = file.create_group(name).unwrap();
    g.new_attr::<f64>()
        .create("TimeValue")
        .unwrap()
        .write_scalar(&0.0)
        .unwrap();
    g
}

#[test]
fn missing_file_is_named() {
    let err = Reader::open("/nonexistent/run.h5part").err().unwrap();
    assert!(matches!(err, Error::Open { .. }));
    assert!(err.to_string().contains("/nonexistent/run.h5part"), "{err}");
}

#[test]
fn a_file_that_is_not_hdf5_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("case.toml");
    std::fs::write(&path, "dx = 1e-3\n").unwrap();
    let err = Reader::open(&path).err().unwrap();
    assert!(matches!(err, Error::NotHdf5 { .. }), "{err}");
    assert!(err.to_string().contains("case.toml") && err.to_string().contains("not an HDF5 file"));
}

#[test]
fn missing_step_and_dataset_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(&dir.path().join("ok.h5part"), &[0], 10, 1, 0);
    let r = Reader::open(&path).unwrap();
    let err = r.step(4).err().unwrap();
    assert!(
        err.to_string().contains("ok.h5part") && err.to_string().contains("Step#4"),
        "{err}"
    );
    let err = r.step(0).unwrap().read::<f64>("rho").unwrap_err();
    assert!(matches!(err, Error::MissingDataset { step: 0, .. }));
    let text = err.to_string();
    assert!(
        text.contains("ok.h5part") && text.contains("Step#0") && text.contains("`rho`"),
        "{text}"
    );
}

#[test]
fn datasets_of_different_lengths_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ragged.h5part");
    raw_file(&path, |f| {
        let g = step_with(f, "Step#0");
        g.new_dataset_builder()
            .with_data(&[1.0f64, 2.0, 3.0])
            .create("x")
            .unwrap();
        g.new_dataset_builder()
            .with_data(&[1.0f64, 2.0])
            .create("y")
            .unwrap();
    });
    let err = Reader::open(&path)
        .unwrap()
        .step(0)
        .unwrap()
        .len()
        .unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, Error::LengthMismatch { .. }));
    assert!(
        text.contains("ragged.h5part") && text.contains("`x` has 3") && text.contains("`y` has 2"),
        "{text}"
    );
}

#[test]
fn unknown_element_types_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("types.h5part");
    raw_file(&path, |f| {
        let g = step_with(f, "Step#0");
        g.new_dataset_builder()
            .with_data(&[1i16, 2])
            .create("flags")
            .unwrap();
        g.new_dataset::<f64>()
            .shape((2, 2))
            .create("matrix")
            .unwrap();
    });
    let step = Reader::open(&path).unwrap().step(0).unwrap();
    let err = step.read::<f64>("flags").unwrap_err();
    assert!(matches!(err, Error::BadDataset { .. }));
    assert!(
        err.to_string().contains("`flags`") && err.to_string().contains("int16"),
        "{err}"
    );
    let err = step.read::<f64>("matrix").unwrap_err();
    assert!(
        err.to_string().contains("`matrix`") && err.to_string().contains("one dimension"),
        "{err}"
    );
}

#[test]
fn non_numeric_step_names_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("names.h5part");
    raw_file(&path, |f| {
        step_with(f, "Step#0");
        step_with(f, "Step#final");
        f.create_group("Metadata").unwrap();
    });
    let err = Reader::open(&path).unwrap().steps().unwrap_err();
    assert!(matches!(err, Error::BadStepName { .. }));
    assert!(
        err.to_string().contains("`Step#final`") && err.to_string().contains("names.h5part"),
        "{err}"
    );
}

#[test]
fn missing_time_value_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("notime.h5part");
    raw_file(&path, |f| {
        f.create_group("Step#0").unwrap();
    });
    let err = Reader::open(&path)
        .unwrap()
        .step(0)
        .unwrap()
        .time()
        .unwrap_err();
    assert!(
        err.to_string().contains("Step#0") && err.to_string().contains("`TimeValue`"),
        "{err}"
    );
}
