//! Shared problem generators for the benchmarks and the peer comparison.
