//! What the vehicle protocol (or a scenario timeline) asks of guidance, and what guidance
//! reports back: the interface between the flight modes and the guidance laws.

use nalgebra::Vector3;

/// One guidance goal. Positions are NED from the run's origin (m), headings NED yaw (rad).
/// `None` for a heading means "keep the current one" (or, for a go-to at speed, point along
/// the track).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// On the ground, rotor at flat pitch, no flight control (disarmed or waiting).
    Idle,
    /// Vertical take-off from the current point to a height above the ground (m).
    Takeoff { height_m: f64 },
    /// Hold a position and heading (hover, or come to a stop there first).
    Hold {
        position_ned_m: Vector3<f64>,
        heading_rad: Option<f64>,
    },
    /// Fly to a position at up to a cruise speed, reaching it with an exit speed (0: stop
    /// and hold there).
    GoTo {
        position_ned_m: Vector3<f64>,
        cruise_speed_m_s: f64,
        exit_speed_m_s: f64,
        heading_rad: Option<f64>,
    },
    /// Fly a velocity (NED, m/s) with a heading; guidance holds position when the setpoint
    /// times out (the caller re-sends it).
    Velocity {
        velocity_ned_m_s: Vector3<f64>,
        heading_rad: Option<f64>,
    },
    /// Descend to touch-down at a horizontal position (NED, m; its down component is not
    /// used), or when `None` where the braking curve stops the aircraft from its ground
    /// velocity (where it is, at rest; ahead at speed, not back where LAND was asked). A
    /// mission's `NAV_LAND` at a location lands there, as ArduPilot's does, not wherever its
    /// acceptance circle was entered.
    Land { at_ned_m: Option<Vector3<f64>> },
    /// Autorotate to a landing after a total power loss: glide toward a point (NED, m; home)
    /// or straight ahead when `None`, flare, cushion, touch down (see
    /// [`crate::autorotation`]).
    Autorotate { toward_ned_m: Option<Vector3<f64>> },
}

/// What guidance reports after every update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceStatus {
    /// The current goal's target was reached (take-off height, go-to position within the
    /// acceptance radius, touch-down).
    pub reached: bool,
    /// On the ground with the collective down: safe to disarm.
    pub landed: bool,
    /// Horizontal distance to the current target (m); 0 when there is none.
    pub distance_to_target_m: f64,
    /// Bearing to the current target (rad, NED yaw); the heading when there is none.
    pub target_bearing_rad: f64,
    /// Speed reference along the track (m/s).
    pub speed_reference_m_s: f64,
}

impl GuidanceStatus {
    /// Before guidance has run: on the ground, no target, nothing reached.
    pub const AT_REST: Self = Self {
        reached: false,
        landed: true,
        distance_to_target_m: 0.0,
        target_bearing_rad: 0.0,
        speed_reference_m_s: 0.0,
    };
}
