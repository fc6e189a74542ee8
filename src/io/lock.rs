//! One writer per results folder: an exclusive advisory lock (`flock` on Unix, via
//! `std::fs::File::try_lock`) on `DIR/.elevib.lock`, held for the whole run. The
//! operating system releases it when the process exits, however it exits (a kill, a
//! crash, a Slurm preemption), so there is never a stale lock to clean up. The file keeps
//! the holder's pid and host so a refused second run can say who holds it. The file
//! itself stays in the folder once a run wrote there: deleting a lock file another
//! process may have open lets two processes lock different files of the same name, so a
//! run removes only a lock file it created and used for nothing, while it still holds it,
//! and a run that locked checks that the name still leads to the file it locked.
//!
//! The file is opened with `O_NOFOLLOW` and must be a regular file with one name: a
//! symlink or hard link planted under the lock's name is refused, never truncated.
//!
//! On shared filesystems the lock is as good as the filesystem's `flock` (NFSv4 and
//! Lustre mounted with `flock` support it; Lustre's `noflock` refuses it with an error).

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

use crate::error::{Error, FileError, FolderError};

/// The lock file's name inside a results folder.
pub const LOCK_FILE: &str = ".elevib.lock";

/// An exclusive lock on a folder, released on drop or process exit. A lock file a
/// tentative lock created is removed again when the run wrote nothing into the folder
/// (it was refused, say), so a refused `--out /` leaves no `/.elevib.lock`.
#[derive(Debug)]
pub struct DirLock {
    file: File,
    path: PathBuf,
    created: bool,
    keep: bool,
}

/// `pid N on host H` for this process.
fn holder_text() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into());
    format!("pid {} on host {host}", std::process::id())
}

fn not_regular(path: &Path, kind: &'static str) -> Error {
    FileError::NotRegular {
        path: path.display().to_string(),
        kind,
        role: "its lock file",
        hint: "; remove it (elevib makes a fresh one)",
    }
    .into()
}

/// Opens the lock file without following a symlink and without blocking on a FIFO, and
/// refuses anything but a regular file with one name (a hard link to another file would
/// be truncated by writing the holder). Says whether this call created it.
fn open_lock(path: &Path) -> Result<(File, bool), Error> {
    let mut opts = OpenOptions::new();
    opts.read(true)
        .write(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK);
    let io = |e| Error::io(format!("opening the lock file {}", path.display()), e);
    // O_CREAT | O_EXCL never follows a symlink either.
    let (file, created) = match opts.clone().create_new(true).mode(0o644).open(path) {
        Ok(f) => (f, true),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => match opts.open(path) {
            Ok(f) => (f, false),
            Err(e) if e.raw_os_error() == Some(libc::ELOOP) => {
                return Err(not_regular(path, "symbolic link"))
            }
            Err(e) => return Err(io(e)),
        },
        Err(e) => return Err(io(e)),
    };
    let m = file.metadata().map_err(io)?;
    if !m.file_type().is_file() {
        return Err(not_regular(path, super::atomic::kind_name(m.file_type())));
    }
    if m.nlink() > 1 {
        return Err(not_regular(path, "hard link (a file with other names)"));
    }
    Ok((file, created))
}

/// Whether `path` still names the open `file` (a run that removes its unused lock file
/// may do so between another run's open and lock).
fn still_names(path: &Path, file: &File) -> bool {
    match (std::fs::symlink_metadata(path), file.metadata()) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

impl DirLock {
    /// Locks `dir` (which must exist) or says which process holds it (exit code 2). The
    /// lock file stays when the lock is released.
    pub fn acquire(dir: &Path) -> Result<DirLock, Error> {
        let mut lock = DirLock::acquire_tentative(dir)?;
        lock.keep();
        Ok(lock)
    }

    /// [`DirLock::acquire`] for a run that may be refused: a lock file it creates is
    /// removed again on release unless [`DirLock::keep`] says the run wrote into `dir`.
    pub fn acquire_tentative(dir: &Path) -> Result<DirLock, Error> {
        let path = dir.join(LOCK_FILE);
        for _ in 0..16 {
            let (mut file, created) = open_lock(&path)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    return Err(FolderError::Locked {
                        dir: dir.display().to_string(),
                        holder: read_holder(&mut file),
                    }
                    .into())
                }
                Err(TryLockError::Error(e)) => {
                    return Err(Error::io(
                        format!(
                            "locking {} (the filesystem must support flock)",
                            path.display()
                        ),
                        e,
                    ))
                }
            }
            if !still_names(&path, &file) {
                continue;
            }
            // Best effort: the lock is what matters, the text only informs a refused run.
            let _ = file
                .set_len(0)
                .and_then(|_| file.seek(SeekFrom::Start(0)))
                .and_then(|_| writeln!(file, "{}", holder_text()));
            return Ok(DirLock {
                file,
                path,
                created,
                keep: false,
            });
        }
        Err(Error::io(
            format!("locking {}", path.display()),
            std::io::Error::other("the lock file kept being replaced"),
        ))
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The run wrote into the folder: the lock file stays when the lock is released.
    pub fn keep(&mut self) {
        self.keep = true;
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        if self.created && !self.keep {
            // Removed while still locked, so no other run can hold this inode by then.
            let _ = std::fs::remove_file(&self.path);
        }
        let _ = self.file.unlock();
    }
}

/// The holder's `pid N on host H`, waiting briefly for a holder that has only just
/// locked and not yet written it.
fn read_holder(file: &mut File) -> String {
    for _ in 0..5 {
        let mut text = String::new();
        let read = file
            .seek(SeekFrom::Start(0))
            .and_then(|_| file.take(200).read_to_string(&mut text));
        if read.is_ok() {
            let t = text.trim();
            if !t.is_empty() {
                return t.to_string();
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    "pid unknown: it has only just started".into()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_naming_the_holder_and_released_on_drop() {
        let d = tempfile::tempdir().unwrap();
        let first = DirLock::acquire(d.path()).unwrap();
        let e = DirLock::acquire(d.path()).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let msg = e.to_string();
        assert!(
            msg.contains(&format!("pid {}", std::process::id())),
            "{msg}"
        );
        drop(first);
        let again = DirLock::acquire(d.path()).unwrap();
        assert!(again.path().ends_with(LOCK_FILE));
    }

    #[test]
    fn an_unused_tentative_lock_file_goes_with_its_creator_and_a_kept_one_stays() {
        let d = tempfile::tempdir().unwrap();
        drop(DirLock::acquire_tentative(d.path()).unwrap());
        assert!(!d.path().join(LOCK_FILE).exists());
        let mut used = DirLock::acquire_tentative(d.path()).unwrap();
        used.keep();
        drop(used);
        assert!(d.path().join(LOCK_FILE).exists());
        // One that was there before stays, used or not.
        drop(DirLock::acquire_tentative(d.path()).unwrap());
        assert!(d.path().join(LOCK_FILE).exists());
    }
}
