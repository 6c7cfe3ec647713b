//! The H2 norm from the controllability Gramian.
//!
//! For a stable, strictly proper G, `||G||_2^2 = trace(C P C')` where `A P + P A' + B B' = 0`
//! (K. Zhou, J. C. Doyle, K. Glover, *Robust and Optimal Control*, 1996, Lemma 4.4). The
//! Lyapunov equation is solved by `plumb_riccati::lyap` on the balanced system (SLICOT
//! TB01ID state scaling), which leaves the norm unchanged.

use plumb_dense::{fro, mul, mul3, Parallelism};

use crate::balance::balance_system;
use crate::{LtiError, StateSpace};

impl StateSpace {
    /// The H2 norm `sqrt(trace(C P C'))`. Errors with [`LtiError::Infinite`] when D is not
    /// zero and with [`LtiError::Unstable`] when a pole has `Re >= 0`.
    pub fn h2_norm(&self) -> Result<f64, LtiError> {
        if (0..self.d.ncols()).any(|j| (0..self.d.nrows()).any(|i| self.d[(i, j)] != 0.0)) {
            return Err(LtiError::Infinite {
                what: "H2 norm",
                reason: "the feedthrough D is not zero",
            });
        }
        if self.nstates() == 0 {
            return Ok(0.0);
        }
        let abscissa = self.spectral_abscissa()?;
        if !crate::stable_abscissa(abscissa, self.a.as_ref()) {
            return Err(LtiError::Unstable {
                what: "H2 norm",
                max_real_part: abscissa,
            });
        }
        let (sys, _) = balance_system(self);
        let par = Parallelism::Auto.par(sys.nstates());
        let bbt = mul(&sys.b, sys.b.transpose(), par);
        let p =
            plumb_riccati::lyap(sys.a.as_ref(), bbt.as_ref()).map_err(|e| LtiError::Numerical {
                what: "H2 norm (Lyapunov equation A P + P A' + B B' = 0)",
                detail: e.to_string(),
            })?;
        let cpc = mul3(&sys.c, &p, sys.c.transpose(), par);
        let trace: f64 = (0..cpc.nrows()).map(|i| cpc[(i, i)]).sum();
        // The size at which C P C' cancels, ||C||_F^2 ||P||_F (not trace |C P C'|, which is
        // itself rounding-small when the transfer function is zero but B and C are not).
        let scale = fro(sys.c.as_ref()).powi(2) * fro(p.as_ref());
        if !trace.is_finite() || trace < -1e-8 * scale {
            return Err(LtiError::Numerical {
                what: "H2 norm",
                detail: format!("trace(C P C') = {trace:e} is not a non-negative number"),
            });
        }
        Ok(trace.max(0.0).sqrt())
    }
}
