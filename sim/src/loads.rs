//! What every aerodynamic component receives (the local air data) and returns (force and
//! moment about the centre of gravity, in body axes).

use crate::rotor_wash::Wash;
use nalgebra::Vector3;

/// Force and moment of one component, in body (FRD) axes, moment about the CG.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Loads {
    /// Force on the aircraft, body axes (N).
    pub force_body: Vector3<f64>,
    /// Moment about the centre of gravity, body axes (N m).
    pub moment_body: Vector3<f64>,
}

impl Loads {
    /// A force applied at `point_body` (m, from the CG): its moment is `point × force`.
    pub fn at_point(force_body: Vector3<f64>, point_body: &Vector3<f64>) -> Self {
        Self {
            force_body,
            moment_body: point_body.cross(&force_body),
        }
    }
}

impl std::ops::Add for Loads {
    type Output = Loads;
    fn add(self, o: Loads) -> Loads {
        Loads {
            force_body: self.force_body + o.force_body,
            moment_body: self.moment_body + o.moment_body,
        }
    }
}

impl std::ops::AddAssign for Loads {
    fn add_assign(&mut self, o: Loads) {
        self.force_body += o.force_body;
        self.moment_body += o.moment_body;
    }
}

/// The air as the aircraft meets it at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirData {
    /// Air density (kg/m³).
    pub density_kg_m3: f64,
    /// Speed of sound (m/s).
    pub sound_speed_m_s: f64,
    /// Velocity of the CG relative to the air mass, body axes (m/s): body velocity minus wind.
    pub vel_air_body: Vector3<f64>,
    /// Body angular rates p, q, r (rad/s).
    pub omega_body: Vector3<f64>,
    /// The main rotor's wake, prepared for the surfaces it washes.
    pub wake: Wash,
}

impl AirData {
    /// Velocity relative to the air of a point fixed to the body at `point_body` (m from CG).
    #[inline]
    pub fn point_vel_air_body(&self, point_body: &Vector3<f64>) -> Vector3<f64> {
        self.vel_air_body + self.omega_body.cross(point_body)
    }
}

#[cfg(test)]
impl Wake {
    /// The component tests' wake of an estimated X3-class main rotor in hover: R = 6.3 m, hub
    /// 1.6 m above and 0.2 m ahead of the CG, shaft vertical, induced velocity 12 m/s, trailing
    /// aft, skewed by `skew_rad` (0 in hover).
    pub(crate) fn x3_hover(skew_rad: f64) -> Self {
        Self {
            induced_vel_m_s: 12.0,
            skew_sin_cos: skew_rad.sin_cos(),
            hub_body: Vector3::new(0.2, 0.0, -1.6),
            shaft_down_body: Vector3::new(0.0, 0.0, 1.0),
            downwind_body: Vector3::new(-1.0, 0.0, 0.0),
            radius_m: 6.3,
        }
    }
}

#[cfg(test)]
impl AirData {
    /// The component tests' air: sea level (ρ = 1.225 kg/m³, a = 340.3 m/s) met at
    /// `vel_air_body` (m/s) with body rates `omega_body` (rad/s), no rotor wake.
    pub(crate) fn sea_level(vel_air_body: Vector3<f64>, omega_body: Vector3<f64>) -> Self {
        Self {
            density_kg_m3: 1.225,
            sound_speed_m_s: 340.3,
            vel_air_body,
            omega_body,
            wake: Wash::default(),
        }
    }
}

/// The main rotor's induced flow, as seen by surfaces below and behind it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wake {
    /// Mean induced velocity at the disc, along the shaft, positive downward through the disc
    /// (m/s); the fully developed far wake carries about twice this.
    pub induced_vel_m_s: f64,
    /// Wake skew angle χ from the shaft axis as (sin χ, cos χ): χ = 0 in hover, towards π/2
    /// in fast flight.
    pub skew_sin_cos: (f64, f64),
    /// Hub position, body axes (m from CG).
    pub hub_body: Vector3<f64>,
    /// Unit vector along the shaft pointing down through the disc, body axes.
    pub shaft_down_body: Vector3<f64>,
    /// Unit vector in the disc plane along which the wake trails, body axes: the direction of
    /// the in-plane air velocity relative to the hub (aft in forward flight, forward in rearward
    /// flight, sideways in sideslip).
    pub downwind_body: Vector3<f64>,
    /// Rotor radius (m).
    pub radius_m: f64,
}
