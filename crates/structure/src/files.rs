//! User matrices from files: Matrix Market (`.mtx`), CSV (`.csv`) and NumPy (`.npy`), and a
//! [`Building`] from M, K (and optionally C and r) files with the floors' DOF maps.
//!
//! - Matrix Market (Boisvert, Pozo & Remington, "The Matrix Market exchange formats: initial
//!   design", NISTIR 5935, 1996): `%%MatrixMarket matrix coordinate|array real|integer
//!   general|symmetric`; coordinate entries 1-based, duplicates summed (as finite-element
//!   exports assemble), a symmetric file's entries mirrored; array values column by column
//!   (a symmetric array file: the lower triangle, column by column).
//! - CSV: one matrix row per line, values separated by commas (blank lines skipped; a first
//!   line with no number in it is a header and skipped).
//! - NumPy `.npy` (format versions 1, 2 and 3, NEP 1): little-endian `f8`, `f4`, `i8` or `i4`,
//!   C or Fortran order, one- (a column) or two-dimensional.
//!
//! Every file is bounded before it is read into memory: at most [`MAX_ENTRIES`] matrix entries.
//! Every error names the file and the field the matrix is for (`M`, `K`, ...).

use std::path::{Path, PathBuf};

use faer::Mat;
use plumb_dense::DenseError;
use thiserror::Error;

use crate::{Building, Damping, Floor, StructureError};

/// Largest number of entries (rows x columns) a matrix file may hold: 2.5e7 (a 5000 x 5000
/// matrix, 200 MB as f64).
pub const MAX_ENTRIES: usize = 25_000_000;

/// Errors of reading user files; each names the file and the field.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum FileError {
    /// The file cannot be read.
    #[error("{path}: cannot read: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file's contents are not what its format says.
    #[error("{path}: {field}: {}{detail}", line.map(|l| format!("line {l}: ")).unwrap_or_default())]
    Format {
        path: PathBuf,
        field: String,
        line: Option<usize>,
        detail: String,
    },
    /// The matrix is larger than [`MAX_ENTRIES`].
    #[error("{path}: {field}: {rows} x {cols} is more than the {limit} entries plumb reads")]
    Size {
        path: PathBuf,
        field: String,
        rows: usize,
        cols: usize,
        limit: usize,
    },
    /// The matrices were read but the model they make is invalid.
    #[error("{path}: {field}: {source}")]
    Model {
        path: PathBuf,
        field: String,
        #[source]
        source: StructureError,
    },
}

fn format_err(
    path: &Path,
    field: &str,
    line: Option<usize>,
    detail: impl Into<String>,
) -> FileError {
    FileError::Format {
        path: path.to_path_buf(),
        field: field.to_string(),
        line,
        detail: detail.into(),
    }
}

fn check_size(path: &Path, field: &str, rows: usize, cols: usize) -> Result<(), FileError> {
    if rows == 0 || cols == 0 {
        return Err(format_err(
            path,
            field,
            None,
            format!("the matrix is empty ({rows} x {cols})"),
        ));
    }
    if rows.checked_mul(cols).is_none_or(|n| n > MAX_ENTRIES) {
        return Err(FileError::Size {
            path: path.to_path_buf(),
            field: field.to_string(),
            rows,
            cols,
            limit: MAX_ENTRIES,
        });
    }
    Ok(())
}

fn number(tok: &str, path: &Path, field: &str, line: usize) -> Result<f64, FileError> {
    let v: f64 = tok.trim().parse().map_err(|_| {
        format_err(
            path,
            field,
            Some(line),
            format!("{:?} is not a number", tok.trim()),
        )
    })?;
    if !v.is_finite() {
        return Err(format_err(
            path,
            field,
            Some(line),
            format!("{} is not finite", tok.trim()),
        ));
    }
    Ok(v)
}

/// Reads a matrix; the format from the extension (`.mtx`, `.csv`, `.npy`). `field` names what
/// the matrix is for in errors.
pub fn read_matrix(path: impl AsRef<Path>, field: &str) -> Result<Mat<f64>, FileError> {
    let path = path.as_ref();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let read_err = |source| FileError::Read {
        path: path.to_path_buf(),
        source,
    };
    match ext.as_str() {
        "mtx" => {
            let text = std::fs::read_to_string(path).map_err(read_err)?;
            parse_matrix_market(&text, path, field)
        }
        "csv" => {
            let text = std::fs::read_to_string(path).map_err(read_err)?;
            parse_csv(&text, path, field)
        }
        "npy" => {
            let bytes = std::fs::read(path).map_err(read_err)?;
            parse_npy(&bytes, path, field)
        }
        _ => Err(format_err(
            path,
            field,
            None,
            format!("unknown matrix format {ext:?} (expected .mtx, .csv or .npy)"),
        )),
    }
}

/// Reads a vector: a matrix file with one column or one row.
pub fn read_vector(path: impl AsRef<Path>, field: &str) -> Result<Vec<f64>, FileError> {
    let path = path.as_ref();
    let m = read_matrix(path, field)?;
    if m.ncols() == 1 {
        Ok((0..m.nrows()).map(|i| m[(i, 0)]).collect())
    } else if m.nrows() == 1 {
        Ok((0..m.ncols()).map(|j| m[(0, j)]).collect())
    } else {
        Err(format_err(
            path,
            field,
            None,
            format!(
                "a vector must have one row or one column, the file has {} x {}",
                m.nrows(),
                m.ncols()
            ),
        ))
    }
}

/// Parses a Matrix Market file's text (`path` names it in errors).
///
/// ```
/// use plumb_structure::files::parse_matrix_market;
///
/// let text = "%%MatrixMarket matrix coordinate real symmetric\n% K of two springs\n\
///             2 2 3\n1 1 2e8\n2 1 -1e8\n2 2 1e8\n";
/// let k = parse_matrix_market(text, "k.mtx".as_ref(), "K")?;
/// assert_eq!((k[(0, 1)], k[(1, 0)], k[(1, 1)]), (-1e8, -1e8, 1e8));
/// # Ok::<(), plumb_structure::files::FileError>(())
/// ```
pub fn parse_matrix_market(text: &str, path: &Path, field: &str) -> Result<Mat<f64>, FileError> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let (_, header) = lines
        .next()
        .ok_or_else(|| format_err(path, field, Some(1), "the file is empty"))?;
    let h: Vec<String> = header
        .split_whitespace()
        .map(|s| s.to_ascii_lowercase())
        .collect();
    if h.len() != 5 || h[0] != "%%matrixmarket" || h[1] != "matrix" {
        return Err(format_err(
            path,
            field,
            Some(1),
            format!("expected a `%%MatrixMarket matrix <format> <type> <symmetry>` header, found {header:?}"),
        ));
    }
    let coordinate = match h[2].as_str() {
        "coordinate" => true,
        "array" => false,
        other => {
            return Err(format_err(
                path,
                field,
                Some(1),
                format!("unknown format {other:?}"),
            ))
        }
    };
    if !matches!(h[3].as_str(), "real" | "integer" | "double") {
        return Err(format_err(
            path,
            field,
            Some(1),
            format!("entries of type {:?}: plumb reads real matrices", h[3]),
        ));
    }
    let symmetric = match h[4].as_str() {
        "general" => false,
        "symmetric" => true,
        other => {
            return Err(format_err(
                path,
                field,
                Some(1),
                format!("symmetry {other:?}: plumb reads general and symmetric matrices"),
            ))
        }
    };
    let mut data = lines.filter(|(_, l)| {
        let t = l.trim();
        !t.is_empty() && !t.starts_with('%')
    });
    let (sl, size) = data
        .next()
        .ok_or_else(|| format_err(path, field, None, "no size line"))?;
    let dims: Vec<usize> = size
        .split_whitespace()
        .map(|t| t.parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            format_err(
                path,
                field,
                Some(sl),
                format!("size line {size:?} is not integers"),
            )
        })?;
    let (rows, cols) = match (coordinate, dims.as_slice()) {
        (true, [r, c, _]) | (false, [r, c]) => (*r, *c),
        _ => {
            return Err(format_err(
                path,
                field,
                Some(sl),
                format!(
                    "size line {size:?}: expected {}",
                    if coordinate {
                        "rows cols entries"
                    } else {
                        "rows cols"
                    }
                ),
            ))
        }
    };
    check_size(path, field, rows, cols)?;
    if symmetric && rows != cols {
        return Err(format_err(
            path,
            field,
            Some(sl),
            format!("a symmetric matrix must be square, not {rows} x {cols}"),
        ));
    }
    let mut m = Mat::zeros(rows, cols);
    if coordinate {
        let nnz = dims[2];
        if nnz > rows * cols {
            return Err(format_err(
                path,
                field,
                Some(sl),
                format!("{nnz} entries in a {rows} x {cols} matrix"),
            ));
        }
        let mut count = 0;
        for (ln, l) in data {
            let t: Vec<&str> = l.split_whitespace().collect();
            if t.len() != 3 {
                return Err(format_err(
                    path,
                    field,
                    Some(ln),
                    format!("expected `row col value`, found {l:?}"),
                ));
            }
            let idx = |s: &str, n: usize, what: &str| -> Result<usize, FileError> {
                let i: usize = s.parse().map_err(|_| {
                    format_err(
                        path,
                        field,
                        Some(ln),
                        format!("{what} {s:?} is not an integer"),
                    )
                })?;
                if i == 0 || i > n {
                    return Err(format_err(
                        path,
                        field,
                        Some(ln),
                        format!("{what} {i} is outside 1..={n}"),
                    ));
                }
                Ok(i - 1)
            };
            let (i, j) = (idx(t[0], rows, "row")?, idx(t[1], cols, "column")?);
            let v = number(t[2], path, field, ln)?;
            if symmetric && j > i {
                return Err(format_err(
                    path,
                    field,
                    Some(ln),
                    format!("entry ({}, {}) above the diagonal of a symmetric file (only the lower triangle is stored)", i + 1, j + 1),
                ));
            }
            m[(i, j)] += v;
            if symmetric && i != j {
                m[(j, i)] += v;
            }
            count += 1;
        }
        if count != nnz {
            return Err(format_err(
                path,
                field,
                None,
                format!("the size line announces {nnz} entries, the file has {count}"),
            ));
        }
    } else {
        let mut values = Vec::new();
        for (ln, l) in data {
            for t in l.split_whitespace() {
                values.push(number(t, path, field, ln)?);
            }
        }
        let expected = if symmetric {
            rows * (rows + 1) / 2
        } else {
            rows * cols
        };
        if values.len() != expected {
            return Err(format_err(
                path,
                field,
                None,
                format!("expected {expected} values, found {}", values.len()),
            ));
        }
        let mut it = values.into_iter();
        for j in 0..cols {
            let start = if symmetric { j } else { 0 };
            for i in start..rows {
                let v = it.next().unwrap_or(0.0);
                m[(i, j)] = v;
                if symmetric {
                    m[(j, i)] = v;
                }
            }
        }
    }
    Ok(m)
}

/// Parses a CSV matrix's text (`path` names it in errors).
pub fn parse_csv(text: &str, path: &Path, field: &str) -> Result<Mat<f64>, FileError> {
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut first = true;
    for (i, l) in text.lines().enumerate() {
        let ln = i + 1;
        let t = l.trim();
        if t.is_empty() {
            continue;
        }
        let toks: Vec<&str> = t.split(',').map(str::trim).collect();
        if first {
            first = false;
            if toks.iter().all(|s| s.parse::<f64>().is_err()) {
                continue; // a header
            }
        }
        if let Some(r) = rows.first() {
            if toks.len() != r.len() {
                return Err(format_err(
                    path,
                    field,
                    Some(ln),
                    format!("{} values, the first row has {}", toks.len(), r.len()),
                ));
            }
        }
        if toks.len().saturating_mul(rows.len() + 1) > MAX_ENTRIES {
            return Err(FileError::Size {
                path: path.to_path_buf(),
                field: field.to_string(),
                rows: rows.len() + 1,
                cols: toks.len(),
                limit: MAX_ENTRIES,
            });
        }
        rows.push(
            toks.iter()
                .map(|s| number(s, path, field, ln))
                .collect::<Result<_, _>>()?,
        );
    }
    let nr = rows.len();
    let nc = rows.first().map_or(0, Vec::len);
    check_size(path, field, nr, nc)?;
    Ok(Mat::from_fn(nr, nc, |i, j| rows[i][j]))
}

/// Parses a NumPy `.npy` file's bytes (`path` names it in errors).
pub fn parse_npy(bytes: &[u8], path: &Path, field: &str) -> Result<Mat<f64>, FileError> {
    let bad = |d: String| format_err(path, field, None, d);
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad("not a .npy file (no \\x93NUMPY magic)".into()));
    }
    let major = bytes[6];
    let (hlen, start) = match major {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 => {
            if bytes.len() < 12 {
                return Err(bad("truncated header".into()));
            }
            (
                u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
                12,
            )
        }
        v => return Err(bad(format!("format version {v} (plumb reads 1, 2 and 3)"))),
    };
    let header = bytes
        .get(start..start + hlen)
        .ok_or_else(|| bad("truncated header".into()))?;
    let header = String::from_utf8_lossy(header);
    let value_of = |key: &str| -> Option<String> {
        let k = format!("'{key}':");
        let at = header.find(&k)? + k.len();
        let rest = header[at..].trim_start();
        let end = if rest.starts_with('(') {
            rest.find(')')? + 1
        } else {
            rest.find([',', '}']).unwrap_or(rest.len())
        };
        Some(rest[..end].trim().to_string())
    };
    let descr = value_of("descr").ok_or_else(|| bad("header has no 'descr'".into()))?;
    let descr = descr.trim_matches(|c| c == '\'' || c == '"');
    let (width, kind) = match descr {
        "<f8" | "f8" => (8, 'f'),
        "<f4" | "f4" => (4, 'f'),
        "<i8" | "i8" => (8, 'i'),
        "<i4" | "i4" => (4, 'i'),
        other => {
            return Err(bad(format!(
                "dtype {other:?} (plumb reads little-endian f8, f4, i8, i4)"
            )))
        }
    };
    let fortran = value_of("fortran_order")
        .ok_or_else(|| bad("header has no 'fortran_order'".into()))?
        == "True";
    let shape = value_of("shape").ok_or_else(|| bad("header has no 'shape'".into()))?;
    let dims: Vec<usize> = shape
        .trim_matches(|c| c == '(' || c == ')')
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad(format!("shape {shape} is not integers")))?;
    let (rows, cols) = match dims.as_slice() {
        [n] => (*n, 1),
        [r, c] => (*r, *c),
        _ => {
            return Err(bad(format!(
                "shape {shape}: plumb reads 1- and 2-dimensional arrays"
            )))
        }
    };
    check_size(path, field, rows, cols)?;
    let data = &bytes[start + hlen..];
    if data.len() != rows * cols * width {
        return Err(bad(format!(
            "{} data bytes for {rows} x {cols} values of {width} bytes",
            data.len()
        )));
    }
    let value = |k: usize| -> f64 {
        let b = &data[k * width..(k + 1) * width];
        match (kind, width) {
            ('f', 8) => f64::from_le_bytes(b.try_into().unwrap_or([0; 8])),
            ('f', _) => f32::from_le_bytes(b.try_into().unwrap_or([0; 4])) as f64,
            ('i', 8) => i64::from_le_bytes(b.try_into().unwrap_or([0; 8])) as f64,
            _ => i32::from_le_bytes(b.try_into().unwrap_or([0; 4])) as f64,
        }
    };
    let m = Mat::from_fn(rows, cols, |i, j| {
        value(if fortran { j * rows + i } else { i * cols + j })
    });
    for j in 0..cols {
        for i in 0..rows {
            if !m[(i, j)].is_finite() {
                return Err(bad(format!("entry ({i}, {j}) is not finite")));
            }
        }
    }
    Ok(m)
}

/// Where a [`Building`]'s matrices are: M and K, optionally C (else the damping rule given to
/// [`read_building`]) and the ground influence vector r (else 1 on every degree of freedom).
#[derive(Debug, Clone, PartialEq)]
pub struct MatrixFiles {
    /// The mass matrix's file.
    pub m: PathBuf,
    /// The stiffness matrix's file.
    pub k: PathBuf,
    /// The damping matrix's file, if any.
    pub c: Option<PathBuf>,
    /// The ground influence vector's file, if any.
    pub r: Option<PathBuf>,
}

/// A [`Building`] from matrix files, its floors (DOF maps) and story heights, damped by `damping`
/// unless the files give C. A model error (K not positive definite, a floor naming a DOF
/// outside M) names the file it concerns.
pub fn read_building(
    files: &MatrixFiles,
    floors: Vec<Floor>,
    heights: &[f64],
    damping: &Damping,
) -> Result<Building, FileError> {
    let m = read_matrix(&files.m, "M")?;
    let k = read_matrix(&files.k, "K")?;
    let r = match &files.r {
        Some(p) => read_vector(p, "r")?,
        None => vec![1.0; m.nrows()],
    };
    let c = match &files.c {
        Some(p) => Some(read_matrix(p, "C")?),
        None => None,
    };
    let model_err = |source: StructureError| {
        let (path, field) = match &source {
            StructureError::Dense(
                DenseError::Dimension { what: "K", .. }
                | DenseError::NotPositiveDefinite { what: "K" }
                | DenseError::NotSymmetric { what: "K", .. }
                | DenseError::NonFinite { what: "K", .. },
            ) => (files.k.clone(), "K"),
            StructureError::Dense(
                DenseError::Dimension { what: "C", .. }
                | DenseError::NotSymmetric { what: "C", .. }
                | DenseError::NonFinite { what: "C", .. },
            )
            | StructureError::NotPositiveSemidefinite { .. } => {
                (files.c.clone().unwrap_or_else(|| files.m.clone()), "C")
            }
            StructureError::Length { what, .. } if what.starts_with("ground influence") => {
                (files.r.clone().unwrap_or_else(|| files.m.clone()), "r")
            }
            _ => (files.m.clone(), "M"),
        };
        FileError::Model {
            path,
            field: field.to_string(),
            source,
        }
    };
    let b = Building::new(m, k, r, floors, heights).map_err(model_err)?;
    let d = match c {
        Some(c) => Damping::Matrix(c),
        None => damping.clone(),
    };
    b.with_damping(&d).map_err(model_err)
}
