//! The modal stiffness uncertainty of a general building as an LFT, against buildings built
//! another way: (1) closed with one delta on every mode, the reduced design model's LFT is the
//! modal truncation of the whole building with K scaled by (1 + r delta) (its own eigensolve,
//! compared by frequency response, which the modes' signs do not change); (2) closed with a
//! delta per mode, the LFT of a full building is the building whose K is assembled by nalgebra
//! from its own generalised eigenvectors with each w_i^2 scaled (same state coordinates, so
//! the state-space matrices compare directly).

use faer::Mat;
use nalgebra::{DMatrix, SymmetricEigen};
use plumb_lti::StateSpace;
use plumb_structure::presets::{benchmark20_building, seed_building};
use plumb_structure::{Actuators, Building, Damping, Floor, Sensor, UncertainParameter};
use plumb_sync::{Alpha, RegulatedOutputs};

/// z = [100 (I + T) q; u] on the floors, the generalised plant of `model`.
fn plant_parts(model: &plumb_structure::StructuralModel) -> (Mat<f64>, Mat<f64>, Vec<String>) {
    let reg = RegulatedOutputs::new(model.nfloors(), model.ncontrols())
        .coupled_error(Alpha::Scalar(1.0), 100.0)
        .effort(1.0)
        .build()
        .unwrap();
    (model.lift_floor_rows(&reg.c1).unwrap(), reg.d12, reg.names)
}

fn nominal_plant(model: &plumb_structure::StructuralModel) -> StateSpace {
    let (c1, d12, names) = plant_parts(model);
    model.generalised_plant(&[], &c1, &d12, &names).unwrap()
}

/// Largest entry-wise difference of the frequency responses at `freqs` over the largest entry.
fn response_gap(a: &StateSpace, b: &StateSpace, freqs: &[f64]) -> f64 {
    let mut worst = 0.0f64;
    for &w in freqs {
        let (ga, gb) = (a.freqresp(w).unwrap(), b.freqresp(w).unwrap());
        let mut scale = 0.0f64;
        let mut diff = 0.0f64;
        for i in 0..ga.nrows() {
            for j in 0..ga.ncols() {
                scale = scale.max(gb[(i, j)].norm());
                diff = diff.max((ga[(i, j)] - gb[(i, j)]).norm());
            }
        }
        worst = worst.max(diff / scale);
    }
    worst
}

fn sensors(floors: &[usize]) -> Vec<Sensor> {
    floors
        .iter()
        .map(|&f| Sensor::absolute_acceleration(f, 0.5))
        .collect()
}

/// The whole building's stiffness scaled by (1 + r delta), then truncated, against the
/// truncation's LFT closed with delta on every mode.
fn check_whole_building(b: &Building, modes: usize, act: &Actuators, sens: &[Sensor], tol: f64) {
    let r = 0.1;
    let reduced = b.modal_truncation(modes).unwrap().building;
    let unc = reduced.modal_stiffness_uncertainty(r).unwrap();
    assert_eq!(unc.ndelta(), modes);
    assert_eq!(
        unc.parameters[modes - 1],
        UncertainParameter::ModeStiffness {
            mode: modes,
            radius: r
        }
    );
    let model = reduced.model(act, sens).unwrap();
    let (c1, d12, names) = plant_parts(&model);
    let up = unc
        .generalised_plant(&model, &[], &c1, &d12, &names)
        .unwrap();
    let w1 = b.natural_frequencies().unwrap()[0];
    let freqs: Vec<f64> = [0.0, 0.3, 0.97, 1.0, 2.2, 4.0, 9.0]
        .iter()
        .map(|f| f * w1)
        .collect();
    for delta in [-1.0, -0.37, 0.6, 1.0] {
        let lft = up.upper_lft(&vec![delta; modes]).unwrap();
        let direct = b
            .scaled(1.0, 1.0 + r * delta, 1.0)
            .unwrap()
            .modal_truncation(modes)
            .unwrap()
            .building
            .model(act, sens)
            .unwrap();
        let gap = response_gap(&lft, &nominal_plant(&direct), &freqs);
        assert!(
            gap < tol,
            "delta {delta}: frequency responses differ by {gap:e}"
        );
    }
}

#[test]
fn reduced_lft_is_the_truncation_of_the_scaled_building() {
    let b = seed_building()
        .to_building()
        .with_damping(&Damping::Rayleigh {
            mode_i: 1,
            ratio_i: 0.02,
            mode_j: 3,
            ratio_j: 0.02,
        })
        .unwrap();
    let act = Actuators::every_story(5, 1e6).unwrap();
    // rounding of two eigensolves (seen 4.1e-14), 100x that
    check_whole_building(&b, 3, &act, &sensors(&[2, 5]), 4e-12);
}

#[test]
fn benchmark_frame_reduced_lft_is_the_truncation_of_the_scaled_frame() {
    let b = benchmark20_building().unwrap();
    let stories: Vec<usize> = (1..=b.nfloors()).collect();
    let act =
        Actuators::inter_story_devices(b.nfloors(), &stories, &vec![1; b.nfloors()], 1e6).unwrap();
    // rounding of two eigensolves of the 291-DOF frame (seen 2.4e-12), 100x that
    check_whole_building(&b, 6, &act, &sensors(&[4, 12, 20]), 2.4e-10);
}

#[test]
fn per_mode_lft_is_the_building_with_each_mode_stiffness_scaled() {
    let b = seed_building().to_building();
    let n = b.ndof();
    let r = 0.15;
    let delta = [0.5, -1.0, 0.3, 1.0, -0.2];
    // K(delta) = M Phi diag(w^2 (1 + r delta)) Phi' M from nalgebra's eigenvectors of
    // L^-1 K L^-T (M = L L')
    let to_na = |m: &Mat<f64>| DMatrix::from_fn(n, n, |i, j| m[(i, j)]);
    let (mm, kk) = (to_na(b.mass()), to_na(b.stiffness()));
    let l = mm.clone().cholesky().unwrap().l();
    let linv = l.clone().try_inverse().unwrap();
    let s = &linv * &kk * linv.transpose();
    let eig = SymmetricEigen::new((&s + s.transpose()) * 0.5);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let phi = linv.transpose() * &eig.eigenvectors;
    let mut scaled = DMatrix::zeros(n, n);
    for (rank, &i) in order.iter().enumerate() {
        scaled[(i, i)] = eig.eigenvalues[i] * (1.0 + r * delta[rank]);
    }
    let kd = &mm * &phi * scaled * phi.transpose() * &mm;
    let floors: Vec<Floor> = (0..n).map(|i| Floor::dof(format!("f{i}"), i)).collect();
    let direct = Building::new(
        b.mass().clone(),
        Mat::from_fn(n, n, |i, j| 0.5 * (kd[(i, j)] + kd[(j, i)])),
        vec![1.0; n],
        floors,
        b.heights(),
    )
    .unwrap()
    .with_damping(&Damping::Matrix(b.damping().clone()))
    .unwrap();
    let act = Actuators::every_story(n, 1e6).unwrap();
    let sens = sensors(&[1, 3, 5]);
    let model = b.model(&act, &sens).unwrap();
    let (c1, d12, names) = plant_parts(&model);
    let unc = b.modal_stiffness_uncertainty(r).unwrap();
    let up = unc
        .generalised_plant(&model, &[], &c1, &d12, &names)
        .unwrap();
    let lft = up.upper_lft(&delta).unwrap();
    let want = nominal_plant(&direct.model(&act, &sens).unwrap());
    let rel = |a: &Mat<f64>, b: &Mat<f64>| (a - b).norm_max() / b.norm_max();
    let gap = [
        rel(&lft.a, &want.a),
        rel(&lft.b, &want.b),
        rel(&lft.c, &want.c),
        rel(&lft.d, &want.d),
    ]
    .into_iter()
    .fold(0.0, f64::max);
    // rounding of the two assemblies of K(delta) (seen 4.5e-16), 100x that
    assert!(gap < 5e-14, "state-space matrices differ by {gap:e}");
    // and the directly built perturbed building is the same one
    let p = unc.perturbed_building(&delta).unwrap();
    let kgap = rel(p.stiffness(), direct.stiffness());
    // (seen 4.3e-16), 100x that
    assert!(kgap < 5e-14, "K(delta) differs by {kgap:e}");
}

#[test]
fn radius_outside_the_unit_interval_is_refused() {
    let b = seed_building().to_building();
    for r in [0.0, 1.0, -0.1, f64::NAN] {
        assert!(b.modal_stiffness_uncertainty(r).is_err(), "radius {r}");
    }
}
