//! The stored mission on disk: one WPL 110 file in the vehicle's state directory, written
//! atomically ([`crate::persist::write_atomic`]) whenever the mission changes and read back
//! at start, so a mission survives a restart. WPL is used because it round-trips every field
//! exactly ([`crate::mission_file::to_wpl`]) and the ground-station tools read it.

use crate::mission_file::{MissionFileError, parse_wpl, to_wpl};
use crate::persist::write_atomic;
use crate::plan::Mission;
use std::io;
use std::path::{Path, PathBuf};

/// The file's name in the state directory.
pub const FILE_NAME: &str = "mission.waypoints";

/// Where the mission of state directory `dir` is kept.
pub fn path(dir: &Path) -> PathBuf {
    dir.join(FILE_NAME)
}

/// Stores `m` (an empty mission too: a cleared mission stays cleared after a restart).
pub fn save(dir: &Path, m: &Mission) -> io::Result<()> {
    write_atomic(&path(dir), to_wpl(m).as_bytes())
}

/// The stored mission, `None` when none was ever stored; an unreadable or invalid file is an
/// error naming the file's line or item.
pub fn load(dir: &Path) -> Result<Option<Mission>, MissionFileError> {
    let p = path(dir);
    match std::fs::read_to_string(&p) {
        Ok(text) => parse_wpl(&text).map(Some),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(source) => Err(MissionFileError::Io {
            path: p.display().to_string(),
            source,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::small_mission;

    #[test]
    fn saves_and_loads_the_same_mission() {
        let dir = std::env::temp_dir().join(format!("mission-store-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(load(&dir).unwrap(), None, "nothing stored yet");
        let m = small_mission();
        save(&dir, &m).unwrap();
        let back = load(&dir).unwrap().unwrap();
        assert_eq!(back.opaque_id(), m.opaque_id());
        assert_eq!(back.len(), m.len());
        save(&dir, &Mission::default()).unwrap();
        assert_eq!(load(&dir).unwrap(), Some(Mission::default()));
        std::fs::write(path(&dir), "QGC WPL 110\n0 1 2\n").unwrap();
        let e = load(&dir).unwrap_err().to_string();
        assert!(e.contains("line 2"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
