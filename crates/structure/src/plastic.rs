//! Concentrated plasticity in 2-D frames: a rotational hinge at each end of a beam-column whose
//! moment-curvature backbone is trilinear (the ASCE nonlinear benchmark's section data: EI1 to the
//! curvature d1, EI2 to d2, EI3 after; Ohtori, Christenson, Spencer & Dyke, "Benchmark control
//! problems for seismically excited nonlinear buildings", J. Eng. Mech. 130(4):366-385, 2004).
//!
//! # The hinge
//! The benchmark's own hysteresis rule is in a compiled block whose source is not public. plumb
//! uses the standard kinematic-hardening (Masing) rule, as a series Iwan (Mroz multi-surface)
//! model: the plastic curvature is the sum of two kinematic-hardening units,
//!
//! ```text
//!   phi_p = c1 a1 + c2 a2,   c1 = 1/EI2 - 1/EI1,  c2 = 1/EI3 - 1/EI2,
//!   |M - a_k| <= My_k,       My_1 = M1 = EI1 d1,   My_2 = M2 = M1 + EI2 (d2 - d1),
//! ```
//!
//! each back moment `a_k` moving only to keep `M` on or inside its surface. Loaded from rest it
//! follows the trilinear backbone exactly; after a reversal each unit re-yields after a change of
//! `2 My_k`, so the unloading branches are the backbone doubled (Masing's rule; W. D. Iwan, "On a
//! class of models for the yielding behavior of continuous and composite systems", J. Appl.
//! Mech. 34, 1967). The update is explicit in the moment, so the hinge is stress driven.
//!
//! # The element
//! Hinges are springs in series with the elastic Euler-Bernoulli element. The moment-curvature
//! data becomes a moment-rotation spring under the usual assumption of antisymmetric bending
//! (inflection point at mid-span; the one-component model of M. F. Giberson, "Two nonlinear
//! beams with definitions of ductility", J. Struct. Div. ASCE 95(ST2), 1969): an end rotation
//! `theta = M L / (6 EI)`, so the spring rotation is `theta_p = (L / 6) phi_p` and the end
//! curvature `phi = M / EI1 + phi_p`. With chord rotations `theta = [theta_i, theta_j]` the end
//! moments M solve `F_e M + theta_p(M) = theta`, `F_e = L/(6 EI1) [[2, -1], [-1, 2]]`
//! (a 2x2 Newton per element; the map is monotone, hardening slopes are positive), and the
//! element's tangent is `(F_e + diag(d theta_p / dM))^-1`. Axial stiffness stays elastic (no
//! axial-moment interaction, no P-delta: the benchmark's elements have neither).
//!
//! # Ductility and energy (the benchmark's J7-J10)
//! A connection's ductility is `|phi| / d1`, its energy `int M dtheta` with `theta = (L/6) phi`
//! the member end's rotation (J), and a connection is plastic when its ductility passed 1. The
//! benchmark's `EvalNLBM.m` reads these per member end from its compiled block. The paper
//! normalises the energy by the yield moment and curvature, but the published uncontrolled
//! values (`E_max` of unctrl20.mat) are this energy in kN m, unnormalised: on the ten cases
//! `int M dtheta / (EI1 d1^2)` is 10-200x off them and `int M dtheta` in kN m within -54 % to
//! +10 % (-76 % on Kobe 1.0, where the hysteresis rule differs most). The elastic cases, whose
//! histories match the benchmark's to 3e-7, are -29 % (El Centro) and -44 % (Hachinohe) off:
//! so the unit is the benchmark's but its connection energy is not exactly this one (the
//! compiled block's spring compliance is not published).

// Element kernels index several small arrays in one loop; `!(a > b)` is the NaN-aware test.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use std::collections::BTreeMap;

use crate::frame::{AssembledFrame, Dof, DofState, ElementKind, Frame};
use crate::StructureError;

/// A trilinear moment-curvature backbone: slope EI1 to curvature d1, EI2 to d2, EI3 after.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Backbone {
    /// Elastic flexural rigidity (N m^2).
    pub ei1: f64,
    /// Second slope (N m^2), `0 < EI2 < EI1`.
    pub ei2: f64,
    /// Third (strain-hardening) slope (N m^2), `0 < EI3 < EI2`.
    pub ei3: f64,
    /// First yield curvature (1/m).
    pub d1: f64,
    /// Second break curvature (1/m), `d2 > d1`.
    pub d2: f64,
}

impl Backbone {
    /// A checked backbone (`what` names it in errors): all finite and positive, slopes
    /// decreasing, `d2 > d1`.
    pub fn new(
        what: &str,
        ei1: f64,
        ei2: f64,
        ei3: f64,
        d1: f64,
        d2: f64,
    ) -> Result<Self, StructureError> {
        let bad = |detail: String| StructureError::Field {
            field: what.to_string(),
            detail,
        };
        for (name, v) in [
            ("EI1", ei1),
            ("EI2", ei2),
            ("EI3", ei3),
            ("d1", d1),
            ("d2", d2),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(format!("{name} = {v} must be finite and positive")));
            }
        }
        if !(ei1 > ei2 && ei2 > ei3) {
            return Err(bad(format!(
                "slopes must decrease: EI1 = {ei1}, EI2 = {ei2}, EI3 = {ei3}"
            )));
        }
        if !(d2 > d1) {
            return Err(bad(format!("d2 = {d2} must exceed d1 = {d1}")));
        }
        Ok(Self {
            ei1,
            ei2,
            ei3,
            d1,
            d2,
        })
    }

    /// The moment at first yield, `M1 = EI1 d1` (N m).
    pub fn m1(&self) -> f64 {
        self.ei1 * self.d1
    }

    /// The moment at the second break, `M2 = M1 + EI2 (d2 - d1)` (N m).
    pub fn m2(&self) -> f64 {
        self.m1() + self.ei2 * (self.d2 - self.d1)
    }

    /// The backbone moment at curvature `phi` (odd in phi).
    pub fn moment(&self, phi: f64) -> f64 {
        let a = phi.abs();
        let m = if a <= self.d1 {
            self.ei1 * a
        } else if a <= self.d2 {
            self.m1() + self.ei2 * (a - self.d1)
        } else {
            self.m2() + self.ei3 * (a - self.d2)
        };
        m.copysign(phi)
    }

    /// Flexibilities of the two units: `[1/EI2 - 1/EI1, 1/EI3 - 1/EI2]`.
    fn compliances(&self) -> [f64; 2] {
        [
            1.0 / self.ei2 - 1.0 / self.ei1,
            1.0 / self.ei3 - 1.0 / self.ei2,
        ]
    }
}

/// The state of a hinge: the back moments of its two kinematic-hardening units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HingeState {
    /// Back moments (N m).
    pub back: [f64; 2],
}

impl HingeState {
    /// The state after the moment moves to `m` from `self` (the return map of each unit), the
    /// plastic curvature there, its derivative in m and a bit mask of the yielding units (bit
    /// `2k`: unit k yields upward, `2k + 1`: downward).
    pub fn update(&self, bb: &Backbone, m: f64) -> (HingeState, f64, f64, u8) {
        let c = bb.compliances();
        let my = [bb.m1(), bb.m2()];
        let mut next = *self;
        let (mut phi_p, mut slope, mut mask) = (0.0, 0.0, 0u8);
        for k in 0..2 {
            let s = m - self.back[k];
            if s > my[k] {
                next.back[k] = m - my[k];
                slope += c[k];
                mask |= 1 << (2 * k);
            } else if s < -my[k] {
                next.back[k] = m + my[k];
                slope += c[k];
                mask |= 1 << (2 * k + 1);
            }
            phi_p += c[k] * next.back[k];
        }
        (next, phi_p, slope, mask)
    }

    /// The plastic curvature of this state (1/m).
    pub fn plastic_curvature(&self, bb: &Backbone) -> f64 {
        let c = bb.compliances();
        c[0] * self.back[0] + c[1] * self.back[1]
    }
}

/// What one connection (a member end with a hinge) went through.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ConnectionRecord {
    /// Largest `|phi| / d1` so far.
    pub max_ductility: f64,
    /// `int M dtheta` so far (J), `theta = (L/6) phi` the end's rotation (trapezoidal over the
    /// steps).
    pub energy: f64,
    /// Plastic work of the hinge, `(L/6) int M dphi_p` (J; trapezoidal over the steps).
    pub plastic_work: f64,
    /// Sum of `(phi / d1)^2` over the recorded samples (for the normed ductility).
    pub sum_sq_ductility: f64,
    /// Number of samples in `sum_sq_ductility`.
    pub samples: usize,
}

impl ConnectionRecord {
    /// Whether the connection passed first yield (ductility > 1, the benchmark's count).
    pub fn plastic(&self) -> bool {
        self.max_ductility > 1.0
    }
}

/// A connection of the frame: which element and end (0 = first node, 1 = second).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Connection {
    /// Element index in [`Frame::elements`].
    pub element: usize,
    /// 0: the element's first node; 1: its second.
    pub end: usize,
}

#[derive(Debug, Clone)]
struct PlasticElement {
    /// active index of the 6 global dofs (u1, v1, th1, u2, v2, th2)
    map: [Option<usize>; 6],
    c: f64,
    s: f64,
    l: f64,
    ea: f64,
    ei: f64,
    bending: bool,
    hinge: Option<Backbone>,
    /// committed state
    hinges: [HingeState; 2],
    m: [f64; 2],
    /// trial state
    t_hinges: [HingeState; 2],
    t_m: [f64; 2],
    t_n: f64,
    t_mask: u8,
    /// trial tangent of the end moments in the chord rotations (2x2)
    t_kb: [[f64; 2]; 2],
    /// committed end curvature
    phi: [f64; 2],
    /// end coordinates (m)
    ends: [(f64, f64); 2],
}

/// A frame whose beam-columns may carry plastic hinges at both ends: restoring forces, tangent
/// stiffness, committed and trial state, and the per-connection records (see the module
/// documentation for the model).
#[derive(Debug, Clone)]
pub struct PlasticFrame {
    n: usize,
    elements: Vec<PlasticElement>,
    records: Vec<ConnectionRecord>,
    /// index into `records` for each element's ends
    connections: Vec<Connection>,
    conn_of: Vec<[Option<usize>; 2]>,
    newton_tol: f64,
    newton_max: usize,
}

/// Local element Newton failed to converge (reported by [`PlasticFrame::trial`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementNonConvergence {
    /// Element index.
    pub element: usize,
    /// Relative rotation residual reached.
    pub residual: f64,
}

impl PlasticFrame {
    /// The frame `frame` (assembled as `assembled`), with a backbone per element
    /// (`hinges[e]`, `None`: elastic; trusses must have `None`). The elastic tangent equals
    /// `assembled.k`.
    pub fn new(
        frame: &Frame,
        assembled: &AssembledFrame,
        hinges: &[Option<Backbone>],
    ) -> Result<Self, StructureError> {
        let elems = frame.elements();
        if hinges.len() != elems.len() {
            return Err(StructureError::Length {
                what: "hinges",
                expected: elems.len(),
                found: hinges.len(),
            });
        }
        let mut elements = Vec::with_capacity(elems.len());
        let mut connections = Vec::new();
        let mut conn_of = Vec::with_capacity(elems.len());
        for (idx, (e, h)) in elems.iter().zip(hinges).enumerate() {
            let (a, b) = (
                frame.coordinates(e.i).expect("element nodes exist"),
                frame.coordinates(e.j).expect("element nodes exist"),
            );
            let l = frame.length(e.i, e.j);
            let bending = e.kind == ElementKind::BeamColumn;
            if h.is_some() && !bending {
                return Err(StructureError::Field {
                    field: format!("hinges[{idx}]"),
                    detail: "a truss carries no hinge".into(),
                });
            }
            if let Some(bb) = h {
                let rel = (bb.ei1 - e.section.ei).abs() / e.section.ei;
                if rel > 1e-9 {
                    return Err(StructureError::Field {
                        field: format!("hinges[{idx}].EI1"),
                        detail: format!(
                            "{} differs from the element's EI {} (relative {rel:.2e})",
                            bb.ei1, e.section.ei
                        ),
                    });
                }
            }
            let mut map = [None; 6];
            for p in 0..6 {
                let node = if p < 3 { e.i } else { e.j };
                let d = [Dof::Ux, Dof::Uy, Dof::Rz][p % 3];
                map[p] = match assembled.state(node, d)? {
                    DofState::Active(a) | DofState::Slave { master: a } => Some(a),
                    DofState::Fixed => None,
                };
            }
            let mut co = [None; 2];
            if h.is_some() {
                for (end, slot) in co.iter_mut().enumerate() {
                    *slot = Some(connections.len());
                    connections.push(Connection { element: idx, end });
                }
            }
            conn_of.push(co);
            let ei = e.section.ei;
            let kb = elastic_kb(ei, l);
            elements.push(PlasticElement {
                map,
                c: (b.0 - a.0) / l,
                s: (b.1 - a.1) / l,
                l,
                ea: e.section.ea,
                ei,
                bending,
                hinge: *h,
                hinges: [HingeState::default(); 2],
                m: [0.0; 2],
                t_hinges: [HingeState::default(); 2],
                t_m: [0.0; 2],
                t_n: 0.0,
                t_mask: 0,
                t_kb: kb,
                phi: [0.0; 2],
                ends: [a, b],
            });
        }
        Ok(Self {
            n: assembled.ndof(),
            records: vec![ConnectionRecord::default(); connections.len()],
            elements,
            connections,
            conn_of,
            newton_tol: 1e-13,
            newton_max: 60,
        })
    }

    /// Number of active degrees of freedom.
    pub fn ndof(&self) -> usize {
        self.n
    }

    /// The connections (member ends with a hinge), in the order of [`PlasticFrame::records`].
    pub fn connections(&self) -> &[Connection] {
        &self.connections
    }

    /// What each connection went through.
    pub fn records(&self) -> &[ConnectionRecord] {
        &self.records
    }

    /// Number of connections past first yield.
    pub fn plastic_connections(&self) -> usize {
        self.records.iter().filter(|r| r.plastic()).count()
    }

    /// Number of elements.
    pub fn nelements(&self) -> usize {
        self.elements.len()
    }

    /// The coordinates of element `e`'s two ends (m), for figures of the hinge map.
    pub fn element_ends(&self, e: usize) -> [(f64, f64); 2] {
        self.elements[e].ends
    }

    /// The committed end moments of element `e` (N m).
    pub fn end_moments(&self, e: usize) -> [f64; 2] {
        self.elements[e].m
    }

    /// The committed end curvatures of element `e` (1/m): `M / EI1 + phi_p`.
    pub fn end_curvatures(&self, e: usize) -> [f64; 2] {
        self.elements[e].phi
    }

    /// Back to the virgin state, records cleared.
    pub fn reset(&mut self) {
        for e in &mut self.elements {
            e.hinges = [HingeState::default(); 2];
            e.m = [0.0; 2];
            e.t_hinges = e.hinges;
            e.t_m = e.m;
            e.t_n = 0.0;
            e.t_mask = 0;
            e.t_kb = elastic_kb(e.ei, e.l);
            e.phi = [0.0; 2];
        }
        self.records.fill(ConnectionRecord::default());
    }

    /// The trial state at displacements `u` (active dofs) from the committed state: writes the
    /// restoring forces into `f` and returns a fingerprint of the yielding units and their
    /// directions (0 = elastic). The restoring force is affine in `u` over the displacements of
    /// one pattern (a convex polyhedron: each unit's condition is linear in the moments), the
    /// tangent its gradient there.
    pub fn trial(&mut self, u: &[f64], f: &mut [f64]) -> Result<u64, ElementNonConvergence> {
        f.fill(0.0);
        let mut print: u64 = 0;
        for (idx, e) in self.elements.iter_mut().enumerate() {
            let g = |p: usize| e.map[p].map_or(0.0, |a| u[a]);
            let (c, s) = (e.c, e.s);
            // local displacements
            let ul = [
                c * g(0) + s * g(1),
                -s * g(0) + c * g(1),
                g(2),
                c * g(3) + s * g(4),
                -s * g(3) + c * g(4),
                g(5),
            ];
            let n = e.ea / e.l * (ul[3] - ul[0]);
            e.t_n = n;
            let mut fl = [-n, 0.0, 0.0, n, 0.0, 0.0];
            if e.bending {
                let psi = (ul[4] - ul[1]) / e.l;
                let th = [ul[2] - psi, ul[5] - psi];
                let (m, kb, hs, mask) = match &e.hinge {
                    None => {
                        let kb = elastic_kb(e.ei, e.l);
                        (
                            [
                                kb[0][0] * th[0] + kb[0][1] * th[1],
                                kb[1][0] * th[0] + kb[1][1] * th[1],
                            ],
                            kb,
                            e.hinges,
                            0u8,
                        )
                    }
                    Some(bb) => element_moments(
                        bb,
                        e.l,
                        &e.hinges,
                        e.m,
                        th,
                        self.newton_tol,
                        self.newton_max,
                    )
                    .map_err(|residual| ElementNonConvergence {
                        element: idx,
                        residual,
                    })?,
                };
                e.t_m = m;
                e.t_kb = kb;
                e.t_hinges = hs;
                e.t_mask = mask;
                if mask != 0 {
                    // FNV-style mix of (element, mask)
                    print = (print ^ ((idx as u64) << 8 | mask as u64))
                        .wrapping_mul(0x0000_0100_0000_01b3)
                        .wrapping_add(1);
                }
                let v = (m[0] + m[1]) / e.l;
                fl[1] = v;
                fl[2] = m[0];
                fl[4] = -v;
                fl[5] = m[1];
            }
            // global = T' fl
            let fg = [
                c * fl[0] - s * fl[1],
                s * fl[0] + c * fl[1],
                fl[2],
                c * fl[3] - s * fl[4],
                s * fl[3] + c * fl[4],
                fl[5],
            ];
            for p in 0..6 {
                if let Some(a) = e.map[p] {
                    f[a] += fg[p];
                }
            }
        }
        Ok(print)
    }

    /// Adds the trial tangent stiffness (of the last [`PlasticFrame::trial`]) times `scale`
    /// to `k` through `add(row, col, value)` (both triangles).
    pub fn add_tangent(&self, mut add: impl FnMut(usize, usize, f64)) {
        for e in &self.elements {
            let ke = e.tangent();
            for p in 0..6 {
                let Some(r) = e.map[p] else { continue };
                for q in 0..6 {
                    if let Some(cc) = e.map[q] {
                        if ke[p][q] != 0.0 {
                            add(r, cc, ke[p][q]);
                        }
                    }
                }
            }
        }
    }

    /// The elastic strain energy of the trial state (J): axial `N^2 L / (2 EA)` and bending
    /// `M' F_e M / 2` (the hinges' plastic work is counted by [`PlasticFrame::commit`]).
    pub fn trial_elastic_energy(&self) -> f64 {
        self.elements
            .iter()
            .map(|e| {
                let mut w = 0.5 * e.t_n * e.t_n * e.l / e.ea;
                if e.bending {
                    let f = e.l / (6.0 * e.ei);
                    let m = e.t_m;
                    w += 0.5 * f * (2.0 * m[0] * m[0] - 2.0 * m[0] * m[1] + 2.0 * m[1] * m[1]);
                }
                w
            })
            .sum()
    }

    /// Commits the trial state; returns the plastic work of the hinges over the step
    /// (`sum (L/6) (M0 + M1)/2 (phi_p1 - phi_p0)`, J) and updates the connection records
    /// (`record`: whether this step's state is a recorded sample for the normed ductility).
    pub fn commit(&mut self, record: bool) -> f64 {
        let mut work = 0.0;
        for (idx, e) in self.elements.iter_mut().enumerate() {
            if let Some(bb) = &e.hinge {
                for end in 0..2 {
                    let pp0 = e.hinges[end].plastic_curvature(bb);
                    let pp1 = e.t_hinges[end].plastic_curvature(bb);
                    let (m0, m1) = (e.m[end], e.t_m[end]);
                    let w = e.l / 6.0 * 0.5 * (m0 + m1) * (pp1 - pp0);
                    work += w;
                    let phi1 = m1 / bb.ei1 + pp1;
                    let phi0 = e.phi[end];
                    let r = &mut self.records[self.conn_of[idx][end].expect("hinged ends")];
                    r.plastic_work += w;
                    r.energy += e.l / 6.0 * 0.5 * (m0 + m1) * (phi1 - phi0);
                    let mu = phi1 / bb.d1;
                    r.max_ductility = r.max_ductility.max(mu.abs());
                    if record {
                        r.sum_sq_ductility += mu * mu;
                        r.samples += 1;
                    }
                    e.phi[end] = phi1;
                }
            } else if e.bending {
                e.phi = [e.t_m[0] / e.ei, e.t_m[1] / e.ei];
            }
            e.hinges = e.t_hinges;
            e.m = e.t_m;
        }
        work
    }

    /// Records the current committed state as a sample of every connection's ductility
    /// (the run's first sample, at rest).
    pub fn record_sample(&mut self) {
        for (idx, e) in self.elements.iter().enumerate() {
            if let Some(bb) = &e.hinge {
                for end in 0..2 {
                    let mu = e.phi[end] / bb.d1;
                    let r = &mut self.records[self.conn_of[idx][end].expect("hinged ends")];
                    r.sum_sq_ductility += mu * mu;
                    r.samples += 1;
                }
            }
        }
    }

    /// The active degrees of freedom of each element's six (u1, v1, th1, u2, v2, th2), `None`
    /// where fixed: the sparsity of every tangent.
    pub fn element_dofs(&self) -> impl Iterator<Item = [Option<usize>; 6]> + '_ {
        self.elements.iter().map(|e| e.map)
    }

    /// Elements whose trial tangent is not elastic (a hinge unit yielding).
    pub fn yielding_elements(&self) -> usize {
        self.elements.iter().filter(|e| e.t_mask != 0).count()
    }
}

impl PlasticElement {
    /// Global 6x6 tangent of the trial state.
    fn tangent(&self) -> [[f64; 6]; 6] {
        let l = self.l;
        let mut kl = [[0.0; 6]; 6];
        let ea = self.ea / l;
        kl[0][0] = ea;
        kl[0][3] = -ea;
        kl[3][0] = -ea;
        kl[3][3] = ea;
        if self.bending {
            // theta = A q over q = (v1, th1, v2, th2): A = [[1/L, 1, -1/L, 0], [1/L, 0, -1/L, 1]]
            let a = [[1.0 / l, 1.0, -1.0 / l, 0.0], [1.0 / l, 0.0, -1.0 / l, 1.0]];
            let idx = [1, 2, 4, 5];
            for p in 0..4 {
                for q in 0..4 {
                    let mut v = 0.0;
                    for r in 0..2 {
                        for s in 0..2 {
                            v += a[r][p] * self.t_kb[r][s] * a[s][q];
                        }
                    }
                    kl[idx[p]][idx[q]] = v;
                }
            }
        }
        let (c, s) = (self.c, self.s);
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
}

fn elastic_kb(ei: f64, l: f64) -> [[f64; 2]; 2] {
    let k = ei / l;
    [[4.0 * k, 2.0 * k], [2.0 * k, 4.0 * k]]
}

type Moments = ([f64; 2], [[f64; 2]; 2], [HingeState; 2], u8);

/// The end moments for chord rotations `th`: Newton on `F_e M + theta_p(M) - th = 0` from the
/// elastic predictor; the tangent `(F_e + diag(theta_p'))^-1`. Errors with the relative residual.
fn element_moments(
    bb: &Backbone,
    l: f64,
    committed: &[HingeState; 2],
    m_committed: [f64; 2],
    th: [f64; 2],
    tol: f64,
    max_iter: usize,
) -> Result<Moments, f64> {
    let fe = l / (6.0 * bb.ei1);
    let kb = elastic_kb(bb.ei1, l);
    let scale = th[0].abs().max(th[1].abs()).max(fe * bb.m1());
    let eval = |m: [f64; 2]| {
        let (h0, p0, s0, k0) = committed[0].update(bb, m[0]);
        let (h1, p1, s1, k1) = committed[1].update(bb, m[1]);
        let tp = [l / 6.0 * p0, l / 6.0 * p1];
        let r = [
            fe * (2.0 * m[0] - m[1]) + tp[0] - th[0],
            fe * (-m[0] + 2.0 * m[1]) + tp[1] - th[1],
        ];
        let f = [
            [2.0 * fe + l / 6.0 * s0, -fe],
            [-fe, 2.0 * fe + l / 6.0 * s1],
        ];
        (r, f, [h0, h1], k0 | (k1 << 4))
    };
    // elastic predictor from the committed state: exact while nothing yields
    let _ = m_committed;
    let mut m = [
        kb[0][0] * th[0] + kb[0][1] * th[1],
        kb[1][0] * th[0] + kb[1][1] * th[1],
    ];
    // the plastic rotations of the committed state shift the elastic predictor
    let tp0 = [
        l / 6.0 * committed[0].plastic_curvature(bb),
        l / 6.0 * committed[1].plastic_curvature(bb),
    ];
    m[0] -= kb[0][0] * tp0[0] + kb[0][1] * tp0[1];
    m[1] -= kb[1][0] * tp0[0] + kb[1][1] * tp0[1];
    let mut last = f64::INFINITY;
    for _ in 0..max_iter {
        let (r, f, hs, mask) = eval(m);
        let res = r[0].abs().max(r[1].abs()) / scale;
        let det = f[0][0] * f[1][1] - f[0][1] * f[1][0];
        let inv = [
            [f[1][1] / det, -f[0][1] / det],
            [-f[1][0] / det, f[0][0] / det],
        ];
        if res <= tol {
            return Ok((m, inv, hs, mask));
        }
        last = res;
        m[0] -= inv[0][0] * r[0] + inv[0][1] * r[1];
        m[1] -= inv[1][0] * r[0] + inv[1][1] * r[1];
    }
    Err(last)
}

/// Backbones of the benchmark's sections by name (`configs/benchmark20/hinges.json`).
pub type SectionBackbones = BTreeMap<String, Backbone>;
