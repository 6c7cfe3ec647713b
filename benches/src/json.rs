//! JSON helpers: matrices as row-major nested arrays (the project's file convention).

use faer::Mat;
use serde_json::{json, Value};

/// A matrix as `[[row 0], [row 1], ...]`.
pub fn mat_json(m: &Mat<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| Value::Array((0..m.ncols()).map(|j| json!(m[(i, j)])).collect()))
            .collect(),
    )
}

/// Read a row-major nested array back (for round-trip tests and peer-exported controllers).
pub fn mat_from_json(v: &Value) -> Option<Mat<f64>> {
    let rows = v.as_array()?;
    let nr = rows.len();
    let nc = rows.first().and_then(Value::as_array).map_or(0, Vec::len);
    let mut m = Mat::zeros(nr, nc);
    for (i, r) in rows.iter().enumerate() {
        let r = r.as_array()?;
        if r.len() != nc {
            return None;
        }
        for (j, x) in r.iter().enumerate() {
            m[(i, j)] = x.as_f64()?;
        }
    }
    Some(m)
}
