//! D-scaling fits: known stable minimum-phase filters are recovered from their magnitudes,
//! realisations reproduce the magnitudes, and the inverse realisation inverts.

use faer::c64;
use plumb_robust::{fit_dscaling, DFilter, Section};

fn grid() -> Vec<f64> {
    let mut w: Vec<f64> = (0..=80)
        .map(|k| 10f64.powf(-1.0 + 4.0 * k as f64 / 80.0))
        .collect();
    w.insert(0, 0.0);
    w
}

fn rms_log_error(f: &DFilter, w: &[f64], d: &[f64]) -> f64 {
    let s: f64 = w
        .iter()
        .zip(d)
        .map(|(&w, &d)| (f.magnitude(w) / d).ln().powi(2))
        .sum();
    (s / w.len() as f64).sqrt()
}

#[test]
fn known_filters_are_recovered() {
    let w = grid();
    let ones = vec![1.0; w.len()];
    let cases = [
        DFilter::constant(3.5),
        DFilter {
            gain: 0.2,
            sections: vec![Section::First {
                zero: 0.5,
                pole: 40.0,
            }],
        },
        DFilter {
            gain: 2.0,
            sections: vec![Section::Second {
                a1: 2.0 * 0.3 * 6.0,
                a0: 36.0,
                b1: 2.0 * 0.8 * 20.0,
                b0: 400.0,
            }],
        },
        DFilter {
            gain: 1.0,
            sections: vec![Section::Second {
                a1: 11.0,
                a0: 10.0, // (s + 1)(s + 10)
                b1: 0.55,
                b0: 0.05, // (s + 0.05)(s + 0.5)
            }],
        },
    ];
    for (i, f) in cases.iter().enumerate() {
        let d: Vec<f64> = w.iter().map(|&x| f.magnitude(x)).collect();
        let fit = fit_dscaling(&w, &d, &ones, 2, 0.0).unwrap();
        let e = rms_log_error(&fit, &w, &d);
        assert!(e < 1e-6, "case {i}: RMS log error {e:e}, fit {fit:?}");
        // With a tolerance the lowest adequate order is chosen.
        let lean = fit_dscaling(&w, &d, &ones, 2, 1e-3).unwrap();
        assert!(
            lean.order() <= f.order(),
            "case {i}: lean order {}",
            lean.order()
        );
    }
    // Order 3 and 4 fits of a product of sections.
    let f = DFilter {
        gain: 0.7,
        sections: vec![
            Section::Second {
                a1: 1.0,
                a0: 4.0,
                b1: 6.0,
                b0: 9.0,
            },
            Section::First {
                zero: 50.0,
                pole: 5.0,
            },
        ],
    };
    let d: Vec<f64> = w.iter().map(|&x| f.magnitude(x)).collect();
    let fit = fit_dscaling(&w, &d, &ones, 3, 0.0).unwrap();
    assert!(
        rms_log_error(&fit, &w, &d) < 1e-3,
        "order 3: {:e}",
        rms_log_error(&fit, &w, &d)
    );
    let low = fit_dscaling(&w, &d, &ones, 1, 0.0).unwrap();
    assert!(rms_log_error(&low, &w, &d) > 10.0 * rms_log_error(&fit, &w, &d));
}

#[test]
fn realisations_are_stable_minimum_phase_and_match_the_magnitude() {
    let f = DFilter {
        gain: 3.0,
        sections: vec![
            Section::Second {
                a1: 0.6,
                a0: 25.0,
                b1: 30.0,
                b0: 100.0,
            },
            Section::First {
                zero: 0.2,
                pole: 2.0,
            },
        ],
    };
    let fwd = f.state_space(false).unwrap();
    let inv = f.state_space(true).unwrap();
    assert_eq!(fwd.nstates(), 3);
    assert!(fwd.is_stable().unwrap() && inv.is_stable().unwrap());
    let prod = fwd.series(&inv).unwrap();
    for w in [0.0, 0.1, 1.0, 5.0, 12.0, 300.0] {
        let g = fwd.freqresp(w).unwrap()[(0, 0)];
        assert!((g.norm() / f.magnitude(w) - 1.0).abs() < 1e-12, "w {w}");
        let one = prod.freqresp(w).unwrap()[(0, 0)];
        assert!((one - c64::new(1.0, 0.0)).norm() < 1e-12, "w {w}: {one:?}");
    }
}

#[test]
fn weights_and_bad_data() {
    // A step in the data: weights decide which side the constant follows.
    let w = grid();
    let d: Vec<f64> = w
        .iter()
        .map(|&x| if x < 1.0 { 1.0 } else { 100.0 })
        .collect();
    let low: Vec<f64> = w.iter().map(|&x| if x < 1.0 { 1.0 } else { 0.0 }).collect();
    let fit = fit_dscaling(&w, &d, &low, 0, 0.0).unwrap();
    assert!((fit.gain - 1.0).abs() < 1e-12);
    assert!(fit_dscaling(&w, &d[..3], &low, 1, 0.0).is_err());
    let mut bad = d.clone();
    bad[4] = -1.0;
    assert!(fit_dscaling(&w, &bad, &low, 1, 0.0).is_err());
}
