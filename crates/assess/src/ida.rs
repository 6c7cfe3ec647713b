//! Incremental dynamic analysis (Vamvatsikos & Cornell 2002, "Incremental dynamic analysis",
//! *Earthquake Eng. Struct. Dyn.* 31(3), 491-514): the intensity of a record ([`intensity_g`]:
//! PGA or the pseudo-spectral acceleration Sa(T, zeta), plumb-excitation's Nigam-Jennings
//! spectrum), the peak drift ratio of a run ([`peak_drift_ratio`]), and the exact scaling of a
//! linear loop: simulated once from rest, its response to `s a_g(t)` is `s` times its response
//! to `a_g(t)`, so the peak drift ratio at intensity x is the unscaled one times x / IM(a_g)
//! ([`scaled_drift_ratios`]). Fractiles over motions with collapses:
//! [`crate::stats::fractile_with_collapse`]; fragility fits: [`crate::fragility`].

use plumb_excitation::spectrum::pseudo_spectral_acceleration;
use plumb_excitation::{Record, G};
use plumb_structure::metrics::drift_ratios;

use crate::AssessError;

/// The intensity measure of a ground motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IntensityMeasure {
    /// Peak ground acceleration.
    Pga,
    /// The pseudo-spectral acceleration of a linear oscillator of this period and damping.
    Sa { period_s: f64, damping_ratio: f64 },
}

/// The intensity of record `r` in g (positive and finite, else an error).
///
/// ```
/// use plumb_assess::ida::{intensity_g, IntensityMeasure};
/// let r = plumb_excitation::default_record().unwrap();
/// let pga = intensity_g(&IntensityMeasure::Pga, &r).unwrap();
/// assert!((pga - 0.28).abs() < 0.01); // El Centro 1940 N-S
/// ```
pub fn intensity_g(measure: &IntensityMeasure, r: &Record) -> Result<f64, AssessError> {
    let x = match measure {
        IntensityMeasure::Pga => r.pga_g(),
        IntensityMeasure::Sa {
            period_s,
            damping_ratio,
        } => pseudo_spectral_acceleration(r, *period_s, *damping_ratio)? / G,
    };
    if !(x.is_finite() && x > 0.0) {
        return Err(AssessError::Intensity(x));
    }
    Ok(x)
}

/// The peak drift ratio of a run: the largest story drift over its story height
/// (plumb-structure's [`drift_ratios`]), 0 for a building at rest.
pub fn peak_drift_ratio(peak_drift_m: &[f64], heights_m: &[f64]) -> Result<f64, AssessError> {
    Ok(drift_ratios(peak_drift_m, heights_m)?
        .into_iter()
        .fold(0.0, f64::max))
}

/// The peak drift ratios of a linear loop at intensities `intensities` (the unit of `im`),
/// from its peak drift ratio `r0` under the unscaled record of intensity `im`: r0 x / im.
pub fn scaled_drift_ratios(r0: f64, im: f64, intensities: &[f64]) -> Vec<f64> {
    intensities.iter().map(|x| r0 * (x / im)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drift_ratio_is_the_largest_story_ratio() {
        let r = peak_drift_ratio(&[0.01, 0.03, 0.02], &[4.0, 3.0, 3.0]).unwrap();
        assert_eq!(r, 0.01);
        assert!(peak_drift_ratio(&[0.01], &[0.0]).is_err());
    }

    #[test]
    fn the_pga_of_a_scaled_record_scales() {
        let mut r = plumb_excitation::default_record().unwrap();
        let im = intensity_g(&IntensityMeasure::Pga, &r).unwrap();
        let peak = r.accel_mps2.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        assert_eq!(im, peak / G);
        r.accel_mps2.iter_mut().for_each(|a| *a *= 0.0);
        assert!(matches!(
            intensity_g(&IntensityMeasure::Pga, &r),
            Err(AssessError::Intensity(_))
        ));
        assert_eq!(
            scaled_drift_ratios(0.01, 0.5, &[0.25, 1.0]),
            vec![0.005, 0.02]
        );
    }
}
