//! Control force placement.

use faer::Mat;

use plumb_dense::check_finite;

use crate::la::check_positive_list;
use crate::StructureError;

/// Actuators of a building: `nact` control inputs u (in control units), each placed on the
/// floors by a column of `placement`.
///
/// The floor forces in N are `placement * unit_newtons * u` ([`Actuators::force_matrix`]):
/// `placement` itself is dimensionless (the B0 of the seed's eq. 21: +1 / -1 entries for
/// inter-story actuators), `unit_newtons` is the size of one control unit (1e6 for the seed's
/// MN).
#[derive(Debug, Clone, PartialEq)]
pub struct Actuators {
    /// nfloors x nact, dimensionless placement (B0).
    pub placement: Mat<f64>,
    /// Newtons per control unit (1e6 when u is in MN).
    pub unit_newtons: f64,
    /// Optional force capacity per actuator, in N (positive).
    pub capacity: Option<Vec<f64>>,
    /// One name per actuator (control input), e.g. `u1`.
    pub names: Vec<String>,
}

impl Actuators {
    /// Inter-story actuators on the given stories (1-based; story j lies between floor j-1 and
    /// floor j, floor 0 the ground): u_j pushes floor j (+1) and, reversed, floor j-1 (-1), as
    /// B0 in the seed's eq. 21. Actuator names are `u<story>`.
    pub fn inter_story(
        nfloors: usize,
        stories: &[usize],
        unit_newtons: f64,
    ) -> Result<Self, StructureError> {
        if nfloors == 0 {
            return Err(StructureError::Empty { what: "building" });
        }
        if stories.is_empty() {
            return Err(StructureError::Empty {
                what: "actuator stories",
            });
        }
        for (i, &s) in stories.iter().enumerate() {
            if s == 0 || s > nfloors {
                return Err(StructureError::Floor {
                    what: "actuator story",
                    floor: s,
                    nfloors,
                });
            }
            if stories[..i].contains(&s) {
                return Err(StructureError::Duplicate {
                    what: "actuator stories",
                    index: s,
                });
            }
        }
        let mut b0 = Mat::zeros(nfloors, stories.len());
        for (c, &s) in stories.iter().enumerate() {
            b0[(s - 1, c)] = 1.0;
            if s > 1 {
                b0[(s - 2, c)] = -1.0;
            }
        }
        let names = stories.iter().map(|s| format!("u{s}")).collect();
        Self::build(b0, unit_newtons, names)
    }

    /// Groups of identical inter-story devices: one control input per listed story driving
    /// `devices[i]` devices there (placement column `devices[i] (e_j - e_(j-1))`), so that
    /// `unit_newtons * u` is the force of one device and a capacity set by
    /// [`Actuators::with_capacity`] is per device. The ASCE 20-story benchmark's 25 devices of
    /// its sample controller are `devices = [4, 2, 2, 1, ..., 1]` on stories 1-20 (Ohtori et
    /// al. 2004, `ctrlr_20.m`: `Bmod = B K2 K1`, K1 = diag(ndev_flr)).
    ///
    /// ```
    /// use plumb_structure::Actuators;
    ///
    /// let a = Actuators::inter_story_devices(3, &[1, 2, 3], &[4, 2, 1], 1e6)?;
    /// assert_eq!((a.placement[(0, 0)], a.placement[(0, 1)], a.placement[(1, 1)]), (4.0, -2.0, 2.0));
    /// # Ok::<(), plumb_structure::StructureError>(())
    /// ```
    pub fn inter_story_devices(
        nfloors: usize,
        stories: &[usize],
        devices: &[usize],
        unit_newtons: f64,
    ) -> Result<Self, StructureError> {
        if devices.len() != stories.len() {
            return Err(StructureError::Length {
                what: "devices per story",
                expected: stories.len(),
                found: devices.len(),
            });
        }
        if let Some(i) = devices.iter().position(|&d| d == 0) {
            return Err(StructureError::NonPositive {
                what: "devices per story",
                index: i + 1,
                value: 0.0,
            });
        }
        let mut a = Self::inter_story(nfloors, stories, unit_newtons)?;
        for (c, &d) in devices.iter().enumerate() {
            for r in 0..nfloors {
                a.placement[(r, c)] *= d as f64;
            }
        }
        Ok(a)
    }

    /// One inter-story actuator in every story (the seed's B0).
    pub fn every_story(nfloors: usize, unit_newtons: f64) -> Result<Self, StructureError> {
        let stories: Vec<usize> = (1..=nfloors).collect();
        Self::inter_story(nfloors, &stories, unit_newtons)
    }

    /// A custom placement (nfloors x nact, dimensionless); names `u1`, `u2`, ...
    pub fn custom(placement: Mat<f64>, unit_newtons: f64) -> Result<Self, StructureError> {
        let names = (1..=placement.ncols()).map(|j| format!("u{j}")).collect();
        Self::build(placement, unit_newtons, names)
    }

    fn build(
        placement: Mat<f64>,
        unit_newtons: f64,
        names: Vec<String>,
    ) -> Result<Self, StructureError> {
        if placement.nrows() == 0 || placement.ncols() == 0 {
            return Err(StructureError::Empty {
                what: "actuator placement",
            });
        }
        check_finite(placement.as_ref(), "actuator placement")?;
        check_positive_list(&[unit_newtons], "unit_newtons")?;
        Ok(Self {
            placement,
            unit_newtons,
            capacity: None,
            names,
        })
    }

    /// Sets a force capacity (N, positive) per actuator.
    pub fn with_capacity(mut self, capacity: &[f64]) -> Result<Self, StructureError> {
        if capacity.len() != self.nactuators() {
            return Err(StructureError::Length {
                what: "actuator capacity",
                expected: self.nactuators(),
                found: capacity.len(),
            });
        }
        check_positive_list(capacity, "actuator capacity")?;
        self.capacity = Some(capacity.to_vec());
        Ok(self)
    }

    /// Replaces the actuator names.
    pub fn with_names<S: Into<String>>(
        mut self,
        names: impl IntoIterator<Item = S>,
    ) -> Result<Self, StructureError> {
        let names: Vec<String> = names.into_iter().map(Into::into).collect();
        if names.len() != self.nactuators() {
            return Err(StructureError::Names {
                what: "actuator names",
                expected: self.nactuators(),
                found: names.len(),
            });
        }
        self.names = names;
        Ok(self)
    }

    /// Number of actuators (control inputs).
    pub fn nactuators(&self) -> usize {
        self.placement.ncols()
    }

    /// Number of floors the placement is for.
    pub fn nfloors(&self) -> usize {
        self.placement.nrows()
    }

    /// Floor forces in N per control unit: `placement * unit_newtons`.
    pub fn force_matrix(&self) -> Mat<f64> {
        Mat::from_fn(self.nfloors(), self.nactuators(), |i, j| {
            self.placement[(i, j)] * self.unit_newtons
        })
    }

    /// Capacity of each actuator in control units (capacity / unit_newtons), if set.
    pub fn capacity_units(&self) -> Option<Vec<f64>> {
        self.capacity
            .as_ref()
            .map(|c| c.iter().map(|f| f / self.unit_newtons).collect())
    }
}
