//! The scheduling grid ρ = [V, Ω] of the paper's section 4 (Table 1): the rectangular set of
//! airspeeds × rotor speeds at which trims and point models are made. Read from a small TOML
//! file or the built-in default ([`DEFAULT_AIRSPEEDS_M_S`]: 23 airspeeds across −10…68 m/s × the
//! rotor-speed schedule's two ends, 46 points).
//!
//! The paper uses 16 points (8 airspeeds × 2 rotor speeds); its Table 1's values are not in its
//! text, and the example below spreads 8 airspeeds over its envelope. That grid is too coarse
//! for this aircraft: between 14 and 36 m/s the wing and then the H-tail leave the rotor wake
//! and pass through stall, and the trims bend within a few m/s (on the example grid the worst
//! off-grid trim error is 0.93°, on the default 0.36°, the `lpv check` threshold being 0.5°).
//! The default therefore has nodes every 2 m/s there and every 4–8 m/s elsewhere, and one at
//! 12 m/s, where the point models change fast too: with 10 and 14 m/s alone the LPV
//! model's eigenvalues at 12 m/s were 18.2 % off the point model's, beyond the 16.3 % the point
//! models themselves move across 11–13 m/s (the `lpv check` criterion).
//!
//! ```toml
//! airspeed_m_s = [-10.0, 0.0, 10.0, 20.0, 30.0, 45.0, 57.0, 68.0]
//! rotor_speed_rpm = [270.3, 318.0]
//! ```

use crate::drivetrain::{Drivetrain, RAD_S_PER_RPM};
use crate::validate::{self, ConfigError};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A grid file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGrid {
    pub airspeed_m_s: Vec<f64>,
    pub rotor_speed_rpm: Vec<f64>,
}

/// A validated rectangular scheduling grid (both axes strictly increasing).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Grid {
    pub airspeed_m_s: Vec<f64>,
    pub rotor_speed_rad_s: Vec<f64>,
}

/// The default airspeeds (m/s): the paper's envelope −10…68 m/s, every 2 m/s through the wake
/// and stall transitions of 10–36 m/s (see the module docs).
pub const DEFAULT_AIRSPEEDS_M_S: [f64; 23] = [
    -10.0, -5.0, 0.0, 5.0, 10.0, 12.0, 14.0, 16.0, 18.0, 20.0, 22.0, 24.0, 26.0, 28.0, 30.0, 32.0,
    34.0, 36.0, 40.0, 45.0, 52.0, 60.0, 68.0,
];

impl Grid {
    pub fn from_raw(raw: &RawGrid) -> Result<Self, ConfigError> {
        validate::breakpoints("airspeed_m_s", &raw.airspeed_m_s, 2)?;
        validate::all_in_range("airspeed_m_s", &raw.airspeed_m_s, -30.0, 120.0)?;
        validate::breakpoints("rotor_speed_rpm", &raw.rotor_speed_rpm, 1)?;
        validate::all_in_range("rotor_speed_rpm", &raw.rotor_speed_rpm, 10.0, 2000.0)?;
        Ok(Self {
            airspeed_m_s: raw.airspeed_m_s.clone(),
            rotor_speed_rad_s: raw
                .rotor_speed_rpm
                .iter()
                .map(|r| r * RAD_S_PER_RPM)
                .collect(),
        })
    }

    /// Reads a grid file.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ConfigError::Parse(format!("cannot read {}: {e}", path.display())))?;
        let raw: RawGrid = toml::from_str(&text).map_err(|e| ConfigError::Parse(e.to_string()))?;
        Self::from_raw(&raw)
    }

    /// The default grid for an aircraft: [`DEFAULT_AIRSPEEDS_M_S`] × the lowest and highest
    /// rotor speed of its governor schedule (one rotor speed if the schedule is constant).
    pub fn default_for(drivetrain: &Drivetrain) -> Self {
        let mut speeds: Vec<f64> = DEFAULT_AIRSPEEDS_M_S
            .iter()
            .map(|&v| drivetrain.reference_rad_s(v.abs()))
            .collect();
        speeds.sort_by(f64::total_cmp);
        let (lo, hi) = (speeds[0], speeds[speeds.len() - 1]);
        let rotor_speed_rad_s = if hi - lo > 1e-6 * hi {
            vec![lo, hi]
        } else {
            vec![hi]
        };
        Self {
            airspeed_m_s: DEFAULT_AIRSPEEDS_M_S.to_vec(),
            rotor_speed_rad_s,
        }
    }

    /// Every (V, Ω) point, airspeed outer.
    pub fn points(&self) -> Vec<(f64, f64)> {
        self.airspeed_m_s
            .iter()
            .flat_map(|&v| self.rotor_speed_rad_s.iter().map(move |&w| (v, w)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aircraft::Aircraft;

    #[test]
    fn default_grid_has_46_points_spanning_the_schedule() {
        let a = Aircraft::default_aircraft();
        let g = Grid::default_for(&a.drivetrain);
        assert_eq!(g.points().len(), 46);
        let rpm: Vec<f64> = g
            .rotor_speed_rad_s
            .iter()
            .map(|w| w / RAD_S_PER_RPM)
            .collect();
        assert!(
            (rpm[0] - 270.3).abs() < 0.01 && (rpm[1] - 318.0).abs() < 0.01,
            "{rpm:?}"
        );
        // A constant-speed helicopter gets one rotor speed.
        let lynx = Aircraft::builtin("lynx").unwrap();
        assert_eq!(
            Grid::default_for(&lynx.drivetrain).rotor_speed_rad_s.len(),
            1
        );
    }

    #[test]
    fn the_documented_example_is_valid_and_bad_grids_are_refused() {
        let raw: RawGrid =
            toml::from_str(&validate::toml_doc_example(include_str!("grid.rs"))).unwrap();
        assert_eq!(Grid::from_raw(&raw).unwrap().points().len(), 16);
        let bad = RawGrid {
            airspeed_m_s: vec![0.0, 0.0],
            rotor_speed_rpm: vec![318.0],
        };
        assert_eq!(
            Grid::from_raw(&bad).unwrap_err().key(),
            Some("airspeed_m_s[1]")
        );
        let bad = RawGrid {
            airspeed_m_s: vec![0.0, 10.0],
            rotor_speed_rpm: vec![f64::NAN],
        };
        assert!(
            Grid::from_raw(&bad)
                .unwrap_err()
                .key()
                .unwrap()
                .starts_with("rotor_speed_rpm")
        );
    }
}
