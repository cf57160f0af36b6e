//! Writing output files so that a kill never leaves half of one.
//!
//! Every file the lab and the command line write goes through [`write_atomic`]: the bytes go to a
//! temporary file in the same directory (so the rename cannot cross file systems), are synced to
//! disk, and the temporary file is renamed over the target. A reader sees the old file or the new
//! one, never a prefix; a killed writer leaves at most a stray `.appeal-tmp-*` file, never half a
//! target, and [`remove_stray_temporaries`] clears those when the run is resumed or redone.

use std::io::Write;
use std::path::Path;

/// The name prefix of the temporary files, so that a later run can tell them from the user's.
pub const TEMP_PREFIX: &str = ".appeal-tmp-";

/// Writes `bytes` to `path` atomically (temporary file in the same directory, fsync, rename).
pub fn write_atomic(path: &Path, bytes: impl AsRef<[u8]>) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::Builder::new().prefix(".tmp-").tempfile_in(dir)?;
    tmp.write_all(bytes.as_ref())?;
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    // The rename itself is durable once the directory is synced (not possible on every system).
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Removes the temporary files a killed writer left in `dir` (only ours, by their prefix); how
/// many there were.
pub fn remove_stray_temporaries(dir: &Path) -> std::io::Result<usize> {
    let mut removed = 0;
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(e),
    };
    for entry in entries {
        let entry = entry?;
        if entry.file_name().to_string_lossy().starts_with(TEMP_PREFIX)
            && entry.file_type()?.is_file()
        {
            std::fs::remove_file(entry.path())?;
            removed += 1;
        }
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_file_and_leaves_no_temporary_behind() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.csv");
        write_atomic(&p, "old").unwrap();
        write_atomic(&p, "new contents").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new contents");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["a.csv"]);
    }

    #[test]
    fn only_our_stray_temporaries_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(".appeal-tmp-x1"), "half").unwrap();
        std::fs::write(dir.path().join(".tmp-users"), "mine").unwrap();
        assert_eq!(remove_stray_temporaries(dir.path()).unwrap(), 1);
        assert!(dir.path().join(".tmp-users").exists());
        assert_eq!(
            remove_stray_temporaries(&dir.path().join("none")).unwrap(),
            0
        );
    }

    #[test]
    fn a_missing_directory_is_an_error_not_a_panic() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("no/such/dir/a.csv");
        assert!(write_atomic(&p, "x").is_err());
    }
}
