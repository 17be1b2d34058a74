//! `sph-analysis`: spray analysis of SPH output.
//!
//! Owns streaming phase filtering, connected-component labelling of liquid particles into
//! droplets, droplet records, size statistics, plots and breakup tracking. It reads particles
//! through `sph-h5part` and does not own the solver, surfaces or visualization.
//!
//! Entry points:
//! - [`label_clusters`] (kd-tree friends-of-friends, parallel; brute-force twin
//!   [`label_clusters_brute_force`]).

pub mod ccl;
pub mod math;
pub mod union_find;

pub use ccl::{
    label_clusters, label_clusters_brute_force, CclError, CclParams, Clusters, Positions,
};
pub use math::{Dim, Periodic, Real};
