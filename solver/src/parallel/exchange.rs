//! The messages of a step: migration of particles that left the sub-domain, the halo (ghost
//! copies one cut-off deep, shifted across split periodic axes) and the ghost refresh of the
//! fields the force passes read.
//!
//! Migration is one `MPI_Alltoall` of counts and one `MPI_Alltoallv` of `f64` records (a
//! particle may go to any rank; ids travel as their bit patterns, exactly). The halo and its
//! refreshes are point-to-point messages between *neighbours* only: the ranks whose sub-domain
//! (shifted across split periodic axes) lies within one cut-off — a symmetric relation, so
//! every rank knows whom to expect even when a message is empty. One message per neighbour and
//! phase carries all shifts; received ghosts are appended in ascending neighbour rank and each
//! sender's particle order, the same in the halo and in its refreshes, so a step is
//! deterministic for a given rank count.
//!
//! Two exchanges are non-blocking and overlap interior work: the halo (`halo`: the sends
//! are posted, the caller builds the pairs and density among the particles the rank has,
//! [`crate::sim`], then the ghosts are received — `MPI_Mprobe` gives each message's size — and
//! appended) and the last field refresh before the forces (`refresh_overlapped`: the forces
//! of those interior pairs run while σ, ρ, p, v of the remote ghosts fly). With
//! `parallel.overlap = false` the receives complete before the interior work instead: the same
//! arithmetic in the same order, so both give bitwise identical states. Splitting the pairs
//! into interior and boundary ones reorders the σ sums against a build over all particles at
//! once (round-off only); the forces keep the order of the pair list.

use super::decomp::Decomposition;
use crate::cells::CellList;
use crate::grid::Grid;
use crate::math::{Real, Vector};
use crate::particles::Particles;
use mpi::datatype::{Partition, PartitionMut};
use mpi::point_to_point::Message;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use mpi::Count;
use std::time::Instant;

/// Reused buffers of the exchanges.
#[derive(Default)]
pub(crate) struct Buffers {
    /// Per destination: packed records.
    dest: Vec<Vec<Real>>,
    send: Vec<Real>,
    recv: Vec<Real>,
    send_counts: Vec<Count>,
    recv_counts: Vec<Count>,
    send_displs: Vec<Count>,
    recv_displs: Vec<Count>,
    /// Halo: owned particle index of every sent record, in send order.
    halo_idx: Vec<u32>,
    /// The neighbour ranks (ascending) of the current decomposition.
    neighbours: Vec<usize>,
    /// Halo: records sent to / received from each neighbour.
    halo_send: Vec<Count>,
    halo_recv: Vec<Count>,
    /// Per neighbour: the received records.
    from: Vec<Vec<Real>>,
    /// Halo: index of the first received ghost (the owned count when the halo was made).
    pub(crate) halo_base: usize,
    /// Per destination while building the halo: (owned index, shifted position).
    halo_dest: Vec<Vec<(u32, [Real; 3])>>,
    /// Migration: owned particles sent away, dropped by the next compaction.
    pub(crate) dropped: Vec<bool>,
}

fn displs(counts: &[Count], out: &mut Vec<Count>) {
    out.clear();
    let mut acc = 0;
    for &c in counts {
        out.push(acc);
        acc += c;
    }
}

/// All-to-all of `f64` records: `b.send` split by `b.send_counts` (elements) → `b.recv`,
/// `b.recv_counts`; the counts are exchanged first unless `counts_known` (then `b.recv_counts`
/// must hold them). Returns the seconds spent.
fn all_to_all(world: &SimpleCommunicator, b: &mut Buffers, counts_known: bool) -> f64 {
    let t0 = Instant::now();
    if !counts_known {
        let size = b.send_counts.len();
        b.recv_counts.clear();
        b.recv_counts.resize(size, 0);
        world.all_to_all_into(&b.send_counts[..], &mut b.recv_counts[..]);
    }
    displs(&b.send_counts, &mut b.send_displs);
    displs(&b.recv_counts, &mut b.recv_displs);
    let total: Count = b.recv_counts.iter().sum();
    b.recv.clear();
    b.recv.resize(total as usize, 0.0);
    {
        let send = Partition::new(&b.send[..], &b.send_counts[..], &b.send_displs[..]);
        let mut recv = PartitionMut::new(&mut b.recv[..], &b.recv_counts[..], &b.recv_displs[..]);
        world.all_to_all_varcount_into(&send, &mut recv);
    }
    t0.elapsed().as_secs_f64()
}

/// Concatenate the per-destination records into `b.send` with element counts.
fn flatten(b: &mut Buffers) {
    b.send.clear();
    b.send_counts.clear();
    for d in &b.dest {
        b.send.extend_from_slice(d);
        b.send_counts.push(d.len() as Count);
    }
}

/// Send every owned particle outside this rank's sub-domain to its owner, mark it in
/// `b.dropped` (the compaction drops it in its gather, [`crate::cells::Compactor::compact_dropping`])
/// and append the particles received. Returns the seconds in MPI.
pub(crate) fn migrate<const D: usize>(
    world: &SimpleCommunicator,
    decomp: &Decomposition<D>,
    rank: usize,
    parts: &mut Particles<D>,
    b: &mut Buffers,
) -> f64 {
    parts.truncate_ghosts();
    let size = decomp.size();
    b.dest.resize_with(size, Vec::new);
    for d in &mut b.dest {
        d.clear();
    }
    let n = parts.n_real;
    b.dropped.clear();
    b.dropped.resize(n, false);
    for i in 0..n {
        let owner = decomp.owner(&parts.pos[i]);
        if owner != rank {
            b.dropped[i] = true;
            let r = &mut b.dest[owner];
            r.extend_from_slice(&parts.pos[i]);
            r.extend_from_slice(&parts.vel[i]);
            r.extend_from_slice(&parts.acc[i]);
            r.push(parts.mass[i]);
            r.push(parts.phase[i] as Real);
            r.push(f64::from_bits(parts.particle_id[i]));
        }
    }
    flatten(b);
    let seconds = all_to_all(world, b, false);
    let rec = 3 * D + 3;
    for r in b.recv.chunks_exact(rec) {
        let v = |k: usize| -> Vector<D> { std::array::from_fn(|d| r[k * D + d]) };
        parts.push(
            v(0),
            v(1),
            r[3 * D],
            r[3 * D + 1] as u8,
            r[3 * D + 2].to_bits(),
        );
        let last = parts.n_real - 1;
        parts.acc[last] = v(2);
        b.dropped.push(false);
    }
    seconds
}

/// Remove the particles marked in `b.dropped` now (before a second migration).
pub(crate) fn remove_dropped<const D: usize>(parts: &mut Particles<D>, b: &mut Buffers) {
    let mut keep = 0;
    for i in 0..parts.n_real {
        if !b.dropped[i] {
            parts.pos[keep] = parts.pos[i];
            parts.vel[keep] = parts.vel[i];
            parts.acc[keep] = parts.acc[i];
            parts.mass[keep] = parts.mass[i];
            parts.phase[keep] = parts.phase[i];
            parts.particle_id[keep] = parts.particle_id[i];
            keep += 1;
        }
    }
    parts.n_real = keep;
    parts.truncate_ghosts();
    b.dropped.clear();
}

const HALO_TAG: i32 = 11;
const REFRESH_TAG: i32 = 12;

/// Shift choices per axis: ±L only across split periodic axes.
fn shift_choices<const D: usize>(
    decomp: &Decomposition<D>,
    periodic: &[bool; D],
) -> [&'static [i32]; D] {
    std::array::from_fn(|d| {
        if periodic[d] && decomp.dims[d] > 1 {
            &[0, -1, 1][..]
        } else {
            &[0][..]
        }
    })
}

/// The shift vector of combination `k` of `shifts`.
fn shift_of<const D: usize>(shifts: &[&[i32]; D], k: usize) -> [i32; D] {
    let mut rest = k;
    std::array::from_fn(|d| {
        let s = shifts[d][rest % shifts[d].len()];
        rest /= shifts[d].len();
        s
    })
}

/// Ranks whose sub-domain, shifted by some combination of `shifts`, comes within `cutoff` of
/// this rank's (open intervals, the same test as the halo's send test; symmetric because the
/// shift choices are).
fn neighbours<const D: usize>(
    decomp: &Decomposition<D>,
    rank: usize,
    domain_length: &Vector<D>,
    periodic: &[bool; D],
    cutoff: Real,
    out: &mut Vec<usize>,
) {
    out.clear();
    let shifts = shift_choices(decomp, periodic);
    let combos: usize = shifts.iter().map(|s| s.len()).product();
    let (lo, hi) = decomp.sub_box(rank);
    for r in 0..decomp.size() {
        let (rlo, rhi) = decomp.sub_box(r);
        let near = (0..combos).any(|k| {
            let s = shift_of(&shifts, k);
            (r != rank || s.iter().any(|&v| v != 0))
                && (0..D).all(|d| {
                    let t = s[d] as Real * domain_length[d];
                    lo[d] + t < rhi[d] + cutoff && hi[d] + t > rlo[d] - cutoff
                })
        });
        if near {
            out.push(r);
        }
    }
}

/// Halo exchange after the compaction: every owned particle within one cut-off (open) of
/// another rank's sub-domain, shifted by ±L across split periodic axes, is sent there.
/// `interior(parts, cells)` runs while the messages fly (after them with `overlap = false`),
/// on the particles and cells the rank has; then the received copies are appended as ghosts
/// with their halo cells. Remote ghosts are their own `ghost_source`, so local periodic images
/// made afterwards copy them and [`Particles::update_ghosts`] leaves them alone. Returns the
/// interior's result and the seconds in MPI (posting, receiving and waiting).
#[allow(clippy::too_many_arguments)]
pub(crate) fn halo<const D: usize, R>(
    world: &SimpleCommunicator,
    decomp: &Decomposition<D>,
    rank: usize,
    domain_length: &Vector<D>,
    periodic: &[bool; D],
    cutoff: Real,
    parts: &mut Particles<D>,
    grid: &Grid<D>,
    cells: &mut CellList,
    b: &mut Buffers,
    overlap: bool,
    interior: impl FnOnce(&mut Particles<D>, &mut CellList) -> R,
) -> (R, f64) {
    let size = decomp.size();
    neighbours(
        decomp,
        rank,
        domain_length,
        periodic,
        cutoff,
        &mut b.neighbours,
    );
    b.halo_dest.resize_with(size, Vec::new);
    for d in &mut b.halo_dest {
        d.clear();
    }
    let (lo, hi) = decomp.sub_box(rank);
    let shifts = shift_choices(decomp, periodic);
    let combos: usize = shifts.iter().map(|s| s.len()).product();
    let mut cand: [Vec<usize>; D] = std::array::from_fn(|_| Vec::new());
    for i in 0..parts.n_real {
        let x = parts.pos[i];
        let near =
            (0..D).any(|d| decomp.dims[d] > 1 && (x[d] - lo[d] < cutoff || hi[d] - x[d] < cutoff));
        if !near {
            continue;
        }
        for k in 0..combos {
            let s = shift_of(&shifts, k);
            let y: Vector<D> = std::array::from_fn(|d| x[d] + s[d] as Real * domain_length[d]);
            let mut any = true;
            for d in 0..D {
                cand[d].clear();
                let cuts = &decomp.cuts[d];
                for c in 0..decomp.dims[d] {
                    if y[d] > cuts[c] - cutoff && y[d] < cuts[c + 1] + cutoff {
                        cand[d].push(c);
                    }
                }
                any &= !cand[d].is_empty();
            }
            if !any {
                continue;
            }
            let total: usize = cand.iter().map(|c| c.len()).product();
            for m in 0..total {
                let mut rest = m;
                let c: [usize; D] = std::array::from_fn(|d| {
                    let v = cand[d][rest % cand[d].len()];
                    rest /= cand[d].len();
                    v
                });
                let r = decomp.rank_of(&c);
                if r == rank && s.iter().all(|&v| v == 0) {
                    continue;
                }
                let mut y3 = [0.0; 3];
                y3[..D].copy_from_slice(&y);
                b.halo_dest[r].push((i as u32, y3));
            }
        }
    }
    let nn = b.neighbours.len();
    b.dest.resize_with(nn, Vec::new);
    b.from.resize_with(nn, Vec::new);
    b.halo_idx.clear();
    b.halo_send.clear();
    for (k, &r) in b.neighbours.iter().enumerate() {
        let out = &mut b.dest[k];
        out.clear();
        for &(i, y) in &b.halo_dest[r] {
            let i = i as usize;
            b.halo_idx.push(i as u32);
            out.extend_from_slice(&y[..D]);
            out.extend_from_slice(&parts.vel[i]);
            out.push(parts.mass[i]);
            out.push(parts.phase[i] as Real);
            out.push(f64::from_bits(parts.particle_id[i]));
        }
        b.halo_send.push(b.halo_dest[r].len() as Count);
    }
    debug_assert!((0..size).all(|r| b.halo_dest[r].is_empty() || b.neighbours.contains(&r)));
    let (dest, from, nbrs) = (&b.dest, &mut b.from, &b.neighbours);
    let mut seconds = 0.0;
    let receive_all = |from: &mut Vec<Vec<Real>>| {
        for (k, &r) in nbrs.iter().enumerate() {
            let (msg, status): (Message, _) = world
                .process_at_rank(r as i32)
                .matched_probe_with_tag(HALO_TAG);
            let buf = &mut from[k];
            buf.clear();
            buf.resize(status.count(Real::equivalent_datatype()) as usize, 0.0);
            msg.matched_receive_into(&mut buf[..]);
        }
    };
    let result = mpi::request::scope(|scope| {
        let t0 = Instant::now();
        let sends: Vec<_> = nbrs
            .iter()
            .zip(dest)
            .map(|(&r, d)| {
                world
                    .process_at_rank(r as i32)
                    .immediate_send_with_tag(scope, &d[..], HALO_TAG)
            })
            .collect();
        if !overlap {
            receive_all(from);
        }
        seconds += t0.elapsed().as_secs_f64();
        let result = interior(parts, cells);
        let t0 = Instant::now();
        if overlap {
            receive_all(from);
        }
        for s in sends {
            s.wait();
        }
        seconds += t0.elapsed().as_secs_f64();
        result
    });
    let rec = 2 * D + 3;
    b.halo_base = parts.len();
    b.halo_recv.clear();
    b.halo_recv
        .extend(b.from.iter().map(|f| (f.len() / rec) as Count));
    for r in b.from.iter().flat_map(|f| f.chunks_exact(rec)) {
        let x: Vector<D> = std::array::from_fn(|d| r[d]);
        let v: Vector<D> = std::array::from_fn(|d| r[D + d]);
        let g = parts.len();
        parts.pos.push(x);
        parts.vel.push(v);
        parts.acc.push([0.0; D]);
        parts.mass.push(r[2 * D]);
        parts.phase.push(r[2 * D + 1] as u8);
        parts.particle_id.push(r[2 * D + 2].to_bits());
        parts.sigma.push(0.0);
        parts.rho.push(0.0);
        parts.p.push(0.0);
        parts.ghost_source.push(g as u32);
        let c: [usize; D] = std::array::from_fn(|d| {
            let f = ((x[d] - grid.lo[d]) / grid.cell_size[d]).floor() + 1.0;
            (f.max(0.0) as usize).min(grid.n[d] + 1)
        });
        cells.cell_of.push(grid.linear(&c) as u32);
    }
    (result, seconds)
}

/// Exchange `rec` reals per halo record with the neighbours: `b.send` holds the records of
/// `b.halo_idx` (grouped by neighbour), `b.recv` receives those of the remote ghosts.
/// Returns the seconds spent.
fn exchange_records(world: &SimpleCommunicator, b: &mut Buffers, rec: usize) -> f64 {
    exchange_records_around(world, b, rec, true, || {})
}

/// [`exchange_records`] with `between` running once the messages are posted — after they have
/// arrived when `wait_first`, while they fly otherwise. Returns the seconds in MPI, without
/// `between`'s.
fn exchange_records_around(
    world: &SimpleCommunicator,
    b: &mut Buffers,
    rec: usize,
    wait_first: bool,
    between: impl FnOnce(),
) -> f64 {
    let t0 = Instant::now();
    let total: Count = b.halo_recv.iter().sum();
    b.recv.clear();
    b.recv.resize(total as usize * rec, 0.0);
    let mut seconds = 0.0;
    let (send, recv) = (&b.send, &mut b.recv);
    mpi::request::scope(|scope| {
        let mut requests = Vec::with_capacity(2 * b.neighbours.len());
        let mut rest = &mut recv[..];
        for (&r, &c) in b.neighbours.iter().zip(&b.halo_recv) {
            let (mine, tail) = rest.split_at_mut(c as usize * rec);
            rest = tail;
            requests.push(
                world
                    .process_at_rank(r as i32)
                    .immediate_receive_into_with_tag(scope, mine, REFRESH_TAG),
            );
        }
        let mut at = 0;
        for (&r, &c) in b.neighbours.iter().zip(&b.halo_send) {
            let n = c as usize * rec;
            requests.push(world.process_at_rank(r as i32).immediate_send_with_tag(
                scope,
                &send[at..at + n],
                REFRESH_TAG,
            ));
            at += n;
        }
        if wait_first {
            for q in requests.drain(..) {
                q.wait();
            }
        }
        seconds += t0.elapsed().as_secs_f64();
        between();
        let t0 = Instant::now();
        for q in requests {
            q.wait();
        }
        seconds += t0.elapsed().as_secs_f64();
    });
    seconds
}

const FIELD_REC: usize = 3;

fn pack_fields<const D: usize>(parts: &Particles<D>, b: &mut Buffers) {
    b.send.clear();
    for &i in &b.halo_idx {
        let i = i as usize;
        b.send.push(parts.sigma[i]);
        b.send.push(parts.rho[i]);
        b.send.push(parts.p[i]);
        b.send.extend_from_slice(&parts.vel[i]);
    }
}

fn unpack_fields<const D: usize>(parts: &mut Particles<D>, b: &Buffers) {
    let base = b.halo_base;
    for (k, r) in b.recv.chunks_exact(FIELD_REC + D).enumerate() {
        let g = base + k;
        parts.sigma[g] = r[0];
        parts.rho[g] = r[1];
        parts.p[g] = r[2];
        parts.vel[g] = std::array::from_fn(|d| r[3 + d]);
    }
}

/// Refresh σ, ρ, p and v of the remote ghosts from their owners (before the wall pass).
pub(crate) fn refresh<const D: usize>(
    world: &SimpleCommunicator,
    parts: &mut Particles<D>,
    b: &mut Buffers,
) -> f64 {
    pack_fields(parts, b);
    let seconds = exchange_records(world, b, FIELD_REC + D);
    unpack_fields(parts, b);
    seconds
}

/// [`refresh`] with `interior` running while the messages fly (after they arrived with
/// `overlap = false`), on the owned particles and their local images already refreshed; it
/// must read nothing at or after the first remote ghost, which is written when the messages
/// are in, followed by the local images of all ghosts. Returns the seconds in MPI.
pub(crate) fn refresh_overlapped<const D: usize>(
    world: &SimpleCommunicator,
    parts: &mut Particles<D>,
    b: &mut Buffers,
    overlap: bool,
    interior: impl FnOnce(&mut Particles<D>),
) -> f64 {
    pack_fields(parts, b);
    let seconds = exchange_records_around(world, b, FIELD_REC + D, !overlap, || {
        parts.update_ghosts();
        interior(parts);
    });
    unpack_fields(parts, b);
    parts.update_ghosts();
    seconds
}

/// Refresh a vector field of the remote ghosts from their owners (the interface normals of the
/// surface tension), after [`halo`] in the same step: `v` covers owned particles and ghosts.
pub(crate) fn refresh_vectors<const D: usize>(
    world: &SimpleCommunicator,
    v: &mut [Vector<D>],
    b: &mut Buffers,
) -> f64 {
    b.send.clear();
    for &i in &b.halo_idx {
        b.send.extend_from_slice(&v[i as usize]);
    }
    let seconds = exchange_records(world, b, D);
    let base = b.halo_base;
    for (k, r) in b.recv.chunks_exact(D).enumerate() {
        v[base + k] = std::array::from_fn(|d| r[d]);
    }
    seconds
}
