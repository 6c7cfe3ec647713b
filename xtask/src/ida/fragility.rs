//! Lognormal fragility functions: plumb-assess's [`plumb_assess::fragility`] (Baker 2015).

pub use plumb_assess::fragility::*;
