//! The shipped records, the readers' error variants, and the record operations.

use std::path::{Path, PathBuf};

use plumb_excitation::{
    default_record, records_dir, ReadOptions, Record, RecordError, Units, DEFAULT_RECORD,
    DEFAULT_RECORD_TEXT, G, SHIPPED_RECORDS,
};

/// A shipped record in the repository's `records/` (the tests run from the crate's folder).
fn shipped_record_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../records")
        .join(name)
}

/// (file, NPTS, DT s, PGA g) from records/README.md (PROVENANCE.md).
const TABLE: [(&str, usize, f64, f64); 7] = [
    ("RSN6_IMPVALL_ELC180.AT2", 5372, 0.01, 0.2808),
    ("RSN6_IMPVALL_ELC270.AT2", 5346, 0.01, 0.2107),
    ("RSN6_IMPVALL_ELC-UP.AT2", 5378, 0.01, 0.1781),
    ("elcentro_chopra.csv", 1560, 0.02, 0.3188),
    ("RSN753_LOMAP_CLS000.AT2", 7997, 0.005, 0.6447),
    ("RSN77_SFERN_PUL164.AT2", 4172, 0.01, 1.2190),
    ("RSN1690_NORTH_SYL360.AT2", 1000, 0.02, 0.0619),
];

#[test]
fn shipped_records_match_the_provenance_table() {
    assert_eq!(SHIPPED_RECORDS.len(), TABLE.len());
    for (name, npts, dt, pga_g) in TABLE {
        assert!(SHIPPED_RECORDS.contains(&name));
        let path = shipped_record_path(name);
        let opts = ReadOptions::default(); // AT2: units from the header; csv: from "acc (g)"
        let r = Record::read_with(&path, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(r.len(), npts, "{name} NPTS");
        assert!((r.dt - dt).abs() < 1e-12, "{name} DT {}", r.dt);
        assert!(
            (r.pga_g() - pga_g).abs() < 1e-4,
            "{name} PGA {} g vs {pga_g} g",
            r.pga_g()
        );
        assert!(r.accel_mps2.iter().all(|a| a.is_finite()));
        println!(
            "{name}: {} pts, dt {} s, PGA {:.5} g at t = {:.2} s",
            r.len(),
            r.dt,
            r.pga_g(),
            r.pga_time()
        );
    }
}

#[test]
fn chopra_csv_reads_with_explicit_units_and_dt() {
    let path = shipped_record_path("elcentro_chopra.csv");
    let r = Record::read_text(&path, Some(0.02), Units::G).unwrap();
    assert_eq!(r.len(), 1560);
    assert_eq!(r.dt, 0.02);
    assert!((r.pga_g() - 0.3188).abs() < 1e-4);
    assert!((r.duration() - 31.18).abs() < 1e-9);
    // a dt that disagrees with the time column
    let e = Record::read_text(&path, Some(0.01), Units::G).unwrap_err();
    assert!(matches!(e, RecordError::DtMismatch { .. }), "{e}");
}

#[test]
fn default_record_is_el_centro_ns_in_mps2() {
    assert_eq!(DEFAULT_RECORD, "RSN6_IMPVALL_ELC180.AT2");
    let r = default_record().unwrap();
    assert_eq!(r.len(), 5372);
    assert_eq!(r.dt, 0.01);
    assert!((r.pga() - 0.2808 * G).abs() < 1e-4 * G);
    let from_file = Record::read_at2(shipped_record_path(DEFAULT_RECORD)).unwrap();
    assert_eq!(r.accel_mps2, from_file.accel_mps2);
    // the crate's own copy is the one compiled in, and records/ holds no second copy
    let own = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("records")
        .join(DEFAULT_RECORD);
    assert_eq!(std::fs::read_to_string(own).unwrap(), DEFAULT_RECORD_TEXT);
    // records_dir() is located at run time only: PLUMB_RECORDS_DIR or ./records
    if std::env::var_os("PLUMB_RECORDS_DIR").is_none() {
        assert_eq!(records_dir(), PathBuf::from("records"));
    }
    assert_eq!(r.name, "RSN6_IMPVALL_ELC180");
    // first value of the file: .9984852E-03 g
    assert!((r.accel_mps2[0] - 0.9984852e-3 * G).abs() < 1e-15);
}

// ---------- malformed files ----------

struct TempDir(PathBuf);
impl TempDir {
    fn new(tag: &str) -> TempDir {
        let d = std::env::temp_dir().join(format!("plumb-excitation-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        TempDir(d)
    }
    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
}
impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

const HEAD: &str = "PEER NGA STRONG MOTION DATABASE RECORD\nTest, 1/1/2000, Station, 0\nACCELERATION TIME SERIES IN UNITS OF G\n";

fn at2(size_line: &str, data: &str) -> String {
    format!("{HEAD}{size_line}\n{data}")
}

#[test]
fn at2_size_line_variants() {
    let dir = TempDir::new("variants");
    let data = "  .1E-01  -.2E-01   .3D-01\n -.4E-01\n";
    for (i, size) in [
        "NPTS=   4, DT=   .0100 SEC",
        "NPTS=   4, DT=   .0100 SEC,      ",
        "NPTS=4,DT=0.01",
        "npts = 4 , dt = 1.0E-02 sec",
        "   4    0.0100    NPTS, DT",
        "4 .01 NPTS, DT",
        "DT= .0100 SEC, NPTS= 4",
    ]
    .iter()
    .enumerate()
    {
        let p = dir.write(&format!("v{i}.AT2"), &at2(size, data));
        let r = Record::read_at2(&p).unwrap_or_else(|e| panic!("{size:?}: {e}"));
        assert_eq!(r.len(), 4, "{size:?}");
        assert!((r.dt - 0.01).abs() < 1e-15, "{size:?}");
        let want = [0.01, -0.02, 0.03, -0.04].map(|v| v * G);
        for (a, w) in r.accel_mps2.iter().zip(want) {
            assert!((a - w).abs() < 1e-15);
        }
    }
    // fixed-width fields that touch
    let p = dir.write(
        "glued.AT2",
        &at2(
            "NPTS= 4, DT= .01 SEC",
            "  .1000000E-01-.2000000E-01\n  .3000000E-01 -.4000000E-01\n",
        ),
    );
    let r = Record::read_at2(&p).unwrap();
    assert_eq!(
        r.accel_mps2,
        [0.01, -0.02, 0.03, -0.04].map(|v| v * G).to_vec()
    );
    // cm/s^2 and m/s^2 units lines, and a units override
    let p = dir.write(
        "cm.AT2",
        "t\ne\nACCELERATION TIME SERIES IN UNITS OF CM/S/S\nNPTS= 2, DT= 0.02 SEC\n100.0 -50.0\n",
    );
    let r = Record::read_at2(&p).unwrap();
    assert_eq!(r.accel_mps2, vec![1.0, -0.5]);
    let r = Record::read_at2_with(&p, Some(Units::Mps2)).unwrap();
    assert_eq!(r.accel_mps2, vec![100.0, -50.0]);
}

fn err_of(dir: &TempDir, name: &str, text: &str) -> RecordError {
    let p = dir.write(name, text);
    Record::read(&p).unwrap_err()
}

#[test]
fn malformed_at2_files_give_their_own_errors_with_line_numbers() {
    let dir = TempDir::new("at2");
    // truncated data: 5 declared, 4 present, the file ends at line 6
    let e = err_of(
        &dir,
        "trunc.AT2",
        &at2("NPTS= 5, DT= .01 SEC", "1 2 3\n4\n"),
    );
    match &e {
        RecordError::Truncated {
            line,
            expected,
            found,
            path,
        } => {
            assert_eq!((*line, *expected, *found), (6, 5, 4));
            assert!(path.ends_with("trunc.AT2"));
        }
        _ => panic!("{e}"),
    }
    assert!(
        e.to_string().contains("trunc.AT2") && e.to_string().contains("line 6"),
        "{e}"
    );
    // more values than NPTS: first excess value on line 6
    let e = err_of(
        &dir,
        "long.AT2",
        &at2("NPTS= 3, DT= .01 SEC", "1 2 3\n4 5\n"),
    );
    assert!(
        matches!(
            e,
            RecordError::NptsMismatch {
                line: 6,
                npts: 3,
                found: 5,
                ..
            }
        ),
        "{e}"
    );
    // non-numeric
    let e = err_of(&dir, "nn.AT2", &at2("NPTS= 3, DT= .01 SEC", "1 2\nx3\n"));
    assert!(
        matches!(e, RecordError::NonNumeric { line: 6, ref token, .. } if token == "x3"),
        "{e}"
    );
    // non-finite
    let e = err_of(&dir, "nf.AT2", &at2("NPTS= 3, DT= .01 SEC", "1 NaN 3\n"));
    assert!(matches!(e, RecordError::NonFinite { line: 5, .. }), "{e}");
    let e = err_of(&dir, "inf.AT2", &at2("NPTS= 3, DT= .01 SEC", "1 2 1e999\n"));
    assert!(matches!(e, RecordError::NonFinite { line: 5, .. }), "{e}");
    // missing header fields
    let e = err_of(&dir, "nodt.AT2", &at2("NPTS= 3, SEC", "1 2 3\n"));
    assert!(
        matches!(
            e,
            RecordError::MissingHeader {
                line: 4,
                field: "DT",
                ..
            }
        ),
        "{e}"
    );
    let e = err_of(&dir, "nonpts.AT2", &at2("DT= .01 SEC", "1 2 3\n"));
    assert!(
        matches!(
            e,
            RecordError::MissingHeader {
                line: 4,
                field: "NPTS",
                ..
            }
        ),
        "{e}"
    );
    let e = err_of(&dir, "baddt.AT2", &at2("NPTS= 3, DT= -0.01 SEC", "1 2 3\n"));
    assert!(
        matches!(
            e,
            RecordError::MissingHeader {
                line: 4,
                field: "DT",
                ..
            }
        ),
        "{e}"
    );
    let e = err_of(&dir, "short.AT2", "title\nevent\n");
    assert!(
        matches!(e, RecordError::MissingHeader { line: 3, .. }),
        "{e}"
    );
    let e = err_of(
        &dir,
        "units.AT2",
        "t\ne\nVELOCITY TIME SERIES IN UNITS OF CM/S\nNPTS= 1, DT= .01\n1\n",
    );
    assert!(
        matches!(e, RecordError::UnknownUnits { line: 3, .. }),
        "{e}"
    );
    // unreadable
    let e = Record::read_at2(dir.0.join("does-not-exist.AT2")).unwrap_err();
    assert!(matches!(e, RecordError::Unreadable { .. }), "{e}");
    assert!(e.to_string().contains("does-not-exist.AT2"));
}

#[test]
fn text_records_one_and_two_columns() {
    let dir = TempDir::new("text");
    // one column, comments, blank lines
    let p = dir.write("one.txt", "# my record\n0.1\n\n-0.2 # peak\n0.05\n");
    let r = Record::read_text(&p, Some(0.005), Units::Mps2).unwrap();
    assert_eq!(r.accel_mps2, vec![0.1, -0.2, 0.05]);
    assert_eq!(r.dt, 0.005);
    assert_eq!(r.name, "one");
    // two columns, whitespace / tab / semicolon separated, header, cm/s^2
    let p = dir.write(
        "two.dat",
        "time\taccel\n0.0\t1.0\n0.01   -2.0\n0.02;3.0\n0.03 , 4.0\n",
    );
    let r = Record::read_text(&p, None, Units::Cmps2).unwrap();
    assert_eq!(r.dt, 0.01);
    assert_eq!(r.accel_mps2, vec![0.01, -0.02, 0.03, 0.04]);
    // units from the header
    let p = dir.write("hdr.csv", "t (s), a [m/s^2]\n0,1\n0.5,2\n");
    let r = Record::read(&p).unwrap();
    assert_eq!((r.dt, r.accel_mps2.clone()), (0.5, vec![1.0, 2.0]));
    // read is read_with with the default options (the file's units and step, its stem)
    assert_eq!(r, Record::read_with(&p, &ReadOptions::default()).unwrap());
    assert_eq!(r.name, "hdr");
    let mut named = ReadOptions::default();
    named.name = Some("named".into());
    assert_eq!(Record::read_with(&p, &named).unwrap().name, "named");
    // time not starting at zero is re-referenced
    let p = dir.write("late.csv", "10.0,1\n10.1,2\n10.2,3\n");
    let r = Record::read_text(&p, None, Units::Mps2).unwrap();
    assert!((r.dt - 0.1).abs() < 1e-12);
}

#[test]
fn malformed_text_files_give_their_own_errors_with_line_numbers() {
    let dir = TempDir::new("badtext");
    let rt = |name: &str, text: &str, dt: Option<f64>| {
        let p = dir.write(name, text);
        Record::read_text(&p, dt, Units::G).unwrap_err()
    };
    let e = rt("nonuni.csv", "t,a\n0,1\n0.01,2\n0.025,3\n0.03,4\n", None);
    assert!(
        matches!(e, RecordError::NonUniformTime { line: 4, .. }),
        "{e}"
    );
    let e = rt("noninc.csv", "0,1\n0.01,2\n0.01,3\n", None);
    assert!(
        matches!(e, RecordError::NonIncreasingTime { line: 3, .. }),
        "{e}"
    );
    let e = rt("dec.csv", "0,1\n0.02,2\n0.01,3\n", None);
    assert!(
        matches!(e, RecordError::NonIncreasingTime { line: 3, .. }),
        "{e}"
    );
    let e = rt("nn.csv", "t,a\n0,1\n0.01,abc\n", None);
    assert!(matches!(e, RecordError::NonNumeric { line: 3, .. }), "{e}");
    let e = rt("nf.csv", "0,1\n0.01,inf\n", None);
    assert!(matches!(e, RecordError::NonFinite { line: 2, .. }), "{e}");
    let e = rt("cols.csv", "0,1\n0.01\n", None);
    assert!(
        matches!(
            e,
            RecordError::ColumnCount {
                line: 2,
                expected: 2,
                found: 1,
                ..
            }
        ),
        "{e}"
    );
    let e = rt("three.csv", "0,1,2\n", None);
    assert!(
        matches!(e, RecordError::TooManyColumns { line: 1, .. }),
        "{e}"
    );
    let e = rt("nodt.txt", "1\n2\n", None);
    assert!(matches!(e, RecordError::MissingDt { .. }), "{e}");
    let e = rt("empty.txt", "# nothing\n\n", Some(0.01));
    assert!(matches!(e, RecordError::Empty { .. }), "{e}");
    // no units given and none in the header
    let p = dir.write("nounits.csv", "time,acc\n0,1\n0.01,2\n");
    let e = Record::read(&p).unwrap_err();
    assert!(
        matches!(e, RecordError::UnknownUnits { line: 1, .. }),
        "{e}"
    );
    // every message names the file
    assert!(e.to_string().contains("nounits.csv"));
}

// ---------- operations ----------

fn ramp(dt: f64, n: usize, a: f64, b: f64) -> Record {
    Record::new("ramp", dt, (0..n).map(|k| a + b * k as f64 * dt).collect()).unwrap()
}

#[test]
fn pga_scaling() {
    let r = default_record().unwrap();
    let s = r.scaled_to_pga(0.4 * G).unwrap();
    assert!((s.pga() - 0.4 * G).abs() < 1e-12 * G);
    let k = 0.4 * G / r.pga();
    for (a, b) in s.accel_mps2.iter().zip(&r.accel_mps2) {
        assert!((a - k * b).abs() <= 1e-15 * G);
    }
    assert_eq!(s.pga_time(), r.pga_time());
    let z = Record::new("zero", 0.01, vec![0.0; 10]).unwrap();
    assert!(matches!(
        z.scaled_to_pga(1.0),
        Err(RecordError::InvalidParameter { .. })
    ));
    assert!(r.scaled_to_pga(f64::NAN).is_err());
    assert!(r.scaled_to_pga(-1.0).is_err());
    assert!(r.scaled(f64::INFINITY).is_err());
}

#[test]
fn linear_resampling_reproduces_a_linear_signal_exactly() {
    let r = ramp(0.01, 1001, 0.3, -2.0); // a = 0.3 - 2 t on [0, 10]
    for dt in [0.003, 0.005, 0.02, 0.0137] {
        let s = r.resampled(dt).unwrap();
        assert_eq!(s.dt, dt);
        assert_eq!(s.len(), (10.0 / dt + 1e-9).floor() as usize + 1);
        for (k, a) in s.accel_mps2.iter().enumerate() {
            let t = k as f64 * dt;
            assert!((a - (0.3 - 2.0 * t)).abs() < 1e-12, "dt {dt} t {t}");
        }
    }
    // resampling onto a multiple of the step returns the samples themselves
    let elc = default_record().unwrap();
    let d = elc.resampled(0.02).unwrap();
    for (k, a) in d.accel_mps2.iter().enumerate() {
        assert!((a - elc.accel_mps2[2 * k]).abs() <= 1e-12 * elc.pga());
    }
    // up then down again
    let back = elc.resampled(0.005).unwrap().resampled(0.01).unwrap();
    assert_eq!(back.len(), elc.len());
    for (a, b) in back.accel_mps2.iter().zip(&elc.accel_mps2) {
        assert!((a - b).abs() <= 1e-12 * elc.pga());
    }
    assert!(elc.resampled(0.0).is_err());
    assert!(elc.resampled(f64::NAN).is_err());
}

#[test]
fn windowing() {
    let r = ramp(0.01, 1001, 0.0, 1.0); // a = t
    let w = r.window(2.0, 3.5).unwrap();
    assert_eq!(w.len(), 151);
    assert!((w.accel_mps2[0] - 2.0).abs() < 1e-12);
    assert!((w.accel_mps2[150] - 3.5).abs() < 1e-12);
    assert!((w.duration() - 1.5).abs() < 1e-12);
    // off-grid edges take the samples inside
    let w = r.window(2.005, 3.004).unwrap();
    assert!((w.accel_mps2[0] - 2.01).abs() < 1e-12);
    assert!((w.accel_mps2.last().unwrap() - 3.0).abs() < 1e-12);
    // to the end
    let w = r.window(9.0, f64::INFINITY).unwrap();
    assert_eq!(w.len(), 101);
    assert!(r.window(-1.0, 2.0).is_err());
    assert!(r.window(3.0, 2.0).is_err());
    assert!(r.window(10.5, 11.0).is_err());
    assert!(r.window(2.001, 2.009).is_err()); // no sample inside
                                              // padding and interpolation
    let p = r.padded_to(12.0).unwrap();
    assert_eq!(p.len(), 1201);
    assert_eq!(p.accel_mps2[1100], 0.0);
    assert!((r.value_at(2.345) - 2.345).abs() < 1e-12);
    assert_eq!(r.value_at(10.5), 0.0);
    assert!((r.value_at(10.0) - 10.0).abs() < 1e-12);
}

#[test]
fn units_conversions() {
    assert_eq!(Units::G.to_mps2(), 9.80665);
    assert_eq!(Units::Cmps2.to_mps2(), 0.01);
    assert_eq!(Units::parse("m/s^2"), Some(Units::Mps2));
    assert_eq!(Units::parse(" CM/S2 "), Some(Units::Cmps2));
    assert_eq!(Units::parse("gal"), Some(Units::Cmps2));
    assert_eq!(Units::parse("g"), Some(Units::G));
    assert_eq!(Units::parse("cm/s"), None);
    for u in [Units::G, Units::Mps2, Units::Cmps2] {
        assert_eq!(Units::parse(&u.to_string()), Some(u));
    }
    let r = Record::new("x", 0.01, vec![G, -2.0 * G]).unwrap();
    assert_eq!(r.in_units(Units::G), vec![1.0, -2.0]);
    assert!(Record::new("bad", 0.01, vec![1.0, f64::NAN]).is_err());
    assert!(Record::new("bad", 0.0, vec![1.0]).is_err());
    assert!(Record::new("bad", 0.01, vec![]).is_err());
    let _ = Path::new("unused");
}
