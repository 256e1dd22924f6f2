//! What the vehicle drives: a simulated aircraft with its autopilot, advanced in fixed steps of
//! simulation time. The root package's flight runner (`compound_sitl::flight::Flight`)
//! implements it over the nonlinear or the LPV plant; the vehicle protocol and the SITL loop
//! are written against this trait only.

use autopilot::failsafe::Detected;
use autopilot::goal::{Goal, GuidanceStatus};
use autopilot::state::VehicleState;
use nalgebra::Vector3;
use sim::failures::Failures;

/// A tuning knob of the flight (SCAS, guidance, simulation) exposed as a parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Tunable {
    /// Parameter name, at most 16 characters (MAVLink's param_id).
    pub name: String,
    pub value: f64,
    pub min: f64,
    pub max: f64,
    /// Written to the state directory when set (the failure injections are not, unless the
    /// user asks: `SIM_FAIL_SAVE`).
    pub persist: bool,
}

/// A simulated aircraft flown by its autopilot.
pub trait FlightSystem {
    /// Length of one [`FlightSystem::step`] in simulation time (s).
    fn period_s(&self) -> f64;
    /// Advances the simulation by one period.
    fn step(&mut self);
    /// The current state.
    fn state(&self) -> VehicleState;
    /// Replaces the guidance goal.
    fn set_goal(&mut self, goal: Goal);
    /// The current goal.
    fn goal(&self) -> Goal;
    /// Guidance status after the last step.
    fn status(&self) -> GuidanceStatus;
    /// Steady wind, NED velocity of the air mass (m/s).
    fn set_wind(&mut self, wind_ned_m_s: Vector3<f64>);
    /// A plant fault (a non-finite or diverging state) seen since the start, naming the
    /// offending quantity; the flight stops advancing once one is seen.
    fn fault(&self) -> Option<String>;
    /// The flight's tunable parameters with their ranges.
    fn tunables(&self) -> Vec<Tunable>;
    /// Sets one tunable; refuses an unknown name or a value outside its range (the value is
    /// then unchanged).
    fn set_tunable(&mut self, name: &str, value: f64) -> Result<(), String>;
    /// The failures done to the aircraft now.
    fn failures(&self) -> Failures;
    /// Replaces the failures done to the aircraft; refused, nothing changed, when the plant
    /// cannot fly them (saying why).
    fn set_failures(&mut self, failures: Failures) -> Result<(), String>;
    /// The failures the aircraft's monitors have reported since the start, in order.
    fn detected_failures(&self) -> &[Detected];
}
