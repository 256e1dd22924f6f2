//! Failures as the aircraft's monitors see them, and what the autopilot does about each: one
//! policy for the MAVLink vehicle and the scenario runner alike.
//!
//! Detection ([`Monitor`]): the engines' control units and the propellers' shaft-speed sensors
//! report a flame-out, a lost engine or a stopped propeller within one control period (the
//! monitor reads the failure the plant was given, as such a unit reads its engine). A servo is
//! judged from outside, as a servo monitor does: a model of the healthy actuator (the aircraft
//! file's lag, rate and position limits) is driven by the same commands, and the servo counts
//! as failed once its measured position has stayed more than [`ACTUATOR_MISMATCH_DEG`] from
//! the model's for [`ACTUATOR_MISMATCH_S`]. So an actuator that jams where it is commanded to
//! stay goes unnoticed until the command moves, as on an aircraft.
//!
//! Response ([`response`]): a total power loss → autorotation (when enabled, else a landing
//! under what power is left, i.e. none); one engine out → a landing within the remaining
//! power; a lost propeller → a precautionary landing or return (a parameter); a failed
//! actuator → a precautionary landing, the SCAS flying on with the others.

use crate::gains::GainSchedule;
use crate::state::VehicleState;
use sim::actuators::Actuators;
use sim::controls::Controls;
use sim::drivetrain::Drivetrain;
use sim::failures::{ActuatorFault, EngineFailure, Failures};

/// Command–position difference beyond which a servo monitor counts (deg).
pub const ACTUATOR_MISMATCH_DEG: f64 = 1.0;
/// How long the difference must last (s).
pub const ACTUATOR_MISMATCH_S: f64 = 0.3;

/// A failure as reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailureKind {
    /// Total power loss.
    EnginesOut,
    /// One of two engines out.
    OneEngineOut,
    /// Propeller `index` (of the aircraft file's list) lost.
    PropellerLost(usize),
    /// Actuator `index` (in [`Controls::NAMES`] order) does not follow its command.
    ActuatorFailed(usize),
}

impl FailureKind {
    /// A one-line description naming the part (`propeller_names` from the aircraft file).
    pub fn describe(&self, propeller_names: &[String]) -> String {
        match self {
            Self::EnginesOut => "engine failure: total power loss".to_string(),
            Self::OneEngineOut => "engine failure: one engine out, half power".to_string(),
            Self::PropellerLost(i) => format!(
                "propeller {} lost",
                propeller_names.get(*i).map_or("?", String::as_str)
            ),
            Self::ActuatorFailed(i) => format!(
                "actuator {} not following its command",
                Controls::NAMES.get(*i).copied().unwrap_or("?")
            ),
        }
    }
}

/// What the SCAS re-allocated without actuator `lost` ([`Controls::NAMES`] order) can no
/// longer do, appended to the failure's description; `designed` says whether the gain file
/// had a schedule designed without it (else the nominal gains fly on without its row), and
/// `from_m_s` the lowest speed it flies at when it does not fly at every speed
/// ([`GainSchedule::reallocation_min_airspeed_m_s`]).
pub fn reallocation_note(lost: usize, designed: bool, from_m_s: Option<f64>) -> String {
    let what = match lost {
        Controls::A1 => {
            "no lateral cyclic: roll and lateral speed through the yaw controls' coupling only"
        }
        Controls::B1 => {
            "no longitudinal cyclic: pitch attitude by collective and propeller thrust only"
        }
        Controls::PD => {
            "no differential propeller pitch: yaw by the rudder only, which needs speed: a landing runs on"
        }
        Controls::THETA0 => {
            "no collective: height by pitch attitude and the wing only, no vertical landing"
        }
        Controls::PA => "no mean propeller pitch: speed by pitch attitude only",
        _ => "no rudder: yaw by differential propeller pitch only",
    };
    reallocated("it", designed, from_m_s, what)
}

/// "; SCAS re-allocated (which gains): what", the gains named for the actuator `without`.
fn reallocated(without: &str, designed: bool, from_m_s: Option<f64>, what: &str) -> String {
    let gains = if designed {
        match from_m_s {
            Some(v) => format!(
                "gains designed without {without}, flown from {v} m/s up: a landing runs on at it"
            ),
            None => format!("gains designed without {without}"),
        }
    } else {
        format!("no gains designed without {without}, the nominal ones without its row")
    };
    format!("; SCAS re-allocated ({gains}): {what}")
}

/// How the SCAS flies on after a propeller is lost, appended to the failure's description:
/// Pa and Pd then move the one propeller left, so the law sets Pa aside (at its trim) and
/// keeps that propeller's pitch for yaw, with the rudder; `designed` as for
/// [`reallocation_note`].
pub fn propeller_loss_note(designed: bool, from_m_s: Option<f64>) -> String {
    reallocated(
        Controls::NAMES[Controls::PA],
        designed,
        from_m_s,
        "the remaining propeller's pitch for yaw with the rudder, speed by pitch attitude only",
    )
}

/// The slowest airspeed (m/s, from hover up in 1 m/s steps to the schedule's top) at which
/// level flight is trimmable with control `held` ([`Controls::NAMES`] order) fixed at
/// `position_rad`: the held-control ranges of `gains` ([`crate::held_trim`]) at the governor's
/// reference rotor speed of `drivetrain`. Below it the other controls cannot balance the held
/// one, so a landing after that control jams or runs away runs on at it. `None` when the
/// hover itself is trimmable so (a vertical landing), or no speed of the grid is (nothing
/// better than a landing is known).
pub fn run_on_speed(
    gains: &GainSchedule,
    drivetrain: &Drivetrain,
    held: usize,
    position_rad: f64,
) -> Option<f64> {
    let top = gains.airspeed_m_s().last().copied().unwrap_or(0.0);
    let holds = |v: f64| {
        let range = gains.at(v, drivetrain.reference_rad_s(v)).held_range_rad;
        (range[(held, 0)]..=range[(held, 1)]).contains(&position_rad)
    };
    if holds(0.0) {
        return None;
    }
    (1..=top.floor() as usize)
        .map(|v| v as f64)
        .find(|&v| holds(v))
}

/// How far (rad) a held control must move before its run-on speed is looked up again: a
/// runaway travels to its limit, a jam stands still.
const HELD_MOVE_RAD: f64 = 1e-4;

/// After a control jams or runs away: the speed below which a landing runs on. The larger of
/// the run-on speed ([`run_on_speed`]) its position allows, followed as it moves, and the
/// lowest speed at which the schedule re-allocated without it flies
/// ([`GainSchedule::reallocation_min_airspeed_m_s`]). `default()` holds nothing.
#[derive(Debug, Clone, Default)]
pub struct HeldControl {
    /// The held control ([`Controls::NAMES`] order), the position last looked up (rad) and
    /// its run-on speed (m/s).
    held: Option<(usize, f64, Option<f64>)>,
    /// The re-allocated schedule's lowest airspeed (m/s).
    reallocation_floor_m_s: Option<f64>,
}

impl HeldControl {
    /// After control `lost` (index in [`Controls::NAMES`] order) is lost, with the gains
    /// flown from then on. Its position is held when nothing else stands in for it at low
    /// speed: A1, B1, θ0. A lost yaw control (Pd, δr) is not: the other's reserve decides
    /// there ([`YawReserve`]), since a gust needs yaw travel that a steady trim does not show
    /// (a Pd jam run on at the 21 m/s its held range admits, with the rudder near 10°,
    /// departed in yaw in light turbulence). Nor is Pa: the pitch attitude stands in for it
    /// down to the hover (at 28–29° nose-up for a Pa jammed at its 40 m/s pitch, beyond the
    /// held range's 20°); run on at the 22 m/s where 20° suffice, the landing touched down at
    /// 2.3–4.4 m/s on turbulence seeds 0–3 (the climb loop with the rotor unloaded), the
    /// vertical one at 0.2–1.0 m/s.
    pub fn after_loss(lost: usize, gains: &GainSchedule) -> Self {
        let held = (!matches!(lost, Controls::PD | Controls::DELTA_R | Controls::PA)).then_some((
            lost,
            f64::INFINITY,
            None,
        ));
        Self {
            held,
            reallocation_floor_m_s: gains.reallocation_min_airspeed_m_s(lost),
        }
    }

    /// The run-on speed (m/s) with the held control at its position in `positions`; `None`
    /// when neither the position nor a re-allocated schedule's lowest speed asks for one.
    pub fn run_on_speed(
        &mut self,
        gains: &GainSchedule,
        drivetrain: &Drivetrain,
        positions: &Controls,
    ) -> Option<f64> {
        let held = self.held.as_mut().and_then(|(lost, looked_up, speed)| {
            let p = positions.to_array()[*lost];
            // The first call compares with infinity: looked up.
            if (p - *looked_up).abs() >= HELD_MOVE_RAD {
                *looked_up = p;
                *speed = run_on_speed(gains, drivetrain, *lost, p);
            }
            *speed
        });
        held.into_iter()
            .chain(self.reallocation_floor_m_s)
            .reduce(f64::max)
    }
}

/// Fraction of the remaining yaw control's travel (from zero to its limit on that side)
/// beyond which a landing stops slowing down, when that control is the rudder or Pd and the
/// other one is lost: the rudder's authority falls with the airflow, so 60 % is kept for
/// gusts.
pub const YAW_RESERVE_FRACTION: f64 = 0.4;
/// The same after a propeller is lost, for Pd (which then moves the one propeller left):
/// that propeller's authority does not fall with speed as the rudder's does, but the rotor's
/// torque it must balance alone grows as the aircraft slows, so 20 % is kept.
pub const PROPELLER_YAW_RESERVE_FRACTION: f64 = 0.8;
/// Airspeed added to the one at which Pd's reserve is spent after a propeller is lost, for
/// the run-on (m/s). Near the 6–8 m/s at which it is spent the torque to balance grows so
/// steeply that the second's wait and the reference's own stop (a further 1–2 m/s) take Pd
/// to its limit: `prop_right_60` seed 5, spent at 6.2 m/s and held there, flew the run-on
/// with Pd at 25°, the heading 20–40° off and a 4.5–5 m/s sink against the 2 m/s asked
/// (touch-down 4.4 m/s); seed 0, spent at 8.2 m/s, held 2 m/s. With 2.2 m/s added, seeds
/// 0–15 touch down at 0.2–2.1 m/s vertical, 2.1–6.6 m/s over the ground in the 4.3 m/s
/// headwind (1.5 m/s: up to 2.05 and 7.2; 2.0 added to the airspeed where Pd first went
/// beyond 80 %: up to 1.8 and 7.8).
pub const PROPELLER_RUN_ON_MARGIN_M_S: f64 = 2.2;
/// How long the command must stay beyond that fraction (s): a gust's peak passes.
pub const YAW_RESERVE_TIME_S: f64 = 1.0;

/// The speed a run-on landing holds, as [`YawReserve::update`] chooses it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunOnSpeed {
    /// A ground speed (m/s, [`crate::guidance::Guidance::set_minimum_speed`]).
    Ground(f64),
    /// An airspeed along the track (m/s, [`crate::guidance::Guidance::set_minimum_airspeed`]).
    Air(f64),
}

/// After a failure that leaves one yaw control (Pd or δr lost: the other one; a propeller
/// lost: Pd, on the propeller left), watches that control's command: a deceleration spends its
/// travel. Once the command has stayed beyond the reserve's fraction of its travel for
/// [`YAW_RESERVE_TIME_S`], the aircraft is as slow as its yaw control allows with the reserve
/// a gust needs, and the caller holds a speed: a run-on landing. After a lost Pd or rudder,
/// the ground speed reached (seeds 0–15 of `jam_pd_40` and `jam_delta_r_40` pass with it;
/// held as an airspeed instead, the same speed moved two of `jam_pd_40`'s gusty touch-downs
/// onto their limits, 2.52–2.60 m/s and 25.2 m/s, with no seed the better for it). After a
/// lost propeller, the airspeed reached plus [`PROPELLER_RUN_ON_MARGIN_M_S`]: the torque the
/// one propeller balances follows the airflow, and the ground speed, in a headwind, is
/// 4–5 m/s less. `default()` watches nothing.
#[derive(Debug, Clone, Default)]
pub struct YawReserve {
    /// The control watched ([`Controls::NAMES`] order) and the fraction of its travel that
    /// may be spent.
    watched: Option<(usize, f64)>,
    /// Whether the failure was a lost propeller (the run-on by airspeed).
    propeller_lost: bool,
    over_s: f64,
}

impl YawReserve {
    /// The reserve after actuator `lost` ([`Controls::NAMES`] order) has failed: the other
    /// yaw control's, or none when `lost` is not a yaw control.
    pub fn after_actuator_loss(lost: usize) -> Self {
        let watched = match lost {
            Controls::PD => Some((Controls::DELTA_R, YAW_RESERVE_FRACTION)),
            Controls::DELTA_R => Some((Controls::PD, YAW_RESERVE_FRACTION)),
            _ => None,
        };
        Self {
            watched,
            ..Self::default()
        }
    }

    /// The reserve after a propeller is lost: Pd's, on the propeller left.
    pub fn after_propeller_loss() -> Self {
        Self {
            watched: Some((Controls::PD, PROPELLER_YAW_RESERVE_FRACTION)),
            propeller_lost: true,
            ..Self::default()
        }
    }

    /// One control period in `state`: the speed to hold when the watched yaw control's
    /// reserve is spent now (see [`YawReserve`]), `None` while it is not.
    pub fn update(
        &mut self,
        dt_s: f64,
        command: &Controls,
        actuators: &Actuators,
        state: &VehicleState,
    ) -> Option<RunOnSpeed> {
        let (control, fraction) = self.watched?;
        let c = command.to_array()[control];
        let ch = &actuators.channels[control];
        let travel = if c >= 0.0 { ch.max_rad } else { -ch.min_rad };
        if travel > 0.0 && c.abs() > fraction * travel {
            self.over_s += dt_s;
        } else {
            self.over_s = 0.0;
        }
        (self.over_s >= YAW_RESERVE_TIME_S).then(|| {
            if self.propeller_lost {
                RunOnSpeed::Air(state.schedule.airspeed_m_s + PROPELLER_RUN_ON_MARGIN_M_S)
            } else {
                RunOnSpeed::Ground(state.ground_speed_m_s())
            }
        })
    }
}

/// A failure, the simulated time it was detected, and its description naming the part.
#[derive(Debug, Clone, PartialEq)]
pub struct Detected {
    pub time_s: f64,
    pub kind: FailureKind,
    pub description: String,
}

/// The monitors (see the module docs).
#[derive(Debug, Clone)]
pub struct Monitor {
    actuators: Actuators,
    /// The healthy actuators' positions by the model (rad).
    model: Controls,
    reported: Vec<FailureKind>,
    /// How long each actuator has been off the model (s).
    mismatch_s: [f64; Controls::COUNT],
}

/// Euler sub-steps of the actuator model per control period (its lags are ≥ 0.05 s in the
/// built-in aircraft, the period 0.01 s).
const MODEL_SUBSTEPS: usize = 10;

impl Monitor {
    /// Monitors for an aircraft's actuators, standing at `positions`.
    pub fn new(actuators: Actuators, positions: Controls) -> Self {
        Self {
            actuators,
            model: positions,
            reported: Vec::new(),
            mismatch_s: [0.0; Controls::COUNT],
        }
    }

    /// One control period: the failures newly detected, given the failures done to the
    /// aircraft, the commands applied over the period and the actuators' positions at its end.
    pub fn update(
        &mut self,
        dt_s: f64,
        failures: &Failures,
        commands: &Controls,
        positions: &Controls,
    ) -> Vec<FailureKind> {
        let mut seen = Vec::new();
        match failures.engine {
            EngineFailure::None => {}
            EngineFailure::Total => seen.push(FailureKind::EnginesOut),
            EngineFailure::OneEngineOut => seen.push(FailureKind::OneEngineOut),
        }
        for i in 0..u8::BITS as usize {
            if failures.propeller_lost(i) {
                seen.push(FailureKind::PropellerLost(i));
            }
        }
        let h = dt_s / MODEL_SUBSTEPS as f64;
        let healthy = [ActuatorFault::None; Controls::COUNT];
        for _ in 0..MODEL_SUBSTEPS {
            let rate = self.actuators.derivative(&self.model, commands, &healthy);
            let (m, r) = (self.model.to_array(), rate.to_array());
            self.model = Controls::from_array(std::array::from_fn(|i| m[i] + h * r[i]));
        }
        let (m, p) = (self.model.to_array(), positions.to_array());
        for i in 0..Controls::COUNT {
            let off = (m[i] - p[i]).abs() > ACTUATOR_MISMATCH_DEG.to_radians();
            self.mismatch_s[i] = if off { self.mismatch_s[i] + dt_s } else { 0.0 };
            if self.mismatch_s[i] >= ACTUATOR_MISMATCH_S - 1e-9 {
                seen.push(FailureKind::ActuatorFailed(i));
            }
        }
        seen.retain(|k| !self.reported.contains(k));
        self.reported.extend_from_slice(&seen);
        seen
    }
}

/// What the autopilot does about a failure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Response {
    Autorotate,
    Land,
    ReturnToLaunch,
}

/// The response to `kind`: `autorotation` is `AROT_ENABLE`, `return_on_propeller_loss` the
/// choice of RTL over LAND after a lost propeller.
pub fn response(kind: FailureKind, autorotation: bool, return_on_propeller_loss: bool) -> Response {
    match kind {
        FailureKind::EnginesOut if autorotation => Response::Autorotate,
        FailureKind::PropellerLost(_) if return_on_propeller_loss => Response::ReturnToLaunch,
        _ => Response::Land,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Level flight north at `airspeed_m_s` in still air, 100 m up.
    fn level_north(airspeed_m_s: f64) -> VehicleState {
        VehicleState {
            time_s: 0.0,
            pos_ned_m: nalgebra::Vector3::new(0.0, 0.0, -100.0),
            vel_ned_m_s: nalgebra::Vector3::new(airspeed_m_s, 0.0, 0.0),
            air_vel_body_m_s: nalgebra::Vector3::new(airspeed_m_s, 0.0, 0.0),
            ned_from_body: nalgebra::UnitQuaternion::identity(),
            omega_body_rad_s: nalgebra::Vector3::zeros(),
            schedule: sim::plant::Schedule {
                airspeed_m_s,
                rotor_speed_rad_s: 30.0,
            },
            power_fraction: 0.5,
            height_agl_m: 100.0,
            on_ground: false,
            controls: Controls::default(),
        }
    }

    fn monitor() -> Monitor {
        Monitor::new(
            sim::aircraft::Aircraft::default_aircraft().actuators,
            Controls::default(),
        )
    }

    #[test]
    fn engines_and_propellers_are_reported_once_at_once() {
        let mut m = monitor();
        let f = Failures {
            engine: EngineFailure::Total,
            lost_propellers: 0b01,
            ..Failures::NONE
        };
        let c = Controls::default();
        assert_eq!(
            m.update(0.01, &f, &c, &c),
            vec![FailureKind::EnginesOut, FailureKind::PropellerLost(0)]
        );
        assert!(m.update(0.01, &f, &c, &c).is_empty());
    }

    /// The servo monitor against the plant's own actuators: a healthy Pa following a 2° step
    /// is never reported; a jammed one is, 0.3 s after the model has left it by 1°, and not
    /// while it is commanded where it is stuck.
    #[test]
    fn a_jam_is_seen_only_when_the_command_moves_away_for_long_enough() {
        let actuators = sim::aircraft::Aircraft::default_aircraft().actuators;
        let fly = |fault: ActuatorFault, step_at: usize| {
            let mut m = Monitor::new(actuators, Controls::default());
            let mut f = Failures::NONE;
            f.actuators[Controls::PA] = fault;
            let mut position = Controls::default();
            for k in 0..200 {
                let command = Controls {
                    pa_rad: if k >= step_at { 2f64.to_radians() } else { 0.0 },
                    ..Controls::default()
                };
                // The plant's actuator, integrated finely.
                for _ in 0..100 {
                    let r = actuators.derivative(&position, &command, &f.actuators);
                    position.pa_rad += 1e-4 * r.pa_rad;
                }
                if !m.update(0.01, &f, &command, &position).is_empty() {
                    return Some(k);
                }
            }
            None
        };
        assert_eq!(fly(ActuatorFault::None, 50), None);
        assert_eq!(fly(ActuatorFault::Jammed, 500), None);
        let k = fly(ActuatorFault::Jammed, 50).expect("detected");
        // Pa's model needs about 0.05 s (lag 0.1 s, 2° step) to be 1° away, then 0.3 s.
        assert!((80..=90).contains(&k), "after {k} periods");
    }

    /// Pd lost: the rudder's command beyond 40 % of its travel (25° in the aircraft file: 10°)
    /// for a second spends the reserve; a shorter excursion or one within 10° does not; with
    /// no yaw control lost nothing is watched.
    #[test]
    fn the_yaw_reserve_is_spent_only_by_a_lasting_large_command() {
        let actuators = sim::aircraft::Aircraft::default_aircraft().actuators;
        let rudder = |deg: f64| Controls {
            delta_r_rad: deg.to_radians(),
            ..Controls::default()
        };
        let state = level_north(20.0);
        let run = |mut r: YawReserve, command: Controls, periods: usize| {
            (0..periods).any(|_| r.update(0.01, &command, &actuators, &state).is_some())
        };
        let pd_lost = || YawReserve::after_actuator_loss(Controls::PD);
        assert_eq!(
            actuators.channels[Controls::DELTA_R].max_rad,
            25f64.to_radians()
        );
        assert!(run(pd_lost(), rudder(10.5), 101));
        assert!(run(pd_lost(), rudder(-10.5), 101));
        assert!(!run(pd_lost(), rudder(10.5), 99));
        assert!(!run(pd_lost(), rudder(9.5), 1000));
        assert!(!run(YawReserve::default(), rudder(20.0), 1000));
        assert!(!run(
            YawReserve::after_actuator_loss(Controls::PA),
            rudder(20.0),
            1000
        ));
        // After a propeller loss Pd is watched, with 20 % of its travel kept: 80 % of 25° is
        // 20°; the rudder is not watched.
        let pd = |deg: f64| Controls {
            pd_rad: deg.to_radians(),
            ..Controls::default()
        };
        assert_eq!(actuators.channels[Controls::PD].max_rad, 25f64.to_radians());
        assert!(run(YawReserve::after_propeller_loss(), pd(20.5), 101));
        assert!(run(YawReserve::after_propeller_loss(), pd(-20.5), 101));
        assert!(!run(YawReserve::after_propeller_loss(), pd(19.5), 1000));
        assert!(!run(YawReserve::after_propeller_loss(), rudder(25.0), 1000));
    }

    /// Spent, the reserve asks for the ground speed reached after a lost yaw control, and
    /// for the airspeed reached plus the margin after a lost propeller.
    #[test]
    fn a_spent_reserve_holds_the_ground_speed_or_after_a_propeller_the_airspeed_and_margin() {
        let actuators = sim::aircraft::Aircraft::default_aircraft().actuators;
        let mut state = level_north(20.0);
        state.vel_ned_m_s.x = 16.0;
        let spent = |mut r: YawReserve, command: Controls| {
            (0..101)
                .filter_map(|_| r.update(0.01, &command, &actuators, &state))
                .next_back()
        };
        let full = Controls {
            pd_rad: 24f64.to_radians(),
            delta_r_rad: 24f64.to_radians(),
            ..Controls::default()
        };
        assert_eq!(
            spent(YawReserve::after_actuator_loss(Controls::PD), full),
            Some(RunOnSpeed::Ground(16.0))
        );
        assert_eq!(
            spent(YawReserve::after_propeller_loss(), full),
            Some(RunOnSpeed::Air(20.0 + PROPELLER_RUN_ON_MARGIN_M_S))
        );
    }

    /// The synthetic schedule, whose held ranges are [trim − 0.05, trim + 0.1] with the trim
    /// 0.01·V − 0.002·Ω + 0.001·i (rad; V in m/s, Ω in rad/s, i the control's index) between
    /// nodes at V = −10, 0, 30, 68 m/s and Ω = 25, 30 rad/s: B1 (i = 1) held at p is
    /// trimmable from V = 100·(p − 0.1 − 0.001 + 0.002·Ω) on, at the governor's reference Ω
    /// (clamped to the grid's 30 rad/s when above it).
    #[test]
    fn a_held_control_runs_on_at_the_slowest_speed_whose_range_holds_it() {
        let gains = crate::gains::tests::synthetic();
        let aircraft = sim::aircraft::Aircraft::default_aircraft();
        let d = &aircraft.drivetrain;
        let omega = |v: f64| d.reference_rad_s(v).clamp(25.0, 30.0);
        assert!([0.0, 25.0, 26.0].iter().all(|&v| omega(v) == 30.0));
        let slowest = |p: f64| 100.0 * (p - 0.1 - 0.001 + 0.002 * 30.0);
        // p = 0.3: trimmable from 25.9 m/s on, so at 26 m/s (1 m/s steps).
        assert!((slowest(0.3) - 25.9).abs() < 1e-9);
        assert_eq!(run_on_speed(&gains, d, Controls::B1, 0.3), Some(26.0));
        // Within the hover's range [-0.109, 0.041]: no run-on; beyond the top's: none either.
        assert_eq!(run_on_speed(&gains, d, Controls::B1, 0.04), None);
        assert_eq!(run_on_speed(&gains, d, Controls::B1, -0.1), None);
        assert_eq!(run_on_speed(&gains, d, Controls::B1, 0.8), None);
        // Another control's range: θ0 (i = 3) at 0.3 from 25.7 m/s on, at 0.29 from 24.7.
        assert_eq!(run_on_speed(&gains, d, Controls::THETA0, 0.3), Some(26.0));
        assert_eq!(run_on_speed(&gains, d, Controls::THETA0, 0.29), Some(25.0));
    }

    /// A run-away B1 is followed as it moves (the synthetic schedule of the test above); a
    /// lost Pd, δr or Pa holds nothing; a re-allocated schedule's lowest speed is a floor.
    #[test]
    fn a_held_control_is_followed_as_it_runs_away() {
        let gains = crate::gains::tests::synthetic();
        let aircraft = sim::aircraft::Aircraft::default_aircraft();
        let d = &aircraft.drivetrain;
        let at = |b1: f64| Controls {
            b1_rad: b1,
            ..Controls::default()
        };
        let mut held = HeldControl::after_loss(Controls::B1, &gains);
        assert_eq!(held.run_on_speed(&gains, d, &at(0.04)), None);
        assert_eq!(held.run_on_speed(&gains, d, &at(0.3)), Some(26.0));
        assert_eq!(held.run_on_speed(&gains, d, &at(0.29)), Some(25.0));
        // Other controls do not matter.
        let mut moved = at(0.29);
        moved.theta0_rad = 0.5;
        assert_eq!(held.run_on_speed(&gains, d, &moved), Some(25.0));
        for lost in [Controls::PD, Controls::DELTA_R, Controls::PA] {
            let mut h = HeldControl::after_loss(lost, &gains);
            let far = Controls::from_array([0.3; 6]);
            assert_eq!(h.run_on_speed(&gains, d, &far), None, "{lost}");
        }
        assert_eq!(
            HeldControl::default().run_on_speed(&gains, d, &at(0.3)),
            None
        );
        // A schedule re-allocated without B1 from 30 m/s up: the larger of the two, also for
        // a lost Pa (whose position is not held) with such a schedule.
        let floor = |lost: &str| {
            crate::gains::tests::with_reallocation(gains.clone(), lost, 0.25, Some(30.0))
        };
        let b1 = floor("b1");
        let mut held = HeldControl::after_loss(Controls::B1, &b1);
        assert_eq!(held.run_on_speed(&b1, d, &at(0.3)), Some(30.0));
        let mut held = HeldControl::after_loss(Controls::B1, &b1);
        assert_eq!(held.run_on_speed(&b1, d, &at(0.36)), Some(32.0));
        let pa = floor("pa");
        let mut held = HeldControl::after_loss(Controls::PA, &pa);
        assert_eq!(held.run_on_speed(&pa, d, &at(0.3)), Some(30.0));
    }
    #[test]
    fn responses() {
        assert_eq!(
            response(FailureKind::EnginesOut, true, false),
            Response::Autorotate
        );
        assert_eq!(
            response(FailureKind::EnginesOut, false, false),
            Response::Land
        );
        assert_eq!(
            response(FailureKind::OneEngineOut, true, true),
            Response::Land
        );
        assert_eq!(
            response(FailureKind::PropellerLost(1), true, true),
            Response::ReturnToLaunch
        );
        assert_eq!(
            response(FailureKind::ActuatorFailed(3), true, true),
            Response::Land
        );
    }
}
