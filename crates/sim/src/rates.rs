//! Recorded rates of the plant state (`with_rates` of every closed loop): one checked map
//! shared by the exact, sampled and evaluation loops.

use faer::Mat;

use crate::SimError;

/// Time derivatives of linear functions of the plant state, recorded beside a run's outputs:
/// `map x'` with `x'` the plant's state derivative including every input (the exogenous
/// inputs that enter the displacement rows, as the seed's f does, the applied forces and the
/// yielding stories' force deficit), e.g. the story drift rates `drift x'`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Rates {
    pub map: Mat<f64>,
    pub names: Vec<String>,
    pub units: Vec<String>,
}

impl Rates {
    /// Checks `map` (rows x `nx`, finite) against its names.
    pub(crate) fn new(
        map: Mat<f64>,
        names: Vec<String>,
        unit: &str,
        nx: usize,
    ) -> Result<Self, SimError> {
        if map.ncols() != nx || map.nrows() != names.len() {
            return Err(SimError::InvalidOption {
                what: "rates",
                detail: format!(
                    "map is {}x{} with {} names, expected {} x nstates = {}x{nx}",
                    map.nrows(),
                    map.ncols(),
                    names.len(),
                    names.len(),
                    names.len()
                ),
            });
        }
        if let Some((i, j)) = (0..map.nrows())
            .flat_map(|i| (0..nx).map(move |j| (i, j)))
            .find(|&(i, j)| !map[(i, j)].is_finite())
        {
            return Err(SimError::InvalidOption {
                what: "rates",
                detail: format!("map entry ({i}, {j}) is not finite"),
            });
        }
        let units = vec![unit.to_string(); names.len()];
        Ok(Self { map, names, units })
    }
}
