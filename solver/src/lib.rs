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
//! Entry points: [`sim::Simulation`] for one rank's time loop on in-memory data.

pub mod bench;
pub mod case;
pub mod cells;
pub mod driver;
pub mod grid;
pub mod halo;
pub mod io;
pub mod kernel;
pub mod math;
pub mod pairs;
pub mod particles;
pub mod physics;
pub mod sim;
pub mod validation;
