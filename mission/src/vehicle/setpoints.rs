//! GUIDED targets: SET_POSITION_TARGET_LOCAL_NED / _GLOBAL_INT setpoints (go-to, velocity with
//! its timeout, heading) and guided go-to items (MISSION_ITEM_INT / MISSION_ITEM with current =
//! 2), with the checks every target passes (a position, above the ground, within reach).

use super::*;
use crate::wire::{SetpointPosition, SetpointVelocity};
use std::fmt;

/// Farthest a target or home may lie from the origin horizontally (m): the NED tangent plane
/// serves a flight's neighbourhood.
pub(super) const REACH_M: f64 = 1.0e6;
/// Highest a target or home may lie above the origin (m).
pub(super) const CEILING_M: f64 = 1.0e4;

/// Why a target position is refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum TargetError {
    /// Latitude outside −90..=90°, longitude outside −180..=180°, or a number not finite.
    NotAPosition {
        lat_deg: f64,
        lon_deg: f64,
        alt_m: f64,
    },
    /// Below the ground (m down from it).
    BelowGround { down_m: f64 },
    /// Farther than [`REACH_M`] from the origin or higher than [`CEILING_M`] above it.
    OutOfReach { distance_m: f64, up_m: f64 },
}

impl fmt::Display for TargetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NotAPosition {
                lat_deg,
                lon_deg,
                alt_m,
            } => write!(
                f,
                "target {lat_deg:.7}, {lon_deg:.7}, {alt_m} m is not a position"
            ),
            Self::BelowGround { down_m } => write!(f, "target {down_m:.1} m below the ground"),
            Self::OutOfReach { distance_m, up_m } => write!(
                f,
                "target {distance_m:.0} m away and {up_m:.0} m up: beyond {REACH_M} m or \
                 {CEILING_M} m"
            ),
        }
    }
}

pub(super) fn within_reach(ned: &Vector3<f64>) -> Result<(), TargetError> {
    if ned.xy().norm() > REACH_M || -ned.z > CEILING_M {
        Err(TargetError::OutOfReach {
            distance_m: ned.xy().norm(),
            up_m: -ned.z,
        })
    } else {
        Ok(())
    }
}

/// Why a setpoint is refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum SetpointError {
    /// A frame the message does not take.
    Frame(FrameError),
    /// Setpoints are flown in GUIDED only.
    NotGuided(FlightMode),
    NotFlying(NotFlying),
    YawNotFinite,
    PositionNotFinite,
    VelocityNotFinite,
    Target(TargetError),
    /// Faster than SPEED_MAX (m/s).
    TooFast {
        speed_m_s: f64,
        max_m_s: f64,
    },
    /// A type_mask that asks for neither a whole position, nor a whole velocity, nor a yaw
    /// alone.
    Mask(u16),
}

impl fmt::Display for SetpointError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Frame(e @ FrameError::NotLocal(_)) => write!(f, "{e}"),
            Self::Frame(e @ FrameError::NotGlobal(_)) => {
                write!(f, "SET_POSITION_TARGET_GLOBAL_INT: {e}")
            }
            Self::NotGuided(mode) => write!(f, "setpoint ignored in {}", mode.name()),
            Self::NotFlying(e) => write!(f, "setpoint {e}"),
            Self::YawNotFinite => write!(f, "setpoint refused: yaw not finite"),
            Self::PositionNotFinite => write!(f, "setpoint refused: position not finite"),
            Self::VelocityNotFinite => write!(f, "setpoint refused: velocity not finite"),
            Self::Target(e) => write!(f, "setpoint refused: {e}"),
            Self::TooFast { speed_m_s, max_m_s } => {
                write!(f, "setpoint refused: {speed_m_s:.1} m/s above {max_m_s}")
            }
            Self::Mask(mask) => write!(
                f,
                "setpoint refused: type_mask {mask:#06x} needs x, y, z or vx, vy, vz together"
            ),
        }
    }
}

/// Why a guided go-to item is refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum GuidedError {
    NotGuided(FlightMode),
    NotFlying(NotFlying),
    Frame(FrameError),
    Target(TargetError),
}

impl fmt::Display for GuidedError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotGuided(mode) => write!(f, "guided go-to ignored in {}", mode.name()),
            Self::NotFlying(e) => write!(f, "guided go-to {e}"),
            Self::Frame(e) => write!(f, "{e}"),
            Self::Target(e) => write!(f, "{e}"),
        }
    }
}

impl Vehicle {
    /// Altitude above mean sea level of an altitude (m) counted from `reference`.
    pub(super) fn altitude_amsl(&self, reference: AltitudeRef, alt_m: f64) -> f64 {
        match reference {
            AltitudeRef::Msl => alt_m,
            AltitudeRef::Home => self.home.position.alt_m + alt_m,
            // The ground is flat at the origin's altitude.
            AltitudeRef::Terrain => self.config.origin.origin().alt_m + alt_m,
        }
    }

    /// The NED position of a geodetic target, refused when not finite, outside the latitude
    /// and longitude ranges or below the ground.
    pub(super) fn target_ned(&self, target: &Geodetic) -> Result<Vector3<f64>, TargetError> {
        if !(target.lat_deg.is_finite()
            && target.lon_deg.is_finite()
            && target.alt_m.is_finite()
            && target.lat_deg.abs() <= 90.0
            && target.lon_deg.abs() <= 180.0)
        {
            return Err(TargetError::NotAPosition {
                lat_deg: target.lat_deg,
                lon_deg: target.lon_deg,
                alt_m: target.alt_m,
            });
        }
        let ned = self.config.origin.to_ned(target);
        self.check_height(&ned)?;
        Ok(ned)
    }

    /// A target below the ground, above [`CEILING_M`] or farther than [`REACH_M`] from the
    /// origin is refused.
    pub(super) fn check_height(&self, ned: &Vector3<f64>) -> Result<(), TargetError> {
        if ned.z > 0.0 {
            Err(TargetError::BelowGround { down_m: ned.z })
        } else {
            within_reach(ned)
        }
    }

    /// A setpoint's position in NED (m): offsets from the aircraft, body offsets along its
    /// heading (x forward, y right), geodetic positions checked as every target.
    fn setpoint_position(
        &self,
        position: &SetpointPosition,
        flight: &dyn FlightSystem,
    ) -> Result<Vector3<f64>, SetpointError> {
        let state = flight.state();
        Ok(match *position {
            SetpointPosition::Ned(p) => p,
            SetpointPosition::OffsetNed(p) => state.pos_ned_m + p,
            SetpointPosition::OffsetBody(p) => state.pos_ned_m + along_heading(flight, p),
            SetpointPosition::Global {
                lat_deg,
                lon_deg,
                alt_m,
                alt_ref,
            } => self
                .target_ned(&Geodetic {
                    lat_deg,
                    lon_deg,
                    alt_m: self.altitude_amsl(alt_ref, alt_m),
                })
                .map_err(SetpointError::Target)?,
        })
    }

    /// A position, velocity or yaw setpoint in GUIDED, per POSITION_TARGET_TYPEMASK: all three
    /// position components → go-to; else all three velocity components → velocity; else a yaw
    /// alone → hold here with that heading. Yaw rate and accelerations are not flown (a
    /// setpoint that asks only for them is refused).
    pub(super) fn setpoint(
        &mut self,
        sp: &Setpoint,
        flight: &mut dyn FlightSystem,
    ) -> Result<(), SetpointError> {
        let position = match &sp.position {
            Some(p) => Some(self.setpoint_position(p, flight)?),
            None => None,
        };
        if self.mode != FlightMode::Guided {
            return Err(SetpointError::NotGuided(self.mode));
        }
        self.flying(flight).map_err(SetpointError::NotFlying)?;
        let heading = match sp.yaw_rad {
            Some(yaw) if !yaw.is_finite() => return Err(SetpointError::YawNotFinite),
            Some(yaw) => {
                self.yaw_slew = None;
                self.roi_ned_m = None;
                Some(f64::from(yaw))
            }
            None => None,
        };
        let max = self.params.vehicle(names::SPEED_MAX);
        let goal = if let Some(position) = position {
            if !position.iter().all(|c| c.is_finite()) {
                return Err(SetpointError::PositionNotFinite);
            }
            self.check_height(&position)
                .map_err(SetpointError::Target)?;
            Goal::GoTo {
                position_ned_m: position,
                cruise_speed_m_s: self.cruise_speed_m_s,
                exit_speed_m_s: 0.0,
                heading_rad: heading,
            }
        } else if let Some(velocity) = &sp.velocity {
            let velocity = match *velocity {
                SetpointVelocity::Ned(v) => v,
                SetpointVelocity::Body(v) => along_heading(flight, v),
            };
            if !velocity.iter().all(|c| c.is_finite()) {
                return Err(SetpointError::VelocityNotFinite);
            }
            if velocity.norm() > max {
                return Err(SetpointError::TooFast {
                    speed_m_s: velocity.norm(),
                    max_m_s: max,
                });
            }
            self.velocity_until_sim_s =
                Some(flight.state().time_s + self.params.vehicle(names::SETPT_TIMEOUT));
            flight.set_goal(Goal::Velocity {
                velocity_ned_m_s: velocity,
                heading_rad: heading,
            });
            return Ok(());
        } else if sp.yaw_only() && heading.is_some() {
            Goal::Hold {
                position_ned_m: flight.state().pos_ned_m,
                heading_rad: heading,
            }
        } else {
            return Err(SetpointError::Mask(sp.type_mask));
        };
        self.velocity_until_sim_s = None;
        self.set_goal(flight, goal);
        Ok(())
    }

    /// The velocity-setpoint watchdog, in simulation time (ArduPilot's GUID_TIMEOUT): a
    /// velocity goal SETPT_TIMEOUT after the last velocity setpoint becomes a hold here.
    pub(super) fn setpoint_timeout_check(
        &mut self,
        flight: &mut dyn FlightSystem,
        out: &mut Vec<Outgoing>,
    ) {
        let Some(until) = self.velocity_until_sim_s else {
            return;
        };
        if flight.state().time_s <= until {
            return;
        }
        self.velocity_until_sim_s = None;
        if matches!(flight.goal(), Goal::Velocity { .. }) {
            self.hold_here(flight);
            out.extend(self.warning("velocity setpoints stopped: holding position"));
        }
    }

    /// MISSION_ITEM_INT or MISSION_ITEM with current = 2: a NAV_WAYPOINT go-to in GUIDED
    /// (MAVProxy's `guided`, dronekit's `simple_goto`), answered with a MISSION_ACK.
    pub(super) fn guided_item(
        &mut self,
        from: Address,
        item: &GuidedItem,
        flight: &mut dyn FlightSystem,
        out: &mut Vec<Outgoing>,
    ) {
        let result = if item.command != MavCmd::MAV_CMD_NAV_WAYPOINT {
            out.extend(self.warning(&format!(
                "guided item {:?} unsupported: only NAV_WAYPOINT",
                item.command
            )));
            MavMissionResult::MAV_MISSION_UNSUPPORTED
        } else {
            match self.guided_goto_item(item, flight) {
                Ok(()) => MavMissionResult::MAV_MISSION_ACCEPTED,
                Err(why) => {
                    out.extend(self.warning(&why.to_string()));
                    MavMissionResult::MAV_MISSION_DENIED
                }
            }
        };
        out.push(Outgoing {
            destination: Destination::To(from),
            message: MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                target_system: from.system_id,
                target_component: from.component_id,
                mavtype: result,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
                opaque_id: 0,
            }),
        });
    }

    fn guided_goto_item(
        &mut self,
        m: &GuidedItem,
        flight: &mut dyn FlightSystem,
    ) -> Result<(), GuidedError> {
        if self.mode != FlightMode::Guided {
            return Err(GuidedError::NotGuided(self.mode));
        }
        self.flying(flight).map_err(GuidedError::NotFlying)?;
        let alt_ref = wire::global_frame(m.frame)
            .ok_or(GuidedError::Frame(FrameError::NotGlobal(m.frame)))?;
        let position = self
            .target_ned(&Geodetic {
                lat_deg: m.lat_deg,
                lon_deg: m.lon_deg,
                alt_m: self.altitude_amsl(alt_ref, f64::from(m.alt_m)),
            })
            .map_err(GuidedError::Target)?;
        self.velocity_until_sim_s = None;
        self.set_goal(
            flight,
            Goal::GoTo {
                position_ned_m: position,
                cruise_speed_m_s: self.cruise_speed_m_s,
                exit_speed_m_s: 0.0,
                heading_rad: None,
            },
        );
        Ok(())
    }
}

/// A body-frame vector (x forward, y right, z down) in NED, turned by the aircraft's heading.
fn along_heading(flight: &dyn FlightSystem, v: Vector3<f64>) -> Vector3<f64> {
    let (_, _, yaw) = flight.state().euler_rad();
    let (s_yaw, c_yaw) = yaw.sin_cos();
    Vector3::new(c_yaw * v.x - s_yaw * v.y, s_yaw * v.x + c_yaw * v.y, v.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::test_support::*;
    #[test]
    fn setpoints_in_guided_are_checked_and_time_out_to_a_hold() {
        let (mut v, mut f) = airborne();
        let before = f.goal;
        // Times are simulation times from here (the flight's clock moved, not stepped); the
        // link time handed in is another clock, kept at 0.
        let t0 = f.time_s;
        // (NaN and infinity get the same text: the second one is said REPEAT_TEXT_S later)
        for (after_s, bad) in [
            (0.0, [f32::NAN, 0.0, 0.0]),
            (REPEAT_TEXT_S, [f32::INFINITY, 0.0, 0.0]),
            (REPEAT_TEXT_S, [80.0, 0.0, 0.0]),
        ] {
            f.time_s = t0 + after_s;
            let out = v.handle(0.0, GCS, &velocity_setpoint(bad, VELOCITY_ONLY), &mut f);
            assert!(
                out.iter()
                    .any(|o| matches!(o.message, MavMessage::STATUSTEXT(_))),
                "a refusal is said"
            );
            assert_eq!(f.goal, before, "refused setpoint {bad:?} changed the goal");
        }
        let forward = velocity_setpoint([5.0, 0.0, 0.0], VELOCITY_ONLY);
        f.time_s = t0 + 10.0;
        v.handle(0.0, GCS, &forward, &mut f);
        assert_eq!(
            f.goal,
            Goal::Velocity {
                velocity_ned_m_s: Vector3::new(5.0, 0.0, 0.0),
                heading_rad: None
            }
        );
        // still fresh 2.9 s later (simulation time, whatever the link time), holding after
        // the 3 s timeout
        f.time_s = t0 + 12.9;
        v.poll(100.0, &mut f);
        v.after_step(&mut f);
        assert!(matches!(f.goal, Goal::Velocity { .. }));
        f.time_s = t0 + 13.1;
        let out = v.after_step(&mut f);
        assert!(matches!(f.goal, Goal::Hold { .. }), "{:?}", f.goal);
        assert!(
            out.iter()
                .any(|o| matches!(o.message, MavMessage::STATUSTEXT(_)))
        );
        // outside GUIDED setpoints are ignored
        set_mode(&mut v, &mut f, FlightMode::PosHold);
        let before = f.goal;
        f.time_s = t0 + 20.0;
        v.handle(0.0, GCS, &forward, &mut f);
        assert_eq!(f.goal, before);
        // attitude targets are refused
        f.time_s = t0 + 21.0;
        let out = v.handle(
            0.0,
            GCS,
            &MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
                target_system: 1,
                target_component: 1,
                q: [1.0, 0.0, 0.0, 0.0],
                thrust: 0.5,
                ..SET_ATTITUDE_TARGET_DATA::DEFAULT
            }),
            &mut f,
        );
        assert_eq!(f.goal, before);
        // the refusal alone (its text, in two chunks: it is longer than 50 bytes)
        assert!(
            !out.is_empty()
                && out
                    .iter()
                    .all(|o| matches!(o.message, MavMessage::STATUSTEXT(_)))
        );
    }

    #[test]
    fn position_setpoints_and_guided_items_are_go_tos() {
        let (mut v, mut f) = airborne();
        let mut sp = velocity_setpoint([0.0; 3], 0);
        if let MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) = &mut sp {
            s.type_mask =
                PositionTargetTypemask::from_bits_truncate(0b111 << 3 | 0b111 << 6 | 1 << 11);
            s.x = 30.0;
            s.y = -10.0;
            s.z = -15.0;
            s.yaw = 1.0;
        }
        v.handle(0.0, GCS, &sp, &mut f);
        match f.goal {
            Goal::GoTo {
                position_ned_m,
                heading_rad,
                ..
            } => {
                assert_eq!(position_ned_m, Vector3::new(30.0, -10.0, -15.0));
                assert_eq!(heading_rad, Some(1.0));
            }
            g => panic!("{g:?}"),
        }
        // below the ground: refused
        if let MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) = &mut sp {
            s.z = 5.0;
        }
        let before = f.goal;
        v.handle(0.0, GCS, &sp, &mut f);
        assert_eq!(f.goal, before);
        // MISSION_ITEM_INT current = 2
        let target = origin().to_geodetic(&Vector3::new(-40.0, 20.0, 0.0));
        let item = MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            target_system: 1,
            target_component: 1,
            seq: 0,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            current: 2,
            autocontinue: 0,
            x: (target.lat_deg * 1e7).round() as i32,
            y: (target.lon_deg * 1e7).round() as i32,
            z: 25.0,
            ..MISSION_ITEM_INT_DATA::DEFAULT
        });
        let out = v.handle(0.0, GCS, &item, &mut f);
        assert!(out.iter().any(|o| matches!(&o.message,
            MavMessage::MISSION_ACK(a) if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED)));
        match f.goal {
            Goal::GoTo { position_ned_m, .. } => {
                assert!((position_ned_m - Vector3::new(-40.0, 20.0, -25.0)).norm() < 0.05)
            }
            g => panic!("{g:?}"),
        }
    }
}
