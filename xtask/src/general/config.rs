//! The experiment file of a general building (`[building]`): a frame file or user matrices,
//! devices between floors, floor sensors, controllers and ground-motion cases. Parsed with
//! unknown fields rejected and validated before any work, errors naming file, line and field
//! (the same [`ConfigError`] as the shear-building schema; every field in configs/README.md).

use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use plumb_structure::files::{read_building, FileError, MatrixFiles};
use plumb_structure::frame_data::FrameData;
use plumb_structure::plastic::PlasticFrame;
use plumb_structure::{Actuators, Building, Damping, Floor, Sensor};

use crate::config::{ConfigError, ConfigErrorKind as K, Locator};

/// `[controller_fragility]`'s counts where the table does not give them: fewer than the shear
/// building's 200 and 200, since each building is a sampled loop of the full building (a
/// matrix exponential and an eigenproblem of order 2 n_dof) per controller, and a run.
pub const FRAGILITY_DEFAULTS: crate::config::FragilityDefaults = crate::config::FragilityDefaults {
    buildings: 20,
    random_points: 8,
};

/// Bounds on the counts that drive memory and time.
pub const MAX_DOF: usize = 5000;
pub const MAX_DESIGN_MODES: usize = 60;
pub const MAX_CASES: usize = 100;
pub const MAX_DURATION_S: f64 = 3600.0;
/// `building.substeps`: Newmark steps per record step (plumb-sim's limit).
pub const MAX_SUBSTEPS: usize = 1000;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    name: Spanned<String>,
    #[serde(default)]
    description: String,
    building: Spanned<RawBuilding>,
    actuators: Spanned<RawActuators>,
    sensors: Spanned<RawSensors>,
    controllers: Vec<Spanned<RawController>>,
    excitations: Vec<Spanned<RawExcitation>>,
    controller_fragility: Option<crate::config::RawControllerFragility>,
    ida: Option<crate::config::RawIda>,
    fragility: Option<crate::config::RawFragility>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBuilding {
    frame: Option<Spanned<String>>,
    hinges: Option<Spanned<String>>,
    mass: Option<Spanned<String>>,
    stiffness: Option<Spanned<String>>,
    damping_matrix: Option<Spanned<String>>,
    ground_influence: Option<Spanned<String>>,
    /// Degree of freedom (0-based) of each floor, bottom first (user matrices).
    floor_dofs: Option<Spanned<Vec<usize>>>,
    heights_m: Option<Spanned<Vec<f64>>>,
    /// Rayleigh damping of user matrices without C: modes (1-based) and ratios.
    rayleigh_modes: Option<Spanned<[usize; 2]>>,
    rayleigh_ratios: Option<Spanned<[f64; 2]>>,
    design_modes: Spanned<usize>,
    /// Newmark steps per record step in the runs (default 1).
    substeps: Option<Spanned<usize>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawActuators {
    devices_per_story: Spanned<Vec<usize>>,
    unit_n: Spanned<f64>,
    capacity_n: Spanned<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSensors {
    floors: Spanned<Vec<usize>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum RawKind {
    None,
    BenchmarkLqg,
    Hinf,
    Mu,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawController {
    name: String,
    kind: RawKind,
    sample_time_s: Option<Spanned<f64>>,
    // benchmark_lqg (ctrlr_20.m's names: q1, r1, SW, SV)
    acceleration_weight: Option<Spanned<f64>>,
    force_weight: Option<Spanned<f64>>,
    ground_intensity: Option<Spanned<f64>>,
    noise_intensity: Option<Spanned<f64>>,
    // hinf
    #[serde(default)]
    sync: bool,
    alpha: Option<Spanned<f64>>,
    displacement_weight: Option<Spanned<f64>>,
    effort_weight: Option<Spanned<f64>>,
    noise_gain: Option<Spanned<f64>>,
    synthesis: Option<Spanned<String>>,
    effort_rolloff_hz: Option<Spanned<f64>>,
    effort_rolloff_ratio: Option<Spanned<f64>>,
    drift_weight: Option<Spanned<f64>>,
    absolute_acceleration_weight: Option<Spanned<f64>>,
    ground_filter_hz: Option<Spanned<f64>>,
    ground_filter_damping: Option<Spanned<f64>>,
    // mu (the shear building's names)
    stiffness_radius: Option<Spanned<f64>>,
    dk_max_iter: Option<Spanned<usize>>,
    dk_filter_order: Option<Spanned<usize>>,
    box_samples: Option<Spanned<usize>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExcitation {
    name: String,
    file: Spanned<String>,
    scale: Spanned<f64>,
    duration_s: Spanned<f64>,
}

/// Where the building came from.
#[derive(Debug, Clone)]
pub enum Source {
    Frame(PathBuf),
    Matrices(MatrixFiles),
}

/// How a controller is designed.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    None,
    /// The benchmark's sample controller (ctrlr_20.m): LQR on the absolute floor
    /// accelerations, Kalman filter on the sensors.
    BenchmarkLqg {
        q: f64,
        r: f64,
        sw: f64,
        sv: f64,
    },
    /// H-infinity on the design model, z = [w_d (I + alpha T) q (or w_d q); w_e u].
    Hinf {
        sync: bool,
        alpha: f64,
        displacement_weight: f64,
        effort_weight: f64,
        noise_gain: f64,
        synthesis: Synthesis,
        /// The effort weight rising above a corner frequency (None: flat).
        rolloff: Option<Rolloff>,
        /// Weight on each story's drift ratio (0: none).
        drift_weight: f64,
        /// Weight on each floor's absolute acceleration, s^2/m (0: none).
        absolute_acceleration_weight: f64,
        /// The ground acceleration's spectrum in the design (None: white).
        ground_filter: Option<GroundFilter>,
    },
    /// mu-synthesis (D-K iteration) on the design model for each mode's stiffness
    /// `w_i^2 (1 + r delta_i)` (plumb-structure `ModalStiffnessUncertainty`), with the
    /// regulated outputs of `Hinf`.
    Mu {
        sync: bool,
        alpha: f64,
        displacement_weight: f64,
        effort_weight: f64,
        noise_gain: f64,
        mu: Box<MuSpec>,
    },
}

/// A frequency-dependent effort weight: each device channel's `w_e` times
/// `(s / w1 + 1) / (s / (ratio w1) + 1)`, `w1 = 2 pi corner_hz`: flat below the corner,
/// `ratio` times higher far above it, so that the controller's gain rolls off there (the
/// modes the design model leaves out, the band the hold cannot follow).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rolloff {
    pub corner_hz: f64,
    pub ratio: f64,
}

/// The design's ground acceleration as Kanai-Tajimi filtered white noise (Kanai 1957,
/// Tajimi 1960): `(2 z wg s + wg^2) / (s^2 + 2 z wg s + wg^2)`, `wg = 2 pi hz`, unit gain at
/// s = 0, so that the controller is not asked to reject ground motion far above the site's
/// frequency (where the design model's truncated modes and the hold are).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundFilter {
    pub hz: f64,
    pub damping: f64,
}

/// Where an H-infinity controller is designed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Synthesis {
    /// On the continuous design model, then discretised by ZOH (`"continuous"`).
    #[default]
    Continuous,
    /// On the design model sampled by ZOH at the controller's sample time, in discrete time
    /// (`"sampled"`: plumb-synthesis `hinfsyn_discrete`): the gamma is the sampled loop's.
    Sampled,
}

/// The uncertainty and the D-K iteration of a `mu` controller.
#[derive(Debug, Clone, PartialEq)]
pub struct MuSpec {
    /// The relative radius r of every design mode's stiffness, in (0, 1).
    pub stiffness_radius: f64,
    /// The D-K iteration (K-steps: hinfsyn with its conditioning step, backoff 1.05).
    pub musyn: plumb_robust::MusynOptions,
    /// Design models sampled in the box (per-mode deltas, seed `crate::mu::BOX_SEED`).
    pub box_samples: usize,
}

/// A `mu` controller's defaults: 3 K-steps with D filters up to order 2 (each K-step on the
/// 10-mode frame model is a D-scaled hinfsyn and a mu sweep; configs/README.md gives the
/// measured time), and 500 sampled design models.
pub const MU_DEFAULT_DK_ITER: usize = 3;
pub const MU_DEFAULT_BOX_SAMPLES: usize = 500;
/// Bounds of a `mu` controller's counts.
pub const MU_MAX_DK_ITER: usize = 50;
pub const MU_MAX_FILTER_ORDER: usize = 8;
pub const MU_MAX_BOX_SAMPLES: usize = 100_000;

#[derive(Debug, Clone)]
pub struct Controller {
    pub name: String,
    pub kind: Kind,
    /// The digital controller's sample time (s): a multiple of the record step.
    pub sample_time_s: f64,
    /// The experiment file and the line of the controller's table (for errors).
    pub source: PathBuf,
    pub line: usize,
}

#[derive(Debug, Clone)]
pub struct Case {
    pub name: String,
    pub file: PathBuf,
    pub scale: f64,
    pub duration_s: f64,
    /// The ground acceleration at 0.01 s from t = 0 to `duration_s` (m/s^2, scaled).
    pub ag: Vec<f64>,
}

/// A validated general-building experiment.
pub struct GeneralExperiment {
    pub source: PathBuf,
    pub name: String,
    pub description: String,
    pub origin: Source,
    pub building: Building,
    /// The yielding frame (hinges given), else None: the cases run on the linear building.
    pub plastic: Option<PlasticFrame>,
    pub design_modes: usize,
    /// Newmark steps per record step in the runs and in the loop they integrate
    /// (`building.substeps`, 1 to [`MAX_SUBSTEPS`]).
    pub substeps: usize,
    pub devices_per_story: Vec<usize>,
    pub unit_n: f64,
    pub capacity_n: f64,
    pub sensor_floors: Vec<usize>,
    pub controllers: Vec<Controller>,
    pub cases: Vec<Case>,
    /// `[controller_fragility]` (on by default; None: off): the box is one stiffness and one
    /// mass factor on the whole building (plumb-structure `Building::scaled`).
    pub fragility: Option<crate::config::ControllerFragility>,
    /// `[ida]` (with `[fragility]`): incremental dynamic analysis on the building as given
    /// (crate::general::ida).
    pub ida: Option<crate::config::Ida>,
    /// Plausibility warnings found while validating (`[ida]`, `[fragility]`).
    pub warnings: Vec<crate::config::Warning>,
}

impl GeneralExperiment {
    /// The devices between floors (one control per story: the force of one of its devices).
    pub fn actuators(&self, unit_n: f64) -> Actuators {
        let stories: Vec<usize> = (1..=self.devices_per_story.len()).collect();
        Actuators::inter_story_devices(
            self.building.nfloors(),
            &stories,
            &self.devices_per_story,
            unit_n,
        )
        .expect("validated: one positive count per story")
    }
    /// The accelerometers.
    pub fn sensors(&self, noise_gain: f64) -> Vec<Sensor> {
        self.sensor_floors
            .iter()
            .map(|&f| Sensor::absolute_acceleration(f, noise_gain))
            .collect()
    }
}

/// The record step of the cases (the benchmark's 0.01 s).
pub const DT: f64 = 0.01;

/// Whether experiment text has a top-level `[building]` table (a general-building experiment).
pub fn is_general(text: &str) -> bool {
    toml::from_str::<toml::Table>(text)
        .map(|t| t.contains_key("building"))
        .unwrap_or(false)
}

/// Reads and validates a general-building experiment file.
pub fn load(path: &Path) -> Result<GeneralExperiment, ConfigError> {
    let text = crate::config::read_text(path)?;
    parse(path, &text)
}

fn dir_of(path: &Path) -> PathBuf {
    path.parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_owned()
}

/// Parses and validates; files are relative to the config's folder.
pub fn parse(path: &Path, text: &str) -> Result<GeneralExperiment, ConfigError> {
    let loc = Locator {
        file: path.to_owned(),
        text: text.to_owned(),
    };
    let raw: Raw = toml::from_str(text).map_err(|e| loc.from_toml(&e))?;
    let dir = dir_of(path);
    let err = |span: std::ops::Range<usize>, field: &str, kind, msg: String, hint: Option<&str>| {
        loc.error(span, field, kind, msg, hint)
    };
    let name = raw.name.get_ref().trim().to_owned();
    if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
        return Err(err(
            raw.name.span(),
            "name",
            K::Invalid,
            format!("`{name}` cannot name an output folder"),
            Some("letters, digits, `-` and `_`"),
        ));
    }
    let b = raw.building.get_ref();
    let bspan = raw.building.span();
    let file_of = |s: &Spanned<String>, field: &str| -> Result<PathBuf, ConfigError> {
        let p = dir.join(s.get_ref());
        if p.is_file() {
            Ok(p)
        } else {
            Err(err(
                s.span(),
                field,
                K::MissingRecord,
                format!("file `{}` not found", p.display()),
                Some("paths are relative to the experiment file's folder"),
            ))
        }
    };
    let (origin, building, plastic) = match (&b.frame, &b.mass) {
        (Some(_), Some(m)) => {
            return Err(err(
                m.span(),
                "building.mass",
                K::Invalid,
                "give either `frame` or the matrices `mass` and `stiffness`, not both".into(),
                None,
            ))
        }
        (None, None) => {
            return Err(err(
                bspan,
                "building",
                K::MissingField,
                "no building: give `frame` (a frame file) or `mass` and `stiffness` (matrix files)"
                    .into(),
                None,
            ))
        }
        (Some(f), None) => {
            for (v, field) in [
                (b.stiffness.is_some(), "stiffness"),
                (b.damping_matrix.is_some(), "damping_matrix"),
                (b.ground_influence.is_some(), "ground_influence"),
                (b.floor_dofs.is_some(), "floor_dofs"),
                (b.heights_m.is_some(), "heights_m"),
                (b.rayleigh_modes.is_some(), "rayleigh_modes"),
                (b.rayleigh_ratios.is_some(), "rayleigh_ratios"),
            ] {
                if v {
                    return Err(err(
                        bspan.clone(),
                        &format!("building.{field}"),
                        K::Invalid,
                        format!("`{field}` belongs to user matrices; a frame file gives its own"),
                        None,
                    ));
                }
            }
            let p = file_of(f, "building.frame")?;
            let text = std::fs::read_to_string(&p).map_err(|e| {
                err(
                    f.span(),
                    "building.frame",
                    K::Io,
                    format!("{}: {e}", p.display()),
                    None,
                )
            })?;
            let model = |e: &dyn std::fmt::Display| {
                err(
                    f.span(),
                    "building.frame",
                    K::Invalid,
                    format!("{}: {e}", p.display()),
                    None,
                )
            };
            let data = FrameData::from_json_str(&text, &p).map_err(|e| model(&e))?;
            if data.nodes.len() * 3 > MAX_DOF {
                return Err(model(&format!(
                    "{} nodes: more than plumb's {MAX_DOF} degrees of freedom",
                    data.nodes.len()
                )));
            }
            let building = data.building().map_err(|e| model(&e))?;
            let plastic = match &b.hinges {
                None => None,
                Some(h) => {
                    let hp = file_of(h, "building.hinges")?;
                    let htext = std::fs::read_to_string(&hp).map_err(|e| {
                        err(
                            h.span(),
                            "building.hinges",
                            K::Io,
                            format!("{}: {e}", hp.display()),
                            None,
                        )
                    })?;
                    let hinge = |e: &dyn std::fmt::Display| {
                        err(
                            h.span(),
                            "building.hinges",
                            K::Invalid,
                            format!("{}: {e}", hp.display()),
                            None,
                        )
                    };
                    let backbones =
                        plumb_structure::presets::hinge_backbones(&htext).map_err(|e| hinge(&e))?;
                    Some(
                        plumb_structure::presets::plastic_frame(&data, &backbones)
                            .map_err(|e| hinge(&e))?,
                    )
                }
            };
            (Source::Frame(p), building, plastic)
        }
        (None, Some(m)) => {
            if let Some(h) = &b.hinges {
                return Err(err(
                    h.span(),
                    "building.hinges",
                    K::Invalid,
                    "plastic hinges need a frame file (`frame`), not matrices".into(),
                    None,
                ));
            }
            let missing = |field: &str| {
                err(
                    bspan.clone(),
                    &format!("building.{field}"),
                    K::MissingField,
                    format!("user matrices need `{field}`"),
                    None,
                )
            };
            let k = b.stiffness.as_ref().ok_or_else(|| missing("stiffness"))?;
            let dofs = b.floor_dofs.as_ref().ok_or_else(|| missing("floor_dofs"))?;
            let heights = b.heights_m.as_ref().ok_or_else(|| missing("heights_m"))?;
            let files = MatrixFiles {
                m: file_of(m, "building.mass")?,
                k: file_of(k, "building.stiffness")?,
                c: b.damping_matrix
                    .as_ref()
                    .map(|c| file_of(c, "building.damping_matrix"))
                    .transpose()?,
                r: b.ground_influence
                    .as_ref()
                    .map(|r| file_of(r, "building.ground_influence"))
                    .transpose()?,
            };
            let damping = match (&b.rayleigh_modes, &b.rayleigh_ratios, &files.c) {
                (Some(_), _, Some(_)) | (_, Some(_), Some(_)) => {
                    return Err(err(
                        bspan,
                        "building.rayleigh_modes",
                        K::Invalid,
                        "give either `damping_matrix` or Rayleigh damping, not both".into(),
                        None,
                    ))
                }
                (Some(mo), Some(ra), None) => Damping::Rayleigh {
                    mode_i: mo.get_ref()[0],
                    ratio_i: ra.get_ref()[0],
                    mode_j: mo.get_ref()[1],
                    ratio_j: ra.get_ref()[1],
                },
                (None, None, _) => Damping::None,
                _ => {
                    return Err(err(
                        bspan,
                        "building.rayleigh_modes",
                        K::MissingField,
                        "Rayleigh damping needs both `rayleigh_modes` and `rayleigh_ratios`".into(),
                        None,
                    ))
                }
            };
            if dofs.get_ref().len() != heights.get_ref().len() {
                return Err(err(
                    heights.span(),
                    "building.heights_m",
                    K::Length,
                    format!(
                        "{} heights for {} floors (`floor_dofs`)",
                        heights.get_ref().len(),
                        dofs.get_ref().len()
                    ),
                    None,
                ));
            }
            let floors: Vec<Floor> = dofs
                .get_ref()
                .iter()
                .enumerate()
                .map(|(i, &d)| Floor::dof(format!("floor {}", i + 1), d))
                .collect();
            let building =
                read_building(&files, floors, heights.get_ref(), &damping).map_err(|e| {
                    // the config field of the file at fault (the error names the file too)
                    let (span, field) = match file_field(&e, &files) {
                        Some("K") => (k.span(), "building.stiffness"),
                        Some("C") => match &b.damping_matrix {
                            Some(c) => (c.span(), "building.damping_matrix"),
                            None => (bspan.clone(), "building.rayleigh_modes"),
                        },
                        Some("r") => match &b.ground_influence {
                            Some(r) => (r.span(), "building.ground_influence"),
                            None => (bspan.clone(), "building.floor_dofs"),
                        },
                        _ => (m.span(), "building.mass"),
                    };
                    err(
                        span,
                        field,
                        K::Invalid,
                        e.to_string(),
                        Some("the file and field named are the ones at fault"),
                    )
                })?;
            if building.ndof() > MAX_DOF {
                return Err(err(
                    m.span(),
                    "building.mass",
                    K::Invalid,
                    format!(
                        "{} degrees of freedom: more than plumb's {MAX_DOF}",
                        building.ndof()
                    ),
                    None,
                ));
            }
            (Source::Matrices(files), building, None)
        }
    };
    let nf = building.nfloors();
    let modes = *b.design_modes.get_ref();
    if modes == 0 || modes > building.ndof().min(MAX_DESIGN_MODES) {
        return Err(err(
            b.design_modes.span(),
            "building.design_modes",
            K::Invalid,
            format!(
                "{modes} modes: the design model keeps 1 to {} modes",
                building.ndof().min(MAX_DESIGN_MODES)
            ),
            None,
        ));
    }
    let substeps = match &b.substeps {
        None => 1,
        Some(s) => {
            let v = *s.get_ref();
            if !(1..=MAX_SUBSTEPS).contains(&v) {
                return Err(err(
                    s.span(),
                    "building.substeps",
                    K::Invalid,
                    format!("{v} Newmark steps per record step: give 1 to {MAX_SUBSTEPS}"),
                    None,
                ));
            }
            v
        }
    };

    let a = raw.actuators.get_ref();
    let dev = a.devices_per_story.get_ref();
    if dev.len() != nf {
        return Err(err(
            a.devices_per_story.span(),
            "actuators.devices_per_story",
            K::Length,
            format!("{} stories listed, the building has {nf} floors", dev.len()),
            Some("one count per story, story 1 first (0 is not allowed)"),
        ));
    }
    if let Some(i) = dev.iter().position(|&d| d == 0 || d > 1000) {
        return Err(err(
            a.devices_per_story.span(),
            "actuators.devices_per_story",
            K::NonPositive,
            format!("story {}: {} devices (1 to 1000)", i + 1, dev[i]),
            None,
        ));
    }
    for (v, s, field) in [
        (*a.unit_n.get_ref(), a.unit_n.span(), "actuators.unit_n"),
        (
            *a.capacity_n.get_ref(),
            a.capacity_n.span(),
            "actuators.capacity_n",
        ),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(err(
                s,
                field,
                K::NonPositive,
                format!("{v} must be positive"),
                None,
            ));
        }
    }
    let sf = raw.sensors.get_ref().floors.get_ref();
    let sspan = raw.sensors.get_ref().floors.span();
    if sf.is_empty() || sf.len() > nf {
        return Err(err(
            sspan,
            "sensors.floors",
            K::Length,
            format!("{} sensors: 1 to {nf}", sf.len()),
            None,
        ));
    }
    if let Some(&f) = sf.iter().find(|&&f| f == 0 || f > nf) {
        return Err(err(
            sspan,
            "sensors.floors",
            K::FloorOutOfRange,
            format!("floor {f} is not in 1..={nf}"),
            None,
        ));
    }

    let mut controllers = Vec::new();
    for (i, c) in raw.controllers.iter().enumerate() {
        let cs = c.span();
        let c = c.get_ref();
        let field = |f: &str| format!("controllers[{i}].{f}");
        if controllers.iter().any(|o: &Controller| o.name == c.name) || c.name.is_empty() {
            return Err(err(
                cs,
                &field("name"),
                K::Reference,
                format!(
                    "`{}`: controller names must be unique and not empty",
                    c.name
                ),
                None,
            ));
        }
        if !crate::config::is_file_name(&c.name) {
            return Err(err(
                cs,
                &field("name"),
                K::Invalid,
                format!("`{}` is not a valid name", c.name),
                Some(crate::config::FILE_NAME_HINT),
            ));
        }
        let positive = |v: &Option<Spanned<f64>>, f: &str, default: f64| {
            let x = v.as_ref().map_or(default, |s| *s.get_ref());
            if x.is_finite() && x > 0.0 {
                Ok(x)
            } else {
                Err(err(
                    v.as_ref().map_or(cs.clone(), |s| s.span()),
                    &field(f),
                    K::NonPositive,
                    format!("{x} must be positive"),
                    None,
                ))
            }
        };
        let not_for = |v: bool, f: &str, kind: &str| {
            if v {
                Err(err(
                    cs.clone(),
                    &field(f),
                    K::Invalid,
                    format!("`{f}` has no effect on a `{kind}` controller"),
                    None,
                ))
            } else {
                Ok(())
            }
        };
        let lqg_fields = c.acceleration_weight.is_some()
            || c.force_weight.is_some()
            || c.ground_intensity.is_some()
            || c.noise_intensity.is_some();
        let hinf_fields = c.sync
            || c.alpha.is_some()
            || c.displacement_weight.is_some()
            || c.effort_weight.is_some()
            || c.noise_gain.is_some();
        let synthesis = match &c.synthesis {
            None => Synthesis::default(),
            Some(s) => match s.get_ref().as_str() {
                "continuous" => Synthesis::Continuous,
                "sampled" => Synthesis::Sampled,
                other => return Err(err(
                    s.span(),
                    &field("synthesis"),
                    K::Invalid,
                    format!("unknown synthesis `{other}`"),
                    Some(
                        "`continuous` (design, then ZOH) or `sampled` (designed in discrete time)",
                    ),
                )),
            },
        };
        let shaped_fields = c.drift_weight.is_some()
            || c.absolute_acceleration_weight.is_some()
            || c.ground_filter_hz.is_some()
            || c.ground_filter_damping.is_some();
        let mu_fields = c.stiffness_radius.is_some()
            || c.dk_max_iter.is_some()
            || c.dk_filter_order.is_some()
            || c.box_samples.is_some();
        let regulated = |kind: &str| -> Result<(f64, f64, f64, f64), ConfigError> {
            let alpha = c.alpha.as_ref().map_or(1.0, |s| *s.get_ref());
            if !alpha.is_finite() || (!c.sync && c.alpha.is_some()) {
                return Err(err(
                    c.alpha.as_ref().map_or(cs.clone(), |s| s.span()),
                    &field("alpha"),
                    K::Invalid,
                    format!("`alpha` is finite and only for `sync = true` (`{kind}`)"),
                    None,
                ));
            }
            Ok((
                alpha,
                positive(&c.displacement_weight, "displacement_weight", 100.0)?,
                positive(&c.effort_weight, "effort_weight", 1.0)?,
                positive(&c.noise_gain, "noise_gain", 0.01)?,
            ))
        };
        let kind = match c.kind {
            RawKind::None => {
                not_for(
                    lqg_fields || hinf_fields || mu_fields || shaped_fields,
                    "kind",
                    "none",
                )?;
                not_for(c.synthesis.is_some(), "synthesis", "none")?;
                not_for(
                    c.effort_rolloff_hz.is_some() || c.effort_rolloff_ratio.is_some(),
                    "effort_rolloff_hz",
                    "none",
                )?;
                not_for(c.sample_time_s.is_some(), "sample_time_s", "none")?;
                Kind::None
            }
            RawKind::BenchmarkLqg => {
                not_for(hinf_fields, "sync", "benchmark_lqg")?;
                not_for(shaped_fields, "drift_weight", "benchmark_lqg")?;
                not_for(c.synthesis.is_some(), "synthesis", "benchmark_lqg")?;
                not_for(
                    c.effort_rolloff_hz.is_some() || c.effort_rolloff_ratio.is_some(),
                    "effort_rolloff_hz",
                    "benchmark_lqg",
                )?;
                not_for(mu_fields, "stiffness_radius", "benchmark_lqg")?;
                Kind::BenchmarkLqg {
                    q: positive(&c.acceleration_weight, "acceleration_weight", 3e9)?,
                    r: positive(&c.force_weight, "force_weight", 1.0 / 16.0)?,
                    sw: positive(&c.ground_intensity, "ground_intensity", 25.0)?,
                    sv: positive(&c.noise_intensity, "noise_intensity", 1.0)?,
                }
            }
            RawKind::Hinf => {
                not_for(lqg_fields, "acceleration_weight", "hinf")?;
                not_for(mu_fields, "stiffness_radius", "hinf")?;
                let (alpha, displacement_weight, effort_weight, noise_gain) = regulated("hinf")?;
                let rolloff = match &c.effort_rolloff_hz {
                    None => {
                        not_for(
                            c.effort_rolloff_ratio.is_some(),
                            "effort_rolloff_ratio",
                            "hinf without `effort_rolloff_hz`",
                        )?;
                        None
                    }
                    Some(f) => {
                        let corner_hz = *f.get_ref();
                        if !(corner_hz.is_finite() && corner_hz > 0.0 && corner_hz <= 0.5 / DT) {
                            return Err(err(
                                f.span(),
                                &field("effort_rolloff_hz"),
                                K::Invalid,
                                format!("{corner_hz} Hz is not in (0, {}] Hz (the Nyquist frequency of the record step)", 0.5 / DT),
                                None,
                            ));
                        }
                        let ratio = c
                            .effort_rolloff_ratio
                            .as_ref()
                            .map_or(100.0, |r| *r.get_ref());
                        if !(ratio.is_finite() && ratio > 1.0 && ratio <= 1e6) {
                            return Err(err(
                                c.effort_rolloff_ratio.as_ref().map_or(cs.clone(), |r| r.span()),
                                &field("effort_rolloff_ratio"),
                                K::Invalid,
                                format!("{ratio} is not in (1, 1e6]: the effort weight's rise above the corner"),
                                None,
                            ));
                        }
                        Some(Rolloff { corner_hz, ratio })
                    }
                };
                let weight = |v: &Option<Spanned<f64>>, f: &str| {
                    let x = v.as_ref().map_or(0.0, |s| *s.get_ref());
                    if x.is_finite() && x >= 0.0 {
                        Ok(x)
                    } else {
                        Err(err(
                            v.as_ref().map_or(cs.clone(), |s| s.span()),
                            &field(f),
                            K::Invalid,
                            format!("{x} is not a finite weight >= 0 (0: no such rows)"),
                            None,
                        ))
                    }
                };
                let drift_weight = weight(&c.drift_weight, "drift_weight")?;
                let absolute_acceleration_weight = weight(
                    &c.absolute_acceleration_weight,
                    "absolute_acceleration_weight",
                )?;
                let ground_filter = match &c.ground_filter_hz {
                    None => {
                        not_for(
                            c.ground_filter_damping.is_some(),
                            "ground_filter_damping",
                            "hinf without `ground_filter_hz`",
                        )?;
                        None
                    }
                    Some(f) => {
                        let hz = *f.get_ref();
                        if !(hz.is_finite() && hz > 0.0 && hz <= 0.5 / DT) {
                            return Err(err(
                                f.span(),
                                &field("ground_filter_hz"),
                                K::Invalid,
                                format!("{hz} Hz is not in (0, {}] Hz (the Nyquist frequency of the record step)", 0.5 / DT),
                                Some("a site frequency: 2.5 Hz for Kanai's firm soil (15.6 rad/s)"),
                            ));
                        }
                        let damping = c
                            .ground_filter_damping
                            .as_ref()
                            .map_or(0.6, |d| *d.get_ref());
                        if !(damping.is_finite() && damping > 0.0 && damping <= 10.0) {
                            return Err(err(
                                c.ground_filter_damping
                                    .as_ref()
                                    .map_or(cs.clone(), |d| d.span()),
                                &field("ground_filter_damping"),
                                K::Invalid,
                                format!("{damping} is not a damping ratio in (0, 10]"),
                                Some("0.6 is Kanai's firm soil"),
                            ));
                        }
                        Some(GroundFilter { hz, damping })
                    }
                };
                Kind::Hinf {
                    sync: c.sync,
                    alpha,
                    displacement_weight,
                    effort_weight,
                    noise_gain,
                    synthesis,
                    rolloff,
                    drift_weight,
                    absolute_acceleration_weight,
                    ground_filter,
                }
            }
            RawKind::Mu => {
                not_for(lqg_fields, "acceleration_weight", "mu")?;
                // D-K's K-steps are continuous hinfsyn calls on the flat weights
                not_for(c.synthesis.is_some(), "synthesis", "mu")?;
                not_for(shaped_fields, "drift_weight", "mu")?;
                not_for(
                    c.effort_rolloff_hz.is_some() || c.effort_rolloff_ratio.is_some(),
                    "effort_rolloff_hz",
                    "mu",
                )?;
                let (alpha, displacement_weight, effort_weight, noise_gain) = regulated("mu")?;
                Kind::Mu {
                    sync: c.sync,
                    alpha,
                    displacement_weight,
                    effort_weight,
                    noise_gain,
                    mu: Box::new(mu_spec(c, &|span, f: &str, msg: String, hint| {
                        err(span.unwrap_or(cs.clone()), &field(f), K::Invalid, msg, hint)
                    })?),
                }
            }
        };
        let sample_time_s = positive(&c.sample_time_s, "sample_time_s", DT)?;
        let ratio = sample_time_s / DT;
        if (ratio - ratio.round()).abs() > 1e-9 * ratio || ratio.round() < 1.0 || ratio > 100.0 {
            return Err(err(
                c.sample_time_s.as_ref().map_or(cs.clone(), |s| s.span()),
                &field("sample_time_s"),
                K::Invalid,
                format!("{sample_time_s} s is not a multiple (1 to 100) of the record step {DT} s"),
                None,
            ));
        }
        controllers.push(Controller {
            name: c.name.clone(),
            kind,
            sample_time_s,
            source: path.to_owned(),
            line: loc.line_col(cs.start).0,
        });
    }
    if !controllers.iter().any(|c| c.kind == Kind::None) {
        return Err(err(
            0..0,
            "controllers",
            K::MissingField,
            "no `kind = \"none\"` controller: the criteria are normalised by the uncontrolled runs"
                .into(),
            None,
        ));
    }

    if raw.excitations.is_empty() || raw.excitations.len() > MAX_CASES {
        return Err(err(
            0..0,
            "excitations",
            K::Length,
            format!("{} cases: 1 to {MAX_CASES}", raw.excitations.len()),
            None,
        ));
    }
    let mut cases: Vec<Case> = Vec::new();
    for (i, e) in raw.excitations.iter().enumerate() {
        let es = e.span();
        let e = e.get_ref();
        let field = |f: &str| format!("excitations[{i}].{f}");
        if cases.iter().any(|o| o.name == e.name) || e.name.is_empty() {
            return Err(err(
                es,
                &field("name"),
                K::Reference,
                format!("`{}`: case names must be unique and not empty", e.name),
                None,
            ));
        }
        if !crate::config::is_file_name(&e.name) {
            return Err(err(
                es,
                &field("name"),
                K::Invalid,
                format!("`{}` is not a valid name", e.name),
                Some(crate::config::FILE_NAME_HINT),
            ));
        }
        let (scale, duration) = (*e.scale.get_ref(), *e.duration_s.get_ref());
        if !(scale.is_finite() && scale > 0.0 && scale <= 10.0) {
            return Err(err(
                e.scale.span(),
                &field("scale"),
                K::Invalid,
                format!("{scale}: the intensity is in (0, 10]"),
                None,
            ));
        }
        if !(2.0 * DT..=MAX_DURATION_S).contains(&duration) {
            return Err(err(
                e.duration_s.span(),
                &field("duration_s"),
                K::Invalid,
                format!("{duration} s: 0.02 to {MAX_DURATION_S} s"),
                None,
            ));
        }
        let path = crate::config::resolve_path(path, e.file.get_ref()).map_err(|tried| {
            err(
                e.file.span(),
                &field("file"),
                K::MissingRecord,
                format!(
                    "record not found (tried {})",
                    tried
                        .iter()
                        .map(|p| p.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                None,
            )
        })?;
        let ag = read_points(&path, &e.name, scale, duration)
            .map_err(|m| err(e.file.span(), &field("file"), K::Invalid, m, None))?;
        cases.push(Case {
            name: e.name.clone(),
            file: path,
            scale,
            duration_s: duration,
            ag,
        });
    }
    let case_names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    let fragility = crate::config::controller_fragility(
        &loc,
        raw.controller_fragility.as_ref(),
        &case_names,
        FRAGILITY_DEFAULTS,
    )?;
    let (ida, warnings) = ida_table(&loc, &raw, &building, plastic.is_some(), &controllers)?;
    let designs = controllers.iter().filter(|c| c.kind != Kind::None).count();
    let steps: f64 = cases.iter().map(|c| c.ag.len() as f64).sum::<f64>() * substeps as f64;
    let mus: Vec<&MuSpec> = controllers
        .iter()
        .filter_map(|c| match &c.kind {
            Kind::Mu { mu, .. } => Some(mu.as_ref()),
            _ => None,
        })
        .collect();
    let cost = estimate_seconds(
        building.ndof(),
        modes,
        designs,
        controllers.len(),
        steps,
        fragility.as_ref(),
        cases
            .get(fragility.as_ref().map_or(0, |f| f.excitation))
            .map_or(0, |c| c.ag.len() * substeps),
        substeps,
        &mus,
        ida.as_ref().map_or(0.0, |i| ida_steps(i, substeps)),
    );
    if cost.total() > crate::budget::MAX_HOURS * 3600.0 {
        let (field, part) = if cost.ida > cost.mu.max(cost.fragility).max(cost.runs) {
            ("ida.intensities_g", "the IDA's runs")
        } else if cost.mu > cost.fragility.max(cost.runs) {
            ("controllers.dk_max_iter", "the D-K iterations")
        } else if cost.fragility > cost.runs {
            (
                "controller_fragility.buildings",
                "the controller fragility check",
            )
        } else {
            ("excitations", "the runs")
        };
        return Err(err(
            0..0,
            field,
            K::Invalid,
            format!(
                "the experiment is estimated at {} of single-core compute, mostly {part} ({}), beyond plumb's limit of {} h; refusing to start",
                crate::budget::duration(cost.total()),
                crate::budget::duration(cost.fragility.max(cost.runs).max(cost.mu).max(cost.ida)),
                crate::budget::MAX_HOURS
            ),
            Some("fewer buildings or random points, shorter or fewer cases, fewer D-K iterations or design modes, fewer IDA intensities, motions or controllers, or a smaller model"),
        ));
    }
    Ok(GeneralExperiment {
        fragility,
        ida,
        warnings,
        source: path.to_owned(),
        name,
        description: raw.description,
        origin,
        building,
        plastic,
        design_modes: modes,
        substeps,
        devices_per_story: dev.clone(),
        unit_n: *a.unit_n.get_ref(),
        capacity_n: *a.capacity_n.get_ref(),
        sensor_floors: sf.clone(),
        controllers,
        cases,
    })
}

/// An error at a span (None: the controller's table), a field, with a message and a hint.
type Locate<'a> =
    &'a dyn Fn(Option<std::ops::Range<usize>>, &str, String, Option<&str>) -> ConfigError;

/// The uncertainty and the D-K iteration of `mu` controller `c`; `bad(span, field, message,
/// hint)` locates an error.
fn mu_spec(c: &RawController, bad: Locate) -> Result<MuSpec, ConfigError> {
    let stiffness_radius = match &c.stiffness_radius {
        None => {
            return Err(bad(
                None,
                "stiffness_radius",
                "a `mu` controller needs `stiffness_radius` (each design mode's stiffness w_i^2 (1 + r delta))".into(),
                Some("e.g. stiffness_radius = 0.1 for +-10 %"),
            ))
        }
        Some(r) => {
            let v = *r.get_ref();
            if !(v > 0.0 && v < 1.0) {
                return Err(bad(
                    Some(r.span()),
                    "stiffness_radius",
                    format!("{v}: the relative radius is in (0, 1)"),
                    Some("0.1 is +-10 %"),
                ));
            }
            v
        }
    };
    let count = |v: &Option<Spanned<usize>>, f: &str, lo: usize, hi: usize, default: usize| match v
    {
        None => Ok(default),
        Some(s) if (lo..=hi).contains(s.get_ref()) => Ok(*s.get_ref()),
        Some(s) => Err(bad(
            Some(s.span()),
            f,
            format!("{}: must be {lo} to {hi}", s.get_ref()),
            None,
        )),
    };
    let mut musyn = plumb_robust::MusynOptions::default();
    musyn.max_iter = count(
        &c.dk_max_iter,
        "dk_max_iter",
        1,
        MU_MAX_DK_ITER,
        MU_DEFAULT_DK_ITER,
    )?;
    musyn.filter_order = count(
        &c.dk_filter_order,
        "dk_filter_order",
        0,
        MU_MAX_FILTER_ORDER,
        musyn.filter_order,
    )?;
    let box_samples = count(
        &c.box_samples,
        "box_samples",
        1,
        MU_MAX_BOX_SAMPLES,
        MU_DEFAULT_BOX_SAMPLES,
    )?;
    Ok(MuSpec {
        stiffness_radius,
        musyn,
        box_samples,
    })
}

/// The matrix a file error is about (`M`, `K`, `C`, `r`: plumb_structure::files' fields; a
/// file that cannot be read by its path).
fn file_field<'a>(e: &'a FileError, files: &MatrixFiles) -> Option<&'a str> {
    match e {
        FileError::Format { field, .. }
        | FileError::Size { field, .. }
        | FileError::Model { field, .. } => Some(field),
        FileError::Read { path, .. } => [
            (Some(&files.k), "K"),
            (files.c.as_ref(), "C"),
            (files.r.as_ref(), "r"),
        ]
        .into_iter()
        .find(|(p, _)| *p == Some(path))
        .map(|(_, f)| f),
        _ => None,
    }
}

/// A two-column CSV record `time_s,accel_m_s2` (a header line), interpolated linearly at
/// [`DT`] from t = 0 to `duration` (zero after its last point), times `scale`.
fn read_points(path: &Path, name: &str, scale: f64, duration: f64) -> Result<Vec<f64>, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("{}: {e}", path.display()))?;
    if meta.len() > 64 << 20 {
        return Err(format!("{}: larger than 64 MiB", path.display()));
    }
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let (mut t, mut a) = (Vec::new(), Vec::new());
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || (i == 0 && line.starts_with(|c: char| c.is_alphabetic())) {
            continue;
        }
        let mut it = line.split(',').map(str::trim);
        let (Some(x), Some(y), None) = (it.next(), it.next(), it.next()) else {
            return Err(format!(
                "{} line {}: expected two columns `time_s,accel_m_s2`",
                path.display(),
                i + 1
            ));
        };
        let parse = |s: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!(
                        "{} line {}: `{s}` is not a finite number",
                        path.display(),
                        i + 1
                    )
                })
        };
        t.push(parse(x)?);
        a.push(parse(y)?);
    }
    let r = plumb_excitation::Record::from_points(name, &t, &a, DT, duration)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(r.accel_mps2.iter().map(|v| v * scale).collect())
}

/// Single-core seconds of a general-building experiment, by part (an order-of-magnitude
/// estimate with the shear building's rules, crate::budget: a run step (a Newmark substep) on n
/// degrees of freedom `4 n^2`, a sampled loop of order q (a matrix exponential and an eigenproblem) `2 q^3`,
/// calibrated on the benchmark frame: about 0.3 s of one core at q = 602; a `mu` design's
/// K-step with its mu sweep `25000 q^3` on the D-scaled plant's order q = 2 modes + 2 modes
/// x filter order, calibrated on the frame's 10-mode model: about 5 s of one core a K-step
/// at q = 60; each sampled design model's loop `25 q^3`).
#[derive(Debug, Clone, Copy)]
struct Cost {
    runs: f64,
    fragility: f64,
    mu: f64,
    ida: f64,
}

impl Cost {
    fn total(&self) -> f64 {
        self.runs + self.fragility + self.mu + self.ida
    }
}

#[allow(clippy::too_many_arguments)]
fn estimate_seconds(
    ndof: usize,
    modes: usize,
    designs: usize,
    controllers: usize,
    case_steps: f64,
    fragility: Option<&crate::config::ControllerFragility>,
    spread_steps: usize,
    substeps: usize,
    mus: &[&MuSpec],
    ida_steps: f64,
) -> Cost {
    let n = ndof as f64;
    let step = 4.0 * n * n;
    let q = 2.0 * n + 2.0 * modes as f64;
    let sampled_loop = 2.0 * q * q * q;
    // the Newmark loop's map (plumb-sim newmark_sampled_loop): its substep matrix of order
    // 3 n squared log2 N times, then an eigenproblem of order q
    let w = 3.0 * n;
    let squarings = (substeps.max(1) as f64).log2().ceil();
    let newmark_map = 2.0 * w * w * w * squarings + sampled_loop;
    let runs = controllers as f64 * case_steps * step
        + designs as f64 * (2.0 * sampled_loop + newmark_map);
    let fragility = fragility.map_or(0.0, |f| {
        let buildings = (f.buildings + f.random_points + 4) as f64;
        // each building's loop and run; each bisection step tests the unstable candidates
        // (counted as every vertex and random point)
        let bisection = (f.bisection_steps * (f.random_points + 4)) as f64;
        designs as f64
            * (buildings * (sampled_loop + spread_steps as f64 * step) + bisection * sampled_loop)
    });
    let mu: f64 = mus
        .iter()
        .map(|m| {
            let r = modes as f64;
            let q = 2.0 * r + 2.0 * r * m.musyn.filter_order as f64;
            let loop_order = 2.0 * r + q;
            m.musyn.max_iter as f64 * 25_000.0 * q * q * q
                + m.box_samples as f64 * 25.0 * loop_order.powi(3)
        })
        .sum();
    let ops = crate::budget::OPS_PER_SECOND;
    Cost {
        runs: runs / ops,
        fragility: fragility / ops,
        mu: mu / ops,
        ida: ida_steps * step / ops,
    }
}

/// `[ida]` and `[fragility]` (crate::config's rules for a general building): T1 of `sa_t1`
/// from the building's first mode; the warnings with it.
fn ida_table(
    loc: &Locator,
    raw: &Raw,
    building: &Building,
    hinges: bool,
    controllers: &[Controller],
) -> Result<(Option<crate::config::Ida>, Vec<crate::config::Warning>), ConfigError> {
    if raw.ida.is_none() && raw.fragility.is_none() {
        return Ok((None, Vec::new()));
    }
    let w1 = building
        .natural_frequencies()
        .ok()
        .and_then(|w| w.first().copied())
        .filter(|w| w.is_finite() && *w > 0.0)
        .ok_or_else(|| {
            loc.error(
                0..0,
                "ida.intensity_measure",
                K::Invalid,
                "the building's first natural frequency cannot be computed (the period of Sa(T1))",
                None,
            )
        })?;
    let names: Vec<&str> = controllers.iter().map(|c| c.name.as_str()).collect();
    crate::config::general_ida(
        loc,
        raw.ida.as_ref(),
        raw.fragility.as_ref(),
        &names,
        std::f64::consts::TAU / w1,
        hinges,
        DT,
    )
}

/// The Newmark steps of an IDA's runs, at most (every intensity simulated).
fn ida_steps(ida: &crate::config::Ida, substeps: usize) -> f64 {
    let motion_steps: f64 = match &ida.suite {
        crate::config::Suite::Records(r) => r.iter().map(|r| r.accel_mps2.len() as f64).sum(),
        crate::config::Suite::Stochastic { grid, count, .. } => grid.n as f64 * *count as f64,
    };
    motion_steps * (ida.intensities_g.len() * ida.controllers.len() * substeps) as f64
}
