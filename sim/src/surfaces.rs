//! Lifting surfaces — wings, horizontal stabilisers, fins — and their control surfaces, each
//! a single aerodynamic centre with full-circle lift and drag coefficients.
//!
//! Sources: Padfield, *Helicopter Flight Dynamics*, ch. 3 (empennage forces, incidence from the
//! local velocity including rotor downwash) and ch. 4B; Prouty, *Helicopter Performance,
//! Stability and Control* (tail surfaces, flap effectiveness against flap-chord ratio);
//! the finite-wing induced drag `CL²/(π e AR)` is Prandtl's lifting-line result.
//!
//! # Geometry and signs
//!
//! A surface is placed by its aerodynamic centre `position_m` (from the CG, FRD body axes) and
//! its cant `c`, a rotation about body x. Its chordwise axis is body x and its lift-positive
//! normal is `n̂ = (0, sin c, −cos c)`: `cant_deg = 0` is a horizontal surface whose lift is up
//! (−z) for positive α, `cant_deg = 90` a vertical fin whose positive lift points right (+y).
//!
//! The velocity of the surface relative to the local air is `V_rel = V_point − V_wash`, where
//! `V_point` is the point's velocity relative to the undisturbed air and `V_wash` the main-rotor
//! wake's velocity there (`rotor_wash`, scaled by `rotor_wash_factor`). Only its components in
//! the (x̂, n̂) plane count, `V_p`; the spanwise component is ignored (no sweep or sideslip
//! effect on the surface's coefficients). Then
//!
//! - α = atan2(−V_rel·n̂, V_rel·x̂) + incidence + τ·δ (τ = control effectiveness, δ the control
//!   input in rad), wrapped to ±π;
//! - q = ½ ρ η |V_p|², η = `dynamic_pressure_ratio`;
//! - lift q S CL(α) along `(n̂ (V_p·x̂) − x̂ (V_p·n̂)) / |V_p|` (⟂ V_p, towards n̂ for positive
//!   CL), drag q S CD(α) along `−V_p/|V_p|`, both applied at `position_m`.
//!
//! Consequences the rest of the model relies on: a fin behind the CG meeting sideslip v > 0 (air
//! from the right) is pushed to −y and yaws the nose right (N > 0, weathercock stability); a
//! positive control input with positive effectiveness raises the surface's α, so on a fin
//! (cant 90°) it gives a +y force — a rudder behind the CG then yaws the nose left, and the
//! aircraft file picks the effectiveness sign for the pedal convention wanted. Mach effects are
//! ignored (the surfaces fly below M 0.4).
//!
//! # Aircraft file
//!
//! Each `[[surface]]` is `kind = "table"` (coefficients tabulated over α, `alpha_deg` spanning
//! −180…180, based on `area_m2`) or `kind = "parametric"` (generated, see
//! [`ParametricCoefficients`]: attached flow `CL = a α` up to `CLmax`, induced drag
//! `CD = CD0 + CL²/(π e AR)` with `AR = span²/area` and `e = span_efficiency` (default 0.8),
//! blended over `stall_blend_deg` (default 8) into flat-plate flow `CL = CDmax sin α cos α`,
//! `CD = CD0 + CDmax sin²α`; `lift_slope_per_rad` is the surface's, finite-span slope). The
//! optional `[surface.control]` names one of the six control inputs
//! `a1, b1, pd, theta0, pa, delta_r` and its effectiveness τ. Example:
//!
//! ```toml
//! [[surface]]
//! name = "box_wing"
//! kind = "parametric"
//! position_m = [0.3, 0.0, 0.9]
//! area_m2 = 8.0
//! span_m = 6.0
//! cant_deg = 0.0
//! incidence_deg = 4.0
//! rotor_wash_factor = 1.2
//! lift_slope_per_rad = 4.5
//! cl_max = 1.2
//! cd0 = 0.012
//! cd_max = 1.2
//! span_efficiency = 0.8        # optional, default 0.8
//! stall_blend_deg = 8.0        # optional, default 8
//!
//! [[surface]]
//! name = "fin_right"
//! kind = "table"
//! position_m = [-6.8, 1.3, -0.4]
//! area_m2 = 1.0
//! span_m = 1.2
//! cant_deg = 90.0
//! incidence_deg = 0.0
//! rotor_wash_factor = 0.0
//! dynamic_pressure_ratio = 0.9 # optional, default 1
//! alpha_deg = [-180.0, -90.0, -20.0, -12.0, 0.0, 12.0, 20.0, 90.0, 180.0]
//! cl = [0.0, 0.0, -0.7, -0.8, 0.0, 0.8, 0.7, 0.0, 0.0]
//! cd = [0.03, 1.1, 0.25, 0.05, 0.012, 0.05, 0.25, 1.1, 0.03]
//! [surface.control]
//! input = "delta_r"
//! effectiveness = 0.45
//! ```

use crate::angle::wrap_pi;
use crate::loads::{AirData, Loads};
use crate::table::Table1;
use crate::validate::{self, ConfigError};
use nalgebra::Vector3;
use serde::Deserialize;
use std::f64::consts::PI;

/// The control inputs a surface may be driven by, in the order of the `controls` array:
/// longitudinal and lateral cyclic, differential propeller pitch, collective, mean propeller
/// pitch, rudder.
pub const CONTROL_NAMES: [&str; 6] = ["a1", "b1", "pd", "theta0", "pa", "delta_r"];

/// Default span (Oswald) efficiency e of the parametric induced drag.
pub const DEFAULT_SPAN_EFFICIENCY: f64 = 0.8;

/// Default width of the blend from attached to flat-plate flow past stall (deg).
pub const DEFAULT_STALL_BLEND_DEG: f64 = 8.0;

/// Default ratio of the local dynamic pressure to the free stream's.
pub const DEFAULT_DYNAMIC_PRESSURE_RATIO: f64 = 1.0;

/// Below this |V_p|² (m²/s²) the surface carries no load (and no direction is formed).
const MIN_SPEED_SQ: f64 = 1e-12;

/// Aspect ratios a parametric surface may have (span²/area).
const MIN_ASPECT_RATIO: f64 = 0.2;
const MAX_ASPECT_RATIO: f64 = 40.0;

/// Spacing of the generated parametric tables (deg).
const PARAMETRIC_STEP_DEG: f64 = 1.0;

/// How the coefficients of a surface are given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceKind {
    /// `alpha_deg`, `cl`, `cd` tables.
    Table,
    /// Generated from `lift_slope_per_rad`, `cl_max`, `cd0`, `cd_max` (and optionally
    /// `span_efficiency`, `stall_blend_deg`).
    Parametric,
}

/// A control surface on a lifting surface, as written in the file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawControl {
    /// One of [`CONTROL_NAMES`].
    pub input: String,
    /// τ in Δα = τ·δ.
    pub effectiveness: f64,
}

/// A `[[surface]]` entry of the aircraft file (see the module docs).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSurface {
    pub name: String,
    pub kind: SurfaceKind,
    pub position_m: [f64; 3],
    pub area_m2: f64,
    pub span_m: f64,
    pub cant_deg: f64,
    pub incidence_deg: f64,
    pub rotor_wash_factor: f64,
    #[serde(default = "default_dynamic_pressure_ratio")]
    pub dynamic_pressure_ratio: f64,
    #[serde(default)]
    pub control: Option<RawControl>,
    // kind = "table"
    #[serde(default)]
    pub alpha_deg: Option<Vec<f64>>,
    #[serde(default)]
    pub cl: Option<Vec<f64>>,
    #[serde(default)]
    pub cd: Option<Vec<f64>>,
    // kind = "parametric"
    #[serde(default)]
    pub lift_slope_per_rad: Option<f64>,
    #[serde(default)]
    pub cl_max: Option<f64>,
    #[serde(default)]
    pub cd0: Option<f64>,
    #[serde(default)]
    pub cd_max: Option<f64>,
    #[serde(default)]
    pub span_efficiency: Option<f64>,
    #[serde(default)]
    pub stall_blend_deg: Option<f64>,
}

fn default_dynamic_pressure_ratio() -> f64 {
    DEFAULT_DYNAMIC_PRESSURE_RATIO
}

/// A validated control surface: Δα = `effectiveness` · `controls[input]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Control {
    /// Index into the controls array, see [`CONTROL_NAMES`].
    pub input: usize,
    pub effectiveness: f64,
}

/// The parametric full-circle coefficient model of a finite surface (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParametricCoefficients {
    /// Finite-surface lift-curve slope (1/rad).
    pub lift_slope_per_rad: f64,
    /// Lift coefficient at which attached flow ends.
    pub cl_max: f64,
    /// Zero-lift drag coefficient.
    pub cd0: f64,
    /// Flat-plate drag coefficient at 90°.
    pub cd_max: f64,
    /// span²/area.
    pub aspect_ratio: f64,
    /// Span (Oswald) efficiency e.
    pub span_efficiency: f64,
    /// Width of the stall blend (rad).
    pub stall_blend_rad: f64,
}

impl ParametricCoefficients {
    /// (CL, CD) at `alpha_rad` ∈ [−π, π].
    pub fn eval(&self, alpha_rad: f64) -> (f64, f64) {
        let k_induced = 1.0 / (PI * self.span_efficiency * self.aspect_ratio);
        let attached = |a: f64| {
            let cl = self.lift_slope_per_rad * a;
            (cl, self.cd0 + k_induced * cl * cl)
        };
        let (s, c) = alpha_rad.sin_cos();
        let plate = (self.cd_max * s * c, self.cd0 + self.cd_max * s * s);
        let alpha_stall = self.cl_max / self.lift_slope_per_rad;
        let x = alpha_rad.abs();
        if x <= alpha_stall {
            attached(alpha_rad)
        } else if x <= alpha_stall + self.stall_blend_rad {
            let f = (x - alpha_stall) / self.stall_blend_rad;
            let edge = attached(alpha_stall.copysign(alpha_rad));
            (
                edge.0 + f * (plate.0 - edge.0),
                edge.1 + f * (plate.1 - edge.1),
            )
        } else {
            plate
        }
    }

    /// CL and CD tables over −180…180° on a uniform 1° grid (α in rad); `key` names them.
    pub fn tables(&self, key: &str) -> Result<(Table1, Table1), ConfigError> {
        let n = (360.0 / PARAMETRIC_STEP_DEG).round() as usize;
        let alpha: Vec<f64> = (0..=n)
            .map(|i| (-180.0 + PARAMETRIC_STEP_DEG * i as f64).to_radians())
            .collect();
        let (cl, cd): (Vec<f64>, Vec<f64>) = alpha.iter().map(|&a| self.eval(a)).unzip();
        Ok((
            Table1::new(&validate::key(key, "cl"), alpha.clone(), cl)?,
            Table1::new(&validate::key(key, "cd"), alpha, cd)?,
        ))
    }
}

/// A validated lifting surface, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    pub name: String,
    /// Aerodynamic centre from the CG, body axes (m).
    pub position_body: Vector3<f64>,
    pub area_m2: f64,
    pub span_m: f64,
    /// The lift-positive normal n̂ = (0, sin c, −cos c), body axes, of the cant c (the rotation
    /// about body x: 0 horizontal, lift up; π/2 vertical, lift right).
    normal_body: Vector3<f64>,
    pub incidence_rad: f64,
    pub control: Option<Control>,
    pub rotor_wash_factor: f64,
    pub dynamic_pressure_ratio: f64,
    /// CL and CD over α, on the same breakpoints (a lookup locates α once).
    cl: Table1,
    cd: Table1,
}

/// What a surface produces at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceOutput {
    /// Force and moment about the CG, body axes.
    pub loads: Loads,
    /// q S CL (N): the lift, positive when it points to the n̂ side of the relative wind.
    pub lift_n: f64,
    /// Effective angle of attack including incidence and control (rad, ±π).
    pub alpha_rad: f64,
    /// A coefficient table was driven past its data.
    pub clamped: bool,
}

impl Surface {
    /// Validates a raw surface; `section` is its path in the file (`surface[2]`).
    pub fn from_raw(section: &str, raw: &RawSurface) -> Result<Self, ConfigError> {
        let k = |n: &str| validate::key(section, n);
        if raw.name.trim().is_empty() {
            return Err(ConfigError::invalid(k("name"), "must not be empty"));
        }
        let position_body = validate::vec3(&k("position_m"), raw.position_m, 50.0)?;
        let area_m2 = validate::positive(&k("area_m2"), raw.area_m2, 200.0)?;
        let span_m = validate::positive(&k("span_m"), raw.span_m, 60.0)?;
        let cant_rad =
            validate::in_range(&k("cant_deg"), raw.cant_deg, -180.0, 180.0)?.to_radians();
        let incidence_rad =
            validate::in_range(&k("incidence_deg"), raw.incidence_deg, -45.0, 45.0)?.to_radians();
        let rotor_wash_factor =
            validate::in_range(&k("rotor_wash_factor"), raw.rotor_wash_factor, 0.0, 2.5)?;
        let dynamic_pressure_ratio = validate::in_range(
            &k("dynamic_pressure_ratio"),
            raw.dynamic_pressure_ratio,
            0.5,
            1.2,
        )?;
        let control = match &raw.control {
            None => None,
            Some(c) => {
                let input = CONTROL_NAMES
                    .iter()
                    .position(|&n| n == c.input)
                    .ok_or_else(|| {
                        ConfigError::invalid(
                            k("control.input"),
                            format!(
                                "`{}` is not a control; expected one of {}",
                                c.input,
                                CONTROL_NAMES.join(", ")
                            ),
                        )
                    })?;
                let effectiveness =
                    validate::in_range(&k("control.effectiveness"), c.effectiveness, -1.0, 1.0)?;
                Some(Control {
                    input,
                    effectiveness,
                })
            }
        };
        let (cl, cd) = match raw.kind {
            SurfaceKind::Table => {
                refuse_present(
                    section,
                    "table",
                    &[
                        ("lift_slope_per_rad", raw.lift_slope_per_rad.is_some()),
                        ("cl_max", raw.cl_max.is_some()),
                        ("cd0", raw.cd0.is_some()),
                        ("cd_max", raw.cd_max.is_some()),
                        ("span_efficiency", raw.span_efficiency.is_some()),
                        ("stall_blend_deg", raw.stall_blend_deg.is_some()),
                    ],
                )?;
                let alpha_deg = required(section, "table", "alpha_deg", raw.alpha_deg.as_ref())?;
                let cl = required(section, "table", "cl", raw.cl.as_ref())?;
                let cd = required(section, "table", "cd", raw.cd.as_ref())?;
                full_circle_axis(&k("alpha_deg"), alpha_deg, 180.0)?;
                validate::all_in_range(&k("cl"), cl, -5.0, 5.0)?;
                validate::all_in_range(&k("cd"), cd, 0.0, 5.0)?;
                let alpha: Vec<f64> = alpha_deg.iter().map(|a| a.to_radians()).collect();
                (
                    Table1::new(&k("cl"), alpha.clone(), cl.clone())?,
                    Table1::new(&k("cd"), alpha, cd.clone())?,
                )
            }
            SurfaceKind::Parametric => {
                refuse_present(
                    section,
                    "parametric",
                    &[
                        ("alpha_deg", raw.alpha_deg.is_some()),
                        ("cl", raw.cl.is_some()),
                        ("cd", raw.cd.is_some()),
                    ],
                )?;
                let param = |name: &str, v: Option<f64>, lo: f64, hi: f64| {
                    let v = *required(section, "parametric", name, v.as_ref())?;
                    validate::in_range(&k(name), v, lo, hi)
                };
                let aspect_ratio = span_m * span_m / area_m2;
                if !(MIN_ASPECT_RATIO..=MAX_ASPECT_RATIO).contains(&aspect_ratio) {
                    return Err(ConfigError::invalid(
                        k("span_m"),
                        format!(
                            "aspect ratio span²/area = {aspect_ratio:.3} is outside \
                             {MIN_ASPECT_RATIO} to {MAX_ASPECT_RATIO}"
                        ),
                    ));
                }
                let p = ParametricCoefficients {
                    lift_slope_per_rad: param(
                        "lift_slope_per_rad",
                        raw.lift_slope_per_rad,
                        0.5,
                        8.0,
                    )?,
                    cl_max: param("cl_max", raw.cl_max, 0.2, 3.0)?,
                    cd0: param("cd0", raw.cd0, 0.0, 0.2)?,
                    cd_max: param("cd_max", raw.cd_max, 0.5, 2.5)?,
                    aspect_ratio,
                    span_efficiency: validate::in_range(
                        &k("span_efficiency"),
                        raw.span_efficiency.unwrap_or(DEFAULT_SPAN_EFFICIENCY),
                        0.3,
                        1.5,
                    )?,
                    stall_blend_rad: validate::in_range(
                        &k("stall_blend_deg"),
                        raw.stall_blend_deg.unwrap_or(DEFAULT_STALL_BLEND_DEG),
                        0.5,
                        30.0,
                    )?
                    .to_radians(),
                };
                p.tables(section)?
            }
        };
        Ok(Self {
            name: raw.name.clone(),
            position_body,
            area_m2,
            span_m,
            normal_body: {
                let (s, c) = cant_rad.sin_cos();
                Vector3::new(0.0, s, -c)
            },
            incidence_rad,
            control,
            rotor_wash_factor,
            dynamic_pressure_ratio,
            cl,
            cd,
        })
    }

    /// The lift-positive normal n̂ = (0, sin c, −cos c), body axes, c the cant.
    #[inline]
    pub fn normal_body(&self) -> Vector3<f64> {
        self.normal_body
    }

    /// (CL, CD) at an effective angle of attack (any value, wrapped to ±π).
    pub fn coefficients(&self, alpha_rad: f64) -> (f64, f64) {
        let a = wrap_pi(alpha_rad);
        (self.cl.at(a), self.cd.at(a))
    }

    /// Force and moment about the CG at one instant; `controls` in the order of
    /// [`CONTROL_NAMES`] (rad).
    pub fn loads(&self, air: &AirData, controls: &[f64; 6]) -> SurfaceOutput {
        let wash_body = air
            .wake
            .velocity_body(&self.position_body, self.rotor_wash_factor);
        let vel_rel_body = air.point_vel_air_body(&self.position_body) - wash_body;
        let x_hat = Vector3::x();
        let n_hat = self.normal_body();
        let v_x = vel_rel_body.x;
        let v_n = vel_rel_body.dot(&n_hat);
        let delta = self.control.map_or(0.0, |c| {
            c.effectiveness * controls.get(c.input).copied().unwrap_or(0.0)
        });
        let alpha_rad = wrap_pi((-v_n).atan2(v_x) + self.incidence_rad + delta);
        // CL and CD share their breakpoints.
        let at_alpha = self.cl.position(alpha_rad);
        let cl = self.cl.at_position(at_alpha);
        let cd = self.cd.at_position(at_alpha);
        let clamped = cl.clamped || cd.clamped;
        let speed_sq = v_x * v_x + v_n * v_n;
        if !(speed_sq.is_finite() && speed_sq > MIN_SPEED_SQ) {
            return SurfaceOutput {
                loads: Loads::default(),
                lift_n: 0.0,
                alpha_rad,
                clamped,
            };
        }
        let speed = speed_sq.sqrt();
        let q_s = 0.5 * air.density_kg_m3 * self.dynamic_pressure_ratio * speed_sq * self.area_m2;
        let lift_n = q_s * cl.value;
        let drag_n = q_s * cd.value;
        let lift_dir_body = (n_hat * v_x - x_hat * v_n) / speed;
        let drag_dir_body = -(x_hat * v_x + n_hat * v_n) / speed;
        let force_body = lift_dir_body * lift_n + drag_dir_body * drag_n;
        SurfaceOutput {
            loads: Loads::at_point(force_body, &self.position_body),
            lift_n,
            alpha_rad,
            clamped,
        }
    }
}

/// Checks a table's angle breakpoints (deg) increase and span ±`half_span_deg`.
pub(crate) fn full_circle_axis(
    key: &str,
    values_deg: &[f64],
    half_span_deg: f64,
) -> Result<(), ConfigError> {
    validate::breakpoints(key, values_deg, 3)?;
    let first = values_deg[0];
    let last = values_deg[values_deg.len() - 1];
    if first > -half_span_deg || last < half_span_deg {
        return Err(ConfigError::invalid(
            key,
            format!("must span -{half_span_deg} to {half_span_deg}, found {first} to {last}"),
        ));
    }
    Ok(())
}

fn required<'a, T>(
    section: &str,
    kind: &str,
    name: &str,
    value: Option<&'a T>,
) -> Result<&'a T, ConfigError> {
    value.ok_or_else(|| {
        ConfigError::invalid(
            validate::key(section, name),
            format!("required with kind = \"{kind}\""),
        )
    })
}

fn refuse_present(section: &str, kind: &str, keys: &[(&str, bool)]) -> Result<(), ConfigError> {
    match keys.iter().find(|(_, present)| *present) {
        Some((name, _)) => Err(ConfigError::invalid(
            validate::key(section, name),
            format!("not used with kind = \"{kind}\""),
        )),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loads::Wake;
    use crate::rotor_wash::Wash;
    use approx::assert_relative_eq;

    const RHO: f64 = 1.225;

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct File {
        surface: Vec<RawSurface>,
    }

    /// X3-class estimates (test values only): box wing 8 m², 6 m span, 4° incidence,
    /// a = 4.5/rad, CLmax 1.2; horizontal tail 2.5 m² 6.5 m aft; two 1 m² fins 6.8 m aft with
    /// a 25 %-chord rudder, τ ≈ 0.45.
    const X3_SURFACES: &str = r#"
        [[surface]]
        name = "box_wing"
        kind = "parametric"
        position_m = [0.3, 0.0, 0.9]
        area_m2 = 8.0
        span_m = 6.0
        cant_deg = 0.0
        incidence_deg = 4.0
        rotor_wash_factor = 1.0
        lift_slope_per_rad = 4.5
        cl_max = 1.2
        cd0 = 0.012
        cd_max = 1.2

        [[surface]]
        name = "h_tail"
        kind = "parametric"
        position_m = [-6.5, 0.0, -0.3]
        area_m2 = 2.5
        span_m = 2.6
        cant_deg = 0.0
        incidence_deg = 0.0
        rotor_wash_factor = 0.0
        dynamic_pressure_ratio = 0.9
        lift_slope_per_rad = 3.5
        cl_max = 1.0
        cd0 = 0.012
        cd_max = 1.2

        [[surface]]
        name = "fin_right"
        kind = "table"
        position_m = [-6.8, 1.3, -0.4]
        area_m2 = 1.0
        span_m = 1.2
        cant_deg = 90.0
        incidence_deg = 0.0
        rotor_wash_factor = 0.0
        alpha_deg = [-180.0, -90.0, -20.0, -12.0, 0.0, 12.0, 20.0, 90.0, 180.0]
        cl = [0.0, 0.0, -0.7, -0.8, 0.0, 0.8, 0.7, 0.0, 0.0]
        cd = [0.03, 1.1, 0.25, 0.05, 0.012, 0.05, 0.25, 1.1, 0.03]
        [surface.control]
        input = "delta_r"
        effectiveness = 0.45
    "#;

    fn raw_surfaces() -> Vec<RawSurface> {
        toml::from_str::<File>(X3_SURFACES).unwrap().surface
    }

    fn x3(i: usize) -> Surface {
        Surface::from_raw(&format!("surface[{i}]"), &raw_surfaces()[i]).unwrap()
    }

    fn air(vel_air_body: Vector3<f64>) -> AirData {
        AirData::sea_level(vel_air_body, Vector3::zeros())
    }

    const NO_CONTROLS: [f64; 6] = [0.0; 6];

    #[test]
    fn module_doc_example_is_valid() {
        let text = crate::validate::toml_doc_example(include_str!("surfaces.rs"));
        let file: File = toml::from_str(&text).unwrap();
        assert_eq!(file.surface.len(), 2);
        let wing = Surface::from_raw("surface[0]", &file.surface[0]).unwrap();
        let fin = Surface::from_raw("surface[1]", &file.surface[1]).unwrap();
        assert_eq!(wing.name, "box_wing");
        assert_relative_eq!(fin.dynamic_pressure_ratio, 0.9);
        assert_eq!(fin.control.map(|c| c.input), Some(5));
    }

    #[test]
    fn horizontal_surface_at_five_degrees_lifts_up_with_q_s_cl_and_drags_aft() {
        let mut raw = raw_surfaces()[0].clone();
        raw.incidence_deg = 0.0;
        let wing = Surface::from_raw("surface[0]", &raw).unwrap();
        let a = 5f64.to_radians();
        let v = Vector3::new(60.0, 0.0, 60.0 * a.tan());
        let out = wing.loads(&air(v), &NO_CONTROLS);
        assert_relative_eq!(out.alpha_rad, a, epsilon = 1e-12);
        assert!(!out.clamped);
        let q = 0.5 * RHO * v.norm_squared();
        let cl = 4.5 * a;
        let ar = 36.0 / 8.0;
        let cd = 0.012 + cl * cl / (PI * 0.8 * ar);
        assert_relative_eq!(out.lift_n, q * 8.0 * cl, max_relative = 1e-6);
        let f = out.loads.force_body;
        assert!(f.z < 0.0, "lift is up: {f}");
        // Components along the lift direction (⟂ V, up) and against V.
        let v_hat = v / v.norm();
        let lift_dir = Vector3::new(v_hat.z, 0.0, -v_hat.x);
        assert_relative_eq!(f.dot(&lift_dir), q * 8.0 * cl, max_relative = 1e-6);
        assert_relative_eq!(-f.dot(&v_hat), q * 8.0 * cd, max_relative = 1e-6);
        assert!(-f.dot(&v_hat) > 0.0, "drag opposes the motion (aft)");
        assert_eq!(f.y, 0.0);
        assert_relative_eq!(
            out.loads.moment_body,
            wing.position_body.cross(&f),
            epsilon = 1e-9
        );
    }

    #[test]
    fn fin_in_sideslip_gives_weathercock_stability() {
        let fin = x3(2);
        let beta = 5f64.to_radians();
        let v = Vector3::new(50.0 * beta.cos(), 50.0 * beta.sin(), 0.0);
        let out = fin.loads(&air(v), &NO_CONTROLS);
        assert!(out.alpha_rad < 0.0);
        let f = out.loads.force_body;
        assert!(f.y < 0.0, "side force to the left: {f}");
        assert!(
            out.loads.moment_body.z > 0.0,
            "nose right: {}",
            out.loads.moment_body
        );
        // Larger sideslip, larger restoring moment (within attached flow).
        let v2 = Vector3::new(50.0 * (2.0 * beta).cos(), 50.0 * (2.0 * beta).sin(), 0.0);
        let out2 = fin.loads(&air(v2), &NO_CONTROLS);
        assert!(out2.loads.moment_body.z > out.loads.moment_body.z);
        // Without sideslip the fin carries no side force.
        let out0 = fin.loads(&air(Vector3::new(50.0, 0.0, 0.0)), &NO_CONTROLS);
        assert_relative_eq!(out0.loads.force_body.y, 0.0, epsilon = 1e-12);
    }

    #[test]
    fn positive_rudder_pushes_the_fin_to_plus_y() {
        let fin = x3(2);
        let mut controls = NO_CONTROLS;
        controls[5] = 10f64.to_radians();
        let out = fin.loads(&air(Vector3::new(50.0, 0.0, 0.0)), &controls);
        assert_relative_eq!(out.alpha_rad, 0.45 * 10f64.to_radians(), epsilon = 1e-12);
        assert!(out.loads.force_body.y > 0.0, "{}", out.loads.force_body);
        assert!(out.loads.moment_body.z < 0.0, "tail right, nose left");
        // Other inputs do not move it.
        let mut others = [0.1; 6];
        others[5] = 0.0;
        let out = fin.loads(&air(Vector3::new(50.0, 0.0, 0.0)), &others);
        assert_relative_eq!(out.loads.force_body.y, 0.0, epsilon = 1e-12);
    }

    #[test]
    fn horizontal_tail_behind_cg_is_statically_stable() {
        let tail = x3(1);
        let pitch = |alpha_deg: f64| {
            let a = f64::to_radians(alpha_deg);
            let v = Vector3::new(60.0 * a.cos(), 0.0, 60.0 * a.sin());
            tail.loads(&air(v), &NO_CONTROLS).loads.moment_body.y
        };
        assert!(pitch(2.0) < pitch(0.0), "nose-down for +α");
        assert!(pitch(4.0) < pitch(2.0));
        assert!(pitch(-2.0) > pitch(0.0));
        // q η S CL(α) at 6.5 m: dM/dα ≈ −x·q η S a.
        let q = 0.5 * RHO * 3600.0;
        let slope = (pitch(1.0) - pitch(-1.0)) / 2f64.to_radians();
        assert_relative_eq!(slope, -6.5 * q * 0.9 * 2.5 * 3.5, max_relative = 0.05);
    }

    #[test]
    fn wing_under_the_hover_wake_gets_a_download() {
        let wing = x3(0);
        let mut a = air(Vector3::zeros());
        a.wake = Wash::new(Wake::x3_hover(0.0));
        let out = wing.loads(&a, &NO_CONTROLS);
        let f = out.loads.force_body;
        assert!(f.z > 0.0, "download: {f}");
        // Flow straight down through a surface at +4° incidence: α = −86°, drag ≈ q S CD.
        assert_relative_eq!(out.alpha_rad, (-86f64).to_radians(), epsilon = 1e-9);
        let q = 0.5 * RHO * 144.0;
        let (_, cd) = wing.coefficients(out.alpha_rad);
        assert_relative_eq!(f.z, q * 8.0 * cd, max_relative = 1e-9);
        assert!(f.z > 0.9 * q * 8.0 * 1.2);
        // Switch the wash off: nothing.
        let mut dry = wing.clone();
        dry.rotor_wash_factor = 0.0;
        assert_eq!(dry.loads(&a, &NO_CONTROLS).loads, Loads::default());
    }

    #[test]
    fn zero_velocity_gives_zero_load_and_no_nan() {
        for i in 0..3 {
            let s = x3(i);
            let out = s.loads(&air(Vector3::zeros()), &[0.1; 6]);
            assert_eq!(out.loads, Loads::default());
            assert_eq!(out.lift_n, 0.0);
            assert!(out.alpha_rad.is_finite());
        }
        // Purely spanwise flow over the wing is ignored too.
        let out = x3(0).loads(&air(Vector3::new(0.0, 30.0, 0.0)), &NO_CONTROLS);
        assert_eq!(out.loads, Loads::default());
    }

    #[test]
    fn parametric_coefficients_are_continuous_odd_and_have_induced_drag() {
        let p = ParametricCoefficients {
            lift_slope_per_rad: 4.5,
            cl_max: 1.2,
            cd0: 0.012,
            cd_max: 1.2,
            aspect_ratio: 4.5,
            span_efficiency: DEFAULT_SPAN_EFFICIENCY,
            stall_blend_rad: 8f64.to_radians(),
        };
        let (cl, cd) = p.eval(0.1);
        assert_relative_eq!(cl, 0.45);
        assert_relative_eq!(cd, 0.012 + 0.45 * 0.45 / (PI * 0.8 * 4.5));
        let mut prev = p.eval(-PI);
        for i in 1..=36000 {
            let a = -PI + 2.0 * PI * i as f64 / 36000.0;
            let now = p.eval(a);
            assert!(
                (now.0 - prev.0).abs() < 0.01 && (now.1 - prev.1).abs() < 0.01,
                "{a}"
            );
            let mirror = p.eval(-a);
            assert_relative_eq!(now.0, -mirror.0, epsilon = 1e-12);
            assert_relative_eq!(now.1, mirror.1, epsilon = 1e-12);
            prev = now;
        }
        assert_relative_eq!(p.eval(PI / 2.0).1, 1.212, epsilon = 1e-12);
        // The peak lift is CLmax, at stall.
        assert_relative_eq!(p.eval(1.2 / 4.5).0, 1.2, epsilon = 1e-12);
    }

    #[test]
    fn validation_names_the_keys() {
        let raws = raw_surfaces();
        let mut r = raws[2].clone();
        r.alpha_deg = Some(vec![-90.0, 0.0, 90.0]);
        r.cl = Some(vec![0.0, 0.0, 0.0]);
        r.cd = Some(vec![1.0, 0.01, 1.0]);
        let e = Surface::from_raw("surface[2]", &r).unwrap_err();
        assert_eq!(e.key(), Some("surface[2].alpha_deg"));

        let mut r = raws[0].clone();
        r.area_m2 = -8.0;
        let e = Surface::from_raw("surface[0]", &r).unwrap_err();
        assert_eq!(e.key(), Some("surface[0].area_m2"));
        assert!(e.to_string().contains("-8"), "{e}");

        let mut r = raws[2].clone();
        r.control = Some(RawControl {
            input: "rudder".into(),
            effectiveness: 0.45,
        });
        let e = Surface::from_raw("surface[2]", &r).unwrap_err();
        assert_eq!(e.key(), Some("surface[2].control.input"));

        let mut r = raws[0].clone();
        r.cl_max = None;
        let e = Surface::from_raw("surface[0]", &r).unwrap_err();
        assert_eq!(e.key(), Some("surface[0].cl_max"));

        let mut r = raws[0].clone();
        r.cd = Some(vec![0.0; 3]);
        let e = Surface::from_raw("surface[0]", &r).unwrap_err();
        assert_eq!(e.key(), Some("surface[0].cd"));

        let mut r = raws[2].clone();
        r.cd = Some(vec![0.03, 1.1, 0.25, 0.05, -0.01, 0.05, 0.25, 1.1, 0.03]);
        let e = Surface::from_raw("surface[2]", &r).unwrap_err();
        assert_eq!(e.key(), Some("surface[2].cd[4]"));

        let mut r = raws[1].clone();
        r.rotor_wash_factor = 3.0;
        let e = Surface::from_raw("surface[1]", &r).unwrap_err();
        assert_eq!(e.key(), Some("surface[1].rotor_wash_factor"));

        // Unknown keys are refused by the parser.
        let bad = X3_SURFACES.replace("span_m = 6.0", "span_m = 6.0\nsweep_deg = 10.0");
        assert!(toml::from_str::<File>(&bad).is_err());
    }

    #[test]
    fn defaults_apply() {
        let s = x3(0);
        assert_eq!(s.dynamic_pressure_ratio, DEFAULT_DYNAMIC_PRESSURE_RATIO);
        assert!(s.control.is_none());
        let fin = x3(2);
        assert_eq!(
            fin.control,
            Some(Control {
                input: 5,
                effectiveness: 0.45
            })
        );
        assert_relative_eq!(
            fin.normal_body(),
            Vector3::new(0.0, 1.0, 0.0),
            epsilon = 1e-15
        );
    }
}
