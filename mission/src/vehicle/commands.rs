//! COMMAND_LONG and COMMAND_INT: the dispatch and its COMMAND_ACK, and the commands that are
//! not mode changes (CONDITION_YAW and the ROI with the heading steering they start,
//! DO_CHANGE_SPEED, DO_REPOSITION, DO_SET_HOME, message requests and intervals, refusals of
//! absent equipment).

use super::*;

/// Turn rate of a CONDITION_YAW that gives none (deg/s): the guidance's hover yaw-rate limit,
/// which also bounds faster requests.
pub const DEFAULT_YAW_RATE_DEG_S: f64 = 15.0;
/// Closer than this to the ROI (m, horizontally), the heading is kept.
pub(super) const ROI_MIN_DISTANCE_M: f64 = 1.0;

/// A CONDITION_YAW turn: the goal's heading moves from `heading_rad` to `target_rad` at
/// `rate_rad_s` in the direction `direction` (+1 clockwise, −1 anticlockwise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct YawSlew {
    heading_rad: f64,
    target_rad: f64,
    rate_rad_s: f64,
    direction: f64,
}

/// Why a command for equipment this vehicle does not have is refused.
pub(super) fn absent_equipment(command: MavCmd) -> Option<&'static str> {
    use MavCmd::*;
    Some(match command {
        MAV_CMD_DO_FENCE_ENABLE => "there is no geofence on this vehicle",
        MAV_CMD_DO_SET_RELAY | MAV_CMD_DO_REPEAT_RELAY => "there are no relays",
        MAV_CMD_DO_DIGICAM_CONFIGURE
        | MAV_CMD_DO_DIGICAM_CONTROL
        | MAV_CMD_DO_SET_CAM_TRIGG_DIST
        | MAV_CMD_IMAGE_START_CAPTURE
        | MAV_CMD_VIDEO_START_CAPTURE => "there is no camera",
        MAV_CMD_DO_MOUNT_CONTROL
        | MAV_CMD_DO_MOUNT_CONFIGURE
        | MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW => "there is no mount or gimbal",
        MAV_CMD_DO_GRIPPER => "there is no gripper",
        MAV_CMD_DO_PARACHUTE => "there is no parachute",
        MAV_CMD_DO_WINCH => "there is no winch",
        _ => return None,
    })
}

/// A command's name without the `MAV_CMD_` prefix.
pub(super) fn command_name(command: MavCmd) -> String {
    let name = format!("{command:?}");
    name.strip_prefix("MAV_CMD_").unwrap_or(&name).to_string()
}

impl Vehicle {
    pub(super) fn command(
        &mut self,
        from: Address,
        cmd: &Command,
        flight: &mut dyn FlightSystem,
        out: &mut Vec<Outgoing>,
    ) {
        let mut follow_up = None;
        let mut extra = None;
        let (result, why) = match cmd.command {
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => self.arm_disarm(cmd, flight),
            MavCmd::MAV_CMD_NAV_TAKEOFF => self.takeoff(cmd, flight),
            MavCmd::MAV_CMD_NAV_LAND => self.land(flight),
            MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH => self.set_mode(FlightMode::Rtl, flight),
            MavCmd::MAV_CMD_DO_SET_MODE => {
                let base = cmd.params[0];
                if open(base) || (base as u32) & 1 == 0 {
                    denied("DO_SET_MODE: param1 lacks MAV_MODE_FLAG_CUSTOM_MODE_ENABLED")
                } else {
                    self.set_mode_number(f64::from(cmd.params[1]), flight)
                }
            }
            MavCmd::MAV_CMD_DO_CHANGE_SPEED => self.change_speed(cmd, flight),
            MavCmd::MAV_CMD_DO_REPOSITION => self.reposition(cmd, flight),
            MavCmd::MAV_CMD_DO_SET_HOME => {
                let r = self.set_home(cmd, flight);
                if r.0 == MavResult::MAV_RESULT_ACCEPTED {
                    follow_up = Some((Destination::Broadcast, HOME_POSITION_DATA::ID));
                }
                r
            }
            MavCmd::MAV_CMD_MISSION_START => {
                let first = cmd.params[0];
                if !self.has_mission() {
                    denied("MISSION_START refused: no mission")
                } else if !self.armed {
                    denied("MISSION_START refused: disarmed")
                } else {
                    let from = if open(first) || first < 1.0 {
                        1
                    } else {
                        first as u16
                    };
                    self.start_mission(from, flight);
                    accepted()
                }
            }
            MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT => {
                let seq = cmd.params[0];
                if !whole(seq) {
                    denied(format!("DO_SET_MISSION_CURRENT: {seq} is not an item"))
                } else {
                    match self.set_current(seq as u16, flight) {
                        Ok(()) => {
                            follow_up = Some((Destination::Broadcast, MISSION_CURRENT_DATA::ID));
                            accepted()
                        }
                        Err(why) => denied(why.to_string()),
                    }
                }
            }
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => {
                let id = cmd.params[0];
                if !whole(id) {
                    denied(format!(
                        "SET_MESSAGE_INTERVAL: message id {id} is not an id"
                    ))
                } else {
                    match self.scheduler.set_interval_us(
                        id as u32,
                        cmd.params[1],
                        flight.state().time_s,
                    ) {
                        Ok(()) => accepted(),
                        Err(e @ streams::IntervalError::NotStreamed(_)) => {
                            unsupported(e.to_string())
                        }
                        Err(e) => denied(e.to_string()),
                    }
                }
            }
            MavCmd::MAV_CMD_REQUEST_MESSAGE => {
                let id = cmd.params[0];
                let known = whole(id)
                    && (id as u32 == AUTOPILOT_VERSION_DATA::ID
                        || self.scheduler.streams(id as u32));
                if known {
                    follow_up = Some((Destination::To(from), id as u32));
                    accepted()
                } else {
                    unsupported(format!("REQUEST_MESSAGE: message {id} is not available"))
                }
            }
            MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => {
                follow_up = Some((Destination::To(from), AUTOPILOT_VERSION_DATA::ID));
                accepted()
            }
            MavCmd::MAV_CMD_GET_HOME_POSITION => {
                follow_up = Some((Destination::To(from), HOME_POSITION_DATA::ID));
                accepted()
            }
            MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL => {
                let id = cmd.params[0];
                if !(whole(id) && id <= 65_535.0) {
                    denied(format!(
                        "GET_MESSAGE_INTERVAL: message id {id} is not an id"
                    ))
                } else {
                    let id = id as u32;
                    // As the message defines: −1 stopped, 0 not available, else the interval.
                    let interval_us = if self.scheduler.streams(id) {
                        self.scheduler
                            .interval_s(id)
                            .map_or(-1, |s| (s * 1e6).round() as i32)
                    } else {
                        0
                    };
                    extra = Some(MavMessage::MESSAGE_INTERVAL(MESSAGE_INTERVAL_DATA {
                        interval_us,
                        message_id: id as u16,
                    }));
                    accepted()
                }
            }
            MavCmd::MAV_CMD_CONDITION_YAW => self.condition_yaw(cmd, flight),
            MavCmd::MAV_CMD_DO_SET_ROI | MavCmd::MAV_CMD_DO_SET_ROI_LOCATION => self.set_roi(cmd),
            MavCmd::MAV_CMD_DO_SET_ROI_NONE => {
                self.roi_ned_m = None;
                accepted()
            }
            // As ArduCopter: loiter here, i.e. switch to LOITER.
            MavCmd::MAV_CMD_NAV_LOITER_UNLIM => self.set_mode(FlightMode::Loiter, flight),
            MavCmd::MAV_CMD_DO_SET_SERVO | MavCmd::MAV_CMD_DO_REPEAT_SERVO => denied(format!(
                "{}: refused, servos 1-6 are the flight controls, driven by the SCAS; there \
                 are no others",
                command_name(cmd.command)
            )),
            other => match absent_equipment(other) {
                Some(why) => unsupported(format!("{}: unsupported, {why}", command_name(other))),
                None => (MavResult::MAV_RESULT_UNSUPPORTED, None),
            },
        };
        out.push(Outgoing {
            destination: Destination::To(from),
            message: MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
                command: cmd.command,
                result,
                progress: 0,
                result_param2: 0,
                target_system: from.system_id,
                target_component: from.component_id,
            }),
        });
        if let Some(why) = why {
            out.extend(self.warning(&why.to_string()));
        }
        if let Some(message) = extra {
            out.push(Outgoing {
                destination: Destination::To(from),
                message,
            });
        }
        if let Some((destination, id)) = follow_up {
            let message = if id == AUTOPILOT_VERSION_DATA::ID {
                telemetry::autopilot_version(self.config.system_id)
            } else {
                self.snapshot_message(flight, id)
            };
            out.push(Outgoing {
                destination,
                message,
            });
        }
    }

    /// CONDITION_YAW: p1 angle (deg, 0–360), p2 rate (deg/s, 0 = [`DEFAULT_YAW_RATE_DEG_S`]),
    /// p3 direction (−1 anticlockwise, 0 shortest, 1 clockwise), p4 0 absolute or 1 relative
    /// to the current heading (clockwise unless p3 = −1), as ArduCopter reads them. Ends an ROI.
    pub(super) fn condition_yaw(&mut self, cmd: &Command, flight: &mut dyn FlightSystem) -> Reply {
        let [angle, rate, direction, relative] = cmd.params;
        if !(0.0..=360.0).contains(&angle) {
            return denied(format!("CONDITION_YAW: angle {angle} outside 0..=360 deg"));
        }
        if !(open(rate) || (0.0..=360.0).contains(&rate)) {
            return denied(format!("CONDITION_YAW: rate {rate} outside 0..=360 deg/s"));
        }
        let direction = if open(direction) { 0.0 } else { direction };
        if ![-1.0, 0.0, 1.0].contains(&direction) {
            return denied(format!(
                "CONDITION_YAW: direction {direction} is not -1, 0 or 1"
            ));
        }
        if !(relative == 0.0 || relative == 1.0) {
            return denied(format!("CONDITION_YAW: param4 {relative} is not 0 or 1"));
        }
        if self.mode == FlightMode::Auto {
            return denied("CONDITION_YAW refused in AUTO: the mission items give the heading");
        }
        if let Err(why) = self.flying(flight) {
            return denied(format!("CONDITION_YAW {why}"));
        }
        let heading = match flight.goal() {
            Goal::Hold { heading_rad, .. }
            | Goal::GoTo { heading_rad, .. }
            | Goal::Velocity { heading_rad, .. } => {
                heading_rad.unwrap_or_else(|| flight.state().euler_rad().2)
            }
            _ => return denied("CONDITION_YAW refused: taking off or landing"),
        };
        let angle = f64::from(angle).to_radians();
        let tau = std::f64::consts::TAU;
        let (target, direction) = if relative == 1.0 {
            let sign = if direction < 0.0 { -1.0 } else { 1.0 };
            (heading + sign * angle, sign)
        } else {
            let cw = (angle - heading).rem_euclid(tau);
            let sign = match direction {
                d if d > 0.0 => 1.0,
                d if d < 0.0 => -1.0,
                _ if cw <= std::f64::consts::PI => 1.0,
                _ => -1.0,
            };
            let turn = if sign > 0.0 { cw } else { cw - tau };
            (heading + turn, sign)
        };
        let rate = if open(rate) || rate == 0.0 {
            DEFAULT_YAW_RATE_DEG_S
        } else {
            f64::from(rate)
        };
        self.roi_ned_m = None;
        self.yaw_slew = Some(YawSlew {
            heading_rad: heading,
            target_rad: target,
            rate_rad_s: rate.to_radians(),
            direction,
        });
        accepted()
    }

    /// DO_SET_ROI (p1 MAV_ROI: 0 or 3 with a location) and DO_SET_ROI_LOCATION (p5–p7):
    /// the heading points at the location while flying; latitude and longitude 0 clear it, as
    /// ArduCopter reads them.
    pub(super) fn set_roi(&mut self, cmd: &Command) -> Reply {
        let name = command_name(cmd.command);
        if cmd.command == MavCmd::MAV_CMD_DO_SET_ROI {
            let mode = cmd.params[0];
            if !(open(mode) || mode == 0.0 || mode == 3.0) {
                return unsupported(format!(
                    "{name}: ROI mode {mode} unsupported, only a location (3)"
                ));
            }
        }
        let (lat, lon, ..) = match cmd.global() {
            Ok(g) => g,
            Err(e) => {
                return unsupported(format!("{name}: {e}"));
            }
        };
        let unset = |v: f64| v.is_nan() || v == 0.0;
        if unset(lat) && unset(lon) {
            self.roi_ned_m = None;
            return accepted();
        }
        if !(lat.is_finite() && lon.is_finite() && lat.abs() <= 90.0 && lon.abs() <= 180.0) {
            return denied(format!("{name}: {lat}, {lon} is not a position"));
        }
        let ned = self.config.origin.to_ned(&Geodetic {
            lat_deg: lat,
            lon_deg: lon,
            alt_m: self.home.position.alt_m,
        });
        if let Err(why) = within_reach(&ned) {
            return denied(format!("{name}: {why}"));
        }
        self.yaw_slew = None;
        self.roi_ned_m = Some(ned);
        accepted()
    }

    /// After a step: the CONDITION_YAW turn moved on, or the heading pointed at the ROI, in the
    /// goal flown (hold, go-to, velocity).
    pub(super) fn steer_heading(&mut self, flight: &mut dyn FlightSystem) {
        let state = flight.state();
        let heading = if let Some(slew) = &mut self.yaw_slew {
            let left = (slew.target_rad - slew.heading_rad) * slew.direction;
            let step = slew.rate_rad_s * flight.period_s();
            let heading = if left <= step {
                let target = slew.target_rad;
                self.yaw_slew = None;
                target
            } else {
                slew.heading_rad += slew.direction * step;
                slew.heading_rad
            };
            Some(wrap_pi(heading))
        } else if let Some(roi) = self.roi_ned_m {
            let d = roi - state.pos_ned_m;
            (d.xy().norm() > ROI_MIN_DISTANCE_M).then(|| d.y.atan2(d.x))
        } else {
            None
        };
        let Some(h) = heading else {
            return;
        };
        let goal = match flight.goal() {
            Goal::Hold { position_ned_m, .. } => Goal::Hold {
                position_ned_m,
                heading_rad: Some(h),
            },
            Goal::GoTo {
                position_ned_m,
                cruise_speed_m_s,
                exit_speed_m_s,
                ..
            } => Goal::GoTo {
                position_ned_m,
                cruise_speed_m_s,
                exit_speed_m_s,
                heading_rad: Some(h),
            },
            Goal::Velocity {
                velocity_ned_m_s, ..
            } => Goal::Velocity {
                velocity_ned_m_s,
                heading_rad: Some(h),
            },
            _ => return,
        };
        self.set_goal(flight, goal);
    }

    pub(super) fn change_speed(&mut self, cmd: &Command, flight: &mut dyn FlightSystem) -> Reply {
        let [kind, speed, ..] = cmd.params;
        if !(open(kind) || kind == 0.0 || kind == 1.0) {
            return unsupported(format!(
                "DO_CHANGE_SPEED type {kind}: only air (0) and ground (1) speed"
            ));
        }
        if open(speed) || speed == -1.0 || speed == -2.0 {
            return accepted();
        }
        let max = self.params.vehicle(names::SPEED_MAX);
        let speed = f64::from(speed);
        if !(speed > 0.0 && speed <= max) {
            return denied(format!("speed {speed} m/s outside 0..={max}"));
        }
        self.cruise_speed_m_s = speed;
        if let Goal::GoTo {
            position_ned_m,
            exit_speed_m_s,
            heading_rad,
            ..
        } = flight.goal()
        {
            self.set_goal(
                flight,
                Goal::GoTo {
                    position_ned_m,
                    cruise_speed_m_s: speed,
                    exit_speed_m_s,
                    heading_rad,
                },
            );
        }
        accepted()
    }

    pub(super) fn reposition(&mut self, cmd: &Command, flight: &mut dyn FlightSystem) -> Reply {
        if let Err(why) = self.flying(flight) {
            return denied(format!("DO_REPOSITION {why}"));
        }
        let [speed, _flags, _, yaw_deg] = cmd.params;
        let max = self.params.vehicle(names::SPEED_MAX);
        let speed = if open(speed) || speed <= 0.0 {
            self.cruise_speed_m_s
        } else {
            f64::from(speed)
        };
        if speed > max {
            return denied(format!("DO_REPOSITION speed {speed} m/s above {max}"));
        }
        let (lat, lon, z, alt_ref) = match cmd.global() {
            Ok(g) => g,
            Err(e) => return unsupported(e.to_string()),
        };
        let state = flight.state();
        let here = self.config.origin.to_geodetic(&state.pos_ned_m);
        let target = Geodetic {
            lat_deg: if lat.is_nan() { here.lat_deg } else { lat },
            lon_deg: if lon.is_nan() { here.lon_deg } else { lon },
            alt_m: if open(z) {
                here.alt_m
            } else {
                self.altitude_amsl(alt_ref, f64::from(z))
            },
        };
        let position = match self.target_ned(&target) {
            Ok(p) => p,
            Err(why) => return denied(why.to_string()),
        };
        if !(open(yaw_deg) || yaw_deg.is_finite()) {
            return denied(format!("DO_REPOSITION yaw {yaw_deg} is not a heading"));
        }
        let heading = (!open(yaw_deg)).then(|| f64::from(yaw_deg).to_radians());
        self.enter_guided();
        if heading.is_some() {
            self.yaw_slew = None;
            self.roi_ned_m = None;
        }
        self.set_goal(
            flight,
            Goal::GoTo {
                position_ned_m: position,
                cruise_speed_m_s: speed,
                exit_speed_m_s: 0.0,
                heading_rad: heading,
            },
        );
        accepted()
    }

    pub(super) fn set_home(&mut self, cmd: &Command, flight: &mut dyn FlightSystem) -> Reply {
        let state = flight.state();
        let position = if cmd.params[0] == 1.0 {
            self.config.origin.to_geodetic(&state.pos_ned_m)
        } else {
            let (lat, lon, z, alt_ref) = match cmd.global() {
                Ok(g) => g,
                Err(e) => return unsupported(e.to_string()),
            };
            let alt = if open(z) {
                f64::NAN
            } else {
                self.altitude_amsl(alt_ref, f64::from(z))
            };
            let p = Geodetic {
                lat_deg: lat,
                lon_deg: lon,
                alt_m: alt,
            };
            if !(p.lat_deg.is_finite()
                && p.lon_deg.is_finite()
                && p.alt_m.is_finite()
                && p.lat_deg.abs() <= 90.0
                && p.lon_deg.abs() <= 180.0)
            {
                return denied("DO_SET_HOME: latitude, longitude and altitude needed");
            }
            if let Err(why) = within_reach(&self.config.origin.to_ned(&p)) {
                return denied(format!("DO_SET_HOME: {why}"));
            }
            p
        };
        self.home = Home {
            position,
            pos_ned_m: self.config.origin.to_ned(&position),
        };
        self.executor.set_home(position);
        accepted()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::test_support::*;

    #[test]
    fn every_command_gets_an_honest_ack() {
        let (mut v, mut f) = airborne();
        use MavCmd::*;
        use MavResult::*;
        let cases: [(MavCmd, &[f32], MavResult); 17] = [
            (MAV_CMD_DO_SET_MODE, &[1.0, 1.0], MAV_RESULT_UNSUPPORTED),
            (MAV_CMD_DO_SET_MODE, &[0.0, 4.0], MAV_RESULT_DENIED),
            (MAV_CMD_DO_SET_MODE, &[1.0, 4.0], MAV_RESULT_ACCEPTED),
            (
                MAV_CMD_DO_CHANGE_SPEED,
                &[1.0, 80.0, -1.0],
                MAV_RESULT_DENIED,
            ),
            (
                MAV_CMD_DO_CHANGE_SPEED,
                &[1.0, 30.0, -1.0],
                MAV_RESULT_ACCEPTED,
            ),
            (
                MAV_CMD_DO_CHANGE_SPEED,
                &[1.0, NAN, -1.0],
                MAV_RESULT_ACCEPTED,
            ),
            (
                MAV_CMD_DO_CHANGE_SPEED,
                &[2.0, 3.0, -1.0],
                MAV_RESULT_UNSUPPORTED,
            ),
            (
                MAV_CMD_SET_MESSAGE_INTERVAL,
                &[30.0, 20000.0],
                MAV_RESULT_ACCEPTED,
            ),
            (
                MAV_CMD_SET_MESSAGE_INTERVAL,
                &[147.0, 20000.0],
                MAV_RESULT_UNSUPPORTED,
            ),
            (
                MAV_CMD_SET_MESSAGE_INTERVAL,
                &[30.0, 5.0],
                MAV_RESULT_DENIED,
            ),
            (MAV_CMD_REQUEST_MESSAGE, &[148.0], MAV_RESULT_ACCEPTED),
            (MAV_CMD_REQUEST_MESSAGE, &[9999.0], MAV_RESULT_UNSUPPORTED),
            (
                MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
                &[1.0],
                MAV_RESULT_ACCEPTED,
            ),
            (MAV_CMD_GET_HOME_POSITION, &[], MAV_RESULT_ACCEPTED),
            (MAV_CMD_DO_SET_HOME, &[1.0], MAV_RESULT_ACCEPTED),
            (
                MAV_CMD_DO_SET_HOME,
                &[0.0, 0.0, 0.0, 0.0, NAN, NAN, NAN],
                MAV_RESULT_DENIED,
            ),
            (MAV_CMD_DO_FLIGHTTERMINATION, &[1.0], MAV_RESULT_UNSUPPORTED),
        ];
        for (cmd, p, expected) in cases {
            assert_eq!(send(&mut v, &mut f, cmd, p), expected, "{cmd:?} {p:?}");
        }
        assert_eq!(v.cruise_speed_m_s(), 30.0, "NaN speed kept the last one");
        // REQUEST_MESSAGE answers with the message, to the requester, after the ACK
        let out = command(&mut v, &mut f, MAV_CMD_REQUEST_MESSAGE, &[148.0]);
        let version = out.iter().find_map(|o| match &o.message {
            MavMessage::AUTOPILOT_VERSION(a) => Some((o.destination, a.clone())),
            _ => None,
        });
        let (dest, version) = version.expect("AUTOPILOT_VERSION");
        assert_eq!(dest, Destination::To(GCS));
        assert!(
            version
                .capabilities
                .contains(MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_INT)
        );
        assert!(
            !version
                .capabilities
                .contains(MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET)
        );
        assert_eq!(
            &version.flight_custom_version,
            telemetry::CUSTOM_VERSION_TAG
        );
        // commands for another system are ignored
        let mut other = long(MAV_CMD_NAV_LAND, &[]);
        if let MavMessage::COMMAND_LONG(c) = &mut other {
            c.target_system = 7;
        }
        assert!(v.handle(0.0, GCS, &other, &mut f).is_empty());
        // RTL flies home and lands
        assert_eq!(
            send(&mut v, &mut f, MAV_CMD_NAV_RETURN_TO_LAUNCH, &[]),
            MAV_RESULT_ACCEPTED
        );
        assert_eq!(v.mode(), FlightMode::Rtl);
        let texts = fly(&mut v, &mut f, 40.0);
        assert!(!v.armed(), "{texts:?} {:?}", f.goal);
    }

    #[test]
    fn condition_yaw_slews_at_its_rate_in_its_direction() {
        let (mut v, mut f) = airborne();
        let start = goal_heading(&f);
        assert!(start.abs() < 1e-9, "{start}");
        // absolute 90° clockwise at 10°/s: 10° after 1 s, there after 9 s more
        assert_eq!(
            send(
                &mut v,
                &mut f,
                MavCmd::MAV_CMD_CONDITION_YAW,
                &[90.0, 10.0, 1.0]
            ),
            MavResult::MAV_RESULT_ACCEPTED
        );
        fly(&mut v, &mut f, 1.0);
        assert!(
            (goal_heading(&f).to_degrees() - 10.0).abs() < 0.5,
            "{}",
            goal_heading(&f).to_degrees()
        );
        fly(&mut v, &mut f, 9.5);
        assert!((goal_heading(&f).to_degrees() - 90.0).abs() < 1e-6);
        // absolute 0° anticlockwise: the short way (90° back) at the default rate
        send(
            &mut v,
            &mut f,
            MavCmd::MAV_CMD_CONDITION_YAW,
            &[0.0, 0.0, -1.0],
        );
        fly(&mut v, &mut f, 1.0);
        let h = goal_heading(&f).to_degrees();
        assert!((h - (90.0 - DEFAULT_YAW_RATE_DEG_S)).abs() < 0.5, "{h}");
        fly(&mut v, &mut f, 6.0);
        assert!(goal_heading(&f).abs() < 1e-6);
        // absolute 90° anticlockwise from 0°: the long way round, through 270°
        send(
            &mut v,
            &mut f,
            MavCmd::MAV_CMD_CONDITION_YAW,
            &[90.0, 30.0, -1.0],
        );
        fly(&mut v, &mut f, 3.0);
        assert!(
            (goal_heading(&f).to_degrees() + 90.0).abs() < 1.0,
            "{}",
            goal_heading(&f).to_degrees()
        );
        fly(&mut v, &mut f, 7.0);
        assert!((goal_heading(&f).to_degrees() - 90.0).abs() < 1e-6);
        // relative 45° anticlockwise
        send(
            &mut v,
            &mut f,
            MavCmd::MAV_CMD_CONDITION_YAW,
            &[45.0, 0.0, -1.0, 1.0],
        );
        fly(&mut v, &mut f, 5.0);
        assert!((goal_heading(&f).to_degrees() - 45.0).abs() < 1e-6);
        // bad fields are refused and change nothing
        for p in [
            [361.0, 0.0, 0.0, 0.0],
            [10.0, -1.0, 0.0, 0.0],
            [10.0, 0.0, 2.0, 0.0],
            [10.0, 0.0, 0.0, 3.0],
        ] {
            assert_eq!(
                send(&mut v, &mut f, MavCmd::MAV_CMD_CONDITION_YAW, &p),
                MavResult::MAV_RESULT_DENIED,
                "{p:?}"
            );
        }
        fly(&mut v, &mut f, 1.0);
        assert!((goal_heading(&f).to_degrees() - 45.0).abs() < 1e-6);
    }

    #[test]
    fn roi_points_the_heading_while_flying_until_cleared() {
        let (mut v, mut f) = airborne();
        let east = origin().to_geodetic(&Vector3::new(0.0, 300.0, 0.0));
        assert_eq!(
            send(
                &mut v,
                &mut f,
                MavCmd::MAV_CMD_DO_SET_ROI_LOCATION,
                &[0.0, 0.0, 0.0, 0.0, east.lat_deg as f32, east.lon_deg as f32]
            ),
            MavResult::MAV_RESULT_ACCEPTED
        );
        fly(&mut v, &mut f, 0.1);
        assert!((goal_heading(&f).to_degrees() - 90.0).abs() < 0.5);
        // flying north of it, the heading follows the ROI (south-east)
        f.pos_ned_m = Vector3::new(300.0, 0.0, -10.0);
        fly(&mut v, &mut f, 0.1);
        let h = goal_heading(&f).to_degrees();
        assert!((h - 135.0).abs() < 1.0, "{h}");
        // ROI modes other than a location are unsupported; all zeros clears it
        assert_eq!(
            send(
                &mut v,
                &mut f,
                MavCmd::MAV_CMD_DO_SET_ROI,
                &[4.0, 0.0, 0.0, 0.0, 1.0, 1.0]
            ),
            MavResult::MAV_RESULT_UNSUPPORTED
        );
        assert_eq!(
            send(&mut v, &mut f, MavCmd::MAV_CMD_DO_SET_ROI, &[]),
            MavResult::MAV_RESULT_ACCEPTED
        );
        let before = f.goal;
        fly(&mut v, &mut f, 0.1);
        assert_eq!(
            goal_heading(&f),
            match before {
                Goal::Hold { heading_rad, .. } => heading_rad.unwrap(),
                g => panic!("{g:?}"),
            }
        );
        // a mode change ends an ROI
        send(
            &mut v,
            &mut f,
            MavCmd::MAV_CMD_DO_SET_ROI_LOCATION,
            &[0.0, 0.0, 0.0, 0.0, east.lat_deg as f32, east.lon_deg as f32],
        );
        assert_eq!(
            send(&mut v, &mut f, MavCmd::MAV_CMD_NAV_LOITER_UNLIM, &[]),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(v.mode(), FlightMode::Loiter);
        let held = goal_heading(&f);
        fly(&mut v, &mut f, 0.5);
        assert_eq!(goal_heading(&f), held);
    }

    #[test]
    fn message_intervals_equipment_refusals_and_legacy_guided_items() {
        let (mut v, mut f) = airborne();
        let interval = |v: &mut Vehicle, f: &mut PointMass, id: f32| {
            let out = command(v, f, MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL, &[id]);
            assert_eq!(
                ack(&out, MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL),
                MavResult::MAV_RESULT_ACCEPTED
            );
            out.iter()
                .find_map(|o| match &o.message {
                    MavMessage::MESSAGE_INTERVAL(m) => {
                        assert_eq!(o.destination, Destination::To(GCS));
                        Some((m.message_id, m.interval_us))
                    }
                    _ => None,
                })
                .expect("MESSAGE_INTERVAL")
        };
        assert_eq!(interval(&mut v, &mut f, 30.0), (30, 100_000));
        assert_eq!(interval(&mut v, &mut f, 193.0), (193, 500_000));
        assert_eq!(interval(&mut v, &mut f, 147.0), (147, 0));
        send(
            &mut v,
            &mut f,
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            &[30.0, -1.0],
        );
        assert_eq!(interval(&mut v, &mut f, 30.0), (30, -1));
        // no servos, relays, fence: refused with the reason
        let out = command(&mut v, &mut f, MavCmd::MAV_CMD_DO_SET_SERVO, &[9.0, 1500.0]);
        assert_eq!(
            ack(&out, MavCmd::MAV_CMD_DO_SET_SERVO),
            MavResult::MAV_RESULT_DENIED
        );
        assert!(
            texts(&out).concat().contains("SET_SERVO"),
            "{:?}",
            texts(&out)
        );
        let out = command(&mut v, &mut f, MavCmd::MAV_CMD_DO_FENCE_ENABLE, &[1.0]);
        assert_eq!(
            ack(&out, MavCmd::MAV_CMD_DO_FENCE_ENABLE),
            MavResult::MAV_RESULT_UNSUPPORTED
        );
        assert!(texts(&out).concat().contains("geofence"));
        // the legacy MISSION_ITEM with current = 2 (dronekit's simple_goto) is a go-to
        let target = origin().to_geodetic(&Vector3::new(50.0, -30.0, 0.0));
        let item = |command| {
            MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
                target_system: 0,
                target_component: 0,
                seq: 0,
                frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
                command,
                current: 2,
                autocontinue: 0,
                x: target.lat_deg as f32,
                y: target.lon_deg as f32,
                z: 15.0,
                ..MISSION_ITEM_DATA::DEFAULT
            })
        };
        let mission_ack = |out: &[Outgoing]| {
            out.iter()
                .find_map(|o| match &o.message {
                    MavMessage::MISSION_ACK(a) => Some(a.mavtype),
                    _ => None,
                })
                .expect("MISSION_ACK")
        };
        let out = v.handle(0.0, GCS, &item(MavCmd::MAV_CMD_NAV_LAND), &mut f);
        assert_eq!(mission_ack(&out), MavMissionResult::MAV_MISSION_UNSUPPORTED);
        let out = v.handle(0.0, GCS, &item(MavCmd::MAV_CMD_NAV_WAYPOINT), &mut f);
        assert_eq!(mission_ack(&out), MavMissionResult::MAV_MISSION_ACCEPTED);
        match f.goal {
            Goal::GoTo { position_ned_m, .. } => {
                // f32 degrees: a few decimetres
                assert!(
                    (position_ned_m - Vector3::new(50.0, -30.0, -15.0)).norm() < 1.0,
                    "{position_ned_m}"
                )
            }
            g => panic!("{g:?}"),
        }
        // the stored mission was not touched
        assert_eq!(v.mission().len(), 0);
    }

    #[test]
    fn reposition_is_a_guided_goto_and_holds_switch_to_hold() {
        let (mut v, mut f) = airborne();
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Loiter),
            MavResult::MAV_RESULT_ACCEPTED
        );
        let here = f.pos_ned_m;
        match f.goal {
            Goal::Hold { position_ned_m, .. } => assert!((position_ned_m - here).norm() < 1e-9),
            g => panic!("LOITER holds, not {g:?}"),
        }
        let target = origin().to_geodetic(&Vector3::new(100.0, 50.0, -20.0));
        let mut cmd = long(
            MavCmd::MAV_CMD_DO_REPOSITION,
            &[15.0, 1.0, 0.0, NAN, 0.0, 0.0, target.alt_m as f32],
        );
        if let MavMessage::COMMAND_LONG(c) = &mut cmd {
            c.param5 = target.lat_deg as f32;
            c.param6 = target.lon_deg as f32;
        }
        let out = v.handle(0.0, GCS, &cmd, &mut f);
        assert_eq!(
            ack(&out, MavCmd::MAV_CMD_DO_REPOSITION),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(v.mode(), FlightMode::Guided);
        match f.goal {
            Goal::GoTo {
                position_ned_m,
                cruise_speed_m_s,
                ..
            } => {
                // f32 degrees: about a metre of resolution
                assert!((position_ned_m - Vector3::new(100.0, 50.0, -20.0)).norm() < 2.0);
                assert_eq!(cruise_speed_m_s, 15.0);
            }
            g => panic!("DO_REPOSITION flies a go-to, not {g:?}"),
        }
        // above the envelope: denied, goal unchanged
        let before = f.goal;
        let out = command(
            &mut v,
            &mut f,
            MavCmd::MAV_CMD_DO_REPOSITION,
            &[80.0, 1.0, 0.0, NAN, NAN, NAN, NAN],
        );
        assert_eq!(
            ack(&out, MavCmd::MAV_CMD_DO_REPOSITION),
            MavResult::MAV_RESULT_DENIED
        );
        assert_eq!(f.goal, before);
    }
}
