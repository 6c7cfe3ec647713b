//! Buildings (plumb-structure) and their synchronised generalised plants (plumb-sync): the
//! shear building, the synchronised plant of the seed study and the uncertain shear building
//! as an LFT for mu analysis and synthesis.

use faer::Mat;
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use plumb_structure::presets::seed_building;
use plumb_structure::{
    Actuators, Damping, ParametricUncertainty, Sensor, ShearBuilding, StructuralModel,
    UncertainModel, UncertainPlant,
};
use plumb_sync::{Alpha, Regulated, RegulatedOutputs};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::convert::{arr, arr1, mat, scalar, system, system_dict, vec1};
use crate::errors::{raise, structure_err, sync_err};

/// A linear shear building (plumb-structure's `ShearBuilding`): masses in kg, story
/// stiffnesses in N/m, heights in m, damping in N s/m; floor 1 first.
#[pyclass(name = "ShearBuilding", module = "plumb._plumb", frozen)]
#[derive(Clone)]
pub struct PyShearBuilding {
    pub b: ShearBuilding,
}

#[pymethods]
impl PyShearBuilding {
    /// `ShearBuilding(masses, stiffnesses, heights=None, damping=None, damping_ratio=None)`:
    /// `damping` a full matrix (N s/m), or `damping_ratio` one modal ratio for every mode
    /// (or one per mode); neither: undamped. Heights default to 3.6 m per story.
    #[new]
    #[pyo3(signature = (masses, stiffnesses, heights=None, damping=None, damping_ratio=None))]
    fn new(
        masses: Vec<f64>,
        stiffnesses: Vec<f64>,
        heights: Option<Vec<f64>>,
        damping: Option<Vec<Vec<f64>>>,
        damping_ratio: Option<Vec<f64>>,
    ) -> PyResult<Self> {
        let m = finite_list("masses", masses)?;
        let k = finite_list("stiffnesses", stiffnesses)?;
        let h = match heights {
            Some(h) => finite_list("heights", h)?,
            None => vec![3.6; m.len()],
        };
        let mut b = ShearBuilding::from_stories(&m, &k, &h)
            .map_err(|e| structure_err(e, "ShearBuilding"))?;
        let d = match (damping, damping_ratio) {
            (Some(_), Some(_)) => {
                return Err(raise(
                    "InvalidOptionError",
                    "ShearBuilding: give damping (a matrix) or damping_ratio, not both",
                ))
            }
            (Some(c), None) => Some(Damping::Matrix(rows_matrix("damping", &c)?)),
            (None, Some(z)) => Some(Damping::Modal(finite_list("damping_ratio", z)?)),
            (None, None) => None,
        };
        if let Some(d) = d {
            b = b
                .with_damping(&d)
                .map_err(|e| structure_err(e, "ShearBuilding"))?;
        }
        Ok(Self { b })
    }

    /// The seed building of docs/SEED.md (5 stories, the printed damping matrix).
    #[staticmethod]
    fn seed() -> Self {
        Self { b: seed_building() }
    }

    #[getter]
    fn nfloors(&self) -> usize {
        self.b.nfloors()
    }

    /// Mass matrix M (kg).
    #[getter]
    fn mass<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        arr(py, self.b.mass())
    }

    /// Stiffness matrix K (N/m).
    #[getter]
    fn stiffness<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        arr(py, self.b.stiffness())
    }

    /// Damping matrix C (N s/m).
    #[getter]
    fn damping<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        arr(py, self.b.damping())
    }

    /// Story heights (m).
    #[getter]
    fn heights<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        arr1(py, self.b.heights())
    }

    /// Natural frequencies (rad/s), ascending.
    fn natural_frequencies<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let w = self
            .b
            .natural_frequencies()
            .map_err(|e| structure_err(e, "natural_frequencies"))?;
        Ok(arr1(py, &w))
    }

    fn __repr__(&self) -> String {
        format!("ShearBuilding({} floors)", self.b.nfloors())
    }
}

fn finite_list(name: &str, v: Vec<f64>) -> PyResult<Vec<f64>> {
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(raise(
            "NonFiniteError",
            format!("{name} has a non-finite entry {} at index {i}", v[i]),
        ));
    }
    Ok(v)
}

fn rows_matrix(name: &str, rows: &[Vec<f64>]) -> PyResult<Mat<f64>> {
    let n = rows.len();
    let c = rows.first().map_or(0, Vec::len);
    if rows.iter().any(|r| r.len() != c) {
        return Err(raise(
            "DimensionError",
            format!("{name}: rows of different lengths"),
        ));
    }
    for (i, r) in rows.iter().enumerate() {
        if let Some(j) = r.iter().position(|x| !x.is_finite()) {
            return Err(raise(
                "NonFiniteError",
                format!("{name} has a non-finite entry {} at ({i}, {j})", r[j]),
            ));
        }
    }
    Ok(Mat::from_fn(n, c, |i, j| rows[i][j]))
}

/// Actuators in every story, acceleration sensors at the given floors.
struct Instruments {
    actuators: Actuators,
    sensors: Vec<Sensor>,
}

fn instruments(
    n: usize,
    sensor_floors: &[usize],
    noise_gain: f64,
    unit_newtons: f64,
) -> PyResult<Instruments> {
    let actuators =
        Actuators::every_story(n, unit_newtons).map_err(|e| structure_err(e, "actuators"))?;
    let sensors = sensor_floors
        .iter()
        .map(|&f| Sensor::absolute_acceleration(f, noise_gain))
        .collect();
    Ok(Instruments { actuators, sensors })
}

/// z = [error_weight (I + alpha T) q; effort_weight u] (plumb-sync).
fn regulated(
    n: usize,
    nu: usize,
    alpha: &Alpha,
    error_weight: f64,
    effort_weight: f64,
) -> PyResult<Regulated> {
    RegulatedOutputs::new(n, nu)
        .coupled_error(alpha.clone(), error_weight)
        .effort(effort_weight)
        .build()
        .map_err(|e| sync_err(e, "regulated outputs"))
}

fn alpha(a: &Bound<'_, PyAny>) -> PyResult<Alpha> {
    if let Ok(x) = a.extract::<f64>() {
        return Ok(Alpha::Scalar(scalar("alpha", x, false)?));
    }
    if let Ok(v) = a.extract::<PyReadonlyArray1<'_, f64>>() {
        return Ok(Alpha::PerStory(vec1("alpha", &v)?));
    }
    if let Ok(m) = a.extract::<PyReadonlyArray2<'_, f64>>() {
        return Ok(Alpha::Matrix(mat("alpha", &m)?));
    }
    Err(raise(
        "InvalidOptionError",
        "alpha must be a number, one value per story or an n x n matrix",
    ))
}

fn extra(unmodelled: Option<PyReadonlyArray2<'_, f64>>) -> PyResult<Vec<(String, Mat<f64>)>> {
    let Some(bf) = unmodelled else {
        return Ok(Vec::new());
    };
    let bf = mat("unmodelled", &bf)?;
    let names: Vec<String> = if bf.ncols() == 1 {
        vec!["f".into()]
    } else {
        (1..=bf.ncols()).map(|i| format!("f{i}")).collect()
    };
    Ok(names
        .into_iter()
        .enumerate()
        .map(|(j, name)| (name, Mat::from_fn(bf.nrows(), 1, |i, _| bf[(i, j)])))
        .collect())
}

fn model(b: &ShearBuilding, inst: &Instruments) -> PyResult<StructuralModel> {
    b.model(&inst.actuators, &inst.sensors)
        .map_err(|e| structure_err(e, "model"))
}

/// `synchronised_plant(building, ...)` -> dict(P, physical, nmeas, ncon): the generalised
/// plant with z = [error_weight (I + alpha T) q; effort_weight u] (inputs [a_g; sensor
/// noises; f...; u], outputs [z; y]) and the plant with the physical outputs (displacements,
/// velocities, absolute accelerations, drifts, forces) for closed-loop simulation.
#[pyfunction]
#[pyo3(signature = (building, sensor_floors, alpha, error_weight=100.0, effort_weight=1.0, noise_gain=0.01, unit_newtons=1e6, unmodelled=None))]
#[allow(clippy::too_many_arguments)]
pub fn synchronised_plant<'py>(
    py: Python<'py>,
    building: &PyShearBuilding,
    sensor_floors: Vec<usize>,
    alpha: Bound<'py, PyAny>,
    error_weight: f64,
    effort_weight: f64,
    noise_gain: f64,
    unit_newtons: f64,
    unmodelled: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let b = &building.b;
    let n = b.nfloors();
    let inst = instruments(n, &sensor_floors, noise_gain, unit_newtons)?;
    let m = model(b, &inst)?;
    let reg = regulated(
        n,
        m.ncontrols(),
        &self::alpha(&alpha)?,
        error_weight,
        effort_weight,
    )?;
    let ex = extra(unmodelled)?;
    let (p, phys) = py
        .detach(|| {
            let p = m.generalised_plant(&ex, &reg.c1, &reg.d12, &reg.names)?;
            let phys = m.physical_plant(&ex)?;
            Ok::<_, plumb_structure::StructureError>((p, phys))
        })
        .map_err(|e| structure_err(e, "synchronised_plant"))?;
    let d = PyDict::new(py);
    d.set_item("P", system_dict(py, &p)?)?;
    d.set_item("physical", system_dict(py, &phys)?)?;
    d.set_item("nmeas", m.nsensors())?;
    d.set_item("ncon", m.ncontrols())?;
    Ok(d)
}

/// The shear building with story stiffness `k_i (1 + r_k delta)` and floor mass
/// `m_i (1 + r_m delta)`, `|delta| <= 1`, as an LFT of its synchronised generalised plant
/// (plumb-structure's `UncertainModel`): inputs `[w_delta; w; u]`, outputs `[z_delta; z; y]`.
#[pyclass(name = "UncertainBuilding", module = "plumb._plumb", frozen)]
pub struct PyUncertainBuilding {
    um: UncertainModel,
    up: UncertainPlant,
    reg: Regulated,
}

#[pymethods]
impl PyUncertainBuilding {
    /// `UncertainBuilding(building, sensor_floors, stiffness, mass, alpha, ...)`.
    #[new]
    #[pyo3(signature = (building, sensor_floors, stiffness, mass, alpha, error_weight=100.0, effort_weight=1.0, noise_gain=0.01, unit_newtons=1e6))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        building: &PyShearBuilding,
        sensor_floors: Vec<usize>,
        stiffness: f64,
        mass: f64,
        alpha: Bound<'_, PyAny>,
        error_weight: f64,
        effort_weight: f64,
        noise_gain: f64,
        unit_newtons: f64,
    ) -> PyResult<Self> {
        let b = &building.b;
        let n = b.nfloors();
        let inst = instruments(n, &sensor_floors, noise_gain, unit_newtons)?;
        let unc = ParametricUncertainty::uniform(
            n,
            scalar("stiffness", stiffness, false)?,
            scalar("mass", mass, false)?,
        );
        let reg = regulated(n, n, &self::alpha(&alpha)?, error_weight, effort_weight)?;
        let (um, up) = py
            .detach(|| {
                let um = b.uncertain_model(&inst.actuators, &inst.sensors, &unc)?;
                let up = um.generalised_plant(&[], &reg.c1, &reg.d12, &reg.names)?;
                Ok::<_, plumb_structure::StructureError>((um, up))
            })
            .map_err(|e| structure_err(e, "UncertainBuilding"))?;
        Ok(Self { um, up, reg })
    }

    /// The uncertain generalised plant (dict A, B, C, D, names).
    #[getter]
    fn plant<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        system_dict(py, &self.up.plant)
    }

    #[getter]
    fn ndelta(&self) -> usize {
        self.up.ndelta()
    }

    #[getter]
    fn nmeas(&self) -> usize {
        self.up.nmeas
    }

    #[getter]
    fn ncon(&self) -> usize {
        self.up.ncon
    }

    /// Names of the uncertain parameters, in the order of the channels.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let names: Vec<String> = self.up.parameters.iter().map(|p| p.name()).collect();
        PyList::new(py, names)
    }

    /// The nominal generalised plant (delta = 0).
    fn nominal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = self.up.nominal().map_err(|e| structure_err(e, "nominal"))?;
        system_dict(py, &p)
    }

    /// The loop w_delta -> z_delta closed with controller K (what robstab analyses).
    fn uncertainty_loop<'py>(
        &self,
        py: Python<'py>,
        k: Bound<'py, PyTuple>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let k = system("K", &k)?;
        let m = py
            .detach(|| self.up.uncertainty_loop(&k))
            .map_err(|e| structure_err(e, "uncertainty_loop"))?;
        system_dict(py, &m)
    }

    /// The generalised plant at parameter values `delta` (relative to the radii), built
    /// through the LFT.
    fn perturbed_plant<'py>(
        &self,
        py: Python<'py>,
        delta: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = vec1("delta", &delta)?;
        let p = py
            .detach(|| self.up.upper_lft(&d))
            .map_err(|e| structure_err(e, "perturbed_plant"))?;
        system_dict(py, &p)
    }

    /// The generalised plant of the building built directly at `delta` (not through the LFT):
    /// an independent check of the LFT.
    fn direct_plant<'py>(
        &self,
        py: Python<'py>,
        delta: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = vec1("delta", &delta)?;
        let p = py
            .detach(|| {
                self.um.perturbed_model(&d).and_then(|m| {
                    m.generalised_plant(&[], &self.reg.c1, &self.reg.d12, &self.reg.names)
                })
            })
            .map_err(|e| structure_err(e, "direct_plant"))?;
        system_dict(py, &p)
    }

    fn __repr__(&self) -> String {
        format!(
            "UncertainBuilding({} floors, {} uncertain parameters)",
            self.um.nominal.nfloors(),
            self.up.ndelta(),
        )
    }
}
