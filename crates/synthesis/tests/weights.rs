//! `smallest_passing_weight` against a closed form: the scalar LQR gain
//! `K = (a + sqrt(a^2 + b^2 q / r)) / b` (the stabilising root of `2 a X - X^2 b^2 / r + q = 0`,
//! `K = b X / r`) falls with the effort weight w (r = w^2), so the smallest weight with
//! `K <= k_max` is `w* = b sqrt(q) / sqrt((b k_max - a)^2 - a^2)`.

use faer::mat;
use plumb_synthesis::lqr;
use plumb_synthesis::{
    smallest_passing_weight, smallest_passing_weight_with, WeightSearchError, WeightSearchOptions,
};

fn gain(a: f64, b: f64, w: f64) -> f64 {
    let s = lqr(
        mat![[a]].as_ref(),
        mat![[b]].as_ref(),
        mat![[1.0]].as_ref(),
        mat![[w * w]].as_ref(),
        None,
    )
    .unwrap();
    s.k[(0, 0)]
}

#[test]
fn lqr_gain_limit_gives_the_closed_form_weight() {
    for (a, b, k_max, start) in [
        (0.5_f64, 2.0_f64, 3.0_f64, 1.0_f64),
        (-1.0, 1.0, 0.5, 1.0),
        (2.0, 0.5, 20.0, 1e-2),
    ] {
        let exact = b / ((b * k_max - a).powi(2) - a * a).sqrt();
        // the closed form against plumb's CARE: K(w*) = k_max
        assert!((gain(a, b, exact) / k_max - 1.0).abs() < 1e-9);
        let opts = WeightSearchOptions::default().with_ratio_tol(0.01);
        let r = smallest_passing_weight_with(start, &opts, |w| Ok::<_, ()>(gain(a, b, w) <= k_max))
            .unwrap();
        assert!(r.passed);
        assert!(gain(a, b, r.weight) <= k_max, "the weight returned passes");
        // within the bisection's resolution above the exact weight
        assert!(
            r.weight >= exact * (1.0 - 1e-12) && r.weight <= exact * 1.01,
            "{} vs {exact}",
            r.weight
        );
        let below = r.failing_below.unwrap();
        assert!(below < exact && r.weight / below <= 1.01);
        assert!(r.tried.iter().all(|&(w, p)| p == (gain(a, b, w) <= k_max)));
    }
}

#[test]
fn range_ends_and_bad_options() {
    let opts = WeightSearchOptions::default().with_min(0.5).with_max(8.0);
    // never passes: the largest weight tried, not passed
    let r = smallest_passing_weight_with(1.0, &opts, |_| Ok::<_, ()>(false)).unwrap();
    assert!(!r.passed);
    assert_eq!(r.weight, 8.0);
    // always passes: the range's lower end, nothing failing below it
    let r = smallest_passing_weight_with(1.0, &opts, |_| Ok::<_, ()>(true)).unwrap();
    assert!(r.passed && r.failing_below.is_none());
    assert_eq!(r.weight, 0.5);
    // the test's own error comes back as it is
    let e = smallest_passing_weight_with(1.0, &opts, |_| Err::<bool, _>("no design")).unwrap_err();
    assert_eq!(e, WeightSearchError::Test("no design"));
    // the evaluations are bounded before the work starts
    let mut n = 0;
    let mut few = WeightSearchOptions::default();
    few.max_evaluations = 3;
    let r = smallest_passing_weight_with(1.0, &few, |w| {
        n += 1;
        Ok::<_, ()>(w > 1e3)
    })
    .unwrap();
    assert!(n <= 3 && !r.passed);
    for bad in [
        WeightSearchOptions::default().with_min(2.0),
        WeightSearchOptions::default().with_max(0.5),
        WeightSearchOptions::default().with_ratio_tol(0.0),
    ] {
        assert!(matches!(
            smallest_passing_weight_with(1.0, &bad, |_| Ok::<_, ()>(true)),
            Err(WeightSearchError::InvalidOption { .. })
        ));
    }
    assert!(smallest_passing_weight_with(f64::NAN, &opts, |_| Ok::<_, ()>(true)).is_err());
}

#[test]
fn the_plain_search_takes_the_documented_range() {
    // default range 1e-6 to 1e6 times the start: its ends are what an always-passing and a
    // never-passing test return
    let low = smallest_passing_weight(2.0, |_| Ok::<_, ()>(true)).unwrap();
    assert!(low.passed && (low.weight / 2e-6 - 1.0).abs() < 1e-12);
    let high = smallest_passing_weight(2.0, |_| Ok::<_, ()>(false)).unwrap();
    assert!(!high.passed && (high.weight / 2e6 - 1.0).abs() < 1e-12);
    let test = |w: f64| Ok::<_, ()>(w >= 0.3);
    let plain = smallest_passing_weight(1.0, test).unwrap();
    assert_eq!(
        plain,
        smallest_passing_weight_with(1.0, &Default::default(), test).unwrap()
    );
    // the default 5 % resolution; a finer one takes more tests and lands closer
    assert!(plain.weight >= 0.3 && plain.weight <= 0.3 * 1.05);
    let fine = WeightSearchOptions::default().with_ratio_tol(1e-3);
    let r = smallest_passing_weight_with(1.0, &fine, test).unwrap();
    assert!(r.weight >= 0.3 && r.weight <= 0.3 * 1.001 && r.tried.len() > plain.tried.len());
}
