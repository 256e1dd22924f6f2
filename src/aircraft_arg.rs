//! Resolves `--aircraft`: a built-in name or a file path.

use anyhow::{Context, Result};
use sim::aircraft::{Aircraft, BUILTIN};
use std::path::Path;

/// Loads the aircraft named by `--aircraft`.
pub fn load(name_or_path: &str) -> Result<Aircraft> {
    if BUILTIN.iter().any(|(n, _)| *n == name_or_path) {
        return Aircraft::builtin(name_or_path)
            .with_context(|| format!("built-in aircraft `{name_or_path}`"));
    }
    let path = Path::new(name_or_path);
    Aircraft::from_file(path).with_context(|| format!("aircraft file {}", path.display()))
}
