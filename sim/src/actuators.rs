//! First-order actuators, with position and rate limits, between the control commands and the
//! control angles the plant sees.
//!
//! Each channel is a first-order lag ẋ = (u − x)/τ on the command u clamped to the position
//! limits, with the rate clamped to ±ṙ_max: ẋ = clamp((clamp(u, min, max) − x)/τ, −ṙ_max, ṙ_max).
//! This is the usual low-order actuator model of flight-control design and simulation (Stevens,
//! Lewis & Johnson, *Aircraft Control and Simulation*, 3rd ed., on actuator models). Because
//! the target is inside the limits, a position at or past a limit is never driven further out.
//!
//! The lag is integrated by the plant's integrator as part of the state. With RK4 the
//! lag is stable for dt/τ below about 2.78, i.e. τ ≥ 0.72 ms at a 2 ms step; the smallest
//! accepted τ (1 ms) is inside that bound.
//!
//! File form: a table `[actuators]` with one sub-table per control, named as in
//! [`Controls::NAMES`] (`[actuators.a1]` … `[actuators.delta_r]`), all six required, each with
//! `time_constant_s`, `min_deg`, `max_deg` and `rate_limit_deg_s`.

use crate::controls::Controls;
use crate::failures::ActuatorFault;
use crate::validate::{self, ConfigError};
use serde::Deserialize;

/// Accepted time constants (s).
const TIME_CONSTANT_RANGE_S: (f64, f64) = (0.001, 1.0);
/// Accepted position limits (deg, each of min and max).
const POSITION_LIMIT_DEG: f64 = 90.0;
/// Accepted rate limits (deg/s).
const RATE_LIMIT_RANGE_DEG_S: (f64, f64) = (1.0, 1000.0);

/// One actuator as written in the file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawActuator {
    pub time_constant_s: f64,
    pub min_deg: f64,
    pub max_deg: f64,
    pub rate_limit_deg_s: f64,
}

/// The `[actuators]` table: one actuator per control.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawActuators {
    pub a1: RawActuator,
    pub b1: RawActuator,
    pub pd: RawActuator,
    pub theta0: RawActuator,
    pub pa: RawActuator,
    pub delta_r: RawActuator,
}

/// One actuator channel in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorParams {
    /// First-order time constant τ (s).
    pub time_constant_s: f64,
    /// Lower position limit (rad).
    pub min_rad: f64,
    /// Upper position limit (rad).
    pub max_rad: f64,
    /// Rate limit, both directions (rad/s).
    pub rate_limit_rad_s: f64,
}

impl ActuatorParams {
    /// Validates one raw actuator; `section` is its path (`actuators.theta0`).
    pub fn from_raw(section: &str, raw: &RawActuator) -> Result<Self, ConfigError> {
        let k = |n: &str| validate::key(section, n);
        let (tau_lo, tau_hi) = TIME_CONSTANT_RANGE_S;
        let time_constant_s =
            validate::in_range(&k("time_constant_s"), raw.time_constant_s, tau_lo, tau_hi)?;
        let min_deg = validate::in_range(
            &k("min_deg"),
            raw.min_deg,
            -POSITION_LIMIT_DEG,
            POSITION_LIMIT_DEG,
        )?;
        let max_deg = validate::in_range(
            &k("max_deg"),
            raw.max_deg,
            -POSITION_LIMIT_DEG,
            POSITION_LIMIT_DEG,
        )?;
        if max_deg <= min_deg {
            return Err(ConfigError::OutOfRange {
                key: k("max_deg"),
                value: max_deg,
                allowed: format!(
                    "greater than min_deg = {min_deg} and at most {POSITION_LIMIT_DEG}"
                ),
            });
        }
        let (rate_lo, rate_hi) = RATE_LIMIT_RANGE_DEG_S;
        let rate_deg_s = validate::in_range(
            &k("rate_limit_deg_s"),
            raw.rate_limit_deg_s,
            rate_lo,
            rate_hi,
        )?;
        Ok(Self {
            time_constant_s,
            min_rad: min_deg.to_radians(),
            max_rad: max_deg.to_radians(),
            rate_limit_rad_s: rate_deg_s.to_radians(),
        })
    }
}

/// The six actuators, in [`Controls::NAMES`] order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuators {
    pub channels: [ActuatorParams; 6],
}

impl Actuators {
    /// Validates the `[actuators]` table; `section` is its path (`actuators`).
    pub fn from_raw(section: &str, raw: &RawActuators) -> Result<Self, ConfigError> {
        let channel =
            |i: usize, r| ActuatorParams::from_raw(&validate::key(section, Controls::NAMES[i]), r);
        Ok(Self {
            channels: [
                channel(0, &raw.a1)?,
                channel(1, &raw.b1)?,
                channel(2, &raw.pd)?,
                channel(3, &raw.theta0)?,
                channel(4, &raw.pa)?,
                channel(5, &raw.delta_r)?,
            ],
        })
    }

    /// The command clamped to each channel's position limits.
    pub fn clamp_command(&self, command: &Controls) -> Controls {
        let mut c = command.to_array();
        for (v, p) in c.iter_mut().zip(&self.channels) {
            *v = v.clamp(p.min_rad, p.max_rad);
        }
        Controls::from_array(c)
    }

    /// Rates of the actuator positions (rad/s) for the current `position` and `command`, with
    /// each channel's fault (see [`crate::failures`]): a jammed actuator does not move, a
    /// runaway one is driven to its limit whatever it is commanded (the same lag toward the
    /// limit, so at its rate limit until within rate·τ of it).
    ///
    /// A NaN command gives a NaN rate: check [`Controls::is_finite`] on commands from outside.
    pub fn derivative(
        &self,
        position: &Controls,
        command: &Controls,
        faults: &[ActuatorFault; Controls::COUNT],
    ) -> Controls {
        let target = self.clamp_command(command).to_array();
        let x = position.to_array();
        let mut rate = [0.0; 6];
        for (i, p) in self.channels.iter().enumerate() {
            let goal = match faults[i] {
                ActuatorFault::None => target[i],
                ActuatorFault::Jammed => x[i],
                ActuatorFault::Runaway { toward_max: true } => p.max_rad,
                ActuatorFault::Runaway { toward_max: false } => p.min_rad,
            };
            rate[i] =
                ((goal - x[i]) / p.time_constant_s).clamp(-p.rate_limit_rad_s, p.rate_limit_rad_s);
        }
        Controls::from_array(rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const FILE: &str = r#"
        [actuators.a1]
        time_constant_s = 0.05
        min_deg = -10.0
        max_deg = 10.0
        rate_limit_deg_s = 40.0
        [actuators.b1]
        time_constant_s = 0.05
        min_deg = -12.0
        max_deg = 12.0
        rate_limit_deg_s = 40.0
        [actuators.pd]
        time_constant_s = 0.1
        min_deg = -15.0
        max_deg = 15.0
        rate_limit_deg_s = 30.0
        [actuators.theta0]
        time_constant_s = 0.05
        min_deg = 0.0
        max_deg = 20.0
        rate_limit_deg_s = 30.0
        [actuators.pa]
        time_constant_s = 0.1
        min_deg = -5.0
        max_deg = 40.0
        rate_limit_deg_s = 30.0
        [actuators.delta_r]
        time_constant_s = 0.05
        min_deg = -25.0
        max_deg = 25.0
        rate_limit_deg_s = 60.0
    "#;

    #[derive(Deserialize)]
    struct File {
        actuators: RawActuators,
    }

    fn raw() -> RawActuators {
        toml::from_str::<File>(FILE).unwrap().actuators
    }

    fn actuators() -> Actuators {
        Actuators::from_raw("actuators", &raw()).unwrap()
    }

    const HEALTHY: [ActuatorFault; 6] = [ActuatorFault::None; 6];

    /// Integrates the actuators with RK4 for `t_s` at `dt_s`, holding `command`.
    fn run(a: &Actuators, start: Controls, command: Controls, t_s: f64, dt_s: f64) -> Controls {
        run_with(a, start, command, t_s, dt_s, &HEALTHY)
    }

    /// As [`run`], with faults.
    fn run_with(
        a: &Actuators,
        start: Controls,
        command: Controls,
        t_s: f64,
        dt_s: f64,
        faults: &[ActuatorFault; 6],
    ) -> Controls {
        let add = |x: &Controls, d: &Controls, h: f64| {
            let (x, d) = (x.to_array(), d.to_array());
            Controls::from_array(std::array::from_fn(|i| x[i] + h * d[i]))
        };
        let mut x = start;
        for _ in 0..(t_s / dt_s).round() as usize {
            let k1 = a.derivative(&x, &command, faults);
            let k2 = a.derivative(&add(&x, &k1, dt_s / 2.0), &command, faults);
            let k3 = a.derivative(&add(&x, &k2, dt_s / 2.0), &command, faults);
            let k4 = a.derivative(&add(&x, &k3, dt_s), &command, faults);
            let sum: [f64; 6] = std::array::from_fn(|i| {
                k1.to_array()[i]
                    + 2.0 * k2.to_array()[i]
                    + 2.0 * k3.to_array()[i]
                    + k4.to_array()[i]
            });
            x = add(&x, &Controls::from_array(sum), dt_s / 6.0);
        }
        x
    }

    #[test]
    fn file_values_are_converted_to_radians_in_names_order() {
        let a = actuators();
        assert_relative_eq!(a.channels[Controls::THETA0].max_rad, 20f64.to_radians());
        assert_relative_eq!(a.channels[Controls::PA].min_rad, (-5f64).to_radians());
        assert_relative_eq!(
            a.channels[Controls::DELTA_R].rate_limit_rad_s,
            60f64.to_radians()
        );
        assert_relative_eq!(a.channels[Controls::PD].time_constant_s, 0.1);
    }

    #[test]
    fn small_step_reaches_63_percent_at_one_time_constant() {
        let a = actuators();
        // 1° on θ0 (τ = 0.05 s): the rate 1°/τ = 20°/s stays below the 30°/s limit.
        let step = 1f64.to_radians();
        let cmd = Controls {
            theta0_rad: step,
            ..Controls::default()
        };
        let x = run(&a, Controls::default(), cmd, 0.05, 0.002);
        assert_relative_eq!(
            x.theta0_rad / step,
            1.0 - (-1f64).exp(),
            max_relative = 1e-4
        );
        // The other channels have no command and stay put.
        assert_eq!(x.a1_rad, 0.0);
    }

    #[test]
    fn large_step_is_rate_limited() {
        let a = actuators();
        let cmd = Controls {
            delta_r_rad: 20f64.to_radians(),
            ..Controls::default()
        };
        let rate = a.derivative(&Controls::default(), &cmd, &HEALTHY);
        assert_relative_eq!(rate.delta_r_rad, 60f64.to_radians());
        // After 0.1 s at 60°/s the rudder is at 6° (far from the 20° target, so still limited).
        let x = run(&a, Controls::default(), cmd, 0.1, 0.002);
        assert_relative_eq!(x.delta_r_rad, 6f64.to_radians(), max_relative = 1e-9);
    }

    #[test]
    fn position_limits_hold() {
        let a = actuators();
        let cmd = Controls {
            b1_rad: 50f64.to_radians(),
            theta0_rad: -10f64.to_radians(),
            ..Controls::default()
        };
        let clamped = a.clamp_command(&cmd);
        assert_relative_eq!(clamped.b1_rad, 12f64.to_radians());
        assert_eq!(clamped.theta0_rad, 0.0);
        let x = run(&a, Controls::default(), cmd, 3.0, 0.002);
        assert!(x.b1_rad <= 12f64.to_radians() && x.b1_rad > 11.99f64.to_radians());
        assert!(x.theta0_rad >= 0.0);
        // A position already past its limit is driven back, never further out.
        let past = Controls {
            b1_rad: 13f64.to_radians(),
            ..Controls::default()
        };
        assert!(a.derivative(&past, &cmd, &HEALTHY).b1_rad < 0.0);
    }

    /// A jammed Pa stays at 10° under any command; a runaway rudder reaches its 25° limit at
    /// its 60°/s rate (from 0° in 25/60 s plus the lag's last part) against a command of −20°,
    /// and one running the other way reaches −25°; the healthy channels still follow.
    #[test]
    fn jammed_and_runaway_actuators() {
        let a = actuators();
        let start = Controls {
            pa_rad: 10f64.to_radians(),
            ..Controls::default()
        };
        let cmd = Controls {
            pa_rad: 30f64.to_radians(),
            delta_r_rad: -20f64.to_radians(),
            a1_rad: 2f64.to_radians(),
            ..Controls::default()
        };
        let mut faults = HEALTHY;
        faults[4] = ActuatorFault::Jammed;
        faults[5] = ActuatorFault::Runaway { toward_max: true };
        let x = run_with(&a, start, cmd, 0.2, 0.002, &faults);
        assert_eq!(x.pa_rad, 10f64.to_radians());
        // Rate-limited all the way so far: 0.2 s at 60°/s.
        assert_relative_eq!(x.delta_r_rad, 12f64.to_radians(), max_relative = 1e-9);
        let x = run_with(&a, x, cmd, 1.0, 0.002, &faults);
        assert_eq!(x.pa_rad, 10f64.to_radians());
        assert_relative_eq!(x.delta_r_rad, 25f64.to_radians(), max_relative = 1e-6);
        assert_relative_eq!(x.a1_rad, 2f64.to_radians(), max_relative = 1e-6);
        faults[5] = ActuatorFault::Runaway { toward_max: false };
        let x = run_with(&a, Controls::default(), cmd, 2.0, 0.002, &faults);
        assert_relative_eq!(x.delta_r_rad, -25f64.to_radians(), max_relative = 1e-6);
    }

    #[test]
    fn bad_values_are_refused_naming_the_key() {
        let mut r = raw();
        r.theta0.min_deg = -95.0;
        let e = Actuators::from_raw("actuators", &r).unwrap_err();
        assert_eq!(e.key(), Some("actuators.theta0.min_deg"));
        assert!(e.to_string().contains("-95"), "{e}");

        let mut r = raw();
        r.pa.max_deg = -10.0;
        let e = Actuators::from_raw("actuators", &r).unwrap_err();
        assert_eq!(e.key(), Some("actuators.pa.max_deg"));

        let mut r = raw();
        r.a1.time_constant_s = 0.0;
        let e = Actuators::from_raw("actuators", &r).unwrap_err();
        assert_eq!(e.key(), Some("actuators.a1.time_constant_s"));

        let mut r = raw();
        r.delta_r.rate_limit_deg_s = f64::NAN;
        let e = Actuators::from_raw("actuators", &r).unwrap_err();
        assert_eq!(e.key(), Some("actuators.delta_r.rate_limit_deg_s"));
    }

    #[test]
    fn a_missing_channel_or_unknown_key_is_a_parse_error() {
        let missing = FILE.replace("[actuators.pd]", "[actuators.pdx]");
        assert!(toml::from_str::<File>(&missing).is_err());
        let unknown = FILE.replace(
            "rate_limit_deg_s = 60.0",
            "rate_limit_deg_s = 60.0\ngain = 1",
        );
        assert!(toml::from_str::<File>(&unknown).is_err());
    }
}
