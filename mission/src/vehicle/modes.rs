//! Arming, flight modes and the failsafes that switch them: COMPONENT_ARM_DISARM, take-off
//! and LAND, mode changes (SET_MODE, DO_SET_MODE) and the goal each mode starts with, the
//! link-loss failsafe and the response to the failures the aircraft's monitors report.

use super::*;

/// COMPONENT_ARM_DISARM param 2 that forces arming or disarming (ArduPilot's magic numbers).
pub(super) const FORCE_ARM_MAGIC: f32 = 2989.0;
pub(super) const FORCE_DISARM_MAGIC: f32 = 21196.0;

/// Modes in which the vehicle may be armed (as ArduCopter: not in RTL, LAND or BRAKE).
pub(super) const ARMABLE_MODES: [FlightMode; 6] = [
    FlightMode::Stabilize,
    FlightMode::AltHold,
    FlightMode::Guided,
    FlightMode::Loiter,
    FlightMode::PosHold,
    FlightMode::Auto,
];

/// The stages of the link-loss failsafe (FS_GCS_*): hold first, then return to launch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum LinkFailsafe {
    Hold,
    Rtl,
}

/// Why the aircraft cannot be sent somewhere.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum NotFlying {
    Disarmed,
    /// Armed on the ground, not taking off.
    OnGround,
}

impl std::fmt::Display for NotFlying {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Disarmed => "refused: disarmed",
            Self::OnGround => "refused: on the ground (take off first)",
        })
    }
}

impl Vehicle {
    /// Whether the pre-arm checks are on (ARMING_CHECK ≠ 0).
    pub(super) fn arming_checks(&self) -> bool {
        self.params.vehicle(names::ARMING_CHECK) != 0.0
    }

    pub(super) fn arm_disarm(&mut self, cmd: &Command, flight: &mut dyn FlightSystem) -> Reply {
        let [p1, p2, ..] = cmd.params;
        let force = p2 == FORCE_ARM_MAGIC || p2 == FORCE_DISARM_MAGIC;
        let state = flight.state();
        if p1 == 1.0 {
            if self.armed {
                return accepted();
            }
            if let Some(fault) = flight.fault() {
                return (
                    MavResult::MAV_RESULT_FAILED,
                    Some(format!("arming refused: plant fault {fault}")),
                );
            }
            if !force && self.arming_checks() && !state.on_ground {
                return denied("arming refused: not on the ground (ARMING_CHECK)");
            }
            if !force && !ARMABLE_MODES.contains(&self.mode) {
                return denied(format!("arming refused in {}", self.mode.name()));
            }
            if self.mode == FlightMode::Auto && !self.has_mission() {
                return denied("arming refused in AUTO: no mission");
            }
            self.armed = true;
            self.set_goal(flight, Goal::Idle);
            if self.mode == FlightMode::Auto {
                self.start_mission(self.executor.current().max(1), flight);
            }
            accepted()
        } else if p1 == 0.0 {
            if !self.armed {
                return accepted();
            }
            if !force && !state.on_ground {
                return denied("disarming refused in flight (force with 21196)");
            }
            self.disarm(flight);
            accepted()
        } else {
            denied(format!("COMPONENT_ARM_DISARM: param1 {p1} is not 0 or 1"))
        }
    }

    pub(super) fn disarm(&mut self, flight: &mut dyn FlightSystem) {
        self.armed = false;
        self.executor.reset();
        self.rtl = None;
        self.velocity_until_sim_s = None;
        self.set_goal(flight, Goal::Idle);
    }

    pub(super) fn takeoff(&mut self, cmd: &Command, flight: &mut dyn FlightSystem) -> Reply {
        if !self.armed {
            return denied("takeoff refused: disarmed");
        }
        if self.mode != FlightMode::Guided {
            return denied(format!("takeoff needs GUIDED, not {}", self.mode.name()));
        }
        let height = if open(cmd.z()) {
            self.params.vehicle(names::TKOFF_HEIGHT)
        } else {
            f64::from(cmd.z())
        };
        if !(1.0..=1000.0).contains(&height) {
            return denied(format!("takeoff height {height} m outside 1..=1000"));
        }
        match flight.goal() {
            Goal::Idle => {}
            Goal::Takeoff { .. } => {}
            _ => return denied("takeoff refused: already flying"),
        }
        self.set_goal(flight, Goal::Takeoff { height_m: height });
        accepted()
    }

    pub(super) fn land(&mut self, flight: &mut dyn FlightSystem) -> Reply {
        if !self.armed {
            return denied("land refused: disarmed");
        }
        self.enter_mode(FlightMode::Land, flight);
        accepted()
    }

    /// DO_SET_MODE / SET_MODE with an ArduCopter custom-mode number.
    pub(super) fn set_mode_number(&mut self, number: f64, flight: &mut dyn FlightSystem) -> Reply {
        let mode = (number.fract() == 0.0 && (0.0..=255.0).contains(&number))
            .then(|| FlightMode::from_custom_mode(number as u32))
            .flatten();
        match mode {
            Some(m) => self.set_mode(m, flight),
            None => unsupported(format!("mode {number} is not flown by this vehicle")),
        }
    }

    pub(super) fn set_mode(&mut self, mode: FlightMode, flight: &mut dyn FlightSystem) -> Reply {
        if mode == self.mode {
            return accepted();
        }
        match mode {
            FlightMode::Rtl if !self.armed || flight.state().on_ground => {
                denied("RTL refused: not flying")
            }
            FlightMode::Auto if !self.has_mission() => denied("AUTO refused: no mission"),
            FlightMode::Autorotate => {
                denied("AUTOROTATE is entered by the vehicle on a total power loss only")
            }
            FlightMode::Auto => {
                self.start_mission(self.executor.current().max(1), flight);
                accepted()
            }
            _ => {
                self.enter_mode(mode, flight);
                accepted()
            }
        }
    }

    /// Switches mode and sets the goal the new mode starts with.
    pub(super) fn enter_mode(&mut self, mode: FlightMode, flight: &mut dyn FlightSystem) {
        self.mode = mode;
        self.yaw_slew = None;
        self.roi_ned_m = None;
        self.rtl = None;
        self.velocity_until_sim_s = None;
        let state = flight.state();
        let flying = self.armed && !matches!(flight.goal(), Goal::Idle);
        match mode {
            FlightMode::Land if self.armed && state.on_ground && !flying => self.disarm(flight),
            FlightMode::Land if flying => self.set_goal(flight, Goal::Land { at_ned_m: None }),
            FlightMode::Rtl => {
                self.rtl = Some(Rtl::Return);
                let goal = self.rtl_goal(flight);
                self.set_goal(flight, goal);
            }
            FlightMode::Autorotate if flying => self.set_goal(
                flight,
                Goal::Autorotate {
                    toward_ned_m: Some(self.home.pos_ned_m),
                },
            ),
            _ if flying => self.hold_here(flight),
            _ => {}
        }
    }

    /// The link-loss failsafe, judged in simulation time: with FS_GCS_ENABLE set, airborne,
    /// and a ground station heard once, FS_GCS_TIMEOUT of silence switches to LOITER (hold)
    /// and FS_GCS_RTL_DELAY more to RTL. A ground-station HEARTBEAT ends it (the mode stays).
    pub(super) fn link_failsafe_check(
        &mut self,
        flight: &mut dyn FlightSystem,
        out: &mut Vec<Outgoing>,
    ) {
        let (Some(heard), true) = (
            self.gcs_heartbeat_sim_s,
            self.params.vehicle(names::FS_GCS_ENABLE) >= 0.5,
        ) else {
            return;
        };
        let state = flight.state();
        if state.on_ground {
            return;
        }
        let silence = state.time_s - heard;
        let hold_after = self.params.vehicle(names::FS_GCS_TIMEOUT);
        let rtl_after = hold_after + self.params.vehicle(names::FS_GCS_RTL_DELAY);
        match self.link_failsafe {
            None if silence > hold_after => {
                self.link_failsafe = Some(LinkFailsafe::Hold);
                self.enter_mode(FlightMode::Loiter, flight);
                out.extend(
                    self.warning(&format!("Link lost for {silence:.1} s: holding position")),
                );
            }
            Some(LinkFailsafe::Hold) if silence > rtl_after => {
                self.link_failsafe = Some(LinkFailsafe::Rtl);
                self.enter_mode(FlightMode::Rtl, flight);
                out.extend(self.warning(&format!(
                    "Link lost for {silence:.1} s: returning to launch"
                )));
            }
            _ => {}
        }
    }

    /// Hold the current position and heading.
    pub(super) fn hold_here(&mut self, flight: &mut dyn FlightSystem) {
        let state = flight.state();
        let (_, _, yaw) = state.euler_rad();
        self.set_goal(
            flight,
            Goal::Hold {
                position_ned_m: state.pos_ned_m,
                heading_rad: Some(yaw),
            },
        );
    }

    /// Holds where a take-off ends: here, at the take-off height above the ground under the
    /// aircraft (guidance reports the take-off reached within a metre of it; the hold climbs
    /// the rest, so that the aircraft settles at the commanded height as ArduPilot's does).
    pub(super) fn hold_at_takeoff_height(&mut self, flight: &mut dyn FlightSystem, height_m: f64) {
        let state = flight.state();
        let (_, _, yaw) = state.euler_rad();
        let ground_down_m = state.pos_ned_m.z + state.height_agl_m;
        let p = state.pos_ned_m;
        self.set_goal(
            flight,
            Goal::Hold {
                position_ned_m: Vector3::new(p.x, p.y, ground_down_m - height_m),
                heading_rad: Some(yaw),
            },
        );
    }

    /// The go-to home at the return height: RTL_HEIGHT above home or the current height,
    /// whichever is higher.
    pub(super) fn rtl_goal(&self, flight: &dyn FlightSystem) -> Goal {
        let state = flight.state();
        let down =
            (self.home.pos_ned_m.z - self.params.vehicle(names::RTL_HEIGHT)).min(state.pos_ned_m.z);
        Goal::GoTo {
            position_ned_m: Vector3::new(self.home.pos_ned_m.x, self.home.pos_ned_m.y, down),
            cruise_speed_m_s: self.cruise_speed_m_s,
            exit_speed_m_s: 0.0,
            heading_rad: None,
        }
    }

    /// Whether the aircraft is armed and off the ground (or taking off), so that it can be
    /// sent somewhere.
    pub(super) fn flying(&self, flight: &dyn FlightSystem) -> Result<(), NotFlying> {
        if !self.armed {
            Err(NotFlying::Disarmed)
        } else if matches!(flight.goal(), Goal::Idle) {
            Err(NotFlying::OnGround)
        } else {
            Ok(())
        }
    }

    /// Switch to GUIDED (keeping the current goal, which the caller replaces).
    pub(super) fn enter_guided(&mut self) {
        if self.mode != FlightMode::Guided {
            self.yaw_slew = None;
            self.roi_ned_m = None;
        }
        self.mode = FlightMode::Guided;
        self.rtl = None;
        self.velocity_until_sim_s = None;
    }

    /// Announces each failure the aircraft's monitors report (a CRITICAL STATUSTEXT naming
    /// it; SYS_STATUS and HEARTBEAT follow from `failures_seen`) and, armed in the air, takes
    /// the response of [`failsafe::response`]: AUTOROTATE on a total power loss (with
    /// AROT_ENABLE), RTL after a lost propeller with FS_PROP_ACTION = 1, else LAND. An
    /// autorotation is never given up for a later, lesser failure.
    pub(super) fn failure_check(&mut self, flight: &mut dyn FlightSystem, out: &mut Vec<Outgoing>) {
        let new: Vec<Detected> = flight.detected_failures()[self.failures_seen.len()..].to_vec();
        for d in new {
            self.failures_seen.push(d.kind);
            out.extend(self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                &format!("{} at {:.1} s", d.description, d.time_s),
            ));
            let state = flight.state();
            if !self.armed || state.on_ground || self.mode == FlightMode::Autorotate {
                continue;
            }
            let response = failsafe::response(
                d.kind,
                self.params.vehicle(names::AROT_ENABLE) >= 0.5,
                self.params.vehicle(names::FS_PROP_ACTION) >= 0.5,
            );
            let (mode, what) = match response {
                Response::Autorotate => (FlightMode::Autorotate, "autorotating toward home"),
                Response::ReturnToLaunch => (FlightMode::Rtl, "returning to launch"),
                Response::Land => (FlightMode::Land, "precautionary landing"),
            };
            // An actuator's description already says what the re-allocated SCAS cannot do.
            let could_not = match d.kind {
                FailureKind::PropellerLost(_) => "; yaw and speed by what is left",
                _ => "",
            };
            self.enter_mode(mode, flight);
            out.extend(self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                &format!("{}: {what}{could_not}", mode.name()),
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::test_support::*;
    use sim::failures::{EngineFailure, Failures};

    /// A total power loss in the air: announced at CRITICAL, AUTOROTATE (26) toward home,
    /// HEARTBEAT in EMERGENCY and SYS_STATUS's propulsion unhealthy; landed, disarmed.
    /// AUTOROTATE is not a mode to ask for; with AROT_ENABLE = 0 the vehicle lands instead.
    #[test]
    fn a_power_loss_autorotates_announces_and_disarms_on_the_ground() {
        let (mut v, mut f) = airborne();
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Autorotate),
            MavResult::MAV_RESULT_DENIED
        );
        f.set_failures(Failures {
            engine: EngineFailure::Total,
            ..Failures::NONE
        })
        .unwrap();
        let texts = fly(&mut v, &mut f, 0.05);
        assert!(
            texts.iter().any(|t| t.contains("total power loss")),
            "{texts:?}"
        );
        assert!(texts.iter().any(|t| t.contains("AUTOROTATE")), "{texts:?}");
        assert_eq!(v.mode, FlightMode::Autorotate);
        assert!(matches!(
            f.goal,
            Goal::Autorotate {
                toward_ned_m: Some(_)
            }
        ));
        let hb = heartbeat(&mut v, &mut f);
        assert_eq!(hb.custom_mode, 26);
        assert_eq!(hb.system_status, MavState::MAV_STATE_EMERGENCY);
        let state = f.state();
        let status = f.status();
        let goal = f.goal();
        let MavMessage::SYS_STATUS(sys) = v.snapshot(&f, &state, &status, &goal).sys_status()
        else {
            unreachable!()
        };
        let propulsion = MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_PROPULSION;
        assert!(sys.onboard_control_sensors_present.contains(propulsion));
        assert!(!sys.onboard_control_sensors_health.contains(propulsion));
        let texts = fly(&mut v, &mut f, 10.0);
        assert!(!v.armed, "{texts:?}");
        assert!(texts.iter().any(|t| t.contains("disarmed")), "{texts:?}");

        let (mut v, mut f) = airborne();
        v.params
            .set_transient(names::AROT_ENABLE, 0.0, &mut f)
            .unwrap();
        f.set_failures(Failures {
            engine: EngineFailure::Total,
            ..Failures::NONE
        })
        .unwrap();
        fly(&mut v, &mut f, 0.05);
        assert_eq!(v.mode, FlightMode::Land);
    }

    #[test]
    fn link_loss_failsafe_is_off_by_default_then_holds_and_returns_in_simulation_time() {
        // Off: silence changes nothing.
        let (mut v, mut f) = airborne();
        gcs_heartbeat(&mut v, &mut f);
        fly(&mut v, &mut f, 30.0);
        assert_eq!(v.mode, FlightMode::Guided);
        // On: hold after FS_GCS_TIMEOUT, RTL after FS_GCS_RTL_DELAY more.
        let (mut v, mut f) = airborne();
        v.params
            .set_transient(names::FS_GCS_ENABLE, 1.0, &mut f)
            .unwrap();
        gcs_heartbeat(&mut v, &mut f);
        let texts = fly(&mut v, &mut f, 4.0);
        assert_eq!(v.mode, FlightMode::Guided, "{texts:?}");
        let texts = fly(&mut v, &mut f, 2.0);
        assert_eq!(v.mode, FlightMode::Loiter);
        assert!(texts.iter().any(|t| t.contains("holding")), "{texts:?}");
        let texts = fly(&mut v, &mut f, 10.0);
        assert_eq!(v.mode, FlightMode::Rtl);
        assert!(texts.iter().any(|t| t.contains("returning")), "{texts:?}");
        // A ground station back: the failsafe ends, the mode stays.
        let out = gcs_heartbeat(&mut v, &mut f);
        assert!(
            out.iter()
                .any(|o| matches!(&o.message, MavMessage::STATUSTEXT(s)
            if s.text.to_str().unwrap_or("").contains("regained")))
        );
        fly(&mut v, &mut f, 20.0);
        assert_eq!(v.mode, FlightMode::Rtl);
    }

    #[test]
    fn arm_takeoff_land_and_auto_disarm() {
        let mut f = PointMass::new();
        let mut v = vehicle(&f, None);
        // take-off while disarmed is denied and changes nothing
        assert_eq!(takeoff(&mut v, &mut f, 10.0), MavResult::MAV_RESULT_DENIED);
        assert!(f.goals_set.is_empty());
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Guided),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_ACCEPTED);
        // a retried arm is accepted and idempotent
        assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_ACCEPTED);
        assert!(v.armed());
        assert_eq!(
            takeoff(&mut v, &mut f, 10.0),
            MavResult::MAV_RESULT_ACCEPTED
        );
        fly(&mut v, &mut f, 1.0);
        let goals = f.goals_set.len();
        assert_eq!(
            takeoff(&mut v, &mut f, 10.0),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(
            f.goals_set.len(),
            goals,
            "a retried take-off sets nothing new"
        );
        let texts = fly(&mut v, &mut f, 5.0);
        assert!(texts.iter().any(|t| t == "Takeoff complete"), "{texts:?}");
        assert!(
            (f.pos_ned_m.z + 10.0).abs() < 0.6,
            "height {}",
            -f.pos_ned_m.z
        );
        assert!(matches!(f.goal, Goal::Hold { .. }));
        // disarming in flight is refused without the force magic
        assert_eq!(
            send(&mut v, &mut f, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, &[]),
            MavResult::MAV_RESULT_DENIED
        );
        // a second take-off while flying is refused
        assert_eq!(takeoff(&mut v, &mut f, 20.0), MavResult::MAV_RESULT_DENIED);
        assert_eq!(
            send(
                &mut v,
                &mut f,
                MavCmd::MAV_CMD_NAV_LAND,
                &[0.0, 0.0, 0.0, NAN, NAN, NAN, NAN]
            ),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(v.mode(), FlightMode::Land);
        let texts = fly(&mut v, &mut f, 6.0);
        assert!(texts.iter().any(|t| t == "Landed: disarmed"), "{texts:?}");
        assert!(!v.armed());
        assert_eq!(f.goal, Goal::Idle);
    }

    #[test]
    fn arming_is_refused_in_the_air_and_in_rtl_land_brake() {
        let mut f = PointMass::new();
        let mut v = vehicle(&f, None);
        for mode in [FlightMode::Land, FlightMode::Brake] {
            assert_eq!(
                set_mode(&mut v, &mut f, mode),
                MavResult::MAV_RESULT_ACCEPTED
            );
            assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_DENIED);
        }
        // forced arming skips the mode check
        assert_eq!(
            send(
                &mut v,
                &mut f,
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                &[1.0, 2989.0]
            ),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert!(v.armed());
        // RTL on the ground is refused
        let mut f = PointMass::new();
        let mut v = vehicle(&f, None);
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Rtl),
            MavResult::MAV_RESULT_DENIED
        );
        f.pos_ned_m.z = -5.0;
        assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_DENIED);
    }

    #[test]
    fn arming_check_zero_skips_the_ground_check_only() {
        let mut f = PointMass::new();
        let mut v = vehicle(&f, None);
        f.pos_ned_m.z = -20.0;
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Guided),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_DENIED);
        v.handle(0.0, GCS, &param_set(names::ARMING_CHECK, 0.0), &mut f);
        assert_eq!(v.params().get(names::ARMING_CHECK), Some(0.0));
        assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_ACCEPTED);
        // the mode check stays
        let mut v = vehicle(&f, None);
        v.handle(0.0, GCS, &param_set(names::ARMING_CHECK, 0.0), &mut f);
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Land),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_DENIED);
    }
}
