//! Frequency-response data of closed loops: the largest singular value `sigma_max(G(jw))` of
//! each loop on one shared log-spaced grid (plumb-lti's `singular_values_at`), with the
//! H-infinity norm and its peak frequency of each stable loop (plumb-lti's `hinf_norm`,
//! Bruinsma-Steinbuch). The grid runs from a decade below the first natural frequency to a
//! decade above the last at [`PER_DECADE`] points per decade, widened to include the loops'
//! peaks, with the natural frequencies and the peaks on it.
//!
//! ```
//! use faer::mat;
//! use plumb_assess::freq::sigma_max_curves;
//! use plumb_lti::StateSpace;
//!
//! let g = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[1.0]], mat![[0.0]]).unwrap(); // 1 / (s + 1)
//! let (w, curves) = sigma_max_curves(&[g], &[1.0]).unwrap();
//! for (x, s) in w.iter().zip(&curves[0].sigma_max) {
//!     assert!((s - 1.0 / (1.0 + x * x).sqrt()).abs() < 1e-12);
//! }
//! assert!((curves[0].hinf.as_ref().unwrap().norm - 1.0).abs() < 1e-8);
//! ```

use plumb_lti::{HinfNorm, LtiError, StateSpace};

/// Grid points per decade of frequency.
pub const PER_DECADE: usize = 80;

/// One loop's curve.
#[derive(Debug, Clone)]
pub struct Curve {
    /// `sigma_max(G(jw))` at each grid frequency.
    pub sigma_max: Vec<f64>,
    /// The H-infinity norm, None when the loop is unstable.
    pub hinf: Option<HinfNorm>,
}

/// The error of [`sigma_max_curves`].
#[derive(Debug, thiserror::Error)]
pub enum FreqError {
    /// A step of plumb-lti failed: `poles`, `H-infinity norm`, `frequency response` or
    /// `singular values`.
    #[error("{what}: {source}")]
    Lti {
        what: &'static str,
        #[source]
        source: LtiError,
    },
    /// Loop `system` has a non-finite singular value at `frequency` rad/s.
    #[error("loop {system}: a non-finite singular value at {frequency} rad/s")]
    NonFinite { system: usize, frequency: f64 },
}

/// Log-spaced frequencies from a decade below the first natural frequency to a decade above
/// the last, widened to include `extra` (peak frequencies), with the natural frequencies and
/// `extra` themselves on the grid (sorted, duplicates within 1e-12 relative removed).
pub fn grid(natural: &[f64], extra: &[f64]) -> Vec<f64> {
    let lo0 = natural.first().copied().unwrap_or(1.0) / 10.0;
    let hi0 = natural.last().copied().unwrap_or(1.0) * 10.0;
    let lo = extra.iter().fold(lo0, |a, &x| a.min(x / 2.0));
    let hi = extra.iter().fold(hi0, |a, &x| a.max(x * 2.0));
    let (l0, l1) = (lo.log10(), hi.log10());
    let m = ((l1 - l0) * PER_DECADE as f64).ceil().max(1.0) as usize;
    let mut w: Vec<f64> = (0..=m)
        .map(|k| 10f64.powf(l0 + (l1 - l0) * k as f64 / m as f64))
        .chain(natural.iter().copied())
        .chain(extra.iter().copied())
        .collect();
    w.sort_by(f64::total_cmp);
    w.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    w
}

/// The grid of the loops `systems` (natural frequencies `natural`, rad/s, increasing) and each
/// loop's curve on it.
pub fn sigma_max_curves(
    systems: &[StateSpace],
    natural: &[f64],
) -> Result<(Vec<f64>, Vec<Curve>), FreqError> {
    let lti = |what| move |source| FreqError::Lti { what, source };
    let mut norms = Vec::with_capacity(systems.len());
    for sys in systems {
        let stable = sys.is_stable().map_err(lti("poles"))?;
        norms.push(if stable {
            Some(sys.hinf_norm().map_err(lti("H-infinity norm"))?)
        } else {
            None
        });
    }
    let peaks: Vec<f64> = norms
        .iter()
        .filter_map(|h| h.as_ref().map(|h| h.peak_frequency))
        .filter(|w| w.is_finite() && *w > 0.0)
        .collect();
    let w = grid(natural, &peaks);
    let mut curves = Vec::with_capacity(systems.len());
    for (i, (sys, hinf)) in systems.iter().zip(norms).enumerate() {
        let fr = sys
            .frequency_response()
            .map_err(lti("frequency response"))?;
        let sigma_max: Vec<f64> = w
            .iter()
            .map(|&x| {
                fr.singular_values_at(x)
                    .map(|s| s.first().copied().unwrap_or(0.0))
            })
            .collect::<Result<_, _>>()
            .map_err(lti("singular values"))?;
        if let Some(bad) = sigma_max.iter().position(|s| !s.is_finite()) {
            return Err(FreqError::NonFinite {
                system: i,
                frequency: w[bad],
            });
        }
        curves.push(Curve { sigma_max, hinf });
    }
    Ok((w, curves))
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    /// w_n^2 / (s^2 + 2 zeta w_n s + w_n^2): resonant peak 1 / (2 zeta sqrt(1 - zeta^2)) at
    /// w_n sqrt(1 - 2 zeta^2) (zeta < 1 / sqrt(2)).
    #[test]
    fn second_order_peak_matches_closed_form() {
        let (wn, z) = (3.0, 0.05);
        let g = StateSpace::new(
            mat![[0.0, 1.0], [-wn * wn, -2.0 * z * wn]],
            mat![[0.0], [wn * wn]],
            mat![[1.0, 0.0]],
            mat![[0.0]],
        )
        .unwrap();
        let (w, c) = sigma_max_curves(&[g], &[wn]).unwrap();
        let h = c[0].hinf.as_ref().unwrap();
        let peak = 1.0 / (2.0 * z * (1.0 - z * z).sqrt());
        let wp = wn * (1.0 - 2.0 * z * z).sqrt();
        // hinf_norm's relative tolerance is 1e-9; the peak frequency is flat to second order
        assert!((h.norm - peak).abs() < 1e-7 * peak);
        assert!((h.peak_frequency - wp).abs() < 1e-3 * wp);
        // the peak and the natural frequency are on the grid, a decade either side
        // (a grid point within 1e-12 of one stands for it)
        let on = |v: f64| w.iter().any(|x| (x - v).abs() <= 1e-12 * v);
        assert!(on(h.peak_frequency) && on(wn));
        assert!((w[0] - wn / 10.0).abs() < 1e-12 && (w[w.len() - 1] - 10.0 * wn).abs() < 1e-9);
        // |G(j w)| = w_n^2 / sqrt((w_n^2 - w^2)^2 + (2 zeta w_n w)^2)
        for (x, s) in w.iter().zip(&c[0].sigma_max) {
            let exact = wn * wn / ((wn * wn - x * x).powi(2) + (2.0 * z * wn * x).powi(2)).sqrt();
            assert!((s - exact).abs() < 1e-10 * exact);
        }
    }

    #[test]
    fn unstable_loop_has_a_curve_and_no_norm() {
        let g = StateSpace::new(mat![[1.0]], mat![[1.0]], mat![[1.0]], mat![[0.0]]).unwrap();
        let (w, c) = sigma_max_curves(&[g], &[1.0]).unwrap();
        assert!(c[0].hinf.is_none());
        // |1 / (j w - 1)| = 1 / sqrt(1 + w^2)
        assert!((c[0].sigma_max[0] - 1.0 / (1.0 + w[0] * w[0]).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn grid_has_the_density_and_the_extra_points() {
        let w = grid(&[1.0, 10.0], &[500.0]);
        // 0.1 to 1000 rad/s: 4 decades at 80 points, plus 500 (1 and 10 are grid points)
        assert_eq!(w.len(), 4 * PER_DECADE + 1 + 1);
        assert!(w.windows(2).all(|p| p[1] > p[0]));
        assert!(w.iter().any(|x| (x - 500.0).abs() <= 1e-12 * 500.0));
    }
}
