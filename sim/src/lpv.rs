//! The paper's LPV model (Nie et al., ICMCE 2024, section 4): ẋ = A(ρ)(x − X0(ρ)) +
//! B(ρ)(u − U0(ρ)), y = x, scheduled on ρ = [V, Ω], as tables of the point models over the
//! rectangular scheduling grid ([`Grid`]) and multilinear interpolation between them.
//!
//! Per grid node the model holds the trim state X0 of the nine point states [u, v, w, p, q, r,
//! φ, θ, ψ] (ψ's trim is 0: the point models fly north), the trim controls U0 [A1, B1, Pd, θ0,
//! Pa, δr], A (9×9) and B (9×6). The output equation is y = x (C = I, D = 0), stored implicitly.
//! Each node also holds the 18-state point model with the main rotor's flap in multiblade
//! coordinates ([`FlapTables`], from [`flap_model`]), which the qLPV plant flies; the 9-state
//! tables are the paper's and what the SCAS is designed on.
//! Every entry is interpolated bilinearly in (V, Ω); with a single rotor speed in the grid
//! (constant-speed helicopters) linearly in V alone. Outside the grid the caller chooses
//! [`EdgePolicy::Clamp`] (hold the edge values) or [`EdgePolicy::Refuse`]; every lookup says
//! whether ρ was outside.
//!
//! Files are JSON with provenance: the aircraft's name and a 64-bit FNV-1a hash of its file
//! text, the crate version and a date the caller supplies (the library does not read the
//! clock).

use crate::controls::Controls;
use crate::flap_model::{self, ROTOR_STATE_NAMES, ROTOR_STATES};
use crate::grid::Grid;
use crate::linearize::{LinearizeOptions, ModelOrder, RIGID_BODY_STATE_NAMES};
use crate::nonlinear::NonlinearPlant;
use crate::point_model::{self, PointModelError};
use crate::table;
use crate::trim::TrimCondition;
use nalgebra::{SMatrix, SVector};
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

/// Largest difference between tabulated [A B] (`ta`, `tb`: rows) and a Jacobian (`a`, `b`),
/// relative to the tabulated row's largest entry (at least 1): how well a model reproduces its
/// tables.
pub fn row_relative_difference(
    ta: &[Vec<f64>],
    tb: &[Vec<f64>],
    a: &nalgebra::DMatrix<f64>,
    b: &nalgebra::DMatrix<f64>,
) -> f64 {
    let mut worst: f64 = 0.0;
    for (r, (ta_row, tb_row)) in ta.iter().zip(tb).enumerate() {
        let scale = ta_row
            .iter()
            .chain(tb_row)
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Node {
    pub airspeed_m_s: f64,
    pub rotor_speed_rad_s: f64,
    /// Trim state in the order of [`LpvModel::state_names`].
    pub x0: Vec<f64>,
    /// Trim controls in the order of [`LpvModel::input_names`].
    pub u0: Vec<f64>,
    /// A, row-major rows.
    pub a: Vec<Vec<f64>>,
    /// B, row-major rows.
    pub b: Vec<Vec<f64>>,
    /// The node's point model with blade flap (absent in files written before it existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flap: Option<FlapTables>,
}

/// The 18-state point model of a node with the main rotor's flap in multiblade coordinates and
/// its inflow
/// ([`flap_model`]): the nine point states then [`ROTOR_STATE_NAMES`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlapTables {
    /// Trim of the nine rotor states (rad, rad/s, inflow ratios): the orbit's mean.
    pub x0: Vec<f64>,
    /// A (18×18), row-major rows.
    pub a: Vec<Vec<f64>>,
    /// B (18×6), row-major rows.
    pub b: Vec<Vec<f64>>,
}

/// The LPV model: nodes over the grid, airspeed outer (the order of [`Grid::points`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LpvModel {
    pub provenance: Provenance,
    /// Grid airspeeds V (m/s), strictly increasing.
    pub airspeed_m_s: Vec<f64>,
    /// Grid rotor speeds Ω (rad/s), strictly increasing (one for constant-speed rotors).
    pub rotor_speed_rad_s: Vec<f64>,
    pub state_names: Vec<String>,
    pub input_names: Vec<String>,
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
    pub nodes: [(usize, f64); 4],
    pub outside: bool,
}

impl LpvModel {
    /// Trims and linearises at every grid point: the 9-state model (rotor quasi-static) and the
    /// 18-state one with blade flap and inflow.
    pub fn build(
        plant: &NonlinearPlant,
        grid: &Grid,
        provenance: Provenance,
        threads: usize,
        progress: &(dyn Fn() + Sync),
    ) -> Result<LpvModel, LpvError> {
        let points = grid.points();
        let conditions: Vec<TrimCondition> = points
            .iter()
            .map(|&(v, w)| TrimCondition {
                rotor_speed_rad_s: Some(w),
                ..TrimCondition::level(v)
            })
            .collect();
        let opts = LinearizeOptions {
            order: ModelOrder::RigidBody,
            ..Default::default()
        };
        let results = point_model::point_models(plant, &conditions, &opts, threads, progress);
        let mut nodes = Vec::with_capacity(points.len());
        for (&(v, w), r) in points.iter().zip(results) {
            let pm = r.map_err(|source| LpvError::PointModel {
                airspeed_m_s: v,
                rotor_speed_rad_s: w,
                source,
            })?;
            let m = &pm.model;
            let rows = |mat: &nalgebra::DMatrix<f64>| {
                (0..mat.nrows())
                    .map(|i| mat.row(i).iter().copied().collect())
                    .collect()
            };
            let flap = flap_model::flap_model(plant, &pm.trim, &opts).map_err(|e| {
                LpvError::PointModel {
                    airspeed_m_s: v,
                    rotor_speed_rad_s: w,
                    source: e.into(),
                }
            })?;
            nodes.push(Node {
                airspeed_m_s: v,
                rotor_speed_rad_s: w,
                x0: m.x0.clone(),
                u0: m.u0.to_array().to_vec(),
                a: rows(&m.a),
                b: rows(&m.b),
                flap: Some(FlapTables {
                    x0: flap.x0[STATES..].to_vec(),
                    a: rows(&flap.a),
                    b: rows(&flap.b),
                }),
            });
        }
        let model = LpvModel {
            provenance,
            airspeed_m_s: grid.airspeed_m_s.clone(),
            rotor_speed_rad_s: grid.rotor_speed_rad_s.clone(),
            state_names: RIGID_BODY_STATE_NAMES
                .iter()
                .map(|s| s.to_string())
                .collect(),
            input_names: Controls::NAMES.iter().map(|n| format!("{n}_rad")).collect(),
            nodes,
        };
        model.validate()?;
        Ok(model)
    }

    /// Reads a model from JSON and checks its shape.
    pub fn from_json(text: &str) -> Result<LpvModel, LpvError> {
        let m: LpvModel = serde_json::from_str(text).map_err(|e| LpvError::Json(e.to_string()))?;
        m.validate()?;
        Ok(m)
    }

    /// The model as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("an LPV model of finite numbers serialises")
    }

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
        if self.state_names.len() != STATES || self.input_names.len() != INPUTS {
            return shape(format!(
                "{} states and {} inputs, expected {STATES} and {INPUTS}",
                self.state_names.len(),
                self.input_names.len()
            ));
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
            let rows_ok = |m: &[Vec<f64>], rows: usize, cols: usize| {
                m.len() == rows
                    && m.iter()
                        .all(|r| r.len() == cols && r.iter().all(|v| v.is_finite()))
            };
            let vec_ok = |v: &[f64], len: usize| v.len() == len && v.iter().all(|x| x.is_finite());
            let flap_ok = n.flap.as_ref().is_none_or(|f| {
                vec_ok(&f.x0, ROTOR_STATES)
                    && rows_ok(&f.a, flap_model::STATES, flap_model::STATES)
                    && rows_ok(&f.b, flap_model::STATES, INPUTS)
            });
            if !(vec_ok(&n.x0, STATES)
                && vec_ok(&n.u0, INPUTS)
                && rows_ok(&n.a, STATES, STATES)
                && rows_ok(&n.b, STATES, INPUTS)
                && flap_ok)
            {
                return shape(format!(
                    "node {k} (V {} m/s) has wrong sizes or non-finite values",
                    n.airspeed_m_s
                ));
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

    /// Names of the 18 states of the flap tables.
    pub fn flap_state_names(&self) -> Vec<String> {
        self.state_names
            .iter()
            .cloned()
            .chain(ROTOR_STATE_NAMES.iter().map(|s| s.to_string()))
            .collect()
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
        let nodes = if nw == 1 {
            [(k(i, 0), 1.0 - fv), (k(i + 1, 0), fv), (0, 0.0), (0, 0.0)]
        } else {
            [
                (k(i, j), (1.0 - fv) * (1.0 - fw)),
                (k(i + 1, j), fv * (1.0 - fw)),
                (k(i, j + 1), (1.0 - fv) * fw),
                (k(i + 1, j + 1), fv * fw),
            ]
        };
        Ok(Weights { nodes, outside })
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
            for r in 0..STATES {
                out.x0[r] += wk * n.x0[r];
                for c in 0..STATES {
                    out.a[(r, c)] += wk * n.a[r][c];
                }
                for c in 0..INPUTS {
                    out.b[(r, c)] += wk * n.b[r][c];
                }
            }
            for c in 0..INPUTS {
                out.u0[c] += wk * n.u0[c];
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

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
                    x0: (0..STATES).map(|r| value(v, w, r, 0)).collect(),
                    u0: (0..INPUTS).map(|c| value(v, w, 0, c)).collect(),
                    a: (0..STATES)
                        .map(|r| (0..STATES).map(|c| value(v, w, r, c)).collect())
                        .collect(),
                    b: (0..STATES)
                        .map(|r| (0..INPUTS).map(|c| value(v, w, r, c)).collect())
                        .collect(),
                    flap: None,
                });
            }
        }
        LpvModel {
            provenance: Provenance::new("test", "aircraft text", "2024-01-01"),
            airspeed_m_s: airspeeds,
            rotor_speed_rad_s: rotor_speeds,
            state_names: RIGID_BODY_STATE_NAMES
                .iter()
                .map(|s| s.to_string())
                .collect(),
            input_names: Controls::NAMES.iter().map(|n| format!("{n}_rad")).collect(),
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
            assert_eq!(p.a[(3, 4)], n.a[3][4]);
            assert_eq!(p.b[(8, 5)], n.b[8][5]);
            assert_eq!(p.x0[7], n.x0[7]);
            assert_eq!(p.u0[3], n.u0[3]);
        }
        // The synthetic entries are affine in (V, Ω) with a cross term of zero, so bilinear
        // interpolation reproduces them anywhere inside.
        let (v, w) = (7.5, 31.2);
        let p = m.interpolate(v, w, EdgePolicy::Refuse).unwrap();
        let expect = (4.0 + 1.0) * 0.1 * v + (2.0 - 2.0) * 0.01 * w + 42.0;
        assert!((p.a[(4, 2)] - expect).abs() < 1e-12, "{}", p.a[(4, 2)]);
        // Midway between two nodes: their mean.
        let mid = m.interpolate(27.5, 28.0, EdgePolicy::Refuse).unwrap();
        let mean = 0.5 * (m.nodes[4].b[1][1] + m.nodes[6].b[1][1]);
        assert!((mid.b[(1, 1)] - mean).abs() < 1e-12);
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
        assert!((a.a[(4, 2)] - expect).abs() < 1e-12);
    }

    #[test]
    fn json_round_trip_is_equal_and_bad_shapes_are_refused() {
        let m = synthetic(vec![28.0, 33.0]);
        let back = LpvModel::from_json(&m.to_json()).unwrap();
        // JSON keeps every number to the last bit or the next one (serde_json's default float
        // parsing); everything else exactly.
        let close = |a: &[f64], b: &[f64]| {
            a.len() == b.len()
                && a.iter()
                    .zip(b)
                    .all(|(x, y)| (x - y).abs() <= 2.0 * f64::EPSILON * x.abs())
        };
        assert_eq!(back.provenance, m.provenance);
        assert_eq!(back.airspeed_m_s, m.airspeed_m_s);
        assert_eq!(back.state_names, m.state_names);
        for (n, o) in back.nodes.iter().zip(&m.nodes) {
            assert!(close(&n.x0, &o.x0) && close(&n.u0, &o.u0));
            assert!(n.a.iter().zip(&o.a).all(|(x, y)| close(x, y)));
            assert!(n.b.iter().zip(&o.b).all(|(x, y)| close(x, y)));
        }
        assert_eq!(back.nodes.len(), m.nodes.len());
        let mut bad = m.clone();
        bad.nodes[3].a[2].pop();
        assert!(matches!(
            LpvModel::from_json(&bad.to_json()),
            Err(LpvError::Shape { .. })
        ));
        assert!(matches!(LpvModel::from_json("{"), Err(LpvError::Json(_))));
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
