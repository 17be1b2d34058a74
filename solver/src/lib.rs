//! `sph-solver`: the weakly compressible multiphase SPH solver of the suite.
//!
//! Owns the case files, domain creation, the particle state (structure of arrays), neighbour
//! search, the physics of DESIGN.md §3 and time integration, and writes its output through
//! `sph-h5part`. It does not own surface extraction, droplet analysis or visualization.
//!
//! Layers, bottom up: [`math`] (the `Real` type and `D`-vectors, the one numeric seam),
//! [`kernel`] (kernels as type parameters), [`particles`] (SoA state, phase table), [`grid`],
//! [`cells`] (cell list, compaction in cell order), [`halo`] (ghosts), [`pairs`] (pair lists and
//! their brute-force twin), [`physics`] (the passes), [`sim`] (the time loop, blow-up guard).
//! [`boundaries`] (permeable inlet/outlet buffers),
//! [`case`] (case files, geometry, lattice fill), [`io`] (H5Part output and restart through
//! `sph-h5part`; 2D → 3D extrusion), [`driver`] (dimension × kernel dispatch, the serial run
//! loop), [`parallel`] (MPI: decomposition, halos, migration, output pieces, restart on any
//! rank count), [`cli`] (the `sph-solve` commands) and, for tests and the crates that validate
//! and benchmark the solver, `testing` (sample cases and fixtures, the `testing` feature).
//! The validation cases (`sph-validation`) and the benchmarks (`sph-bench`) are crates of
//! their own over this API.
//!
//! Entry points: [`driver::run`] and [`driver::init`] (the serial run and `sph-solve init`),
//! [`driver::simulation_from_case`] for a typed [`sim::Simulation`] on in-memory data (tests,
//! validation, benchmarks), [`parallel::run::run`] (what `sph-solve run` calls: the serial
//! driver on one rank, the MPI run otherwise), [`parallel::run::distributed_simulation`] (one
//! rank's share of a case, for the MPI benchmark), [`io::extrude::extrude`]
//! (`sph-solve extrude`) and [`cli::run`] (the whole command line).

pub mod boundaries;
pub mod case;
pub mod cells;
pub mod cli;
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
#[cfg(any(test, feature = "testing"))]
pub mod testing;
