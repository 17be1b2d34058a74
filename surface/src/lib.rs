//! `sph-surface`: liquid interfaces of SPH particle clouds.
//!
//! Owns α-shapes in 2D and 3D (with its own 3D Delaunay tetrahedralization), grid
//! iso-surfaces, smoothing, mesh checks and PLY export. It reads particles through
//! `sph-h5part` and does not own the solver or droplet statistics.
