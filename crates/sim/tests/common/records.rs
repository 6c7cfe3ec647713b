//! The ASCE 20-story benchmark's records, as the benchmark feeds them to its integrator.
#![allow(dead_code)]

use std::path::PathBuf;

use plumb_excitation::Record;

/// The repository's root (the records live in `records/`).
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A benchmark record (time, acceleration CSV) sampled at 0.01 s to `tf`, times `intensity`.
pub fn record(name: &str, intensity: f64, tf: f64) -> Vec<f64> {
    let path = repo()
        .join("records/benchmark20")
        .join(format!("{name}.csv"));
    let text = std::fs::read_to_string(&path).unwrap();
    let (mut t, mut a) = (Vec::new(), Vec::new());
    for line in text.lines().skip(1) {
        let mut it = line.split(',');
        t.push(it.next().unwrap().parse::<f64>().unwrap());
        a.push(it.next().unwrap().parse::<f64>().unwrap());
    }
    let r = Record::from_points(name, &t, &a, 0.01, tf).unwrap();
    r.accel_mps2.iter().map(|v| v * intensity).collect()
}
