//! `sph-viewer`: rerun recordings of SPH runs.
//!
//! Owns the conversion of H5Part series, surface meshes and droplet tables into `.rrd`
//! recordings. It computes nothing physical itself; surfaces and droplets come from
//! `sph-surface` and `sph-analysis`.
