//! Output folder written atomically, and the JSON / CSV writers that refuse non-finite numbers.
//!
//! Everything is written to a hidden sibling folder `.<name>.partial-<unique>`;
//! [`Staging::commit`] puts it in place of the destination atomically ([`crate::out_dir`]). Dropping an uncommitted [`Staging`] removes the partial
//! folder, so a failed run leaves the last good results untouched and nothing half-written.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

pub use crate::error::OutputError;

fn io(path: &Path) -> impl Fn(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_owned(),
        source,
    }
}

/// A partially written output folder.
#[derive(Debug)]
pub struct Staging {
    dest: PathBuf,
    tmp: PathBuf,
    committed: bool,
}

impl Staging {
    /// Creates the hidden staging folder beside `dest` (a unique name, the plumb marker in
    /// it: [`crate::out_dir::stage`]).
    pub fn new(dest: &Path) -> Result<Self, OutputError> {
        let tmp = crate::out_dir::stage(dest)?;
        Ok(Self {
            dest: dest.to_owned(),
            tmp,
            committed: false,
        })
    }

    /// The staging folder (write here).
    pub fn dir(&self) -> &Path {
        &self.tmp
    }

    /// Where the results will be once committed.
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// A path inside the staging folder, creating its parent folders.
    pub fn path(&self, rel: &str) -> Result<PathBuf, OutputError> {
        let p = self.tmp.join(rel);
        if let Some(parent) = p.parent() {
            fs::create_dir_all(parent).map_err(io(parent))?;
        }
        Ok(p)
    }

    /// Moves the staging folder into place, replacing the previous results atomically
    /// ([`crate::out_dir::replace`]).
    pub fn commit(mut self) -> Result<PathBuf, OutputError> {
        crate::out_dir::replace(&self.tmp, &self.dest)?;
        self.committed = true;
        Ok(self.dest.clone())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.tmp);
        }
    }
}

/// Finds the first non-finite float in a serialisable value (walks its TOML image, which
/// keeps NaN, unlike JSON where it would silently become `null`).
pub fn find_non_finite<T: Serialize>(value: &T) -> Result<Option<String>, String> {
    fn walk(v: &toml::Value, at: &str) -> Option<String> {
        match v {
            toml::Value::Float(x) if !x.is_finite() => Some(at.to_owned()),
            toml::Value::Array(a) => a
                .iter()
                .enumerate()
                .find_map(|(i, x)| walk(x, &format!("{at}[{i}]"))),
            toml::Value::Table(t) => t.iter().find_map(|(k, x)| {
                walk(
                    x,
                    &if at.is_empty() {
                        k.clone()
                    } else {
                        format!("{at}.{k}")
                    },
                )
            }),
            _ => None,
        }
    }
    // Wrap so that top-level arrays serialise too.
    #[derive(Serialize)]
    struct Wrap<'a, T: Serialize> {
        value: &'a T,
    }
    let v = toml::Value::try_from(Wrap { value }).map_err(|e| e.to_string())?;
    Ok(walk(&v, "").map(|s| {
        s.trim_start_matches("value")
            .trim_start_matches('.')
            .to_owned()
    }))
}

/// Writes pretty JSON after checking that every number is finite.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), OutputError> {
    let file = path.display().to_string();
    match find_non_finite(value) {
        Ok(Some(at)) => return Err(OutputError::NonFinite { file, at }),
        Ok(None) => {}
        Err(detail) => return Err(OutputError::Serialise { file, detail }),
    }
    let text = serde_json::to_string_pretty(value).map_err(|e| OutputError::Serialise {
        file: file.clone(),
        detail: e.to_string(),
    })?;
    fs::write(path, text + "\n").map_err(io(path))
}

/// Writes a CSV with a header and columns of equal length; every value must be finite.
/// Values are written in the shortest form that reads back as the same f64, as the `ryu`
/// crate prints it (`0.001`, `0.25`, `-8.463330360050124e-6`, `1e16`; see [`push_shortest`]),
/// through a buffer of [`CSV_CHUNK`] bytes that stays in cache (a history is megabytes).
pub fn write_csv<C: AsRef<[f64]>>(
    path: &Path,
    header: &[String],
    columns: &[C],
) -> Result<(), OutputError> {
    let file = path.display().to_string();
    let columns: Vec<&[f64]> = columns.iter().map(AsRef::as_ref).collect();
    let nrows = columns.first().map_or(0, |c| c.len());
    for (name, col) in header.iter().zip(&columns) {
        if col.len() != nrows {
            return Err(OutputError::Serialise {
                file,
                detail: format!("column `{name}` has {} rows, expected {nrows}", col.len()),
            });
        }
        if let Some(i) = col.iter().position(|x| !x.is_finite()) {
            return Err(OutputError::NonFinite {
                file,
                at: format!("column `{name}`, row {}", i + 1),
            });
        }
    }
    // the header through csv (it quotes names where needed); the numbers need no quoting
    let mut text = Vec::with_capacity(CSV_CHUNK + 32 * columns.len().max(1));
    {
        let mut w = csv::Writer::from_writer(&mut text);
        w.write_record(header).map_err(|e| OutputError::Serialise {
            file: file.clone(),
            detail: e.to_string(),
        })?;
        w.flush().map_err(io(path))?;
    }
    let mut out = fs::File::create(path).map_err(io(path))?;
    let mut buf = zmij::Buffer::new();
    for r in 0..nrows {
        for (j, c) in columns.iter().enumerate() {
            if j > 0 {
                text.push(b',');
            }
            push_shortest(&mut text, &mut buf, c[r]);
        }
        text.push(b'\n');
        if text.len() >= CSV_CHUNK {
            out.write_all(&text).map_err(io(path))?;
            text.clear();
        }
    }
    out.write_all(&text).map_err(io(path))
}

/// Bytes formatted before each write of [`write_csv`].
const CSV_CHUNK: usize = 1 << 16;

/// Appends finite `x` in ryu's shortest round-trip form. zmij (Zverovich's Żmij algorithm)
/// finds the same shortest digits about twice as fast and lays them out as ryu does, except
/// for the `+` of a positive exponent (`1e+16`), dropped here.
pub fn push_shortest(out: &mut Vec<u8>, buf: &mut zmij::Buffer, x: f64) {
    let s = buf.format_finite(x).as_bytes();
    // an exponent has at most three digits: a `+` can only be among the last five bytes
    let tail = s.len().saturating_sub(5);
    match s[tail..].iter().position(|&b| b == b'+').map(|i| tail + i) {
        Some(i) => {
            out.extend_from_slice(&s[..i]);
            out.extend_from_slice(&s[i + 1..]);
        }
        None => out.extend_from_slice(s),
    }
}
