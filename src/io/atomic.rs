//! Writing files so that a crash or a full disk never leaves a half-written file under
//! its final name: atomic replacement (temporary sibling, fsync, rename, folder fsync),
//! its streaming form, and the removal of temporaries a killed run left behind.
//!
//! The rename replaces whatever has the final name, so both forms first check what is
//! there: nothing or a regular file is replaced; a symlink, FIFO, device, socket or
//! folder is refused ([`FileError::NotRegular`]), since replacing it would destroy it and
//! writing through it would write somewhere else. The path `-` is standard output, the one
//! way to ask for a stream.

use std::path::Path;

use super::failpoint;
use crate::error::{Error, FileError};

/// What the file type of an existing path is called in messages.
pub fn kind_name(t: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_symlink() {
        "symbolic link"
    } else if t.is_dir() {
        "directory"
    } else if t.is_fifo() {
        "FIFO (named pipe)"
    } else if t.is_char_device() {
        "character device"
    } else if t.is_block_device() {
        "block device"
    } else if t.is_socket() {
        "socket"
    } else if t.is_file() {
        "regular file"
    } else {
        "special file"
    }
}

/// Refuses an output path that exists and is not a regular file (the path itself, not
/// what a symlink points to).
pub fn check_target(path: &Path) -> Result<(), Error> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_file() => Ok(()),
        Ok(m) => Err(FileError::NotRegular {
            path: path.display().to_string(),
            kind: kind_name(m.file_type()),
            role: "output files",
            hint: "; give - for standard output, or another path",
        }
        .into()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(Error::io(format!("looking at {}", path.display()), e)),
    }
}

/// Whether `path` names standard output (`-`).
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

fn write_stdout(bytes: &[u8]) -> Result<(), Error> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_all(bytes)
        .and_then(|_| out.flush())
        .map_err(|e| Error::io("writing to standard output", e))
}

/// Marks the temporary sibling of `name` written by process `pid`.
fn temp_name(name: &str, pid: u32) -> String {
    format!(".{name}.tmp{pid}")
}

/// Whether `file_name` is a temporary that [`write_atomic`] (of any process) creates.
pub fn is_temp_name(file_name: &str) -> bool {
    let Some(rest) = file_name.strip_prefix('.') else {
        return false;
    };
    match rest.rfind(".tmp") {
        Some(i) if i > 0 => {
            let digits = &rest[i + 4..];
            !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit())
        }
        _ => false,
    }
}

/// Writes `bytes` to `path` atomically: a temporary sibling, fsync, then rename and a
/// directory fsync, so a crash or interrupt never leaves a half-written file under the
/// final name, and a finished rename survives a power loss. The path `-` writes `bytes` to standard output instead; an existing path that is not a
/// regular file is refused (see the module's docs).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    use std::io::Write;
    if is_stdout(path) {
        return write_stdout(bytes);
    }
    check_target(path)?;
    let dir = parent_dir(path);
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::io(format!("creating {}", dir.display()), e))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(temp_name(&name, std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)
            .map_err(|e| Error::io(format!("creating {}", tmp.display()), e))?;
        if failpoint::hit() {
            let _ = f.write_all(&bytes[..bytes.len() / 2]);
            failpoint::crash();
        }
        f.write_all(bytes)
            .and_then(|_| f.sync_all())
            .map_err(|e| Error::io(format!("writing {}", tmp.display()), e))?;
        drop(f);
        failpoint::point();
        std::fs::rename(&tmp, path)
            .map_err(|e| Error::io(format!("renaming to {}", path.display()), e))
    })();
    if result.is_err() {
        // A full disk must not leave the temporary behind as well.
        let _ = std::fs::remove_file(&tmp);
    }
    result?;
    sync_dir(dir);
    failpoint::point();
    Ok(())
}

/// A file written as a stream and put in place atomically by [`AtomicFile::commit`]
/// (the streaming form of [`write_atomic`]); dropped uncommitted, it removes its
/// temporary.
pub struct AtomicFile {
    out: std::io::BufWriter<std::fs::File>,
    tmp: std::path::PathBuf,
    path: std::path::PathBuf,
    committed: bool,
}

impl AtomicFile {
    /// Starts the file (an existing path that is not a regular file is refused).
    pub fn create(path: &Path) -> Result<AtomicFile, Error> {
        check_target(path)?;
        let dir = parent_dir(path);
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let tmp = dir.join(temp_name(&name, std::process::id()));
        let f = std::fs::File::create(&tmp)
            .map_err(|e| Error::io(format!("creating {}", tmp.display()), e))?;
        Ok(AtomicFile {
            out: std::io::BufWriter::with_capacity(1 << 16, f),
            tmp,
            path: path.to_path_buf(),
            committed: false,
        })
    }

    pub fn write(&mut self, bytes: &[u8]) -> Result<(), Error> {
        use std::io::Write;
        self.out
            .write_all(bytes)
            .map_err(|e| Error::io(format!("writing {}", self.tmp.display()), e))
    }

    /// Flushes, fsyncs and renames onto the final name (then syncs the folder).
    pub fn commit(mut self) -> Result<(), Error> {
        use std::io::Write;
        let err = |e, what: &str, p: &Path| Error::io(format!("{what} {}", p.display()), e);
        if failpoint::hit() {
            // Part of the stream reached the file, the rest is lost with the process.
            let _ = self.out.get_mut().flush();
            failpoint::crash();
        }
        self.out
            .flush()
            .and_then(|_| self.out.get_ref().sync_all())
            .map_err(|e| err(e, "writing", &self.tmp))?;
        failpoint::point();
        std::fs::rename(&self.tmp, &self.path).map_err(|e| err(e, "renaming to", &self.path))?;
        self.committed = true;
        sync_dir(parent_dir(&self.path));
        failpoint::point();
        Ok(())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// The folder a file lives in (`.` for a bare name).
pub fn parent_dir(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Flushes a folder's entries (a rename, a new file) to disk. Best effort: not every
/// platform or filesystem can open a folder for syncing, and the data itself is synced.
pub fn sync_dir(dir: &Path) {
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Removes the temporaries of [`write_atomic`] that killed processes left in `dir`.
/// Call it only while holding the folder's [`super::lock::DirLock`], so no live writer owns
/// them. Returns how many were removed.
pub fn remove_stale_temps(dir: &Path) -> Result<usize, Error> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(Error::io(format!("listing {}", dir.display()), e)),
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name();
        if is_temp_name(&name.to_string_lossy()) && entry.file_type().is_ok_and(|t| t.is_file()) {
            let p = entry.path();
            std::fs::remove_file(&p)
                .map_err(|e| Error::io(format!("removing {}", p.display()), e))?;
            removed += 1;
        }
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temp_names_are_recognised_and_nothing_else() {
        assert!(is_temp_name(&temp_name("variants.csv", 1234)));
        assert!(is_temp_name(".manifest.json.tmp7"));
        for other in [
            "variants.csv",
            ".elevib.lock",
            ".tmp12",
            ".x.tmp",
            ".x.tmp12a",
            "x.tmp12",
        ] {
            assert!(!is_temp_name(other), "{other}");
        }
    }

    #[test]
    fn stale_temps_are_removed_and_other_files_kept() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join(".variants.csv.tmp999999"), "half").unwrap();
        std::fs::write(d.path().join("keep.csv"), "x").unwrap();
        write_atomic(&d.path().join("a.json"), b"{}").unwrap();
        assert_eq!(remove_stale_temps(d.path()).unwrap(), 1);
        let mut names: Vec<String> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["a.json", "keep.csv"]);
    }
}
