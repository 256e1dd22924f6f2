//! Failures injected into the plant: the engines, a propeller, one actuator. They reach the
//! plant through [`crate::plant::Environment::failures`], so the plant stays a pure function
//! of its state, its commands and what is done to it.
//!
//! What each failure means physically:
//!
//! - **Engine** ([`EngineFailure`]). `Total`: no power is available; the governor's torque
//!   command is capped at zero, so the engine torque decays with the engine lag (the spool-down
//!   of a turboshaft that has flamed out) and the rotor is driven by the air alone (the
//!   freewheel unit: the engine never brakes the rotor, as before). `OneEngineOut`: the
//!   aircraft's twin engines lose one, the power limit is halved and the governor carries on
//!   within it.
//! - **Propeller lost** ([`Failures::lost_propellers`], one bit per entry of the aircraft
//!   file's `[[propeller]]` list, which holds a conventional helicopter's tail rotor too): the
//!   propeller is disconnected from the drive and stopped. Its blades stay in the air at their
//!   pitch, so it makes the drag (and side force) of a stopped propeller, computed by the same
//!   blade elements at zero rotation; it no longer loads the drivetrain and has no spin, so no
//!   gyroscopic moment. (A stopped propeller's blades sit at fixed azimuths; the element loads
//!   are still averaged over the azimuth stations, an estimate.)
//! - **Actuator** ([`ActuatorFault`], one per control in [`crate::controls::Controls::NAMES`]
//!   order). `Jammed`: the actuator stays where it is, whatever it is commanded. `Runaway`:
//!   it moves at its rate limit to one of its position limits and stays there.

use crate::controls::Controls;

/// The state of the engines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EngineFailure {
    /// Both engines run.
    #[default]
    None,
    /// Total power loss.
    Total,
    /// One of two engines out: half the power available.
    OneEngineOut,
}

impl EngineFailure {
    /// Fraction of the aircraft's maximum power the engines can still give (1).
    pub fn power_fraction(self) -> f64 {
        match self {
            Self::None => 1.0,
            Self::Total => 0.0,
            Self::OneEngineOut => 0.5,
        }
    }
}

/// The failure of one actuator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ActuatorFault {
    /// Follows its command.
    #[default]
    None,
    /// Holds its present position.
    Jammed,
    /// Runs at its rate limit to its upper (`toward_max`) or lower position limit.
    Runaway { toward_max: bool },
}

/// Every failure the plant can be given; [`Failures::NONE`] (the default) is a healthy aircraft.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Failures {
    pub engine: EngineFailure,
    /// Bit i set: propeller i of the aircraft file is lost.
    pub lost_propellers: u8,
    /// One fault per control, in [`Controls::NAMES`] order.
    pub actuators: [ActuatorFault; Controls::COUNT],
}

impl Failures {
    /// A healthy aircraft.
    pub const NONE: Self = Self {
        engine: EngineFailure::None,
        lost_propellers: 0,
        actuators: [ActuatorFault::None; Controls::COUNT],
    };

    /// Whether propeller `index` (of the aircraft file's list) is lost.
    pub fn propeller_lost(&self, index: usize) -> bool {
        index < u8::BITS as usize && self.lost_propellers & (1 << index) != 0
    }

    /// These failures and `more` besides: `more`'s engine state and actuator faults where it
    /// has them, the lost propellers of both.
    pub fn with(self, more: Failures) -> Failures {
        Failures {
            engine: match more.engine {
                EngineFailure::None => self.engine,
                e => e,
            },
            lost_propellers: self.lost_propellers | more.lost_propellers,
            actuators: std::array::from_fn(|i| match more.actuators[i] {
                ActuatorFault::None => self.actuators[i],
                a => a,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_fractions_and_lost_propeller_bits() {
        assert_eq!(EngineFailure::None.power_fraction(), 1.0);
        assert_eq!(EngineFailure::Total.power_fraction(), 0.0);
        assert_eq!(EngineFailure::OneEngineOut.power_fraction(), 0.5);
        let f = Failures {
            lost_propellers: 0b10,
            ..Failures::NONE
        };
        assert!(!f.propeller_lost(0) && f.propeller_lost(1) && !f.propeller_lost(9));
        assert_eq!(Failures::default(), Failures::NONE);
        // Adding failures keeps the earlier ones.
        let mut jam = Failures::NONE;
        jam.actuators[4] = ActuatorFault::Jammed;
        let both = f.with(jam).with(Failures {
            engine: EngineFailure::Total,
            lost_propellers: 0b01,
            ..Failures::NONE
        });
        assert_eq!(both.lost_propellers, 0b11);
        assert_eq!(both.engine, EngineFailure::Total);
        assert_eq!(both.actuators[4], ActuatorFault::Jammed);
    }
}
