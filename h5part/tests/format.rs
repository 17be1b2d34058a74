//! Round trips, streaming and selection reads of the H5Part crate on real files.

mod common;

use common::{columns, noise, write_file};
use sph_h5part::{AttrValue, DType, Reader, Writer, WriterOptions};

#[test]
fn every_type_and_attribute_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("types.h5part");
    let n = 2500;
    let f32s: Vec<f32> = noise(1, n).iter().map(|&v| v as f32 - 0.5).collect();
    let f64s = noise(2, n);
    let u8s: Vec<u8> = (0..n).map(|i| (i % 251) as u8).collect();
    let u32s: Vec<u32> = (0..n)
        .map(|i| (i as u32).wrapping_mul(2_654_435_761))
        .collect();
    let u64s: Vec<u64> = (0..n).map(|i| u64::MAX - i as u64).collect();
    let i32s: Vec<i32> = (0..n).map(|i| i as i32 - 1000).collect();
    let i64s: Vec<i64> = (0..n).map(|i| i64::MIN + i as i64).collect();
    let file_attrs = vec![
        ("a_f64", AttrValue::F64(-1.25e-7)),
        ("b_u64", AttrValue::U64(u64::MAX)),
        ("c_i64", AttrValue::I64(-42)),
        ("d_str", AttrValue::Str("wendland C2 ünïcode".into())),
        ("e_f64s", AttrValue::F64s(vec![1.0, 770.0, 1.8e-5])),
        ("f_u64s", AttrValue::U64s(vec![1, 2, 3])),
        ("g_i64s", AttrValue::I64s(vec![-1, 0, 1])),
        (
            "h_strs",
            AttrValue::Strs(vec!["gas".into(), "liquid".into(), "wall".into()]),
        ),
    ];
    let options = WriterOptions {
        chunk_len: 700,
        deflate: Some(1),
        ..WriterOptions::default()
    };
    let mut w = Writer::create(&path, options).unwrap();
    for (name, value) in &file_attrs {
        w.set_attr(name, value.clone()).unwrap();
    }
    let mut s = w.begin_step(3, 0.125, 77).unwrap();
    s.set_attr("inflow", 12u64).unwrap();
    s.write("f32", &f32s).unwrap();
    s.write("f64", &f64s).unwrap();
    s.write("u8", &u8s).unwrap();
    s.write("u32", &u32s).unwrap();
    s.write("u64", &u64s).unwrap();
    s.write("i32", &i32s).unwrap();
    s.write("i64", &i64s).unwrap();
    s.commit().unwrap();
    assert!(!path.exists(), "a whole file appears only on finish");
    w.finish().unwrap();

    let r = Reader::open(&path).unwrap();
    let attrs = r.attrs().unwrap();
    let expected: Vec<(String, AttrValue)> = file_attrs
        .iter()
        .map(|(n, v)| (n.to_string(), v.clone()))
        .collect();
    assert_eq!(attrs, expected);
    assert_eq!(r.steps().unwrap(), vec![3]);
    let step = r.step(3).unwrap();
    assert_eq!(step.time().unwrap(), 0.125);
    assert_eq!(step.solver_step().unwrap(), Some(77));
    assert_eq!(step.attr_opt("inflow").unwrap(), Some(AttrValue::U64(12)));
    assert_eq!(step.len().unwrap(), n);
    assert_eq!(step.read::<f32>("f32").unwrap(), f32s);
    assert_eq!(step.read::<f64>("f64").unwrap(), f64s);
    assert_eq!(step.read::<u8>("u8").unwrap(), u8s);
    assert_eq!(step.read::<u32>("u32").unwrap(), u32s);
    assert_eq!(step.read::<u64>("u64").unwrap(), u64s);
    assert_eq!(step.read::<i32>("i32").unwrap(), i32s);
    assert_eq!(step.read::<i64>("i64").unwrap(), i64s);
    let types: Vec<(String, DType)> = step
        .datasets()
        .unwrap()
        .into_iter()
        .map(|d| (d.name, d.dtype))
        .collect();
    assert_eq!(
        types,
        vec![
            ("f32".to_string(), DType::F32),
            ("f64".into(), DType::F64),
            ("i32".into(), DType::I32),
            ("i64".into(), DType::I64),
            ("u32".into(), DType::U32),
            ("u64".into(), DType::U64),
            ("u8".into(), DType::U8),
        ]
    );
    // Reads convert numerically: an f32 column read as f64 is the exact widening.
    let widened: Vec<f64> = f32s.iter().map(|&v| f64::from(v)).collect();
    assert_eq!(step.read::<f64>("f32").unwrap(), widened);
}

#[test]
fn steps_are_listed_in_numeric_order() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(
        &dir.path().join("order.h5part"),
        &[10, 2, 9, 100, 0],
        5,
        7,
        0,
    );
    let r = Reader::open(&path).unwrap();
    assert_eq!(r.steps().unwrap(), vec![0, 2, 9, 10, 100]);
    assert_eq!(r.step(10).unwrap().time().unwrap(), 1.0);
}

#[test]
fn chunked_streaming_equals_whole_reads() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(&dir.path().join("stream.h5part"), &[0], 10_007, 3, 0);
    let step = Reader::open(&path).unwrap().step(0).unwrap();
    let whole = step.read::<f64>("x").unwrap();
    for chunk in [1, 999, 1000, 1001, 10_007, 50_000] {
        let mut streamed = Vec::new();
        let mut offsets = Vec::new();
        step.for_each_chunk::<f64>("x", chunk, |offset, piece| {
            assert!(piece.len() <= chunk);
            offsets.push(offset);
            streamed.extend_from_slice(piece);
            Ok(())
        })
        .unwrap();
        assert_eq!(streamed, whole, "chunk {chunk}");
        assert_eq!(offsets[0], 0);
        assert_eq!(offsets.len(), 10_007usize.div_ceil(chunk));
    }
    assert_eq!(
        step.read_range::<f64>("x", 17..4000).unwrap(),
        whole[17..4000]
    );
    assert!(step.read_range::<f64>("x", 17..10_008).is_err());
}

#[test]
fn masked_and_indexed_reads_equal_filtered_whole_reads() {
    let dir = tempfile::tempdir().unwrap();
    let n = 20_000;
    let path = write_file(&dir.path().join("mask.h5part"), &[0], n, 11, 500);
    // A small chunk length makes every selection span many streamed windows.
    let reader = Reader::open(&path).unwrap().with_chunk_len(777);
    let step = reader.step(0).unwrap();
    let phase = step.read::<u8>("phase").unwrap();
    let x = step.read::<f64>("x").unwrap();
    let id = step.read::<u64>("id").unwrap();
    for wanted in 0..3u8 {
        let mask: Vec<bool> = phase.iter().map(|&p| p == wanted).collect();
        let expected_x: Vec<f64> = x
            .iter()
            .zip(&mask)
            .filter(|(_, &m)| m)
            .map(|(&v, _)| v)
            .collect();
        let expected_id: Vec<u64> = id
            .iter()
            .zip(&mask)
            .filter(|(_, &m)| m)
            .map(|(&v, _)| v)
            .collect();
        assert_eq!(step.read_masked::<f64>("x", &mask).unwrap(), expected_x);
        assert_eq!(step.read_masked::<u64>("id", &mask).unwrap(), expected_id);
        let indices: Vec<usize> = (0..n).filter(|&i| mask[i]).collect();
        assert_eq!(step.read_indices::<f64>("x", &indices).unwrap(), expected_x);
    }
    // Sparse, clustered and repeated indices.
    let indices = vec![0, 0, 1, 776, 777, 778, 5000, 19_999, 19_999];
    let expected: Vec<f64> = indices.iter().map(|&i| x[i]).collect();
    assert_eq!(step.read_indices::<f64>("x", &indices).unwrap(), expected);
    assert!(step
        .read_masked::<f64>("x", &[])
        .unwrap_or_default()
        .is_empty());
    assert!(step.read_masked::<f64>("x", &vec![true; n - 1]).is_err());
    assert!(step.read_indices::<f64>("x", &[5, 3]).is_err());
    assert!(step.read_indices::<f64>("x", &[n]).is_err());
    let columns = columns(11, n, 500);
    assert_eq!(x, columns.x);
}

#[test]
fn streamed_dataset_writes_equal_whole_writes() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("streamed.h5part");
    let data = noise(5, 3001);
    let mut w = Writer::create(&path, WriterOptions::default()).unwrap();
    let mut s = w.begin_step(0, 0.0, 0).unwrap();
    let mut d = s.create_dataset::<f64>("x", data.len()).unwrap();
    for piece in data.chunks(128) {
        d.append(piece).unwrap();
    }
    d.finish().unwrap();
    s.write("y", &data).unwrap();
    s.commit().unwrap();
    w.finish().unwrap();
    let step = Reader::open(&path).unwrap().step(0).unwrap();
    assert_eq!(step.read::<f64>("x").unwrap(), data);
    assert_eq!(step.read::<f64>("y").unwrap(), data);
}

#[test]
fn series_files_hold_only_complete_steps() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("series.h5part");
    {
        let mut w = Writer::open_series(&path, WriterOptions::default()).unwrap();
        w.set_attr("dx", 0.5).unwrap();
        assert!(!path.exists(), "a series appears with its first step");
        let mut s = w.begin_step(0, 0.0, 0).unwrap();
        s.write("x", &[1.0, 2.0]).unwrap();
        s.commit().unwrap();
        assert!(path.exists());
        // A step abandoned half-written (a crash, an error) is not visible.
        let mut s = w.begin_step(1, 0.5, 5).unwrap();
        s.write("x", &[3.0, 4.0]).unwrap();
        drop(s);
        assert_eq!(Reader::open(&path).unwrap().steps().unwrap(), vec![0]);
    }
    // Re-opened for appending (a restart): continue, then drop everything after step 1.
    let mut w = Writer::open_series(&path, WriterOptions::default()).unwrap();
    for k in 1..4 {
        let mut s = w.begin_step(k, k as f64, k).unwrap();
        s.write("x", &[k as f64]).unwrap();
        s.commit().unwrap();
    }
    assert!(
        w.begin_step(2, 0.0, 0).is_err(),
        "a step is never overwritten silently"
    );
    w.remove_steps_after(1).unwrap();
    w.finish().unwrap();
    let r = Reader::open(&path).unwrap();
    assert_eq!(r.steps().unwrap(), vec![0, 1]);
    assert_eq!(r.attr("dx").unwrap(), AttrValue::F64(0.5));
    assert_eq!(r.step(1).unwrap().read::<f64>("x").unwrap(), vec![1.0]);
}

#[test]
fn a_series_is_an_index_of_step_files_and_a_reopen_removes_what_a_crash_left() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("series.h5part");
    let steps = sph_h5part::steps_dir(&path);
    let mut w = Writer::open_series(&path, WriterOptions::default()).unwrap();
    for k in 0..2 {
        let mut s = w.begin_step(k, k as f64, k).unwrap();
        s.write("x", &[k as f64]).unwrap();
        s.commit().unwrap();
    }
    w.finish().unwrap();
    let names = |d: &std::path::Path| {
        let mut n: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        n.sort();
        n
    };
    assert_eq!(names(&steps), ["step-0.h5part", "step-1.h5part"]);
    // Each step file is an H5Part file of its own.
    let alone = Reader::open(steps.join("step-1.h5part")).unwrap();
    assert_eq!(alone.steps().unwrap(), vec![1]);
    // What a kill leaves: a half-written step file, a step file the index does not name yet,
    // a half-written index.
    std::fs::write(steps.join(".step-2.h5part.tmp-1-0"), b"half").unwrap();
    std::fs::copy(steps.join("step-1.h5part"), steps.join("step-7.h5part")).unwrap();
    std::fs::write(dir.path().join(".series.h5part.tmp-1-0"), b"half").unwrap();
    let w = Writer::open_series(&path, WriterOptions::default()).unwrap();
    assert_eq!(w.steps().unwrap(), vec![0, 1]);
    assert_eq!(names(&steps), ["step-0.h5part", "step-1.h5part"]);
    assert_eq!(names(dir.path()), ["series.h5part", "series.h5part.steps"]);
    drop(w);
    sph_h5part::remove_series(&path).unwrap();
    assert!(names(dir.path()).is_empty());
}

#[test]
fn a_whole_file_continued_as_a_series_keeps_its_steps() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(&dir.path().join("piece.h5part"), &[0, 3], 50, 7, 0);
    let before = Reader::open(&path)
        .unwrap()
        .step(0)
        .unwrap()
        .read::<f64>("x")
        .unwrap();
    // `sph-solve decompose` writes whole files that a restart continues in place.
    let mut w = Writer::open_series(&path, WriterOptions::default()).unwrap();
    assert_eq!(w.steps().unwrap(), vec![0, 3]);
    w.remove_steps_after(0).unwrap();
    let mut s = w.begin_step(1, 1.0, 1).unwrap();
    s.write("x", &[1.0]).unwrap();
    s.commit().unwrap();
    w.finish().unwrap();
    let r = Reader::open(&path).unwrap();
    assert_eq!(r.steps().unwrap(), vec![0, 1]);
    assert_eq!(r.step(0).unwrap().read::<f64>("x").unwrap(), before);
    assert_eq!(r.step(1).unwrap().read::<f64>("x").unwrap(), vec![1.0]);
    let steps = sph_h5part::steps_dir(&path);
    assert!(steps.join("step-0.h5part").exists() && steps.join("step-1.h5part").exists());
}

#[test]
fn unfinished_whole_files_leave_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("never.h5part");
    {
        let mut w = Writer::create(&path, WriterOptions::default()).unwrap();
        let mut s = w.begin_step(0, 0.0, 0).unwrap();
        s.write("x", &[1.0]).unwrap();
        s.commit().unwrap();
    }
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// HDF5 stores every chunk whole: a dataset just longer than the chunk length is split into
/// even chunks, so it takes its own size and not that of two full chunks.
#[test]
fn chunks_are_evened_out_so_a_dataset_takes_its_own_size() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("even.h5part");
    let max = WriterOptions::default().chunk_len;
    let mut w = Writer::create(&path, WriterOptions::default()).unwrap();
    // (length, chunks at the chunk length), one step each: a step's datasets share a length.
    let cases = [(max + max / 8, 2), (3 * max + 1, 4), (max / 3, 1), (1, 1)];
    for (k, &(n, _)) in cases.iter().enumerate() {
        let mut s = w.begin_step(k as u64, 0.0, 0).unwrap();
        s.write("x", &noise(9, n)).unwrap();
        s.commit().unwrap();
    }
    w.finish().unwrap();
    let file = hdf5::File::open(&path).unwrap();
    for (k, &(_, chunks)) in cases.iter().enumerate() {
        let name = format!("Step#{k}/x");
        let d = file.dataset(&name).unwrap();
        let n = d.shape()[0];
        let chunk = d.chunk().unwrap()[0];
        assert!(chunk <= max, "{name}: chunk {chunk}");
        assert_eq!(n.div_ceil(chunk), chunks, "{name}: chunk {chunk} of {n}");
        let stored = d.storage_size() as usize;
        assert!(
            stored < (n + chunks) * 8,
            "{name}: {stored} bytes for {n} elements"
        );
    }
}
