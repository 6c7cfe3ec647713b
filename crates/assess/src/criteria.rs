//! The evaluation criteria of the ASCE structural-control benchmark problems (Spencer, Dyke &
//! Deoskar, "Benchmark problems in structural control: Part I - Active Mass Driver system",
//! Earthquake Eng. Struct. Dyn. 27 (1998) 1127-1139; Ohtori, Christenson, Spencer & Dyke,
//! "Benchmark control problems for seismically excited nonlinear buildings", J. Eng. Mech.
//! 130(4) (2004) 366-385, criteria J1-J3, J7-J9, J11-J17), adapted to a linear shear building.
//!
//! Per run ([`measures`]), with d_j the drift of story j (height h_j), a_i the absolute
//! acceleration of floor i (mass m_i), V = sum_i m_i a_i the base shear, f_l the force of
//! actuator l (the device's actual force) and v_l the rate of the drift across it (the drift
//! rate of its story, with every input acting: where an input enters the displacement rows,
//! as the seed's unmodelled f does, it differs from the difference of the floor velocities),
//! and ||x|| = sqrt(mean of x(t)^2) over the record:
//!
//! ```text
//!   peak drift ratio  max_j max_t |d_j| / h_j      rms drift ratio  max_j ||d_j|| / h_j
//!   peak acceleration max_i max_t |a_i|            rms acceleration max_i ||a_i||
//!   peak base shear   max_t |V|                    rms base shear   ||V||
//!   peak force / W    max_l max_t |f_l| / W,  W = g sum_i m_i
//!   peak stroke       max_l max_t |d_(story of l)|
//!   power             P(t) = sum_l |f_l v_l|,  peak max_t P,  rms ||P||
//! ```
//!
//! The criteria of a controller ([`controller_criteria`]) divide the first six by the
//! uncontrolled run's under the same excitation ([`ratios`]: J1-J3 peak, J7-J9 normed) and take
//! the largest over the excitations the controller runs under; force, stroke and power are the
//! largest over those excitations (J11-J14, in physical units); J15-J17 count devices, sensors
//! and controller states ([`Counts`]).

use plumb_structure::metrics::{drift_ratios, peaks, ratios_to_baseline, reductions_percent, rms};
use serde::{Deserialize, Serialize};

use crate::AssessError;

/// Standard gravity (m/s^2), for the building's weight.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// A peak response counts as raised above the uncontrolled one when their ratio exceeds this
/// (1 %: a controller that barely acts moves the peaks by far less).
pub const RAISED: f64 = 1.01;

/// What the criteria read of a building: its floor masses (floor 1 first) and story heights.
#[derive(Debug, Clone, Copy)]
pub struct Building<'a> {
    pub masses_kg: &'a [f64],
    pub heights_m: &'a [f64],
}

impl Building<'_> {
    /// The building's weight g sum_i m_i (N).
    pub fn weight_n(&self) -> f64 {
        STANDARD_GRAVITY * self.masses_kg.iter().sum::<f64>()
    }
}

/// The histories of a run, one `Vec` per signal (plumb-structure's layout): story drifts (m),
/// absolute floor accelerations (m/s^2), the force of every story's actuator (N, as the device
/// delivered it; per story, empty when uncontrolled) and the story drift rates (m/s, per
/// story, e.g. plumb-sim's loops `with_rates` of plumb-structure's `drift_rates`; empty when
/// uncontrolled).
#[derive(Debug, Clone, Copy)]
pub struct Histories<'a> {
    pub drift_m: &'a [Vec<f64>],
    pub abs_acceleration_mps2: &'a [Vec<f64>],
    pub force_n: &'a [Vec<f64>],
    pub drift_rate_mps: &'a [Vec<f64>],
}

/// The benchmark measures of one run, before normalisation (summary.json `runs[].benchmark`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunMeasures {
    /// max over stories of the peak drift / story height.
    pub peak_drift_ratio: f64,
    /// The story of `peak_drift_ratio` (1-based).
    pub peak_drift_story: usize,
    /// max over floors of the peak absolute acceleration.
    pub peak_acceleration_mps2: f64,
    /// The floor of `peak_acceleration_mps2` (1-based).
    pub peak_acceleration_floor: usize,
    #[serde(rename = "peak_base_shear_N")]
    pub peak_base_shear_n: f64,
    /// max over stories of the RMS drift / story height.
    pub rms_drift_ratio: f64,
    /// max over floors of the RMS absolute acceleration.
    pub rms_acceleration_mps2: f64,
    #[serde(rename = "rms_base_shear_N")]
    pub rms_base_shear_n: f64,
    /// Largest actuator force over the building's weight (0 uncontrolled).
    pub peak_force_over_weight: f64,
    /// The story of that force (null uncontrolled).
    pub peak_force_story: Option<usize>,
    /// Largest drift across an actuator (0 uncontrolled).
    pub peak_stroke_m: f64,
    #[serde(rename = "peak_power_W")]
    pub peak_power_w: f64,
    #[serde(rename = "rms_power_W")]
    pub rms_power_w: f64,
    /// The ratios to the uncontrolled run under the same excitation; null when the
    /// excitation has no uncontrolled run.
    pub vs_uncontrolled: Option<Ratios>,
}

/// The six ratio criteria, each a controlled response over the uncontrolled one: J1-J3 of
/// the peaks (drift ratio, absolute acceleration, base shear), J7-J9 of the RMS values (null
/// where there is nothing to compare with).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RatioCriteria {
    pub peak_drift_ratio: Option<f64>,
    pub peak_acceleration: Option<f64>,
    pub peak_base_shear: Option<f64>,
    pub normed_drift_ratio: Option<f64>,
    pub normed_acceleration: Option<f64>,
    pub normed_base_shear: Option<f64>,
}

impl RatioCriteria {
    /// Each ratio the larger of the two (a null one gives way to the other).
    pub fn max(self, o: &Self) -> Self {
        Self {
            peak_drift_ratio: max_opt(self.peak_drift_ratio, o.peak_drift_ratio),
            peak_acceleration: max_opt(self.peak_acceleration, o.peak_acceleration),
            peak_base_shear: max_opt(self.peak_base_shear, o.peak_base_shear),
            normed_drift_ratio: max_opt(self.normed_drift_ratio, o.normed_drift_ratio),
            normed_acceleration: max_opt(self.normed_acceleration, o.normed_acceleration),
            normed_base_shear: max_opt(self.normed_base_shear, o.normed_base_shear),
        }
    }
}

/// A run's measures over the uncontrolled run's under the same excitation (null where the
/// uncontrolled value is 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ratios {
    /// The uncontrolled controller compared with.
    pub baseline: String,
    #[serde(flatten)]
    pub ratios: RatioCriteria,
}

/// J15-J17 of a controller: its actuators, the measurements it reads and its states (all 0
/// for the uncontrolled building).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Counts {
    pub devices: usize,
    pub sensors: usize,
    pub controller_order: usize,
}

/// The evaluation criteria of one controller (summary.json `criteria`): the ratios the
/// largest over its excitations (null when none of them has an uncontrolled run), force,
/// stroke and power the largest over its excitations, and the counts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControllerCriteria {
    pub controller: String,
    #[serde(flatten)]
    pub ratios: RatioCriteria,
    pub peak_force_over_weight: f64,
    pub peak_stroke_m: f64,
    #[serde(rename = "peak_power_W")]
    pub peak_power_w: f64,
    #[serde(rename = "normed_power_W")]
    pub normed_power_w: f64,
    pub devices: usize,
    pub sensors: usize,
    pub controller_order: usize,
}

/// The largest value and its (1-based) position (0 and 1 for an empty or all-zero list).
fn argmax(v: &[f64]) -> (f64, usize) {
    v.iter().enumerate().fold(
        (0.0, 1),
        |(m, at), (i, &x)| if x > m { (x, i + 1) } else { (m, at) },
    )
}

/// The base shear history V(t) = sum_i m_i a_i(t) (N), from the floor masses and absolute
/// accelerations.
pub fn base_shear(masses_kg: &[f64], abs_acc: &[Vec<f64>]) -> Vec<f64> {
    let len = abs_acc.first().map_or(0, Vec::len);
    let mut v = vec![0.0; len];
    for (m, a) in masses_kg.iter().zip(abs_acc) {
        v.iter_mut().zip(a).for_each(|(s, x)| *s += m * x);
    }
    v
}

/// The power history P(t) = sum_l |f_l(t) v_l(t)| (W) of actuators in `stories` (1-based,
/// each within `drift_rate`), with `force_n` per story (N) and `drift_rate` per story (m/s).
pub fn power(stories: &[usize], force_n: &[Vec<f64>], drift_rate: &[Vec<f64>]) -> Vec<f64> {
    let len = drift_rate.first().map_or(0, Vec::len);
    let mut p = vec![0.0; len];
    for &s in stories {
        let (f, v) = (&force_n[s - 1], &drift_rate[s - 1]);
        p.iter_mut()
            .zip(f.iter().zip(v))
            .for_each(|(p, (f, v))| *p += (f * v).abs());
    }
    p
}

/// The drift rates of the stories (m/s, story 1 first) as the differences of the floor
/// velocities relative to the ground, `v_j - v_(j-1)` with `v_0 = 0`: the drift rates when no
/// input enters the displacement rows (for histories recorded without the rates themselves).
pub fn velocity_differences(velocity: &[Vec<f64>]) -> Vec<Vec<f64>> {
    (0..velocity.len())
        .map(|j| match j {
            0 => velocity[0].clone(),
            _ => velocity[j]
                .iter()
                .zip(&velocity[j - 1])
                .map(|(v, below)| v - below)
                .collect(),
        })
        .collect()
}

/// The benchmark measures of a run of `building` with `histories` (ratios not yet attached);
/// `actuator_stories` (1-based) are the stories whose actuators act, empty for an uncontrolled
/// run (force, stroke and power 0 then).
///
/// Errors: an empty, ragged or non-finite history, a height that is not positive, or an
/// actuator story outside the force or drift-rate histories.
pub fn measures(
    building: &Building,
    histories: &Histories,
    actuator_stories: &[usize],
) -> Result<RunMeasures, AssessError> {
    let heights = building.heights_m;
    let (drift, acc) = (histories.drift_m, histories.abs_acceleration_mps2);
    let peak_drift = drift_ratios(&peaks(drift, "drift")?, heights)?;
    let rms_drift = drift_ratios(&rms(drift, "drift")?, heights)?;
    let (peak_drift_ratio, peak_drift_story) = argmax(&peak_drift);
    let (peak_acc, peak_acc_floor) = argmax(&peaks(acc, "acceleration")?);
    let (rms_acc, _) = argmax(&rms(acc, "acceleration")?);
    let shear = [base_shear(building.masses_kg, acc)];
    let (peak_shear, _) = argmax(&peaks(&shear, "base shear")?);
    let (rms_shear, _) = argmax(&rms(&shear, "base shear")?);
    let (mut over_weight, mut force_story, mut stroke, mut peak_p, mut rms_p) =
        (0.0, None, 0.0, 0.0, 0.0);
    if let Some(&first) = actuator_stories.first() {
        let stories = actuator_stories;
        let (force, rate) = (histories.force_n, histories.drift_rate_mps);
        let n = force.len().min(rate.len()).min(drift.len());
        if let Some(&story) = stories.iter().find(|&&s| s == 0 || s > n) {
            return Err(AssessError::Story { story, stories: n });
        }
        let peak_force = peaks(force, "force")?;
        let (f, s) = stories
            .iter()
            .map(|&s| (peak_force[s - 1], s))
            .fold((0.0, first), |a, b| if b.0 > a.0 { b } else { a });
        over_weight = f / building.weight_n();
        force_story = Some(s);
        let story_drift: Vec<Vec<f64>> = stories.iter().map(|&s| drift[s - 1].clone()).collect();
        stroke = argmax(&peaks(&story_drift, "stroke")?).0;
        let p = [power(stories, force, rate)];
        peak_p = argmax(&peaks(&p, "power")?).0;
        rms_p = argmax(&rms(&p, "power")?).0;
    }
    Ok(RunMeasures {
        peak_drift_ratio,
        peak_drift_story,
        peak_acceleration_mps2: peak_acc,
        peak_acceleration_floor: peak_acc_floor,
        peak_base_shear_n: peak_shear,
        rms_drift_ratio: argmax(&rms_drift).0,
        rms_acceleration_mps2: rms_acc,
        rms_base_shear_n: rms_shear,
        peak_force_over_weight: over_weight,
        peak_force_story: force_story,
        peak_stroke_m: stroke,
        peak_power_w: peak_p,
        rms_power_w: rms_p,
        vs_uncontrolled: None,
    })
}

/// x / base by plumb-structure's ratio rule, null where the base is not positive.
fn ratio(x: f64, base: f64) -> Option<f64> {
    (base > 0.0)
        .then(|| ratios_to_baseline(&[x], &[base]).ok())
        .flatten()
        .map(|r| r[0])
}

/// The ratios of `m` to the uncontrolled run's measures `base` (named `baseline`).
pub fn ratios(m: &RunMeasures, base: &RunMeasures, baseline: &str) -> Ratios {
    Ratios {
        baseline: baseline.to_owned(),
        ratios: RatioCriteria {
            peak_drift_ratio: ratio(m.peak_drift_ratio, base.peak_drift_ratio),
            peak_acceleration: ratio(m.peak_acceleration_mps2, base.peak_acceleration_mps2),
            peak_base_shear: ratio(m.peak_base_shear_n, base.peak_base_shear_n),
            normed_drift_ratio: ratio(m.rms_drift_ratio, base.rms_drift_ratio),
            normed_acceleration: ratio(m.rms_acceleration_mps2, base.rms_acceleration_mps2),
            normed_base_shear: ratio(m.rms_base_shear_n, base.rms_base_shear_n),
        },
    }
}

/// Per floor (story), the reduction 100 (1 - x / base) in % by plumb-structure's
/// [`reductions_percent`], null where the base is not positive.
pub fn reductions(x: &[f64], base: &[f64]) -> Vec<Option<f64>> {
    x.iter()
        .zip(base)
        .map(|(&x, &b)| {
            (b > 0.0)
                .then(|| reductions_percent(&[x], &[b]).ok())
                .flatten()
                .map(|r| r[0])
        })
        .collect()
}

fn max_opt(acc: Option<f64>, x: Option<f64>) -> Option<f64> {
    match (acc, x) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    }
}

/// The criteria of controller `controller` from the measures of its runs (ratios attached
/// where there is a baseline) and its counts.
pub fn controller_criteria<'a>(
    controller: &str,
    runs: impl IntoIterator<Item = &'a RunMeasures>,
    counts: Counts,
) -> ControllerCriteria {
    let mut out = ControllerCriteria {
        controller: controller.to_owned(),
        ratios: RatioCriteria::default(),
        peak_force_over_weight: 0.0,
        peak_stroke_m: 0.0,
        peak_power_w: 0.0,
        normed_power_w: 0.0,
        devices: counts.devices,
        sensors: counts.sensors,
        controller_order: counts.controller_order,
    };
    for m in runs {
        if let Some(q) = &m.vs_uncontrolled {
            out.ratios = out.ratios.max(&q.ratios);
        }
        out.peak_force_over_weight = out.peak_force_over_weight.max(m.peak_force_over_weight);
        out.peak_stroke_m = out.peak_stroke_m.max(m.peak_stroke_m);
        out.peak_power_w = out.peak_power_w.max(m.peak_power_w);
        out.normed_power_w = out.normed_power_w.max(m.rms_power_w);
    }
    out
}
