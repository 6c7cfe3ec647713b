//! Story stiffnesses read off K, and the story-force maps against the equations of motion
//! written out by hand (nalgebra as the oracle for M^-1).
#![allow(clippy::needless_range_loop)]

use faer::Mat;
use plumb_structure::presets::{
    seed_actuators, seed_building, seed_sensors, SEED_HEIGHTS, SEED_MASSES, SEED_STIFFNESSES,
};
use plumb_structure::{shear_stiffness, Actuators, Sensor, ShearBuilding, StructureError};

#[test]
fn story_stiffnesses_of_a_shear_building() {
    let ks = seed_building().story_stiffnesses().unwrap();
    for (k, s) in ks.iter().zip(SEED_STIFFNESSES) {
        assert!((k - s).abs() <= 1e-12 * s, "{k} vs {s}");
    }
    // One floor.
    let one = ShearBuilding::from_stories(&[1e5], &[2e7], &[3.0]).unwrap();
    assert_eq!(one.story_stiffnesses().unwrap(), vec![2e7]);
    // A stiffness matrix that is not a shear building's: coupling floors 1 and 3.
    let mut k = shear_stiffness(&SEED_STIFFNESSES);
    k[(0, 2)] = -1e6;
    k[(2, 0)] = -1e6;
    k[(0, 0)] += 1e6;
    k[(2, 2)] += 1e6;
    let m = Mat::from_fn(5, 5, |i, j| if i == j { SEED_MASSES[i] } else { 0.0 });
    let b = ShearBuilding::from_matrices(m, k, &SEED_HEIGHTS).unwrap();
    assert!(matches!(
        b.story_stiffnesses(),
        Err(StructureError::Numerical { .. })
    ));
}

#[test]
fn story_force_maps_follow_the_equations_of_motion() {
    let b = seed_building();
    // Accelerometers on floors 1, 3, 5 and a drift sensor in story 2.
    let mut sensors = seed_sensors();
    sensors.push(Sensor::drift(2, 0.0));
    let model = b.model(&seed_actuators(), &sensors).unwrap();
    let maps = b.story_force_maps(&model).unwrap();
    let n = 5;
    // M^-1 by nalgebra.
    let mi = nalgebra::DMatrix::from_fn(n, n, |i, j| b.mass()[(i, j)])
        .try_inverse()
        .unwrap();
    // A story force s_j: +s_j on floor j, -s_j on floor j-1 (floors 1-based).
    for j in 0..n {
        let mut f = nalgebra::DVector::zeros(n);
        f[j] = 1.0;
        if j > 0 {
            f[j - 1] = -1.0;
        }
        let acc = &mi * f;
        for i in 0..n {
            assert_eq!(maps.state[(i, j)], 0.0);
            let e = (maps.state[(n + i, j)] - acc[i]).abs();
            assert!(e <= 1e-12 * acc.amax(), "state ({i}, {j})");
            // Absolute acceleration rows of the physical outputs.
            assert!((maps.physical[(2 * n + i, j)] - acc[i]).abs() <= 1e-12 * acc.amax());
        }
        // Accelerometers see the floor's acceleration; the drift sensor sees nothing.
        for (r, floor) in [(0, 1), (1, 3), (2, 5)] {
            assert!((maps.sensors[(r, j)] - acc[floor - 1]).abs() <= 1e-12 * acc.amax());
        }
        assert_eq!(maps.sensors[(3, j)], 0.0);
    }
    // Physical rows other than the accelerations are zero; 4n + nu rows.
    assert_eq!(maps.physical.nrows(), 4 * n + 5);
    for i in (0..2 * n).chain(3 * n..4 * n + 5) {
        for j in 0..n {
            assert_eq!(maps.physical[(i, j)], 0.0);
        }
    }
    // Drift and drift rate of a state.
    let x: Vec<f64> = (0..2 * n).map(|i| (i as f64 + 1.0).sin()).collect();
    for j in 0..n {
        let d: f64 = (0..2 * n).map(|c| maps.drift[(j, c)] * x[c]).sum();
        let dr: f64 = (0..2 * n).map(|c| maps.drift_rate[(j, c)] * x[c]).sum();
        let prev = |o: usize| if j > 0 { x[o + j - 1] } else { 0.0 };
        assert!((d - (x[j] - prev(0))).abs() < 1e-15);
        assert!((dr - (x[n + j] - prev(n))).abs() < 1e-15);
    }
    // A model of another building is refused.
    let other = ShearBuilding::from_stories(&[1e5; 3], &[1e7; 3], &[3.0; 3]).unwrap();
    let m3 = other
        .model(&Actuators::every_story(3, 1.0).unwrap(), &[])
        .unwrap();
    assert!(b.story_force_maps(&m3).is_err());
}
