//! `sph-solver`: the weakly compressible multiphase SPH solver of the suite.
//!
//! Owns the case files, domain creation, the particle state (structure of arrays), neighbour
//! search, the physics of docs/physics/ and time integration, and writes its output through
//! `sph-h5part`. It does not own surface extraction, droplet analysis or visualization.
//!
//! Layers, bottom up (a module uses only those before it):
//! - [`math`] (the `Real` type and `D`-vectors, the crate's numeric seam), [`kernel`]
//!   (kernels as type parameters), [`particles`] (SoA state, phase table), [`threads`] (the
//!   shapes of parallel work on the rank's rayon pool) and [`disjoint`] (the one seam through
//!   which threads write to a shared array);
//! - [`case`]: the case file as typed specs (geometry, phases, physics keys, inlets and
//!   outlets, forcing, the `[parallel]` section) and the lattice as a stream of slabs
//!   ([`case::lattice`]); no runtime state;
//! - [`grid`], [`cells`] (cell list, compaction in cell order), [`halo`] (periodic ghosts),
//!   [`pairs`] (pair lists and their brute-force twin);
//! - [`comm`]: what a step asks of the other ranks, as a trait ([`comm::Serial`] here, the
//!   MPI [`parallel::Exchange`] above);
//! - [`physics`]: the passes of a step, one module per model (equation of state, momentum,
//!   walls, surface tension, inlets and outlets, forcing, shifting, Δt);
//! - [`sim`]: one rank's state and its step as a list of stages;
//! - [`dispatch`] (dimension × kernel, once), [`io`] (H5Part output and restart through
//!   `sph-h5part`; 2D → 3D extrusion), [`driver`] (a simulation from a case, the one time
//!   loop), [`streamed_init`] (Step#0 block by block of lattice slabs), [`parallel`] (MPI:
//!   decomposition, each rank's sub-domain of the lattice, halos, migration, output pieces,
//!   restart on any rank count, a stored step split into a run's pieces), [`cli`] (the
//!   `sph-solve` commands) and, for tests and the crates that validate and benchmark the
//!   solver, `testing` (sample cases and fixtures, the `testing` feature).
//!
//! The validation cases (`sph-validation`) and the benchmarks (`sph-bench`) are crates of their
//! own over this API.
//!
//! Entry points: [`driver::run`] and [`driver::init`] (the serial run and `sph-solve init`,
//! streamed by [`streamed_init::init_streamed`]), [`parallel::decompose::decompose`]
//! (`sph-solve decompose`), [`driver::simulation_from_case`] for a typed [`sim::Simulation`] on in-memory data (tests,
//! validation, benchmarks), [`parallel::run::run`] (what `sph-solve run` calls: the serial
//! driver on one rank, the MPI run otherwise), [`parallel::run::distributed_simulation`] (one
//! rank's share of a case, for the MPI benchmark), [`io::extrude::extrude`]
//! (`sph-solve extrude`) and [`cli::run`] (the whole command line).

pub mod case;
pub mod cells;
pub mod cli;
pub mod comm;
pub mod disjoint;
pub mod dispatch;
pub mod driver;
pub mod grid;
pub mod halo;
pub mod io;
pub mod kernel;
pub mod math;
pub mod pairs;
pub mod parallel;
pub mod particles;
pub mod physics;
pub mod sim;
pub mod streamed_init;
#[cfg(any(test, feature = "testing"))]
pub mod testing;
pub mod threads;
