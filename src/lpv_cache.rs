//! The LPV model of a flight without `--lpv FILE`, built once and kept in the user's cache
//! directory, so that `--plant lpv` starts at once after the first time.
//!
//! The cache is `$XDG_CACHE_HOME/compound-sitl/` (else `$HOME/.cache/compound-sitl/`). A model
//! is keyed by the aircraft file's content hash (FNV-1a, as in the model's provenance), the
//! grid's axes, the program version, the model file's format version and a fingerprint of the
//! plant's sources taken at build time (`build.rs`): a changed aircraft file, grid, program,
//! file format or plant gets a new file, never a stale one, also between two builds of one
//! version. A cached file of another format version is stale (never migrated: the cache holds
//! what this program builds). A file that does not parse or validate (corrupt, truncated), or
//! whose provenance or axes are not those of its key (stale), is rebuilt with a log line
//! saying why. Files are written atomically ([`mission::persist::write_atomic`]): concurrent
//! starts each build and the last rename wins, a reader never sees half a file. Without a
//! cache directory the model is built and not kept.

use anyhow::Result;
use sim::grid::Grid;
use sim::lpv::{FORMAT_VERSION, LpvModel, fnv1a_64};
use std::path::{Path, PathBuf};

/// Subdirectory of the cache directory.
const CACHE_SUBDIR: &str = "compound-sitl";

/// The cache directory of this program: `$XDG_CACHE_HOME/compound-sitl`, else
/// `$HOME/.cache/compound-sitl`; `None` when neither variable is set.
pub fn cache_dir() -> Option<PathBuf> {
    let nonempty = |name| std::env::var_os(name).filter(|v| !v.is_empty());
    let base = match nonempty("XDG_CACHE_HOME") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(nonempty("HOME")?).join(".cache"),
    };
    Some(base.join(CACHE_SUBDIR))
}

/// What a cached model is keyed by.
#[derive(Debug, Clone, PartialEq)]
pub struct CacheKey {
    /// The aircraft's name, for the file name only.
    pub aircraft_name: String,
    /// FNV-1a hash of the aircraft file text (hexadecimal), as in the model's provenance.
    pub aircraft_hash: String,
    /// The grid the model is built on.
    pub grid: Grid,
    /// The program version that builds it.
    pub program_version: String,
    /// The model file format version it is written in ([`FORMAT_VERSION`]).
    pub format_version: u64,
    /// The fingerprint of the plant's sources this program was built from (`build.rs`).
    pub plant_source_hash: String,
}

impl CacheKey {
    /// The key of the model of an aircraft file (`aircraft_text`) on `grid`, built by this
    /// program.
    pub fn new(aircraft_name: &str, aircraft_text: &str, grid: &Grid) -> Self {
        Self {
            aircraft_name: aircraft_name.to_string(),
            aircraft_hash: format!("{:016x}", fnv1a_64(aircraft_text.as_bytes())),
            grid: grid.clone(),
            program_version: env!("CARGO_PKG_VERSION").to_string(),
            format_version: FORMAT_VERSION,
            plant_source_hash: env!("COMPOUND_SITL_PLANT_HASH").to_string(),
        }
    }

    /// A 64-bit digest of the aircraft hash, the grid's axes (their exact bits), the program
    /// version, the file format version and the plant's source fingerprint.
    pub fn digest(&self) -> u64 {
        let mut bytes = Vec::new();
        bytes.extend_from_slice(self.aircraft_hash.as_bytes());
        bytes.push(0);
        for axis in [&self.grid.airspeed_m_s, &self.grid.rotor_speed_rad_s] {
            bytes.extend_from_slice(&(axis.len() as u64).to_le_bytes());
            for v in axis {
                bytes.extend_from_slice(&v.to_bits().to_le_bytes());
            }
        }
        bytes.extend_from_slice(self.program_version.as_bytes());
        bytes.push(0);
        bytes.extend_from_slice(&self.format_version.to_le_bytes());
        bytes.extend_from_slice(self.plant_source_hash.as_bytes());
        fnv1a_64(&bytes)
    }

    /// The file name: `lpv-NAME-DIGEST.json`, the name reduced to letters, digits, `-`, `_`.
    pub fn file_name(&self) -> String {
        let name: String = Path::new(&self.aircraft_name)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        format!("lpv-{name}-{:016x}.json", self.digest())
    }

    /// Why `model` is not the model of this key, if it is not.
    fn mismatch(&self, model: &LpvModel) -> Option<String> {
        let p = &model.provenance;
        if p.aircraft_hash != self.aircraft_hash {
            return Some(format!(
                "built from aircraft hash {}, not {}",
                p.aircraft_hash, self.aircraft_hash
            ));
        }
        if p.program_version != self.program_version {
            return Some(format!(
                "built by version {}, not {}",
                p.program_version, self.program_version
            ));
        }
        // JSON numbers come back to within an ulp, not always bit for bit.
        let same = |a: &[f64], b: &[f64]| {
            a.len() == b.len()
                && a.iter()
                    .zip(b)
                    .all(|(x, y)| (x - y).abs() <= 1e-12 * y.abs().max(1.0))
        };
        if !same(&model.airspeed_m_s, &self.grid.airspeed_m_s)
            || !same(&model.rotor_speed_rad_s, &self.grid.rotor_speed_rad_s)
        {
            return Some("built on another grid".to_string());
        }
        None
    }
}

/// How the model was obtained.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Read from the cache.
    Hit(PathBuf),
    /// Built and written to the cache (there was none).
    Built(PathBuf),
    /// The cached file was unusable (the reason); built again and written over it.
    Rebuilt(PathBuf, String),
    /// Built, not cached (no cache directory, or it could not be written: the reason).
    Uncached(String),
}

/// The model of `key`: from `dir` when a valid one is there, else `build()` (then written to
/// `dir`). Says on standard error what it did unless the cache was hit.
pub fn load_or_build(
    dir: Option<&Path>,
    key: &CacheKey,
    build: impl FnOnce() -> Result<LpvModel>,
) -> Result<(LpvModel, Outcome)> {
    let Some(dir) = dir else {
        let why = "no cache directory (set XDG_CACHE_HOME or HOME)".to_string();
        eprintln!("building the LPV model ({why}: it is not kept)");
        return Ok((build()?, Outcome::Uncached(why)));
    };
    let path = dir.join(key.file_name());
    let unusable = match std::fs::read_to_string(&path) {
        Ok(text) => match sim::lpv::file::format_version(&text) {
            Ok(v) if v != key.format_version => Some(format!(
                "stale: file format version {v}, not {}",
                key.format_version
            )),
            _ => match LpvModel::from_json(&text) {
                Ok(model) => match key.mismatch(&model) {
                    None => return Ok((model, Outcome::Hit(path))),
                    Some(why) => Some(format!("stale: {why}")),
                },
                Err(e) => Some(format!("corrupt: {e}")),
            },
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => Some(format!("unreadable: {e}")),
    };
    match &unusable {
        Some(why) => eprintln!(
            "the cached LPV model {} is {why}: rebuilding it",
            path.display()
        ),
        None => eprintln!(
            "building the LPV model of {} once; it is cached in {}",
            key.aircraft_name,
            path.display()
        ),
    }
    let model = build()?;
    let outcome = match mission::persist::write_atomic(&path, model.to_json(false)?.as_bytes()) {
        Ok(()) => match unusable {
            Some(why) => Outcome::Rebuilt(path, why),
            None => Outcome::Built(path),
        },
        Err(e) => {
            let why = format!("cannot write {}: {e}", path.display());
            eprintln!("warning: {why}; the LPV model is not cached");
            Outcome::Uncached(why)
        }
    };
    Ok((model, outcome))
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::aircraft::Aircraft;
    use sim::lpv::Provenance;
    use sim::nonlinear::NonlinearPlant;
    use std::cell::Cell;
    use std::sync::OnceLock;

    const TEXT: &str = "aircraft file text";

    /// A two-node grid (hover and 10 m/s at the reference rotor speed): a real model built in
    /// seconds.
    fn grid() -> Grid {
        Grid::from_raw(&sim::grid::RawGrid {
            airspeed_m_s: vec![0.0, 10.0],
            rotor_speed_rpm: vec![318.0],
        })
        .unwrap()
    }

    /// The model of [`TEXT`] on [`grid`], built once for all the tests.
    fn model() -> LpvModel {
        static MODEL: OnceLock<LpvModel> = OnceLock::new();
        MODEL
            .get_or_init(|| {
                let plant = NonlinearPlant::new(Aircraft::default_aircraft());
                LpvModel::build(
                    &plant,
                    &grid(),
                    Provenance::new("x3", TEXT, "2026-01-01"),
                    1,
                    &|| {},
                )
                .unwrap()
            })
            .clone()
    }

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("lpv-cache-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_hit_reuses_the_file_without_building() {
        let dir = scratch("hit");
        let key = CacheKey::new("x3", TEXT, &grid());
        let builds = Cell::new(0);
        let build = || {
            builds.set(builds.get() + 1);
            Ok(model())
        };
        let (first, outcome) = load_or_build(Some(&dir), &key, build).unwrap();
        let path = dir.join(key.file_name());
        assert_eq!(outcome, Outcome::Built(path.clone()));
        assert_eq!(builds.get(), 1);
        let written = std::fs::metadata(&path).unwrap().modified().unwrap();
        let (second, outcome) = load_or_build(Some(&dir), &key, || {
            builds.set(builds.get() + 1);
            Ok(model())
        })
        .unwrap();
        assert_eq!(outcome, Outcome::Hit(path.clone()));
        assert_eq!(builds.get(), 1, "no rebuild on a hit");
        assert_eq!(
            std::fs::metadata(&path).unwrap().modified().unwrap(),
            written
        );
        // The same model (JSON numbers round-trip to within an ulp).
        assert_eq!(second.provenance, first.provenance);
        assert_eq!(second.airspeed_m_s, first.airspeed_m_s);
        assert_eq!(second.nodes.len(), first.nodes.len());
        for (a, b) in second.nodes.iter().zip(&first.nodes) {
            for (x, y) in a.x0.iter().zip(&b.x0) {
                assert!((x - y).abs() <= 1e-12 * y.abs().max(1.0), "{x} {y}");
            }
        }
        // No temporary left behind.
        let files: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(files.len(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_corrupt_or_stale_file_is_rebuilt() {
        let dir = scratch("corrupt");
        let key = CacheKey::new("x3", TEXT, &grid());
        let path = dir.join(key.file_name());
        std::fs::create_dir_all(&dir).unwrap();
        // Truncated, as by a crash of a writer without the atomic rename.
        let json = model().to_json(false).unwrap();
        std::fs::write(&path, &json[..json.len() / 2]).unwrap();
        let builds = Cell::new(0);
        let build = || {
            builds.set(builds.get() + 1);
            Ok(model())
        };
        let (_, outcome) = load_or_build(Some(&dir), &key, build).unwrap();
        let Outcome::Rebuilt(p, why) = outcome else {
            panic!("expected a rebuild, got {outcome:?}");
        };
        assert_eq!(p, path);
        assert!(why.starts_with("corrupt"), "{why}");
        assert_eq!(builds.get(), 1);
        // The rewritten file is good: the next start hits it.
        let (_, outcome) = load_or_build(Some(&dir), &key, || unreachable!()).unwrap();
        assert_eq!(outcome, Outcome::Hit(path.clone()));
        // A file under the key holding another aircraft's model is stale.
        let mut other = model();
        other.provenance.aircraft_hash = "0123456789abcdef".into();
        std::fs::write(&path, other.to_json(false).unwrap()).unwrap();
        let (m, outcome) = load_or_build(Some(&dir), &key, || Ok(model())).unwrap();
        assert!(
            matches!(&outcome, Outcome::Rebuilt(_, why) if why.starts_with("stale")),
            "{outcome:?}"
        );
        assert_eq!(m.provenance.aircraft_hash, key.aircraft_hash);
        // A file of the old format under the key (version 1: no format_version, otherwise
        // the same model, which the model reader would migrate) is stale, not taken for new.
        let mut old: serde_json::Value =
            serde_json::from_str(&model().to_json(false).unwrap()).unwrap();
        old.as_object_mut().unwrap().remove("format_version");
        assert!(LpvModel::from_json(&old.to_string()).is_ok());
        std::fs::write(&path, old.to_string()).unwrap();
        let builds = Cell::new(0);
        let (_, outcome) = load_or_build(Some(&dir), &key, || {
            builds.set(builds.get() + 1);
            Ok(model())
        })
        .unwrap();
        assert!(
            matches!(&outcome, Outcome::Rebuilt(_, why) if why == "stale: file format version 1, not 2"),
            "{outcome:?}"
        );
        assert_eq!(builds.get(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_key_changes_with_the_aircraft_the_grid_the_versions_and_the_plant() {
        let g = grid();
        let key = CacheKey::new("x3", TEXT, &g);
        let other_aircraft = CacheKey::new("x3", "aircraft file text, edited", &g);
        assert_ne!(key.aircraft_hash, other_aircraft.aircraft_hash);
        assert_ne!(key.file_name(), other_aircraft.file_name());
        let mut g2 = g.clone();
        g2.airspeed_m_s[0] = 1e-9;
        assert_ne!(key.file_name(), CacheKey::new("x3", TEXT, &g2).file_name());
        let newer = CacheKey {
            program_version: "99.0.0".into(),
            ..key.clone()
        };
        assert_ne!(key.file_name(), newer.file_name());
        let older_format = CacheKey {
            format_version: 1,
            ..key.clone()
        };
        assert_ne!(key.file_name(), older_format.file_name());
        let other_plant = CacheKey {
            plant_source_hash: "another build's plant".into(),
            ..key.clone()
        };
        assert_ne!(key.file_name(), other_plant.file_name());
        // The same inputs, the same name (another process finds the file).
        assert_eq!(key.file_name(), CacheKey::new("x3", TEXT, &g).file_name());
        // The aircraft hash is the provenance's: FNV-1a 64 of the file text.
        assert_eq!(
            key.aircraft_hash,
            Provenance::new("x3", TEXT, "").aircraft_hash
        );
        // A file path as the name keeps the stem only.
        let from_file = CacheKey::new("dir/my plane.toml", TEXT, &g);
        assert!(from_file.file_name().starts_with("lpv-my_plane-"));
    }

    #[test]
    fn without_a_cache_directory_the_model_is_built_and_not_kept() {
        let key = CacheKey::new("x3", TEXT, &grid());
        let (_, outcome) = load_or_build(None, &key, || Ok(model())).unwrap();
        assert!(matches!(outcome, Outcome::Uncached(_)), "{outcome:?}");
    }
}
