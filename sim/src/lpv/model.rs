//! The LPV model as the program holds it: the nodes' tables as nalgebra values, the
//! interpolation weights at ρ and the interpolated point, provenance, and the checks every
//! model passes (axes, node order, finite values, the attitude columns). Read and written
//! through [`super::file`]; built by [`super::build`].

use crate::controls::Controls;
use crate::flap_model::{self, ROTOR_STATES};
use crate::point_model::PointModelError;
use crate::stitching;
use crate::table;
use nalgebra::{DMatrix, SMatrix, SVector};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Number of point-model states.
pub const STATES: usize = 9;
/// Number of inputs.
pub const INPUTS: usize = Controls::COUNT;

/// State matrix of a point model.
pub type StateMatrix = SMatrix<f64, STATES, STATES>;
/// Input matrix of a point model.
pub type InputMatrix = SMatrix<f64, STATES, INPUTS>;
/// State matrix of a flap point model ([`flap_model::STATES`] states).
pub type FlapStateMatrix = SMatrix<f64, { flap_model::STATES }, { flap_model::STATES }>;
/// Input matrix of a flap point model.
pub type FlapInputMatrix = SMatrix<f64, { flap_model::STATES }, INPUTS>;

/// What to do when ρ lies outside the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgePolicy {
    /// Hold the values at the nearest edge (and report `outside`).
    Clamp,
    /// Return [`LpvError::OutsideGrid`].
    Refuse,
}

/// Why an LPV model could not be built, read or looked up.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LpvError {
    #[error("no point model at V = {airspeed_m_s} m/s, Ω = {rotor_speed_rad_s} rad/s: {source}")]
    PointModel {
        airspeed_m_s: f64,
        rotor_speed_rad_s: f64,
        source: PointModelError,
    },
    #[error(
        "ρ = (V {airspeed_m_s} m/s, Ω {rotor_speed_rad_s} rad/s) is outside the grid \
         (V {v_min}…{v_max} m/s, Ω {omega_min}…{omega_max} rad/s)"
    )]
    OutsideGrid {
        airspeed_m_s: f64,
        rotor_speed_rad_s: f64,
        v_min: f64,
        v_max: f64,
        omega_min: f64,
        omega_max: f64,
    },
    #[error("scheduling parameter is not finite: V = {airspeed_m_s}, Ω = {rotor_speed_rad_s}")]
    NonFinite {
        airspeed_m_s: f64,
        rotor_speed_rad_s: f64,
    },
    #[error("LPV model: {what}")]
    Shape { what: String },
    #[error(
        "LPV model file format_version {found}: this program reads versions 1 to {supported}; \
         rebuild the model with `lpv build`"
    )]
    UnsupportedVersion { found: u64, supported: u64 },
    #[error(
        "LPV model: {what} (a model read from a version-1 file without it); rebuild it with \
         `lpv build` to write it"
    )]
    Incomplete { what: String },
    #[error("LPV model JSON: {0}")]
    Json(String),
}

/// Where a model came from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    pub aircraft_name: String,
    /// FNV-1a 64-bit hash of the aircraft file text, hexadecimal.
    pub aircraft_hash: String,
    /// Version of the program that built the model.
    pub program_version: String,
    /// Build date as given by the caller (ISO 8601, UTC).
    pub date: String,
}

impl Provenance {
    /// Provenance for an aircraft file's text and a date.
    pub fn new(aircraft_name: &str, aircraft_text: &str, date: &str) -> Self {
        Self {
            aircraft_name: aircraft_name.to_string(),
            aircraft_hash: format!("{:016x}", fnv1a_64(aircraft_text.as_bytes())),
            program_version: env!("CARGO_PKG_VERSION").to_string(),
            date: date.to_string(),
        }
    }
}

/// The 64-bit FNV-1a hash (Fowler, Noll, Vo), stable across platforms and versions.
pub fn fnv1a_64(bytes: &[u8]) -> u64 {
    const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    bytes
        .iter()
        .fold(OFFSET_BASIS, |h, &b| (h ^ u64::from(b)).wrapping_mul(PRIME))
}

/// Largest difference between tabulated [A B] (`ta`, `tb`) and a Jacobian (`a`, `b`) of the
/// same shape, relative to the tabulated row's largest entry (at least 1): how well a model
/// reproduces its tables.
pub fn row_relative_difference(
    ta: &DMatrix<f64>,
    tb: &DMatrix<f64>,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
) -> f64 {
    let mut worst: f64 = 0.0;
    for (r, (ta_row, tb_row)) in ta.row_iter().zip(tb.row_iter()).enumerate() {
        let scale = ta_row
            .iter()
            .chain(tb_row.iter())
            .fold(1.0_f64, |m, v| m.max(v.abs()));
        for (c, v) in ta_row.iter().enumerate() {
            worst = worst.max((a[(r, c)] - v).abs() / scale);
        }
        for (c, v) in tb_row.iter().enumerate() {
            worst = worst.max((b[(r, c)] - v).abs() / scale);
        }
    }
    worst
}

/// One grid node: trim and point model.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    pub airspeed_m_s: f64,
    pub rotor_speed_rad_s: f64,
    /// Trim state [u, v, w (m/s), p, q, r (rad/s), φ, θ, ψ (rad)], the velocities in body axes.
    pub x0: SVector<f64, STATES>,
    /// Trim controls [A1, B1, Pd, θ0, Pa, δr] (rad).
    pub u0: SVector<f64, INPUTS>,
    pub a: StateMatrix,
    pub b: InputMatrix,
    /// ∂X0/∂V at fixed Ω below and above the node (None in version-1 files written before
    /// them: the trims are then interpolated like the matrices).
    pub x0_per_m_s: Option<Slopes<STATES>>,
    /// ∂U0/∂V (rad per m/s), as `x0_per_m_s`.
    pub u0_per_m_s: Option<Slopes<INPUTS>>,
    /// The node's point model with blade flap (None in version-1 files written before it).
    pub flap: Option<FlapTables>,
}

/// One-sided slopes ∂/∂V at fixed Ω of a trim table (per m/s): from the node to the trims
/// [`super::TRIM_SLOPE_STEP_M_S`] below and above it. One-sided, so that a trim curve with a
/// corner at a node (hover: the rotor's response to speed is not the same forwards and
/// backwards) keeps both of its slopes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slopes<const N: usize> {
    pub below: SVector<f64, N>,
    pub above: SVector<f64, N>,
}

impl<const N: usize> Slopes<N> {
    /// The slope above the node when `above`, else below it.
    pub fn side(&self, above: bool) -> &[f64] {
        if above {
            self.above.as_slice()
        } else {
            self.below.as_slice()
        }
    }
}

/// The 18-state point model of a node with the main rotor's flap in multiblade coordinates and
/// its inflow ([`flap_model`]): the nine point states then [`flap_model::ROTOR_STATE_NAMES`].
#[derive(Debug, Clone, PartialEq)]
pub struct FlapTables {
    /// Trim of the nine rotor states (rad, rad/s, inflow ratios): the orbit's mean.
    pub x0: SVector<f64, ROTOR_STATES>,
    /// Its ∂/∂V at fixed Ω, as [`Node::x0_per_m_s`].
    pub x0_per_m_s: Option<Slopes<ROTOR_STATES>>,
    pub a: FlapStateMatrix,
    pub b: FlapInputMatrix,
}

impl FlapTables {
    /// The whole trim of the 18 point states: the node's nine then the rotor's.
    pub fn point_trim(&self, node: &Node) -> Vec<f64> {
        node.x0.iter().chain(self.x0.iter()).copied().collect()
    }
}

/// A fixed-size matrix as a dynamic one (for the code written for 9- and 18-state models).
pub fn dynamic<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_column_slice(R, C, m.as_slice())
}

/// The LPV model: nodes over the grid, airspeed outer (the order of
/// [`crate::grid::Grid::points`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LpvModel {
    pub provenance: Provenance,
    /// Grid airspeeds V (m/s), strictly increasing.
    pub airspeed_m_s: Vec<f64>,
    /// Grid rotor speeds Ω (rad/s), strictly increasing (one for constant-speed rotors).
    pub rotor_speed_rad_s: Vec<f64>,
    pub nodes: Vec<Node>,
}

/// An interpolated point: X0, U0, A, B at ρ and whether ρ was outside the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Interpolated {
    pub x0: SVector<f64, STATES>,
    pub u0: SVector<f64, INPUTS>,
    pub a: StateMatrix,
    pub b: InputMatrix,
    /// ρ was outside the grid (the values are those of the clamped ρ).
    pub outside: bool,
}

/// Up to four nodes and their weights (summing to 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// Bilinear weights: the matrices (and the trims of a model without trim slopes).
    pub nodes: [(usize, f64); 4],
    /// The trims' cubic Hermite interpolation in V (linear in Ω): the weight of each node's
    /// trim, and of its slope ∂/∂V (these weights carry the cell's ΔV); entries 0 and 2 of
    /// `trim_slopes` are nodes of the lower airspeed (their slope above), 1 and 3 of the higher
    /// (their slope below).
    pub trim_values: [(usize, f64); 4],
    pub trim_slopes: [(usize, f64); 4],
    pub outside: bool,
}

/// Largest accepted difference (1/s²) of an attitude column of a node's A from gravity's
/// ([`stitching::attitude_columns`]): some fifteen times the point models' finite-difference
/// noise there (6.5e-6 1/s² on the default grid).
pub const ATTITUDE_COLUMN_TOLERANCE: f64 = 1e-4;

impl LpvModel {
    /// Checks axes, node count and order, matrix sizes and that every number is finite.
    pub fn validate(&self) -> Result<(), LpvError> {
        let shape = |what: String| Err(LpvError::Shape { what });
        for (name, axis) in [
            ("airspeed_m_s", &self.airspeed_m_s),
            ("rotor_speed_rad_s", &self.rotor_speed_rad_s),
        ] {
            if axis.is_empty() || axis.iter().any(|v| !v.is_finite()) {
                return shape(format!("axis {name} is empty or not finite"));
            }
            if axis.windows(2).any(|w| w[1] <= w[0]) {
                return shape(format!("axis {name} is not strictly increasing"));
            }
        }
        if self.airspeed_m_s.len() < 2 {
            return shape("the airspeed axis needs at least two points".into());
        }
        let expected = self.airspeed_m_s.len() * self.rotor_speed_rad_s.len();
        if self.nodes.len() != expected {
            return shape(format!(
                "{} nodes for a grid of {expected}",
                self.nodes.len()
            ));
        }
        for (k, n) in self.nodes.iter().enumerate() {
            let (i, j) = (
                k / self.rotor_speed_rad_s.len(),
                k % self.rotor_speed_rad_s.len(),
            );
            if n.airspeed_m_s != self.airspeed_m_s[i]
                || n.rotor_speed_rad_s != self.rotor_speed_rad_s[j]
            {
                return shape(format!("node {k} is not at grid point ({i}, {j})"));
            }
            let finite = |m: &[f64]| m.iter().all(|v| v.is_finite());
            let slopes_finite = |s: &[f64], t: &[f64]| finite(s) && finite(t);
            let slope_ok = |s: Option<(&[f64], &[f64])>| match s {
                Some((below, above)) => self.has_trim_slopes() && slopes_finite(below, above),
                None => !self.has_trim_slopes(),
            };
            let flap_ok = n.flap.as_ref().is_none_or(|f| {
                finite(f.x0.as_slice())
                    && slope_ok(f.x0_per_m_s.as_ref().map(|s| (s.side(false), s.side(true))))
                    && finite(f.a.as_slice())
                    && finite(f.b.as_slice())
            });
            if !(finite(n.x0.as_slice())
                && finite(n.u0.as_slice())
                && slope_ok(n.x0_per_m_s.as_ref().map(|s| (s.side(false), s.side(true))))
                && slope_ok(n.u0_per_m_s.as_ref().map(|s| (s.side(false), s.side(true))))
                && finite(n.a.as_slice())
                && finite(n.b.as_slice())
                && flap_ok)
            {
                return shape(format!(
                    "node {k} (V {} m/s) has non-finite values or trim slopes unlike the first \
                     node's",
                    n.airspeed_m_s
                ));
            }
            let mut tables = vec![("a", n.x0.as_slice().to_vec(), dynamic(&n.a))];
            if let Some(f) = &n.flap {
                tables.push(("flap.a", f.point_trim(n), dynamic(&f.a)));
            }
            for (name, x0, a) in tables {
                for (r, c, g) in stitching::attitude_columns(&x0) {
                    if (a[(r, c)] - g).abs() > ATTITUDE_COLUMN_TOLERANCE {
                        return shape(format!(
                            "node {k} (V {} m/s): {name}[{r}][{c}] = {}, the derivative by an \
                             attitude angle, must be gravity's, {g} (within \
                             {ATTITUDE_COLUMN_TOLERANCE} 1/s²): the plant carries the attitude \
                             through gravity only; rebuild the model with `lpv build`",
                            n.airspeed_m_s,
                            a[(r, c)]
                        ));
                    }
                }
            }
        }
        if self
            .nodes
            .iter()
            .any(|n| n.flap.is_some() != self.has_flap())
        {
            return shape("flap tables on some nodes but not on all".into());
        }
        Ok(())
    }

    /// Whether the nodes carry the 18-state flap tables.
    pub fn has_flap(&self) -> bool {
        self.nodes.first().is_some_and(|n| n.flap.is_some())
    }

    /// The nodes and weights of the interpolation at ρ = (V, Ω).
    pub fn weights(
        &self,
        airspeed_m_s: f64,
        rotor_speed_rad_s: f64,
        policy: EdgePolicy,
    ) -> Result<Weights, LpvError> {
        if !(airspeed_m_s.is_finite() && rotor_speed_rad_s.is_finite()) {
            return Err(LpvError::NonFinite {
                airspeed_m_s,
                rotor_speed_rad_s,
            });
        }
        let (i, fv, out_v) = table::locate(&self.airspeed_m_s, airspeed_m_s);
        let nw = self.rotor_speed_rad_s.len();
        // With one rotor speed the model is a function of V alone: Ω is not checked.
        let (j, fw, out_w) = if nw == 1 {
            (0, 0.0, false)
        } else {
            table::locate(&self.rotor_speed_rad_s, rotor_speed_rad_s)
        };
        let outside = out_v || out_w;
        if outside && policy == EdgePolicy::Refuse {
            return Err(LpvError::OutsideGrid {
                airspeed_m_s,
                rotor_speed_rad_s,
                v_min: self.airspeed_m_s[0],
                v_max: self.airspeed_m_s[self.airspeed_m_s.len() - 1],
                omega_min: self.rotor_speed_rad_s[0],
                omega_max: self.rotor_speed_rad_s[nw - 1],
            });
        }
        let k = |i: usize, j: usize| i * nw + j;
        // Weights of the V-neighbours (i, i + 1), spread over the Ω-neighbours (j, j + 1).
        let spread = |lo: f64, hi: f64| {
            if nw == 1 {
                [(k(i, 0), lo), (k(i + 1, 0), hi), (0, 0.0), (0, 0.0)]
            } else {
                [
                    (k(i, j), lo * (1.0 - fw)),
                    (k(i + 1, j), hi * (1.0 - fw)),
                    (k(i, j + 1), lo * fw),
                    (k(i + 1, j + 1), hi * fw),
                ]
            }
        };
        // Cubic Hermite basis on t = fv: values h00, h01 and slopes h10, h11 (× ΔV).
        let t = fv;
        let dv = self.airspeed_m_s[i + 1] - self.airspeed_m_s[i];
        Ok(Weights {
            nodes: spread(1.0 - fv, fv),
            trim_values: spread(
                (1.0 + 2.0 * t) * (1.0 - t) * (1.0 - t),
                t * t * (3.0 - 2.0 * t),
            ),
            trim_slopes: spread(t * (1.0 - t) * (1.0 - t) * dv, -t * t * (1.0 - t) * dv),
            outside,
        })
    }

    /// Whether the nodes carry trim slopes (the trims then follow a cubic Hermite in V).
    pub fn has_trim_slopes(&self) -> bool {
        self.nodes.first().is_some_and(|n| n.x0_per_m_s.is_some())
    }

    /// Writes a trim table interpolated with `w` into `out`: of `value(k)` and `slope(k, above)`
    /// of node k by the Hermite weights when the model has trim slopes, else of `value(k)`
    /// bilinearly.
    pub fn interpolate_trim<'a>(
        &self,
        w: &Weights,
        value: impl Fn(usize) -> &'a [f64],
        slope: impl Fn(usize, bool) -> &'a [f64],
        out: &mut [f64],
    ) {
        out.fill(0.0);
        let mut add = |wk: f64, table: &[f64]| {
            if wk != 0.0 {
                for (o, v) in out.iter_mut().zip(table) {
                    *o += wk * v;
                }
            }
        };
        if self.has_trim_slopes() {
            for &(k, wk) in &w.trim_values {
                add(wk, value(k));
            }
            for (e, &(k, wk)) in w.trim_slopes.iter().enumerate() {
                add(wk, slope(k, e % 2 == 0));
            }
        } else {
            for &(k, wk) in &w.nodes {
                add(wk, value(k));
            }
        }
    }

    /// X0, U0, A, B interpolated at ρ = (V, Ω).
    pub fn interpolate(
        &self,
        airspeed_m_s: f64,
        rotor_speed_rad_s: f64,
        policy: EdgePolicy,
    ) -> Result<Interpolated, LpvError> {
        let w = self.weights(airspeed_m_s, rotor_speed_rad_s, policy)?;
        let mut out = Interpolated {
            x0: SVector::zeros(),
            u0: SVector::zeros(),
            a: StateMatrix::zeros(),
            b: InputMatrix::zeros(),
            outside: w.outside,
        };
        for &(k, wk) in &w.nodes {
            if wk == 0.0 {
                continue;
            }
            let n = &self.nodes[k];
            out.a += wk * n.a;
            out.b += wk * n.b;
        }
        let node = |k: usize| &self.nodes[k];
        self.interpolate_trim(
            &w,
            |k| node(k).x0.as_slice(),
            |k, above| node(k).x0_per_m_s.as_ref().map_or(&[], |s| s.side(above)),
            out.x0.as_mut_slice(),
        );
        self.interpolate_trim(
            &w,
            |k| node(k).u0.as_slice(),
            |k, above| node(k).u0_per_m_s.as_ref().map_or(&[], |s| s.side(above)),
            out.u0.as_mut_slice(),
        );
        Ok(out)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::point_state::PointState;

    /// A synthetic model whose every entry is an affine function of (V, Ω) with a node-specific
    /// offset pattern, on a non-uniform grid.
    pub(crate) fn synthetic(rotor_speeds: Vec<f64>) -> LpvModel {
        let airspeeds = vec![-10.0, 0.0, 15.0, 40.0];
        let value = |v: f64, w: f64, r: usize, c: usize| {
            (r as f64 + 1.0) * 0.1 * v + (c as f64 - 2.0) * 0.01 * w + (r * 10 + c) as f64
        };
        let mut nodes = Vec::new();
        for &v in &airspeeds {
            for &w in &rotor_speeds {
                nodes.push(Node {
                    airspeed_m_s: v,
                    rotor_speed_rad_s: w,
                    x0: SVector::from_fn(|r, _| value(v, w, r, 0)),
                    u0: SVector::from_fn(|c, _| value(v, w, 0, c)),
                    a: SMatrix::from_fn(|r, c| value(v, w, r, c)),
                    b: SMatrix::from_fn(|r, c| value(v, w, r, c)),
                    x0_per_m_s: None,
                    u0_per_m_s: None,
                    flap: None,
                });
            }
        }
        // The attitude columns as a model of the plant has them (gravity's).
        for n in &mut nodes {
            for (r, c, g) in stitching::attitude_columns(n.x0.as_slice()) {
                n.a[(r, c)] = g;
            }
        }
        LpvModel {
            provenance: Provenance::new("test", "aircraft text", "2024-01-01"),
            airspeed_m_s: airspeeds,
            rotor_speed_rad_s: rotor_speeds,
            nodes,
        }
    }

    #[test]
    fn interpolation_is_exact_at_nodes_and_linear_between() {
        let m = synthetic(vec![28.0, 33.0]);
        m.validate().unwrap();
        for n in &m.nodes {
            let p = m
                .interpolate(n.airspeed_m_s, n.rotor_speed_rad_s, EdgePolicy::Refuse)
                .unwrap();
            assert!(!p.outside);
            assert_eq!(
                p.a[(PointState::P, PointState::Q)],
                n.a[(PointState::P, PointState::Q)]
            );
            assert_eq!(
                p.b[(PointState::YAW, Controls::DELTA_R)],
                n.b[(PointState::YAW, Controls::DELTA_R)]
            );
            assert_eq!(p.x0[PointState::PITCH], n.x0[PointState::PITCH]);
            assert_eq!(p.u0[Controls::THETA0], n.u0[Controls::THETA0]);
        }
        // The synthetic entries are affine in (V, Ω) with a cross term of zero, so bilinear
        // interpolation reproduces them anywhere inside.
        let (v, w) = (7.5, 31.2);
        let p = m.interpolate(v, w, EdgePolicy::Refuse).unwrap();
        let expect = (4.0 + 1.0) * 0.1 * v + (2.0 - 2.0) * 0.01 * w + 42.0;
        assert!(
            (p.a[(PointState::Q, PointState::W)] - expect).abs() < 1e-12,
            "{}",
            p.a[(PointState::Q, PointState::W)]
        );
        // Midway between two nodes: their mean.
        let mid = m.interpolate(27.5, 28.0, EdgePolicy::Refuse).unwrap();
        let mean = 0.5
            * (m.nodes[4].b[(PointState::V, Controls::B1)]
                + m.nodes[6].b[(PointState::V, Controls::B1)]);
        assert!((mid.b[(PointState::V, Controls::B1)] - mean).abs() < 1e-12);
    }

    /// With trim slopes the trims follow a cubic Hermite in V: exact at the nodes, with each
    /// node's one-sided slopes on either side of it (a corner at a node is kept), and any cubic
    /// in V within a cell reproduced; the matrices stay bilinear.
    #[test]
    fn trims_with_slopes_are_hermite_cubics_with_one_sided_slopes() {
        let mut m = synthetic(vec![40.0]);
        // X0[3] = f(V): a cubic on [0, 15] (f = V³/100 − V), a corner at V = 0 (slope −1 above,
        // +2 below); U0[2] gets slopes but keeps its (affine) values.
        let f = |v: f64| v * v * v / 100.0 - v;
        let df = |v: f64| 3.0 * v * v / 100.0 - 1.0;
        for n in &mut m.nodes {
            let v = n.airspeed_m_s;
            n.x0[PointState::P] = if v >= 0.0 { f(v) } else { -2.0 * v };
            let (below, above) = if v > 0.0 {
                (df(v), df(v))
            } else if v == 0.0 {
                (2.0, df(0.0))
            } else {
                (-2.0, -2.0)
            };
            let mut x0 = Slopes {
                below: SVector::zeros(),
                above: SVector::zeros(),
            };
            x0.below[3] = below;
            x0.above[3] = above;
            n.x0_per_m_s = Some(x0);
            n.u0_per_m_s = Some(Slopes {
                below: SVector::repeat(0.01),
                above: SVector::repeat(0.01),
            });
        }
        m.validate().unwrap();
        assert!(m.has_trim_slopes());
        let at = |v: f64| m.interpolate(v, 40.0, EdgePolicy::Refuse).unwrap();
        for v in [0.0, 3.0, 7.5, 14.0] {
            assert!(
                (at(v).x0[PointState::P] - f(v)).abs() < 1e-12,
                "V {v}: {}",
                at(v).x0[PointState::P]
            );
        }
        // Either side of the corner at 0: the one-sided slopes.
        let h = 1e-6;
        assert!(((at(h).x0[PointState::P] - at(0.0).x0[PointState::P]) / h - df(0.0)).abs() < 1e-4);
        assert!(((at(0.0).x0[PointState::P] - at(-h).x0[PointState::P]) / h - 2.0).abs() < 1e-4);
        // A table whose slopes disagree with its values bends between nodes (Hermite, not
        // linear), and still meets the nodes.
        let u = at(3.0).u0[Controls::PD];
        let linear = 0.8 * m.nodes[1].u0[Controls::PD] + 0.2 * m.nodes[2].u0[Controls::PD];
        assert!((u - linear).abs() > 1e-3, "{u} {linear}");
        assert_eq!(at(15.0).u0[Controls::PD], m.nodes[2].u0[Controls::PD]);
        // The matrices stay bilinear: affine entries reproduced.
        let expect = (4.0 + 1.0) * 0.1 * 7.5 + (2.0 - 2.0) * 0.01 * 40.0 + 42.0;
        assert!((at(7.5).a[(PointState::Q, PointState::W)] - expect).abs() < 1e-12);
        // Slopes on some nodes only: refused.
        m.nodes[1].x0_per_m_s = None;
        assert!(m.validate().is_err());
    }

    #[test]
    fn outside_the_grid_clamp_holds_the_edge_and_refuse_errs() {
        let m = synthetic(vec![28.0, 33.0]);
        let edge = m.interpolate(40.0, 33.0, EdgePolicy::Refuse).unwrap();
        let clamped = m.interpolate(55.0, 40.0, EdgePolicy::Clamp).unwrap();
        assert!(clamped.outside && !edge.outside);
        assert_eq!(clamped.a, edge.a);
        assert_eq!(clamped.x0, edge.x0);
        match m.interpolate(55.0, 30.0, EdgePolicy::Refuse) {
            Err(LpvError::OutsideGrid { airspeed_m_s, .. }) => assert_eq!(airspeed_m_s, 55.0),
            other => panic!("expected OutsideGrid, got {other:?}"),
        }
        assert!(matches!(
            m.interpolate(f64::NAN, 30.0, EdgePolicy::Clamp),
            Err(LpvError::NonFinite { .. })
        ));
    }

    #[test]
    fn one_rotor_speed_interpolates_in_airspeed_alone() {
        let m = synthetic(vec![40.0]);
        m.validate().unwrap();
        // Ω is not a scheduling parameter then: any value gives the same point, not outside.
        let a = m.interpolate(20.0, 10.0, EdgePolicy::Refuse).unwrap();
        let b = m.interpolate(20.0, 40.0, EdgePolicy::Refuse).unwrap();
        assert_eq!(a, b);
        assert!(!a.outside);
        let expect = 0.5 * 20.0 + 42.0 + 0.0 * 40.0;
        assert!((a.a[(PointState::Q, PointState::W)] - expect).abs() < 1e-12);
    }

    #[test]
    fn provenance_hash_is_the_published_fnv1a() {
        // Reference values of the FNV-1a 64-bit test suite.
        assert_eq!(fnv1a_64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a_64(b"a"), 0xaf63_dc4c_8601_ec8c);
        let p = Provenance::new("x3", "text", "2024-05-01");
        assert_eq!(p.aircraft_hash.len(), 16);
        assert_eq!(p.program_version, env!("CARGO_PKG_VERSION"));
    }
}
