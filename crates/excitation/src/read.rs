//! Readers: PEER NGA `.AT2` files and plain-text records.
//!
//! PEER AT2 format (PEER NGA-West2 database, *Technical report PEER 2013/03*, appendix on the
//! flat-file formats): 4 header lines (title; event, date, station, component; the units line,
//! e.g. `ACCELERATION TIME SERIES IN UNITS OF G`; the size line), then NPTS values, written
//! 5E15.7 but read here as any number of whitespace-separated values per line. The size line is
//! `NPTS=   5372, DT=   .0100 SEC` (NGA) or `5372    0.0100    NPTS, DT` (the older PEER strong
//! motion database).

use std::path::{Path, PathBuf};

use crate::error::RecordError;
use crate::record::{invalid, Record, Units};

/// Options of [`Record::read_with`].
#[derive(Debug, Clone, Default, PartialEq)]
#[non_exhaustive]
pub struct ReadOptions {
    /// Time step, s: required for one-column text files; checked against the file otherwise
    /// (default none).
    pub dt: Option<f64>,
    /// Units of the values on file. `None`: from the AT2 units line, or from a text file's header
    /// (`acc (g)`, `a [m/s^2]`, ...); an error if the header names none.
    pub units: Option<Units>,
    /// Name of the record; default: the file stem.
    pub name: Option<String>,
}

impl ReadOptions {
    /// Options with the given units.
    pub fn units(units: Units) -> Self {
        ReadOptions {
            units: Some(units),
            ..Default::default()
        }
    }
}

/// The largest record file read: 256 MiB, some ten million samples of text (the NGA records
/// are under 1 MiB); a wrong path such as `/dev/zero` costs no more.
pub const MAX_RECORD_BYTES: u64 = 256 << 20;

/// A record file's text: a regular file (not a folder, FIFO or device) of at most
/// [`MAX_RECORD_BYTES`].
fn file_text(path: &Path) -> Result<String, RecordError> {
    use std::io::Read;
    let fail = |source| RecordError::Unreadable {
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(fail)?;
    if !meta.is_file() {
        return Err(fail(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            if meta.is_dir() {
                "a folder, not a record file"
            } else {
                "a FIFO, socket or device, not a regular file"
            },
        )));
    }
    let too_large = || {
        fail(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("larger than {} MiB", MAX_RECORD_BYTES >> 20),
        ))
    };
    if meta.len() > MAX_RECORD_BYTES {
        return Err(too_large());
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_RECORD_BYTES + 1).read_to_end(&mut bytes))
        .map_err(fail)?;
    if bytes.len() as u64 > MAX_RECORD_BYTES {
        return Err(too_large());
    }
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

impl Record {
    /// Reads a PEER `.AT2` file; units from its units line (g, cm/s^2 or m/s^2), converted to
    /// m/s^2.
    pub fn read_at2(path: impl AsRef<Path>) -> Result<Record, RecordError> {
        Record::read_at2_with(path, None)
    }

    /// Reads a PEER `.AT2` file, `units` overriding the units line if given.
    pub fn read_at2_with(
        path: impl AsRef<Path>,
        units: Option<Units>,
    ) -> Result<Record, RecordError> {
        let path = path.as_ref();
        let text = file_text(path)?;
        let mut r = parse_at2(&text, path, units)?;
        r.name = stem(path);
        r.source = Some(path.to_path_buf());
        Ok(r)
    }

    /// Reads a plain-text record: one column of accelerations at step `dt`, or two columns
    /// (time s, acceleration); separators commas, semicolons, tabs or spaces; one optional header
    /// line; `#` starts a comment. Two-column files give their own step (which must be uniform
    /// and increasing, and agree with `dt` if given); times are re-referenced to the first one.
    pub fn read_text(
        path: impl AsRef<Path>,
        dt: Option<f64>,
        units: Units,
    ) -> Result<Record, RecordError> {
        let path = path.as_ref();
        let text = file_text(path)?;
        let mut r = parse_text(&text, path, dt, Some(units))?;
        r.name = stem(path);
        r.source = Some(path.to_path_buf());
        Ok(r)
    }

    /// [`Record::read_with`] with the default [`ReadOptions`]: units from the AT2 units line or
    /// the text header, the step from the file, the file stem as the name.
    pub fn read(path: impl AsRef<Path>) -> Result<Record, RecordError> {
        Record::read_with(path, &ReadOptions::default())
    }

    /// Reads a record by extension: `.at2` (any case) as PEER AT2, anything else as plain text.
    pub fn read_with(path: impl AsRef<Path>, opts: &ReadOptions) -> Result<Record, RecordError> {
        let path = path.as_ref();
        let is_at2 = path
            .extension()
            .map(|e| e.eq_ignore_ascii_case("at2"))
            .unwrap_or(false);
        let text = file_text(path)?;
        let mut r = if is_at2 {
            let r = parse_at2(&text, path, opts.units)?;
            if let Some(dt) = opts.dt {
                if (dt - r.dt).abs() > 1e-6 * r.dt {
                    return Err(RecordError::DtMismatch {
                        path: path.to_path_buf(),
                        given: dt,
                        file: r.dt,
                    });
                }
            }
            r
        } else {
            parse_text(&text, path, opts.dt, opts.units)?
        };
        r.name = opts.name.clone().unwrap_or_else(|| stem(path));
        r.source = Some(path.to_path_buf());
        Ok(r)
    }

    /// Parses the text of an AT2 file; `label` names it in errors.
    pub fn parse_at2(
        text: &str,
        label: impl AsRef<Path>,
        units: Option<Units>,
    ) -> Result<Record, RecordError> {
        let label = label.as_ref();
        let mut r = parse_at2(text, label, units)?;
        r.name = stem(label);
        Ok(r)
    }

    /// Parses the text of a plain-text record; `label` names it in errors.
    pub fn parse_text(
        text: &str,
        label: impl AsRef<Path>,
        dt: Option<f64>,
        units: Option<Units>,
    ) -> Result<Record, RecordError> {
        let label = label.as_ref();
        let mut r = parse_text(text, label, dt, units)?;
        r.name = stem(label);
        Ok(r)
    }
}

/// A number as written in record files: Rust float syntax plus Fortran `D` exponents.
enum Num {
    Ok(f64),
    NonNumeric,
    NonFinite,
}

fn parse_num(token: &str) -> Num {
    let v = match token.parse::<f64>() {
        Ok(v) => Some(v),
        Err(_) => {
            if token.contains(['D', 'd']) {
                token.replace(['D', 'd'], "E").parse::<f64>().ok()
            } else {
                None
            }
        }
    };
    match v {
        Some(v) if v.is_finite() => Num::Ok(v),
        Some(_) => Num::NonFinite,
        None => Num::NonNumeric,
    }
}

/// Splits fixed-width E-format fields written without a separating blank, such as
/// `-.1234E-02-.5678E-03`, at each sign that follows a digit or a point. None unless every
/// piece is a finite number and there are at least two.
fn split_glued(token: &str) -> Option<Vec<f64>> {
    let b = token.as_bytes();
    let mut cuts = vec![0];
    for i in 1..b.len() {
        if (b[i] == b'-' || b[i] == b'+') && (b[i - 1].is_ascii_digit() || b[i - 1] == b'.') {
            cuts.push(i);
        }
    }
    if cuts.len() < 2 {
        return None;
    }
    cuts.push(b.len());
    cuts.windows(2)
        .map(|w| match parse_num(&token[w[0]..w[1]]) {
            Num::Ok(v) => Some(v),
            _ => None,
        })
        .collect()
}

fn at2_units(line: &str) -> Option<Units> {
    let upper = line.to_ascii_uppercase();
    if upper.contains("VELOCITY") || upper.contains("DISPLACEMENT") {
        return None;
    }
    let tokens: Vec<&str> = upper
        .split(|c: char| !(c.is_ascii_alphanumeric() || "/^*".contains(c)))
        .filter(|t| !t.is_empty())
        .collect();
    tokens.iter().find_map(|t| Units::parse(t))
}

/// Value of `KEY=` in a size line such as `NPTS=   5372, DT=   .0100 SEC`.
fn key_value(upper: &str, key: &str) -> Option<String> {
    let mut from = 0;
    while let Some(pos) = upper[from..].find(key) {
        let start = from + pos;
        let rest = upper[start + key.len()..].trim_start();
        // the key must be a whole word
        let word_start = start == 0 || !upper.as_bytes()[start - 1].is_ascii_alphanumeric();
        if word_start {
            if let Some(after) = rest.strip_prefix('=') {
                let after = after.trim_start();
                let num: String = after
                    .chars()
                    .take_while(|c| c.is_ascii_digit() || ".eEdD+-".contains(*c))
                    .collect();
                return Some(num);
            }
        }
        from = start + key.len();
    }
    None
}

fn size_line(line: &str, path: &Path, lineno: usize) -> Result<(usize, f64), RecordError> {
    let upper = line.to_ascii_uppercase();
    let missing = |field: &'static str| RecordError::MissingHeader {
        path: path.to_path_buf(),
        line: lineno,
        field,
        text: line.trim_end().to_string(),
    };
    let (npts_text, dt_text) = if upper.contains('=') {
        (
            key_value(&upper, "NPTS").ok_or_else(|| missing("NPTS"))?,
            key_value(&upper, "DT").ok_or_else(|| missing("DT"))?,
        )
    } else {
        // older form: "5372    0.0100    NPTS, DT"
        if !upper.contains("NPTS") {
            return Err(missing("NPTS"));
        }
        if !upper.contains("DT") {
            return Err(missing("DT"));
        }
        let nums: Vec<&str> = upper
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty() && matches!(parse_num(t), Num::Ok(_)))
            .collect();
        (
            nums.first()
                .map(|s| s.to_string())
                .ok_or_else(|| missing("NPTS"))?,
            nums.get(1)
                .map(|s| s.to_string())
                .ok_or_else(|| missing("DT"))?,
        )
    };
    let npts = match parse_num(&npts_text) {
        Num::Ok(v) if v >= 0.0 && v.fract() == 0.0 && v < 1e12 => v as usize,
        _ => return Err(missing("NPTS")),
    };
    let dt = match parse_num(&dt_text) {
        Num::Ok(v) if v > 0.0 => v,
        _ => return Err(missing("DT")),
    };
    Ok((npts, dt))
}

/// A sample in m/s^2: `v` (in the file's units) times `scale`, refused when the product is
/// not finite (1e308 in g overflows).
fn in_mps2(v: f64, scale: f64, path: &Path, line: usize, token: &str) -> Result<f64, RecordError> {
    let a = v * scale;
    if a.is_finite() {
        Ok(a)
    } else {
        Err(RecordError::NonFinite {
            path: path.to_path_buf(),
            line,
            token: format!("{token} (x {scale} to m/s^2)"),
        })
    }
}

fn parse_at2(text: &str, path: &Path, units: Option<Units>) -> Result<Record, RecordError> {
    let lines: Vec<&str> = text.lines().collect();
    const FIELDS: [&str; 4] = [
        "title (line 1)",
        "event, date, station, component (line 2)",
        "units (line 3)",
        "NPTS, DT (line 4)",
    ];
    if lines.len() < 4 {
        return Err(RecordError::MissingHeader {
            path: path.to_path_buf(),
            line: lines.len() + 1,
            field: FIELDS[lines.len()],
            text: String::new(),
        });
    }
    let units = match units {
        Some(u) => u,
        None => at2_units(lines[2]).ok_or_else(|| RecordError::UnknownUnits {
            path: path.to_path_buf(),
            line: 3,
            text: lines[2].trim_end().to_string(),
        })?,
    };
    let (npts, dt) = size_line(lines[3], path, 4)?;
    if npts == 0 {
        return Err(RecordError::Empty {
            path: path.to_path_buf(),
        });
    }
    let scale = units.to_mps2();
    // NPTS is the file's claim, not a size to trust: a value takes at least two bytes
    let mut values = Vec::with_capacity(npts.min(text.len() / 2 + 1));
    let mut found = 0usize;
    let mut excess_line = None;
    let mut last_data_line = 4;
    for (i, line) in lines.iter().enumerate().skip(4) {
        let lineno = i + 1;
        for token in line.split(|c: char| c.is_whitespace() || c == ',') {
            if token.is_empty() {
                continue;
            }
            match parse_num(token) {
                Num::Ok(v) => {
                    found += 1;
                    last_data_line = lineno;
                    if found <= npts {
                        values.push(in_mps2(v, scale, path, lineno, token)?);
                    } else if excess_line.is_none() {
                        excess_line = Some(lineno);
                    }
                }
                Num::NonNumeric => match split_glued(token) {
                    // fixed-width fields that touch: "-.1234E-02-.5678E-03"
                    Some(parts) => {
                        for v in parts {
                            found += 1;
                            last_data_line = lineno;
                            if found <= npts {
                                values.push(in_mps2(v, scale, path, lineno, token)?);
                            } else if excess_line.is_none() {
                                excess_line = Some(lineno);
                            }
                        }
                    }
                    None => {
                        return Err(RecordError::NonNumeric {
                            path: path.to_path_buf(),
                            line: lineno,
                            token: token.to_string(),
                        })
                    }
                },
                Num::NonFinite => {
                    return Err(RecordError::NonFinite {
                        path: path.to_path_buf(),
                        line: lineno,
                        token: token.to_string(),
                    })
                }
            }
        }
    }
    if let Some(line) = excess_line {
        return Err(RecordError::NptsMismatch {
            path: path.to_path_buf(),
            line,
            npts,
            found,
        });
    }
    if found < npts {
        return Err(RecordError::Truncated {
            path: path.to_path_buf(),
            line: last_data_line.max(lines.len()),
            expected: npts,
            found,
        });
    }
    Ok(Record {
        name: String::new(),
        dt,
        accel_mps2: values,
        source: None,
    })
}

/// Units named in a column header: `acc (g)`, `a [m/s^2]`, `accel_cm/s2`, `gal`.
fn header_units(header: &str) -> Option<Units> {
    // bracketed first
    for (open, close) in [('(', ')'), ('[', ']'), ('{', '}')] {
        let mut rest = header;
        while let Some(i) = rest.find(open) {
            let after = &rest[i + 1..];
            if let Some(j) = after.find(close) {
                if let Some(u) = Units::parse(&after[..j]) {
                    return Some(u);
                }
                rest = &after[j + 1..];
            } else {
                break;
            }
        }
    }
    header
        .split(|c: char| c.is_whitespace() || ",;_".contains(c))
        .filter(|t| !t.is_empty())
        .find_map(Units::parse)
}

fn parse_text(
    text: &str,
    path: &Path,
    dt: Option<f64>,
    units: Option<Units>,
) -> Result<Record, RecordError> {
    let p = || -> PathBuf { path.to_path_buf() };
    if let Some(d) = dt {
        if !(d > 0.0 && d.is_finite()) {
            return Err(invalid(&stem(path), "dt", d, "must be positive and finite"));
        }
    }
    let mut header: Option<(usize, String)> = None;
    let mut ncols = 0usize;
    let mut rows: Vec<(usize, f64, f64)> = Vec::new(); // (line, col0, col1)
    let mut seen_content = false;
    for (i, raw) in text.lines().enumerate() {
        let lineno = i + 1;
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let tokens: Vec<&str> = content
            .split(|c: char| c.is_whitespace() || c == ',' || c == ';')
            .filter(|t| !t.is_empty())
            .collect();
        if tokens.is_empty() {
            continue;
        }
        let parsed: Vec<Num> = tokens.iter().map(|t| parse_num(t)).collect();
        let first_content = !seen_content;
        seen_content = true;
        if first_content && parsed.iter().any(|n| matches!(n, Num::NonNumeric)) {
            header = Some((lineno, content.to_string()));
            continue;
        }
        let mut vals = [0.0; 2];
        for (k, (n, t)) in parsed.iter().zip(&tokens).enumerate() {
            match n {
                Num::Ok(v) => {
                    if k < 2 {
                        vals[k] = *v
                    }
                }
                Num::NonNumeric => {
                    return Err(RecordError::NonNumeric {
                        path: p(),
                        line: lineno,
                        token: t.to_string(),
                    })
                }
                Num::NonFinite => {
                    return Err(RecordError::NonFinite {
                        path: p(),
                        line: lineno,
                        token: t.to_string(),
                    })
                }
            }
        }
        if ncols == 0 {
            ncols = tokens.len();
            if ncols > 2 {
                return Err(RecordError::TooManyColumns {
                    path: p(),
                    line: lineno,
                    found: ncols,
                });
            }
        } else if tokens.len() != ncols {
            return Err(RecordError::ColumnCount {
                path: p(),
                line: lineno,
                expected: ncols,
                found: tokens.len(),
            });
        }
        rows.push((lineno, vals[0], vals[1]));
    }
    if rows.is_empty() {
        return Err(RecordError::Empty { path: p() });
    }
    let units = match units {
        Some(u) => u,
        None => match &header {
            Some((line, h)) => header_units(h).ok_or_else(|| RecordError::UnknownUnits {
                path: p(),
                line: *line,
                text: h.clone(),
            })?,
            None => {
                return Err(RecordError::UnknownUnits {
                    path: p(),
                    line: rows[0].0,
                    text: "(no header and no units given)".to_string(),
                })
            }
        },
    };
    let scale = units.to_mps2();
    if ncols == 1 {
        let dt = dt.ok_or_else(|| RecordError::MissingDt { path: p() })?;
        return Ok(Record {
            name: String::new(),
            dt,
            accel_mps2: rows
                .iter()
                .map(|r| in_mps2(r.1, scale, &p(), r.0, &r.1.to_string()))
                .collect::<Result<_, _>>()?,
            source: None,
        });
    }
    // two columns: time, acceleration
    for w in rows.windows(2) {
        if w[1].1 <= w[0].1 {
            return Err(RecordError::NonIncreasingTime {
                path: p(),
                line: w[1].0,
                previous: w[0].1,
                time: w[1].1,
            });
        }
    }
    let n = rows.len();
    let t0 = rows[0].1;
    let file_dt = if n >= 2 {
        let d = (rows[n - 1].1 - t0) / (n - 1) as f64;
        // grid check: every stamp within 1e-3 of a step of t0 + k dt
        for (k, r) in rows.iter().enumerate() {
            let expected = t0 + k as f64 * d;
            if (r.1 - expected).abs() > 1e-3 * d {
                return Err(RecordError::NonUniformTime {
                    path: p(),
                    line: r.0,
                    time: r.1,
                    expected,
                    dt: d,
                });
            }
        }
        // snap 0.0200000000000001 to 0.02 (relative 1e-9)
        let snapped = (d * 1e9).round() / 1e9;
        Some(if (snapped - d).abs() <= 1e-9 * d {
            snapped
        } else {
            d
        })
    } else {
        None
    };
    let dt = match (file_dt, dt) {
        (Some(f), Some(g)) => {
            if (f - g).abs() > 1e-6 * f {
                return Err(RecordError::DtMismatch {
                    path: p(),
                    given: g,
                    file: f,
                });
            }
            f
        }
        (Some(f), None) => f,
        (None, Some(g)) => g,
        (None, None) => return Err(RecordError::MissingDt { path: p() }),
    };
    Ok(Record {
        name: String::new(),
        dt,
        accel_mps2: rows
            .iter()
            .map(|r| in_mps2(r.2, scale, &p(), r.0, &r.2.to_string()))
            .collect::<Result<_, _>>()?,
        source: None,
    })
}
