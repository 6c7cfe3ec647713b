//! A controller designed on the nominal building, closed on a perturbed one: is the loop
//! stable, and what are its peak story drifts under the excitation. One rule for the Monte
//! Carlo over perturbed buildings (a run with every input: ground motion, sensor noise, the
//! unmodelled input f) and for the controller fragility check (the ground motion alone), the
//! two differing only in [`Drive`].
//!
//! What a loop is stays the caller's ([`BuildingLoop`]: plumb-sim's exact [`ClosedLoop`] is
//! one, [`SimLoop`]); [`on_building`] closes it on the building's model, tests its stability
//! and, when it is stable, runs it. A run that does not finish (diverged, failed to integrate)
//! is an outcome, [`LoopOutcome::RunFailed`], not an error: the caller decides what it counts
//! as.
//!
//! A one-story building (2 % damping) whose stiffness is 10 % low, uncontrolled, under a
//! constant ground acceleration `a`: its drift peaks at `a / w^2 (1 + exp(-zeta pi /
//! sqrt(1 - zeta^2)))` (Chopra, *Dynamics of Structures*, sec. 4.3, the step response), `w`
//! and `zeta` those of the perturbed story (the nominal damping coefficient kept):
//!
//! ```
//! use faer::Mat;
//! use plumb_assess::perturbed::{on_building, Drive, SimLoop};
//! use plumb_sim::{ClosedLoop, Disturbance};
//! use plumb_structure::{Actuators, Damping, Sensor, ShearBuilding};
//!
//! let (m, k) = (1.0e5, 4.0e6); // kg, N/m
//! let nominal =
//!     ShearBuilding::from_stories(&[m], &[k], &[3.0])?.with_damping(&Damping::Modal(vec![0.02]))?;
//! let model = nominal
//!     .scaled(&[1.0], &[0.9], 1.0)?
//!     .model(&Actuators::inter_story(1, &[1], 1.0)?, &[Sensor::displacement(1, 0.0)])?;
//! let plant = model.generalised_plant(&[], &Mat::zeros(0, 2), &Mat::zeros(0, 1), &[])?;
//! let lp = ClosedLoop::new(&plant, 1, 1, &model.physical_outputs()?, None)?;
//! let ground = Disturbance::ground(1e-3, vec![-1.0; 2000]); // m/s^2, 2 s
//! let out = on_building(&model, |_| Ok(SimLoop::new(&lp, &ground)), Drive::GroundOnly)?;
//! let (w2, zeta) = (0.9 * k / m, 0.02 / 0.9f64.sqrt());
//! let want = 1.0 / w2 * (1.0 + (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp());
//! let peak = out.max_peak_drift().unwrap();
//! assert!((peak - want).abs() < 1e-4 * want);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use plumb_sim::{ClosedLoop, ClosedLoopOptions, Disturbance, SimError};

/// Which inputs drive the run on a perturbed building.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Drive {
    /// Every input of the excitation: the ground motion and the other channels (sensor
    /// noise, f), as the experiment's runs have them (the Monte Carlo).
    AllInputs,
    /// The ground acceleration alone, the other channels zero (the fragility check's peak
    /// drift spread: the building's response to the motion, not to the sensors' noise).
    GroundOnly,
}

impl Drive {
    /// The disturbance this drive runs out of the excitation `ex`.
    pub fn disturbance(self, ex: &Disturbance) -> std::borrow::Cow<'_, Disturbance> {
        match self {
            Drive::AllInputs => std::borrow::Cow::Borrowed(ex),
            Drive::GroundOnly => {
                std::borrow::Cow::Owned(Disturbance::ground(ex.dt, ex.ground.clone()))
            }
        }
    }
}

/// A controller's closed loop on one building, with the excitation it runs under.
pub trait BuildingLoop {
    /// An error that stops the study (the loop's poles cannot be computed, a run's histories
    /// lack the drifts).
    type Error;
    /// Why a run did not finish (an outcome of the building, not an error).
    type RunError;

    /// Whether the loop is asymptotically stable.
    fn is_stable(&self) -> Result<bool, Self::Error>;

    /// The peak drift of every story (m, story 1 first) of a run driven by `drive`, or why
    /// the run did not finish.
    fn peak_drifts(&self, drive: Drive) -> Result<Result<Vec<f64>, Self::RunError>, Self::Error>;
}

/// One controller on one perturbed building.
#[derive(Debug, Clone, PartialEq)]
pub enum LoopOutcome<R> {
    /// The closed loop is unstable (not run).
    Unstable,
    /// Stable, with the peak drift of every story (m, story 1 first).
    Peaks(Vec<f64>),
    /// Stable, but the run did not finish.
    RunFailed(R),
}

impl<R> LoopOutcome<R> {
    /// The largest peak story drift of a stable loop's run (m).
    pub fn max_peak_drift(&self) -> Option<f64> {
        match self {
            LoopOutcome::Peaks(p) => Some(p.iter().copied().fold(0.0, f64::max)),
            _ => None,
        }
    }
}

/// The controller closed on the building `model` by `close`: unstable, or stable with the
/// peak story drifts of its run driven by `drive` (or why the run did not finish).
pub fn on_building<M, L: BuildingLoop>(
    model: &M,
    close: impl FnOnce(&M) -> Result<L, L::Error>,
    drive: Drive,
) -> Result<LoopOutcome<L::RunError>, L::Error> {
    let lp = close(model)?;
    if !lp.is_stable()? {
        return Ok(LoopOutcome::Unstable);
    }
    Ok(match lp.peak_drifts(drive)? {
        Ok(p) => LoopOutcome::Peaks(p),
        Err(e) => LoopOutcome::RunFailed(e),
    })
}

/// plumb-sim's exact linear loop under an excitation: stable by plumb-lti's rule on its
/// poles, its drifts the physical outputs `drift_story<j>` (default [`ClosedLoopOptions`]).
#[derive(Debug, Clone, Copy)]
pub struct SimLoop<'a> {
    lp: &'a ClosedLoop,
    excitation: &'a Disturbance,
}

impl<'a> SimLoop<'a> {
    /// The loop `lp` under `excitation`.
    pub fn new(lp: &'a ClosedLoop, excitation: &'a Disturbance) -> Self {
        Self { lp, excitation }
    }
}

impl BuildingLoop for SimLoop<'_> {
    type Error = SimError;
    type RunError = SimError;

    fn is_stable(&self) -> Result<bool, SimError> {
        self.lp
            .system()
            .is_stable()
            .map_err(|e| SimError::InvalidOption {
                what: "closed-loop poles",
                detail: e.to_string(),
            })
    }

    fn peak_drifts(&self, drive: Drive) -> Result<Result<Vec<f64>, SimError>, SimError> {
        let h = match self.lp.simulate(
            &drive.disturbance(self.excitation),
            &ClosedLoopOptions::default(),
        ) {
            Ok(h) => h,
            Err(e) => return Ok(Err(e)),
        };
        let drifts: Vec<f64> = (1..)
            .map_while(|j| h.peak(&format!("drift_story{j}")))
            .collect();
        if drifts.is_empty() {
            return Err(SimError::UnknownSignal {
                what: "signal",
                name: "drift_story1".into(),
            });
        }
        Ok(Ok(drifts))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;
    use plumb_sim::Channel;
    use plumb_structure::{Actuators, Damping, Sensor, ShearBuilding, StructuralModel};

    const M: f64 = 2.0e5; // kg
    const K: f64 = 8.0e6; // N/m
    const ZETA: f64 = 0.05;

    /// A one-story building with a displacement sensor and an actuator at floor 1, its mass
    /// and stiffness scaled by `fm`, `fk` (the nominal damping coefficient kept).
    fn model(fm: f64, fk: f64) -> StructuralModel {
        ShearBuilding::from_stories(&[M], &[K], &[3.5])
            .and_then(|b| b.with_damping(&Damping::Modal(vec![ZETA])))
            .and_then(|b| b.scaled(&[fm], &[fk], 1.0))
            .and_then(|b| {
                b.model(
                    &Actuators::inter_story(1, &[1], 1.0)?,
                    &[Sensor::displacement(1, 0.0)],
                )
            })
            .unwrap()
    }

    /// The loop with the static controller `u = g y` (y the floor displacement, m; u the
    /// actuator force, N) and a force f (N) on the floor of mass `m` as an extra w channel
    /// (after the ground and the sensor's noise: w channel 2).
    fn closed(model: &StructuralModel, m: f64, g: f64) -> ClosedLoop {
        let f = ("f".to_owned(), faer::mat![[0.0], [1.0 / m]]);
        let plant = model
            .generalised_plant(&[f], &Mat::zeros(0, 2), &Mat::zeros(0, 1), &[])
            .unwrap();
        let k = plumb_lti::StateSpace::gain(faer::mat![[g]]).unwrap();
        ClosedLoop::new(&plant, 1, 1, &model.physical_outputs().unwrap(), Some(&k)).unwrap()
    }

    /// The peak of the step response of `x'' + 2 zeta w x' + w^2 x = -a` from rest:
    /// `a / w^2 (1 + exp(-zeta pi / sqrt(1 - zeta^2)))` (Chopra, sec. 4.3).
    fn step_peak(a: f64, w2: f64, zeta: f64) -> f64 {
        a / w2 * (1.0 + (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp())
    }

    #[test]
    fn peak_drift_of_a_perturbed_story_matches_the_step_response() {
        let (fm, fk) = (1.05, 0.9);
        let c = 2.0 * ZETA * (K * M).sqrt(); // the nominal damping coefficient
        let (m, k) = (fm * M, fk * K);
        let zeta = c / (2.0 * (k * m).sqrt());
        let a = 0.5; // m/s^2
        let dt = 1e-3;
        let ground = Disturbance::ground(dt, vec![a; 3000]);
        let b = model(fm, fk);
        let lp = closed(&b, m, 0.0);
        let out = on_building(&b, |_| Ok(SimLoop::new(&lp, &ground)), Drive::GroundOnly).unwrap();
        let want = step_peak(a, k / m, zeta);
        // the peak at the samples: within (w dt)^2 / 8 = 6e-6 relative of the true one
        let got = out.max_peak_drift().unwrap();
        assert!((got - want).abs() < 2e-5 * want, "{got} vs {want}");
    }

    /// `u = g x` on `m x'' + c x' + k x = u`: unstable exactly when `g > k` (the perturbed
    /// stiffness), and then not run.
    #[test]
    fn stability_follows_the_perturbed_stiffness() {
        let ground = Disturbance::ground(1e-2, vec![1.0; 100]);
        let g = 0.95 * K;
        for (fk, stable) in [(1.0, true), (0.97, true), (0.93, false), (0.8, false)] {
            let b = model(1.0, fk);
            let lp = closed(&b, M, g);
            let out =
                on_building(&b, |_| Ok(SimLoop::new(&lp, &ground)), Drive::AllInputs).unwrap();
            assert_eq!(out != LoopOutcome::Unstable, stable, "fk = {fk}: {out:?}");
        }
    }

    /// With an f channel, `AllInputs` is the loop's own run of the whole excitation and
    /// `GroundOnly` the run of the ground motion alone (plumb-sim called directly).
    #[test]
    fn the_drive_chooses_the_inputs() {
        let dt = 0.01;
        let ground: Vec<f64> = (0..500).map(|i| (0.02 * i as f64).sin()).collect();
        let f: Vec<f64> = (0..500).map(|i| 1e5 * (0.05 * i as f64).cos()).collect();
        let ex = Disturbance::ground(dt, ground.clone()).with_channel(Channel::Index(2), f);
        let b = model(0.95, 1.1);
        let lp = closed(&b, 0.95 * M, -0.2 * K);
        let direct = |d: &Disturbance| {
            lp.simulate(d, &ClosedLoopOptions::default())
                .unwrap()
                .peak("drift_story1")
                .unwrap()
        };
        let run = |drive| {
            on_building(&b, |_| Ok(SimLoop::new(&lp, &ex)), drive)
                .unwrap()
                .max_peak_drift()
                .unwrap()
        };
        let (all, ground_only) = (run(Drive::AllInputs), run(Drive::GroundOnly));
        assert_eq!(all, direct(&ex));
        assert_eq!(ground_only, direct(&Disturbance::ground(dt, ground)));
        assert!((all - ground_only).abs() > 1e-3 * all, "f changes the run");
    }
}
