//! Typed mission steps: what a mission item asks the executor to do, read once from its
//! `param1..4`, `x`, `y`, `z` (MISSION_ITEM_INT semantics) into SI units with its frame
//! resolved. Validation ([`crate::plan::Mission::validate`]) checks each item and reads it into
//! its step in one pass, so a mission holds only steps in range; the executor
//! ([`crate::executor`]) flies steps, never raw parameters.

use crate::plan::MissionItem;
use crate::wire::AltitudeRef;

/// An item's altitude (m) above its reference (mean sea level or home).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Altitude {
    pub m: f64,
    pub reference: AltitudeRef,
}

/// Where a positioned item goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Place {
    /// Latitude and longitude (deg).
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// x = y = 0: horizontally wherever the aircraft is when the step starts.
    pub here: bool,
    /// `None` (z = 0): the current altitude when the step starts.
    pub alt: Option<Altitude>,
}

/// A mission step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MissionStep {
    /// NAV_TAKEOFF to an altitude.
    Takeoff { alt: Altitude },
    /// NAV_WAYPOINT: fly to `place`, hold `hold_s` (s; 0 passes through when the next leg
    /// allows), acceptance radius `radius_m` (m; 0 for the default).
    Waypoint {
        place: Place,
        hold_s: f64,
        radius_m: f64,
        heading_rad: Option<f64>,
    },
    /// NAV_LOITER_TIME (`time_s`) or NAV_LOITER_UNLIM (`None`) at `place`.
    Loiter {
        place: Place,
        time_s: Option<f64>,
        heading_rad: Option<f64>,
    },
    /// NAV_DELAY: hold here for `time_s` (s).
    Delay { time_s: f64 },
    /// NAV_LAND here (`None`) or at `place` (flown there at the current height first).
    Land {
        place: Option<Place>,
        heading_rad: Option<f64>,
    },
    /// NAV_RETURN_TO_LAUNCH.
    ReturnToLaunch { heading_rad: Option<f64> },
    /// DO_CHANGE_SPEED to `speed_m_s` (m/s).
    ChangeSpeed { speed_m_s: f64 },
    /// DO_SET_HOME here (`None`) or at a latitude, longitude (deg) and altitude.
    SetHome { at: Option<(f64, f64, Altitude)> },
    /// DO_JUMP to item `target`, `repeat` times.
    Jump { target: u16, repeat: u16 },
}

impl Altitude {
    /// An item's z (m) above the reference its frame names.
    pub fn of(it: &MissionItem) -> Self {
        Self {
            m: f64::from(it.z),
            reference: if it.relative_alt() {
                AltitudeRef::Home
            } else {
                AltitudeRef::Msl
            },
        }
    }
}

impl Place {
    /// Where a positioned item's x, y and z put it.
    pub fn of(it: &MissionItem) -> Self {
        Self {
            lat_deg: it.lat_deg(),
            lon_deg: it.lon_deg(),
            here: it.x == 0 && it.y == 0,
            alt: (it.z != 0.0).then(|| Altitude::of(it)),
        }
    }
}

/// The yaw (rad, NED, −π…π) of an item's p4 in degrees; NaN and 0 mean none.
pub(crate) fn yaw_rad(param4_deg: f32) -> Option<f64> {
    if !param4_deg.is_finite() || param4_deg == 0.0 {
        return None;
    }
    let r = f64::from(param4_deg).to_radians();
    Some(r.sin().atan2(r.cos()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dialect::{MavCmd, MavFrame};
    use crate::plan::Mission;
    use crate::testing::{do_item, fixture_home, mission_item};

    #[test]
    fn validation_reads_items_into_si_steps_with_their_frames() {
        let rel = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT;
        let amsl = MavFrame::MAV_FRAME_GLOBAL;
        let mut wp = mission_item(2, MavCmd::MAV_CMD_NAV_WAYPOINT, rel, 45.0009, 7.0, 30.0);
        wp.param1 = 4.0;
        wp.param2 = 12.5;
        wp.param4 = 270.0;
        let m = Mission::validate(vec![
            fixture_home(),
            mission_item(1, MavCmd::MAV_CMD_NAV_TAKEOFF, amsl, 0.0, 0.0, 320.0),
            wp,
            mission_item(3, MavCmd::MAV_CMD_NAV_LAND, rel, 0.0, 0.0, 0.0),
            do_item(4, MavCmd::MAV_CMD_DO_JUMP, 2.0, 3.0),
            do_item(5, MavCmd::MAV_CMD_DO_SET_HOME, 1.0, 0.0),
        ])
        .unwrap();
        assert_eq!(
            m.step(1),
            Some(MissionStep::Takeoff {
                alt: Altitude {
                    m: 320.0,
                    reference: AltitudeRef::Msl
                }
            })
        );
        match m.step(2).unwrap() {
            MissionStep::Waypoint {
                place,
                hold_s,
                radius_m,
                heading_rad,
            } => {
                assert!((place.lat_deg - 45.0009).abs() < 1e-9 && !place.here);
                let home_30 = Altitude {
                    m: 30.0,
                    reference: AltitudeRef::Home,
                };
                assert_eq!(place.alt, Some(home_30));
                assert_eq!((hold_s, radius_m), (4.0, 12.5));
                // 270° is west: −90° in −180..180
                assert!((heading_rad.unwrap() + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
            }
            s => panic!("{s:?}"),
        }
        assert_eq!(
            m.step(3),
            Some(MissionStep::Land {
                place: None,
                heading_rad: None
            })
        );
        assert_eq!(
            m.step(4),
            Some(MissionStep::Jump {
                target: 2,
                repeat: 3
            })
        );
        assert_eq!(m.step(5), Some(MissionStep::SetHome { at: None }));
        assert_eq!(m.step(6), None);
    }
}
