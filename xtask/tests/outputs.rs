//! The output layer on synthetic data: SVG plots of every kind, the non-finite guard of the
//! JSON/CSV writers, and the atomic output folder.

mod common;
use common::empty_dir;

use xtask::output::plot::{self, Labels, Series};
use xtask::output::{self, Staging};

fn labels(title: &str) -> Labels {
    Labels {
        title: title.into(),
        x: "time (s)".into(),
        y: "displacement (m)".into(),
    }
}

fn sine(label: &str, amp: f64) -> Series {
    Series {
        label: label.into(),
        points: (0..500)
            .map(|k| {
                let t = k as f64 * 0.01;
                (t, amp * (6.3 * t).sin())
            })
            .collect(),
        style: None,
    }
}

#[test]
fn every_plot_kind_writes_an_svg_with_title_and_legend() {
    let d = empty_dir("plots");
    let s = [sine("uncontrolled", 0.14), sine("hinf-sync", 0.002)];
    plot::lines(&d.join("a.svg"), &labels("Fig. 6 test"), &s).unwrap();
    let bars = [
        Series {
            label: "hinf".into(),
            points: (1..=5).map(|i| (i as f64, 1e-3 * i as f64)).collect(),
            style: None,
        },
        Series {
            label: "uncontrolled".into(),
            points: (1..=5).map(|i| (i as f64, 3e-2)).collect(),
            style: None,
        },
    ];
    plot::story_peaks(&d.join("b.svg"), &labels("peaks"), &bars).unwrap();
    let samples = [Series {
        label: "hinf".into(),
        points: (0..200)
            .map(|i| (1e-3 + 1e-5 * (i % 37) as f64, 0.0))
            .collect(),
        style: None,
    }];
    plot::histogram(
        &d.join("c.svg"),
        &labels("histogram"),
        &samples,
        20,
        Some(3.0),
    )
    .unwrap();
    plot::pareto(&d.join("e.svg"), &labels("pareto"), &bars, None).unwrap();
    for (f, title, legend) in [
        ("a.svg", "Fig. 6 test", "hinf-sync"),
        ("b.svg", "peaks", "uncontrolled"),
        ("c.svg", "histogram", "hinf"),
        ("e.svg", "pareto", "hinf"),
    ] {
        let text = std::fs::read_to_string(d.join(f)).unwrap();
        assert!(text.starts_with("<svg"), "{f}");
        assert!(
            text.contains(title) && text.contains(legend),
            "{f}: title or legend missing"
        );
        // both axis labels it was given
        assert!(
            text.contains("time (s)") && text.contains("displacement (m)"),
            "{f}: an axis label missing"
        );
    }
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn plots_refuse_non_finite_data() {
    let d = empty_dir("plotnan");
    let mut s = sine("bad", 1.0);
    s.points[17].1 = f64::NAN;
    let e = plot::lines(&d.join("x.svg"), &labels("x"), &[s]).unwrap_err();
    assert!(
        matches!(e, plot::PlotError::NonFinite { index: 17, .. }),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(d);
}

#[derive(serde::Serialize)]
struct Thing {
    name: String,
    values: Vec<f64>,
    maybe: Option<f64>,
    nested: Vec<Vec<f64>>,
}

#[test]
fn json_and_csv_writers_refuse_nan() {
    let d = empty_dir("nan");
    let good = Thing {
        name: "x".into(),
        values: vec![1.0, 2.0],
        maybe: None,
        nested: vec![vec![1.0], vec![2.0]],
    };
    output::write_json(&d.join("good.json"), &good).unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("good.json")).unwrap()).unwrap();
    assert!(v["maybe"].is_null(), "None is written as null");
    let bad = Thing {
        nested: vec![vec![1.0], vec![f64::INFINITY]],
        ..good
    };
    let e = output::write_json(&d.join("bad.json"), &bad).unwrap_err();
    assert!(e.to_string().contains("nested[1][0]"), "{e}");
    assert!(!d.join("bad.json").exists());
    let e = output::write_csv(
        &d.join("bad.csv"),
        &["t".into(), "q".into()],
        &[vec![0.0, 1.0], vec![0.5, f64::NAN]],
    )
    .unwrap_err();
    assert!(e.to_string().contains("column `q`, row 2"), "{e}");
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn staging_is_atomic() {
    let root = empty_dir("stage");
    let dest = root.join("exp");
    // A first good run.
    let s = Staging::new(&dest).unwrap();
    std::fs::write(s.path("summary.json").unwrap(), "first").unwrap();
    s.commit().unwrap();
    // A failed run (dropped before commit) leaves the good one and no partial folder.
    {
        let s = Staging::new(&dest).unwrap();
        std::fs::write(s.path("summary.json").unwrap(), "half").unwrap();
        assert!(s.dir().exists());
    }
    assert_eq!(
        std::fs::read_to_string(dest.join("summary.json")).unwrap(),
        "first"
    );
    // A second good run replaces it completely.
    let s = Staging::new(&dest).unwrap();
    std::fs::write(s.path("other.txt").unwrap(), "second").unwrap();
    s.commit().unwrap();
    assert!(!dest.join("summary.json").exists());
    assert!(dest.join("other.txt").exists());
    let names: Vec<String> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["exp"]);
    let _ = std::fs::remove_dir_all(root);
}

/// The CSV writer's numbers read back as the f64 written, bit for bit, and as the f64 that
/// the earlier `{:e}` formatting wrote, in the very text ryu writes (positive exponents
/// included, where zmij alone would write `e+`): extremes, subnormals, signed zero, values that are
/// not short in decimal, and a spread of magnitudes from a deterministic sequence.
#[test]
fn csv_numbers_round_trip() {
    let d = empty_dir("csv");
    let mut values = vec![
        0.0,
        -0.0,
        1.0,
        -1.5e8,
        0.1 + 0.2,
        1.0 / 3.0,
        f64::MAX,
        f64::MIN,
        f64::MIN_POSITIVE,
        5e-324,
        -2.2250738585072e-310,
        9.80665,
        123456789012345680.0,
        1e-7,
        1e16,
        1e15,
        0.001,
        1e21,
        -1.6493442465996564e21,
    ];
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    for _ in 0..2000 {
        // xorshift64: uniformly spread bit patterns, finite ones kept
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let v = f64::from_bits(x);
        if v.is_finite() {
            values.push(v);
        }
        values.push((x >> 11) as f64 / (1u64 << 53) as f64 * 10f64.powi((x % 40) as i32 - 20));
    }
    let other: Vec<f64> = values.iter().map(|v| -v * 0.5).collect();
    let path = d.join("h.csv");
    output::write_csv(
        &path,
        &["a,b".into(), "c".into()],
        &[values.clone(), other.clone()],
    )
    .unwrap();
    let mut r = csv::Reader::from_path(&path).unwrap();
    assert_eq!(r.headers().unwrap(), vec!["a,b", "c"]);
    let mut n = 0;
    for (i, rec) in r.records().enumerate() {
        let rec = rec.unwrap();
        for (col, want) in [(0, values[i]), (1, other[i])] {
            let got: f64 = rec[col].parse().unwrap();
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "row {i}: {} for {want:e}",
                &rec[col]
            );
            let before: f64 = format!("{want:e}").parse().unwrap();
            assert_eq!(got.to_bits(), before.to_bits());
            // the text of ryu, the crate the histories were first written with
            assert_eq!(&rec[col], ryu::Buffer::new().format_finite(want), "row {i}");
        }
        n += 1;
    }
    assert_eq!(n, values.len());
    let _ = std::fs::remove_dir_all(d);
}
