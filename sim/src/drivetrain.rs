//! Rotor speed, engine and governor: the drivetrain that all rotors and propellers are geared
//! to.
//!
//! The rotor speed Ω (main-rotor shaft) is a state of the plant, with the engine torque QE and
//! the integral of the governor's speed error. With everything referred to the main-rotor shaft
//! (Padfield, *Helicopter Flight Dynamics*, ch. 3, "engine/rotor-speed governor"):
//!
//! - speed error e = Ωref − Ω, Ωref from the airspeed schedule;
//! - governor command QC = sat[0, Pmax/Ω](kff·Qload/η + Kp·e + Ki·∫e): a proportional-integral
//!   governor with a load feed-forward (the collective anticipator), limited by the engine's
//!   maximum power;
//! - first-order engine response τe·Q̇E = QC − QE;
//! - shaft dynamics J·Ω̇ = η·QE − Qload, η the transmission efficiency and Qload the
//!   aerodynamic torque of the main rotor plus Σ gear_ratio·(propeller torque);
//! - ∫e stops integrating while the command is saturated in the direction the error would drive
//!   it (anti-windup), and is held within ±(integral limit)/Ki.
//!
//! With Ki = 0 and kff = 0 the governor is Padfield's proportional droop law, whose steady droop
//! is Qload/(η·K3) with K3 = Kp.
//!
//! The rotor-speed schedule is piecewise linear in airspeed and clamped (held at its end values)
//! outside its breakpoints.

use crate::table::Table1;
use crate::validate::{self, ConfigError};
use serde::Deserialize;

/// Rotor speed below which the power limit uses this speed, so that a stopped rotor does not
/// give an infinite torque limit (rad/s).
pub const POWER_LIMIT_SPEED_MIN_RAD_S: f64 = 1.0;

/// Radians per second in one revolution per minute.
pub const RAD_S_PER_RPM: f64 = std::f64::consts::PI / 30.0;

/// The `[drivetrain]` section of the aircraft file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDrivetrain {
    /// Polar inertia of everything that turns, referred to the main-rotor shaft (kg m²).
    pub polar_inertia_kg_m2: f64,
    pub engine_lag_s: f64,
    pub power_max_kw: f64,
    /// Engine torque needed = load torque / efficiency.
    pub transmission_efficiency: f64,
    pub governor_kp_n_m_s_per_rad: f64,
    pub governor_ki_n_m_per_rad: f64,
    /// Fraction of the load torque fed forward (0…1).
    pub governor_feedforward: f64,
    pub governor_integral_limit_n_m: f64,
    pub schedule_airspeed_m_s: Vec<f64>,
    pub schedule_rotor_speed_rpm: Vec<f64>,
}

/// A validated drivetrain.
#[derive(Debug, Clone, PartialEq)]
pub struct Drivetrain {
    inertia_kg_m2: f64,
    engine_lag_s: f64,
    power_max_w: f64,
    efficiency: f64,
    kp_n_m_s_per_rad: f64,
    ki_n_m_per_rad: f64,
    feedforward: f64,
    /// Limit on the integral state ∫e (rad): integral limit / Ki (0 when Ki = 0).
    integral_limit_rad: f64,
    schedule: Table1,
}

/// The drivetrain states (or their time derivatives).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DrivetrainState {
    /// Main-rotor speed Ω (rad/s).
    pub rotor_speed_rad_s: f64,
    /// Engine torque QE, at the main-rotor shaft before transmission losses (N m).
    pub engine_torque_n_m: f64,
    /// ∫(Ωref − Ω) dt (rad).
    pub governor_integral_rad: f64,
}

impl DrivetrainState {
    pub const LEN: usize = 3;

    pub fn to_array(&self) -> [f64; 3] {
        [
            self.rotor_speed_rad_s,
            self.engine_torque_n_m,
            self.governor_integral_rad,
        ]
    }

    pub fn from_array(a: [f64; 3]) -> Self {
        Self {
            rotor_speed_rad_s: a[0],
            engine_torque_n_m: a[1],
            governor_integral_rad: a[2],
        }
    }
}

/// Values the derivative computes on the way, for logging and the pilot's gauges.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrivetrainOutput {
    /// The governor's torque command after saturation (N m).
    pub commanded_torque_n_m: f64,
    /// QE·Ω (W).
    pub engine_power_w: f64,
    /// The command is at the power limit.
    pub power_limited: bool,
}

impl Drivetrain {
    /// Validates a raw section; `section` is its path in the file (`drivetrain`).
    pub fn from_raw(section: &str, raw: &RawDrivetrain) -> Result<Self, ConfigError> {
        let k = |n: &str| validate::key(section, n);
        let inertia_kg_m2 =
            validate::positive(&k("polar_inertia_kg_m2"), raw.polar_inertia_kg_m2, 1e7)?;
        let engine_lag_s = validate::in_range(&k("engine_lag_s"), raw.engine_lag_s, 1e-3, 30.0)?;
        let power_max_w = validate::positive(&k("power_max_kw"), raw.power_max_kw, 1e5)? * 1e3;
        let efficiency = validate::in_range(
            &k("transmission_efficiency"),
            raw.transmission_efficiency,
            0.8,
            1.0,
        )?;
        let kp = validate::in_range(
            &k("governor_kp_n_m_s_per_rad"),
            raw.governor_kp_n_m_s_per_rad,
            0.0,
            1e9,
        )?;
        let ki = validate::in_range(
            &k("governor_ki_n_m_per_rad"),
            raw.governor_ki_n_m_per_rad,
            0.0,
            1e10,
        )?;
        let feedforward = validate::in_range(
            &k("governor_feedforward"),
            raw.governor_feedforward,
            0.0,
            1.0,
        )?;
        let integral_limit = validate::in_range(
            &k("governor_integral_limit_n_m"),
            raw.governor_integral_limit_n_m,
            0.0,
            1e9,
        )?;
        let speed_key = k("schedule_airspeed_m_s");
        validate::breakpoints(&speed_key, &raw.schedule_airspeed_m_s, 1)?;
        validate::all_in_range(&speed_key, &raw.schedule_airspeed_m_s, 0.0, 500.0)?;
        let rpm_key = k("schedule_rotor_speed_rpm");
        if raw.schedule_rotor_speed_rpm.len() != raw.schedule_airspeed_m_s.len() {
            return Err(ConfigError::invalid(
                rpm_key,
                format!(
                    "{} values for {} airspeeds",
                    raw.schedule_rotor_speed_rpm.len(),
                    raw.schedule_airspeed_m_s.len()
                ),
            ));
        }
        for (i, &rpm) in raw.schedule_rotor_speed_rpm.iter().enumerate() {
            validate::positive(&format!("{rpm_key}[{i}]"), rpm, 1e5)?;
        }
        // A single breakpoint is a constant schedule.
        let (mut x, mut y): (Vec<f64>, Vec<f64>) = (
            raw.schedule_airspeed_m_s.clone(),
            raw.schedule_rotor_speed_rpm
                .iter()
                .map(|r| r * RAD_S_PER_RPM)
                .collect(),
        );
        if x.len() == 1 {
            x.push(x[0] + 1.0);
            y.push(y[0]);
        }
        let schedule = Table1::new(&k("schedule"), x, y)?;
        Ok(Self {
            inertia_kg_m2,
            engine_lag_s,
            power_max_w,
            efficiency,
            kp_n_m_s_per_rad: kp,
            ki_n_m_per_rad: ki,
            feedforward,
            integral_limit_rad: if ki > 0.0 { integral_limit / ki } else { 0.0 },
            schedule,
        })
    }

    /// Polar inertia referred to the main-rotor shaft (kg m²).
    pub fn inertia_kg_m2(&self) -> f64 {
        self.inertia_kg_m2
    }

    /// Maximum engine power (W).
    pub fn power_max_w(&self) -> f64 {
        self.power_max_w
    }

    /// Transmission efficiency η.
    pub fn efficiency(&self) -> f64 {
        self.efficiency
    }

    /// The scheduled rotor speed at this airspeed (rad/s), held at the end values outside the
    /// schedule's breakpoints.
    pub fn reference_rad_s(&self, airspeed_m_s: f64) -> f64 {
        self.schedule.at(airspeed_m_s)
    }

    /// Time derivatives of the states (a pure function of its arguments), for the governor
    /// reference `reference_rad_s`, the aerodynamic load torque at the main-rotor shaft and
    /// the fraction of the maximum power the engines can give (1 healthy, 0.5 one engine out,
    /// 0 total power loss: see [`crate::failures::EngineFailure`]).
    pub fn derivative(
        &self,
        s: &DrivetrainState,
        reference_rad_s: f64,
        load_torque_n_m: f64,
        power_fraction: f64,
    ) -> (DrivetrainState, DrivetrainOutput) {
        let omega = s.rotor_speed_rad_s;
        let error = reference_rad_s - omega;
        let limit = self.integral_limit_rad;
        let integral = s.governor_integral_rad.clamp(-limit, limit);
        let torque_max = power_fraction * self.power_max_w / omega.max(POWER_LIMIT_SPEED_MIN_RAD_S);
        let unsaturated = self.feedforward * load_torque_n_m / self.efficiency
            + self.kp_n_m_s_per_rad * error
            + self.ki_n_m_per_rad * integral;
        let commanded = unsaturated.clamp(0.0, torque_max);
        let power_limited = unsaturated >= torque_max;
        let hold = (power_limited && error > 0.0)
            || (unsaturated < 0.0 && error < 0.0)
            || (s.governor_integral_rad >= limit && error > 0.0)
            || (s.governor_integral_rad <= -limit && error < 0.0);
        let d = DrivetrainState {
            rotor_speed_rad_s: (self.efficiency * s.engine_torque_n_m - load_torque_n_m)
                / self.inertia_kg_m2,
            engine_torque_n_m: (commanded - s.engine_torque_n_m) / self.engine_lag_s,
            governor_integral_rad: if hold { 0.0 } else { error },
        };
        (
            d,
            DrivetrainOutput {
                commanded_torque_n_m: commanded,
                engine_power_w: s.engine_torque_n_m * omega,
                power_limited,
            },
        )
    }

    /// The state at which the derivative is zero at `rotor_speed_rad_s` with the reference equal
    /// to it (no speed error) and the given load: QE = Qload/η and Ki·∫e supplying what the
    /// feed-forward does not. With Ki = 0 and kff < 1, or beyond the integral or power limit,
    /// no such state exists; the integral is then 0 (or at its limit) and QE still balances
    /// the load, so only the engine-torque derivative is non-zero.
    pub fn trimmed_state(&self, rotor_speed_rad_s: f64, load_torque_n_m: f64) -> DrivetrainState {
        let engine = load_torque_n_m / self.efficiency;
        let integral = if self.ki_n_m_per_rad > 0.0 {
            ((1.0 - self.feedforward) * engine / self.ki_n_m_per_rad)
                .clamp(-self.integral_limit_rad, self.integral_limit_rad)
        } else {
            0.0
        };
        DrivetrainState {
            rotor_speed_rad_s,
            engine_torque_n_m: engine,
            governor_integral_rad: integral,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const OMEGA: f64 = 33.3;

    const X3: &str = r#"
        polar_inertia_kg_m2 = 4000.0
        engine_lag_s = 0.1
        power_max_kw = 3386.0
        transmission_efficiency = 0.97
        governor_kp_n_m_s_per_rad = 65000.0
        governor_ki_n_m_per_rad = 100000.0
        governor_feedforward = 0.5
        governor_integral_limit_n_m = 200000.0
        schedule_airspeed_m_s = [0.0, 30.0, 68.0]
        schedule_rotor_speed_rpm = [318.0, 318.0, 270.3]
    "#;

    fn raw() -> RawDrivetrain {
        toml::from_str(X3).unwrap()
    }

    fn dt(raw: &RawDrivetrain) -> Drivetrain {
        Drivetrain::from_raw("drivetrain", raw).unwrap()
    }

    /// RK4 over `time_s` with a load that may depend on rotor speed, engines healthy.
    fn run(
        d: &Drivetrain,
        s: DrivetrainState,
        reference: f64,
        load: &dyn Fn(f64) -> f64,
        time_s: f64,
        each: impl FnMut(&DrivetrainState, &DrivetrainOutput),
    ) -> DrivetrainState {
        run_at(d, s, reference, load, time_s, 1.0, each)
    }

    /// As [`run`], with a fraction of the maximum power available.
    fn run_at(
        d: &Drivetrain,
        mut s: DrivetrainState,
        reference: f64,
        load: &dyn Fn(f64) -> f64,
        time_s: f64,
        power_fraction: f64,
        mut each: impl FnMut(&DrivetrainState, &DrivetrainOutput),
    ) -> DrivetrainState {
        let h = 1e-3;
        let n = (time_s / h).round() as usize;
        let f = |s: &DrivetrainState| {
            let (ds, _) = d.derivative(s, reference, load(s.rotor_speed_rad_s), power_fraction);
            ds.to_array()
        };
        for _ in 0..n {
            let x = s.to_array();
            let add = |k: &[f64; 3], c: f64| {
                DrivetrainState::from_array([x[0] + c * k[0], x[1] + c * k[1], x[2] + c * k[2]])
            };
            let k1 = f(&s);
            let k2 = f(&add(&k1, h / 2.0));
            let k3 = f(&add(&k2, h / 2.0));
            let k4 = f(&add(&k3, h));
            s = DrivetrainState::from_array(std::array::from_fn(|i| {
                x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            }));
            let (_, out) = d.derivative(&s, reference, load(s.rotor_speed_rad_s), power_fraction);
            each(&s, &out);
        }
        s
    }

    #[test]
    fn engine_lag_reaches_63_percent_at_time_constant() {
        let mut r = raw();
        r.governor_kp_n_m_s_per_rad = 0.0;
        r.governor_ki_n_m_per_rad = 0.0;
        r.governor_feedforward = 1.0;
        let d = dt(&r);
        let load = 50_000.0;
        let s0 = DrivetrainState {
            rotor_speed_rad_s: OMEGA,
            ..Default::default()
        };
        let (_, out) = d.derivative(&s0, OMEGA, load, 1.0);
        assert_relative_eq!(out.commanded_torque_n_m, load / 0.97, max_relative = 1e-12);
        let s = run(&d, s0, OMEGA, &|_| load, 0.1, |_, _| {});
        let fraction = s.engine_torque_n_m / out.commanded_torque_n_m;
        assert_relative_eq!(fraction, 1.0 - (-1.0f64).exp(), max_relative = 1e-3);
    }

    #[test]
    fn governor_recovers_speed_after_load_step() {
        let d = dt(&raw());
        let (q0, q1) = (40_000.0, 80_000.0);
        let s0 = d.trimmed_state(OMEGA, q0);
        let mut min_speed = OMEGA;
        let s = run(&d, s0, OMEGA, &|_| q1, 10.0, |s, _| {
            min_speed = min_speed.min(s.rotor_speed_rad_s)
        });
        assert!(min_speed < 0.995 * OMEGA, "droops first: {min_speed}");
        assert!(((s.rotor_speed_rad_s - OMEGA) / OMEGA).abs() < 1e-3);
        // The integral supplies the part of the torque that the feed-forward does not.
        assert_relative_eq!(
            100_000.0 * s.governor_integral_rad,
            0.5 * q1 / 0.97,
            max_relative = 0.01
        );
        assert_relative_eq!(s.engine_torque_n_m, q1 / 0.97, max_relative = 0.01);
    }

    #[test]
    fn power_limit_caps_engine_power_and_speed_droops() {
        let d = dt(&raw());
        let p_max = 3_386_000.0;
        // Aerodynamic load ∝ Ω² needing 1.2 Pmax at the reference speed.
        let c = 1.2 * p_max * 0.97 / OMEGA.powi(3);
        let load = move |w: f64| c * w * w;
        let s0 = d.trimmed_state(OMEGA, 0.8 * load(OMEGA));
        let mut limited = false;
        let s = run(&d, s0, OMEGA, &load, 20.0, |s, out| {
            assert!(
                out.engine_power_w <= p_max * (1.0 + 1e-9),
                "{}",
                out.engine_power_w
            );
            assert!(s.engine_torque_n_m * s.rotor_speed_rad_s <= p_max * (1.0 + 1e-9));
            limited |= out.power_limited;
        });
        assert!(limited);
        // Steady state: η Pmax = load(Ω)·Ω.
        let expected = (0.97 * p_max / c).cbrt();
        assert_relative_eq!(s.rotor_speed_rad_s, expected, max_relative = 1e-3);
        assert!(s.rotor_speed_rad_s < 0.95 * OMEGA);
        // Anti-windup: the integral did not run away while the speed error persisted.
        assert!(s.governor_integral_rad <= 200_000.0 / 100_000.0 + 1e-12);
    }

    /// Total power loss: the governor's command is capped at zero, so the engine torque decays
    /// as QE0·e^(−t/τe) and the rotor, still loaded by Q, decelerates as
    /// Ω(t) = Ω0 + (η·QE0·τe·(1 − e^(−t/τe)) − Q·t)/J.
    #[test]
    fn total_power_loss_spools_the_engine_down_and_the_rotor_slows() {
        let d = dt(&raw());
        let load = 50_000.0;
        let s0 = d.trimmed_state(OMEGA, load);
        let (tau, j, eta) = (d.engine_lag_s, d.inertia_kg_m2, d.efficiency);
        let q0 = s0.engine_torque_n_m;
        let t = 0.3;
        let s = run_at(&d, s0, OMEGA, &|_| load, t, 0.0, |_, out| {
            assert_eq!(out.commanded_torque_n_m, 0.0)
        });
        assert_relative_eq!(
            s.engine_torque_n_m,
            q0 * (-t / tau).exp(),
            max_relative = 1e-6
        );
        let omega = OMEGA + (eta * q0 * tau * (1.0 - (-t / tau).exp()) - load * t) / j;
        assert_relative_eq!(s.rotor_speed_rad_s, omega, max_relative = 1e-9);
    }

    /// One engine out: the power limit is half, and under a load that needs more the rotor
    /// settles where η·Pmax/2 = load(Ω)·Ω.
    #[test]
    fn one_engine_out_halves_the_power_limit() {
        let d = dt(&raw());
        let p_max = 3_386_000.0;
        let c = 0.8 * p_max * 0.97 / OMEGA.powi(3);
        let load = move |w: f64| c * w * w;
        let s0 = d.trimmed_state(OMEGA, load(OMEGA));
        let s = run_at(&d, s0, OMEGA, &load, 20.0, 0.5, |s, _| {
            assert!(s.engine_torque_n_m * s.rotor_speed_rad_s <= 0.8 * p_max * (1.0 + 1e-9));
        });
        let expected = (0.97 * 0.5 * p_max / c).cbrt();
        assert_relative_eq!(s.rotor_speed_rad_s, expected, max_relative = 1e-3);
        assert_relative_eq!(
            s.engine_torque_n_m * s.rotor_speed_rad_s,
            0.5 * p_max,
            max_relative = 1e-3
        );
    }

    #[test]
    fn proportional_governor_droop_law() {
        let mut r = raw();
        r.governor_ki_n_m_per_rad = 0.0;
        r.governor_feedforward = 0.0;
        // Lynx K3.
        r.governor_kp_n_m_s_per_rad = 6.5e4;
        let d = dt(&r);
        let load = 60_000.0;
        let s0 = DrivetrainState {
            rotor_speed_rad_s: OMEGA,
            ..Default::default()
        };
        let s = run(&d, s0, OMEGA, &|_| load, 5.0, |_, _| {});
        assert_relative_eq!(
            OMEGA - s.rotor_speed_rad_s,
            load / (0.97 * 6.5e4),
            max_relative = 1e-4
        );
        assert_eq!(s.governor_integral_rad, 0.0);
    }

    #[test]
    fn trimmed_state_has_zero_derivative() {
        let d = dt(&raw());
        for load in [0.0, 25_000.0, 70_000.0] {
            let s = d.trimmed_state(OMEGA, load);
            let (ds, out) = d.derivative(&s, OMEGA, load, 1.0);
            assert!(!out.power_limited);
            for v in ds.to_array() {
                assert!(v.abs() < 1e-9, "{ds:?}");
            }
        }
    }

    #[test]
    fn rotor_speed_schedule() {
        let d = dt(&raw());
        let nominal = 318.0 * RAD_S_PER_RPM;
        assert_relative_eq!(nominal, OMEGA, max_relative = 2e-3);
        assert_relative_eq!(d.reference_rad_s(10.0), nominal, max_relative = 1e-12);
        assert_relative_eq!(d.reference_rad_s(30.0), nominal, max_relative = 1e-12);
        assert_relative_eq!(
            d.reference_rad_s(68.0),
            0.85 * nominal,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            d.reference_rad_s(49.0),
            0.925 * nominal,
            max_relative = 1e-12
        );
        // Held outside the breakpoints.
        assert_relative_eq!(
            d.reference_rad_s(90.0),
            0.85 * nominal,
            max_relative = 1e-12
        );
        assert_relative_eq!(d.reference_rad_s(-5.0), nominal, max_relative = 1e-12);
    }

    #[test]
    fn bad_values_are_refused_with_their_key() {
        let check = |edit: &dyn Fn(&mut RawDrivetrain), key: &str| {
            let mut r = raw();
            edit(&mut r);
            let e = Drivetrain::from_raw("drivetrain", &r).unwrap_err();
            assert_eq!(e.key(), Some(key), "{e}");
        };
        check(
            &|r| r.polar_inertia_kg_m2 = -1.0,
            "drivetrain.polar_inertia_kg_m2",
        );
        check(
            &|r| r.transmission_efficiency = 1.05,
            "drivetrain.transmission_efficiency",
        );
        check(
            &|r| r.schedule_airspeed_m_s = vec![0.0, 30.0, 30.0],
            "drivetrain.schedule_airspeed_m_s[2]",
        );
        check(
            &|r| r.schedule_rotor_speed_rpm = vec![318.0, 318.0],
            "drivetrain.schedule_rotor_speed_rpm",
        );
        check(&|r| r.engine_lag_s = f64::NAN, "drivetrain.engine_lag_s");
        let e = Drivetrain::from_raw(
            "drivetrain",
            &RawDrivetrain {
                transmission_efficiency: 1.05,
                ..raw()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("0.8 to 1"), "{e}");
        assert!(toml::from_str::<RawDrivetrain>(&format!("{X3}\npower_max_hp = 1.0")).is_err());
    }
}
