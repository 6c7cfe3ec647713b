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
    /// (`acc (g)`, `a [m/s^2]`, `time_s,accel_m_s2`, ...); an error if the header names none.
    /// Given, they must agree with the units a header names.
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
    /// line, checked against the columns where it names them (see `RecordError::BadHeader`);
    /// `#` starts a comment. Two-column files give their own step (which must be uniform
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

    /// Reads a two-column text record (time s, acceleration; header and units as
    /// [`Record::read_with`]) as the points of its piecewise-linear interpolant: times strictly
    /// increasing at any spacing, as the ASCE benchmark's records are written (Simulink's From
    /// File block interpolates between their rows; `records/benchmark20/`). Returns the times
    /// as written and the accelerations in m/s^2; [`Record::from_points`] samples them.
    pub fn read_points(
        path: impl AsRef<Path>,
        units: Option<Units>,
    ) -> Result<(Vec<f64>, Vec<f64>), RecordError> {
        let path = path.as_ref();
        parse_points(&file_text(path)?, path, units)
    }

    /// [`Record::read_points`] sampled at `dt` from t = 0 to the record's end: its last point,
    /// or the first zero after its last non-zero value when it ends with zero rows (padding,
    /// such as the benchmark records' row at 600 s: the interpolant is zero from there).
    /// Named by the file stem.
    pub fn read_points_at(
        path: impl AsRef<Path>,
        units: Option<Units>,
        dt: f64,
    ) -> Result<Record, RecordError> {
        let path = path.as_ref();
        let (t, a) = Record::read_points(path, units)?;
        let end = match a.iter().rposition(|v| *v != 0.0) {
            Some(i) if i + 1 < a.len() => i + 1,
            Some(_) => a.len() - 1,
            None => 0,
        };
        let mut r = Record::from_points(stem(path), &t[..=end], &a[..=end], dt, t[end])?;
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

/// The column names of a header line: split at its commas, semicolons or tabs where it has
/// any (`true` with them), else at spaces, a bracketed unit (`acc (g)`) kept with its name.
fn header_columns(header: &str) -> (Vec<String>, bool) {
    if header.contains([',', ';', '\t']) {
        let names = header
            .split([',', ';', '\t'])
            .map(|c| c.trim().to_string())
            .collect();
        return (names, true);
    }
    let mut names: Vec<String> = Vec::new();
    for token in header.split_whitespace() {
        match names.last_mut() {
            Some(last) if token.starts_with(['(', '[', '{']) => {
                last.push(' ');
                last.push_str(token);
            }
            _ => names.push(token.to_string()),
        }
    }
    (names, false)
}

/// The unit a column's name gives: in brackets (`a [m/s^2]`, `acc (g)`, `t {s}`), else the
/// whole name (`g`) or its tail after a `_` or a space (`accel_m_s2`, `acc_g`, `a m/s2`),
/// `parse` being [`Units::parse`] or the time column's [`time_unit`].
fn column_unit<T>(name: &str, parse: impl Fn(&str) -> Option<T>) -> Option<T> {
    for (open, close) in [('(', ')'), ('[', ']'), ('{', '}')] {
        let mut rest = name;
        while let Some(i) = rest.find(open) {
            let after = &rest[i + 1..];
            let Some(j) = after.find(close) else { break };
            if let Some(u) = parse(&after[..j]) {
                return Some(u);
            }
            rest = &after[j + 1..];
        }
    }
    std::iter::once(name)
        .chain(
            name.char_indices()
                .filter(|(_, c)| *c == '_' || c.is_whitespace())
                .map(|(i, _)| &name[i + 1..]),
        )
        .find_map(parse)
}

/// A time unit as a column name writes it: `Ok(())` for seconds (`s`, `sec`, `secs`,
/// `second`, `seconds`), `Err(name)` for another one.
fn time_unit(text: &str) -> Option<Result<(), String>> {
    let t = text.trim().to_ascii_lowercase();
    match t.as_str() {
        "s" | "sec" | "secs" | "second" | "seconds" => Some(Ok(())),
        "ms" | "msec" | "millisecond" | "milliseconds" | "min" | "minute" | "minutes" | "h"
        | "hr" | "hour" | "hours" => Some(Err(t)),
        _ => None,
    }
}

/// Units named anywhere in a header that is not one name per column (a title line): in
/// brackets or at its end first, then any word.
fn title_units(header: &str) -> Option<Units> {
    column_unit(header, Units::parse).or_else(|| {
        header
            .split(|c: char| c.is_whitespace() || ",;_".contains(c))
            .filter(|t| !t.is_empty())
            .find_map(Units::parse)
    })
}

/// What a text file's header says of its `ncols` columns: the acceleration's units where it
/// names them. A header with one name per column (by its separators, or by its words when
/// their count is the data's) is checked: the count, the time column in seconds and not
/// named in acceleration units (the columns the wrong way round); any other header is a title,
/// searched for units.
fn header_units(
    header: &str,
    line: usize,
    ncols: usize,
    path: &Path,
) -> Result<Option<Units>, RecordError> {
    let bad = |what: String| RecordError::BadHeader {
        path: path.to_path_buf(),
        line,
        text: header.to_string(),
        what,
    };
    let (names, separated) = header_columns(header);
    if names.len() != ncols {
        if separated {
            return Err(bad(format!(
                "{} column names for {ncols} data column{}: a record has one column (acceleration) or two (time, acceleration)",
                names.len(),
                if ncols == 1 { "" } else { "s" }
            )));
        }
        return Ok(title_units(header));
    }
    if let [time, _] = names.as_slice() {
        if let Some(u) = column_unit(time, Units::parse) {
            return Err(bad(format!(
                "the first column `{time}` is in {u}: the first column is the time (s), the second the acceleration"
            )));
        }
        if let Some(Err(u)) = column_unit(time, time_unit) {
            return Err(bad(format!(
                "the time column `{time}` is in {u}: plumb reads the time in seconds"
            )));
        }
    }
    let accel = names.last().map_or("", String::as_str);
    Ok(column_unit(accel, Units::parse))
}

/// A text record's data rows `(line, column 1, column 2)` (column 2 is 0 in a one-column
/// file), their number of columns, and the factor of its units to m/s^2 (given, or from the
/// header).
struct Columns {
    rows: Vec<(usize, f64, f64)>,
    ncols: usize,
    scale: f64,
}

fn columns(text: &str, path: &Path, units: Option<Units>) -> Result<Columns, RecordError> {
    let p = || -> PathBuf { path.to_path_buf() };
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
    let named = match &header {
        Some((line, h)) => header_units(h, *line, ncols, path)?,
        None => None,
    };
    let units = match (units, named, &header) {
        (Some(given), Some(named), Some((line, h))) if given != named => {
            return Err(RecordError::UnitsMismatch {
                path: p(),
                line: *line,
                text: h.clone(),
                given: given.to_string(),
                named: named.to_string(),
            })
        }
        (Some(u), _, _) | (None, Some(u), _) => u,
        (None, None, header) => match header {
            Some((line, h)) => {
                let (names, _) = header_columns(h);
                return Err(RecordError::UnknownUnits {
                    path: p(),
                    line: *line,
                    text: names
                        .last()
                        .filter(|_| names.len() == ncols)
                        .unwrap_or(h)
                        .clone(),
                });
            }
            None => {
                return Err(RecordError::UnknownUnits {
                    path: p(),
                    line: rows[0].0,
                    text: "(no header and no units given)".to_string(),
                })
            }
        },
    };
    Ok(Columns {
        rows,
        ncols,
        scale: units.to_mps2(),
    })
}

/// Times strictly increasing, else the line of the first that is not.
fn increasing(rows: &[(usize, f64, f64)], path: &Path) -> Result<(), RecordError> {
    match rows.windows(2).find(|w| w[1].1 <= w[0].1) {
        Some(w) => Err(RecordError::NonIncreasingTime {
            path: path.to_path_buf(),
            line: w[1].0,
            previous: w[0].1,
            time: w[1].1,
        }),
        None => Ok(()),
    }
}

/// A two-column text record's points: times as written, accelerations in m/s^2.
fn parse_points(
    text: &str,
    path: &Path,
    units: Option<Units>,
) -> Result<(Vec<f64>, Vec<f64>), RecordError> {
    let Columns { rows, ncols, scale } = columns(text, path, units)?;
    if ncols != 2 {
        return Err(RecordError::ColumnCount {
            path: path.to_path_buf(),
            line: rows[0].0,
            expected: 2,
            found: ncols,
        });
    }
    increasing(&rows, path)?;
    let t = rows.iter().map(|r| r.1).collect();
    let a = rows
        .iter()
        .map(|r| in_mps2(r.2, scale, path, r.0, &r.2.to_string()))
        .collect::<Result<_, _>>()?;
    Ok((t, a))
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
    let Columns { rows, ncols, scale } = columns(text, path, units)?;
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
    increasing(&rows, path)?;
    let n = rows.len();
    let t0 = rows[0].1;
    let file_dt = if n >= 2 {
        let d = (rows[n - 1].1 - t0) / (n - 1) as f64;
        // grid check: every stamp within 1e-3 of a step of t0 + k dt
        if let Some(k) = rows
            .iter()
            .enumerate()
            .position(|(k, r)| (r.1 - (t0 + k as f64 * d)).abs() > 1e-3 * d)
        {
            // named at the first step unlike the first one (a gap, or padding such as the
            // benchmark records' row at 600 s), else where the stamps drift off the mean grid
            let d1 = rows[1].1 - t0;
            let (k, expected, dt) = match (1..n).find(|&j| {
                let step = rows[j].1 - rows[j - 1].1;
                (step - d1).abs() > 1e-3 * d1
            }) {
                Some(j) => (j, rows[j - 1].1 + d1, d1),
                None => (k, t0 + k as f64 * d, d),
            };
            return Err(RecordError::NonUniformTime {
                path: p(),
                line: rows[k].0,
                time: rows[k].1,
                expected,
                dt,
            });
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
