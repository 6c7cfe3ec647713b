//! Units and columns from a text record's header (issue 28: the benchmark's own CSV records,
//! `time_s,accel_m_s2`): every common spelling of an acceleration unit, each checked against
//! its conversion factor written here from the definitions (standard gravity 9.80665 m/s^2,
//! the gal 1 cm/s^2, the international inch 0.0254 m and foot 0.3048 m); the shipped
//! benchmark records against their own text; bad headers as typed errors naming the file, the
//! line and what is wrong.

use std::path::{Path, PathBuf};

use plumb_excitation::{Record, RecordError, Units};

struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        let d = std::env::temp_dir().join(format!(
            "plumb-excitation-headers-{tag}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&d);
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

/// Each spelling with the size of its unit in m/s^2, from the definitions.
const SPELLINGS: [(&str, f64); 34] = [
    ("m_s2", 1.0),
    ("m/s2", 1.0),
    ("m/s^2", 1.0),
    ("m/s/s", 1.0),
    ("mps2", 1.0),
    ("m/sec^2", 1.0),
    ("m/s**2", 1.0),
    ("m/s\u{b2}", 1.0),
    ("m_s^2", 1.0),
    ("m_s_s", 1.0),
    ("M/S2", 1.0),
    ("ms^-2", 1.0),
    ("m.s-2", 1.0),
    ("g", 9.80665),
    ("G", 9.80665),
    ("gal", 0.01),
    ("Gal", 0.01),
    ("cm/s2", 0.01),
    ("cm_s2", 0.01),
    ("cm/s^2", 0.01),
    ("cmps2", 0.01),
    ("cm/sec/sec", 0.01),
    ("mm/s2", 0.001),
    ("mm_s2", 0.001),
    ("in/s2", 0.0254),
    ("in_s2", 0.0254),
    ("in/s^2", 0.0254),
    ("inps2", 0.0254),
    ("inch/s2", 0.0254),
    ("ft/s2", 0.3048),
    ("ft_s2", 0.3048),
    ("ft/s^2", 0.3048),
    ("ft/sec/sec", 0.3048),
    ("ftps2", 0.3048),
];

#[test]
fn every_common_spelling_is_parsed_to_its_factor() {
    for (s, f) in SPELLINGS {
        let u = Units::parse(s).unwrap_or_else(|| panic!("{s}: not parsed"));
        assert_eq!(u.to_mps2(), f, "{s}");
        // the name plumb writes reads back
        assert_eq!(Units::parse(&u.to_string()), Some(u), "{s}");
    }
    for bad in [
        "m/s", "cm/s", "s", "in", "m", "m/s3", "km/s2", "ms2", "", "gals",
    ] {
        assert_eq!(Units::parse(bad), None, "{bad:?}");
    }
}

/// The two-sample file `0,1 / 0.01,-2` under `header`, read with the units from the header.
fn two_samples(dir: &TempDir, name: &str, header: &str) -> Result<Record, RecordError> {
    let p = dir.write(name, &format!("{header}\n0.0,1\n0.01,-2\n"));
    Record::read(p)
}

#[test]
fn a_column_header_gives_its_units_in_every_spelling_and_layout() {
    let dir = TempDir::new("spell");
    for (k, (s, f)) in SPELLINGS.iter().enumerate() {
        for (j, header) in [
            format!("time_s,accel_{s}"),
            format!("t (s); a ({s})"),
            format!("time [s]\tacc [{s}]"),
            format!("time_s accel_{s}"),
            format!("t,{s}"),
        ]
        .iter()
        .enumerate()
        {
            let r = two_samples(&dir, &format!("r{k}-{j}.csv"), header)
                .unwrap_or_else(|e| panic!("{header}: {e}"));
            assert_eq!(r.dt, 0.01, "{header}");
            assert_eq!(r.accel_mps2, vec![*f, -2.0 * f], "{header}");
        }
    }
    // one column: the name's units, the step given
    let p = dir.write("one.txt", "acc_cm_s2\n1\n2\n");
    let r = plumb_excitation::Record::read_with(&p, &{
        let mut o = plumb_excitation::ReadOptions::default();
        o.dt = Some(0.02);
        o
    })
    .unwrap();
    assert_eq!((r.dt, r.accel_mps2), (0.02, vec![0.01, 0.02]));
    // a title line (not one name per column) is searched for units as before
    let p = dir.write("title.txt", "El Centro 1940 N-S in g\n0 1\n0.01 2\n");
    assert_eq!(
        Record::read(p).unwrap().accel_mps2,
        vec![9.80665, 2.0 * 9.80665]
    );
}

/// The benchmark's records (records/benchmark20, `time_s,accel_m_s2`), parsed here by hand:
/// their header is understood, but they are point lists, not uniform samples (each ends with a
/// zero row at 600 s; Kobe's step is slightly irregular), so the uniform reader names the line
/// of the first step unlike the first; as points they are the text's values, and sampled at
/// 0.01 s they are the text's linear interpolant to their end, the first zero row after the
/// last non-zero value (their README's durations, 50, 36, 60, 150 s, to that row).
#[test]
fn the_benchmark_records_read_with_their_own_header() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../records/benchmark20");
    for (name, duration) in [
        ("elcentro", 50.0),
        ("hachinohe", 36.0),
        ("northridge", 60.0),
        ("kobe", 150.0),
    ] {
        let path = root.join(format!("{name}.csv"));
        let text = std::fs::read_to_string(&path).unwrap();
        let rows: Vec<(usize, f64, f64)> = text
            .lines()
            .enumerate()
            .skip(1)
            .filter(|(_, l)| !l.trim().is_empty())
            .map(|(i, l)| {
                let (t, a) = l.split_once(',').unwrap();
                (i + 1, t.trim().parse().unwrap(), a.trim().parse().unwrap())
            })
            .collect();
        let d1 = rows[1].1 - rows[0].1;
        let odd = (1..rows.len())
            .find(|&j| ((rows[j].1 - rows[j - 1].1) - d1).abs() > 1e-3 * d1)
            .unwrap();
        match Record::read(&path) {
            Err(RecordError::NonUniformTime { line, .. }) => {
                assert_eq!(line, rows[odd].0, "{name}")
            }
            other => panic!("{name}: {other:?}"),
        }
        let (t, a) = Record::read_points(&path, None).unwrap();
        assert!(t.iter().zip(&rows).all(|(x, r)| *x == r.1), "{name}: times");
        assert!(
            a.iter().zip(&rows).all(|(x, r)| *x == r.2),
            "{name}: values"
        );
        assert_eq!(t.len(), rows.len(), "{name}");
        let r = Record::read_points_at(&path, None, 0.01).unwrap();
        assert_eq!((r.dt, r.name.as_str()), (0.01, name));
        // to the first zero row after the last non-zero value (Northridge's is 0.2 s after
        // its last sample), within one step of 0.01 s; the README's durations to that row
        let last = rows.iter().rposition(|r| r.2 != 0.0).unwrap();
        let end = rows[last + 1].1;
        assert!(
            (r.duration() - end).abs() < 0.01,
            "{name}: {} vs {end}",
            r.duration()
        );
        assert!(
            (end - duration).abs() <= 0.2 + 1e-9,
            "{name}: ends at {end}"
        );
        let peak = rows.iter().fold(0.0f64, |m, r| m.max(r.2.abs()));
        let mut seg = 0;
        for (k, v) in r.accel_mps2.iter().enumerate() {
            let tk = k as f64 * 0.01;
            while seg + 2 < rows.len() && rows[seg + 1].1 <= tk {
                seg += 1;
            }
            let ((_, t0, a0), (_, t1, a1)) = (rows[seg], rows[seg + 1]);
            let want = a0 + (a1 - a0) * (tk - t0) / (t1 - t0);
            // rounding of two interpolation formulas (seen below 1e-15 of the peak), 1000x
            assert!(
                (v - want).abs() <= 1e-12 * peak,
                "{name} at {tk} s: {v} vs {want}"
            );
        }
    }
}

#[test]
fn bad_headers_are_typed_errors_naming_file_line_and_what_is_wrong() {
    let dir = TempDir::new("bad");
    let check = |name: &str, text: &str, line: usize, says: &str| {
        let p = dir.write(name, text);
        let e = Record::read(&p).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains(name), "{name}: {msg}");
        assert!(msg.contains(&format!("line {line}")), "{name}: {msg}");
        assert!(msg.contains(says), "{name}: {msg}");
        e
    };
    // units nobody spells so
    let e = check(
        "furlongs.csv",
        "time_s,accel_furlongs_fortnight2\n0,1\n0.01,2\n",
        1,
        "accel_furlongs_fortnight2",
    );
    assert!(
        matches!(e, RecordError::UnknownUnits { line: 1, .. }),
        "{e}"
    );
    // a velocity is not an acceleration
    let e = check("vel.csv", "time_s,vel_m_s\n0,1\n0.01,2\n", 1, "vel_m_s");
    assert!(matches!(e, RecordError::UnknownUnits { .. }), "{e}");
    // after comments and blank lines the header's own line is named
    let e = check(
        "late.csv",
        "# record\n\ntime_s,accel\n0,1\n0.01,2\n",
        3,
        "unknown units",
    );
    assert!(
        matches!(e, RecordError::UnknownUnits { line: 3, .. }),
        "{e}"
    );
    // the time in milliseconds
    let e = check(
        "ms.csv",
        "time_ms,accel_g\n0,1\n10,2\n",
        1,
        "is in ms: plumb reads the time in seconds",
    );
    assert!(matches!(e, RecordError::BadHeader { line: 1, .. }), "{e}");
    // the columns the wrong way round
    let e = check(
        "swapped.csv",
        "accel_g,time_s\n1,0\n2,0.01\n",
        1,
        "the first column is the time",
    );
    assert!(matches!(e, RecordError::BadHeader { .. }), "{e}");
    // more names than columns
    let e = check(
        "three.csv",
        "time_s,accel_g,velocity_m_s\n0,1\n0.01,2\n",
        1,
        "3 column names for 2 data columns",
    );
    assert!(matches!(e, RecordError::BadHeader { .. }), "{e}");
    // a non-uniform time column under a good header: the line of the first stamp off the grid
    let e = check(
        "gap.csv",
        "time_s,accel_m_s2\n0,1\n0.01,2\n0.02,3\n0.035,4\n0.04,5\n",
        5,
        "non-uniform time step",
    );
    assert!(
        matches!(e, RecordError::NonUniformTime { line: 5, .. }),
        "{e}"
    );
    // units given that contradict the header
    let p = dir.write("both.csv", "time_s,accel_m_s2\n0,1\n0.01,2\n");
    let e = Record::read_with(&p, &plumb_excitation::ReadOptions::units(Units::G)).unwrap_err();
    match &e {
        RecordError::UnitsMismatch {
            line: 1,
            given,
            named,
            ..
        } => assert_eq!((given.as_str(), named.as_str()), ("g", "m/s^2")),
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("both.csv"), "{e}");
    // the same units given and named agree
    let r = Record::read_with(&p, &plumb_excitation::ReadOptions::units(Units::Mps2)).unwrap();
    assert_eq!(r.accel_mps2, vec![1.0, 2.0]);
}
