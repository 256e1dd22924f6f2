//! Shared by the integration tests that drive the real binary: the binary as a command and a
//! fresh scratch directory per test.

use std::path::PathBuf;
use std::process::Command;

/// The `compound-sitl` binary Cargo built for these tests.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_compound-sitl"))
}

/// An empty directory `compound-sitl-NAME-PID` under the system's temporary directory.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("compound-sitl-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
