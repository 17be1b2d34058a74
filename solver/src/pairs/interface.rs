//! The pairs the surface-tension passes walk ([`crate::physics::surface_tension`]), gathered
//! once per step instead of each pass walking the whole fluid list and rejecting the pairs it
//! does not need (in the two-phase benchmark box ≈ 90 % of them).
//!
//! The criteria are those of the passes' own rejection tests, so walking the gathered lists
//! visits exactly the working pairs of a whole-list walk, in its order (bitwise the same sums):
//! - **cross-phase pairs** (`phase[i] != phase[j]`: fluid–fluid across an interface, and
//!   fluid–wall): the colour gradients (step 1 of the surface-tension scheme). Gathered during
//!   the pair build by [`CrossPhaseSink`], with the list order of the build;
//! - **band pairs** (both particles flagged, i.e. with a resolved colour gradient, |∇c| h > ε):
//!   the normal filter, the divergence and the curvature average (steps 2, 5, 6). The flags are
//!   known only after the colour gradients and their halo exchange, so the band is gathered
//!   then ([`InterfacePairs::gather_band`]), from the runs of the pair list
//!   ([`super::PairList::runs`]): only the runs of flagged particles are read, about the band's
//!   share of the list. The curvature average needs κ ≠ 0 on both sides, which implies the
//!   flag on both sides (an unresolved particle has κ = 0, and a ghost's flag follows from the
//!   unit normal of its source or owner, which carries its κ).
//!
//! The sink costs the build a few per cent and saves the surface-tension passes nearly half
//! their work in the two-phase benchmark box.
//!
//! Lists that were not gathered for the current pair list (a [`InterfacePairs`] fresh from
//! `Default`, or [`InterfacePairs::use_whole_list`]) make every pass walk the whole fluid list,
//! which the tests run as the slow twin.

use super::{PairList, PairSink};
use crate::math::Real;

/// Cross-phase and band pairs of the current pair list (see the module doc).
#[derive(Clone, Debug, Default)]
pub struct InterfacePairs {
    cross_phase: Vec<[u32; 2]>,
    band: Vec<[u32; 2]>,
    /// Fluid pairs the sinks have seen since [`InterfacePairs::start`].
    seen: usize,
    gathered: bool,
}

impl InterfacePairs {
    /// Forget the lists of the last step; the builds of this step hand their pairs to
    /// [`InterfacePairs::sink`].
    pub fn start(&mut self) {
        self.cross_phase.clear();
        self.band.clear();
        self.seen = 0;
        self.gathered = true;
    }

    /// Make the passes walk the whole fluid list (the slow twin).
    pub fn use_whole_list(&mut self) {
        self.gathered = false;
    }

    /// A sink for a pair build (or the boundary build appended to it) after
    /// [`InterfacePairs::start`]; `phase` of every particle the build sees.
    pub fn sink<'a>(&'a mut self, phase: &'a [u8]) -> CrossPhaseSink<'a> {
        CrossPhaseSink {
            phase,
            out: self,
            run_phase: 0,
        }
    }

    /// Append the cross-phase pairs of a slab of [`super::build_pairs_on_slabs`], which has
    /// stored `seen` fluid pairs.
    pub(super) fn append(&mut self, cross_phase: &[[u32; 2]], seen: usize) {
        self.cross_phase.extend_from_slice(cross_phase);
        self.seen += seen;
    }

    /// Panics when the lists were gathered for another pair list (a bug).
    fn check(&self, pairs: &PairList) {
        assert_eq!(
            self.seen,
            pairs.fluid.len(),
            "interface pairs gathered for another pair list"
        );
    }

    /// The fluid pairs of `pairs` whose particles have different phases (the whole list when
    /// not gathered).
    pub fn cross_phase<'a>(&'a self, pairs: &'a PairList) -> &'a [[u32; 2]] {
        if !self.gathered {
            return &pairs.fluid;
        }
        self.check(pairs);
        &self.cross_phase
    }

    /// Gather the fluid pairs of `pairs` with both particles flagged in `member` (in list
    /// order) for [`InterfacePairs::band`]; nothing to do when not gathered.
    pub fn gather_band(&mut self, pairs: &PairList, member: &[bool]) {
        if !self.gathered {
            return;
        }
        self.check(pairs);
        self.band.clear();
        for (i, run) in pairs.runs_in(0..pairs.fluid.len()) {
            if member[i] {
                self.band
                    .extend(run.iter().filter(|&&[_, j]| member[j as usize]));
            }
        }
    }

    /// The pairs of the last [`InterfacePairs::gather_band`] (the whole list when not
    /// gathered).
    pub fn band<'a>(&'a self, pairs: &'a PairList) -> &'a [[u32; 2]] {
        if !self.gathered {
            return &pairs.fluid;
        }
        self.check(pairs);
        &self.band
    }
}

/// Collects the cross-phase pairs into an [`InterfacePairs`] while the pairs are found.
pub struct CrossPhaseSink<'a> {
    phase: &'a [u8],
    out: &'a mut InterfacePairs,
    /// Phase of the current run's first particle.
    run_phase: u8,
}

impl PairSink for CrossPhaseSink<'_> {
    #[inline(always)]
    fn fluid_pair(&mut self, i: usize, j: usize, _: Real, _: bool) {
        if self.phase[j] != self.run_phase {
            self.out.cross_phase.push([i as u32, j as u32]);
        }
    }

    #[inline(always)]
    fn start_run(&mut self, i: usize) {
        self.run_phase = self.phase[i];
    }

    #[inline(always)]
    fn end_run(&mut self, _: usize, count: usize) {
        self.out.seen += count;
    }
}
