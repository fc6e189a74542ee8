//! Reading input files (sweep files, configs, target lists) with bounds: only a regular
//! file is read (a device has no end and a FIFO blocks until someone writes), and at most
//! [`MAX_INPUT_BYTES`] of it, so `--config /dev/zero` or a runaway generated file is
//! refused with what it is instead of filling memory.

use std::io::Read;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;

use crate::error::{FileError, ParamError};

/// The largest input file elevib reads (16 MiB: the longest sweep file written by hand
/// is a few KB, a generated one with `values = [...]` lists a few MB).
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// The bytes of input file `path` (a symlink is followed), refusing anything but a
/// regular file of at most [`MAX_INPUT_BYTES`]; `role` names it in messages.
pub fn read_input(path: &Path, role: &'static str) -> Result<Vec<u8>, ParamError> {
    let io = |source| ParamError::Io {
        path: path.display().to_string(),
        source,
    };
    // Non-blocking, so a FIFO opens at once and is refused below.
    let f = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(io)?;
    let m = f.metadata().map_err(io)?;
    if !m.file_type().is_file() {
        return Err(FileError::NotRegularInput {
            path: path.display().to_string(),
            kind: super::atomic::kind_name(m.file_type()),
            role,
        }
        .into());
    }
    let too_large = |size| -> ParamError {
        FileError::TooLarge {
            path: path.display().to_string(),
            size,
            limit: MAX_INPUT_BYTES,
            role,
        }
        .into()
    };
    if m.len() > MAX_INPUT_BYTES {
        return Err(too_large(m.len()));
    }
    let mut bytes = Vec::with_capacity(m.len() as usize);
    // One byte more than the limit tells a file that grew while it was read.
    f.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(too_large(bytes.len() as u64));
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_fifos_folders_and_large_files_are_refused_by_what_they_are() {
        let d = tempfile::tempdir().unwrap();
        let msg = |p: &Path| read_input(p, "an input file").unwrap_err().to_string();
        assert!(msg(Path::new("/dev/zero")).contains("character device"));
        assert!(msg(d.path()).contains("directory"));
        let big = d.path().join("big");
        std::fs::write(&big, vec![b'#'; MAX_INPUT_BYTES as usize + 1]).unwrap();
        assert!(msg(&big).contains(&format!("{} bytes", MAX_INPUT_BYTES + 1)));
        let small = d.path().join("small");
        std::fs::write(&small, "a = 1\n").unwrap();
        assert_eq!(read_input(&small, "an input file").unwrap(), b"a = 1\n");
        assert!(matches!(
            read_input(&d.path().join("missing"), "an input file"),
            Err(ParamError::Io { .. })
        ));
    }
}
