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
