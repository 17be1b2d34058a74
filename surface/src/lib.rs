//! `sph-surface`: liquid interfaces of SPH particle clouds.
//!
//! Owns α-shapes in 2D and 3D (with its own 3D Delaunay tetrahedralization), grid
//! iso-surfaces, smoothing, mesh checks and PLY export. It reads particles through
//! `sph-h5part` and does not own the solver or droplet statistics.
//!
//! Entry points:
//! - [`alpha_shape_3d`]: regularized 3D α-shape of a point cloud (single or block-parallel).
//! - [`Delaunay3`]: the exact 3D Delaunay tetrahedralization underneath.

pub mod alpha2;
pub mod alpha3;
pub mod blocks;
pub mod check;
pub mod clouds;
pub mod delaunay3;
pub mod error;
pub mod iso;
pub mod load;
pub mod mc_table;
pub mod mesh;
pub mod ply;
pub mod real;
pub mod smooth;

pub use alpha3::{alpha_shape_3d, AlphaParams};
pub use delaunay3::Delaunay3;
pub use error::{Error, Result};
pub use mesh::Mesh;
pub use real::{Point2, Point3, Real};
