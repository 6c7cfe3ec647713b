//! The seed paper's building (section 7, eq. 21; its data and conventions: docs/SEED.md).

use faer::Mat;

use crate::{Actuators, Damping, Sensor, ShearBuilding};

/// Story masses (kg), floor 1 first.
pub const SEED_MASSES: [f64; 5] = [215.2e3, 209.2e3, 207.0e3, 204.8e3, 266.1e3];
/// Inter-story stiffnesses (N/m), story 1 (ground to floor 1) first.
pub const SEED_STIFFNESSES: [f64; 5] = [147e6, 113e6, 99e6, 89e6, 84e6];
/// Story heights (m).
pub const SEED_HEIGHTS: [f64; 5] = [4.2, 3.6, 3.6, 3.6, 3.6];
/// The damping matrix printed in the seed's eq. 21, in kN s/m (multiply by 1e3 for N s/m).
/// It equals Rayleigh damping at 5 % in modes 1 and 5 to about 1e-4 relative.
pub const SEED_DAMPING_KNS_PER_M: [[f64; 5]; 5] = [
    [650.4, -231.1, 0.0, 0.0, 0.0],
    [-231.1, 548.9, -202.5, 0.0, 0.0],
    [0.0, -202.5, 498.6, -182.0, 0.0],
    [0.0, 0.0, -182.0, 466.7, -171.8],
    [0.0, 0.0, 0.0, -171.8, 318.5],
];
/// Newtons per control unit of the seed preset (forces in MN).
pub const SEED_UNIT_NEWTONS: f64 = 1e6;
/// Sensor noise gain of the seed preset.
pub const SEED_NOISE_GAIN: f64 = 0.01;
/// Floors with absolute-acceleration sensors in the seed.
pub const SEED_SENSOR_FLOORS: [usize; 3] = [1, 3, 5];

/// The printed damping matrix (N s/m).
pub fn seed_damping_matrix() -> Mat<f64> {
    Mat::from_fn(5, 5, |i, j| SEED_DAMPING_KNS_PER_M[i][j] * 1e3)
}

/// The seed building: the seed's masses, stiffnesses and heights with its printed damping matrix.
pub fn seed_building() -> ShearBuilding {
    ShearBuilding::from_stories(&SEED_MASSES, &SEED_STIFFNESSES, &SEED_HEIGHTS)
        .and_then(|b| b.with_damping(&Damping::Matrix(seed_damping_matrix())))
        .expect("the seed building data are valid (tested)")
}

/// One inter-story actuator per story, u in MN.
pub fn seed_actuators() -> Actuators {
    Actuators::every_story(5, SEED_UNIT_NEWTONS).expect("valid seed actuators (tested)")
}

/// Absolute accelerations of floors 1, 3 and 5 with noise gain 0.01.
pub fn seed_sensors() -> Vec<Sensor> {
    SEED_SENSOR_FLOORS
        .iter()
        .map(|&f| Sensor::absolute_acceleration(f, SEED_NOISE_GAIN))
        .collect()
}

/// The ASCE 20-story benchmark frame's data (`data/benchmark20_frame.json` of this crate, embedded;
/// `configs/benchmark20/frame.json` of the workspace links to it):
/// one N-S moment frame of the SAC Los Angeles 20-story building as modelled by Ohtori,
/// Christenson, Spencer & Dyke, "Benchmark control problems for seismically excited nonlinear
/// buildings", J. Eng. Mech. 130(4):366-385, 2004 (their `struct20.m` and `Bld_NLBM.m`; the
/// provenance is in `configs/benchmark20/README.md`).
pub const BENCHMARK20_FRAME_JSON: &str = include_str!("../data/benchmark20_frame.json");

/// The benchmark frame's data, parsed ([`BENCHMARK20_FRAME_JSON`]).
pub fn benchmark20_frame() -> crate::frame_data::FrameData {
    crate::frame_data::FrameData::from_json_str(
        BENCHMARK20_FRAME_JSON,
        "configs/benchmark20/frame.json",
    )
    .expect("the embedded benchmark frame parses (tested)")
}

/// The benchmark building: 291 degrees of freedom after the fixities and rigid floors, its
/// 20 observed floors (floor 2 to the roof, the left column line) with the benchmark's story
/// heights and whole-building base-shear masses, Rayleigh damping of 2 % in modes 1 and 5.
///
/// ```
/// let b = plumb_structure::presets::benchmark20_building()?;
/// assert_eq!((b.ndof(), b.nfloors()), (291, 20));
/// let f1 = b.modal()?.frequencies_hz()[0];
/// assert!((f1 - 0.2613).abs() < 1e-4 * 0.2613);
/// # Ok::<(), plumb_structure::StructureError>(())
/// ```
pub fn benchmark20_building() -> Result<crate::Building, crate::StructureError> {
    benchmark20_frame().building()
}

/// The benchmark's moment-curvature data per section (`data/benchmark20_hinges.json`, from
/// the benchmark's `struct20.m`; provenance in `configs/benchmark20/README.md`).
pub const BENCHMARK20_HINGES_JSON: &str = include_str!("../data/benchmark20_hinges.json");

/// The benchmark's uncontrolled damage responses that normalise J7-J10
/// (`data/benchmark20_damage_uncontrolled.json`, from its `unctrl20.mat`).
pub const BENCHMARK20_DAMAGE_UNCONTROLLED_JSON: &str =
    include_str!("../data/benchmark20_damage_uncontrolled.json");

/// Backbones by section name from a hinges file's text (`{"sections": {name: {"ei1", "ei2",
/// "ei3", "d1", "d2"}}}`); errors name the section and field.
pub fn hinge_backbones(
    text: &str,
) -> Result<crate::plastic::SectionBackbones, crate::StructureError> {
    let field = |f: String, d: String| crate::StructureError::Field {
        field: f,
        detail: d,
    };
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| field("hinges".into(), e.to_string()))?;
    let secs = v
        .get("sections")
        .and_then(|s| s.as_object())
        .ok_or_else(|| field("sections".into(), "missing or not an object".into()))?;
    let mut out = crate::plastic::SectionBackbones::new();
    for (name, s) in secs {
        let get = |k: &str| {
            s.get(k).and_then(|x| x.as_f64()).ok_or_else(|| {
                field(
                    format!("sections.{name}.{k}"),
                    "missing or not a number".into(),
                )
            })
        };
        let bb = crate::plastic::Backbone::new(
            &format!("sections.{name}"),
            get("ei1")?,
            get("ei2")?,
            get("ei3")?,
            get("d1")?,
            get("d2")?,
        )?;
        out.insert(name.clone(), bb);
    }
    Ok(out)
}

/// The benchmark frame with a plastic hinge at both ends of every beam-column (the five B1
/// trusses stay elastic), and its [`crate::Building`] (M, Rayleigh C, r, floors): see
/// [`crate::plastic`] for the model.
///
/// ```
/// let (pf, b) = plumb_structure::presets::benchmark20_plastic_frame()?;
/// assert_eq!((pf.ndof(), b.ndof()), (291, 291));
/// assert_eq!(pf.connections().len(), 2 * 237);
/// # Ok::<(), plumb_structure::StructureError>(())
/// ```
pub fn benchmark20_plastic_frame(
) -> Result<(crate::plastic::PlasticFrame, crate::Building), crate::StructureError> {
    let data = benchmark20_frame();
    let backbones = hinge_backbones(BENCHMARK20_HINGES_JSON)?;
    Ok((plastic_frame(&data, &backbones)?, data.building()?))
}

/// The yielding frame of any frame data: a hinge at both ends of every beam-column with its
/// section's backbone (`backbones` by section name, [`hinge_backbones`]); trusses stay elastic.
/// Errors name the element whose section has no hinge data.
pub fn plastic_frame(
    data: &crate::frame_data::FrameData,
    backbones: &crate::plastic::SectionBackbones,
) -> Result<crate::plastic::PlasticFrame, crate::StructureError> {
    let (frame, _) = data.frame()?;
    let assembled = frame.assemble()?;
    let mut hinges = Vec::with_capacity(data.elements.len());
    for (i, e) in data.elements.iter().enumerate() {
        hinges.push(match e.kind {
            crate::frame::ElementKind::Truss => None,
            crate::frame::ElementKind::BeamColumn => Some(*backbones.get(&e.section).ok_or_else(
                || crate::StructureError::Field {
                    field: format!("elements[{i}].section"),
                    detail: format!("no hinge data for section {:?}", e.section),
                },
            )?),
        });
    }
    crate::plastic::PlasticFrame::new(&frame, &assembled, &hinges)
}
