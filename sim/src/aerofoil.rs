//! Aerofoil section coefficients CL(α, M) and CD(α, M) over the full circle α ∈ [−180°, 180°],
//! for blade elements (which meet reverse flow on the retreating side) and lifting surfaces.
//!
//! An aerofoil is either given as tables in the aircraft file, or generated from a few
//! published section properties (`kind = "parametric"`):
//!
//! - attached flow, |α| ≤ α_stall = CLmax·β/a: CL = a·α/β with the Prandtl–Glauert factor
//!   β = √(1 − M²) (β floored at 0.44, i.e. M ≥ 0.9 is treated as M = 0.9; the slope rises
//!   with Mach, CLmax does not, so the section stalls earlier), and
//!   CD = δ0 + δ2·CL² + ΔCD(M) (Helisim's profile-drag form, Padfield ch. 3);
//! - compressibility drag rise by Lock's fourth-power law, ΔCD = 20 (M − M_crit)⁴ above
//!   M_crit = M_dd − (0.1/80)^(1/3) (Mason, *Configuration Aerodynamics*, ch. 7);
//! - separated flow (including reverse flow near ±180°): a flat plate, CL = CDmax·sin α cos α and
//!   CD = δ0 + CDmax·sin²α (Hoerner; Leishman, *Principles of Helicopter Aerodynamics*, §7);
//! - between α_stall and α_stall + `stall_blend_deg` the two are blended linearly.
//!
//! Both forms are stored as one bilinear table of (CL, CD) pairs on a uniform 1° × 0.05 Mach
//! grid (α −180…180°, M 0…1, clamped above M = 1), so a lookup is O(1) with no branching on the
//! model. A table given in the file is resampled onto that grid at load by bilinear
//! interpolation of its own breakpoints; values at breakpoints on the grid are kept exactly.
//!
//! The table is kept by cell ([`Cell`]): the four corners' CL and CD of each 1° × 0.05 cell in
//! one 64-byte cache line, so that a lookup ([`grid_position`], [`Aerofoil::cell`], then
//! [`Cell::interpolate`]) reads one line (a row-major grid of corners needs two to four, and
//! the blade-element loops look up ≈ 10⁵ elements per simulated second). The cells are shared
//! between clones of an aerofoil.

use crate::angle::wrap_pi;
use crate::table::Table2;

/// Grid of the stored table: α step (deg), Mach step, and their counts.
const ALPHA_STEP_DEG: f64 = 1.0;
const ALPHA_POINTS: usize = 361;
const MACH_STEP: f64 = 0.05;
const MACH_POINTS: usize = 21;
use crate::validate::{self, ConfigError};
use serde::Deserialize;
use std::f64::consts::PI;
use std::sync::Arc;

/// An aerofoil section as written in the aircraft file.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RawAerofoil {
    /// Generated from section properties.
    Parametric {
        name: String,
        /// Incompressible lift-curve slope a0 (1/rad).
        lift_slope_per_rad: f64,
        /// Maximum lift coefficient in attached flow (incompressible).
        cl_max: f64,
        /// Profile drag at zero lift, δ0.
        cd0: f64,
        /// Lift-dependent profile drag, δ2 in CD = δ0 + δ2·CL².
        cd_cl2: f64,
        /// Flat-plate drag at 90° (CDmax).
        cd_max: f64,
        /// Drag-divergence Mach number M_dd.
        mach_drag_divergence: f64,
        /// Width of the blend from attached to flat-plate flow past stall (deg).
        #[serde(default = "default_blend_deg")]
        stall_blend_deg: f64,
        /// Apply the Prandtl–Glauert factor to the lift slope. Off for sections whose slope is
        /// already an effective value over the disc (Helisim's a0).
        #[serde(default = "default_true")]
        prandtl_glauert: bool,
    },
    /// Given as tables: `cl[i][j]` and `cd[i][j]` at `alpha_deg[i]`, `mach[j]`.
    /// `alpha_deg` must span −180…180.
    Table {
        name: String,
        alpha_deg: Vec<f64>,
        mach: Vec<f64>,
        cl: Vec<Vec<f64>>,
        cd: Vec<Vec<f64>>,
    },
}

fn default_blend_deg() -> f64 {
    8.0
}

fn default_true() -> bool {
    true
}

/// A parametric section named `name` for tests ([`RawAerofoil::Parametric`]): lift slope a0
/// (1/rad), CLmax, δ0, δ2 and M_dd as given, CDmax 2, the default stall blend, Prandtl–Glauert
/// as given.
#[cfg(test)]
pub(crate) fn test_section(
    name: &str,
    lift_slope_per_rad: f64,
    cl_max: f64,
    cd0: f64,
    cd_cl2: f64,
    mach_drag_divergence: f64,
    prandtl_glauert: bool,
) -> Aerofoil {
    let raw = RawAerofoil::Parametric {
        name: name.into(),
        lift_slope_per_rad,
        cl_max,
        cd0,
        cd_cl2,
        cd_max: 2.0,
        mach_drag_divergence,
        stall_blend_deg: default_blend_deg(),
        prandtl_glauert,
    };
    Aerofoil::from_raw("aerofoil[0]", &raw).expect("a valid test section")
}

impl RawAerofoil {
    /// The aerofoil's name, by which rotors, propellers and surfaces refer to it.
    pub fn name(&self) -> &str {
        match self {
            Self::Parametric { name, .. } | Self::Table { name, .. } => name,
        }
    }
}

/// Section coefficients over α ∈ [−π, π] and Mach.
#[derive(Debug, Clone, PartialEq)]
pub struct Aerofoil {
    pub name: String,
    /// The cell from α = −180° + i·1°, M = j·0.05 at `i * (MACH_POINTS - 1) + j`.
    cells: Arc<[Cell]>,
}

/// One cell of the stored grid, α_i…α_(i+1) × M_j…M_(j+1), in one cache line: CL and CD at its
/// corners, `(CL, CD)(α_i), (CL, CD)(α_(i+1))` at M_j in `mach_lo` and the same at M_(j+1) in
/// `mach_hi`, so that one interpolation in Mach gives both coefficients on both α edges at
/// once (four lanes).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub struct Cell {
    mach_lo: [f64; 4],
    mach_hi: [f64; 4],
}

impl Cell {
    /// The cell from (CL, CD) at its corners (α_i, M_j), (α_i, M_(j+1)), (α_(i+1), M_j),
    /// (α_(i+1), M_(j+1)).
    fn new([c00, c01, c10, c11]: [(f64, f64); 4]) -> Self {
        Self {
            mach_lo: [c00.0, c00.1, c10.0, c10.1],
            mach_hi: [c01.0, c01.1, c11.0, c11.1],
        }
    }

    /// (CL, CD) at the fractions `ta` across the cell in α and `tm` in Mach (each in [0, 1]):
    /// bilinear, along Mach on both α edges, then along α.
    #[inline(always)]
    pub fn interpolate(&self, ta: f64, tm: f64) -> (f64, f64) {
        let (lo, hi) = (&self.mach_lo, &self.mach_hi);
        let e: [f64; 4] = std::array::from_fn(|k| lo[k] + tm * (hi[k] - lo[k]));
        (e[0] + ta * (e[2] - e[0]), e[1] + ta * (e[3] - e[1]))
    }
}

impl Aerofoil {
    /// Validates a raw section; `section` is its path in the file (`aerofoil[1]`).
    pub fn from_raw(section: &str, raw: &RawAerofoil) -> Result<Self, ConfigError> {
        let k = |n: &str| validate::key(section, n);
        match raw {
            RawAerofoil::Parametric {
                name,
                lift_slope_per_rad,
                cl_max,
                cd0,
                cd_cl2,
                cd_max,
                mach_drag_divergence,
                stall_blend_deg,
                prandtl_glauert,
            } => {
                let a0 =
                    validate::in_range(&k("lift_slope_per_rad"), *lift_slope_per_rad, 1.0, 8.0)?;
                let cl_max = validate::in_range(&k("cl_max"), *cl_max, 0.3, 3.0)?;
                let cd0 = validate::in_range(&k("cd0"), *cd0, 0.0, 0.2)?;
                let cd_cl2 = validate::in_range(&k("cd_cl2"), *cd_cl2, 0.0, 50.0)?;
                let cd_max = validate::in_range(&k("cd_max"), *cd_max, 0.5, 2.5)?;
                let mdd = validate::in_range(
                    &k("mach_drag_divergence"),
                    *mach_drag_divergence,
                    0.4,
                    1.0,
                )?;
                let blend = validate::in_range(&k("stall_blend_deg"), *stall_blend_deg, 0.5, 30.0)?
                    .to_radians();
                let params = Parametric {
                    a0,
                    cl_max,
                    cd0,
                    cd_cl2,
                    cd_max,
                    mdd,
                    blend,
                    prandtl_glauert: *prandtl_glauert,
                };
                Ok(Self::sampled(name, |a, m| params.eval(a, m)))
            }
            RawAerofoil::Table {
                name,
                alpha_deg,
                mach,
                cl,
                cd,
            } => {
                validate::breakpoints(&k("alpha_deg"), alpha_deg, 3)?;
                let first = alpha_deg[0];
                let last = alpha_deg[alpha_deg.len() - 1];
                if first > -180.0 || last < 180.0 {
                    return Err(ConfigError::invalid(
                        k("alpha_deg"),
                        format!("must span -180 to 180 (reverse flow), found {first} to {last}"),
                    ));
                }
                validate::all_in_range(&k("mach"), mach, 0.0, 3.0)?;
                let alpha: Vec<f64> = alpha_deg.iter().map(|a| a.to_radians()).collect();
                let cl = Table2::new(&k("cl"), alpha.clone(), mach.clone(), cl.clone())?;
                let cd = Table2::new(&k("cd"), alpha, mach.clone(), cd.clone())?;
                Ok(Self::sampled(name, |a, m| {
                    (cl.lookup(a, m).value, cd.lookup(a, m).value)
                }))
            }
        }
    }

    /// Samples a section model onto the stored grid, cell by cell.
    fn sampled(name: &str, f: impl Fn(f64, f64) -> (f64, f64)) -> Self {
        let mut grid = Vec::with_capacity(ALPHA_POINTS * MACH_POINTS);
        for i in 0..ALPHA_POINTS {
            let a = (-180.0 + ALPHA_STEP_DEG * i as f64).to_radians();
            for j in 0..MACH_POINTS {
                grid.push(f(a, MACH_STEP * j as f64));
            }
        }
        let at = |i: usize, j: usize| grid[i * MACH_POINTS + j];
        let mut cells = Vec::with_capacity((ALPHA_POINTS - 1) * (MACH_POINTS - 1));
        for i in 0..ALPHA_POINTS - 1 {
            for j in 0..MACH_POINTS - 1 {
                cells.push(Cell::new([
                    at(i, j),
                    at(i, j + 1),
                    at(i + 1, j),
                    at(i + 1, j + 1),
                ]));
            }
        }
        Self {
            name: name.to_string(),
            cells: cells.into(),
        }
    }

    /// The cell at index `index` (from [`grid_position`]: a whole number held as f64; NaN
    /// reads the first cell).
    #[inline(always)]
    pub fn cell(&self, index: f64) -> &Cell {
        &self.cells[index as usize]
    }

    /// (CL, CD) at angle of attack `alpha_rad` (any value; wrapped to ±π) and Mach number.
    #[inline]
    pub fn coefficients(&self, alpha_rad: f64, mach: f64) -> (f64, f64) {
        let (index, ta, tm) = grid_position(wrap_pi(alpha_rad), mach);
        self.cell(index).interpolate(ta, tm)
    }
}

/// Where angle of attack `alpha_rad`, already in (−π, π] ([`wrap_pi`]), and Mach number `mach`
/// (clamped to the grid) fall in the stored grid: the index of their cell (for
/// [`Aerofoil::cell`]; NaN for NaN input, whose fractions are NaN too, which reads the first
/// cell) and the fractions across it in α and in Mach. Branch-free, without library calls and
/// all in f64 (the index is a whole number, turned into an integer only where the cell is
/// read), so that the blade-element kernel runs it in vector lanes.
#[inline(always)]
pub fn grid_position(alpha_rad: f64, mach: f64) -> (f64, f64, f64) {
    let fa = (alpha_rad + PI) * (180.0 / PI / ALPHA_STEP_DEG);
    let i = floor_non_negative(fa).min((ALPHA_POINTS - 2) as f64);
    let fm = mach.clamp(0.0, MACH_STEP * (MACH_POINTS - 1) as f64) / MACH_STEP;
    let j = floor_non_negative(fm).min((MACH_POINTS - 2) as f64);
    (i * (MACH_POINTS - 1) as f64 + j, fa - i, fm - j)
}

/// ⌊x⌋ for 0 ≤ x < 2⁵² (the grid's coordinates), NaN for NaN: adding and taking away 2⁵²
/// rounds x to the nearest integer, one less if that is above x. (`f64::floor` is a library
/// call on CPUs without SSE4.1.)
#[inline(always)]
fn floor_non_negative(x: f64) -> f64 {
    const TWO_52: f64 = 4_503_599_627_370_496.0;
    let r = (x + TWO_52) - TWO_52;
    if r > x { r - 1.0 } else { r }
}

/// The parametric section model (see the module docs).
struct Parametric {
    a0: f64,
    cl_max: f64,
    cd0: f64,
    cd_cl2: f64,
    cd_max: f64,
    mdd: f64,
    blend: f64,
    prandtl_glauert: bool,
}

impl Parametric {
    fn eval(&self, alpha: f64, mach: f64) -> (f64, f64) {
        let beta = if self.prandtl_glauert {
            (1.0 - mach.min(0.9).powi(2)).sqrt()
        } else {
            1.0
        };
        let slope = self.a0 / beta;
        let alpha_stall = self.cl_max / slope; // compressibility steepens the slope, not CLmax
        let m_crit = self.mdd - (0.1f64 / 80.0).cbrt();
        let drag_rise = if mach > m_crit {
            20.0 * (mach - m_crit).powi(4)
        } else {
            0.0
        };
        let (s, c) = alpha.sin_cos();
        let cl_plate = self.cd_max * s * c;
        let cd_plate = self.cd0 + self.cd_max * s * s + drag_rise;
        let attached = |a: f64| {
            let cl = slope * a;
            (cl, self.cd0 + self.cd_cl2 * cl * cl + drag_rise)
        };
        let x = alpha.abs();
        if x <= alpha_stall {
            attached(alpha)
        } else if x <= alpha_stall + self.blend {
            let f = (x - alpha_stall) / self.blend;
            let (cl_a, cd_a) = attached(alpha_stall * alpha.signum());
            (cl_a + f * (cl_plate - cl_a), cd_a + f * (cd_plate - cd_a))
        } else {
            (cl_plate, cd_plate)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn naca0012() -> Aerofoil {
        test_section("test", 5.73, 1.2, 0.008, 0.0, 0.8, true)
    }

    #[test]
    fn the_branch_free_floor_is_the_floor() {
        let mut xs = vec![
            0.0,
            1e-300,
            0.5,
            1.0 - f64::EPSILON / 2.0,
            1.0,
            19.999999999999996,
        ];
        xs.extend([20.0, 358.99999999999994, 359.0, 359.5, 360.0]);
        xs.extend((0..20_000).map(|i| i as f64 * 0.018_3));
        for x in xs {
            assert_eq!(floor_non_negative(x), x.floor(), "{x}");
        }
        assert!(floor_non_negative(f64::NAN).is_nan());
    }

    /// A lookup is the bilinear interpolation of the section model at the four grid nodes
    /// around (α, M), bit for bit: the cells hold the right corners and `grid_position`
    /// finds the cell and the fractions as the row-major grid's truncating index did.
    #[test]
    fn a_lookup_interpolates_the_nodes_around_it() {
        let model = Parametric {
            a0: 5.73,
            cl_max: 1.2,
            cd0: 0.008,
            cd_cl2: 0.3,
            cd_max: 2.0,
            mdd: 0.8,
            blend: 8f64.to_radians(),
            prandtl_glauert: true,
        };
        let f = Aerofoil::sampled("test", |a, m| model.eval(a, m));
        let node = |i: usize, j: usize| {
            model.eval(
                (-180.0 + ALPHA_STEP_DEG * i as f64).to_radians(),
                MACH_STEP * j as f64,
            )
        };
        for k in 0..4000 {
            let alpha = -PI
                + 2.0 * PI * (k as f64 + 0.5) / 4000.0
                + if k % 7 == 0 { 2.0 * PI } else { 0.0 };
            for mach in [-0.1f64, 0.0, 0.123, 0.5, 0.87, 1.0, 1.3] {
                let fa = (wrap_pi(alpha) + PI) * (180.0 / PI / ALPHA_STEP_DEG);
                let i = (fa as usize).min(ALPHA_POINTS - 2);
                let fm = mach.clamp(0.0, MACH_STEP * (MACH_POINTS - 1) as f64) / MACH_STEP;
                let j = (fm as usize).min(MACH_POINTS - 2);
                let (ta, tm) = (fa - i as f64, fm - j as f64);
                let c = [
                    node(i, j),
                    node(i, j + 1),
                    node(i + 1, j),
                    node(i + 1, j + 1),
                ];
                let bilinear = |c: [f64; 4]| {
                    let lo = c[0] + tm * (c[1] - c[0]);
                    let hi = c[2] + tm * (c[3] - c[2]);
                    lo + ta * (hi - lo)
                };
                let want = (bilinear(c.map(|v| v.0)), bilinear(c.map(|v| v.1)));
                assert_eq!(f.coefficients(alpha, mach), want, "α {alpha}, M {mach}");
            }
        }
        let (cl, cd) = f.coefficients(f64::NAN, 0.3);
        assert!(cl.is_nan() && cd.is_nan());
    }

    #[test]
    fn attached_flow_slope_and_prandtl_glauert() {
        let f = naca0012();
        let a = 4f64.to_radians();
        assert_relative_eq!(f.coefficients(a, 0.0).0, 5.73 * a, max_relative = 1e-9);
        // Prandtl–Glauert at M = 0.5: slope / sqrt(0.75).
        assert_relative_eq!(
            f.coefficients(a, 0.5).0,
            5.73 * a / 0.75f64.sqrt(),
            max_relative = 1e-9
        );
        assert_relative_eq!(f.coefficients(0.0, 0.3).1, 0.008, max_relative = 1e-9);
    }

    /// Compressibility steepens the lift slope but does not raise CLmax: the section stalls
    /// earlier at Mach 0.6 (the earlier form kept the incompressible stall angle and reached
    /// CL 1.2/0.8 = 1.5 there).
    #[test]
    fn clmax_does_not_rise_with_mach() {
        let f = naca0012();
        let peak = |mach: f64| {
            (0..300)
                .map(|i| f.coefficients((0.1 * i as f64).to_radians(), mach).0)
                .fold(f64::MIN, f64::max)
        };
        // The stored grid is 1° wide: the peak lies within a degree's slope of CLmax.
        let grid_step = 5.73 / 0.64f64.sqrt() * 1f64.to_radians();
        for mach in [0.0, 0.3, 0.6] {
            let p = peak(mach);
            assert!(
                p <= 1.2 + 1e-9 && p > 1.2 - grid_step,
                "CLmax {p} at M {mach}"
            );
        }
    }

    #[test]
    fn prandtl_glauert_can_be_switched_off() {
        let f = test_section("effective", 6.0, 1.2, 0.008, 0.0, 0.8, false);
        let a = 4f64.to_radians();
        assert_relative_eq!(f.coefficients(a, 0.6).0, 6.0 * a, max_relative = 1e-9);
    }

    #[test]
    fn reverse_flow_and_wrap() {
        let f = naca0012();
        // α near 180° is reverse flow on a flat plate: small CL of the plate's sign, low drag.
        let (cl, cd) = f.coefficients(175f64.to_radians(), 0.2);
        assert!(cl < 0.0 && cl > -0.4, "cl {cl}");
        assert!(cd < 0.1, "cd {cd}");
        // 90°: maximum drag.
        assert_relative_eq!(f.coefficients(PI / 2.0, 0.0).1, 2.008, max_relative = 1e-6);
        // Wrapping: 370° is 10°.
        let a = f.coefficients(370f64.to_radians(), 0.0);
        let b = f.coefficients(10f64.to_radians(), 0.0);
        assert_relative_eq!(a.0, b.0, epsilon = 1e-9);
    }

    #[test]
    fn drag_rises_above_critical_mach_and_is_odd_in_lift() {
        let f = naca0012();
        assert!(f.coefficients(0.0, 0.9).1 > 0.008 + 0.005);
        assert_relative_eq!(f.coefficients(0.0, 0.5).1, 0.008, max_relative = 1e-9);
        for deg in [3.0, 30.0, 120.0, 170.0] {
            let a: f64 = f64::to_radians(deg);
            let (p, dp) = f.coefficients(a, 0.3);
            let (n, dn) = f.coefficients(-a, 0.3);
            assert_relative_eq!(p, -n, epsilon = 1e-9);
            assert_relative_eq!(dp, dn, epsilon = 1e-9);
        }
    }

    #[test]
    fn table_must_span_full_circle() {
        let raw: RawAerofoil = toml::from_str(
            r#"
            kind = "table"
            name = "short"
            alpha_deg = [-20.0, 0.0, 20.0]
            mach = [0.0, 1.0]
            cl = [[-2.0, -2.0], [0.0, 0.0], [2.0, 2.0]]
            cd = [[0.1, 0.1], [0.01, 0.01], [0.1, 0.1]]
            "#,
        )
        .unwrap();
        let e = Aerofoil::from_raw("aerofoil[2]", &raw).unwrap_err();
        assert_eq!(e.key(), Some("aerofoil[2].alpha_deg"));
    }
}
