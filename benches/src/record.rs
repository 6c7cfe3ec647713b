//! The El Centro record for the simulation benchmark.
//!
//! A minimal PEER NGA `.AT2` reader (4 header lines, the 4th `NPTS= n, DT= dt SEC`, then values
//! in g), used so the benches do not depend on plumb-excitation's reader; the values are
//! converted to m/s^2 with g = 9.80665.

use std::path::{Path, PathBuf};

/// Standard gravity (m/s^2).
pub const G: f64 = 9.80665;

/// A ground-acceleration record in m/s^2 at a uniform step.
#[derive(Clone, Debug)]
pub struct GroundRecord {
    pub dt: f64,
    pub accel_mps2: Vec<f64>,
}

/// The workspace root (the parent of this crate's manifest directory).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// The El Centro 1940 NS record shipped in `records/`.
pub fn el_centro_path() -> PathBuf {
    workspace_root().join("records/RSN6_IMPVALL_ELC180.AT2")
}

/// Read a PEER `.AT2` file.
pub fn read_at2(path: &Path) -> Result<GroundRecord, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.by_ref().take(4).collect();
    let h = header
        .get(3)
        .ok_or_else(|| format!("{}: fewer than 4 header lines", path.display()))?
        .to_ascii_uppercase();
    let field = |key: &str| -> Result<f64, String> {
        let pos = h
            .find(key)
            .ok_or_else(|| format!("{}: header has no {key}", path.display()))?;
        let rest = h[pos + key.len()..].trim_start_matches([' ', '=']);
        let tok: String = rest
            .chars()
            .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | 'E' | '-' | '+'))
            .collect();
        tok.parse::<f64>()
            .map_err(|e| format!("{}: bad {key} '{tok}': {e}", path.display()))
    };
    let npts = field("NPTS")? as usize;
    let dt = field("DT")?;
    let mut accel = Vec::with_capacity(npts);
    for tok in lines.flat_map(str::split_whitespace) {
        let v: f64 = tok
            .parse()
            .map_err(|e| format!("{}: bad value '{tok}': {e}", path.display()))?;
        accel.push(v * G);
    }
    if accel.len() != npts {
        return Err(format!(
            "{}: header says {npts} points, found {}",
            path.display(),
            accel.len()
        ));
    }
    Ok(GroundRecord {
        dt,
        accel_mps2: accel,
    })
}

/// The El Centro record (5372 samples at 0.01 s).
pub fn el_centro() -> Result<GroundRecord, String> {
    read_at2(&el_centro_path())
}

#[cfg(test)]
mod tests {
    #[test]
    fn el_centro_has_5372_samples() {
        let r = super::el_centro().unwrap();
        assert_eq!(r.accel_mps2.len(), 5372);
        assert!((r.dt - 0.01).abs() < 1e-12);
        let pga = r.accel_mps2.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(pga > 2.0 && pga < 4.0, "El Centro PGA about 0.31 g: {pga}");
    }
}
