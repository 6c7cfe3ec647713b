//! The rules of an output folder (`--out` of `experiment` and `merge`): plumb replaces only
//! what it wrote, and only atomically.
//!
//! - Every results folder plumb writes carries the marker file [`MARKER`]; an existing folder
//!   without it is replaced only when it is empty or with `--force` ([`check`]).
//! - A file, a symbolic link, a path that names no folder (`/`, `..`) and a folder that holds
//!   an input of the run (the config, its records, the shards being merged, the current
//!   folder) are refused, `--force` or not.
//! - The folder the results are staged in is created beside the destination before any work,
//!   so an unwritable place is found first; staging names are unique beyond the process id
//!   (the id, the clock and random bits), so two runs with the same id in two containers do
//!   not share one; staging and replaced folders older than [`STALE_AFTER`] that carry the
//!   marker are removed (nothing else is).
//! - The new folder replaces the old one in one step where the system can (Linux's
//!   `renameat2(RENAME_EXCHANGE)`), else in two renames with the old folder kept until the
//!   new one is in place.
//! - The output's size is estimated before any work ([`estimate`]) and compared with the free
//!   space where it goes ([`check_space`]): a study that cannot fit is refused first.

use std::fs;
use std::io;
use std::path::{Component, Path, PathBuf};
use std::time::{Duration, SystemTime};

/// The marker file of a plumb results folder.
pub const MARKER: &str = ".plumb-result";
/// Its text (fixed, so that two runs write identical folders).
pub const MARKER_TEXT: &str = "This folder was written by plumb. `plumb experiment` or `plumb merge` with --out here replaces it; plumb refuses to replace a folder without this file unless given --force.\n";
/// Hidden staging (`.<name>.partial-*`) and replaced (`.<name>.old-*`) folders older than this
/// are left-overs of a killed run, removed by the next run to the same place.
pub const STALE_AFTER: Duration = Duration::from_secs(24 * 3600);

/// Why an output folder is refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutDirError {
    #[error("--out {}: is a file, not a folder; plumb writes a results folder and does not replace a file", path.display())]
    IsFile { path: PathBuf },
    #[error("--out {}: is a symbolic link; give the folder it points to, or another path", path.display())]
    Symlink { path: PathBuf },
    #[error("--out {}: the folder exists and holds files plumb did not write (no `{MARKER}` in it); refusing to replace it\n  hint: choose a new folder, or pass --force to replace it with the results", path.display())]
    NotPlumb { path: PathBuf },
    #[error("--out {}: would replace {}, which this run reads; choose an output folder that holds none of its inputs", path.display(), input.display())]
    HoldsInput { path: PathBuf, input: PathBuf },
    #[error("--out {}: does not name a folder", path.display())]
    NoName { path: PathBuf },
    #[error("--out {}: cannot write in {}: {source}", path.display(), dir.display())]
    NotWritable {
        path: PathBuf,
        dir: PathBuf,
        source: io::Error,
    },
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: io::Error },
    #[error("{}: the output is estimated at {} ({}), and the file system there has {} free; refusing to start a study that cannot be written\n  hint: free space there, write elsewhere (--out), shorten the histories (a coarser step, `[output] csv = false`), or run in shards", path.display(), bytes(*needed), what, bytes(*free))]
    NoSpace {
        path: PathBuf,
        /// The estimate, bytes.
        needed: u64,
        /// What it is made of.
        what: String,
        /// The space free for this user, bytes.
        free: u64,
    },
}

/// A size for a message: `812 B`, `3.2 MB`, `77.0 TB` (decimal units, as `df -H`).
pub fn bytes(n: u64) -> String {
    const UNITS: [&str; 6] = ["kB", "MB", "GB", "TB", "PB", "EB"];
    if n < 1000 {
        return format!("{n} B");
    }
    let mut x = n as f64;
    let mut unit = "B";
    for u in UNITS {
        if x < 1000.0 {
            break;
        }
        x /= 1000.0;
        unit = u;
    }
    format!("{x:.1} {unit}")
}

/// Bytes per value of a CSV or JSON file: the longest shortest round-trip text of an f64
/// (`-2.2250738585072014e-308`, 24 characters) with its separator, so an upper bound.
pub const BYTES_PER_VALUE: u64 = 25;

/// An estimate of what an experiment writes, made from the validated config before any work:
/// an upper bound for the histories, a generous one for the rest.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Estimate {
    /// `histories/*.csv`: per run, its rows (duration over the finest step of the run: the
    /// excitation's or a digital controller's, plus the free vibration of a yielding
    /// building) x its columns (time, ground, 6 per floor: displacement, drift,
    /// acceleration, velocity, force, coupled error, and 2 per floor for the commands and
    /// measurements) x [`BYTES_PER_VALUE`].
    pub histories: u64,
    /// SVG figures: a time history's points (a run's rows each) at 40 bytes, 1 MB for any
    /// other figure.
    pub figures: u64,
    /// Design files, summary.json, report.md, Monte Carlo, IDA and trade-off tables: 4 MB,
    /// plus per controller 4 state-space matrices of (4 x floors)^2 values, plus every sample,
    /// IDA analysis and trade-off point at a value per floor.
    pub other: u64,
}

impl Estimate {
    pub fn total(&self) -> u64 {
        self.histories
            .saturating_add(self.figures)
            .saturating_add(self.other)
    }

    /// What the total is made of, for a message.
    pub fn parts(&self) -> String {
        format!(
            "histories {}, figures {}, other files {}",
            bytes(self.histories),
            bytes(self.figures),
            bytes(self.other)
        )
    }
}

/// The rows of each run's history ([`Estimate::histories`]).
pub fn run_rows(exp: &crate::config::Experiment) -> Vec<f64> {
    use crate::config::Motion;
    let extra = exp.yielding.as_ref().map_or(0.0, |y| y.free_vibration_s);
    exp.runs
        .iter()
        .map(|k| {
            let e = &exp.excitations[k.excitation];
            let (duration, mut dt) = match &e.motion {
                Motion::Record { record: r, .. } => (r.duration(), r.dt),
                Motion::Stochastic {
                    duration_s, dt_s, ..
                }
                | Motion::Harmonic {
                    duration_s, dt_s, ..
                } => (*duration_s, *dt_s),
            };
            if let Some(d) = &exp.controllers[k.controller].digital {
                dt = dt.min(d.sample_time_s);
            }
            ((duration + extra) / dt).ceil() + 1.0
        })
        .collect()
}

/// The estimate of what `exp` writes ([`Estimate`]).
pub fn estimate(exp: &crate::config::Experiment) -> Estimate {
    use crate::config::FigureKind;
    let n = exp.structure.nfloors() as f64;
    let per_value = BYTES_PER_VALUE as f64;
    let rows = run_rows(exp);
    let columns = 2.0 + 8.0 * n;
    let histories = if exp.write_csv {
        rows.iter().map(|r| r * columns * per_value).sum()
    } else {
        0.0
    };
    let figures: f64 = exp
        .figures
        .iter()
        .map(|f| match &f.kind {
            FigureKind::TimeHistory { runs, .. } => {
                1e5 + runs
                    .iter()
                    .map(|&r| rows.get(r).copied().unwrap_or(0.0) * 40.0)
                    .sum::<f64>()
            }
            _ => 1e6,
        })
        .sum();
    let controllers = exp.controllers.len() as f64;
    let samples = exp
        .monte_carlo
        .as_ref()
        .map_or(0.0, |m| m.samples as f64 * m.controllers.len() as f64);
    let analyses = exp.ida.as_ref().map_or(0.0, |i| {
        i.suite.len() as f64 * i.intensities_g.len() as f64 * i.controllers.len() as f64
    });
    let points = exp.tradeoff.as_ref().map_or(0.0, |_| 1e3);
    let other = 4e6
        + controllers * 4.0 * (4.0 * n).powi(2) * per_value
        + (samples + analyses + points) * n * per_value;
    let clamp = |x: f64| {
        if x >= u64::MAX as f64 {
            u64::MAX
        } else {
            x as u64
        }
    };
    Estimate {
        histories: clamp(histories),
        figures: clamp(figures),
        other: clamp(other),
    }
}

/// The space free for this user on the file system of `dest` (its nearest existing
/// ancestor); `None` where the system does not say.
pub fn free_space(dest: &Path) -> Option<u64> {
    let abs = absolute(dest);
    let mut at: &Path = &abs;
    loop {
        if at.exists() {
            return fs4::available_space(at).ok();
        }
        at = at.parent()?;
    }
}

/// Refuses, before any work, output estimated at `needed` bytes (made of `what`) that the file
/// system of `dest` cannot hold. Where the free space cannot be read, the check is skipped.
pub fn check_space(dest: &Path, needed: u64, what: &str) -> Result<(), OutDirError> {
    match free_space(dest) {
        Some(free) if needed > free => Err(OutDirError::NoSpace {
            path: dest.to_owned(),
            needed,
            what: what.to_owned(),
            free,
        }),
        _ => Ok(()),
    }
}

fn io_err(path: &Path) -> impl Fn(io::Error) -> OutDirError + '_ {
    move |source| OutDirError::Io {
        path: path.to_owned(),
        source,
    }
}

/// `p` made absolute (against the current folder) with `.` and `..` resolved by name, and
/// without a trailing slash: `results/` and `./results` are `<cwd>/results`.
pub fn absolute(p: &Path) -> PathBuf {
    let joined = if p.is_absolute() {
        p.to_owned()
    } else {
        std::env::current_dir()
            .unwrap_or_else(|_| PathBuf::from("."))
            .join(p)
    };
    let mut out = PathBuf::new();
    for c in joined.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out
}

/// [`absolute`], with the longest existing prefix resolved through its symbolic links, so that
/// two names of one place compare equal.
fn resolved(p: &Path) -> PathBuf {
    let abs = absolute(p);
    let mut head = abs.clone();
    let mut tail = Vec::new();
    loop {
        if let Ok(c) = fs::canonicalize(&head) {
            let mut r = c;
            for t in tail.iter().rev() {
                r.push(t);
            }
            return r;
        }
        match (head.file_name().map(|n| n.to_owned()), head.parent()) {
            (Some(n), Some(parent)) => {
                tail.push(n);
                head = parent.to_owned();
            }
            _ => return abs,
        }
    }
}

/// Whether `dir` is a folder plumb wrote (it has the marker).
pub fn is_plumb(dir: &Path) -> bool {
    dir.join(MARKER).is_file()
}

fn is_empty(dir: &Path) -> Result<bool, OutDirError> {
    Ok(fs::read_dir(dir).map_err(io_err(dir))?.next().is_none())
}

/// Checks, before any work, that the results may go to `dest`: see the module's rules.
/// `inputs` are the files and folders the run reads (the current folder is added). Creates
/// the parent of `dest` and checks that it is writable.
pub fn check(dest: &Path, inputs: &[PathBuf], force: bool) -> Result<(), OutDirError> {
    let abs = absolute(dest);
    let Some(name) = abs.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return Err(OutDirError::NoName {
            path: dest.to_owned(),
        });
    };
    match fs::symlink_metadata(&abs) {
        Ok(m) if m.file_type().is_symlink() => {
            return Err(OutDirError::Symlink {
                path: dest.to_owned(),
            })
        }
        Ok(m) if !m.is_dir() => {
            return Err(OutDirError::IsFile {
                path: dest.to_owned(),
            })
        }
        Ok(_) => {
            if !force && !is_plumb(&abs) && !is_empty(&abs)? {
                return Err(OutDirError::NotPlumb {
                    path: dest.to_owned(),
                });
            }
        }
        // a path under a file: found unwritable below
        Err(e)
            if matches!(
                e.kind(),
                io::ErrorKind::NotFound | io::ErrorKind::NotADirectory
            ) => {}
        Err(e) => return Err(io_err(dest)(e)),
    }
    let here = resolved(dest);
    let cwd = std::env::current_dir().ok();
    for input in inputs.iter().chain(cwd.as_ref()) {
        if resolved(input).starts_with(&here) {
            return Err(OutDirError::HoldsInput {
                path: dest.to_owned(),
                input: input.clone(),
            });
        }
    }
    // the staging folder goes beside dest: make one and remove it
    let parent = abs.parent().unwrap_or(Path::new("/")).to_owned();
    let not_writable = |source| OutDirError::NotWritable {
        path: dest.to_owned(),
        dir: parent.clone(),
        source,
    };
    fs::create_dir_all(&parent).map_err(not_writable)?;
    let probe = parent.join(format!(".{name}.probe-{}", unique()));
    fs::create_dir(&probe).map_err(not_writable)?;
    let _ = fs::remove_dir(&probe);
    Ok(())
}

/// A suffix no other run uses: the process id, then 64 bits from the clock, a counter and
/// the standard library's per-process random hash keys.
pub fn unique() -> String {
    use std::collections::hash_map::RandomState;
    use std::hash::{BuildHasher, Hasher};
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNT: AtomicU64 = AtomicU64::new(0);
    let mut h = RandomState::new().build_hasher();
    h.write_u128(
        SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos()),
    );
    h.write_u64(COUNT.fetch_add(1, Ordering::Relaxed));
    format!("{}-{:016x}", std::process::id(), h.finish())
}

fn name_of(dest: &Path) -> String {
    dest.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "experiment".into())
}

fn parent_of(dest: &Path) -> &Path {
    dest.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Removes the left-overs of killed runs beside `dest`: hidden staging and replaced folders
/// of its name that carry the marker and are older than [`STALE_AFTER`].
pub fn clean_stale(dest: &Path) {
    let name = name_of(dest);
    let prefixes = [format!(".{name}.partial-"), format!(".{name}.old-")];
    let Ok(rd) = fs::read_dir(parent_of(dest)) else {
        return;
    };
    let now = SystemTime::now();
    for e in rd.flatten() {
        let n = e.file_name().to_string_lossy().into_owned();
        if !prefixes.iter().any(|p| n.starts_with(p.as_str())) {
            continue;
        }
        let p = e.path();
        let old = fs::symlink_metadata(&p)
            .ok()
            .filter(|m| m.is_dir())
            .and_then(|m| m.modified().ok())
            .and_then(|t| now.duration_since(t).ok())
            .is_some_and(|age| age > STALE_AFTER);
        if old && is_plumb(&p) {
            let _ = fs::remove_dir_all(&p);
        }
    }
}

/// Creates a new hidden staging folder beside `dest`, with the marker in it.
pub fn stage(dest: &Path) -> Result<PathBuf, OutDirError> {
    let parent = parent_of(dest);
    fs::create_dir_all(parent).map_err(io_err(parent))?;
    clean_stale(dest);
    let name = name_of(dest);
    loop {
        let tmp = parent.join(format!(".{name}.partial-{}", unique()));
        match fs::create_dir(&tmp) {
            Ok(()) => {
                let m = tmp.join(MARKER);
                fs::write(&m, MARKER_TEXT).map_err(io_err(&m))?;
                return Ok(tmp);
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(io_err(&tmp)(e)),
        }
    }
}

/// Swaps two paths in one step (Linux's renameat2 with RENAME_EXCHANGE); `false` where the
/// system or the file system cannot.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> io::Result<bool> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let c = |p: &Path| {
        CString::new(p.as_os_str().as_bytes())
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))
    };
    let (ca, cb) = (c(a)?, c(b)?);
    // SAFETY: two valid NUL-terminated paths, relative to the current folder.
    let r = unsafe {
        libc::syscall(
            libc::SYS_renameat2,
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if r == 0 {
        return Ok(true);
    }
    let e = io::Error::last_os_error();
    match e.raw_os_error() {
        Some(libc::EINVAL) | Some(libc::ENOSYS) | Some(libc::EPERM) | Some(libc::ENOTSUP) => {
            Ok(false)
        }
        _ => Err(e),
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> io::Result<bool> {
    Ok(false)
}

/// Puts the staging folder `tmp` at `dest`, replacing an earlier results folder there: in
/// one step where the system can, else with the old folder moved aside first and removed
/// only after the new one is in place (it is restored if that fails). Refuses to replace a
/// file or a symbolic link.
pub fn replace(tmp: &Path, dest: &Path) -> Result<(), OutDirError> {
    match fs::symlink_metadata(dest) {
        Ok(m) if m.file_type().is_symlink() => Err(OutDirError::Symlink {
            path: dest.to_owned(),
        }),
        Ok(m) if !m.is_dir() => Err(OutDirError::IsFile {
            path: dest.to_owned(),
        }),
        Ok(_) => {
            if exchange(tmp, dest).map_err(io_err(dest))? {
                // tmp now holds the old results
                let _ = fs::remove_dir_all(tmp);
                return Ok(());
            }
            let old = parent_of(dest).join(format!(".{}.old-{}", name_of(dest), unique()));
            fs::rename(dest, &old).map_err(io_err(dest))?;
            if let Err(e) = fs::rename(tmp, dest) {
                let _ = fs::rename(&old, dest);
                return Err(io_err(dest)(e));
            }
            let _ = fs::remove_dir_all(&old);
            Ok(())
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            fs::rename(tmp, dest).map_err(io_err(dest))
        }
        Err(e) => Err(io_err(dest)(e)),
    }
}
