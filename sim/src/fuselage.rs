//! Fuselage forces and moments from tables over angle of attack and sideslip, plus the download
//! of the main-rotor wash on the fuselage.
//!
//! Sources: Padfield, *Helicopter Flight Dynamics*, ch. 3 (fuselage loads as functions of
//! incidence and sideslip from wind-tunnel data, superposed) and ch. 4B; Prouty, *Helicopter
//! Performance, Stability and Control* (fuselage drag, download in hover); Leishman,
//! *Principles of Helicopter Aerodynamics*, ch. 2 (hover download).
//!
//! # Model
//!
//! The tables are loads divided by the dynamic pressure q = ½ρ|V|², where `V` is the velocity
//! of `reference_point_m` relative to the undisturbed air (body velocity minus wind plus ω × r),
//! **without** the rotor wash:
//!
//! - α = atan2(w, u), β = asin(v/|V|);
//! - drag `q · drag_area_m2(α)` along −V/|V|;
//! - lift `q · lift_area_m2(α)` along `(w, 0, −u)/|V|`: perpendicular to V in the body x–z
//!   plane, up for positive values in forward flight, and scaled by cos β (its x–z share) so
//!   that it fades out continuously in purely sideways flight;
//! - side force `q · side_area_m2(β)` along body +y as tabulated (a real fuselage in sideslip
//!   β > 0 is pushed to −y, so the table is negative there);
//! - moments about body axes at the reference point: roll `q · roll_moment_m3(β)`, pitch
//!   `q · pitch_moment_m3(α)`, yaw `q · yaw_moment_m3(β)`, then transferred to the CG by adding
//!   `r_ref × F`.
//!
//! The α tables are the fuselage's data at β = 0 and the β tables at α = 0; they are superposed
//! (in sideways flight the α-table drag therefore acts along −V too — tabulate the β side force
//! as what is measured in addition to it). `alpha_deg` must span −180…180 and `beta_deg`
//! −90…90, the ranges the two angles can take.
//!
//! **Download.** The rotor wash at the reference point (`rotor_wash`, scaled by
//! `rotor_wash_factor`) acts on the vertical projected area `download_area_m2` as a drag
//! `½ρ|V_wash|² · download_area_m2` along the wash. To avoid counting the wash twice, the α/β
//! tables see only the velocity without wash and the download term only the wash: the cross term
//! between the fuselage's own motion and the wash is neglected. That is exact in hover (where the
//! download matters, a few per cent of thrust) and small in forward flight, where the skewed
//! wake misses most of the fuselage and the tables dominate.
//!
//! ```toml
//! [fuselage]
//! reference_point_m = [0.0, 0.0, 0.0]
//! alpha_deg = [-180.0, -90.0, -10.0, 0.0, 10.0, 90.0, 180.0]
//! drag_area_m2 = [2.0, 12.0, 1.8, 1.6, 2.0, 12.0, 2.0]
//! lift_area_m2 = [0.0, 0.0, -0.6, 0.0, 0.6, 0.0, 0.0]
//! pitch_moment_m3 = [0.0, 0.0, -3.0, 0.0, 3.0, 0.0, 0.0]
//! beta_deg = [-90.0, -20.0, 0.0, 20.0, 90.0]
//! side_area_m2 = [10.0, 2.4, 0.0, -2.4, -10.0]
//! yaw_moment_m3 = [0.0, 3.0, 0.0, -3.0, 0.0]
//! roll_moment_m3 = [0.3, 0.2, 0.0, -0.2, -0.3]
//! download_area_m2 = 6.0
//! rotor_wash_factor = 1.5
//! ```

use crate::loads::{AirData, Loads};
use crate::surfaces::full_circle_axis;
use crate::table::Table1;
use crate::validate::{self, ConfigError};
use nalgebra::Vector3;
use serde::Deserialize;

/// Below this |V|² (m²/s²) the tables give no load (and no angle is formed).
const MIN_SPEED_SQ: f64 = 1e-12;

/// The `[fuselage]` section of the aircraft file (see the module docs).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFuselage {
    /// The point the tabulated moments are about, from the CG, body axes (m).
    pub reference_point_m: [f64; 3],
    pub alpha_deg: Vec<f64>,
    /// D/q over `alpha_deg`.
    pub drag_area_m2: Vec<f64>,
    /// L/q over `alpha_deg`.
    pub lift_area_m2: Vec<f64>,
    /// M/q over `alpha_deg`.
    pub pitch_moment_m3: Vec<f64>,
    pub beta_deg: Vec<f64>,
    /// Y/q over `beta_deg`.
    pub side_area_m2: Vec<f64>,
    /// N/q over `beta_deg`.
    pub yaw_moment_m3: Vec<f64>,
    /// L/q (rolling moment) over `beta_deg`.
    pub roll_moment_m3: Vec<f64>,
    /// Vertical projected area the rotor wash pushes down on (m²).
    pub download_area_m2: f64,
    /// Share of the disc induced velocity reaching the fuselage (0…2.5).
    pub rotor_wash_factor: f64,
}

/// A validated fuselage, SI (tables over α and β in rad).
#[derive(Debug, Clone, PartialEq)]
pub struct Fuselage {
    /// From the CG, body axes (m).
    pub reference_point_body: Vector3<f64>,
    pub download_area_m2: f64,
    pub rotor_wash_factor: f64,
    /// Tables in α (drag, lift, pitch moment) and in β (side force, yaw and roll moments), each
    /// set on one set of breakpoints, so that a lookup locates α and β once.
    drag_area: Table1,
    lift_area: Table1,
    pitch_moment: Table1,
    side_area: Table1,
    yaw_moment: Table1,
    roll_moment: Table1,
}

/// What the fuselage produces at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuselageOutput {
    /// Force and moment about the CG, body axes.
    pub loads: Loads,
    /// Angle of attack of the wash-free velocity at the reference point (rad).
    pub alpha_rad: f64,
    /// Sideslip of the wash-free velocity at the reference point (rad).
    pub beta_rad: f64,
    /// Magnitude of the rotor-wash download (N), along the wash.
    pub download_n: f64,
    /// A table was driven past its data.
    pub clamped: bool,
}

impl Fuselage {
    /// Validates the raw section; `section` is its path in the file (`fuselage`).
    pub fn from_raw(section: &str, raw: &RawFuselage) -> Result<Self, ConfigError> {
        let k = |n: &str| validate::key(section, n);
        let reference_point_body =
            validate::vec3(&k("reference_point_m"), raw.reference_point_m, 50.0)?;
        full_circle_axis(&k("alpha_deg"), &raw.alpha_deg, 180.0)?;
        full_circle_axis(&k("beta_deg"), &raw.beta_deg, 90.0)?;
        let alpha: Vec<f64> = raw.alpha_deg.iter().map(|a| a.to_radians()).collect();
        let beta: Vec<f64> = raw.beta_deg.iter().map(|b| b.to_radians()).collect();
        let table = |name: &str, axis: &[f64], y: &[f64], lo: f64, hi: f64| {
            validate::all_in_range(&k(name), y, lo, hi)?;
            Table1::new(&k(name), axis.to_vec(), y.to_vec())
        };
        Ok(Self {
            reference_point_body,
            download_area_m2: validate::in_range(
                &k("download_area_m2"),
                raw.download_area_m2,
                0.0,
                200.0,
            )?,
            rotor_wash_factor: validate::in_range(
                &k("rotor_wash_factor"),
                raw.rotor_wash_factor,
                0.0,
                2.5,
            )?,
            drag_area: table("drag_area_m2", &alpha, &raw.drag_area_m2, 0.0, 200.0)?,
            lift_area: table("lift_area_m2", &alpha, &raw.lift_area_m2, -200.0, 200.0)?,
            pitch_moment: table(
                "pitch_moment_m3",
                &alpha,
                &raw.pitch_moment_m3,
                -2000.0,
                2000.0,
            )?,
            side_area: table("side_area_m2", &beta, &raw.side_area_m2, -200.0, 200.0)?,
            yaw_moment: table("yaw_moment_m3", &beta, &raw.yaw_moment_m3, -2000.0, 2000.0)?,
            roll_moment: table(
                "roll_moment_m3",
                &beta,
                &raw.roll_moment_m3,
                -2000.0,
                2000.0,
            )?,
        })
    }

    /// Force and moment about the CG at one instant.
    pub fn loads(&self, air: &AirData) -> FuselageOutput {
        let r = &self.reference_point_body;
        let vel_body = air.point_vel_air_body(r);
        let speed_sq = vel_body.norm_squared();
        let mut force_body = Vector3::zeros();
        let mut moment_ref_body = Vector3::zeros();
        let mut alpha_rad = 0.0;
        let mut beta_rad = 0.0;
        let mut clamped = false;
        if speed_sq.is_finite() && speed_sq > MIN_SPEED_SQ {
            let speed = speed_sq.sqrt();
            alpha_rad = vel_body.z.atan2(vel_body.x);
            beta_rad = (vel_body.y / speed).clamp(-1.0, 1.0).asin();
            let q = 0.5 * air.density_kg_m3 * speed_sq;
            // The α tables share their breakpoints, and so do the β tables.
            let at_alpha = self.drag_area.position(alpha_rad);
            let drag = self.drag_area.at_position(at_alpha);
            let lift = self.lift_area.at_position(at_alpha);
            let pitch = self.pitch_moment.at_position(at_alpha);
            let at_beta = self.side_area.position(beta_rad);
            let side = self.side_area.at_position(at_beta);
            let yaw = self.yaw_moment.at_position(at_beta);
            let roll = self.roll_moment.at_position(at_beta);
            clamped = drag.clamped
                || lift.clamped
                || pitch.clamped
                || side.clamped
                || yaw.clamped
                || roll.clamped;
            let drag_dir_body = -vel_body / speed;
            let lift_dir_body = Vector3::new(vel_body.z, 0.0, -vel_body.x) / speed;
            force_body = q
                * (drag_dir_body * drag.value
                    + lift_dir_body * lift.value
                    + Vector3::y() * side.value);
            moment_ref_body = q * Vector3::new(roll.value, pitch.value, yaw.value);
        }
        let wash_body = air.wake.velocity_body(r, self.rotor_wash_factor);
        let wash_speed = wash_body.norm();
        let half_rho_area = 0.5 * air.density_kg_m3 * self.download_area_m2;
        force_body += wash_body * (half_rho_area * wash_speed);
        FuselageOutput {
            loads: Loads {
                force_body,
                moment_body: moment_ref_body + r.cross(&force_body),
            },
            alpha_rad,
            beta_rad,
            download_n: half_rho_area * wash_speed * wash_speed,
            clamped,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loads::Wake;
    use crate::rotor_wash::Wash;
    use approx::assert_relative_eq;

    const RHO: f64 = 1.225;

    /// X3-class estimates (test values only): flat-plate drag area 1.6 m² at α = 0.
    const X3_FUSELAGE: &str = r#"
        reference_point_m = [0.0, 0.0, 0.0]
        alpha_deg = [-180.0, -90.0, -10.0, 0.0, 10.0, 90.0, 180.0]
        drag_area_m2 = [2.0, 12.0, 1.8, 1.6, 2.0, 12.0, 2.0]
        lift_area_m2 = [0.0, 0.0, -0.6, 0.0, 0.6, 0.0, 0.0]
        pitch_moment_m3 = [0.0, 0.0, -3.0, 0.0, 3.0, 0.0, 0.0]
        beta_deg = [-90.0, -20.0, 0.0, 20.0, 90.0]
        side_area_m2 = [10.0, 2.4, 0.0, -2.4, -10.0]
        yaw_moment_m3 = [0.0, 3.0, 0.0, -3.0, 0.0]
        roll_moment_m3 = [0.3, 0.2, 0.0, -0.2, -0.3]
        download_area_m2 = 6.0
        rotor_wash_factor = 1.5
    "#;

    fn raw() -> RawFuselage {
        toml::from_str(X3_FUSELAGE).unwrap()
    }

    fn x3() -> Fuselage {
        Fuselage::from_raw("fuselage", &raw()).unwrap()
    }

    fn air(vel_air_body: Vector3<f64>) -> AirData {
        AirData::sea_level(vel_air_body, Vector3::zeros())
    }

    #[test]
    fn module_doc_example_is_valid() {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct File {
            fuselage: RawFuselage,
        }
        let file: File = toml::from_str(&crate::validate::toml_doc_example(include_str!(
            "fuselage.rs"
        )))
        .unwrap();
        let fus = Fuselage::from_raw("fuselage", &file.fuselage).unwrap();
        assert_eq!(fus, x3());
    }

    fn hover_wake() -> Wake {
        Wake::x3_hover(0.0)
    }

    #[test]
    fn forward_flight_at_zero_alpha_is_pure_drag() {
        let out = x3().loads(&air(Vector3::new(60.0, 0.0, 0.0)));
        let q = 0.5 * RHO * 3600.0;
        assert_relative_eq!(
            out.loads.force_body,
            Vector3::new(-q * 1.6, 0.0, 0.0),
            epsilon = 1e-9
        );
        assert_relative_eq!(out.loads.moment_body, Vector3::zeros(), epsilon = 1e-9);
        assert_eq!(
            (out.alpha_rad, out.beta_rad, out.download_n),
            (0.0, 0.0, 0.0)
        );
        assert!(!out.clamped);
    }

    #[test]
    fn tables_interpolate_in_alpha() {
        let a = 5f64.to_radians();
        let v = Vector3::new(50.0 * a.cos(), 0.0, 50.0 * a.sin());
        let out = x3().loads(&air(v));
        assert_relative_eq!(out.alpha_rad, a, epsilon = 1e-12);
        let q = 0.5 * RHO * 2500.0;
        let f = out.loads.force_body;
        let v_hat = v / 50.0;
        let lift_dir = Vector3::new(v_hat.z, 0.0, -v_hat.x);
        assert_relative_eq!(-f.dot(&v_hat), q * 1.8, max_relative = 1e-9);
        assert_relative_eq!(f.dot(&lift_dir), q * 0.3, max_relative = 1e-9);
        assert!(f.z < 0.0, "positive lift area lifts up");
        assert_relative_eq!(out.loads.moment_body.y, q * 1.5, max_relative = 1e-9);
    }

    #[test]
    fn sideslip_gives_tabulated_side_force_and_yaw_moment() {
        let b = 10f64.to_radians();
        let v = Vector3::new(40.0 * b.cos(), 40.0 * b.sin(), 0.0);
        let out = x3().loads(&air(v));
        assert_relative_eq!(out.beta_rad, b, epsilon = 1e-12);
        assert_relative_eq!(out.alpha_rad, 0.0, epsilon = 1e-12);
        let q = 0.5 * RHO * 1600.0;
        let f = out.loads.force_body;
        // Tabulated side force (−1.2 m² at 10°) plus the drag's share along −V.
        assert_relative_eq!(f.y, q * (-1.2 - 1.6 * b.sin()), max_relative = 1e-9);
        let m = out.loads.moment_body;
        assert_relative_eq!(m.z, q * -1.5, max_relative = 1e-9);
        assert_relative_eq!(m.x, q * -0.1, max_relative = 1e-9);
        assert_relative_eq!(m.y, 0.0, epsilon = 1e-9);
    }

    #[test]
    fn hover_wash_gives_the_download() {
        let mut a = air(Vector3::zeros());
        a.wake = Wash::new(hover_wake());
        let out = x3().loads(&a);
        let expected = 0.5 * RHO * (1.5f64 * 12.0).powi(2) * 6.0;
        assert_relative_eq!(out.download_n, expected, max_relative = 1e-12);
        assert_relative_eq!(
            out.loads.force_body,
            Vector3::new(0.0, 0.0, expected),
            epsilon = 1e-9
        );
        assert_relative_eq!(out.loads.moment_body, Vector3::zeros(), epsilon = 1e-9);
    }

    #[test]
    fn wash_is_not_counted_twice_in_forward_flight() {
        let fus = x3();
        let a = 3f64.to_radians();
        let dry = air(Vector3::new(30.0 * a.cos(), 0.0, 30.0 * a.sin()));
        let mut wet = dry;
        wet.wake = Wash::new(Wake {
            skew_sin_cos: 40f64.to_radians().sin_cos(),
            induced_vel_m_s: 6.0,
            ..hover_wake()
        });
        let d = fus.loads(&dry);
        let w = fus.loads(&wet);
        assert!(w.download_n > 0.0, "the wake reaches the fuselage");
        // The tables see the same angles; only the download term is added.
        assert_eq!((w.alpha_rad, w.beta_rad), (d.alpha_rad, d.beta_rad));
        assert_relative_eq!(
            w.loads.force_body - d.loads.force_body,
            Vector3::new(0.0, 0.0, w.download_n),
            epsilon = 1e-9
        );
    }

    #[test]
    fn moment_about_a_reference_point_ahead_of_the_cg_is_transferred() {
        let mut r = raw();
        r.reference_point_m = [1.0, 0.0, 0.0];
        let ahead = Fuselage::from_raw("fuselage", &r).unwrap();
        let at_cg = x3();
        let a = 5f64.to_radians();
        let v = Vector3::new(50.0 * a.cos(), 0.0, 50.0 * a.sin());
        let o1 = ahead.loads(&air(v));
        let o0 = at_cg.loads(&air(v));
        let q = 0.5 * RHO * 2500.0;
        let f = o1.loads.force_body;
        assert_relative_eq!(f, o0.loads.force_body, epsilon = 1e-9);
        // r × F with r = (1, 0, 0) is (0, −Fz, Fy): lift ahead of the CG pitches the nose up.
        assert_relative_eq!(o1.loads.moment_body.y, q * 1.5 - f.z, max_relative = 1e-9);
        assert!(o1.loads.moment_body.y > o0.loads.moment_body.y + 1.0);
        assert_relative_eq!(
            o1.loads.moment_body,
            o0.loads.moment_body + Vector3::new(1.0, 0.0, 0.0).cross(&f),
            epsilon = 1e-9
        );
    }

    #[test]
    fn zero_airspeed_gives_zero_and_no_nan() {
        let out = x3().loads(&air(Vector3::zeros()));
        assert_eq!(out.loads, Loads::default());
        assert!(out.alpha_rad.is_finite() && out.beta_rad.is_finite());
        // Pure sideways flight: finite, no lift.
        let out = x3().loads(&air(Vector3::new(0.0, 20.0, 0.0)));
        assert!(out.loads.force_body.iter().all(|c| c.is_finite()));
        assert_relative_eq!(out.beta_rad, std::f64::consts::FRAC_PI_2, epsilon = 1e-12);
        assert_relative_eq!(out.loads.force_body.z, 0.0, epsilon = 1e-12);
    }

    #[test]
    fn bad_tables_are_refused_with_keys() {
        let mut r = raw();
        r.alpha_deg = vec![-90.0, 0.0, 10.0, 20.0, 30.0, 60.0, 90.0];
        let e = Fuselage::from_raw("fuselage", &r).unwrap_err();
        assert_eq!(e.key(), Some("fuselage.alpha_deg"));

        let mut r = raw();
        r.beta_deg = vec![-30.0, -20.0, 0.0, 20.0, 30.0];
        let e = Fuselage::from_raw("fuselage", &r).unwrap_err();
        assert_eq!(e.key(), Some("fuselage.beta_deg"));

        let mut r = raw();
        r.lift_area_m2.pop();
        let e = Fuselage::from_raw("fuselage", &r).unwrap_err();
        assert_eq!(e.key(), Some("fuselage.lift_area_m2"));

        let mut r = raw();
        r.drag_area_m2[3] = -1.6;
        let e = Fuselage::from_raw("fuselage", &r).unwrap_err();
        assert_eq!(e.key(), Some("fuselage.drag_area_m2[3]"));

        let mut r = raw();
        r.download_area_m2 = -1.0;
        let e = Fuselage::from_raw("fuselage", &r).unwrap_err();
        assert_eq!(e.key(), Some("fuselage.download_area_m2"));

        let bad = format!("{X3_FUSELAGE}\nvolume_m3 = 12.0\n");
        assert!(toml::from_str::<RawFuselage>(&bad).is_err());
    }
}
