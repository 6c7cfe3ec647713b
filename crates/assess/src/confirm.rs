//! The confirmation of a robust design: plumb-robust's guaranteed test of the controller on
//! the uncertain plant's box (the real-parameter mu test, [`plumb_robust::robustly_stabilises`]),
//! then, when it passes, the closed loop on sampled perturbed buildings. A design is robust
//! when the box is guaranteed and every sampled building's loop is stable
//! ([`Confirmation::robust`]): the guarantee is the model's, the samples check it on
//! buildings built as the user's runs build them.
//!
//! A first-order loop `x' = -x + g delta x` (the parameter sees `M(s) = g / (s + 1)`, real
//! mu `g`): stable for every `|delta| <= 1` iff `g < 1`.
//!
//! ```
//! use faer::mat;
//! use plumb_assess::confirm::{confirm, Verdict};
//! use plumb_lti::StateSpace;
//!
//! // inputs [w_delta; u], outputs [z_delta; y]; the controller is a zero gain
//! let plant = |g: f64| {
//!     StateSpace::new(mat![[-1.0]], mat![[g, 0.0]], mat![[1.0], [1.0]], mat![[0.0, 0.0], [0.0, 0.0]])
//! };
//! let k = StateSpace::gain(mat![[0.0]]).unwrap();
//! let no_samples = |_: usize| Ok::<bool, ()>(true);
//! let held = confirm(&plant(0.5).unwrap(), 1, 1, 1, &k, 0, no_samples).unwrap();
//! assert!(held.robust());
//! let lost = confirm(&plant(2.0).unwrap(), 1, 1, 1, &k, 0, no_samples).unwrap();
//! assert_eq!(lost.verdict, Verdict::Destabilised);
//! assert!((lost.destabilising_size.unwrap() - 0.5).abs() < 1e-3); // 1 / g
//! ```

use plumb_lti::StateSpace;
use plumb_robust::RobustError;
use rayon::prelude::*;

/// The test's verdict on the box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Robust stability of the box is guaranteed.
    Guaranteed,
    /// A perturbation inside the box destabilises the loop.
    Destabilised,
    /// Neither a guarantee nor a destabilising perturbation was found.
    NotGuaranteed,
    /// The nominal closed loop is unstable.
    NominallyUnstable,
}

impl Verdict {
    /// `guaranteed`, `destabilised`, `not_guaranteed` or `nominally_unstable`.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Guaranteed => "guaranteed",
            Verdict::Destabilised => "destabilised",
            Verdict::NotGuaranteed => "not_guaranteed",
            Verdict::NominallyUnstable => "nominally_unstable",
        }
    }
}

/// The confirmation of one design.
#[derive(Debug, Clone, PartialEq)]
pub struct Confirmation {
    pub verdict: Verdict,
    /// The size of the destabilising perturbation found, in multiples of the box (0 for a
    /// nominally unstable loop).
    pub destabilising_size: Option<f64>,
    /// Where the test's bound peaked or where it stopped (rad/s).
    pub frequency_rad_s: f64,
    /// The sampled buildings checked (0 when the test did not pass) and how many are stable.
    pub sampled: usize,
    pub stable: usize,
}

impl Confirmation {
    /// Guaranteed on the box and stable on every sampled building.
    pub fn robust(&self) -> bool {
        self.verdict == Verdict::Guaranteed && self.stable == self.sampled
    }
}

/// The error of [`confirm`]: the robust test's, or the sample check's.
#[derive(Debug)]
pub enum ConfirmError<E> {
    Robust(RobustError),
    Sample(E),
}

/// Confirms controller `k` on the uncertain `plant` (inputs `[w_delta; w; u]`, outputs
/// `[z_delta; z; y]`, `ndelta` real parameters first, the last `nmeas` outputs measured and
/// `ncon` inputs controlled; the box of size 1), then, when the box is guaranteed, asks
/// `stable_on(i)` for each of the `samples` sampled buildings (on rayon's threads).
pub fn confirm<E: Send>(
    plant: &StateSpace,
    ndelta: usize,
    nmeas: usize,
    ncon: usize,
    k: &StateSpace,
    samples: usize,
    stable_on: impl Fn(usize) -> Result<bool, E> + Sync + Send,
) -> Result<Confirmation, ConfirmError<E>> {
    let test = match plumb_robust::robustly_stabilises(plant, ndelta, nmeas, ncon, k, 1.0) {
        Ok(t) => t,
        Err(RobustError::Unstable { .. }) => {
            return Ok(Confirmation {
                verdict: Verdict::NominallyUnstable,
                destabilising_size: Some(0.0),
                frequency_rad_s: 0.0,
                sampled: 0,
                stable: 0,
            })
        }
        Err(e) => return Err(ConfirmError::Robust(e)),
    };
    let verdict = match test.verdict {
        plumb_robust::Verdict::Guaranteed => Verdict::Guaranteed,
        plumb_robust::Verdict::Destabilised => Verdict::Destabilised,
        plumb_robust::Verdict::NotGuaranteed => Verdict::NotGuaranteed,
    };
    let (sampled, stable) = if test.passed() {
        let ok: Vec<Result<bool, E>> = (0..samples).into_par_iter().map(stable_on).collect();
        let ok: Vec<bool> = ok
            .into_iter()
            .collect::<Result<_, E>>()
            .map_err(ConfirmError::Sample)?;
        (samples, ok.iter().filter(|s| **s).count())
    } else {
        (0, 0)
    };
    Ok(Confirmation {
        verdict,
        destabilising_size: test.destabilising.as_ref().map(|x| x.size),
        frequency_rad_s: test.frequency,
        sampled,
        stable,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    /// x' = -a x + g delta x + u, y = x, under u = -f y: stable for all |delta| <= 1 iff
    /// g < a + f (the real mu of M(s) = g / (s + a + f) is its value at 0).
    fn plant(a: f64, g: f64) -> StateSpace {
        StateSpace::new(
            mat![[-a]],
            mat![[g, 1.0]],
            mat![[1.0], [1.0]],
            mat![[0.0, 0.0], [0.0, 0.0]],
        )
        .unwrap()
    }

    #[test]
    fn the_controller_decides_the_verdict() {
        let none = |_: usize| Ok::<bool, ()>(true);
        // open loop a = 1, g = 1.5: a feedback of 1 makes it robust (1.5 < 2)
        let k = StateSpace::gain(mat![[-1.0]]).unwrap();
        let r = confirm(&plant(1.0, 1.5), 1, 1, 1, &k, 3, none).unwrap();
        assert_eq!(r.verdict, Verdict::Guaranteed);
        assert_eq!((r.sampled, r.stable), (3, 3));
        assert!(r.robust());
        // a feedback of 0.2: destabilised at |delta| = (1 + 0.2) / 1.5 = 0.8
        let k = StateSpace::gain(mat![[-0.2]]).unwrap();
        let r = confirm(&plant(1.0, 1.5), 1, 1, 1, &k, 3, none).unwrap();
        assert_eq!(r.verdict, Verdict::Destabilised);
        // the test's destabilising search stops within 1e-3 of the exact size
        assert!((r.destabilising_size.unwrap() - 0.8).abs() < 1e-3, "{r:?}");
        assert_eq!((r.sampled, r.stable), (0, 0)); // samples only after a guarantee
        assert!(!r.robust());
    }

    #[test]
    fn unstable_nominal_loop_and_unstable_samples() {
        let none = |_: usize| Ok::<bool, ()>(true);
        let k = StateSpace::gain(mat![[2.0]]).unwrap(); // x' = (-1 + 2) x
        let r = confirm(&plant(1.0, 0.1), 1, 1, 1, &k, 3, none).unwrap();
        assert_eq!(r.verdict, Verdict::NominallyUnstable);
        let k = StateSpace::gain(mat![[0.0]]).unwrap();
        let even = |i: usize| Ok::<bool, ()>(i.is_multiple_of(2));
        let r = confirm(&plant(1.0, 0.1), 1, 1, 1, &k, 5, even).unwrap();
        assert_eq!(
            (r.verdict, r.sampled, r.stable),
            (Verdict::Guaranteed, 5, 3)
        );
        assert!(!r.robust());
        let err = confirm(&plant(1.0, 0.1), 1, 1, 1, &k, 5, Err::<bool, _>);
        assert!(matches!(err, Err(ConfirmError::Sample(0))));
    }
}
