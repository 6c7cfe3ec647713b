//! The hinge map of a yielding frame: its members and, for every connection (a member end with
//! a plastic hinge, [`crate::plastic`]), where it sits in the elevation and what it went
//! through. It is the data of the benchmark's damage figure (Ohtori et al. 2004: which
//! connections yield and how far), for any drawing layer to draw.

use crate::plastic::{Connection, ConnectionRecord, PlasticFrame};

/// Where a connection's mark sits: this fraction of its member in from the member's end, so
/// that the two ends of a member and the members meeting at a joint keep apart in a figure.
pub const MARK_INSET: f64 = 0.12;

/// One connection of the map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HingeMark {
    /// Which element and end.
    pub connection: Connection,
    /// The mark's position (m, the frame's coordinates): [`MARK_INSET`] of the member in
    /// from its end.
    pub at: (f64, f64),
    /// What the connection went through (peak ductility, energy).
    pub record: ConnectionRecord,
}

/// The members of a frame and the state of its connections.
#[derive(Debug, Clone, PartialEq)]
pub struct HingeMap {
    /// Every element as its two ends (m), elastic members and trusses included.
    pub members: Vec<[(f64, f64); 2]>,
    /// Every connection, in the order of [`PlasticFrame::connections`].
    pub marks: Vec<HingeMark>,
}

impl HingeMap {
    /// The map of `frame`'s committed records (after a run of plumb-sim's
    /// `simulate_plastic_frame`, the run's hinge map).
    pub fn of(frame: &PlasticFrame) -> Self {
        let members = (0..frame.nelements())
            .map(|e| frame.element_ends(e))
            .collect();
        let marks = frame
            .connections()
            .iter()
            .zip(frame.records())
            .map(|(&connection, &record)| {
                let [a, b] = frame.element_ends(connection.element);
                let (p, q) = if connection.end == 0 { (a, b) } else { (b, a) };
                HingeMark {
                    connection,
                    at: (
                        p.0 + MARK_INSET * (q.0 - p.0),
                        p.1 + MARK_INSET * (q.1 - p.1),
                    ),
                    record,
                }
            })
            .collect();
        Self { members, marks }
    }

    /// The connections past first yield (the benchmark's plastic connections, J9's count).
    pub fn plastic(&self) -> impl Iterator<Item = &HingeMark> {
        self.marks.iter().filter(|m| m.record.plastic())
    }

    /// Number of connections past first yield.
    pub fn plastic_connections(&self) -> usize {
        self.plastic().count()
    }

    /// The largest peak ductility of a connection (0 without connections).
    pub fn peak_ductility(&self) -> f64 {
        self.marks
            .iter()
            .map(|m| m.record.max_ductility)
            .fold(0.0, f64::max)
    }

    /// The members' bounding box `((x_min, x_max), (y_min, y_max))` (m); None without members.
    pub fn extent(&self) -> Option<((f64, f64), (f64, f64))> {
        let mut pts = self.members.iter().flatten();
        let &(x, y) = pts.next()?;
        let mut b = ((x, x), (y, y));
        for &(x, y) in pts {
            b = (
                (b.0 .0.min(x), b.0 .1.max(x)),
                (b.1 .0.min(y), b.1 .1.max(y)),
            );
        }
        Some(b)
    }
}
