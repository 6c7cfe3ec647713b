//! plumb-examples: runnable examples of plumb's library crates, without xtask.
//!
//! - `hinf_sync`: the seed study's synchronised H-infinity design under El Centro 1940
//!   (`cargo run --release --example hinf_sync`);
//! - `assess`: the ASCE benchmark criteria and a lognormal fragility of that design from
//!   plumb-assess (`cargo run --release --example assess`).
//!
//! The examples are in `examples/examples/`; this library is empty.
