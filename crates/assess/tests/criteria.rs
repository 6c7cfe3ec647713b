//! The benchmark criteria of a two-story building on a three-sample history, computed by hand.

use approx::assert_relative_eq;
use plumb_assess::criteria::*;

const M: [f64; 2] = [2.0e3, 1.0e3];
const H: [f64; 2] = [2.0, 4.0];

fn run(force_scale: f64) -> RunMeasures {
    let drift = vec![vec![0.0, 0.2, -0.4], vec![0.0, -1.0, 0.4]];
    let acc = vec![vec![1.0, -2.0, 0.0], vec![0.0, 3.0, -1.0]];
    let force = vec![vec![0.0; 3], vec![10.0, -20.0, 5.0]]
        .into_iter()
        .map(|f| f.into_iter().map(|x| x * force_scale).collect())
        .collect::<Vec<Vec<f64>>>();
    let velocity = vec![vec![0.0, 1.0, 2.0], vec![1.0, -1.0, 4.0]];
    let rate = velocity_differences(&velocity);
    let b = Building {
        masses_kg: &M,
        heights_m: &H,
    };
    let h = Histories {
        drift_m: &drift,
        abs_acceleration_mps2: &acc,
        force_n: &force,
        drift_rate_mps: &rate,
    };
    measures(&b, &h, &[2]).unwrap()
}

#[test]
fn measures_of_a_hand_computed_history() {
    let m = run(1.0);
    // peak drifts 0.4 / 2 and 1.0 / 4: story 2
    assert_relative_eq!(m.peak_drift_ratio, 0.25);
    assert_eq!(m.peak_drift_story, 2);
    // rms drift of story 2: sqrt((1 + 0.16) / 3) / 4 > story 1's sqrt(0.2 / 3) / 2
    assert_relative_eq!(
        m.rms_drift_ratio,
        (1.16f64 / 3.0).sqrt() / 4.0,
        epsilon = 1e-15
    );
    assert_relative_eq!(m.peak_acceleration_mps2, 3.0);
    assert_eq!(m.peak_acceleration_floor, 2);
    assert_relative_eq!(
        m.rms_acceleration_mps2,
        (10.0f64 / 3.0).sqrt(),
        epsilon = 1e-15
    );
    // V = 2000 a1 + 1000 a2 = [2000, -1000, -1000]
    assert_relative_eq!(m.peak_base_shear_n, 2000.0);
    assert_relative_eq!(
        m.rms_base_shear_n,
        2000.0f64.sqrt() * 1000.0f64.sqrt(),
        max_relative = 1e-15
    );
    // the actuator of story 2: |f| <= 20 N, W = g 3000 kg
    assert_relative_eq!(m.peak_force_over_weight, 20.0 / (STANDARD_GRAVITY * 3000.0));
    assert_eq!(m.peak_force_story, Some(2));
    assert_relative_eq!(m.peak_stroke_m, 1.0);
    // P = |f (v2 - v1)| = |[10, -20, 5] [1, -2, 2]| = [10, 40, 10]
    assert_relative_eq!(m.peak_power_w, 40.0);
    assert_relative_eq!(m.rms_power_w, 600.0f64.sqrt(), max_relative = 1e-15);
}

#[test]
fn an_uncontrolled_run_has_no_force_stroke_or_power() {
    let drift = vec![vec![0.1, -0.2]];
    let acc = vec![vec![1.0, 2.0]];
    let b = Building {
        masses_kg: &[1.0],
        heights_m: &[1.0],
    };
    let h = Histories {
        drift_m: &drift,
        abs_acceleration_mps2: &acc,
        force_n: &[],
        drift_rate_mps: &[],
    };
    let m = measures(&b, &h, &[]).unwrap();
    assert_eq!(
        (
            m.peak_force_over_weight,
            m.peak_force_story,
            m.peak_stroke_m,
            m.peak_power_w
        ),
        (0.0, None, 0.0, 0.0)
    );
    // a story outside the histories, a ragged or non-finite history: typed errors
    assert!(measures(&b, &h, &[2]).is_err());
    let bad = vec![vec![0.1, f64::NAN]];
    let h = Histories { drift_m: &bad, ..h };
    assert!(measures(&b, &h, &[]).is_err());
}

#[test]
fn ratios_and_criteria_take_the_worst_excitation() {
    let base = {
        let mut m = run(0.0);
        m.peak_drift_ratio *= 2.0;
        m.peak_acceleration_mps2 = 0.0; // nothing to compare with
        m
    };
    let mut a = run(1.0);
    let mut b = run(2.0);
    a.vs_uncontrolled = Some(ratios(&a, &base, "none"));
    let mut base_b = base.clone();
    base_b.peak_drift_ratio = 0.3125;
    b.vs_uncontrolled = Some(ratios(&b, &base_b, "none"));
    let q = a.vs_uncontrolled.as_ref().unwrap();
    assert_eq!(q.ratios.peak_drift_ratio, Some(0.5));
    assert_eq!(q.ratios.peak_acceleration, None);
    assert_eq!(q.ratios.normed_base_shear, Some(1.0));
    let counts = Counts {
        devices: 1,
        sensors: 2,
        controller_order: 4,
    };
    let c = controller_criteria("k", [&a, &b], counts);
    // the larger of 0.25 / 0.5 and 0.25 / 0.3125
    assert_eq!(c.ratios.peak_drift_ratio, Some(0.8));
    assert_relative_eq!(c.peak_power_w, 80.0);
    assert_relative_eq!(c.peak_force_over_weight, 40.0 / (STANDARD_GRAVITY * 3000.0));
    assert_eq!((c.devices, c.sensors, c.controller_order), (1, 2, 4));
    assert_eq!(reductions(&[1.0, 2.0], &[2.0, 0.0]), vec![Some(50.0), None]);
}

#[test]
fn power_reads_the_drift_rates_as_given() {
    // Drift rates that are not the floor velocities' differences (an input on the
    // displacement rows): P = |f1 r1| + |f2 r2| = [|2 * 0.5| + |-1 * 3|, |4 * -1| + 0].
    let force = vec![vec![2.0, 4.0], vec![-1.0, 0.0]];
    let rate = vec![vec![0.5, -1.0], vec![3.0, 7.0]];
    assert_eq!(power(&[1, 2], &force, &rate), vec![4.0, 4.0]);
    assert_eq!(power(&[2], &force, &rate), vec![3.0, 0.0]);
    // v = [1, 3] on floor 1, [4, 2] on floor 2: drift rates [1, 3] and [3, -1]
    let v = vec![vec![1.0, 3.0], vec![4.0, 2.0]];
    assert_eq!(
        velocity_differences(&v),
        vec![vec![1.0, 3.0], vec![3.0, -1.0]]
    );
}
