//! AUTO mode: runs a [`Mission`] item by item, turning each into a guidance [`Goal`] and
//! reporting progress as [`ExecutorEvent`]s (`MISSION_ITEM_REACHED`, `MISSION_CURRENT`, home and
//! speed changes, landing). Semantics follow ArduCopter:
//!
//! - Item 0 is home and is never flown; starting from 0 starts from 1.
//! - `NAV_TAKEOFF`: [`Goal::Takeoff`] to z above home (relative frames) or z − home altitude
//!   (`GLOBAL`); done when guidance reports the goal reached.
//! - `NAV_WAYPOINT`: [`Goal::GoTo`] at the cruise speed (the caller's, or the last
//!   `DO_CHANGE_SPEED`). It stops there (exit speed 0) when it holds (p1 > 0), when the next
//!   navigation item is not a waypoint with a position, or when it is the last; otherwise it
//!   passes through at the speed that lets the turn onto the next leg be flown inside the
//!   acceptance circle at the bank guidance flies (its `GD_BANK_MAX`, 25° by default:
//!   a = g·tan 25° ≈ 4.6 m/s²): a turn of angle θ
//!   on a circle of radius r tangent to both legs starts r·tan(θ/2) before the corner, so
//!   v = √(a·D / tan(θ/2)) with D the acceptance radius. The acceptance radius is p2 when
//!   given; otherwise 2 m for a stop and, passing through, one second of cruise (2…100 m),
//!   never more than half of either leg. Reached when within it (3-D distance) or when guidance
//!   says so; `Reached` is reported on arrival, the hold (p1 s) follows.
//! - `NAV_LOITER_TIME` (p1 s) and `NAV_LOITER_UNLIM`: fly to the position (stopping) and hold
//!   there for the time, or until the current item is changed. `NAV_DELAY`: hold where the
//!   aircraft is for p1 s.
//! - `NAV_LAND`: fly at the current altitude to the position, if one is given, then
//!   [`Goal::Land`] at that position (not where its acceptance circle was entered); when
//!   guidance reports `landed`: `Reached` and `LandedDisarm`, and
//!   execution pauses (at the next item) until started again.
//! - `NAV_RETURN_TO_LAUNCH`: fly home at the current height above home (at least
//!   [`RTL_MIN_HEIGHT_M`]), then land as `NAV_LAND`.
//! - `DO_CHANGE_SPEED`: `SpeedChanged(p2)`, used by the following legs. `DO_JUMP`: jump to item
//!   p1, p2 times (the section between runs p2 + 1 times); an exhausted jump resets its count,
//!   so nested loops repeat in full each time round the outer one. `DO_SET_HOME`: `SetHome`
//!   with the current position (p1 = 1) or the item's. These complete at once.
//!
//! Positions: latitude and longitude 0, 0 mean "here" (the horizontal position when the item
//! starts) and an altitude of 0 (other than for a take-off) means the current altitude, as
//! ArduPilot reads them. A yaw (p4) is held once a waypoint or loiter is reached; NaN or 0
//! means none (planners write 0 for "unset"; give 360 for north). `autocontinue` is not used.
//! Every completed item is reported as `Reached`; `CurrentChanged` is reported once per update
//! when the item being flown has changed. Time is simulation time (`VehicleState::time_s`);
//! the same inputs give the same outputs.

use crate::geo::{GeoOrigin, Geodetic};
use crate::plan::Mission;
use crate::step::{Altitude, MissionStep, Place};
use crate::wire::AltitudeRef;
use autopilot::goal::{Goal, GuidanceStatus};
use autopilot::state::VehicleState;
use nalgebra::Vector3;
use sim::rigid_body::STANDARD_GRAVITY_M_S2;
use std::collections::BTreeMap;

/// Lowest height above home a return to launch flies at (m).
pub const RTL_MIN_HEIGHT_M: f64 = 15.0;
/// Acceptance radius of a waypoint the aircraft stops at, when the item gives none (m).
pub const STOP_RADIUS_M: f64 = 2.0;
/// Below this exit speed (m/s) a waypoint is flown as a stop.
const MIN_PASS_SPEED_M_S: f64 = 0.5;
/// Items completed at once (DO items, jumps) processed in one update at most; the rest wait
/// for the next update, so a loop of DO items alone cannot stall the control period.
const MAX_ITEMS_PER_UPDATE: usize = 64;

/// Progress reported by [`Executor::update`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ExecutorEvent {
    /// Item `seq` was completed (`MISSION_ITEM_REACHED`).
    Reached(u16),
    /// The item being flown is now `seq` (`MISSION_CURRENT`).
    CurrentChanged(u16),
    /// `DO_SET_HOME`: the new home.
    SetHome(Geodetic),
    /// `DO_CHANGE_SPEED`: the new cruise speed (m/s).
    SpeedChanged(f64),
    /// The last item was completed; execution has stopped.
    Finished,
    /// A landing item touched down: the vehicle may disarm.
    LandedDisarm,
}

/// What the current item is doing.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Not running.
    Stopped,
    /// Item `current` is to be started.
    Begin,
    /// Climbing to the take-off height.
    Takeoff,
    /// Flying to (or holding at) a point, NED (m).
    Fly {
        target_ned_m: Vector3<f64>,
        radius_m: f64,
        /// Time to stay once there (s); `None` for ever.
        dwell_s: Option<f64>,
        /// Heading to hold once there (rad).
        heading_rad: Option<f64>,
        /// `Reached` on arrival (waypoints) rather than when the dwell is over.
        report_on_arrival: bool,
        /// Land once there (`NAV_LAND` with a position, `NAV_RETURN_TO_LAUNCH`).
        then_land: bool,
        /// Simulation time of arrival (s).
        arrived_at_s: Option<f64>,
    },
    /// Descending to touch-down.
    Landing,
}

/// Whether an update continues with the next item or waits for the next period.
enum Step {
    Continue,
    Wait,
}

/// Why an item cannot be made current.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SetCurrentError {
    /// The mission has home only (`count` items).
    Empty { count: u16, seq: u16 },
    /// `seq` is not in 1..`count`.
    NoSuchItem { count: u16, seq: u16 },
}

impl std::fmt::Display for SetCurrentError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Self::Empty { count, seq } => write!(
                f,
                "mission has {count} item(s) and nothing to fly; cannot set item {seq} current"
            ),
            Self::NoSuchItem { count, seq } => write!(
                f,
                "item {seq} does not exist; the current item must be 1..{}",
                count - 1
            ),
        }
    }
}

impl std::error::Error for SetCurrentError {}

/// The AUTO-mode mission executor (see the module documentation).
#[derive(Debug, Clone)]
pub struct Executor {
    current: u16,
    /// The current item last reported by `CurrentChanged`.
    reported: Option<u16>,
    phase: Phase,
    /// Jumps still to make, per `DO_JUMP` item seq, once it has been met.
    jumps_left: BTreeMap<u16, u16>,
    /// Cruise speed set by `DO_CHANGE_SPEED` (m/s), overriding the caller's.
    speed_m_s: Option<f64>,
    /// Home, when set by `DO_SET_HOME` or [`Executor::set_home`]; otherwise the origin.
    home: Option<Geodetic>,
    /// Simulation time the last goal was issued (s): guidance's status is trusted only after.
    goal_since_s: f64,
}

impl Default for Executor {
    fn default() -> Self {
        Self::new()
    }
}

impl Executor {
    /// A stopped executor at item 0.
    pub fn new() -> Self {
        Self {
            current: 0,
            reported: None,
            phase: Phase::Stopped,
            jumps_left: BTreeMap::new(),
            speed_m_s: None,
            home: None,
            goal_since_s: f64::NEG_INFINITY,
        }
    }

    /// Back to the state of [`Executor::new`] (e.g. after a new mission was stored), keeping
    /// the home.
    pub fn reset(&mut self) {
        *self = Self {
            home: self.home,
            ..Self::new()
        };
    }

    /// Starts (or restarts) the mission at `from_seq` (`MISSION_START`, switching to AUTO);
    /// 0 starts at 1, since item 0 is home. Jump counts and a `DO_CHANGE_SPEED` are forgotten.
    pub fn start(&mut self, mission: &Mission, from_seq: u16) {
        self.current = from_seq.max(1).min(mission.len());
        self.reported = None;
        self.phase = Phase::Begin;
        self.jumps_left.clear();
        self.speed_m_s = None;
    }

    /// Makes `seq` the current item (`MISSION_SET_CURRENT`, `DO_SET_MISSION_CURRENT`); when
    /// running, it is started at the next update. 0 means 1 (home is not flown).
    pub fn set_current(&mut self, mission: &Mission, seq: u16) -> Result<(), SetCurrentError> {
        let count = mission.len();
        if count <= 1 {
            return Err(SetCurrentError::Empty { count, seq });
        }
        if seq >= count {
            return Err(SetCurrentError::NoSuchItem { count, seq });
        }
        self.current = seq.max(1);
        if self.phase != Phase::Stopped {
            self.phase = Phase::Begin;
        }
        Ok(())
    }

    /// The current item's seq.
    pub fn current(&self) -> u16 {
        self.current
    }

    /// Whether a mission is being executed.
    pub fn running(&self) -> bool {
        self.phase != Phase::Stopped
    }

    /// Sets home (e.g. from a `DO_SET_HOME` command outside the mission): relative altitudes
    /// and the return to launch use it.
    pub fn set_home(&mut self, home: Geodetic) {
        self.home = Some(home);
    }

    /// Called every control period while in AUTO: the goal to fly when it changes, and the
    /// events of this period. `origin` is the NED frame's origin (and home unless one was
    /// set); `cruise_speed_m_s` the vehicle's cruise speed, until a `DO_CHANGE_SPEED`;
    /// `bank_max_deg` the bank guidance flies turns at (its `GD_BANK_MAX`), with which
    /// pass-through turns are planned.
    pub fn update(
        &mut self,
        mission: &Mission,
        state: &VehicleState,
        status: &GuidanceStatus,
        origin: &GeoOrigin,
        cruise_speed_m_s: f64,
        bank_max_deg: f64,
    ) -> (Option<Goal>, Vec<ExecutorEvent>) {
        let mut goal = None;
        let mut events = Vec::new();
        if self.phase == Phase::Stopped {
            return (None, events);
        }
        let ctx = Context {
            mission,
            state,
            status,
            origin,
            cruise_m_s: cruise_speed_m_s,
            turn_accel_m_s2: STANDARD_GRAVITY_M_S2 * bank_max_deg.to_radians().tan(),
        };
        for _ in 0..MAX_ITEMS_PER_UPDATE {
            match self.step(&ctx, &mut goal, &mut events) {
                Step::Continue => continue,
                Step::Wait => break,
            }
        }
        if self.reported != Some(self.current) {
            events.push(ExecutorEvent::CurrentChanged(self.current));
            self.reported = Some(self.current);
        }
        (goal, events)
    }

    fn step(
        &mut self,
        ctx: &Context,
        goal: &mut Option<Goal>,
        events: &mut Vec<ExecutorEvent>,
    ) -> Step {
        let trusted = ctx.state.time_s > self.goal_since_s;
        match self.phase {
            Phase::Stopped => Step::Wait,
            Phase::Begin => self.begin(ctx, goal, events),
            Phase::Takeoff => {
                if trusted && ctx.status.reached {
                    self.complete(ctx, events)
                } else {
                    Step::Wait
                }
            }
            Phase::Landing => {
                if trusted && ctx.status.landed {
                    events.push(ExecutorEvent::Reached(self.current));
                    events.push(ExecutorEvent::LandedDisarm);
                    self.advance(ctx.mission, events);
                    if self.phase == Phase::Begin {
                        // Landed: wait to be started again.
                        self.phase = Phase::Stopped;
                    }
                }
                Step::Wait
            }
            Phase::Fly {
                target_ned_m,
                radius_m,
                dwell_s,
                heading_rad,
                report_on_arrival,
                then_land,
                arrived_at_s,
            } => {
                let now = ctx.state.time_s;
                let arrived_at = match arrived_at_s {
                    Some(t) => t,
                    None => {
                        let close = (ctx.state.pos_ned_m - target_ned_m).norm() <= radius_m;
                        if !(close || (trusted && ctx.status.reached)) {
                            return Step::Wait;
                        }
                        if then_land {
                            let at_ned_m = Some(target_ned_m);
                            self.issue(ctx, goal, Goal::Land { at_ned_m });
                            self.phase = Phase::Landing;
                            return Step::Wait;
                        }
                        if report_on_arrival {
                            events.push(ExecutorEvent::Reached(self.current));
                        }
                        if dwell_s != Some(0.0)
                            && let Some(h) = heading_rad
                        {
                            self.issue(
                                ctx,
                                goal,
                                Goal::Hold {
                                    position_ned_m: target_ned_m,
                                    heading_rad: Some(h),
                                },
                            );
                        }
                        if let Phase::Fly { arrived_at_s, .. } = &mut self.phase {
                            *arrived_at_s = Some(now);
                        }
                        now
                    }
                };
                match dwell_s {
                    Some(d) if now - arrived_at >= d => {
                        if report_on_arrival {
                            self.advance(ctx.mission, events);
                            Step::Continue
                        } else {
                            self.complete(ctx, events)
                        }
                    }
                    _ => Step::Wait,
                }
            }
        }
    }

    /// `Reached` for the current item, then on to the next.
    fn complete(&mut self, ctx: &Context, events: &mut Vec<ExecutorEvent>) -> Step {
        events.push(ExecutorEvent::Reached(self.current));
        self.advance(ctx.mission, events);
        Step::Continue
    }

    /// On to the next item, or `Finished` after the last.
    fn advance(&mut self, mission: &Mission, events: &mut Vec<ExecutorEvent>) {
        if self.current + 1 < mission.len() {
            self.current += 1;
            self.phase = Phase::Begin;
        } else {
            events.push(ExecutorEvent::Finished);
            self.phase = Phase::Stopped;
        }
    }

    fn issue(&mut self, ctx: &Context, goal: &mut Option<Goal>, g: Goal) {
        *goal = Some(g);
        self.goal_since_s = ctx.state.time_s;
    }

    fn home(&self, origin: &GeoOrigin) -> Geodetic {
        self.home.unwrap_or_else(|| origin.origin())
    }

    /// Starts item `current`.
    fn begin(
        &mut self,
        ctx: &Context,
        goal: &mut Option<Goal>,
        events: &mut Vec<ExecutorEvent>,
    ) -> Step {
        let Some(step) = ctx.mission.step(self.current) else {
            // Started past the end, or the mission was replaced by a shorter one.
            self.current = ctx.mission.len().saturating_sub(1);
            events.push(ExecutorEvent::Finished);
            self.phase = Phase::Stopped;
            return Step::Wait;
        };
        let here = ctx.state.pos_ned_m;
        let cruise = self.speed_m_s.unwrap_or(ctx.cruise_m_s);
        let fly = |target_ned_m, radius_m, dwell_s, heading_rad, report_on_arrival, then_land| {
            Phase::Fly {
                target_ned_m,
                radius_m,
                dwell_s,
                heading_rad,
                report_on_arrival,
                then_land,
                arrived_at_s: None,
            }
        };
        let go_to = |target: Vector3<f64>, exit: f64| Goal::GoTo {
            position_ned_m: target,
            cruise_speed_m_s: cruise,
            exit_speed_m_s: exit,
            heading_rad: None,
        };
        match step {
            MissionStep::Takeoff { alt } => {
                // An AMSL altitude below home is a take-off to 0 m.
                let height_m = match alt.reference {
                    AltitudeRef::Msl => (alt.m - self.home(ctx.origin).alt_m).max(0.0),
                    AltitudeRef::Home | AltitudeRef::Terrain => alt.m,
                };
                self.issue(ctx, goal, Goal::Takeoff { height_m });
                self.phase = Phase::Takeoff;
                Step::Wait
            }
            MissionStep::Waypoint {
                place,
                hold_s,
                radius_m: given_radius,
                heading_rad,
            } => {
                let target = self.position(ctx, &place);
                let next = if hold_s > 0.0 {
                    None
                } else {
                    self.next_leg(ctx, self.current, &target)
                };
                let (exit, radius) = match next {
                    Some((next_target, next_cruise)) => pass_through(
                        here,
                        target,
                        next_target,
                        cruise.min(next_cruise),
                        given_radius,
                        ctx.turn_accel_m_s2,
                    ),
                    None => (
                        0.0,
                        if given_radius > 0.0 {
                            given_radius
                        } else {
                            STOP_RADIUS_M
                        },
                    ),
                };
                self.issue(ctx, goal, go_to(target, exit));
                self.phase = fly(target, radius, Some(hold_s), heading_rad, true, false);
                Step::Wait
            }
            MissionStep::Loiter {
                place,
                time_s,
                heading_rad,
            } => {
                let target = self.position(ctx, &place);
                self.issue(ctx, goal, go_to(target, 0.0));
                self.phase = fly(target, STOP_RADIUS_M, time_s, heading_rad, false, false);
                Step::Wait
            }
            MissionStep::Delay { time_s } => {
                self.issue(
                    ctx,
                    goal,
                    Goal::Hold {
                        position_ned_m: here,
                        heading_rad: None,
                    },
                );
                self.phase = Phase::Fly {
                    target_ned_m: here,
                    radius_m: STOP_RADIUS_M,
                    dwell_s: Some(time_s),
                    heading_rad: None,
                    report_on_arrival: false,
                    then_land: false,
                    arrived_at_s: Some(ctx.state.time_s),
                };
                Step::Wait
            }
            MissionStep::Land { place, heading_rad } => {
                match place {
                    None => {
                        self.issue(ctx, goal, Goal::Land { at_ned_m: None });
                        self.phase = Phase::Landing;
                    }
                    Some(place) => {
                        let mut target = self.position(ctx, &place);
                        target.z = here.z;
                        self.issue(ctx, goal, go_to(target, 0.0));
                        self.phase =
                            fly(target, STOP_RADIUS_M, Some(0.0), heading_rad, false, true);
                    }
                }
                Step::Wait
            }
            MissionStep::ReturnToLaunch { heading_rad } => {
                let home = self.home(ctx.origin);
                let mut target = ctx.origin.to_ned(&home);
                // Down is negative up: the higher of the current height and the minimum.
                target.z = here.z.min(target.z - RTL_MIN_HEIGHT_M);
                self.issue(ctx, goal, go_to(target, 0.0));
                self.phase = fly(target, STOP_RADIUS_M, Some(0.0), heading_rad, false, true);
                Step::Wait
            }
            MissionStep::ChangeSpeed { speed_m_s } => {
                self.speed_m_s = Some(speed_m_s);
                events.push(ExecutorEvent::SpeedChanged(speed_m_s));
                self.complete(ctx, events)
            }
            MissionStep::SetHome { at } => {
                let home = match at {
                    None => ctx.origin.to_geodetic(&here),
                    Some((lat_deg, lon_deg, alt)) => Geodetic {
                        lat_deg,
                        lon_deg,
                        alt_m: self.altitude_amsl_m(ctx, alt),
                    },
                };
                self.home = Some(home);
                events.push(ExecutorEvent::SetHome(home));
                self.complete(ctx, events)
            }
            MissionStep::Jump { target, repeat } => {
                let seq = self.current;
                let left = self.jumps_left.entry(seq).or_insert(repeat);
                events.push(ExecutorEvent::Reached(seq));
                // (A target outside 1..len, refused by validation, is not jumped to.)
                if *left > 0 && (1..ctx.mission.len()).contains(&target) {
                    *left -= 1;
                    self.current = target;
                    self.phase = Phase::Begin;
                } else {
                    self.jumps_left.remove(&seq);
                    self.advance(ctx.mission, events);
                }
                Step::Continue
            }
        }
    }

    /// Altitude above mean sea level (m) of an item's altitude.
    fn altitude_amsl_m(&self, ctx: &Context, alt: Altitude) -> f64 {
        match alt.reference {
            AltitudeRef::Home => self.home(ctx.origin).alt_m + alt.m,
            AltitudeRef::Msl | AltitudeRef::Terrain => alt.m,
        }
    }

    /// NED position (m) of a place: "here" horizontally is here, no altitude the current one.
    fn position(&self, ctx: &Context, place: &Place) -> Vector3<f64> {
        let here = ctx.state.pos_ned_m;
        let alt = match place.alt {
            None => ctx.origin.origin().alt_m - here.z,
            Some(alt) => self.altitude_amsl_m(ctx, alt),
        };
        let mut p = ctx.origin.to_ned(&Geodetic {
            lat_deg: place.lat_deg,
            lon_deg: place.lon_deg,
            alt_m: alt,
        });
        if place.here {
            p.x = here.x;
            p.y = here.y;
        }
        p
    }

    /// The leg after waypoint `from`: the next navigation item's target and the cruise speed
    /// on it, when that item is a waypoint with a position (so the aircraft may pass through
    /// `from`). DO items are looked through, jumps followed as they would be taken.
    fn next_leg(
        &self,
        ctx: &Context,
        from: u16,
        target: &Vector3<f64>,
    ) -> Option<(Vector3<f64>, f64)> {
        let mut cruise = self.speed_m_s.unwrap_or(ctx.cruise_m_s);
        let mut jumps = self.jumps_left.clone();
        let mut seq = from;
        for _ in 0..MAX_ITEMS_PER_UPDATE {
            seq += 1;
            match ctx.mission.step(seq)? {
                MissionStep::ChangeSpeed { speed_m_s } => cruise = speed_m_s,
                MissionStep::SetHome { .. } => {}
                MissionStep::Jump { target, repeat } => {
                    let left = jumps.entry(seq).or_insert(repeat);
                    if *left > 0 {
                        *left -= 1;
                        seq = target.saturating_sub(1);
                    } else {
                        jumps.remove(&seq);
                    }
                }
                MissionStep::Waypoint { place, .. } if !place.here => {
                    let mut next = self.position(ctx, &place);
                    if place.alt.is_none() {
                        // "Current altitude" when that leg starts: this waypoint's.
                        next.z = target.z;
                    }
                    return Some((next, cruise));
                }
                _ => return None,
            }
        }
        None
    }
}

/// Everything an update reads.
struct Context<'a> {
    mission: &'a Mission,
    state: &'a VehicleState,
    status: &'a GuidanceStatus,
    origin: &'a GeoOrigin,
    cruise_m_s: f64,
    /// Lateral acceleration pass-through turns are planned with, g·tan(bank) (m/s²).
    turn_accel_m_s2: f64,
}

/// Exit speed (m/s) and acceptance radius (m) passing through `corner` from `from` onto the
/// leg to `next` (see the module documentation).
fn pass_through(
    from: Vector3<f64>,
    corner: Vector3<f64>,
    next: Vector3<f64>,
    cruise_m_s: f64,
    given_radius_m: f64,
    turn_accel_m_s2: f64,
) -> (f64, f64) {
    let leg_in = (corner - from).xy();
    let leg_out = (next - corner).xy();
    let shorter = leg_in.norm().min(leg_out.norm());
    let mut radius = if given_radius_m > 0.0 {
        given_radius_m
    } else {
        cruise_m_s.clamp(2.0, 100.0)
    };
    radius = radius.min(0.5 * shorter);
    if shorter < 1.0 || radius <= 0.0 {
        return (0.0, STOP_RADIUS_M);
    }
    let cos = (leg_in.dot(&leg_out) / (leg_in.norm() * leg_out.norm())).clamp(-1.0, 1.0);
    let half_tan = (0.5 * cos.acos()).tan();
    let exit = if half_tan < 1e-9 {
        cruise_m_s
    } else {
        (turn_accel_m_s2 * radius / half_tan).sqrt().min(cruise_m_s)
    };
    if exit < MIN_PASS_SPEED_M_S {
        // A near reversal: stop there instead.
        return (0.0, STOP_RADIUS_M);
    }
    (exit, radius)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dialect::{MavCmd, MavFrame};
    use crate::plan::MissionItem;
    use crate::testing::{do_item, fixture_home as home, mission_item as item};
    use nalgebra::UnitQuaternion;
    use sim::controls::Controls;
    use sim::plant::Schedule;

    const REL: MavFrame = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT;
    const DT_S: f64 = 0.1;

    fn origin() -> GeoOrigin {
        GeoOrigin::new(Geodetic {
            lat_deg: 45.0,
            lon_deg: 7.0,
            alt_m: 300.0,
        })
    }

    /// A stand-in for the aircraft and its guidance: flies straight at the goal's target at
    /// 10 m/s (vertically 5 m/s), reports reached within 0.5 m and landed on the ground.
    struct FakeFlight {
        state: VehicleState,
        goal: Goal,
        status: GuidanceStatus,
    }

    impl FakeFlight {
        fn new() -> Self {
            Self {
                state: VehicleState {
                    time_s: 0.0,
                    pos_ned_m: Vector3::zeros(),
                    vel_ned_m_s: Vector3::zeros(),
                    air_vel_body_m_s: Vector3::zeros(),
                    ned_from_body: UnitQuaternion::identity(),
                    omega_body_rad_s: Vector3::zeros(),
                    schedule: Schedule {
                        airspeed_m_s: 0.0,
                        rotor_speed_rad_s: 30.0,
                    },
                    power_fraction: 0.5,
                    height_agl_m: 0.0,
                    on_ground: true,
                    controls: Controls::default(),
                },
                goal: Goal::Idle,
                status: GuidanceStatus::AT_REST,
            }
        }

        fn step(&mut self) {
            let p = self.state.pos_ned_m;
            let target = match self.goal {
                Goal::Idle => p,
                Goal::Takeoff { height_m } => Vector3::new(p.x, p.y, -height_m),
                Goal::Hold { position_ned_m, .. } | Goal::GoTo { position_ned_m, .. } => {
                    position_ned_m
                }
                Goal::Velocity { .. } | Goal::Autorotate { .. } => {
                    unreachable!("the executor flies no velocities or autorotations")
                }
                Goal::Land { .. } => Vector3::new(p.x, p.y, 0.0),
            };
            let d = target - p;
            let h = d.xy();
            let step_h = if h.norm() > 10.0 * DT_S {
                h * (10.0 * DT_S / h.norm())
            } else {
                h
            };
            let step_v = d.z.clamp(-5.0 * DT_S, 5.0 * DT_S);
            self.state.pos_ned_m += Vector3::new(step_h.x, step_h.y, step_v);
            self.state.time_s += DT_S;
            self.state.height_agl_m = -self.state.pos_ned_m.z;
            self.state.on_ground = self.state.height_agl_m < 1e-9;
            let left = (target - self.state.pos_ned_m).norm();
            self.status.reached = left < 0.5;
            self.status.landed =
                self.state.on_ground && matches!(self.goal, Goal::Land { .. } | Goal::Idle);
        }
    }

    /// Runs `mission` in AUTO from item 1 for at most `max_s`; the goals issued and the events.
    fn fly(
        mission: &Mission,
        max_s: f64,
        cruise_m_s: f64,
    ) -> (Vec<Goal>, Vec<(f64, ExecutorEvent)>, FakeFlight) {
        let mut ex = Executor::new();
        let mut f = FakeFlight::new();
        ex.start(mission, 0);
        let (mut goals, mut events) = (Vec::new(), Vec::new());
        while f.state.time_s < max_s && ex.running() {
            let (g, ev) = ex.update(mission, &f.state, &f.status, &origin(), cruise_m_s, 25.0);
            if let Some(g) = g {
                f.goal = g;
                goals.push(g);
            }
            events.extend(ev.into_iter().map(|e| (f.state.time_s, e)));
            f.step();
        }
        (goals, events, f)
    }

    /// Home, a take-off to `height_m` (item 1), then `items` (numbered from 2).
    fn after_takeoff(height_m: f32, items: Vec<MissionItem>) -> Mission {
        let mut all = vec![
            home(),
            item(1, MavCmd::MAV_CMD_NAV_TAKEOFF, REL, 0.0, 0.0, height_m),
        ];
        all.extend(items);
        Mission::validate(all).unwrap()
    }

    /// The time of the first event `want`.
    fn time_of(events: &[(f64, ExecutorEvent)], want: ExecutorEvent) -> f64 {
        events
            .iter()
            .find(|(_, e)| *e == want)
            .map(|(t, _)| *t)
            .unwrap()
    }

    fn reached(events: &[(f64, ExecutorEvent)]) -> Vec<u16> {
        events
            .iter()
            .filter_map(|(_, e)| match e {
                ExecutorEvent::Reached(s) => Some(*s),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn takeoff_waypoints_and_land_in_order() {
        // 100 m north, then 100 m east of that: a right-angle turn at the first waypoint.
        let m = after_takeoff(
            20.0,
            vec![
                item(2, MavCmd::MAV_CMD_NAV_WAYPOINT, REL, 45.0009, 7.0, 30.0),
                item(3, MavCmd::MAV_CMD_NAV_WAYPOINT, REL, 45.0009, 7.00127, 30.0),
                item(4, MavCmd::MAV_CMD_NAV_LAND, REL, 0.0, 0.0, 0.0),
            ],
        );
        let (goals, events, f) = fly(&m, 200.0, 12.0);
        assert_eq!(goals.len(), 4, "{goals:?}");
        assert_eq!(goals[0], Goal::Takeoff { height_m: 20.0 });
        let wp1 = origin().to_ned(&Geodetic {
            lat_deg: 45.0009,
            lon_deg: 7.0,
            alt_m: 330.0,
        });
        let Goal::GoTo {
            position_ned_m,
            cruise_speed_m_s,
            exit_speed_m_s,
            heading_rad,
        } = goals[1]
        else {
            panic!("expected a go-to, got {:?}", goals[1]);
        };
        assert!((position_ned_m - wp1).norm() < 1e-6);
        assert!(
            (wp1.x - 100.0).abs() < 1.0 && (wp1.z + 30.0).abs() < 1e-9,
            "{wp1}"
        );
        assert_eq!((cruise_speed_m_s, heading_rad), (12.0, None));
        // A 90° turn with a 12 m acceptance circle at guidance's 25° of bank:
        // √(g tan 25° · 12 / tan 45°) = √(4.5728 · 12) = 7.408 m/s.
        let want = 7.408;
        assert!(
            (exit_speed_m_s - want).abs() < 0.05,
            "exit {exit_speed_m_s} vs {want}"
        );
        // The last waypoint stops: landing follows.
        assert!(
            matches!(
                goals[2],
                Goal::GoTo {
                    exit_speed_m_s: 0.0,
                    ..
                }
            ),
            "{:?}",
            goals[2]
        );
        assert!(matches!(goals[3], Goal::Land { .. }), "{:?}", goals[3]);
        assert_eq!(reached(&events), vec![1, 2, 3, 4]);
        let tail: Vec<_> = events.iter().rev().take(2).map(|(_, e)| *e).collect();
        assert_eq!(
            tail,
            vec![ExecutorEvent::Finished, ExecutorEvent::LandedDisarm]
        );
        let currents: Vec<_> = events
            .iter()
            .filter_map(|(_, e)| match e {
                ExecutorEvent::CurrentChanged(s) => Some(*s),
                _ => None,
            })
            .collect();
        assert_eq!(currents, vec![1, 2, 3, 4]);
        assert!(f.state.on_ground);
        // Landed at the second waypoint's horizontal position.
        assert!(
            (f.state.pos_ned_m.y - 100.0).abs() < 2.5,
            "{}",
            f.state.pos_ned_m
        );
    }

    #[test]
    fn do_jump_repeats_its_section() {
        // A triangle north (22 m), north-east, east, flown three times.
        let m = after_takeoff(
            10.0,
            vec![
                item(2, MavCmd::MAV_CMD_NAV_WAYPOINT, REL, 45.0002, 7.0, 10.0),
                item(3, MavCmd::MAV_CMD_NAV_WAYPOINT, REL, 45.0002, 7.00028, 10.0),
                item(4, MavCmd::MAV_CMD_NAV_WAYPOINT, REL, 45.0, 7.00028, 10.0),
                do_item(5, MavCmd::MAV_CMD_DO_JUMP, 2.0, 2.0),
                item(6, MavCmd::MAV_CMD_NAV_LAND, REL, 0.0, 0.0, 0.0),
            ],
        );
        let (goals, events, _) = fly(&m, 500.0, 10.0);
        assert_eq!(
            reached(&events),
            vec![1, 2, 3, 4, 5, 2, 3, 4, 5, 2, 3, 4, 5, 6]
        );
        assert_eq!(goals.len(), 1 + 9 + 1, "{goals:?}");
        // The last corner of the triangle passes through (the jump leads on to its first,
        // a 135° turn) while jumps are left; after the last one a landing follows: stop.
        let exit = |g: &Goal| match g {
            Goal::GoTo { exit_speed_m_s, .. } => *exit_speed_m_s,
            other => panic!("expected a go-to, got {other:?}"),
        };
        let corners: Vec<f64> = [3, 6, 9].iter().map(|&i| exit(&goals[i])).collect();
        assert!(corners[0] > 1.0 && corners[1] > 1.0, "{corners:?}");
        assert_eq!(corners[2], 0.0);
        assert_eq!(ExecutorEvent::Finished, events.last().unwrap().1);
    }

    #[test]
    fn nested_jumps_repeat_the_inner_loop_each_time_round() {
        let m = after_takeoff(
            10.0,
            vec![
                item(2, MavCmd::MAV_CMD_NAV_WAYPOINT, REL, 45.0002, 7.0, 10.0),
                do_item(3, MavCmd::MAV_CMD_DO_JUMP, 2.0, 1.0),
                item(4, MavCmd::MAV_CMD_NAV_WAYPOINT, REL, 45.0, 7.0, 10.0),
                do_item(5, MavCmd::MAV_CMD_DO_JUMP, 2.0, 1.0),
                item(6, MavCmd::MAV_CMD_NAV_LAND, REL, 0.0, 0.0, 0.0),
            ],
        );
        let (_, events, _) = fly(&m, 500.0, 10.0);
        assert_eq!(
            reached(&events),
            vec![1, 2, 3, 2, 3, 4, 5, 2, 3, 2, 3, 4, 5, 6]
        );
    }

    #[test]
    fn change_speed_sets_the_cruise_of_the_following_legs() {
        let m = after_takeoff(
            10.0,
            vec![
                do_item(2, MavCmd::MAV_CMD_DO_CHANGE_SPEED, 1.0, 30.0),
                item(3, MavCmd::MAV_CMD_NAV_WAYPOINT, REL, 45.0003, 7.0, 10.0),
            ],
        );
        let (goals, events, _) = fly(&m, 200.0, 12.0);
        assert!(
            events
                .iter()
                .any(|(_, e)| *e == ExecutorEvent::SpeedChanged(30.0))
        );
        assert!(
            matches!(
                goals[1],
                Goal::GoTo {
                    cruise_speed_m_s: 30.0,
                    ..
                }
            ),
            "{:?}",
            goals[1]
        );
        assert_eq!(reached(&events), vec![1, 2, 3]);
    }

    #[test]
    fn loiter_time_holds_for_its_time() {
        let mut loiter = item(2, MavCmd::MAV_CMD_NAV_LOITER_TIME, REL, 0.0, 0.0, 10.0);
        loiter.param1 = 7.0;
        loiter.param4 = 90.0;
        let m = after_takeoff(
            10.0,
            vec![
                loiter,
                item(3, MavCmd::MAV_CMD_NAV_LAND, REL, 0.0, 0.0, 0.0),
            ],
        );
        let (goals, events, _) = fly(&m, 200.0, 12.0);
        let t_takeoff = time_of(&events, ExecutorEvent::Reached(1));
        let t_loiter = time_of(&events, ExecutorEvent::Reached(2));
        // Already at the loiter point when the take-off ends: 7 s there (one period of slack).
        assert!(
            (t_loiter - t_takeoff - 7.0).abs() <= 2.0 * DT_S,
            "{t_takeoff} → {t_loiter}"
        );
        // The yaw is held once there.
        assert!(
            goals
                .iter()
                .any(|g| matches!(g, Goal::Hold { heading_rad: Some(h), .. }
            if (h - std::f64::consts::FRAC_PI_2).abs() < 1e-9))
        );
    }

    #[test]
    fn delay_and_return_to_launch() {
        let mut delay = do_item(3, MavCmd::MAV_CMD_NAV_DELAY, 3.0, 0.0);
        delay.frame = MavFrame::MAV_FRAME_MISSION;
        let m = after_takeoff(
            5.0,
            vec![
                item(2, MavCmd::MAV_CMD_NAV_WAYPOINT, REL, 45.0003, 7.0, 5.0),
                delay,
                do_item(4, MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, 0.0, 0.0),
            ],
        );
        let (goals, events, f) = fly(&m, 300.0, 12.0);
        // RTL flies home at the minimum height (above the 5 m flown), then lands.
        let Goal::GoTo { position_ned_m, .. } = goals[goals.len() - 2] else {
            panic!("{goals:?}");
        };
        assert!(
            position_ned_m.xy().norm() < 1e-6 && (position_ned_m.z + RTL_MIN_HEIGHT_M).abs() < 1e-9
        );
        assert!(matches!(goals[goals.len() - 1], Goal::Land { .. }));
        assert_eq!(reached(&events), vec![1, 2, 3, 4]);
        assert!(
            events
                .iter()
                .any(|(_, e)| *e == ExecutorEvent::LandedDisarm)
        );
        // Landed where it came within the acceptance radius of home.
        assert!(f.state.on_ground && f.state.pos_ned_m.xy().norm() <= STOP_RADIUS_M + 0.5);
        let waited = time_of(&events, ExecutorEvent::Reached(3))
            - time_of(&events, ExecutorEvent::Reached(2));
        assert!((waited - 3.0).abs() <= 2.0 * DT_S, "delay {waited}");
    }

    #[test]
    fn set_home_here_and_set_current() {
        let m = after_takeoff(
            10.0,
            vec![
                do_item(2, MavCmd::MAV_CMD_DO_SET_HOME, 1.0, 0.0),
                item(3, MavCmd::MAV_CMD_NAV_LOITER_UNLIM, REL, 0.0, 0.0, 0.0),
            ],
        );
        let (_, events, f) = fly(&m, 60.0, 12.0);
        let home_set = events
            .iter()
            .find_map(|(_, e)| match e {
                ExecutorEvent::SetHome(g) => Some(*g),
                _ => None,
            })
            .unwrap();
        assert!(
            (home_set.alt_m - 310.0).abs() < 0.6,
            "home at the take-off height: {home_set:?}"
        );
        // Loiter for ever: still running at the end.
        assert_eq!(reached(&events), vec![1, 2]);
        assert!(f.state.time_s >= 60.0);

        let mut ex = Executor::new();
        assert_eq!(
            ex.set_current(&m, 4).unwrap_err().to_string(),
            "item 4 does not exist; the current item must be 1..3"
        );
        ex.set_current(&m, 0).unwrap();
        assert_eq!(ex.current(), 1);
        ex.set_current(&m, 3).unwrap();
        assert_eq!(ex.current(), 3);
        assert!(
            !ex.running(),
            "setting the current item does not start the mission"
        );
        ex.start(&m, 3);
        assert!(ex.running());
        ex.reset();
        assert_eq!((ex.current(), ex.running()), (0, false));
        assert!(Executor::new().set_current(&Mission::default(), 1).is_err());
    }

    /// g·tan 25° (m/s²), written out: guidance's default bank.
    const G_TAN_25: f64 = 9.806_65 * 0.466_307_658_154_998_8;

    #[test]
    fn pass_through_speed_follows_the_turn() {
        let o = Vector3::zeros();
        let corner = Vector3::new(200.0, 0.0, 0.0);
        // Straight on: full speed; reversal: stop; 90° with a given radius of 30 m.
        assert_eq!(
            pass_through(
                o,
                corner,
                Vector3::new(400.0, 0.0, 0.0),
                40.0,
                0.0,
                G_TAN_25
            )
            .0,
            40.0
        );
        assert!(pass_through(o, corner, Vector3::new(0.0, 0.0, 0.0), 40.0, 0.0, G_TAN_25).0 < 1e-6);
        let (v, r) = pass_through(
            o,
            corner,
            Vector3::new(200.0, 200.0, 0.0),
            40.0,
            30.0,
            G_TAN_25,
        );
        assert_eq!(r, 30.0);
        // √(4.5728 · 30) = 11.713 m/s.
        assert!((v - 11.713).abs() < 1e-3, "{v}");
        // The radius never exceeds half the shorter leg.
        let (_, r) = pass_through(
            o,
            corner,
            Vector3::new(210.0, 10.0, 0.0),
            40.0,
            0.0,
            G_TAN_25,
        );
        assert!((r - 0.5 * 200f64.sqrt()).abs() < 1e-9, "{r}");
    }

    #[test]
    fn starting_past_the_end_finishes() {
        let m = Mission::validate(vec![home()]).unwrap();
        let mut ex = Executor::new();
        ex.start(&m, 0);
        let f = FakeFlight::new();
        let (g, ev) = ex.update(&m, &f.state, &f.status, &origin(), 10.0, 25.0);
        assert_eq!(g, None);
        assert_eq!(
            ev,
            vec![ExecutorEvent::Finished, ExecutorEvent::CurrentChanged(0)]
        );
        assert!(!ex.running());
    }
}
