//! The mission model: a list of MAVLink mission items with `MISSION_ITEM_INT` semantics, item 0
//! being home (the ArduPilot convention), and the validation that decides whether a mission can
//! be flown before it replaces the stored one.
//!
//! What is supported, and how each item's fields are read (angles in degrees as on the wire):
//!
//! | command | used fields |
//! |---|---|
//! | `NAV_WAYPOINT` (16) | p1 hold time (s, ≥ 0), p2 acceptance radius (m, ≥ 0; 0 = default), p4 yaw (deg or NaN), x/y/z position |
//! | `NAV_LOITER_UNLIM` (17) | p4 yaw, x/y/z position |
//! | `NAV_LOITER_TIME` (19) | p1 time (s, ≥ 0), p4 yaw, x/y/z position |
//! | `NAV_RETURN_TO_LAUNCH` (20) | — |
//! | `NAV_LAND` (21) | p4 yaw, x/y position (0, 0 = land here) |
//! | `NAV_TAKEOFF` (22) | p4 yaw, z height (above home in the relative frames, > 0) |
//! | `NAV_DELAY` (93) | p1 delay (s, ≥ 0; the time-of-day form, p1 = −1, is refused) |
//! | `DO_CHANGE_SPEED` (178) | p1 speed type (0 airspeed or 1 ground speed), p2 speed (m/s, 0 < v ≤ limit) |
//! | `DO_JUMP` (177) | p1 target item (an integer seq within the mission, not home), p2 repeat count (integer ≥ 0) |
//! | `DO_SET_HOME` (179) | p1 (1 = here, 0 = the x/y/z position) |
//!
//! Fields a command does not use are not checked (planners fill them with 0, −1 or NaN).
//! Positioned items (16, 17, 19, 21, 22) need a global frame: `GLOBAL` or `GLOBAL_RELATIVE_ALT`,
//! or their `_INT` twins, which mean the same in `MISSION_ITEM_INT`. The others also accept
//! `MISSION`. Terrain frames are refused: the simulation has no terrain model to follow.

use crate::dialect::{MavCmd, MavFrame, MavMissionResult};
use crate::geo::{Geodetic, great_circle_distance_m};
use crate::step::{self, Altitude, MissionStep, Place};
use crate::wire::{self, AltitudeRef};
use thiserror::Error;

/// One mission item, with `MISSION_ITEM_INT` semantics: for the global frames `x` and `y` are
/// latitude and longitude (deg · 10⁷) and `z` the altitude (m, above mean sea level in
/// `GLOBAL`, above home in `GLOBAL_RELATIVE_ALT`); in the `MISSION` frame `x` and `y` are
/// params 5 and 6 as integers.
#[derive(Debug, Clone, Copy)]
pub struct MissionItem {
    /// Position in the mission (0 = home).
    pub seq: u16,
    pub frame: MavFrame,
    pub command: MavCmd,
    /// 1 for the current item when uploaded (informational; the vehicle keeps its own).
    pub current: u8,
    /// 1 to continue to the next item on completion (kept, not used: ArduCopter ignores it too).
    pub autocontinue: u8,
    pub param1: f32,
    pub param2: f32,
    pub param3: f32,
    pub param4: f32,
    /// Latitude (deg · 10⁷) in the global frames.
    pub x: i32,
    /// Longitude (deg · 10⁷) in the global frames.
    pub y: i32,
    /// Altitude (m) in the item's frame.
    pub z: f32,
}

/// Every field of an item as plain integers, NaNs folded to one: what equality and the
/// `opaque_id` are computed from.
type ItemKey = (u16, u32, u32, u8, u8, [u32; 5], i32, i32);

/// Items are equal when every field is, a NaN parameter equalling a NaN (it means "unset").
impl PartialEq for MissionItem {
    fn eq(&self, other: &Self) -> bool {
        self.key() == other.key()
    }
}

impl MissionItem {
    fn key(&self) -> ItemKey {
        let f = |v: f32| if v.is_nan() { f32::NAN } else { v }.to_bits();
        (
            self.seq,
            self.frame as u32,
            self.command as u32,
            self.current,
            self.autocontinue,
            [
                f(self.param1),
                f(self.param2),
                f(self.param3),
                f(self.param4),
                f(self.z),
            ],
            self.x,
            self.y,
        )
    }

    /// Latitude (deg) of a global-frame item.
    pub fn lat_deg(&self) -> f64 {
        wire::deg_from_e7(self.x)
    }

    /// Longitude (deg) of a global-frame item.
    pub fn lon_deg(&self) -> f64 {
        wire::deg_from_e7(self.y)
    }

    /// Whether the item's altitude is relative to home (the `GLOBAL_RELATIVE_ALT` frames).
    pub fn relative_alt(&self) -> bool {
        wire::global_frame(self.frame) == Some(AltitudeRef::Home)
    }
}

/// Whether `frame` is one of the global frames a mission may use (`GLOBAL`,
/// `GLOBAL_RELATIVE_ALT` and their `_INT` twins), where x and y are latitude and longitude:
/// a [`wire::global_frame`] other than the terrain-following ones (there is no terrain model to
/// follow).
pub fn is_global_frame(frame: MavFrame) -> bool {
    matches!(
        wire::global_frame(frame),
        Some(AltitudeRef::Msl | AltitudeRef::Home)
    )
}

/// Scale between a float x or y (degrees for the global frames, as in `MISSION_ITEM` and
/// mission files) and [`MissionItem`]'s integer: 10⁷ in the global frames, 1 otherwise (params
/// 5 and 6 of `MISSION`-frame items; other frames are refused by validation).
fn xy_scale(frame: MavFrame) -> f64 {
    if is_global_frame(frame) { 1e7 } else { 1.0 }
}

/// [`MissionItem`]'s integer x or y for a float one in `frame`; `None` when it is not finite
/// or does not fit.
pub fn xy_to_int(frame: MavFrame, v: f64) -> Option<i32> {
    let scaled = (v * xy_scale(frame)).round();
    (scaled.is_finite() && scaled.abs() <= f64::from(i32::MAX)).then_some(scaled as i32)
}

/// The float x or y (degrees in the global frames) of [`MissionItem`]'s integer one.
pub fn xy_from_int(frame: MavFrame, v: i32) -> f64 {
    f64::from(v) / xy_scale(frame)
}

/// A distance in kilometres for a short message: whole ones from 10 km, else one decimal.
fn km(d_m: f64) -> String {
    if d_m >= 10_000.0 {
        format!("{:.0} km", d_m / 1000.0)
    } else {
        format!("{:.1} km", d_m / 1000.0)
    }
}

/// Why a mission (or one of its items) cannot be accepted: the `MISSION_ACK` result and a
/// message naming the item, the field and the allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{message}")]
pub struct MissionRejection {
    pub result: MavMissionResult,
    pub message: String,
}

impl MissionRejection {
    pub fn new(result: MavMissionResult, message: impl Into<String>) -> Self {
        Self {
            result,
            message: message.into(),
        }
    }
}

/// The limits a mission is validated against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionLimits {
    /// Largest speed a `DO_CHANGE_SPEED` may ask for (m/s); the aircraft's design speed.
    pub max_speed_m_s: f64,
    /// Lowest altitude an item may give (m, in its frame).
    pub min_alt_m: f64,
    /// Highest altitude an item may give (m, in its frame).
    pub max_alt_m: f64,
    /// Most items a mission may hold, home included (a larger `MISSION_COUNT` gets `NO_SPACE`).
    pub max_items: u16,
}

impl Default for MissionLimits {
    /// 68 m/s (the design speed), altitudes −500…10 000 m, 700 items.
    fn default() -> Self {
        Self {
            max_speed_m_s: 68.0,
            min_alt_m: -500.0,
            max_alt_m: 10_000.0,
            max_items: 700,
        }
    }
}

/// A mission: item 0 is home, the items to fly follow, each read into the typed step the
/// executor flies. Only validation makes one ([`Mission::validate`]), so a mission's steps are
/// in range by construction. `Mission::default()` is empty.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mission {
    items: Vec<MissionItem>,
    /// `steps[i]` is what `items[i]` asks for.
    steps: Vec<MissionStep>,
}

impl Mission {
    /// Validates `items` against the default limits ([`MissionLimits::default`]) into a
    /// mission.
    pub fn validate(items: Vec<MissionItem>) -> Result<Self, MissionRejection> {
        Self::validate_with(items, &MissionLimits::default())
    }

    /// Validates every item (sequence numbers, supported commands and frames, and the range of
    /// every parameter the command uses) and reads each into its step.
    pub fn validate_with(
        items: Vec<MissionItem>,
        limits: &MissionLimits,
    ) -> Result<Self, MissionRejection> {
        if items.len() > usize::from(limits.max_items) {
            return Err(MissionRejection::new(
                MavMissionResult::MAV_MISSION_NO_SPACE,
                format!(
                    "mission has {} items; at most {} fit",
                    items.len(),
                    limits.max_items
                ),
            ));
        }
        // At most `max_items` (a u16): the count fits.
        let len = u16::try_from(items.len()).unwrap_or(u16::MAX);
        let mut steps = Vec::with_capacity(items.len());
        for (i, it) in items.iter().enumerate() {
            if usize::from(it.seq) != i {
                return Err(MissionRejection::new(
                    MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
                    format!("item {i} has seq {}; expected {i}", it.seq),
                ));
            }
            steps.push(read_item(it, len, limits)?);
        }
        Ok(Self { items, steps })
    }

    pub fn items(&self) -> &[MissionItem] {
        &self.items
    }

    /// Number of items, home included (validation refuses more than
    /// [`MissionLimits::max_items`]).
    pub fn len(&self) -> u16 {
        u16::try_from(self.items.len()).unwrap_or(u16::MAX)
    }

    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// The item with sequence number `seq`.
    pub fn get(&self, seq: u16) -> Option<&MissionItem> {
        self.items.get(usize::from(seq))
    }

    /// What item `seq` asks for, typed ([`MissionStep`]).
    pub fn step(&self, seq: u16) -> Option<MissionStep> {
        self.steps.get(usize::from(seq)).copied()
    }

    /// The mission's `opaque_id` for `MISSION_COUNT` / `MISSION_ACK`: a 32-bit FNV-1a hash of
    /// every field of every item (NaNs folded to one), 0 only for an empty mission. Stable
    /// across runs and platforms, so a ground station can tell whether its copy is current.
    pub fn opaque_id(&self) -> u32 {
        if self.items.is_empty() {
            return 0;
        }
        const OFFSET: u32 = 0x811c_9dc5;
        const PRIME: u32 = 0x0100_0193;
        let mut h = OFFSET;
        let mut feed = |bytes: &[u8]| {
            for b in bytes {
                h = (h ^ u32::from(*b)).wrapping_mul(PRIME);
            }
        };
        for it in &self.items {
            let (seq, frame, command, current, autocontinue, floats, x, y) = it.key();
            feed(&seq.to_le_bytes());
            feed(&frame.to_le_bytes());
            feed(&command.to_le_bytes());
            feed(&[current, autocontinue]);
            for bits in floats {
                feed(&bits.to_le_bytes());
            }
            feed(&x.to_le_bytes());
            feed(&y.to_le_bytes());
        }
        // 0 means "no mission"; a non-empty one never hashes to it.
        h.max(1)
    }

    /// Item 0 as ArduPilot reports it: the current home, a `NAV_WAYPOINT` in the `GLOBAL`
    /// frame (altitude above mean sea level).
    pub fn home_item(home: &Geodetic) -> MissionItem {
        let int = |deg: f64| xy_to_int(MavFrame::MAV_FRAME_GLOBAL, deg).unwrap_or(0);
        MissionItem {
            seq: 0,
            frame: MavFrame::MAV_FRAME_GLOBAL,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            current: 0,
            autocontinue: 1,
            param1: 0.0,
            param2: 0.0,
            param3: 0.0,
            param4: 0.0,
            x: int(home.lat_deg),
            y: int(home.lon_deg),
            z: home.alt_m as f32,
        }
    }

    /// The mission as a ground station downloads it (the ArduPilot convention): item 0 is
    /// the current home whatever was uploaded as item 0, and an empty mission is home alone
    /// (count 1).
    pub fn with_home(&self, home: &Geodetic) -> Mission {
        let home_item = Self::home_item(home);
        let home_step = MissionStep::Waypoint {
            place: Place::of(&home_item),
            hold_s: 0.0,
            radius_m: 0.0,
            heading_rad: None,
        };
        let mut items = Vec::with_capacity(self.items.len().max(1));
        items.push(home_item);
        items.extend(self.items.iter().skip(1).copied());
        let mut steps = Vec::with_capacity(items.len());
        steps.push(home_step);
        steps.extend(self.steps.iter().skip(1).copied());
        Mission { items, steps }
    }

    /// Refuses a mission with a positioned item (a waypoint, loiter or landing, or a
    /// `DO_SET_HOME` to a position) farther than `max_distance_m` from `home` over the
    /// ground: a mission written for another place (e.g. another simulator's default home)
    /// would send the aircraft across the world. Item 0 (home itself) and the positions
    /// 0, 0 ("here") are not checked. `MAV_MISSION_INVALID_PARAM5_X`, naming the item and its
    /// distance.
    pub fn check_distance(
        &self,
        home: &Geodetic,
        max_distance_m: f64,
    ) -> Result<(), MissionRejection> {
        use MavCmd::*;
        for it in self.items.iter().skip(1) {
            let positioned = match it.command {
                MAV_CMD_NAV_WAYPOINT
                | MAV_CMD_NAV_LOITER_UNLIM
                | MAV_CMD_NAV_LOITER_TIME
                | MAV_CMD_NAV_LAND => true,
                MAV_CMD_DO_SET_HOME => it.param1 == 0.0,
                _ => false,
            };
            if !positioned || !is_global_frame(it.frame) || (it.x == 0 && it.y == 0) {
                continue;
            }
            let at = Geodetic {
                lat_deg: it.lat_deg(),
                lon_deg: it.lon_deg(),
                alt_m: 0.0,
            };
            let d = great_circle_distance_m(home, &at);
            if d > max_distance_m {
                return Err(MissionRejection::new(
                    MavMissionResult::MAV_MISSION_INVALID_PARAM5_X,
                    format!(
                        "item {}: {} from home > MIS_MAX_DIST {}",
                        it.seq,
                        km(d),
                        km(max_distance_m)
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Checks item `it` of a mission of `len` items against `limits` and reads it into its step.
fn read_item(
    it: &MissionItem,
    len: u16,
    limits: &MissionLimits,
) -> Result<MissionStep, MissionRejection> {
    use MavCmd::*;
    use MavMissionResult::*;
    let seq = it.seq;
    let bad = |result, what: String| MissionRejection::new(result, format!("item {seq}: {what}"));
    let global = is_global_frame(it.frame);
    // Positioned items need a global frame; the others may also use MISSION.
    let check_frame = |positioned: bool| -> Result<(), MissionRejection> {
        if global || (!positioned && it.frame == MavFrame::MAV_FRAME_MISSION) {
            return Ok(());
        }
        let allowed = if positioned {
            "GLOBAL, GLOBAL_INT, GLOBAL_RELATIVE_ALT, GLOBAL_RELATIVE_ALT_INT"
        } else {
            "MISSION, GLOBAL, GLOBAL_INT, GLOBAL_RELATIVE_ALT, GLOBAL_RELATIVE_ALT_INT"
        };
        Err(bad(
            MAV_MISSION_UNSUPPORTED_FRAME,
            format!(
                "frame {:?} not supported for {:?}; allowed: {allowed}",
                it.frame, it.command
            ),
        ))
    };
    // x/y/z of a positioned item, read into its place.
    let position = || -> Result<Place, MissionRejection> {
        if it.x.unsigned_abs() > 900_000_000 {
            return Err(bad(
                MAV_MISSION_INVALID_PARAM5_X,
                format!("latitude {} deg outside -90..90", it.lat_deg()),
            ));
        }
        if it.y.unsigned_abs() > 1_800_000_000 {
            return Err(bad(
                MAV_MISSION_INVALID_PARAM6_Y,
                format!("longitude {} deg outside -180..180", it.lon_deg()),
            ));
        }
        let z = f64::from(it.z);
        if !(limits.min_alt_m..=limits.max_alt_m).contains(&z) {
            return Err(bad(
                MAV_MISSION_INVALID_PARAM7,
                format!(
                    "altitude {} m outside {}..{} m",
                    it.z, limits.min_alt_m, limits.max_alt_m
                ),
            ));
        }
        Ok(Place::of(it))
    };
    // p4 yaw: NaN (keep the heading) or a finite angle.
    let heading = || -> Result<Option<f64>, MissionRejection> {
        if it.param4.is_infinite() || it.param4.abs() > 360.0 {
            return Err(bad(
                MAV_MISSION_INVALID_PARAM4,
                format!(
                    "yaw (param4) {} deg outside -360..360 (or NaN for none)",
                    it.param4
                ),
            ));
        }
        Ok(step::yaw_rad(it.param4))
    };
    // A parameter within 0..max, read as f64.
    let non_negative = |v: f32, result, name: &str, max: f32| -> Result<f64, MissionRejection> {
        if !(0.0..=max).contains(&v) {
            return Err(bad(result, format!("{name} {v} outside 0..{max}")));
        }
        Ok(f64::from(v))
    };
    match it.command {
        MAV_CMD_NAV_WAYPOINT => {
            check_frame(true)?;
            Ok(MissionStep::Waypoint {
                hold_s: non_negative(
                    it.param1,
                    MAV_MISSION_INVALID_PARAM1,
                    "hold time (param1, s)",
                    86_400.0,
                )?,
                radius_m: non_negative(
                    it.param2,
                    MAV_MISSION_INVALID_PARAM2,
                    "acceptance radius (param2, m)",
                    10_000.0,
                )?,
                heading_rad: heading()?,
                place: position()?,
            })
        }
        MAV_CMD_NAV_LOITER_UNLIM => {
            check_frame(true)?;
            Ok(MissionStep::Loiter {
                time_s: None,
                heading_rad: heading()?,
                place: position()?,
            })
        }
        MAV_CMD_NAV_LOITER_TIME => {
            check_frame(true)?;
            Ok(MissionStep::Loiter {
                time_s: Some(non_negative(
                    it.param1,
                    MAV_MISSION_INVALID_PARAM1,
                    "loiter time (param1, s)",
                    86_400.0,
                )?),
                heading_rad: heading()?,
                place: position()?,
            })
        }
        MAV_CMD_NAV_LAND => {
            check_frame(true)?;
            let heading_rad = heading()?;
            let place = position()?;
            Ok(MissionStep::Land {
                place: (!place.here).then_some(place),
                heading_rad,
            })
        }
        MAV_CMD_NAV_TAKEOFF => {
            check_frame(true)?;
            heading()?;
            position()?;
            if it.relative_alt() && it.z <= 0.0 {
                return Err(bad(
                    MAV_MISSION_INVALID_PARAM7,
                    format!("take-off height {} m above home must be > 0", it.z),
                ));
            }
            Ok(MissionStep::Takeoff {
                alt: Altitude::of(it),
            })
        }
        MAV_CMD_NAV_RETURN_TO_LAUNCH => {
            check_frame(false)?;
            Ok(MissionStep::ReturnToLaunch {
                heading_rad: step::yaw_rad(it.param4),
            })
        }
        MAV_CMD_NAV_DELAY => {
            check_frame(false)?;
            Ok(MissionStep::Delay {
                time_s: non_negative(
                    it.param1,
                    MAV_MISSION_INVALID_PARAM1,
                    "delay (param1, s; the time-of-day form is not supported)",
                    86_400.0,
                )?,
            })
        }
        MAV_CMD_DO_CHANGE_SPEED => {
            check_frame(false)?;
            if !(it.param1 == 0.0 || it.param1 == 1.0) {
                return Err(bad(
                    MAV_MISSION_INVALID_PARAM1,
                    format!(
                        "speed type (param1) {}; allowed 0 (airspeed) or 1 (ground speed)",
                        it.param1
                    ),
                ));
            }
            let v = f64::from(it.param2);
            if !(v > 0.0 && v <= limits.max_speed_m_s) {
                return Err(bad(
                    MAV_MISSION_INVALID_PARAM2,
                    format!(
                        "speed (param2) {v} m/s outside 0 < v <= {} m/s",
                        limits.max_speed_m_s
                    ),
                ));
            }
            Ok(MissionStep::ChangeSpeed { speed_m_s: v })
        }
        MAV_CMD_DO_JUMP => {
            check_frame(false)?;
            let target = it.param1;
            if !(target.fract() == 0.0 && target >= 1.0 && target < f32::from(len))
                || target == f32::from(seq)
            {
                return Err(bad(
                    MAV_MISSION_INVALID_PARAM1,
                    format!(
                        "jump target (param1) {target}; must be an item 1..{} other than this one",
                        len.saturating_sub(1)
                    ),
                ));
            }
            if !(it.param2.fract() == 0.0 && (0.0..=f32::from(u16::MAX)).contains(&it.param2)) {
                return Err(bad(
                    MAV_MISSION_INVALID_PARAM2,
                    format!(
                        "repeat count (param2) {}; must be an integer 0..65535",
                        it.param2
                    ),
                ));
            }
            // Both are integers in range (checked above).
            Ok(MissionStep::Jump {
                target: target as u16,
                repeat: it.param2 as u16,
            })
        }
        MAV_CMD_DO_SET_HOME => {
            check_frame(false)?;
            if it.param1 == 1.0 {
                Ok(MissionStep::SetHome { at: None })
            } else if it.param1 == 0.0 {
                let place = position()?;
                Ok(MissionStep::SetHome {
                    at: Some((place.lat_deg, place.lon_deg, Altitude::of(it))),
                })
            } else {
                Err(bad(
                    MAV_MISSION_INVALID_PARAM1,
                    format!(
                        "use-current (param1) {}; allowed 1 (here) or 0 (the given position)",
                        it.param1
                    ),
                ))
            }
        }
        other => Err(bad(
            MAV_MISSION_UNSUPPORTED,
            format!(
                "command {other:?} ({}) is not supported; supported: 16, 17, 19, 20, 21, 22, 93, 177, 178, 179",
                other as u32
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{do_item, small_mission, small_mission_items};

    fn rejected(items: Vec<MissionItem>) -> MissionRejection {
        Mission::validate(items).expect_err("mission should be rejected")
    }

    fn with(
        mut items: Vec<MissionItem>,
        seq: u16,
        f: impl FnOnce(&mut MissionItem),
    ) -> Vec<MissionItem> {
        f(&mut items[usize::from(seq)]);
        items
    }

    #[test]
    fn a_plain_mission_validates_into_one_step_per_item() {
        let m = small_mission();
        assert_eq!(m.items(), small_mission_items());
        assert!((0..m.len()).all(|seq| m.step(seq).is_some()));
        assert_eq!(m.step(m.len()), None);
        assert_eq!(Mission::validate(Vec::new()).unwrap(), Mission::default());
    }

    #[test]
    fn unsupported_command_names_the_item() {
        let m = with(small_mission_items(), 2, |it| {
            it.command = MavCmd::MAV_CMD_NAV_SPLINE_WAYPOINT
        });
        let r = rejected(m);
        assert_eq!(r.result, MavMissionResult::MAV_MISSION_UNSUPPORTED);
        assert!(r.message.starts_with("item 2:"), "{}", r.message);
    }

    #[test]
    fn frames_are_checked_per_command() {
        let m = with(small_mission_items(), 2, |it| {
            it.frame = MavFrame::MAV_FRAME_LOCAL_NED
        });
        assert_eq!(
            rejected(m).result,
            MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME
        );
        let m = with(small_mission_items(), 2, |it| {
            it.frame = MavFrame::MAV_FRAME_MISSION
        });
        assert_eq!(
            rejected(m).result,
            MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME
        );
        // A DO item in the MISSION frame is fine.
        let mut items = small_mission_items();
        items.push(do_item(4, MavCmd::MAV_CMD_DO_CHANGE_SPEED, 1.0, 20.0));
        assert_eq!(
            Mission::validate(items).unwrap().step(4),
            Some(MissionStep::ChangeSpeed { speed_m_s: 20.0 })
        );
    }

    #[test]
    fn out_of_range_and_nan_parameters_name_the_param() {
        let cases: Vec<(Vec<MissionItem>, MavMissionResult)> = vec![
            (
                with(small_mission_items(), 2, |it| it.x = 910_000_000),
                MavMissionResult::MAV_MISSION_INVALID_PARAM5_X,
            ),
            (
                with(small_mission_items(), 2, |it| it.y = -1_810_000_000),
                MavMissionResult::MAV_MISSION_INVALID_PARAM6_Y,
            ),
            (
                with(small_mission_items(), 2, |it| it.z = f32::NAN),
                MavMissionResult::MAV_MISSION_INVALID_PARAM7,
            ),
            (
                with(small_mission_items(), 2, |it| it.z = 20_000.0),
                MavMissionResult::MAV_MISSION_INVALID_PARAM7,
            ),
            (
                with(small_mission_items(), 2, |it| it.param1 = -1.0),
                MavMissionResult::MAV_MISSION_INVALID_PARAM1,
            ),
            (
                with(small_mission_items(), 2, |it| it.param2 = f32::NAN),
                MavMissionResult::MAV_MISSION_INVALID_PARAM2,
            ),
            (
                with(small_mission_items(), 2, |it| it.param4 = f32::INFINITY),
                MavMissionResult::MAV_MISSION_INVALID_PARAM4,
            ),
            (
                with(small_mission_items(), 1, |it| it.z = 0.0),
                MavMissionResult::MAV_MISSION_INVALID_PARAM7,
            ),
            (
                with(small_mission_items(), 3, |it| it.seq = 7),
                MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
            ),
        ];
        for (m, want) in cases {
            let r = rejected(m);
            assert_eq!(r.result, want, "{}", r.message);
        }
        // NaN yaw is "no yaw", not an error.
        Mission::validate(with(small_mission_items(), 2, |it| it.param4 = f32::NAN)).unwrap();
    }

    #[test]
    fn change_speed_is_limited_by_the_given_limit() {
        let mut items = small_mission_items();
        items.push(do_item(4, MavCmd::MAV_CMD_DO_CHANGE_SPEED, 1.0, 68.0));
        Mission::validate(items.clone()).unwrap();
        let tight = MissionLimits {
            max_speed_m_s: 40.0,
            ..MissionLimits::default()
        };
        let r = Mission::validate_with(items.clone(), &tight).unwrap_err();
        assert_eq!(r.result, MavMissionResult::MAV_MISSION_INVALID_PARAM2);
        assert!(r.message.contains("40"), "{}", r.message);
        let zero = with(items, 4, |it| it.param2 = 0.0);
        assert_eq!(
            rejected(zero).result,
            MavMissionResult::MAV_MISSION_INVALID_PARAM2
        );
    }

    #[test]
    fn jump_targets_and_repeats_are_checked() {
        let mut items = small_mission_items();
        items.push(do_item(4, MavCmd::MAV_CMD_DO_JUMP, 2.0, 3.0));
        Mission::validate(items.clone()).unwrap();
        for target in [0.0, 5.0, 4.0, 2.5] {
            let bad = with(items.clone(), 4, |it| it.param1 = target);
            assert_eq!(
                rejected(bad).result,
                MavMissionResult::MAV_MISSION_INVALID_PARAM1,
                "target {target}"
            );
        }
        let bad = with(items, 4, |it| it.param2 = -1.0);
        assert_eq!(
            rejected(bad).result,
            MavMissionResult::MAV_MISSION_INVALID_PARAM2
        );
    }

    #[test]
    fn too_many_items_is_no_space() {
        let limits = MissionLimits {
            max_items: 3,
            ..MissionLimits::default()
        };
        let r = Mission::validate_with(small_mission_items(), &limits).unwrap_err();
        assert_eq!(r.result, MavMissionResult::MAV_MISSION_NO_SPACE);
    }

    #[test]
    fn opaque_id_is_zero_only_when_empty_and_follows_the_contents() {
        assert_eq!(Mission::default().opaque_id(), 0);
        let a = small_mission();
        assert_ne!(a.opaque_id(), 0);
        assert_eq!(a.opaque_id(), small_mission().opaque_id());
        let b = Mission::validate(with(small_mission_items(), 2, |it| it.z = 31.0)).unwrap();
        assert_ne!(a.opaque_id(), b.opaque_id());
    }
}
