//! What the SCAS tracks: the interface between guidance (which computes it from the flight
//! mode and the target) and the SCAS (which turns it into the six controls).

/// Velocity and heading references of the SCAS's outer loops.
///
/// Velocities are relative to the earth and resolved in the heading frame (x along the current
/// heading, horizontal; y to the right, horizontal; z up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// Forward ground speed along the heading (m/s); negative flies backwards.
    pub forward_speed_m_s: f64,
    /// Forward acceleration the reference generator plans (m/s²), a feed-forward.
    pub forward_accel_m_s2: f64,
    /// Lateral ground speed to the right of the heading (m/s).
    pub lateral_speed_m_s: f64,
    /// Climb rate, positive up (m/s).
    pub climb_rate_m_s: f64,
    /// Heading ψ (rad, NED yaw).
    pub heading_rad: f64,
    /// Planned turn rate ψ̇ (rad/s), a feed-forward (coordinated turns at speed).
    pub turn_rate_rad_s: f64,
    /// Pitch attitude to hold above the scheduled θ_trim(V) (rad, nose up): 0 but in an
    /// autorotation, whose speed is held by the attitude.
    pub pitch_offset_rad: f64,
}

impl Reference {
    /// Hover on the spot, holding a heading.
    pub fn hover(heading_rad: f64) -> Self {
        Self {
            forward_speed_m_s: 0.0,
            forward_accel_m_s2: 0.0,
            lateral_speed_m_s: 0.0,
            climb_rate_m_s: 0.0,
            heading_rad,
            turn_rate_rad_s: 0.0,
            pitch_offset_rad: 0.0,
        }
    }

    /// Whether every field is a finite number.
    pub fn is_finite(&self) -> bool {
        [
            self.forward_speed_m_s,
            self.forward_accel_m_s2,
            self.lateral_speed_m_s,
            self.climb_rate_m_s,
            self.heading_rad,
            self.turn_rate_rad_s,
            self.pitch_offset_rad,
        ]
        .iter()
        .all(|v| v.is_finite())
    }
}
