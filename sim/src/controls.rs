//! The six pilot/autopilot controls of the compound helicopter, as physical angles.
//!
//! The set is that of the compound-helicopter model the project implements: main-rotor lateral
//! and longitudinal cyclic A1, B1 and collective θ0 (the swashplate controls as defined in
//! Padfield, *Helicopter Flight Dynamics*, ch. 3), differential and mean pitch Pd and Pa of the
//! two propellers (differential pitch gives yaw, mean pitch thrust), and the rudder δr. No
//! formula lives here. The order of [`Controls::NAMES`] is used everywhere: arrays, files, logs.
//!
//! All angles are in radians; a positive value is the positive physical angle of the control
//! (the sign conventions are those of the components that consume each control).

use serde::{Deserialize, Serialize};

/// One value per control, in radians.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Controls {
    /// A1, lateral cyclic pitch of the main rotor (rad).
    pub a1_rad: f64,
    /// B1, longitudinal cyclic pitch of the main rotor (rad).
    pub b1_rad: f64,
    /// Pd, differential pitch of the two propellers (rad).
    pub pd_rad: f64,
    /// θ0, main-rotor collective pitch (rad).
    pub theta0_rad: f64,
    /// Pa, mean (collective) pitch of the two propellers (rad).
    pub pa_rad: f64,
    /// δr, rudder deflection (rad).
    pub delta_r_rad: f64,
}

impl Controls {
    /// Number of controls.
    pub const COUNT: usize = 6;
    /// Control names, in the order of [`Controls::to_array`].
    pub const NAMES: [&str; 6] = ["a1", "b1", "pd", "theta0", "pa", "delta_r"];
    /// Each control's index in [`Controls::NAMES`] order (arrays, actuator channels).
    pub const A1: usize = 0;
    pub const B1: usize = 1;
    pub const PD: usize = 2;
    pub const THETA0: usize = 3;
    pub const PA: usize = 4;
    pub const DELTA_R: usize = 5;

    /// The controls as an array in [`Controls::NAMES`] order.
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.a1_rad,
            self.b1_rad,
            self.pd_rad,
            self.theta0_rad,
            self.pa_rad,
            self.delta_r_rad,
        ]
    }

    /// The controls from an array in [`Controls::NAMES`] order.
    pub fn from_array(a: [f64; 6]) -> Self {
        Self {
            a1_rad: a[0],
            b1_rad: a[1],
            pd_rad: a[2],
            theta0_rad: a[3],
            pa_rad: a[4],
            delta_r_rad: a[5],
        }
    }

    /// The controls from the first six entries of `s`, in [`Controls::NAMES`] order (panics
    /// when it has fewer).
    pub fn from_slice(s: &[f64]) -> Self {
        let mut a = [0.0; Self::COUNT];
        a.copy_from_slice(&s[..Self::COUNT]);
        Self::from_array(a)
    }

    /// Whether every control is a finite number.
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_round_trip_keeps_the_names_order() {
        let c = Controls {
            a1_rad: 1.0,
            b1_rad: 2.0,
            pd_rad: 3.0,
            theta0_rad: 4.0,
            pa_rad: 5.0,
            delta_r_rad: 6.0,
        };
        assert_eq!(c.to_array(), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(Controls::from_array(c.to_array()), c);
        assert_eq!(Controls::NAMES.len(), Controls::COUNT);
        assert_eq!(Controls::NAMES[3], "theta0");
    }

    #[test]
    fn non_finite_values_are_detected() {
        assert!(Controls::default().is_finite());
        let mut a = [0.0; 6];
        a[5] = f64::NAN;
        assert!(!Controls::from_array(a).is_finite());
        a[5] = 0.0;
        a[0] = f64::INFINITY;
        assert!(!Controls::from_array(a).is_finite());
    }
}
