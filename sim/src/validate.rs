//! Validation of aircraft-file values: the error type and the range checks every component
//! uses when it turns its raw (file) section into SI parameters.
//!
//! A bad value is refused with an error that names the key (dotted path in the file), the value
//! found and the allowed range, so that the user can fix the file without reading code.

use thiserror::Error;

/// A value in an aircraft file that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// A number outside its allowed range (NaN and infinities are always outside).
    #[error("`{key}` = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        key: String,
        value: f64,
        allowed: String,
    },
    /// A value that is well-formed but not acceptable for another reason.
    #[error("`{key}`: {reason}")]
    Invalid { key: String, reason: String },
    /// The file could not be parsed (syntax, a missing key, a wrong type).
    #[error("aircraft file: {0}")]
    Parse(String),
}

impl ConfigError {
    /// An `Invalid` error for `key`.
    pub fn invalid(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            key: key.into(),
            reason: reason.into(),
        }
    }

    /// The dotted key the error is about, if it is about one key.
    pub fn key(&self) -> Option<&str> {
        match self {
            Self::OutOfRange { key, .. } | Self::Invalid { key, .. } => Some(key),
            Self::Parse(_) => None,
        }
    }
}

/// Joins a section path and a key: `key("rotor[0]", "radius_m")` is `rotor[0].radius_m`.
pub fn key(section: &str, name: &str) -> String {
    if section.is_empty() {
        name.to_string()
    } else {
        format!("{section}.{name}")
    }
}

/// Checks `lo <= value <= hi` (and finiteness); returns the value.
pub fn in_range(key: &str, value: f64, lo: f64, hi: f64) -> Result<f64, ConfigError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(ConfigError::OutOfRange {
            key: key.to_string(),
            value,
            allowed: format!("{lo} to {hi}"),
        })
    }
}

/// Checks `value > 0` and `value <= hi` (and finiteness); returns the value.
pub fn positive(key: &str, value: f64, hi: f64) -> Result<f64, ConfigError> {
    if value.is_finite() && value > 0.0 && value <= hi {
        Ok(value)
    } else {
        Err(ConfigError::OutOfRange {
            key: key.to_string(),
            value,
            allowed: format!("greater than 0 and at most {hi}"),
        })
    }
}

/// Checks every element of a vector is finite and within `[lo, hi]`.
pub fn all_in_range(key: &str, values: &[f64], lo: f64, hi: f64) -> Result<(), ConfigError> {
    for (i, &v) in values.iter().enumerate() {
        in_range(&format!("{key}[{i}]"), v, lo, hi)?;
    }
    Ok(())
}

/// Checks a breakpoint vector is finite and strictly increasing with at least `min_len` points.
pub fn breakpoints(key: &str, values: &[f64], min_len: usize) -> Result<(), ConfigError> {
    if values.len() < min_len {
        return Err(ConfigError::invalid(
            key,
            format!(
                "needs at least {min_len} breakpoints, found {}",
                values.len()
            ),
        ));
    }
    for (i, &v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(ConfigError::OutOfRange {
                key: format!("{key}[{i}]"),
                value: v,
                allowed: "a finite number".into(),
            });
        }
        if i > 0 && v <= values[i - 1] {
            return Err(ConfigError::invalid(
                format!("{key}[{i}]"),
                format!(
                    "breakpoints must increase strictly ({} then {v})",
                    values[i - 1]
                ),
            ));
        }
    }
    Ok(())
}

/// A 3-vector from the file, every component finite and within `±limit`.
pub fn vec3(key: &str, v: [f64; 3], limit: f64) -> Result<nalgebra::Vector3<f64>, ConfigError> {
    all_in_range(key, &v, -limit, limit)?;
    Ok(nalgebra::Vector3::new(v[0], v[1], v[2]))
}

/// The first ```` ```toml ```` block of a module's `//!` documentation, so that tests can check
/// that the example a module documents is a valid file section.
#[cfg(test)]
pub(crate) fn toml_doc_example(module_source: &str) -> String {
    let mut out = String::new();
    let mut inside = false;
    for line in module_source.lines() {
        let Some(doc) = line.strip_prefix("//!") else {
            continue;
        };
        let doc = doc.strip_prefix(' ').unwrap_or(doc);
        if doc.starts_with("```") {
            if inside {
                break;
            }
            inside = doc == "```toml";
            continue;
        }
        if inside {
            out.push_str(doc);
            out.push('\n');
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_check_names_key_and_range() {
        let e = in_range("rotor[0].radius_m", -1.0, 0.1, 30.0).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("rotor[0].radius_m"), "{msg}");
        assert!(msg.contains("-1"), "{msg}");
        assert!(msg.contains("0.1 to 30"), "{msg}");
        assert_eq!(e.key(), Some("rotor[0].radius_m"));
    }

    #[test]
    fn nan_and_infinity_are_refused() {
        assert!(in_range("k", f64::NAN, -1.0, 1.0).is_err());
        assert!(positive("k", f64::INFINITY, 1e9).is_err());
        assert!(positive("k", 0.0, 1.0).is_err());
        assert_eq!(positive("k", 0.5, 1.0), Ok(0.5));
    }

    #[test]
    fn breakpoints_must_increase() {
        assert!(breakpoints("t.x", &[0.0, 1.0, 2.0], 2).is_ok());
        let e = breakpoints("t.x", &[0.0, 1.0, 1.0], 2).unwrap_err();
        assert_eq!(e.key(), Some("t.x[2]"));
        assert!(breakpoints("t.x", &[0.0], 2).is_err());
    }
}
