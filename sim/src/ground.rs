//! Landing gear: spring-damper contact points with friction on a flat, level ground plane.
//!
//! Each leg is a point fixed to the body (its position with the gear extended). When the point
//! is below the plane by δ (the compression), the ground pushes up along its normal (−z NED)
//! with N = max(0, k·δ + c·δ̇): a linear spring and viscous damper that can push but never pull
//! (a Kelvin–Voigt penalty contact, the form of the spring-damper gear in JSBSim's reference
//! manual, Berndt et al.). Friction opposes the velocity of the contact point in the ground
//! plane with a regularised Coulomb law F = μ·N·tanh(|v|/v_ε)·(−v̂) (a smooth Coulomb
//! approximation reviewed by Andersson, Söderberg & Björklund, "Friction models for sliding dry,
//! boundary and fluid lubricated contacts", *Tribology International* 40, 2007).
//!
//! Forces are formed in NED and returned as a body-axis force and a moment about the CG; the
//! moment arm is the leg's contact point with the gear extended (the stroke, a few cm, is
//! neglected in the arm). `max_compression_m` is the stroke of the leg: the model does not
//! stiffen past it (there is no bottoming coefficient); the run loop compares the compression
//! reported in [`GroundContact`] with it to detect a hard landing.
//!
//! File form: an array of tables `[[gear]]`, each with `name`, `position_m = [x, y, z]`
//! (body axes from the CG, m), `stiffness_n_per_m`, `damping_n_s_per_m`,
//! `friction_coefficient` and `max_compression_m`.

use crate::loads::Loads;
use crate::rigid_body::RigidBodyState;
use crate::validate::{self, ConfigError};
use nalgebra::{UnitQuaternion, Vector2, Vector3};
use serde::Deserialize;

/// Speed v_ε (m/s) over which the Coulomb friction builds up: friction is μ·N·tanh(|v|/v_ε).
///
/// The smooth law has two consequences the user should know:
/// - stability: near rest it acts as a viscous damper μ·N/v_ε per leg, i.e. a horizontal
///   eigenvalue λ ≈ −μ·g/v_ε·(1 + m·h²/I) for the whole aircraft (h the CG height above the
///   contacts, I the roll or pitch inertia). For a 5 t helicopter with its contacts 1.6 m below
///   the CG, I ≈ 8000 kg m² and μ ≤ 1, |λ|·dt ≈ 1.0 at dt = 2 ms, inside RK4's real-axis
///   stability limit of 2.78; a smaller v_ε would make 2 ms RK4 steps unstable on the ground;
/// - creep: a steady horizontal force F below μ·N is balanced at the creep speed
///   v_ε·atanh(F/(μ·N)), 5 mm/s at F = 0.1·μ·N (there is no true sticking).
pub const FRICTION_SPEED_EPS_M_S: f64 = 0.05;

/// Integration step near the ground of either plant (s): gear friction makes the lateral and
/// roll contact motion a stiff mode (|λ| of a few hundred 1/s, see [`FRICTION_SPEED_EPS_M_S`])
/// that a longer air step would not resolve.
pub const GROUND_STEP_S: f64 = 0.002;
/// Gear clearance (m) below which a plant takes [`GROUND_STEP_S`] ([`near_ground`]): no leg
/// reaches the ground within one air step (10 ms at most) at a sink rate under 50 m/s.
pub const GROUND_STEP_CLEARANCE_M: f64 = 0.5;

/// Accepted range of each contact-point coordinate (m from the CG).
const MAX_POSITION_M: f64 = 30.0;
/// Accepted upper bounds of the leg coefficients.
const MAX_STIFFNESS_N_PER_M: f64 = 1.0e8;
const MAX_DAMPING_N_S_PER_M: f64 = 1.0e7;
const MAX_FRICTION_COEFFICIENT: f64 = 2.0;
const MAX_STROKE_M: f64 = 2.0;

/// One leg as written in the file (`[[gear]]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGearLeg {
    /// A label for the file's reader and for error messages (must be unique).
    pub name: String,
    /// Contact point, body axes from the CG, gear extended (m).
    pub position_m: [f64; 3],
    pub stiffness_n_per_m: f64,
    pub damping_n_s_per_m: f64,
    pub friction_coefficient: f64,
    pub max_compression_m: f64,
}

/// One leg in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearLeg {
    /// Contact point, body axes from the CG, gear extended (m).
    pub contact_body: Vector3<f64>,
    /// Spring stiffness k (N/m).
    pub stiffness_n_per_m: f64,
    /// Damping coefficient c (N s/m).
    pub damping_n_s_per_m: f64,
    /// Coulomb friction coefficient μ (rolling and sliding alike).
    pub friction_coefficient: f64,
    /// Stroke of the leg (m): compressions beyond it are a hard landing.
    pub max_compression_m: f64,
}

impl GearLeg {
    /// Validates one raw leg; `section` is its path (`gear[2]`).
    pub fn from_raw(section: &str, raw: &RawGearLeg) -> Result<Self, ConfigError> {
        let k = |n: &str| validate::key(section, n);
        if raw.name.trim().is_empty() {
            return Err(ConfigError::invalid(k("name"), "must not be empty"));
        }
        Ok(Self {
            contact_body: validate::vec3(&k("position_m"), raw.position_m, MAX_POSITION_M)?,
            stiffness_n_per_m: validate::positive(
                &k("stiffness_n_per_m"),
                raw.stiffness_n_per_m,
                MAX_STIFFNESS_N_PER_M,
            )?,
            damping_n_s_per_m: validate::in_range(
                &k("damping_n_s_per_m"),
                raw.damping_n_s_per_m,
                0.0,
                MAX_DAMPING_N_S_PER_M,
            )?,
            friction_coefficient: validate::in_range(
                &k("friction_coefficient"),
                raw.friction_coefficient,
                0.0,
                MAX_FRICTION_COEFFICIENT,
            )?,
            max_compression_m: validate::positive(
                &k("max_compression_m"),
                raw.max_compression_m,
                MAX_STROKE_M,
            )?,
        })
    }
}

/// Validates the `[[gear]]` array; legs are named `gear[i]` in errors and must have distinct
/// names.
pub fn gear_from_raw(raw: &[RawGearLeg]) -> Result<Vec<GearLeg>, ConfigError> {
    for (i, leg) in raw.iter().enumerate() {
        if raw[..i].iter().any(|other| other.name == leg.name) {
            return Err(ConfigError::invalid(
                format!("gear[{i}].name"),
                format!("`{}` is used by an earlier leg", leg.name),
            ));
        }
    }
    raw.iter()
        .enumerate()
        .map(|(i, leg)| GearLeg::from_raw(&format!("gear[{i}]"), leg))
        .collect()
}

/// What the ground is doing, for the run loop and the log.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GroundContact {
    /// Legs whose contact point is below the plane (including a leg rebounding so fast that
    /// its force is momentarily zero).
    pub legs_in_contact: usize,
    /// Sum of the legs' normal forces (N).
    pub normal_force_n: f64,
    /// Largest compression among the legs (m), 0 with no contact.
    pub max_compression_m: f64,
}

/// Height of the lowest gear contact point above the ground plane (m; negative when a leg is
/// compressed); without gear, the CG's height. `ground_down_m` as in [`gear_loads`].
pub fn gear_height_m(
    legs: &[GearLeg],
    pos_ned: &Vector3<f64>,
    ned_from_body: &UnitQuaternion<f64>,
    ground_down_m: f64,
) -> f64 {
    let lowest_down = legs
        .iter()
        .map(|leg| (pos_ned + ned_from_body * leg.contact_body).z)
        .fold(pos_ned.z, f64::max);
    ground_down_m - lowest_down
}

/// Whether the gear of the rigid body `rb` is within [`GROUND_STEP_CLEARANCE_M`] of the ground
/// at `ground_down_m` (NED down, m): where a plant integrates at [`GROUND_STEP_S`] instead of
/// its air step.
pub fn near_ground(legs: &[GearLeg], rb: &RigidBodyState, ground_down_m: f64) -> bool {
    gear_height_m(legs, &rb.pos_ned, &rb.ned_from_body, ground_down_m) < GROUND_STEP_CLEARANCE_M
}

/// Gear force and moment about the CG (body axes) and the contact summary.
///
/// `pos_ned` is the CG position, `vel_body` the CG velocity over the ground in body axes,
/// `omega_body` the body rates, and `ground_down_m` the NED down coordinate of the ground plane
/// (0 for a sea-level runway, negative for higher ground).
pub fn gear_loads(
    legs: &[GearLeg],
    pos_ned: &Vector3<f64>,
    ned_from_body: &UnitQuaternion<f64>,
    vel_body: &Vector3<f64>,
    omega_body: &Vector3<f64>,
    ground_down_m: f64,
) -> (Loads, GroundContact) {
    let body_from_ned = ned_from_body.inverse();
    let mut loads = Loads::default();
    let mut contact = GroundContact::default();
    for leg in legs {
        let point_ned = pos_ned + ned_from_body * leg.contact_body;
        let compression_m = point_ned.z - ground_down_m;
        if compression_m <= 0.0 {
            continue;
        }
        let vel_point_ned = ned_from_body * (vel_body + omega_body.cross(&leg.contact_body));
        let normal_n = (leg.stiffness_n_per_m * compression_m
            + leg.damping_n_s_per_m * vel_point_ned.z)
            .max(0.0);
        let vel_plane = Vector2::new(vel_point_ned.x, vel_point_ned.y);
        let speed_m_s = vel_plane.norm();
        let friction_ned = if speed_m_s > 0.0 {
            vel_plane
                * (-leg.friction_coefficient
                    * normal_n
                    * (speed_m_s / FRICTION_SPEED_EPS_M_S).tanh()
                    / speed_m_s)
        } else {
            Vector2::zeros()
        };
        let force_ned = Vector3::new(friction_ned.x, friction_ned.y, -normal_n);
        loads += Loads::at_point(body_from_ned * force_ned, &leg.contact_body);
        contact.legs_in_contact += 1;
        contact.normal_force_n += normal_n;
        contact.max_compression_m = contact.max_compression_m.max(compression_m);
    }
    (loads, contact)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::atmosphere::G0_M_S2;
    use approx::assert_relative_eq;
    use nalgebra::{Matrix3, Quaternion};

    const MASS_KG: f64 = 5200.0;
    const CG_HEIGHT_M: f64 = 1.6;
    const STATIC_DEFLECTION_M: f64 = 0.05;
    const DAMPING_RATIO: f64 = 0.7;
    const MU: f64 = 0.5;
    const DT_S: f64 = 0.002;

    /// Three legs that each carry a third of the weight (nose 2 m ahead, mains 1 m behind),
    /// with a total stiffness for a 5 cm static deflection and a heave damping ratio of 0.7.
    fn legs() -> Vec<GearLeg> {
        let k_total = MASS_KG * G0_M_S2 / STATIC_DEFLECTION_M;
        let c_total = 2.0 * DAMPING_RATIO * (k_total * MASS_KG).sqrt();
        [(2.0, 0.0), (-1.0, 1.2), (-1.0, -1.2)]
            .iter()
            .map(|&(x, y)| GearLeg {
                contact_body: Vector3::new(x, y, CG_HEIGHT_M),
                stiffness_n_per_m: k_total / 3.0,
                damping_n_s_per_m: c_total / 3.0,
                friction_coefficient: MU,
                max_compression_m: 0.3,
            })
            .collect()
    }

    /// Rigid body on the gear: position and velocity in NED, attitude `ned_from_body`, body
    /// rates; an optional external force at the CG (NED).
    #[derive(Clone, Copy)]
    struct Body {
        pos_ned: Vector3<f64>,
        vel_ned: Vector3<f64>,
        q: Quaternion<f64>,
        omega_body: Vector3<f64>,
    }

    fn inertia() -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::new(8_000.0, 30_000.0, 25_000.0))
    }

    impl Body {
        fn resting(height_m: f64) -> Self {
            Self {
                pos_ned: Vector3::new(0.0, 0.0, -CG_HEIGHT_M - height_m),
                vel_ned: Vector3::zeros(),
                q: Quaternion::identity(),
                omega_body: Vector3::zeros(),
            }
        }

        fn attitude(&self) -> UnitQuaternion<f64> {
            UnitQuaternion::from_quaternion(self.q)
        }

        fn contact(&self, legs: &[GearLeg]) -> (Loads, GroundContact) {
            let att = self.attitude();
            let vel_body = att.inverse() * self.vel_ned;
            gear_loads(legs, &self.pos_ned, &att, &vel_body, &self.omega_body, 0.0)
        }

        fn derivative(&self, legs: &[GearLeg], push_ned: &Vector3<f64>) -> Body {
            let att = self.attitude();
            let (loads, _) = self.contact(legs);
            let force_ned = att * loads.force_body + push_ned + Vector3::z() * MASS_KG * G0_M_S2;
            let i = inertia();
            let omega_dot = i.try_inverse().unwrap()
                * (loads.moment_body - self.omega_body.cross(&(i * self.omega_body)));
            Body {
                pos_ned: self.vel_ned,
                vel_ned: force_ned / MASS_KG,
                q: self.q * Quaternion::from_imag(self.omega_body) * 0.5,
                omega_body: omega_dot,
            }
        }

        fn plus(&self, d: &Body, h: f64) -> Body {
            Body {
                pos_ned: self.pos_ned + d.pos_ned * h,
                vel_ned: self.vel_ned + d.vel_ned * h,
                q: self.q + d.q * h,
                omega_body: self.omega_body + d.omega_body * h,
            }
        }

        fn rk4(&self, legs: &[GearLeg], push_ned: &Vector3<f64>) -> Body {
            let k1 = self.derivative(legs, push_ned);
            let k2 = self.plus(&k1, DT_S / 2.0).derivative(legs, push_ned);
            let k3 = self.plus(&k2, DT_S / 2.0).derivative(legs, push_ned);
            let k4 = self.plus(&k3, DT_S).derivative(legs, push_ned);
            let mut next = self
                .plus(&k1, DT_S / 6.0)
                .plus(&k2, DT_S / 3.0)
                .plus(&k3, DT_S / 3.0)
                .plus(&k4, DT_S / 6.0);
            next.q = next.q.normalize();
            next
        }

        /// Height of the lowest contact point above the ground (negative when compressed).
        fn gear_height_m(&self, legs: &[GearLeg]) -> f64 {
            let att = self.attitude();
            legs.iter()
                .map(|l| -(self.pos_ned + att * l.contact_body).z)
                .fold(f64::INFINITY, f64::min)
        }
    }

    fn run(mut b: Body, legs: &[GearLeg], push_ned: &Vector3<f64>, t_s: f64) -> Body {
        for _ in 0..(t_s / DT_S).round() as usize {
            b = b.rk4(legs, push_ned);
        }
        b
    }

    #[test]
    fn settles_at_the_static_deflection() {
        let legs = legs();
        let b = run(Body::resting(0.0), &legs, &Vector3::zeros(), 5.0);
        let (_, contact) = b.contact(&legs);
        let k_total: f64 = legs.iter().map(|l| l.stiffness_n_per_m).sum();
        let expected_m = MASS_KG * G0_M_S2 / k_total;
        assert_eq!(contact.legs_in_contact, 3);
        assert_relative_eq!(contact.max_compression_m, expected_m, max_relative = 0.05);
        assert_relative_eq!(-b.gear_height_m(&legs), expected_m, max_relative = 0.05);
        assert_relative_eq!(
            contact.normal_force_n,
            MASS_KG * G0_M_S2,
            max_relative = 1e-3
        );
        // Equal loads on the three legs: the body stays level and still.
        assert!(b.attitude().angle() < 1e-4);
        assert!(b.vel_ned.norm() < 1e-4 && b.omega_body.norm() < 1e-4);
    }

    #[test]
    fn dropped_from_30_cm_it_does_not_bounce_and_comes_to_rest() {
        let legs = legs();
        let mut b = Body::resting(0.3);
        let mut touched = false;
        let mut max_height_after_touch_m = f64::NEG_INFINITY;
        let mut max_compression_m: f64 = 0.0;
        for _ in 0..(6.0 / DT_S) as usize {
            b = b.rk4(&legs, &Vector3::zeros());
            let h = b.gear_height_m(&legs);
            touched |= h < 0.0;
            if touched {
                max_height_after_touch_m = max_height_after_touch_m.max(h);
                max_compression_m = max_compression_m.max(-h);
            }
        }
        assert!(touched);
        assert!(
            max_height_after_touch_m < 0.05,
            "rebounded to {max_height_after_touch_m} m"
        );
        assert!(
            max_compression_m < legs[0].max_compression_m,
            "{max_compression_m}"
        );
        assert!(b.vel_ned.norm() < 1e-3, "{}", b.vel_ned.norm());
        assert!(b.omega_body.norm() < 1e-3);
    }

    #[test]
    fn a_push_below_the_friction_limit_only_creeps_and_above_it_slides() {
        let legs = legs();
        let parked = run(Body::resting(0.0), &legs, &Vector3::zeros(), 3.0);
        let weight_n = MASS_KG * G0_M_S2;

        let fraction = 0.1;
        let push = Vector3::new(fraction * MU * weight_n, 0.0, 0.0);
        let b = run(parked, &legs, &push, 3.0);
        let speed_m_s = b.vel_ned.xy().norm();
        assert!(speed_m_s < 0.006, "creeps at {speed_m_s} m/s");
        // The creep is the balance of the smooth Coulomb law.
        let creep_m_s = FRICTION_SPEED_EPS_M_S * fraction.atanh();
        assert_relative_eq!(speed_m_s, creep_m_s, max_relative = 0.1);
        assert!(b.vel_ned.x > 0.0);

        // Above μ·m·g the friction saturates and the body accelerates at about (F − μmg)/m.
        let push = Vector3::new(1.2 * MU * weight_n, 0.0, 0.0);
        let b = run(parked, &legs, &push, 3.0);
        let expected_m_s = 0.2 * MU * G0_M_S2 * 3.0;
        assert_relative_eq!(b.vel_ned.x, expected_m_s, max_relative = 0.05);
    }

    #[test]
    fn no_contact_means_no_loads() {
        let legs = legs();
        let (loads, contact) = Body::resting(0.01).contact(&legs);
        assert_eq!(loads, Loads::default());
        assert_eq!(contact, GroundContact::default());
        // Higher ground: the same body is now in contact with all three legs.
        let b = Body::resting(0.01);
        let att = b.attitude();
        let (_, contact) = gear_loads(
            &legs,
            &b.pos_ned,
            &att,
            &Vector3::zeros(),
            &Vector3::zeros(),
            -0.02,
        );
        assert_eq!(contact.legs_in_contact, 3);
        assert_relative_eq!(contact.max_compression_m, 0.01, max_relative = 1e-9);
    }

    #[test]
    fn single_leg_force_moment_friction_and_no_pull() {
        let leg = GearLeg {
            contact_body: Vector3::new(1.0, 0.5, 2.0),
            stiffness_n_per_m: 1.0e5,
            damping_n_s_per_m: 1.0e4,
            friction_coefficient: 0.4,
            max_compression_m: 0.2,
        };
        // Level, CG 1.98 m above the plane: 2 cm compression, sliding east at 1 m/s, sinking
        // at 0.1 m/s.
        let pos = Vector3::new(0.0, 0.0, -1.98);
        let level = UnitQuaternion::identity();
        let vel = Vector3::new(0.0, 1.0, 0.1);
        let (loads, c) = gear_loads(&[leg], &pos, &level, &vel, &Vector3::zeros(), 0.0);
        let normal = 1.0e5 * 0.02 + 1.0e4 * 0.1;
        assert_relative_eq!(c.normal_force_n, normal, max_relative = 1e-9);
        let friction = 0.4 * normal * (1.0 / FRICTION_SPEED_EPS_M_S).tanh();
        let expected = Vector3::new(0.0, -friction, -normal);
        assert_relative_eq!(loads.force_body, expected, max_relative = 1e-9);
        assert_relative_eq!(
            loads.moment_body,
            leg.contact_body.cross(&expected),
            max_relative = 1e-9
        );

        // Yawed 90° (nose east): the same NED force appears rotated into body axes.
        let yawed = UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let vel_body = yawed.inverse() * vel;
        let (l2, _) = gear_loads(&[leg], &pos, &yawed, &vel_body, &Vector3::zeros(), 0.0);
        assert_relative_eq!(yawed * l2.force_body, expected, epsilon = 1e-6);

        // Rising fast out of the compression: the damper would pull, the ground does not.
        let rising = Vector3::new(0.0, 0.0, -1.0);
        let (l3, c3) = gear_loads(&[leg], &pos, &level, &rising, &Vector3::zeros(), 0.0);
        assert_eq!(c3.legs_in_contact, 1);
        assert_eq!(c3.normal_force_n, 0.0);
        assert_eq!(l3, Loads::default());
    }

    fn raw_leg(name: &str) -> RawGearLeg {
        RawGearLeg {
            name: name.into(),
            position_m: [2.0, 0.0, 1.6],
            stiffness_n_per_m: 3.4e5,
            damping_n_s_per_m: 3.4e4,
            friction_coefficient: 0.5,
            max_compression_m: 0.3,
        }
    }

    #[test]
    fn file_section_is_parsed_and_validated() {
        #[derive(Deserialize)]
        struct File {
            gear: Vec<RawGearLeg>,
        }
        let f: File = toml::from_str(
            r#"
            [[gear]]
            name = "nose"
            position_m = [2.0, 0.0, 1.6]
            stiffness_n_per_m = 340000.0
            damping_n_s_per_m = 34000.0
            friction_coefficient = 0.5
            max_compression_m = 0.3
            "#,
        )
        .unwrap();
        let legs = gear_from_raw(&f.gear).unwrap();
        assert_eq!(legs[0].contact_body, Vector3::new(2.0, 0.0, 1.6));
        assert_eq!(legs[0].stiffness_n_per_m, 3.4e5);

        let mut bad = vec![raw_leg("nose"), raw_leg("left"), raw_leg("right")];
        bad[2].stiffness_n_per_m = -1.0;
        let e = gear_from_raw(&bad).unwrap_err();
        assert_eq!(e.key(), Some("gear[2].stiffness_n_per_m"));
        assert!(e.to_string().contains("-1"), "{e}");

        let mut bad = vec![raw_leg("nose"), raw_leg("left")];
        bad[1].position_m[2] = f64::NAN;
        assert_eq!(
            gear_from_raw(&bad).unwrap_err().key(),
            Some("gear[1].position_m[2]")
        );

        let dup = vec![raw_leg("nose"), raw_leg("nose")];
        assert_eq!(gear_from_raw(&dup).unwrap_err().key(), Some("gear[1].name"));
    }
}
