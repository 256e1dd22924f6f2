//! `--rotor-speed-rpm`: validated and converted to rad/s.

use anyhow::{Result, bail};
use sim::drivetrain::RAD_S_PER_RPM;

/// The rotor speed (rad/s) of `--rotor-speed-rpm`, or `None` for the aircraft's schedule.
pub fn parse(rpm: Option<f64>) -> Result<Option<f64>> {
    match rpm {
        Some(r) if r.is_finite() && (10.0..=2000.0).contains(&r) => Ok(Some(r * RAD_S_PER_RPM)),
        Some(r) => bail!("--rotor-speed-rpm = {r} is out of range: allowed 10 to 2000"),
        None => Ok(None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converts_and_refuses_out_of_range() {
        assert!((parse(Some(318.0)).unwrap().unwrap() - 33.30).abs() < 0.01);
        assert_eq!(parse(None).unwrap(), None);
        for bad in [f64::NAN, 0.0, 5000.0] {
            assert!(
                parse(Some(bad))
                    .unwrap_err()
                    .to_string()
                    .contains("--rotor-speed-rpm")
            );
        }
    }
}
