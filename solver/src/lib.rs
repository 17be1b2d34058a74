//! `sph-solver`: the weakly compressible multiphase SPH solver of the suite.
//!
//! Owns the case files, domain creation, the particle state (structure of arrays), neighbour
//! search, the physics of DESIGN.md §3 and time integration, and writes its output through
//! `sph-h5part`. It does not own surface extraction, droplet analysis or visualization.
