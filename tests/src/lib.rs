//! `sph-tests`: end-to-end and MPI integration tests that span several crates of the suite.
//!
//! Owns no library code of its own; its tests drive the suite's binaries and check their
//! outputs with the real clients.
