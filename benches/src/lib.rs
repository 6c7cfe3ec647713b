//! Shared problem generators for the benchmarks and the peer comparison.
//!
//! Everything here is deterministic (seeded ChaCha8 or fixed published numbers), so the
//! criterion benches and `benches/peers/compare.py` (which reads the matrices exported by the
//! `export-problems` binary) time bit-identical problems.

pub mod cases;
pub mod json;
pub mod lsim_cases;
pub mod newmark_case;
pub mod problems;
pub mod record;
pub mod seed;
pub mod timing;
