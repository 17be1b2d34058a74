//! The output of a parallel run: one H5Part piece per rank or per node, and a manifest
//! `<case>.pieces.toml` that lists the pieces and the output steps complete in all of them.
//!
//! Each piece is an ordinary growing series (`sph-h5part` moves a step to its final name only
//! when it is complete), and rank 0 adds a step to the manifest only after every piece has
//! committed it, so a step counts only when all pieces are complete; a restart refuses any
//! other. `h5part merge OUT <pieces in manifest order>` reconstructs one file (pieces
//! concatenate in rank order, so per-rank and per-node output merge to the same file). A
//! single piece is named like a serial run's series (`<case>.h5part`).

use crate::case::parallel::OutputSplit;
use crate::case::Case;
use crate::io::fields::real_fields;
use crate::io::output::{open_series_at, write_step};
use crate::io::IoError;
use crate::math::{Real, Vector};
use crate::particles::{Particles, PhaseTable};
use mpi::datatype::PartitionMut;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use mpi::Count;
use serde::{Deserialize, Serialize};
use sph_h5part::{schema, Reader, Writer};
use std::path::{Path, PathBuf};

/// The manifest of a parallel run's output.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Piece file names (in the manifest's directory), in merge order.
    pub pieces: Vec<String>,
    /// `per-rank` or `per-node`.
    pub split: String,
    /// Ranks of the run that wrote the pieces.
    pub ranks: u64,
    /// Output steps every piece holds.
    pub complete_steps: Vec<u64>,
}

pub fn manifest_path(dir: &Path, case_name: &str) -> PathBuf {
    dir.join(format!("{case_name}.pieces.toml"))
}

/// File name of piece `k` of `count`.
pub fn piece_name(case_name: &str, k: usize, count: usize) -> String {
    if count == 1 {
        format!("{case_name}.h5part")
    } else {
        format!("{case_name}.piece-{k:04}-of-{count:04}.h5part")
    }
}

fn split_name(s: OutputSplit) -> &'static str {
    match s {
        OutputSplit::PerRank => "per-rank",
        OutputSplit::PerNode => "per-node",
    }
}

fn io_err(path: &Path, problem: impl Into<String>) -> IoError {
    IoError::Restart {
        path: path.to_path_buf(),
        problem: problem.into(),
    }
}

/// Read the manifest at `path`.
pub fn read_manifest(path: &Path) -> Result<Manifest, IoError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| io_err(path, format!("cannot read: {e}")))?;
    toml::from_str(&text).map_err(|e| io_err(path, format!("not a piece manifest: {e}")))
}

pub(crate) fn write_manifest(path: &Path, m: &Manifest) -> Result<(), IoError> {
    let text = toml::to_string(m).map_err(|e| io_err(path, format!("cannot encode: {e}")))?;
    let tmp = path.with_extension("toml.tmp");
    std::fs::write(&tmp, text)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| io_err(path, format!("cannot write: {e}")))
}

/// The `*.pieces.toml` in `dir`, if any.
pub fn find_manifest(dir: &Path) -> Result<Option<PathBuf>, IoError> {
    let entries = std::fs::read_dir(dir).map_err(|e| io_err(dir, format!("cannot list: {e}")))?;
    let mut found: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.to_string_lossy().ends_with(".pieces.toml"))
        .collect();
    found.sort();
    match found.len() {
        0 => Ok(None),
        1 => Ok(found.pop()),
        _ => Err(io_err(
            dir,
            format!("several piece manifests: {}", sph_cli::path_list(&found)),
        )),
    }
}

/// Where this rank's particles go when a step is written.
enum Role {
    /// This rank writes its own piece or its node's piece.
    Writer(Writer),
    /// This rank sends its particles to its node's writer.
    Sender,
}

/// The piece writer of one rank.
pub struct PieceWriter {
    role: Role,
    /// Ranks of this node (per-node output), the writer is node rank 0.
    node: Option<SimpleCommunicator>,
    /// Rank 0: the manifest and where it lives.
    manifest: Option<(PathBuf, Manifest)>,
}

/// Per-particle record sent to the node writer: pos, vel, acc (D each), mass, rho, p, phase, id.
fn record_len<const D: usize>() -> usize {
    3 * D + 5
}

impl PieceWriter {
    /// Open the pieces of a run in `dir` (a collective call). `fresh`: remove the old pieces and
    /// manifest of the case there first; otherwise continue the existing pieces after step
    /// `keep_up_to` (they must have been written with the same rank count and split).
    pub fn open(
        world: &SimpleCommunicator,
        dir: &Path,
        case: &Case,
        phases: &PhaseTable,
        fresh: bool,
        keep_up_to: u64,
    ) -> Result<PieceWriter, IoError> {
        let rank = world.rank() as usize;
        let size = world.size() as usize;
        let split = case.parallel.output;
        let node = match split {
            OutputSplit::PerNode => Some(world.split_shared(rank as i32)),
            OutputSplit::PerRank => None,
        };
        let is_writer = node.as_ref().is_none_or(|n| n.rank() == 0);
        // Piece index: the number of writers on lower ranks.
        let mut flags = vec![0u64; size];
        world.all_gather_into(&(is_writer as u64), &mut flags[..]);
        let count = flags.iter().sum::<u64>() as usize;
        let k = flags[..rank].iter().sum::<u64>() as usize;
        let names: Vec<String> = (0..count)
            .map(|k| piece_name(&case.name, k, count))
            .collect();
        let mpath = manifest_path(dir, &case.name);
        let mut status = 0u64;
        let mut manifest = None;
        if rank == 0 {
            let prepared = if fresh {
                prepare_fresh(dir, &case.name).map(|_| Manifest {
                    pieces: names.clone(),
                    split: split_name(split).into(),
                    ranks: size as u64,
                    complete_steps: Vec::new(),
                })
            } else {
                continue_manifest(&mpath, &names, split, size, keep_up_to)
            };
            match prepared.and_then(|m| write_manifest(&mpath, &m).map(|_| m)) {
                Ok(m) => manifest = Some((mpath.clone(), m)),
                Err(e) => {
                    status = 1;
                    world.process_at_rank(0).broadcast_into(&mut status);
                    return Err(e);
                }
            }
        }
        world.process_at_rank(0).broadcast_into(&mut status);
        if status != 0 {
            return Err(io_err(dir, "rank 0 could not prepare the output pieces"));
        }
        let role = if is_writer {
            let path = dir.join(&names[k]);
            let mut w = open_series_at(&path, case, phases)?;
            if !fresh {
                w.remove_steps_after(keep_up_to)?;
            }
            Role::Writer(w)
        } else {
            Role::Sender
        };
        Ok(PieceWriter {
            role,
            node,
            manifest,
        })
    }

    /// Write the owned particles of every rank as output step `index` (a collective call), with
    /// the step attributes `extra` (the same on every rank: global figures).
    #[allow(clippy::too_many_arguments)]
    pub fn write<const D: usize>(
        &mut self,
        world: &SimpleCommunicator,
        index: u64,
        time: Real,
        solver_step: u64,
        parts: &Particles<D>,
        phases: &PhaseTable,
        extra: &[(&str, sph_h5part::AttrValue)],
    ) -> Result<(), IoError> {
        match (&mut self.role, &self.node) {
            (Role::Writer(w), None) => {
                write_step(w, index, time, solver_step, parts, phases, extra)?
            }
            (role, Some(node)) => {
                let n = parts.n_real;
                let rec = record_len::<D>();
                let mut send = Vec::with_capacity(n * rec);
                for i in 0..n {
                    send.extend_from_slice(&parts.pos[i]);
                    send.extend_from_slice(&parts.vel[i]);
                    send.extend_from_slice(&parts.acc[i]);
                    send.push(parts.mass[i]);
                    send.push(parts.rho[i]);
                    send.push(parts.p[i]);
                    send.push(parts.phase[i] as Real);
                    send.push(f64::from_bits(parts.particle_id[i]));
                }
                let root = node.process_at_rank(0);
                match role {
                    Role::Writer(w) => {
                        let mut counts = vec![0 as Count; node.size() as usize];
                        root.gather_into_root(&(send.len() as Count), &mut counts[..]);
                        let mut displs = Vec::with_capacity(counts.len());
                        let mut acc = 0;
                        for &c in &counts {
                            displs.push(acc);
                            acc += c;
                        }
                        let mut all = vec![0.0; acc as usize];
                        {
                            let mut part =
                                PartitionMut::new(&mut all[..], &counts[..], &displs[..]);
                            root.gather_varcount_into_root(&send[..], &mut part);
                        }
                        let gathered = unpack::<D>(&all);
                        write_step(w, index, time, solver_step, &gathered, phases, extra)?;
                    }
                    Role::Sender => {
                        root.gather_into(&(send.len() as Count));
                        root.gather_varcount_into(&send[..]);
                    }
                }
            }
            (Role::Sender, None) => unreachable!("per-rank output makes every rank a writer"),
        }
        // Confirmed at once, not at the next output: a run that dies before its next output
        // can be restarted from this step.
        self.confirm(world, index)
    }

    /// Record step `index` in the manifest once every piece has committed it (a collective
    /// call: every rank arrives here only after its own writer's commit).
    fn confirm(&mut self, world: &SimpleCommunicator, index: u64) -> Result<(), IoError> {
        let mut all = 0u64;
        world.all_reduce_into(&1u64, &mut all, mpi::collective::SystemOperation::sum());
        if let Some((path, m)) = &mut self.manifest {
            m.complete_steps.retain(|&s| s < index);
            m.complete_steps.push(index);
            write_manifest(path, m)?;
        }
        Ok(())
    }

    /// Close this rank's piece (every step in it is already confirmed).
    pub fn finish(self) -> Result<(), IoError> {
        match self.role {
            Role::Writer(w) => Ok(w.finish()?),
            Role::Sender => Ok(()),
        }
    }
}

fn unpack<const D: usize>(all: &[Real]) -> Particles<D> {
    let mut p = Particles::<D>::default();
    for r in all.chunks_exact(record_len::<D>()) {
        let v = |k: usize| -> Vector<D> { std::array::from_fn(|d| r[k * D + d]) };
        p.push(
            v(0),
            v(1),
            r[3 * D],
            r[3 * D + 3] as u8,
            r[3 * D + 4].to_bits(),
        );
        let i = p.n_real - 1;
        p.acc[i] = v(2);
        p.rho[i] = r[3 * D + 1];
        p.p[i] = r[3 * D + 2];
    }
    p
}

/// The output of case `case_name` in `dir`: its series, pieces and manifest (none when `dir`
/// does not exist).
pub fn old_output(dir: &Path, case_name: &str) -> Result<Vec<PathBuf>, IoError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(io_err(dir, format!("cannot list: {e}"))),
    };
    let series = format!("{case_name}.h5part");
    let piece = format!("{case_name}.piece-");
    let manifest = format!("{case_name}.pieces.toml");
    let mut found: Vec<PathBuf> = entries
        .filter_map(|e| e.ok())
        .filter(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name == series
                || name == manifest
                || (name.starts_with(&piece) && name.ends_with(".h5part"))
        })
        .map(|e| e.path())
        .collect();
    found.sort();
    Ok(found)
}

/// Remove the series, pieces and manifest of `case_name` in `dir` (a fresh run replaces them).
pub(crate) fn prepare_fresh(dir: &Path, case_name: &str) -> Result<(), IoError> {
    std::fs::create_dir_all(dir).map_err(|source| IoError::Directory {
        path: dir.to_path_buf(),
        source,
    })?;
    for path in old_output(dir, case_name)? {
        sph_h5part::remove_series(&path)
            .map_err(|err| io_err(&path, format!("cannot remove the old output: {err}")))?;
    }
    Ok(())
}

fn continue_manifest(
    path: &Path,
    names: &[String],
    split: OutputSplit,
    size: usize,
    keep_up_to: u64,
) -> Result<Manifest, IoError> {
    let mut m = read_manifest(path)?;
    if m.pieces != names || m.split != split_name(split) || m.ranks != size as u64 {
        return Err(io_err(
            path,
            format!(
                "written by {} ranks as {} pieces ({}); this run has {size} ranks and {} pieces ({}): restart into a new directory with --out",
                m.ranks,
                m.pieces.len(),
                m.split,
                names.len(),
                split_name(split)
            ),
        ));
    }
    m.complete_steps.retain(|&s| s <= keep_up_to);
    Ok(m)
}

/// The piece files of the run in `dir` and the output steps complete in all of them: from the
/// manifest, or the single series of a serial run.
pub fn stored_pieces(dir: &Path) -> Result<(Vec<PathBuf>, Option<Vec<u64>>), IoError> {
    match find_manifest(dir)? {
        Some(m) => {
            let man = read_manifest(&m)?;
            Ok((
                man.pieces.iter().map(|p| dir.join(p)).collect(),
                Some(man.complete_steps),
            ))
        }
        None => Ok((vec![crate::io::restart::find_series(dir)?], None)),
    }
}

/// Rows `[rank·N/size, (rank+1)·N/size)` of output step `index` over the concatenated pieces
/// (every field the restart needs), so the ranks together read each particle once.
pub fn read_share<const D: usize>(
    files: &[PathBuf],
    index: u64,
    rank: usize,
    size: usize,
) -> Result<(Particles<D>, Real, u64), IoError> {
    let readers = files
        .iter()
        .map(Reader::open)
        .collect::<Result<Vec<_>, _>>()?;
    let mut steps = Vec::new();
    for r in &readers {
        if !r.steps()?.contains(&index) {
            return Err(io_err(
                r.path(),
                format!(
                    "no output step {index} (steps: {})",
                    sph_h5part::steps::list(&r.steps()?)
                ),
            ));
        }
        steps.push(r.step(index)?);
    }
    let lens = steps
        .iter()
        .map(|s| s.len())
        .collect::<Result<Vec<_>, _>>()?;
    let total: usize = lens.iter().sum();
    let (a, b) = (rank * total / size, (rank + 1) * total / size);
    let mut p = Particles::<D>::default();
    let mut offset = 0;
    for (s, &len) in steps.iter().zip(&lens) {
        let lo = a.max(offset);
        let hi = b.min(offset + len);
        if lo < hi {
            let range = lo - offset..hi - offset;
            let phase: Vec<u8> = s.read_range(schema::PHASE, range.clone())?;
            let id: Vec<u64> = s.read_range(schema::ID, range.clone())?;
            let base = p.n_real;
            for (ph, id) in phase.iter().zip(&id) {
                p.push([0.0; D], [0.0; D], 0.0, *ph, *id);
            }
            for f in real_fields::<D>() {
                let col: Vec<Real> = s.read_range(f.column.name, range.clone())?;
                for (k, &v) in col.iter().enumerate() {
                    if !v.is_finite() {
                        return Err(io_err(
                            &files[0],
                            format!("step {index}, dataset {}: non-finite value", f.column.name),
                        ));
                    }
                    (f.set)(&mut p, base + k, v);
                }
            }
        }
        offset += len;
    }
    let time = steps[0].time()?;
    let solver_step = steps[0]
        .solver_step()?
        .ok_or_else(|| io_err(&files[0], format!("step {index} has no Step attribute")))?;
    Ok((p, time, solver_step))
}
