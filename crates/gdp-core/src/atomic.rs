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

/// Removes the frames `PREFIX_NNNNN.EXT` in `dir` numbered `keep` and above: what a longer earlier
/// sequence left there when a shorter one is written into the same folder. Other files are left
/// alone. Returns how many were removed.
pub fn remove_stale_frames(dir: &Path, prefix: &str, ext: &str, keep: usize) -> Result<usize> {
    let entries = std::fs::read_dir(dir).map_err(|e| GdpError::io(dir, e))?;
    let mut removed = 0;
    for entry in entries {
        let path = entry.map_err(|e| GdpError::io(dir, e))?.path();
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        let index = name
            .strip_prefix(prefix)
            .and_then(|rest| rest.strip_suffix(ext))
            .and_then(|rest| rest.strip_suffix('.'))
            .filter(|digits| digits.len() >= 5 && digits.bytes().all(|b| b.is_ascii_digit()))
            .and_then(|digits| digits.parse::<usize>().ok());
        if index.is_some_and(|i| i >= keep) {
            std::fs::remove_file(&path).map_err(|e| GdpError::io(&path, e))?;
            removed += 1;
        }
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_our_frames_past_the_new_end_are_removed() {
        let dir = crate::testing::Scratch::new("stale");
        for name in [
            "frame_00000.obj",
            "frame_00002.obj",
            "frame_00003.obj",
            "frame_00010.obj",
            "frame_00003.png",
            "frame_3.obj",
            "notes.txt",
            "frame_0000x.obj",
        ] {
            std::fs::write(dir.join(name), b"").unwrap_or_else(|e| panic!("{e}"));
        }
        assert_eq!(remove_stale_frames(&dir, "frame_", "obj", 3).ok(), Some(2));
        let mut left: Vec<String> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{e}"))
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .collect();
        left.sort();
        assert_eq!(
            left,
            [
                "frame_00000.obj",
                "frame_00002.obj",
                "frame_00003.png",
                "frame_0000x.obj",
                "frame_3.obj",
                "notes.txt"
            ]
        );
    }
}
