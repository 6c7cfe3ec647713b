//! A 2-D frame builder: nodes (on levels and column lines, or anywhere), Euler-Bernoulli
//! beam-column and truss elements, fixities, rigid-floor (master-slave) constraints on the
//! horizontal degree of freedom and lumped masses, assembled into M and K over the active
//! degrees of freedom, and from there a [`Building`].
//!
//! Degrees of freedom: three per node, `ux` (horizontal, m), `uy` (vertical, m), `rz`
//! (rotation, rad, counter-clockwise). Element stiffness in local coordinates
//! (u1, v1, th1, u2, v2, th2), axial EA/L and, for a beam-column, the Euler-Bernoulli bending
//! terms 12EI/L^3, 6EI/L^2, 4EI/L, 2EI/L (no shear deformation, no P-delta), rotated to global
//! coordinates by the direction cosines c = dx/L, s = dy/L: `k = T' k_local T`
//! (Przemieniecki, *Theory of Matrix Structural Analysis*, 1968, sections 5.4 and 6.2;
//! McGuire, Gallagher & Ziemian, *Matrix Structural Analysis*, 2nd ed., 2000, eq. 4.34).
//!
//! Constraints: a fixed degree of freedom is removed; a slave's `ux` equals its master's, so
//! with the constraint matrix T (free DOFs x active DOFs, a 1 per row) the assembled matrices are
//! `M_r = T' M T`, `K_r = T' K T` (Cook, Malkus, Plesha & Witt, *Concepts and Applications of
//! Finite Element Analysis*, 4th ed., section 9.2, master-slave elimination). Active degrees of
//! freedom keep the global order (node by node, ux, uy, rz), skipping fixed and slave ones: the
//! ordering of the ASCE benchmark's `Bld_NLBM.m`.
//!
//! ```
//! use plumb_structure::frame::{Fixity, Frame, Section};
//!
//! // a cantilever column: tip lateral stiffness 3 EI / L^3
//! let (ei, l) = (2.0e8, 4.0);
//! let mut f = Frame::new();
//! let base = f.add_node(0.0, 0.0)?;
//! let tip = f.add_node(0.0, l)?;
//! f.add_beam_column(base, tip, Section { ea: 1e12, ei })?;
//! f.fix(base, Fixity::FIXED)?;
//! f.add_mass(tip, [1.0e4, 1.0e4, 1.0])?;
//! let a = f.assemble()?;
//! let k = a.lateral_stiffness(tip)?;
//! assert!((k - 3.0 * ei / l.powi(3)).abs() < 1e-9 * k);
//! # Ok::<(), plumb_structure::StructureError>(())
//! ```

use faer::Mat;
use serde::{Deserialize, Serialize};

use plumb_dense::{Llt, Parallelism};

use crate::la::check_positive_list;
use crate::{Building, Floor, StructureError};

/// One of a node's three degrees of freedom.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dof {
    /// Horizontal displacement (m).
    Ux,
    /// Vertical displacement (m).
    Uy,
    /// Rotation (rad, counter-clockwise).
    Rz,
}

impl Dof {
    fn index(self) -> usize {
        match self {
            Dof::Ux => 0,
            Dof::Uy => 1,
            Dof::Rz => 2,
        }
    }
    const ALL: [Dof; 3] = [Dof::Ux, Dof::Uy, Dof::Rz];
}

/// Elastic section properties: axial rigidity EA (N) and flexural rigidity EI (N m^2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Section {
    /// Axial rigidity EA (N).
    pub ea: f64,
    /// Flexural rigidity EI (N m^2).
    pub ei: f64,
}

impl Section {
    /// A splice section: the weighted mean `w_lower * lower + (1 - w_lower) * upper` of both
    /// properties (the ASCE benchmark's column splices use w_lower = 6/13: Ohtori et al. 2004,
    /// `struct20.m`).
    pub fn splice(lower: Section, upper: Section, lower_weight: f64) -> Section {
        let w = lower_weight;
        Section {
            ea: w * lower.ea + (1.0 - w) * upper.ea,
            ei: w * lower.ei + (1.0 - w) * upper.ei,
        }
    }
}

/// How an element resists deformation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ElementKind {
    /// Euler-Bernoulli beam-column: axial EA/L and bending EI, both ends fixed to the nodes.
    BeamColumn,
    /// Axial-only bar EA/L (pinned at both ends; EI unused).
    Truss,
}

/// An element between nodes `i` and `j` (0-based node indices).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Element {
    /// First node.
    pub i: usize,
    /// Second node.
    pub j: usize,
    /// Beam-column or truss.
    pub kind: ElementKind,
    /// Section properties.
    pub section: Section,
}

/// Which of a node's degrees of freedom are restrained (true = fixed).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Fixity {
    /// Horizontal displacement restrained.
    pub ux: bool,
    /// Vertical displacement restrained.
    pub uy: bool,
    /// Rotation restrained.
    pub rz: bool,
}

impl Fixity {
    /// All three restrained (a fixed support).
    pub const FIXED: Fixity = Fixity {
        ux: true,
        uy: true,
        rz: true,
    };
    /// Both displacements restrained, rotation free (a pin).
    pub const PINNED: Fixity = Fixity {
        ux: true,
        uy: true,
        rz: false,
    };
    fn get(self, d: Dof) -> bool {
        match d {
            Dof::Ux => self.ux,
            Dof::Uy => self.uy,
            Dof::Rz => self.rz,
        }
    }
}

/// A 2-D frame being built; [`Frame::assemble`] gives its matrices.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Frame {
    nodes: Vec<(f64, f64)>,
    elements: Vec<Element>,
    fixities: Vec<Fixity>,
    /// master node -> slaves (ux)
    rigid: Vec<(usize, Vec<usize>)>,
    masses: Vec<[f64; 3]>,
    /// (levels, lines) of a grid frame
    grid: Option<(usize, usize)>,
}

/// What became of a node's degree of freedom in the assembly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DofState {
    /// An active degree of freedom, its index in the assembled matrices.
    Active(usize),
    /// Restrained (zero relative to the ground).
    Fixed,
    /// A rigid-floor slave: equal to the active degree of freedom `master`.
    Slave {
        /// Index of the master's degree of freedom in the assembled matrices.
        master: usize,
    },
}

/// The assembled frame: M and K over the active degrees of freedom (fixed ones eliminated,
/// slaves condensed onto their masters), and the map from nodes to them.
#[derive(Debug, Clone, PartialEq)]
pub struct AssembledFrame {
    /// Mass matrix over the active degrees of freedom.
    pub m: Mat<f64>,
    /// Stiffness matrix over the active degrees of freedom.
    pub k: Mat<f64>,
    /// The node and degree of freedom of each active one, in order.
    pub dofs: Vec<(usize, Dof)>,
    states: Vec<[DofState; 3]>,
    coords: Vec<(f64, f64)>,
}

/// Per node its three states, and the active degrees of freedom in order.
type DofTable = (Vec<[DofState; 3]>, Vec<(usize, Dof)>);

fn node_error(what: &'static str, node: usize, nnodes: usize) -> StructureError {
    StructureError::Node { what, node, nnodes }
}

impl Frame {
    /// An empty frame.
    pub fn new() -> Self {
        Self::default()
    }

    /// A frame with nodes on a grid of levels and column lines: level 0 at y = 0, level l at the
    /// sum of the first l story heights; line 0 at x = 0, line b at the sum of the first b bay
    /// widths. Node index = `level * (bays + 1) + line` ([`Frame::node_at`]). No elements yet.
    pub fn grid(story_heights: &[f64], bay_widths: &[f64]) -> Result<Self, StructureError> {
        check_positive_list(story_heights, "story heights")?;
        check_positive_list(bay_widths, "bay widths")?;
        let mut f = Self::new();
        let mut y = 0.0;
        for level in 0..=story_heights.len() {
            let mut x = 0.0;
            for line in 0..=bay_widths.len() {
                f.add_node(x, y)?;
                if line < bay_widths.len() {
                    x += bay_widths[line];
                }
            }
            if level < story_heights.len() {
                y += story_heights[level];
            }
        }
        f.grid = Some((story_heights.len() + 1, bay_widths.len() + 1));
        Ok(f)
    }

    /// The node at `level` and column `line` of a [`Frame::grid`] frame.
    pub fn node_at(&self, level: usize, line: usize) -> Result<usize, StructureError> {
        let (levels, lines) = self.grid.ok_or(StructureError::Numerical {
            what: "frame",
            detail: "node_at needs a frame built by Frame::grid".into(),
        })?;
        if level >= levels || line >= lines {
            return Err(StructureError::Numerical {
                what: "frame",
                detail: format!(
                    "no node at level {level}, line {line} ({levels} levels x {lines} lines)"
                ),
            });
        }
        Ok(level * lines + line)
    }

    /// Adds a node at (x, y) (m); returns its index.
    pub fn add_node(&mut self, x: f64, y: f64) -> Result<usize, StructureError> {
        if !(x.is_finite() && y.is_finite()) {
            return Err(StructureError::NonFinite {
                what: "node coordinates",
                index: self.nodes.len() + 1,
            });
        }
        self.nodes.push((x, y));
        self.fixities.push(Fixity::default());
        self.masses.push([0.0; 3]);
        Ok(self.nodes.len() - 1)
    }

    /// Number of nodes.
    pub fn nnodes(&self) -> usize {
        self.nodes.len()
    }
    /// Coordinates (x, y) of a node.
    pub fn coordinates(&self, node: usize) -> Option<(f64, f64)> {
        self.nodes.get(node).copied()
    }
    /// The elements added so far.
    pub fn elements(&self) -> &[Element] {
        &self.elements
    }

    fn check_node(&self, what: &'static str, node: usize) -> Result<(), StructureError> {
        if node >= self.nodes.len() {
            return Err(node_error(what, node, self.nodes.len()));
        }
        Ok(())
    }

    /// Adds an element; returns its index. Errors on unknown or coincident nodes and on
    /// non-positive EA (or EI, for a beam-column).
    pub fn add_element(
        &mut self,
        i: usize,
        j: usize,
        kind: ElementKind,
        section: Section,
    ) -> Result<usize, StructureError> {
        self.check_node("element node", i)?;
        self.check_node("element node", j)?;
        let index = self.elements.len() + 1;
        if self.length(i, j) <= 0.0 {
            return Err(StructureError::Numerical {
                what: "frame element",
                detail: format!("element {index} joins nodes {i} and {j}, which coincide"),
            });
        }
        check_positive_list(&[section.ea], "element EA")?;
        if kind == ElementKind::BeamColumn {
            check_positive_list(&[section.ei], "element EI")?;
        }
        self.elements.push(Element {
            i,
            j,
            kind,
            section,
        });
        Ok(self.elements.len() - 1)
    }

    /// Adds a beam-column element ([`ElementKind::BeamColumn`]).
    pub fn add_beam_column(
        &mut self,
        i: usize,
        j: usize,
        section: Section,
    ) -> Result<usize, StructureError> {
        self.add_element(i, j, ElementKind::BeamColumn, section)
    }

    /// Adds a truss (axial-only) element ([`ElementKind::Truss`]).
    pub fn add_truss(&mut self, i: usize, j: usize, ea: f64) -> Result<usize, StructureError> {
        self.add_element(i, j, ElementKind::Truss, Section { ea, ei: 0.0 })
    }

    /// Restrains degrees of freedom of a node (adds to any earlier fixity).
    pub fn fix(&mut self, node: usize, fixity: Fixity) -> Result<(), StructureError> {
        self.check_node("fixed node", node)?;
        let f = &mut self.fixities[node];
        f.ux |= fixity.ux;
        f.uy |= fixity.uy;
        f.rz |= fixity.rz;
        Ok(())
    }

    /// A rigid floor: the horizontal displacement of each slave equals the master's.
    pub fn rigid_floor(&mut self, master: usize, slaves: &[usize]) -> Result<(), StructureError> {
        self.check_node("rigid-floor master", master)?;
        for &s in slaves {
            self.check_node("rigid-floor slave", s)?;
        }
        self.rigid.push((master, slaves.to_vec()));
        Ok(())
    }

    /// Adds lumped masses `[ux (kg), uy (kg), rz (kg m^2)]` at a node (finite, non-negative).
    pub fn add_mass(&mut self, node: usize, mass: [f64; 3]) -> Result<(), StructureError> {
        self.check_node("mass node", node)?;
        for (d, &v) in mass.iter().enumerate() {
            if !v.is_finite() {
                return Err(StructureError::NonFinite {
                    what: "nodal mass",
                    index: d + 1,
                });
            }
            if v < 0.0 {
                return Err(StructureError::Negative {
                    what: "nodal mass",
                    index: d + 1,
                    value: v,
                });
            }
        }
        for (acc, v) in self.masses[node].iter_mut().zip(mass) {
            *acc += v;
        }
        Ok(())
    }

    /// Lumps an element's mass at its ends: `mass / 2` on ux and uy of each end node and
    /// `rotational` (kg m^2) on each end's rz (the ASCE benchmark's rule gives
    /// `mass / 2 * alpha L^2 / 210`, alpha = 1e-6).
    pub fn lump_element_mass(
        &mut self,
        element: usize,
        mass: f64,
        rotational: f64,
    ) -> Result<(), StructureError> {
        let e = *self
            .elements
            .get(element)
            .ok_or(StructureError::Numerical {
                what: "element mass",
                detail: format!(
                    "element {element} does not exist ({} elements)",
                    self.elements.len()
                ),
            })?;
        for node in [e.i, e.j] {
            self.add_mass(node, [mass / 2.0, mass / 2.0, rotational])?;
        }
        Ok(())
    }

    /// The lumped masses at a node.
    pub fn mass_at(&self, node: usize) -> Option<[f64; 3]> {
        self.masses.get(node).copied()
    }

    /// Length of an element between two nodes.
    pub fn length(&self, i: usize, j: usize) -> f64 {
        let (a, b) = (self.nodes[i], self.nodes[j]);
        (b.0 - a.0).hypot(b.1 - a.1)
    }

    /// The states of every node's degrees of freedom after constraints.
    fn dof_states(&self) -> Result<DofTable, StructureError> {
        let nn = self.nodes.len();
        // slave -> master
        let mut master_of: Vec<Option<usize>> = vec![None; nn];
        for (m, slaves) in &self.rigid {
            for &s in slaves {
                if s == *m {
                    return Err(StructureError::Constraint {
                        detail: format!("node {s} is its own rigid-floor master"),
                    });
                }
                if master_of[s].is_some() {
                    return Err(StructureError::Constraint {
                        detail: format!("node {s} is a slave of two rigid floors"),
                    });
                }
                if self.fixities[s].ux {
                    return Err(StructureError::Constraint {
                        detail: format!("rigid-floor slave {s} has its ux fixed"),
                    });
                }
                master_of[s] = Some(*m);
            }
        }
        for (m, _) in &self.rigid {
            if master_of[*m].is_some() {
                return Err(StructureError::Constraint {
                    detail: format!("rigid-floor master {m} is another floor's slave"),
                });
            }
            if self.fixities[*m].ux {
                return Err(StructureError::Constraint {
                    detail: format!("rigid-floor master {m} has its ux fixed"),
                });
            }
        }
        let mut states = vec![[DofState::Fixed; 3]; nn];
        let mut dofs = Vec::new();
        for node in 0..nn {
            for d in Dof::ALL {
                if self.fixities[node].get(d) || (d == Dof::Ux && master_of[node].is_some()) {
                    continue;
                }
                states[node][d.index()] = DofState::Active(dofs.len());
                dofs.push((node, d));
            }
        }
        for node in 0..nn {
            if let Some(m) = master_of[node] {
                if let DofState::Active(a) = states[m][0] {
                    states[node][0] = DofState::Slave { master: a };
                }
            }
        }
        Ok((states, dofs))
    }

    /// Global 6x6 stiffness of an element (order u1, v1, th1, u2, v2, th2).
    fn element_stiffness(&self, e: &Element) -> [[f64; 6]; 6] {
        let (a, b) = (self.nodes[e.i], self.nodes[e.j]);
        let l = self.length(e.i, e.j);
        let (c, s) = ((b.0 - a.0) / l, (b.1 - a.1) / l);
        let mut kl = [[0.0; 6]; 6];
        let ea = e.section.ea / l;
        kl[0][0] = ea;
        kl[0][3] = -ea;
        kl[3][0] = -ea;
        kl[3][3] = ea;
        if e.kind == ElementKind::BeamColumn {
            let ei = e.section.ei;
            let (k12, k6, k4, k2) = (
                12.0 * ei / l.powi(3),
                6.0 * ei / (l * l),
                4.0 * ei / l,
                2.0 * ei / l,
            );
            let bend = [
                [k12, k6, -k12, k6],
                [k6, k4, -k6, k2],
                [-k12, -k6, k12, -k6],
                [k6, k2, -k6, k4],
            ];
            let idx = [1, 2, 4, 5];
            for (p, &r) in idx.iter().enumerate() {
                for (q, &cc) in idx.iter().enumerate() {
                    kl[r][cc] = bend[p][q];
                }
            }
        }
        // T = blockdiag(R, 1, R, 1), R = [[c, s], [-s, c]]; k = T' kl T
        let mut t = [[0.0; 6]; 6];
        for o in [0, 3] {
            t[o][o] = c;
            t[o][o + 1] = s;
            t[o + 1][o] = -s;
            t[o + 1][o + 1] = c;
            t[o + 2][o + 2] = 1.0;
        }
        let mut kt = [[0.0; 6]; 6];
        for r in 0..6 {
            for cc in 0..6 {
                kt[r][cc] = (0..6).map(|p| kl[r][p] * t[p][cc]).sum();
            }
        }
        let mut k = [[0.0; 6]; 6];
        for r in 0..6 {
            for cc in 0..6 {
                k[r][cc] = (0..6).map(|p| t[p][r] * kt[p][cc]).sum();
            }
        }
        k
    }

    /// Assembles M and K over the active degrees of freedom. Errors on inconsistent
    /// constraints; a mechanism or a massless degree of freedom shows later, as a K or M that
    /// is not positive definite ([`Building::new`]).
    pub fn assemble(&self) -> Result<AssembledFrame, StructureError> {
        if self.nodes.is_empty() {
            return Err(StructureError::Empty {
                what: "frame nodes",
            });
        }
        let (states, dofs) = self.dof_states()?;
        let n = dofs.len();
        if n == 0 {
            return Err(StructureError::Empty {
                what: "active degrees of freedom",
            });
        }
        let target = |node: usize, d: usize| match states[node][d] {
            DofState::Active(a) => Some(a),
            DofState::Slave { master } => Some(master),
            DofState::Fixed => None,
        };
        let mut k = Mat::zeros(n, n);
        for e in &self.elements {
            let ke = self.element_stiffness(e);
            let map: Vec<Option<usize>> = (0..6)
                .map(|p| target(if p < 3 { e.i } else { e.j }, p % 3))
                .collect();
            for p in 0..6 {
                let Some(r) = map[p] else { continue };
                for q in 0..6 {
                    if let Some(c) = map[q] {
                        k[(r, c)] += ke[p][q];
                    }
                }
            }
        }
        let mut m = Mat::zeros(n, n);
        for node in 0..self.nodes.len() {
            for d in 0..3 {
                if let Some(a) = target(node, d) {
                    m[(a, a)] += self.masses[node][d];
                }
            }
        }
        Ok(AssembledFrame {
            m,
            k,
            dofs,
            states,
            coords: self.nodes.clone(),
        })
    }
}

impl AssembledFrame {
    /// Number of active degrees of freedom.
    pub fn ndof(&self) -> usize {
        self.dofs.len()
    }

    /// What became of a node's degree of freedom.
    pub fn state(&self, node: usize, dof: Dof) -> Result<DofState, StructureError> {
        self.states
            .get(node)
            .map(|s| s[dof.index()])
            .ok_or_else(|| node_error("node", node, self.states.len()))
    }

    /// The active degree of freedom that carries a node's `dof` (its master's for a slave);
    /// an error if it is fixed.
    pub fn active(&self, node: usize, dof: Dof) -> Result<usize, StructureError> {
        match self.state(node, dof)? {
            DofState::Active(a) | DofState::Slave { master: a } => Ok(a),
            DofState::Fixed => Err(StructureError::Constraint {
                detail: format!("node {node}'s {dof:?} is fixed"),
            }),
        }
    }

    /// The ground influence vector of a horizontal ground motion: 1 on every active ux (all
    /// horizontal supports move together), 0 on uy and rz.
    pub fn horizontal_influence(&self) -> Vec<f64> {
        self.dofs
            .iter()
            .map(|&(_, d)| if d == Dof::Ux { 1.0 } else { 0.0 })
            .collect()
    }

    /// The static lateral stiffness at a node: `1 / x`, x the ux displacement of the node under
    /// a unit horizontal force there (K x = e, by Cholesky).
    pub fn lateral_stiffness(&self, node: usize) -> Result<f64, StructureError> {
        let a = self.active(node, Dof::Ux)?;
        let n = self.ndof();
        let llt = Llt::new(self.k.as_ref(), "K", Parallelism::Auto.par(n))?;
        let e = Mat::from_fn(n, 1, |i, _| if i == a { 1.0 } else { 0.0 });
        let x = llt.solve(&e);
        Ok(1.0 / x[(a, 0)])
    }

    /// A [`Building`] of this frame under horizontal ground motion: floors `(name, node)`
    /// bottom first, each the ux of its node (a rigid floor's master, or any node whose ux is
    /// active), the story heights, r from [`AssembledFrame::horizontal_influence`]. DOF names
    /// `n<node>_<ux|uy|rz>` (0-based node indices). No damping yet.
    pub fn building(
        &self,
        floors: &[(String, usize)],
        heights: &[f64],
    ) -> Result<Building, StructureError> {
        let fl = floors
            .iter()
            .map(|(name, node)| Ok(Floor::dof(name.clone(), self.active(*node, Dof::Ux)?)))
            .collect::<Result<Vec<_>, StructureError>>()?;
        let names: Vec<String> = self
            .dofs
            .iter()
            .map(|&(node, d)| {
                let s = match d {
                    Dof::Ux => "ux",
                    Dof::Uy => "uy",
                    Dof::Rz => "rz",
                };
                format!("n{node}_{s}")
            })
            .collect();
        Building::new(
            self.m.clone(),
            self.k.clone(),
            self.horizontal_influence(),
            fl,
            heights,
        )?
        .with_dof_names(names)
    }

    /// Coordinates of a node.
    pub fn coordinates(&self, node: usize) -> Option<(f64, f64)> {
        self.coords.get(node).copied()
    }
}
