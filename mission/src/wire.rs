//! The MAVLink wire's numbers and frames, read once: the vehicle's inbound requests (commands,
//! position and velocity setpoints, guided go-to items) as typed values in SI units with their
//! frames resolved into what they mean (an altitude reference, a local or body frame), and the
//! fixed-point encodings (degE7, COMMAND_INT's local 1e-4 m) in both directions; mission
//! items to and from MISSION_ITEM_INT and the legacy MISSION_ITEM.
//!
//! Resolving a frame needs no vehicle state; resolving a position does (home, the aircraft's
//! heading), and is the vehicle's.

// The `_INT` frame names are deprecated aliases, still sent by clients.
#![allow(deprecated)]

use crate::dialect::*;
use crate::link::Address;
use crate::plan::{MissionItem, xy_from_int, xy_to_int};
use nalgebra::Vector3;
use std::fmt;

/// Degrees (latitude or longitude) of a degE7 integer.
pub fn deg_from_e7(e7: i32) -> f64 {
    f64::from(e7) * 1e-7
}

/// degE7 integer of degrees (latitude or longitude), rounded to the nearest; saturates beyond
/// the `i32` range.
pub fn deg_to_e7(deg: f64) -> i32 {
    (deg * 1e7).round() as i32
}

/// Metres of COMMAND_INT's x or y in a local frame (an integer of 10⁻⁴ m).
fn m_from_e4(e4: i32) -> f64 {
    f64::from(e4) * 1e-4
}

/// What the altitude of a global frame counts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AltitudeRef {
    /// Mean sea level (`GLOBAL`, `GLOBAL_INT`).
    Msl,
    /// Home's altitude (`GLOBAL_RELATIVE_ALT`, `GLOBAL_RELATIVE_ALT_INT`).
    Home,
    /// The ground under the position (`GLOBAL_TERRAIN_ALT`, `GLOBAL_TERRAIN_ALT_INT`).
    Terrain,
}

/// The altitude reference of a global frame (x and y latitude and longitude); `None` for every
/// other frame. The one reading of "global" for commands, setpoints, guided items and missions
/// (missions refuse [`AltitudeRef::Terrain`], see [`crate::plan`]).
pub fn global_frame(frame: MavFrame) -> Option<AltitudeRef> {
    match frame {
        MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_INT => Some(AltitudeRef::Msl),
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => {
            Some(AltitudeRef::Home)
        }
        MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT => {
            Some(AltitudeRef::Terrain)
        }
        _ => None,
    }
}

/// A frame a request cannot be given in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FrameError {
    /// SET_POSITION_TARGET_LOCAL_NED in a frame other than LOCAL_NED, LOCAL_OFFSET_NED,
    /// BODY_NED or BODY_OFFSET_NED.
    NotLocal(MavFrame),
    /// A position in a frame other than GLOBAL, GLOBAL_RELATIVE_ALT, GLOBAL_TERRAIN_ALT (or
    /// their `_INT` twins).
    NotGlobal(MavFrame),
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotLocal(frame) => {
                write!(
                    f,
                    "SET_POSITION_TARGET_LOCAL_NED: frame {frame:?} unsupported"
                )
            }
            Self::NotGlobal(frame) => write!(f, "frame {frame:?} is not a global frame"),
        }
    }
}

impl std::error::Error for FrameError {}

/// Params 5–7 of a command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Location {
    /// A global frame (COMMAND_LONG's always, with altitudes above mean sea level): latitude
    /// and longitude (deg, NaN when left open) and param 7 (m above `alt_ref` for the commands
    /// that take a position).
    Global {
        lat_deg: f64,
        lon_deg: f64,
        z: f32,
        alt_ref: AltitudeRef,
    },
    /// A COMMAND_INT in another frame: x and y (m) and param 7 as sent.
    Other {
        frame: MavFrame,
        x_m: f64,
        y_m: f64,
        z: f32,
    },
}

/// A COMMAND_LONG or COMMAND_INT for us: params 1–4 as sent (their meaning is the command's),
/// params 5–7 as a [`Location`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub command: MavCmd,
    pub params: [f32; 4],
    pub location: Location,
}

impl Command {
    /// A COMMAND_LONG: params 5/6 latitude/longitude (deg), param 7 altitude above sea level.
    pub fn from_long(c: &COMMAND_LONG_DATA) -> Self {
        Self {
            command: c.command,
            params: [c.param1, c.param2, c.param3, c.param4],
            location: Location::Global {
                lat_deg: f64::from(c.param5),
                lon_deg: f64::from(c.param6),
                z: c.param7,
                alt_ref: AltitudeRef::Msl,
            },
        }
    }

    /// A COMMAND_INT: x/y degE7 in a global frame, 10⁻⁴ m otherwise; `i32::MAX` leaves a
    /// coordinate open (NaN).
    pub fn from_int(c: &COMMAND_INT_DATA) -> Self {
        let open_or = |v: i32, f: fn(i32) -> f64| if v == i32::MAX { f64::NAN } else { f(v) };
        let location = match global_frame(c.frame) {
            Some(alt_ref) => Location::Global {
                lat_deg: open_or(c.x, deg_from_e7),
                lon_deg: open_or(c.y, deg_from_e7),
                z: c.z,
                alt_ref,
            },
            None => Location::Other {
                frame: c.frame,
                x_m: open_or(c.x, m_from_e4),
                y_m: open_or(c.y, m_from_e4),
                z: c.z,
            },
        };
        Self {
            command: c.command,
            params: [c.param1, c.param2, c.param3, c.param4],
            location,
        }
    }

    /// Param 7 as sent.
    pub fn z(&self) -> f32 {
        match self.location {
            Location::Global { z, .. } | Location::Other { z, .. } => z,
        }
    }

    /// Latitude, longitude (deg, NaN when open), param 7 and its altitude reference; a frame
    /// error for a COMMAND_INT in a frame that is not global.
    pub fn global(&self) -> Result<(f64, f64, f32, AltitudeRef), FrameError> {
        match self.location {
            Location::Global {
                lat_deg,
                lon_deg,
                z,
                alt_ref,
            } => Ok((lat_deg, lon_deg, z, alt_ref)),
            Location::Other { frame, .. } => Err(FrameError::NotGlobal(frame)),
        }
    }
}

/// type_mask bits of POSITION_TARGET_TYPEMASK.
pub const POSITION_IGNORED: u16 = 0b111;
pub const VELOCITY_IGNORED: u16 = 0b111 << 3;
pub const YAW_IGNORED: u16 = 1 << 10;

/// Where a setpoint's position is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SetpointPosition {
    /// NED from the origin (m).
    Ned(Vector3<f64>),
    /// NED offset from the aircraft (m).
    OffsetNed(Vector3<f64>),
    /// Offset from the aircraft along its heading: x forward, y right, z down (m).
    OffsetBody(Vector3<f64>),
    /// Latitude, longitude (deg) and altitude (m above `alt_ref`).
    Global {
        lat_deg: f64,
        lon_deg: f64,
        alt_m: f64,
        alt_ref: AltitudeRef,
    },
}

/// A setpoint's velocity (m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SetpointVelocity {
    /// North, east, down.
    Ned(Vector3<f64>),
    /// Along the heading: forward, right, down.
    Body(Vector3<f64>),
}

/// A SET_POSITION_TARGET_LOCAL_NED or SET_POSITION_TARGET_GLOBAL_INT: position and velocity
/// present only when the type_mask asks for all three components, the yaw (rad) when it asks
/// for it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    pub type_mask: u16,
    pub position: Option<SetpointPosition>,
    pub velocity: Option<SetpointVelocity>,
    pub yaw_rad: Option<f32>,
}

impl Setpoint {
    fn new(
        type_mask: u16,
        position: SetpointPosition,
        velocity: SetpointVelocity,
        yaw: f32,
    ) -> Self {
        Self {
            type_mask,
            position: (type_mask & POSITION_IGNORED == 0).then_some(position),
            velocity: (type_mask & VELOCITY_IGNORED == 0).then_some(velocity),
            yaw_rad: (type_mask & YAW_IGNORED == 0).then_some(yaw),
        }
    }

    /// Whether the type_mask ignores every position and every velocity component.
    pub fn yaw_only(&self) -> bool {
        self.type_mask & (POSITION_IGNORED | VELOCITY_IGNORED)
            == POSITION_IGNORED | VELOCITY_IGNORED
    }

    /// SET_POSITION_TARGET_LOCAL_NED in LOCAL_NED, LOCAL_OFFSET_NED, BODY_NED or
    /// BODY_OFFSET_NED (both body frames: offsets and velocities along the heading).
    pub fn from_local(s: &SET_POSITION_TARGET_LOCAL_NED_DATA) -> Result<Self, FrameError> {
        let p = Vector3::new(f64::from(s.x), f64::from(s.y), f64::from(s.z));
        let v = Vector3::new(f64::from(s.vx), f64::from(s.vy), f64::from(s.vz));
        let (position, velocity) = match s.coordinate_frame {
            MavFrame::MAV_FRAME_LOCAL_NED => (SetpointPosition::Ned(p), SetpointVelocity::Ned(v)),
            MavFrame::MAV_FRAME_LOCAL_OFFSET_NED => {
                (SetpointPosition::OffsetNed(p), SetpointVelocity::Ned(v))
            }
            MavFrame::MAV_FRAME_BODY_NED | MavFrame::MAV_FRAME_BODY_OFFSET_NED => {
                (SetpointPosition::OffsetBody(p), SetpointVelocity::Body(v))
            }
            other => return Err(FrameError::NotLocal(other)),
        };
        Ok(Self::new(s.type_mask.bits(), position, velocity, s.yaw))
    }

    /// SET_POSITION_TARGET_GLOBAL_INT (velocities NED); its frame must be global when the
    /// position is asked for.
    pub fn from_global(s: &SET_POSITION_TARGET_GLOBAL_INT_DATA) -> Result<Self, FrameError> {
        let mask = s.type_mask.bits();
        let alt_ref = match global_frame(s.coordinate_frame) {
            Some(r) => r,
            None if mask & POSITION_IGNORED == 0 => {
                return Err(FrameError::NotGlobal(s.coordinate_frame));
            }
            None => AltitudeRef::Msl,
        };
        let position = SetpointPosition::Global {
            lat_deg: deg_from_e7(s.lat_int),
            lon_deg: deg_from_e7(s.lon_int),
            alt_m: f64::from(s.alt),
            alt_ref,
        };
        let v = Vector3::new(f64::from(s.vx), f64::from(s.vy), f64::from(s.vz));
        Ok(Self::new(mask, position, SetpointVelocity::Ned(v), s.yaw))
    }
}

/// A guided go-to item (MISSION_ITEM_INT or MISSION_ITEM with current = 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidedItem {
    pub command: MavCmd,
    pub frame: MavFrame,
    /// Latitude and longitude (deg).
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// Altitude (m) in `frame`.
    pub alt_m: f32,
}

impl GuidedItem {
    /// A MISSION_ITEM_INT (degE7).
    pub fn from_int(m: &MISSION_ITEM_INT_DATA) -> Self {
        Self {
            command: m.command,
            frame: m.frame,
            lat_deg: deg_from_e7(m.x),
            lon_deg: deg_from_e7(m.y),
            alt_m: m.z,
        }
    }

    /// A legacy MISSION_ITEM (degrees as floats), as dronekit's `simple_goto` sends.
    pub fn from_float(m: &MISSION_ITEM_DATA) -> Self {
        Self {
            command: m.command,
            frame: m.frame,
            lat_deg: f64::from(m.x),
            lon_deg: f64::from(m.y),
            alt_m: m.z,
        }
    }
}

/// `$ty { .. }` with the fields a mission item and both its messages share (sequence, frame,
/// command, flags, params 1–4, z) copied from `$src`, and the others as given: one list for
/// the four conversions below.
macro_rules! item_fields {
    ($ty:ident, $src:expr, { $($field:ident: $value:expr),* $(,)? }) => {{
        let s = $src;
        $ty {
            seq: s.seq,
            frame: s.frame,
            command: s.command,
            current: s.current,
            autocontinue: s.autocontinue,
            param1: s.param1,
            param2: s.param2,
            param3: s.param3,
            param4: s.param4,
            z: s.z,
            $($field: $value),*
        }
    }};
}

/// The mission item a MISSION_ITEM_INT carries.
pub fn item_from_int(m: &MISSION_ITEM_INT_DATA) -> MissionItem {
    item_fields!(MissionItem, m, { x: m.x, y: m.y })
}

/// Converts a legacy float item; a non-finite or out-of-range x/y becomes `i32::MAX`, which
/// validation refuses as an invalid latitude/longitude.
pub fn item_from_legacy(m: &MISSION_ITEM_DATA) -> MissionItem {
    let int = |v: f32| xy_to_int(m.frame, f64::from(v)).unwrap_or(i32::MAX);
    item_fields!(MissionItem, m, { x: int(m.x), y: int(m.y) })
}

/// The MISSION_ITEM_INT that carries `it` to `to`.
pub fn item_to_int(it: &MissionItem, to: Address) -> MISSION_ITEM_INT_DATA {
    item_fields!(MISSION_ITEM_INT_DATA, it, {
        x: it.x,
        y: it.y,
        target_system: to.system_id,
        target_component: to.component_id,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    })
}

/// The legacy MISSION_ITEM (x and y as floats, degrees in the global frames) that carries
/// `it` to `to`.
pub fn item_to_legacy(it: &MissionItem, to: Address) -> MISSION_ITEM_DATA {
    item_fields!(MISSION_ITEM_DATA, it, {
        x: xy_from_int(it.frame, it.x) as f32,
        y: xy_from_int(it.frame, it.y) as f32,
        target_system: to.system_id,
        target_component: to.component_id,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degrees_go_to_and_from_e7_by_hand_figures() {
        assert_eq!(deg_to_e7(12.3456789), 123_456_789);
        assert_eq!(deg_to_e7(-0.00000005), -1); // rounds half away from zero
        assert_eq!(deg_from_e7(-1_234_567_890), -123.456789);
        assert_eq!(deg_to_e7(deg_from_e7(1_799_999_999)), 1_799_999_999);
    }

    /// Every field of an item survives MISSION_ITEM_INT both ways; the legacy item carries
    /// degrees as floats (45.1234567° to f32's 7 digits) and a non-global frame's x and y
    /// unscaled; a NaN latitude becomes `i32::MAX`; both messages are addressed and typed.
    #[test]
    fn mission_items_go_to_and_from_both_messages() {
        let to = crate::testing::GCS;
        let item = MissionItem {
            seq: 3,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            current: 1,
            autocontinue: 1,
            param1: 1.5,
            param2: 2.5,
            param3: 3.5,
            param4: 90.0,
            x: 451_234_567,
            y: 71_234_567,
            z: 30.0,
        };
        let int = item_to_int(&item, to);
        assert_eq!((int.target_system, int.target_component), (255, 190));
        assert_eq!(int.mission_type, MavMissionType::MAV_MISSION_TYPE_MISSION);
        assert_eq!(item_from_int(&int), item);
        let legacy = item_to_legacy(&item, to);
        assert_eq!((legacy.target_system, legacy.target_component), (255, 190));
        assert_eq!(legacy.x, 45.123_456_7_f64 as f32);
        let back = item_from_legacy(&legacy);
        // Half an f32 step at 45° (32 to 64: steps of 2⁻¹⁸): 2⁻¹⁹ ° = 1.9e-6 °, 19 in 10⁻⁷ °.
        assert!(
            (back.x - item.x).abs() <= 19,
            "{} against {}",
            back.x,
            item.x
        );
        assert_eq!(
            MissionItem {
                x: item.x,
                y: item.y,
                ..back
            },
            item
        );
        let local = MissionItem {
            frame: MavFrame::MAV_FRAME_MISSION,
            x: 12_345,
            ..item
        };
        assert_eq!(item_to_legacy(&local, to).x, 12_345.0);
        assert_eq!(item_from_legacy(&item_to_legacy(&local, to)).x, 12_345);
        let nan = MISSION_ITEM_DATA {
            x: f32::NAN,
            ..legacy
        };
        assert_eq!(item_from_legacy(&nan).x, i32::MAX);
    }

    #[test]
    fn terrain_frames_are_global_and_local_ones_not() {
        assert_eq!(
            global_frame(MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT),
            Some(AltitudeRef::Terrain)
        );
        assert_eq!(
            global_frame(MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT),
            Some(AltitudeRef::Home)
        );
        assert_eq!(global_frame(MavFrame::MAV_FRAME_LOCAL_NED), None);
        assert_eq!(global_frame(MavFrame::MAV_FRAME_MISSION), None);
    }

    #[test]
    fn command_int_scales_by_frame_and_leaves_max_open() {
        let mut c = COMMAND_INT_DATA {
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            command: MavCmd::MAV_CMD_DO_REPOSITION,
            x: 451_234_567,
            y: i32::MAX,
            z: 30.0,
            ..COMMAND_INT_DATA::default()
        };
        let cmd = Command::from_int(&c);
        let (lat, lon, z, r) = cmd.global().unwrap();
        assert!((lat - 45.1234567).abs() < 1e-12);
        assert!(lon.is_nan());
        assert_eq!((z, r), (30.0, AltitudeRef::Home));
        c.frame = MavFrame::MAV_FRAME_LOCAL_NED;
        c.x = 12_345; // 1.2345 m
        let cmd = Command::from_int(&c);
        match cmd.location {
            Location::Other { x_m, .. } => assert!((x_m - 1.2345).abs() < 1e-12),
            other => panic!("{other:?}"),
        }
        assert_eq!(
            cmd.global().unwrap_err().to_string(),
            "frame MAV_FRAME_LOCAL_NED is not a global frame"
        );
    }

    #[test]
    fn setpoint_masks_select_position_velocity_and_yaw() {
        let s = SET_POSITION_TARGET_GLOBAL_INT_DATA {
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            type_mask: PositionTargetTypemask::from_bits_truncate(0b1111_1100_0111),
            vx: 2.0,
            ..SET_POSITION_TARGET_GLOBAL_INT_DATA::default()
        };
        // Position ignored: the frame does not matter.
        let sp = Setpoint::from_global(&s).unwrap();
        assert_eq!(sp.position, None);
        assert_eq!(
            sp.velocity,
            Some(SetpointVelocity::Ned(Vector3::new(2.0, 0.0, 0.0)))
        );
        assert_eq!(sp.yaw_rad, None);
        assert!(!sp.yaw_only());
        let s = SET_POSITION_TARGET_GLOBAL_INT_DATA {
            type_mask: PositionTargetTypemask::from_bits_truncate(0),
            ..s
        };
        assert_eq!(
            Setpoint::from_global(&s),
            Err(FrameError::NotGlobal(MavFrame::MAV_FRAME_LOCAL_NED))
        );
        let l = SET_POSITION_TARGET_LOCAL_NED_DATA {
            coordinate_frame: MavFrame::MAV_FRAME_GLOBAL,
            ..SET_POSITION_TARGET_LOCAL_NED_DATA::default()
        };
        assert_eq!(
            Setpoint::from_local(&l).unwrap_err().to_string(),
            "SET_POSITION_TARGET_LOCAL_NED: frame MAV_FRAME_GLOBAL unsupported"
        );
    }
}
