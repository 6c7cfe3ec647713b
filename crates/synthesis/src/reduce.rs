//! Reduced-order controllers: plumb-lti's balanced reduction (`balred`: square-root balanced
//! truncation or singular-perturbation approximation) of a controller, accepted only when the
//! closed loop with the reduced controller is stable; its closed-loop H-infinity norm is then
//! computed independently (Bruinsma-Steinbuch) and reported with the reduction's error bound
//! `||K - Kr||_inf <= 2 (sum of the discarded Hankel singular values)`.

use plumb_lti::{BalredMethod, LtiError, ReducedOrder, StateSpace};

use crate::verified::full_norm;
use crate::SynthesisError;

/// A reduced controller and its verified closed loop, from [`reduce_controller`].
#[derive(Debug, Clone)]
pub struct ReducedController {
    /// The reduced controller (u = K y), with the full controller's signal names.
    pub controller: StateSpace,
    /// Order of the full controller.
    pub full_order: usize,
    /// Hankel singular values of the full controller's stable part.
    pub hsv: Vec<f64>,
    /// Unstable controller poles kept as they are.
    pub unstable: usize,
    /// `||K - Kr||_inf <= bound`.
    pub bound: f64,
    /// The closed loop with the reduced controller (stable).
    pub closed_loop: StateSpace,
    /// Its H-infinity norm, computed independently: the attained lower bound of its certified
    /// interval.
    pub achieved_norm: f64,
    /// The certified upper bound of that norm (plumb-lti's interval).
    pub achieved_upper_bound: f64,
    /// Frequency (rad/s) of the closed-loop peak.
    pub peak_frequency: f64,
}

/// Reduces the controller `k` of the generalised plant `p` (last `nmeas` outputs measured,
/// last `ncon` inputs controls) to `order` by `method`.
///
/// Errors: an order at or above the controller's order, or below its number of unstable
/// poles ([`SynthesisError::ReductionOrder`]); a reduced controller whose closed loop is
/// unstable ([`SynthesisError::ReducedUnstable`]).
pub fn reduce_controller(
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
    k: &StateSpace,
    order: ReducedOrder,
    method: BalredMethod,
) -> Result<ReducedController, SynthesisError> {
    let red = k.balred(order, method).map_err(|e| match e {
        LtiError::ReductionOrder {
            requested,
            full,
            unstable,
        } => SynthesisError::ReductionOrder {
            order: requested,
            full,
            unstable,
        },
        e => SynthesisError::Lti(e),
    })?;
    let kr = red.system;
    let cl = p.lft_lower(&kr, nmeas, ncon)?;
    let poles = cl.poles()?;
    let abscissa = poles.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
    if !plumb_lti::stable_abscissa(abscissa, cl.a.as_ref()) {
        return Err(SynthesisError::ReducedUnstable {
            order: kr.nstates(),
            max_real_pole: abscissa,
        });
    }
    let hn = full_norm(&cl, &poles).map_err(|detail| {
        SynthesisError::Lti(LtiError::Numerical {
            what: "closed-loop norm with the reduced controller",
            detail,
        })
    })?;
    Ok(ReducedController {
        controller: kr,
        full_order: k.nstates(),
        hsv: red.hsv,
        unstable: red.unstable,
        bound: red.bound,
        closed_loop: cl,
        achieved_norm: hn.norm,
        achieved_upper_bound: hn.upper_bound,
        peak_frequency: hn.peak_frequency,
    })
}
