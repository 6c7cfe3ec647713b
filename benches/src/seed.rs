//! The seed preset's generalised plant (docs/SEED.md), assembled
//! by hand from the published numbers, plus uniform shear buildings of any height for the
//! scaling table.
//!
//! This is deliberately independent of plumb-structure and plumb-sync: the benches test
//! `tests::hand_built_seed_matches_plumb_structure` compares the two when both are available.
//!
//! Plant (x = [q; q'], q relative to the ground):
//! `M q'' + C q' + K q = -M 1 a_g + P u * 1e6` with `P` the inter-story placement (u_j pushes
//! floor j, pulls floor j-1) and u in MN. `w = [a_g; noise of each sensor]`, `u` = story forces,
//! `z = [100 (I + alpha T) q; u]`, `y` = absolute accelerations of the sensor floors
//! `+ 0.01 * noise`. Rayleigh damping C = a0 M + a1 K with ratio zeta in modes i and j
//! (Chopra, *Dynamics of Structures*, 4th ed., eq. 11.4.9).

use faer::{Mat, Side};
use plumb_lti::StateSpace;
use plumb_structure::{presets, Actuators, Damping, Sensor, ShearBuilding};
use plumb_sync::{Alpha, RegulatedOutputs};

/// Dense blocks of a generalised plant `[A | B1 B2; C1 | D11 D12; C2 | D21 D22]`.
#[derive(Clone, Debug)]
pub struct PlantMatrices {
    pub a: Mat<f64>,
    pub b: Mat<f64>,
    pub c: Mat<f64>,
    pub d: Mat<f64>,
    /// Number of measurements (the last rows of C).
    pub nmeas: usize,
    /// Number of controls (the last columns of B).
    pub ncon: usize,
}

/// Seed masses, floor 1 first (kg).
pub const SEED_MASSES: [f64; 5] = [215.2e3, 209.2e3, 207.0e3, 204.8e3, 266.1e3];
/// Seed inter-story stiffnesses, story 1 first (N/m).
pub const SEED_STIFFNESSES: [f64; 5] = [147e6, 113e6, 99e6, 89e6, 84e6];

/// Shear-building stiffness assembly.
pub fn shear_stiffness(k: &[f64]) -> Mat<f64> {
    let n = k.len();
    let mut km = Mat::zeros(n, n);
    for i in 0..n {
        km[(i, i)] = k[i] + if i + 1 < n { k[i + 1] } else { 0.0 };
        if i + 1 < n {
            km[(i, i + 1)] = -k[i + 1];
            km[(i + 1, i)] = -k[i + 1];
        }
    }
    km
}

/// Natural frequencies (rad/s, ascending) of a diagonal mass matrix and stiffness matrix.
pub fn natural_frequencies(m: &[f64], k: &Mat<f64>) -> Vec<f64> {
    let n = m.len();
    let s = Mat::from_fn(n, n, |i, j| k[(i, j)] / (m[i] * m[j]).sqrt());
    s.self_adjoint_eigenvalues(Side::Lower)
        .expect("symmetric eigenvalues of a small SPD matrix")
        .into_iter()
        .map(|l| l.max(0.0).sqrt())
        .collect()
}

/// The generalised plant of a shear building with one actuator per story (MN), absolute
/// acceleration sensors on `sensor_floors` (1-based) with noise gain 0.01, Rayleigh damping
/// `zeta` in modes 1 and `min(5, n)`, and `z = [100 (I + alpha T) q; u]`.
pub fn shear_plant(
    masses: &[f64],
    stiffnesses: &[f64],
    zeta: f64,
    sensor_floors: &[usize],
    alpha: f64,
) -> PlantMatrices {
    let n = masses.len();
    assert_eq!(stiffnesses.len(), n);
    let km = shear_stiffness(stiffnesses);
    let w = natural_frequencies(masses, &km);
    let (wi, wj) = (w[0], w[(5.min(n)) - 1]);
    let (a0, a1) = if n == 1 {
        (0.0, 2.0 * zeta / wi)
    } else {
        (2.0 * zeta * wi * wj / (wi + wj), 2.0 * zeta / (wi + wj))
    };
    let cm = Mat::from_fn(n, n, |i, j| {
        a1 * km[(i, j)] + if i == j { a0 * masses[i] } else { 0.0 }
    });
    // Placement in N per MN.
    let pl = Mat::from_fn(n, n, |i, j| {
        if i == j {
            1e6
        } else if j == i + 1 {
            -1e6
        } else {
            0.0
        }
    });
    let ns = sensor_floors.len();
    let nx = 2 * n;
    let nw = 1 + ns;
    let nu = n;
    let nz = 2 * n;
    let mut a = Mat::zeros(nx, nx);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        for j in 0..n {
            a[(n + i, j)] = -km[(i, j)] / masses[i];
            a[(n + i, n + j)] = -cm[(i, j)] / masses[i];
        }
    }
    let mut b = Mat::zeros(nx, nw + nu);
    for i in 0..n {
        b[(n + i, 0)] = -1.0;
        for j in 0..n {
            b[(n + i, nw + j)] = pl[(i, j)] / masses[i];
        }
    }
    let mut c = Mat::zeros(nz + ns, nx);
    let mut d = Mat::zeros(nz + ns, nw + nu);
    for i in 0..n {
        // 100 (I + alpha T) q, T lower bidiagonal (1 on the diagonal, -1 below).
        c[(i, i)] = 100.0 * (1.0 + alpha);
        if i > 0 {
            c[(i, i - 1)] = -100.0 * alpha;
        }
        d[(n + i, nw + i)] = 1.0;
    }
    for (s, &f) in sensor_floors.iter().enumerate() {
        let i = f - 1;
        for j in 0..nx {
            c[(nz + s, j)] = a[(n + i, j)];
        }
        // absolute acceleration = q'' + a_g: the ground term cancels.
        for j in 0..nu {
            d[(nz + s, nw + j)] = b[(n + i, nw + j)];
        }
        d[(nz + s, 1 + s)] = 0.01;
    }
    PlantMatrices {
        a,
        b,
        c,
        d,
        nmeas: ns,
        ncon: nu,
    }
}

/// The seed preset's synchronised H-infinity plant (alpha = 1), built from the numbers of docs/SEED.md.
pub fn seed_plant_by_hand() -> PlantMatrices {
    shear_plant(&SEED_MASSES, &SEED_STIFFNESSES, 0.05, &[1, 3, 5], 1.0)
}

/// Sensor floors used for the uniform buildings of the scaling table: every other floor from 1,
/// and always the roof (as the seed's 1, 3, 5).
pub fn scaling_sensor_floors(n: usize) -> Vec<usize> {
    let mut f: Vec<usize> = (1..=n).step_by(2).collect();
    if *f.last().unwrap() != n {
        f.push(n);
    }
    f
}

/// Uniform stories for the scaling table: the seed's mean story (2.2e5 kg, 1.06e8 N/m).
pub fn uniform_story_values(n: usize) -> (Vec<f64>, Vec<f64>) {
    (vec![2.2e5; n], vec![1.06e8; n])
}

/// A generalised plant built with plumb-structure and plumb-sync, with its partition.
#[derive(Clone, Debug)]
pub struct Plant {
    pub p: StateSpace,
    pub nmeas: usize,
    pub ncon: usize,
}

fn plumb_plant(b: &ShearBuilding, sensor_floors: &[usize]) -> Result<Plant, String> {
    design_plant(b, sensor_floors, true, false)
}

/// The generalised plant of one design on building `b`: actuators in every story (MN),
/// absolute-acceleration sensors on `sensor_floors` with noise 0.01, z = [100 (I + T) q; u]
/// (`sync`) or z = [100 q; u]; `robust` adds the unmodelled force input f through
/// Bf = [1 1 1 1 0 ...]' (configs/paper.toml's `[unmodelled]`, seed building only).
fn design_plant(
    b: &ShearBuilding,
    sensor_floors: &[usize],
    sync: bool,
    robust: bool,
) -> Result<Plant, String> {
    let n = b.nfloors();
    let act = Actuators::every_story(n, 1e6).map_err(|e| e.to_string())?;
    let sensors: Vec<Sensor> = sensor_floors
        .iter()
        .map(|&f| Sensor::absolute_acceleration(f, 0.01))
        .collect();
    let model = b.model(&act, &sensors).map_err(|e| e.to_string())?;
    let reg = RegulatedOutputs::new(n, n);
    let reg = if sync {
        reg.coupled_error(Alpha::Scalar(1.0), 100.0)
    } else {
        reg.displacement(100.0)
    };
    let reg = reg.effort(1.0).build().map_err(|e| e.to_string())?;
    let extra: Vec<(String, Mat<f64>)> = if robust {
        let bf = Mat::from_fn(2 * n, 1, |i, _| if i < 4 { 1.0 } else { 0.0 });
        vec![("f_unmodelled".to_owned(), bf)]
    } else {
        vec![]
    };
    let p = model
        .generalised_plant(&extra, &reg.c1, &reg.d12, &reg.names)
        .map_err(|e| e.to_string())?;
    Ok(Plant {
        p,
        nmeas: sensors.len(),
        ncon: n,
    })
}

/// The seed preset's synchronised H-infinity plant (`hinf-sync` of configs/paper.toml):
/// plumb-structure's seed building (printed damping matrix), inter-story actuators in MN,
/// absolute-acceleration sensors on floors 1, 3, 5 with noise 0.01, z = [100 (I + T) q; u].
pub fn seed_plant() -> Result<Plant, String> {
    plumb_plant(&presets::seed_building(), &[1, 3, 5])
}

/// The four H-infinity designs of the seed study (configs/paper.toml): `hinf`, `hinf-sync`,
/// `robust-hinf`, `robust-hinf-sync`, with their names.
pub fn seed_designs() -> Result<Vec<(&'static str, Plant)>, String> {
    let b = presets::seed_building();
    let floors = [1, 3, 5];
    Ok(vec![
        ("hinf", design_plant(&b, &floors, false, false)?),
        ("hinf-sync", design_plant(&b, &floors, true, false)?),
        ("robust-hinf", design_plant(&b, &floors, false, true)?),
        ("robust-hinf-sync", design_plant(&b, &floors, true, true)?),
    ])
}

/// Sensor floors of the synchronised buildings of the hinfsyn comparison: every third floor
/// (3, 6, 9, ...) and always the roof.
pub fn third_floor_sensors(n: usize) -> Vec<usize> {
    let mut f: Vec<usize> = (3..=n).step_by(3).collect();
    if f.last() != Some(&n) {
        f.push(n);
    }
    f
}

/// The uniform building of `n` stories (as [`uniform_plant`]) with acceleration sensors on
/// every third floor ([`third_floor_sensors`]): the synchronised tall-building design of the
/// hinfsyn comparison against SB10AD.
pub fn sync_building_plant(n: usize) -> Result<Plant, String> {
    plumb_plant(&uniform_building(n)?, &third_floor_sensors(n))
}

fn uniform_building(n: usize) -> Result<ShearBuilding, String> {
    let (m, k) = uniform_story_values(n);
    let h = vec![3.6; n];
    ShearBuilding::from_stories(&m, &k, &h)
        .and_then(|b| {
            b.with_damping(&Damping::Rayleigh {
                ratio_i: 0.05,
                mode_i: 1,
                ratio_j: 0.05,
                mode_j: 5.min(n),
            })
        })
        .map_err(|e| e.to_string())
}

/// A uniform shear building of `n` stories (plumb-structure; 2.2e5 kg, 1.06e8 N/m, 3.6 m per
/// story, Rayleigh 5 % in modes 1 and min(5, n)) with the seed's control layout: actuators in
/// every story, accelerometers on [`scaling_sensor_floors`], z = [100 (I + T) q; u].
pub fn uniform_plant(n: usize) -> Result<Plant, String> {
    plumb_plant(&uniform_building(n)?, &scaling_sensor_floors(n))
}

/// The LQR Riccati equation of a plant's state feedback, `A'X + XA - X B2 B2' X + C1'C1 = 0`
/// (D12 = [0; I] is orthogonal to C1 here), as `(A, G, Q)`: the `care` scaling problem.
pub fn lqr_care(pl: &Plant) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let p = &pl.p;
    let nx = p.nstates();
    let nu = pl.ncon;
    let nz = p.noutputs() - pl.nmeas;
    let b2 = p.b.as_ref().subcols(p.ninputs() - nu, nu);
    let c1 = p.c.as_ref().subrows(0, nz);
    let g = b2 * b2.transpose();
    let q = c1.transpose() * c1;
    let sym = |m: Mat<f64>| Mat::from_fn(nx, nx, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]));
    (p.a.clone(), sym(g), sym(q))
}

/// The plant of a named hinfsyn case: `hinfsyn_seed`, `hinfsyn_design_<design>` (one of the
/// seed study's four H-infinity designs) or `hinfsyn_sync<N>` (the synchronised building of N
/// stories, sensors on every third floor); `None` for another name.
pub fn hinf_case_plant(name: &str) -> Result<Option<Plant>, String> {
    if name == "hinfsyn_seed" {
        return seed_plant().map(Some);
    }
    if let Some(design) = name.strip_prefix("hinfsyn_design_") {
        let found = seed_designs()?.into_iter().find(|(d, _)| *d == design);
        return found
            .map(|(_, pl)| Some(pl))
            .ok_or_else(|| format!("unknown seed design {design:?}"));
    }
    name.strip_prefix("hinfsyn_sync")
        .and_then(|s| s.parse().ok())
        .map(sync_building_plant)
        .transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_frequencies_match_notes() {
        let w = natural_frequencies(&SEED_MASSES, &shear_stiffness(&SEED_STIFFNESSES));
        let notes = [6.3347, 17.7475, 28.2295, 36.4262, 42.5594];
        for (a, b) in w.iter().zip(notes) {
            assert!((a - b).abs() / b < 1e-4, "{a} vs {b}");
        }
    }

    #[test]
    fn hand_built_seed_matches_plumb_structure() {
        // The preset uses the printed C, equal to Rayleigh 5 % in modes 1 and 5 to 8e-5.
        let h = seed_plant_by_hand();
        let p = seed_plant().unwrap();
        let rel = |x: &Mat<f64>, y: &Mat<f64>| (x - y).norm_l2() / y.norm_l2();
        assert!(rel(&h.a, &p.p.a) < 1e-3, "A: {}", rel(&h.a, &p.p.a));
        assert!(rel(&h.b, &p.p.b) < 1e-12, "B: {}", rel(&h.b, &p.p.b));
        assert!(rel(&h.c, &p.p.c) < 1e-3, "C: {}", rel(&h.c, &p.p.c));
        assert!(rel(&h.d, &p.p.d) < 1e-12, "D: {}", rel(&h.d, &p.p.d));
        assert_eq!((p.nmeas, p.ncon), (3, 5));
    }

    /// The four designs: the synchronised one is the seed plant; the robust ones add f.
    #[test]
    fn seed_designs_and_sync_buildings() {
        let d = seed_designs().unwrap();
        let names: Vec<&str> = d.iter().map(|(n, _)| *n).collect();
        assert_eq!(
            names,
            ["hinf", "hinf-sync", "robust-hinf", "robust-hinf-sync"]
        );
        let seed = seed_plant().unwrap();
        assert_eq!(d[1].1.p.a, seed.p.a);
        assert_eq!(d[1].1.p.c, seed.p.c);
        for (name, pl) in &d {
            let extra = usize::from(name.starts_with("robust"));
            assert_eq!(pl.p.ninputs(), 1 + 3 + extra + 5, "{name}");
            assert_eq!((pl.nmeas, pl.ncon), (3, 5));
        }
        assert_ne!(d[0].1.p.c, d[1].1.p.c, "plain and synchronised z differ");
        assert_eq!(third_floor_sensors(20), [3, 6, 9, 12, 15, 18, 20]);
        assert_eq!(third_floor_sensors(21), [3, 6, 9, 12, 15, 18, 21]);
        let b = sync_building_plant(20).unwrap();
        assert_eq!((b.p.nstates(), b.nmeas, b.ncon), (40, 7, 20));
    }

    #[test]
    fn seed_plant_shapes() {
        let p = seed_plant_by_hand();
        assert_eq!((p.a.nrows(), p.b.ncols(), p.c.nrows()), (10, 9, 13));
        assert_eq!((p.nmeas, p.ncon), (3, 5));
    }
}
