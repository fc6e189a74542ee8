//! Fresh output folders: `parent/stem-N` claimed for one run, never shared with another.

use std::path::{Path, PathBuf};

use crate::error::{Error, FolderError};

/// Creates and returns a folder `parent/stem-N` that did not exist before, N = 1, 2, ...
/// (the first free one; `create_dir` claims it, so two runs never share one).
pub fn fresh_dir(parent: &Path, stem: &str) -> Result<PathBuf, Error> {
    std::fs::create_dir_all(parent)
        .map_err(|e| Error::io(format!("creating {}", parent.display()), e))?;
    for n in 1u32.. {
        let dir = parent.join(format!("{stem}-{n}"));
        match std::fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(Error::io(format!("creating {}", dir.display()), e)),
        }
    }
    Err(Error::from(FolderError::NoFreeName {
        parent: parent.display().to_string(),
        stem: stem.to_string(),
    }))
}
