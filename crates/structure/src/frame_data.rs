//! A 2-D frame as data (serde): nodes, sections (with splices), elements with their masses,
//! fixities, rigid floors, nodal masses, the observed floors and the damping rule; the format of
//! `configs/benchmark20/frame.json` (documented in `configs/benchmark20/README.md`), read by
//! [`FrameData::from_json_file`] and built by [`FrameData::building`].

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::files::FileError;
use crate::frame::{ElementKind, Fixity, Frame, Section};
use crate::{Building, Damping, StructureError};

/// A node: an id (any integer, unique) and its coordinates (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeData {
    /// Node id, referenced by elements, fixities, rigid floors, masses and floors.
    pub id: i64,
    /// Horizontal coordinate (m).
    pub x: f64,
    /// Vertical coordinate (m, positive upward).
    pub y: f64,
}

/// A section: its properties, or a splice of two other sections.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged, deny_unknown_fields)]
pub enum SectionData {
    /// EA (N) and EI (N m^2).
    Properties {
        /// Axial rigidity (N).
        ea: f64,
        /// Flexural rigidity (N m^2).
        ei: f64,
    },
    /// `lower_weight * lower + (1 - lower_weight) * upper` ([`Section::splice`]).
    Splice {
        /// The splice rule.
        splice: SpliceData,
    },
}

/// A splice section's rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpliceData {
    /// Name of the section below the splice.
    pub lower: String,
    /// Name of the section above.
    pub upper: String,
    /// Weight of the lower section (the benchmark's 6/13).
    pub lower_weight: f64,
}

/// An element between two nodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElementData {
    /// Element id (for messages).
    pub id: i64,
    /// `beam_column` or `truss`.
    pub kind: ElementKind,
    /// The two node ids.
    pub nodes: [i64; 2],
    /// Name of its section.
    pub section: String,
    /// Mass carried by the element (kg, default 0), lumped at its ends by
    /// [`FrameData::element_mass_lumping`].
    #[serde(default)]
    pub mass: f64,
}

/// How element masses are lumped: `mass / 2` on ux and uy of each end and
/// `mass / 2 * rotational_factor * L^2 / 210` on its rz (the benchmark's rule, factor 1e-6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LumpingData {
    /// The factor of the rotational masses.
    pub rotational_factor: f64,
}

/// Restrained degrees of freedom of a node (absent ones free).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixityData {
    /// Node id.
    pub node: i64,
    /// Horizontal displacement restrained.
    #[serde(default)]
    pub ux: bool,
    /// Vertical displacement restrained.
    #[serde(default)]
    pub uy: bool,
    /// Rotation restrained.
    #[serde(default)]
    pub rz: bool,
}

/// A rigid floor: the slaves' ux equal the master's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidFloorData {
    /// Master node id.
    pub master: i64,
    /// Slave node ids.
    pub slaves: Vec<i64>,
}

/// Masses added at a node (kg; rz in kg m^2; absent ones 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodalMassData {
    /// Node id.
    pub node: i64,
    /// Horizontal mass (kg).
    #[serde(default)]
    pub ux: f64,
    /// Vertical mass (kg).
    #[serde(default)]
    pub uy: f64,
    /// Rotational mass (kg m^2).
    #[serde(default)]
    pub rz: f64,
    /// Where the value comes from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// An observed floor, bottom first: its name, the node whose ux is its displacement, the
/// height of the story below it and (optionally) its base-shear mass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloorData {
    /// Floor name.
    pub name: String,
    /// Node id (a rigid floor's master or slave, or any node with an active ux).
    pub node: i64,
    /// Height of the story below the floor (m).
    pub height: f64,
    /// Mass in the base shear (kg); default the floor's lateral mass.
    #[serde(default)]
    pub base_shear_mass: Option<f64>,
}

/// The damping rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum DampingData {
    /// Rayleigh damping with `ratios[i]` in mode `modes[i]` (1-based).
    Rayleigh {
        /// The two modes.
        modes: [usize; 2],
        /// Their damping ratios.
        ratios: [f64; 2],
    },
    /// Modal damping: one ratio for every mode, or one per mode.
    Modal(Vec<f64>),
}

/// A 2-D frame as data; every id refers to [`NodeData::id`], every section name to a key of
/// [`FrameData::sections`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameData {
    /// What the frame is.
    #[serde(default)]
    pub title: Option<String>,
    /// Units (informative; plumb reads SI).
    #[serde(default)]
    pub units: Option<String>,
    /// The nodes.
    pub nodes: Vec<NodeData>,
    /// The sections by name.
    pub sections: BTreeMap<String, SectionData>,
    /// The elements.
    pub elements: Vec<ElementData>,
    /// How element masses are lumped (required when an element has mass).
    #[serde(default)]
    pub element_mass_lumping: Option<LumpingData>,
    /// Restrained degrees of freedom.
    #[serde(default)]
    pub fixities: Vec<FixityData>,
    /// Rigid floors.
    #[serde(default)]
    pub rigid_floors: Vec<RigidFloorData>,
    /// Masses added at nodes.
    #[serde(default)]
    pub nodal_masses: Vec<NodalMassData>,
    /// The observed floors, bottom first.
    pub floors: Vec<FloorData>,
    /// The damping rule (none: undamped).
    #[serde(default)]
    pub damping: Option<DampingData>,
}

fn field(field: String, detail: impl Into<String>) -> StructureError {
    StructureError::Field {
        field,
        detail: detail.into(),
    }
}

impl FrameData {
    /// Parses the JSON text of a frame (`label` names it in errors).
    pub fn from_json_str(text: &str, label: impl AsRef<Path>) -> Result<Self, FileError> {
        serde_json::from_str(text).map_err(|e| FileError::Format {
            path: label.as_ref().to_path_buf(),
            field: "frame data".into(),
            line: Some(e.line()),
            detail: e.to_string(),
        })
    }

    /// Reads a frame's JSON file.
    pub fn from_json_file(path: impl AsRef<Path>) -> Result<Self, FileError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| FileError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_json_str(&text, path)
    }

    /// The sections by name, splices resolved (a splice of a splice is allowed, a cycle is an
    /// error).
    pub fn resolved_sections(&self) -> Result<BTreeMap<String, Section>, StructureError> {
        let mut out = BTreeMap::new();
        for name in self.sections.keys() {
            let s = self.section(name, 0)?;
            out.insert(name.clone(), s);
        }
        Ok(out)
    }

    fn section(&self, name: &str, depth: usize) -> Result<Section, StructureError> {
        if depth > self.sections.len() {
            return Err(field(
                format!("sections.{name}"),
                "splices refer to each other in a cycle",
            ));
        }
        match self.sections.get(name) {
            None => Err(field(format!("sections.{name}"), "no such section")),
            Some(SectionData::Properties { ea, ei }) => Ok(Section { ea: *ea, ei: *ei }),
            Some(SectionData::Splice { splice }) => {
                let w = splice.lower_weight;
                if !(0.0..=1.0).contains(&w) {
                    return Err(field(
                        format!("sections.{name}.splice.lower_weight"),
                        format!("{w} is not in [0, 1]"),
                    ));
                }
                let lower = self.section(&splice.lower, depth + 1)?;
                let upper = self.section(&splice.upper, depth + 1)?;
                Ok(Section::splice(lower, upper, w))
            }
        }
    }

    /// The frame and the map from node ids to its node indices.
    pub fn frame(&self) -> Result<(Frame, BTreeMap<i64, usize>), StructureError> {
        let mut f = Frame::new();
        let mut ids = BTreeMap::new();
        for (i, n) in self.nodes.iter().enumerate() {
            let idx = f
                .add_node(n.x, n.y)
                .map_err(|e| field(format!("nodes[{i}]"), e.to_string()))?;
            if ids.insert(n.id, idx).is_some() {
                return Err(field(
                    format!("nodes[{i}].id"),
                    format!("node id {} is listed twice", n.id),
                ));
            }
        }
        let node = |id: i64, at: String| -> Result<usize, StructureError> {
            ids.get(&id)
                .copied()
                .ok_or_else(|| field(at, format!("no node with id {id}")))
        };
        let sections = self.resolved_sections()?;
        let lumping = self.element_mass_lumping.as_ref();
        for (i, e) in self.elements.iter().enumerate() {
            let at = |what: &str| format!("elements[{i}] (id {}).{what}", e.id);
            let a = node(e.nodes[0], at("nodes"))?;
            let b = node(e.nodes[1], at("nodes"))?;
            let s = *sections
                .get(&e.section)
                .ok_or_else(|| field(at("section"), format!("no section named {:?}", e.section)))?;
            let idx = f
                .add_element(a, b, e.kind, s)
                .map_err(|err| field(at("nodes"), err.to_string()))?;
            if !(e.mass.is_finite() && e.mass >= 0.0) {
                return Err(field(
                    at("mass"),
                    format!("{} must be finite and non-negative", e.mass),
                ));
            }
            if e.mass > 0.0 {
                let rule = lumping.ok_or_else(|| {
                    field(
                        at("mass"),
                        "an element carries mass but element_mass_lumping is missing",
                    )
                })?;
                let l = f.length(a, b);
                let rz = e.mass / 2.0 * rule.rotational_factor * l * l / 210.0;
                f.lump_element_mass(idx, e.mass, rz)
                    .map_err(|err| field(at("mass"), err.to_string()))?;
            }
        }
        for (i, x) in self.fixities.iter().enumerate() {
            let n = node(x.node, format!("fixities[{i}].node"))?;
            f.fix(
                n,
                Fixity {
                    ux: x.ux,
                    uy: x.uy,
                    rz: x.rz,
                },
            )?;
        }
        for (i, r) in self.rigid_floors.iter().enumerate() {
            let m = node(r.master, format!("rigid_floors[{i}].master"))?;
            let slaves = r
                .slaves
                .iter()
                .map(|&s| node(s, format!("rigid_floors[{i}].slaves")))
                .collect::<Result<Vec<_>, _>>()?;
            f.rigid_floor(m, &slaves)?;
        }
        for (i, m) in self.nodal_masses.iter().enumerate() {
            let n = node(m.node, format!("nodal_masses[{i}].node"))?;
            f.add_mass(n, [m.ux, m.uy, m.rz])
                .map_err(|err| field(format!("nodal_masses[{i}]"), err.to_string()))?;
        }
        Ok((f, ids))
    }

    /// The [`Building`] of this frame: assembled ([`Frame::assemble`]), its floors, story
    /// heights and base-shear masses from [`FrameData::floors`], r on every active ux, and
    /// the damping rule applied.
    ///
    /// ```
    /// use plumb_structure::frame_data::FrameData;
    ///
    /// // a one-story portal: two columns, a beam carrying 2e4 kg, a rigid floor
    /// let text = r#"{
    ///   "nodes": [{"id": 1, "x": 0, "y": 0}, {"id": 2, "x": 6, "y": 0},
    ///             {"id": 3, "x": 0, "y": 3}, {"id": 4, "x": 6, "y": 3}],
    ///   "sections": {"c": {"ea": 1e14, "ei": 1e8}, "b": {"ea": 1e14, "ei": 1e14}},
    ///   "elements": [{"id": 1, "kind": "beam_column", "nodes": [1, 3], "section": "c"},
    ///                {"id": 2, "kind": "beam_column", "nodes": [2, 4], "section": "c"},
    ///                {"id": 3, "kind": "beam_column", "nodes": [3, 4], "section": "b", "mass": 2e4}],
    ///   "element_mass_lumping": {"rotational_factor": 1e-6},
    ///   "fixities": [{"node": 1, "ux": true, "uy": true, "rz": true},
    ///                {"node": 2, "ux": true, "uy": true, "rz": true}],
    ///   "rigid_floors": [{"master": 3, "slaves": [4]}],
    ///   "floors": [{"name": "roof", "node": 4, "height": 3}],
    ///   "damping": {"rayleigh": {"modes": [1, 2], "ratios": [0.02, 0.02]}}
    /// }"#;
    /// let b = FrameData::from_json_str(text, "portal.json")?.building()?;
    /// // a nearly rigid beam on nearly inextensible columns: two fixed-guided columns,
    /// // k = 2 * 12 EI / h^3
    /// let w1 = b.natural_frequencies()?[0];
    /// let exact = (24.0 * 1e8 / 27.0 / 2e4_f64).sqrt();
    /// assert!((w1 - exact).abs() < 1e-4 * exact, "{w1} {exact}");
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn building(&self) -> Result<Building, StructureError> {
        let (f, ids) = self.frame()?;
        let a = f.assemble()?;
        if self.floors.is_empty() {
            return Err(field("floors".into(), "no floors listed"));
        }
        let mut floors = Vec::with_capacity(self.floors.len());
        for (i, fl) in self.floors.iter().enumerate() {
            let n = ids.get(&fl.node).copied().ok_or_else(|| {
                field(
                    format!("floors[{i}].node"),
                    format!("no node with id {}", fl.node),
                )
            })?;
            floors.push((fl.name.clone(), n));
        }
        let heights: Vec<f64> = self.floors.iter().map(|f| f.height).collect();
        let mut b = a.building(&floors, &heights)?;
        if self.floors.iter().any(|f| f.base_shear_mass.is_some()) {
            let masses: Vec<f64> = self
                .floors
                .iter()
                .zip(b.base_shear_masses())
                .map(|(f, &d)| f.base_shear_mass.unwrap_or(d))
                .collect();
            b = b.with_base_shear_masses(&masses)?;
        }
        let names: Vec<String> = a
            .dofs
            .iter()
            .map(|&(n, d)| {
                let id = self.nodes[n].id;
                format!(
                    "node{id}_{}",
                    match d {
                        crate::frame::Dof::Ux => "ux",
                        crate::frame::Dof::Uy => "uy",
                        crate::frame::Dof::Rz => "rz",
                    }
                )
            })
            .collect();
        b = b.with_dof_names(names)?;
        match &self.damping {
            None => Ok(b),
            Some(DampingData::Rayleigh { modes, ratios }) => b.with_damping(&Damping::Rayleigh {
                ratio_i: ratios[0],
                mode_i: modes[0],
                ratio_j: ratios[1],
                mode_j: modes[1],
            }),
            Some(DampingData::Modal(r)) => b.with_damping(&Damping::Modal(r.clone())),
        }
    }
}
