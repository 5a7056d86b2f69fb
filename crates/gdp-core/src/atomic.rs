//! Atomic file output: write beside the target, then rename, so an error never leaves half a file.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use crate::error::{GdpError, Result};

/// Runs `write` on a buffered temporary file next to `path` and renames it into place on success.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    let file_name = path
        .file_name()
        .ok_or_else(|| GdpError::io(path, std::io::Error::other("not a file path")))?;
    let tmp = path.with_file_name(format!(
        ".{}.tmp{}",
        file_name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut w = BufWriter::new(File::create(&tmp)?);
        write(&mut w)?;
        w.flush()?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        // The write failed: remove the partial temporary file. If that fails too, say where it is
        // in the error, so nothing is left behind unknown.
        if let Err(cleanup) = std::fs::remove_file(&tmp) {
            if cleanup.kind() != std::io::ErrorKind::NotFound {
                return Err(GdpError::io(
                    path,
                    std::io::Error::new(
                        e.kind(),
                        format!(
                            "{e}; and the partial file {} could not be removed: {cleanup}",
                            tmp.display()
                        ),
                    ),
                ));
            }
        }
        return Err(GdpError::io(path, e));
    }
    Ok(())
}
