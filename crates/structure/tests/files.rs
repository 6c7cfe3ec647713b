//! User matrices from files: the three formats give the same matrix, errors name the file and
//! the field, and a Building read from files equals the one built from the same matrices.

use std::path::PathBuf;

use faer::Mat;
use plumb_structure::files::{
    parse_csv, parse_matrix_market, parse_npy, read_building, read_matrix, FileError, MatrixFiles,
};
use plumb_structure::{Damping, Floor};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("plumb-files-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn npy(rows: usize, cols: usize, fortran: bool, values: &[f64]) -> Vec<u8> {
    let mut header = format!(
        "{{'descr': '<f8', 'fortran_order': {}, 'shape': ({rows}, {cols}), }}",
        if fortran { "True" } else { "False" }
    );
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut b = b"\x93NUMPY\x01\x00".to_vec();
    b.extend((header.len() as u16).to_le_bytes());
    b.extend(header.as_bytes());
    for v in values {
        b.extend(v.to_le_bytes());
    }
    b
}

#[test]
fn three_formats_one_matrix() {
    let k = [
        [2.0e8, -1.0e8, 0.0],
        [-1.0e8, 1.5e8, -0.5e8],
        [0.0, -0.5e8, 0.5e8],
    ];
    let p = PathBuf::from("k");
    let mtx = "%%MatrixMarket matrix coordinate real symmetric\n%\n3 3 5\n1 1 2e8\n2 1 -1e8\n2 2 1.5e8\n3 2 -0.5e8\n3 3 0.5e8\n";
    let general = "%%MatrixMarket matrix array real general\n3 3\n2e8\n-1e8\n0\n-1e8\n1.5e8\n-0.5e8\n0\n-0.5e8\n0.5e8\n";
    let csv = "a,b,c\n2e8,-1e8,0\n-1e8,1.5e8,-0.5e8\n0,-0.5e8,0.5e8\n";
    let c_order: Vec<f64> = k.iter().flatten().copied().collect();
    let f_order: Vec<f64> = (0..3).flat_map(|j| (0..3).map(move |i| k[i][j])).collect();
    let ms = [
        parse_matrix_market(mtx, &p, "K").unwrap(),
        parse_matrix_market(general, &p, "K").unwrap(),
        parse_csv(csv, &p, "K").unwrap(),
        parse_npy(&npy(3, 3, false, &c_order), &p, "K").unwrap(),
        parse_npy(&npy(3, 3, true, &f_order), &p, "K").unwrap(),
    ];
    for m in &ms {
        for i in 0..3 {
            for j in 0..3 {
                assert_eq!(m[(i, j)], k[i][j]);
            }
        }
    }
}

#[test]
fn errors_name_the_file_and_the_field() {
    let p = PathBuf::from("model/k.mtx");
    let e = parse_matrix_market(
        "%%MatrixMarket matrix coordinate real general\n2 2 1\n3 1 1.0\n",
        &p,
        "K",
    )
    .unwrap_err();
    let s = e.to_string();
    assert!(
        s.contains("model/k.mtx") && s.contains("K") && s.contains("line 3") && s.contains("row 3"),
        "{s}"
    );
    let e = parse_csv("1,2\n3\n", &p, "M").unwrap_err().to_string();
    assert!(e.contains("M") && e.contains("line 2"), "{e}");
    let e = parse_csv("1,x\n", &p, "M").unwrap_err().to_string();
    assert!(e.contains("\"x\""), "{e}");
    assert!(matches!(
        parse_matrix_market(
            "%%MatrixMarket matrix coordinate real general\n100000 100000 1\n1 1 1\n",
            &p,
            "K"
        ),
        Err(FileError::Size { .. })
    ));
    assert!(matches!(
        read_matrix("no/such/file.mtx", "K"),
        Err(FileError::Read { .. })
    ));
    assert!(read_matrix("k.txt", "K")
        .unwrap_err()
        .to_string()
        .contains("unknown matrix format"));
}

#[test]
fn building_from_files() {
    let d = dir("building");
    let (m, k) = (d.join("m.csv"), d.join("k.mtx"));
    std::fs::write(&m, "3e5,0\n0,2e5\n").unwrap();
    std::fs::write(
        &k,
        "%%MatrixMarket matrix coordinate real symmetric\n2 2 3\n1 1 3e8\n2 1 -1e8\n2 2 1e8\n",
    )
    .unwrap();
    let files = MatrixFiles {
        m: m.clone(),
        k: k.clone(),
        c: None,
        r: None,
    };
    let floors = vec![Floor::dof("floor 1", 0), Floor::dof("roof", 1)];
    let damping = Damping::Rayleigh {
        ratio_i: 0.02,
        mode_i: 1,
        ratio_j: 0.02,
        mode_j: 2,
    };
    let b = read_building(&files, floors.clone(), &[4.0, 3.5], &damping).unwrap();
    let direct = plumb_structure::Building::new(
        Mat::from_fn(2, 2, |i, j| [[3e5, 0.0], [0.0, 2e5]][i][j]),
        Mat::from_fn(2, 2, |i, j| [[3e8, -1e8], [-1e8, 1e8]][i][j]),
        vec![1.0, 1.0],
        floors.clone(),
        &[4.0, 3.5],
    )
    .unwrap()
    .with_damping(&damping)
    .unwrap();
    assert_eq!(b, direct);
    // a singular K names the K file
    std::fs::write(
        &k,
        "%%MatrixMarket matrix coordinate real symmetric\n2 2 3\n1 1 1e8\n2 1 -1e8\n2 2 1e8\n",
    )
    .unwrap();
    let e = read_building(&files, floors, &[4.0, 3.5], &damping).unwrap_err();
    match &e {
        FileError::Model { path, field, .. } => assert!(path == &k && field == "K", "{e}"),
        other => panic!("{other}"),
    }
    std::fs::remove_dir_all(&d).ok();
}
