//! Crash-safe files: every write goes to a temporary file in the same directory, is flushed to
//! disk (fsync), then renamed over the target and the directory synced, so that a process
//! killed at any point leaves either the old file or the new one, never a torn one; the
//! temporary files such a kill leaves behind are removed at the next start.

use std::fs::{self, File};
use std::io::{self, Write};
use std::path::Path;

/// Writes `bytes` to `path` atomically (write, fsync, rename, fsync of the directory).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write(path, bytes, false)
}

/// [`write_atomic`] of a secret: on unix the file is readable and writable by its owner only
/// (mode 0600) from its creation on.
pub fn write_atomic_private(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write(path, bytes, true)
}

fn write(path: &Path, bytes: &[u8], private: bool) -> io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    fs::create_dir_all(dir)?;
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"))?;
    let mut tmp_name = name.to_os_string();
    tmp_name.push(format!(".tmp-{}", std::process::id()));
    let tmp = dir.join(tmp_name);
    {
        let mut options = fs::OpenOptions::new();
        options.write(true).create(true).truncate(true);
        #[cfg(unix)]
        if private {
            use std::os::unix::fs::OpenOptionsExt;
            options.mode(0o600);
        }
        #[cfg(not(unix))]
        let _ = private;
        let mut f = options.open(&tmp)?;
        // A temporary left by an earlier process of the same id keeps its mode: set it.
        #[cfg(unix)]
        if private {
            use std::os::unix::fs::PermissionsExt;
            f.set_permissions(fs::Permissions::from_mode(0o600))?;
        }
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    fs::rename(&tmp, path)?;
    // Make the rename itself durable.
    File::open(dir)?.sync_all()
}

/// Removes the temporary files that writers killed mid-write left in `dir` (`NAME.tmp-PID`
/// of another process); returns how many. A directory that does not exist has none.
pub fn remove_stale_temporaries(dir: &Path) -> io::Result<usize> {
    let ours = format!(".tmp-{}", std::process::id());
    let entries = match fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(e),
    };
    let mut removed = 0;
    for entry in entries {
        let entry = entry?;
        let name = entry.file_name();
        let name = name.to_string_lossy();
        let stale = name
            .rsplit_once(".tmp-")
            .is_some_and(|(_, pid)| !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()))
            && !name.ends_with(&ours);
        if stale && entry.file_type()?.is_file() {
            fs::remove_file(entry.path())?;
            removed += 1;
        }
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_file_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("persist-test-{}", std::process::id()));
        let path = dir.join("state.json");
        write_atomic(&path, b"old").unwrap();
        write_atomic(&path, b"new").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"new");
        let leftovers: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(leftovers.is_empty());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn stale_temporaries_of_other_processes_are_removed_and_nothing_else() {
        let dir = std::env::temp_dir().join(format!("persist-stale-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        for name in [
            "params.json",
            "params.json.tmp-1",
            "mission.waypoints.tmp-999999",
            "notes.tmp-x",
        ] {
            fs::write(dir.join(name), b"x").unwrap();
        }
        let ours = format!("params.json.tmp-{}", std::process::id());
        fs::write(dir.join(&ours), b"x").unwrap();
        assert_eq!(remove_stale_temporaries(&dir).unwrap(), 2);
        let mut left: Vec<String> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(
            left,
            vec!["notes.tmp-x".to_string(), "params.json".into(), ours]
        );
        fs::remove_dir_all(&dir).unwrap();
        assert_eq!(remove_stale_temporaries(&dir).unwrap(), 0);
    }
}
