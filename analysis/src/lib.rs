//! `sph-analysis`: spray analysis of SPH output.
//!
//! Owns streaming phase filtering, connected-component labelling of liquid particles into
//! droplets, droplet records, size statistics, plots and breakup tracking. It reads particles
//! through `sph-h5part` and does not own the solver, surfaces or visualization.
