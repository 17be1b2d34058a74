//! The messages of a step: migration of particles that left the sub-domain, the halo (ghost
//! copies one cut-off deep, shifted across split periodic axes) and the ghost refresh of the
//! fields the force passes read.
//!
//! Every exchange is one `MPI_Alltoall` of counts and one `MPI_Alltoallv` of `f64` records
//! (ids travel as their bit patterns, exactly). The receive order is the senders' rank order
//! and each sender's particle order, so it is the same in the halo and in its refreshes, and
//! the whole step is deterministic for a given rank count. With few ranks per job (as here) the
//! collective costs no more than neighbour messages and cannot deadlock on an asymmetric
//! neighbour set; the non-blocking overlap of the issue is not done (see BENCHMARKS-mpi.md for
//! the measured communication share).

use super::decomp::Decomposition;
use crate::cells::CellList;
use crate::grid::Grid;
use crate::math::{Real, Vector};
use crate::particles::Particles;
use mpi::datatype::{Partition, PartitionMut};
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
    /// Halo: records sent to / received from each rank.
    halo_send: Vec<Count>,
    halo_recv: Vec<Count>,
    /// Halo: index of the first received ghost (the owned count when the halo was made).
    halo_base: usize,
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

/// Halo exchange after the compaction: every owned particle within one cut-off (open) of
/// another rank's sub-domain, shifted by ±L across split periodic axes, is appended there as a
/// ghost with its halo cell. Remote ghosts are their own `ghost_source`, so the local periodic
/// images made afterwards copy them and [`Particles::update_ghosts`] leaves them alone.
#[allow(clippy::too_many_arguments)]
pub(crate) fn halo<const D: usize>(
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
) -> f64 {
    let size = decomp.size();
    b.halo_dest.resize_with(size, Vec::new);
    for d in &mut b.halo_dest {
        d.clear();
    }
    let (lo, hi) = decomp.sub_box(rank);
    // Shift choices per axis: ±L only across split periodic axes.
    let shifts: [&[i32]; D] = std::array::from_fn(|d| {
        if periodic[d] && decomp.dims[d] > 1 {
            &[0, -1, 1][..]
        } else {
            &[0][..]
        }
    });
    let mut cand: [Vec<usize>; D] = std::array::from_fn(|_| Vec::new());
    for i in 0..parts.n_real {
        let x = parts.pos[i];
        let near =
            (0..D).any(|d| decomp.dims[d] > 1 && (x[d] - lo[d] < cutoff || hi[d] - x[d] < cutoff));
        if !near {
            continue;
        }
        let combos: usize = shifts.iter().map(|s| s.len()).product();
        for k in 0..combos {
            let mut rest = k;
            let mut s = [0i32; D];
            for d in 0..D {
                s[d] = shifts[d][rest % shifts[d].len()];
                rest /= shifts[d].len();
            }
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
    b.dest.resize_with(size, Vec::new);
    b.halo_idx.clear();
    b.halo_send.clear();
    for (r, list) in b.halo_dest.iter().enumerate() {
        let out = &mut b.dest[r];
        out.clear();
        for &(i, y) in list {
            let i = i as usize;
            b.halo_idx.push(i as u32);
            out.extend_from_slice(&y[..D]);
            out.extend_from_slice(&parts.vel[i]);
            out.push(parts.mass[i]);
            out.push(parts.phase[i] as Real);
            out.push(f64::from_bits(parts.particle_id[i]));
        }
        b.halo_send.push(list.len() as Count);
    }
    flatten(b);
    let seconds = all_to_all(world, b, false);
    let rec = 2 * D + 3;
    b.halo_base = parts.n_real;
    b.halo_recv.clear();
    b.halo_recv
        .extend(b.recv_counts.iter().map(|&c| c / rec as Count));
    for r in b.recv.chunks_exact(rec) {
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
    seconds
}

/// Refresh σ, ρ, p and v of the remote ghosts from their owners (the second halo exchange).
pub(crate) fn refresh<const D: usize>(
    world: &SimpleCommunicator,
    parts: &mut Particles<D>,
    b: &mut Buffers,
) -> f64 {
    let rec = 3 + D;
    b.send.clear();
    for &i in &b.halo_idx {
        let i = i as usize;
        b.send.push(parts.sigma[i]);
        b.send.push(parts.rho[i]);
        b.send.push(parts.p[i]);
        b.send.extend_from_slice(&parts.vel[i]);
    }
    b.send_counts.clear();
    b.send_counts
        .extend(b.halo_send.iter().map(|&c| c * rec as Count));
    b.recv_counts.clear();
    b.recv_counts
        .extend(b.halo_recv.iter().map(|&c| c * rec as Count));
    let seconds = all_to_all(world, b, true);
    let base = parts.n_real;
    for (k, r) in b.recv.chunks_exact(rec).enumerate() {
        let g = base + k;
        parts.sigma[g] = r[0];
        parts.rho[g] = r[1];
        parts.p[g] = r[2];
        parts.vel[g] = std::array::from_fn(|d| r[3 + d]);
    }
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
    b.send_counts.clear();
    b.send_counts
        .extend(b.halo_send.iter().map(|&c| c * D as Count));
    b.recv_counts.clear();
    b.recv_counts
        .extend(b.halo_recv.iter().map(|&c| c * D as Count));
    let seconds = all_to_all(world, b, true);
    let base = b.halo_base;
    for (k, r) in b.recv.chunks_exact(D).enumerate() {
        v[base + k] = std::array::from_fn(|d| r[d]);
    }
    seconds
}
