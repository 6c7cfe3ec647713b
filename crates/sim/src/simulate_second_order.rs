//! [`simulate_second_order`]: one run of a second-order system, in modal coordinates by a
//! [`ModalSecondOrderPlan`] (classical damping) or by the physical-coordinate Newmark loop
//! (any C); above both, so that the plan and the system's types do not import each other.

use crate::modal_second_order::ModalSecondOrderPlan;
use crate::second_order::{
    check_model, check_signals, finish, model_err, modes, physical_run, Coordinates,
    SecondOrderMethod, SecondOrderOptions, SecondOrderOutputs, SecondOrderRun, SecondOrderSystem,
};
use crate::SimError;

/// [`simulate_second_order_with`] with the default [`SecondOrderOptions`]: Newmark average
/// acceleration, modal coordinates when the damping is classical (to 1e-9), one step per
/// sample.
pub fn simulate_second_order(
    sys: &SecondOrderSystem,
    outputs: &SecondOrderOutputs,
    ground: &[f64],
    forces: &[Vec<f64>],
    dt: f64,
) -> Result<SecondOrderRun, SimError> {
    simulate_second_order_with(
        sys,
        outputs,
        ground,
        forces,
        dt,
        &SecondOrderOptions::default(),
    )
}

/// Simulates `M u'' + C u' + K u = -M r a_g + B f` from rest: `ground[k]` and `forces[c][k]`
/// are the inputs at `t = k dt` (linear between samples), the outputs are returned at the same
/// times. See the module documentation for the methods and coordinates.
///
/// A single-degree-of-freedom oscillator under free vibration shows average acceleration's
/// period elongation `(w h / 2) / atan(w h / 2)` (Chopra, eq. 5.5.4):
///
/// ```
/// use faer::Mat;
/// use plumb_sim::{simulate_second_order, SecondOrderOutputs, SecondOrderSystem};
///
/// let (w, h) = (2.0 * std::f64::consts::PI, 0.1); // T = 1 s, h = T / 10
/// let one = |v: f64| Mat::from_fn(1, 1, |_, _| v);
/// let sys = SecondOrderSystem::new(one(1.0), one(0.0), one(w * w), vec![1.0], Mat::zeros(1, 0))?;
/// // a ground pulse in the first step sets the oscillator moving; then free vibration
/// let mut ag = vec![0.0; 400];
/// ag[0] = -100.0;
/// let mut out = SecondOrderOutputs::zeros(1, 1, 0);
/// out.displacement[(0, 0)] = 1.0;
/// let run = simulate_second_order(&sys, &out, &ag, &[], h)?;
/// // the zero crossings of the free vibration are T_bar / 2 apart
/// let y = &run.y[0];
/// let crossings: Vec<f64> = (2..y.len())
///     .filter(|&k| y[k - 1] > 0.0 && y[k] <= 0.0)
///     .map(|k| (k as f64 - 1.0 + y[k - 1] / (y[k - 1] - y[k])) * h)
///     .collect();
/// let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
/// let x = w * h / 2.0;
/// assert!((period - x / x.atan()).abs() < 2e-3);
/// # Ok::<(), plumb_sim::SimError>(())
/// ```
pub fn simulate_second_order_with(
    sys: &SecondOrderSystem,
    outputs: &SecondOrderOutputs,
    ground: &[f64],
    forces: &[Vec<f64>],
    dt: f64,
    opts: &SecondOrderOptions,
) -> Result<SecondOrderRun, SimError> {
    check_model(sys, outputs, dt, opts)?;
    check_signals(sys.nforces(), ground, forces)?;
    let par = opts.parallelism.par(sys.ndof());
    let want_modes = !matches!(
        (opts.coordinates, opts.method),
        (Coordinates::Physical, SecondOrderMethod::Newmark { .. })
    );
    let modes = if want_modes {
        Some(modes(sys, par)?)
    } else {
        None
    };
    let classical = modes
        .as_ref()
        .is_some_and(|m| m.coupling <= opts.classical_tol);
    let coords = match opts.coordinates {
        Coordinates::Auto if classical => Coordinates::Modal,
        Coordinates::Auto => Coordinates::Physical,
        c => c,
    };
    if coords == Coordinates::Modal && !classical {
        let c = modes.as_ref().map_or(f64::NAN, |m| m.coupling);
        return Err(model_err(
            "coordinates",
            format!("modal coordinates need classical damping: C M^-1 K is asymmetric by {c:e} (> classical_tol {:e})", opts.classical_tol),
        ));
    }
    if coords == Coordinates::Physical && opts.method == SecondOrderMethod::ExactFoh {
        return Err(model_err(
            "method",
            "the exact solution runs in modal coordinates and needs classical damping; for any C, simulate the first-order state-space model with lsim",
        ));
    }
    let y = match (coords, modes.as_ref()) {
        (Coordinates::Modal, Some(m)) => {
            ModalSecondOrderPlan::from_modes(sys, m, outputs, dt, opts, par)?
                .run(ground, forces)?
                .y
        }
        _ => physical_run(sys, outputs, ground, forces, dt, opts, par)?,
    };
    finish(y, ground.len(), dt, coords, modes.map(|m| m.coupling))
}
