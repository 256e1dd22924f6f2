//! Building an LPV model: trim and linearisation at every grid node (the 9-state point model,
//! rotor quasi-static, and the 18-state one with blade flap and inflow), the one-sided trim
//! slopes ∂/∂V from trims either side, and the attitude columns written as the plant flies
//! them ([`stitching::with_gravity_attitude`]).

use super::model::{FlapTables, INPUTS, LpvError, LpvModel, Node, Provenance, STATES, Slopes};
use crate::flap_model;
use crate::grid::Grid;
use crate::linearize::{self, LinearizeOptions, ModelOrder};
use crate::nonlinear::NonlinearPlant;
use crate::point_model::{self, PointModel, PointModelError};
use crate::stitching;
use crate::trim::{self, TrimCondition};
use nalgebra::{DMatrix, SMatrix, SVector};

/// Airspeed step (m/s) either side of a node for the trim slopes ∂/∂V: small against the
/// trims' curvature (the tightest bends, where a surface leaves the wake or stalls, span a few
/// m/s), large against their Newton residual.
pub const TRIM_SLOPE_STEP_M_S: f64 = 0.25;

/// A grid node from its point model: the 9-state tables, the 18-state flap tables, and the
/// one-sided trim slopes ∂X0/∂V, ∂U0/∂V and of the rotor trims, from trims at
/// V ± [`TRIM_SLOPE_STEP_M_S`] (rotor speed held, warm-started from the node's trim).
fn node_of(
    plant: &NonlinearPlant,
    pm: &PointModel,
    v: f64,
    w: f64,
    opts: &LinearizeOptions,
) -> Result<Node, LpvError> {
    let failed = |source: PointModelError| LpvError::PointModel {
        airspeed_m_s: v,
        rotor_speed_rad_s: w,
        source,
    };
    let m = &pm.model;
    let flap = flap_model::flap_model(plant, &pm.trim, opts).map_err(|e| failed(e.into()))?;
    // Point states, controls and rotor trims of the trims either side.
    let side = |dv: f64| -> Result<Vec<f64>, LpvError> {
        let cond = TrimCondition::level_at(v + dv, w);
        let t = trim::trim_from(plant, &cond, &pm.trim, None).map_err(|e| failed(e.into()))?;
        let mut out = linearize::rigid_body_point(plant, &t.state).to_vec();
        out.extend(t.controls.to_array());
        out.extend(flap_model::rotor_trim(plant, &t).map_err(|e| failed(e.into()))?);
        Ok(out)
    };
    // One-sided from the node; where the trim of one side does not converge (at a corner of the
    // trim curve, where a surface stalls) the other side's slope stands in.
    let mut here = m.x0.clone();
    here.extend(m.u0.to_array());
    here.extend_from_slice(&flap.x0[STATES..]);
    let slope_to = |dv: f64| {
        side(dv).map(|t| {
            t.iter()
                .zip(&here)
                .map(|(a, b)| (a - b) / dv)
                .collect::<Vec<f64>>()
        })
    };
    let (below, above) = match (
        slope_to(-TRIM_SLOPE_STEP_M_S),
        slope_to(TRIM_SLOPE_STEP_M_S),
    ) {
        (Ok(b), Ok(a)) => (b, a),
        (Ok(b), Err(_)) => (b.clone(), b),
        (Err(_), Ok(a)) => (a.clone(), a),
        (Err(e), Err(_)) => return Err(e),
    };
    fn part<const N: usize>(below: &[f64], above: &[f64], at: usize) -> Slopes<N> {
        Slopes {
            below: SVector::from_column_slice(&below[at..at + N]),
            above: SVector::from_column_slice(&above[at..at + N]),
        }
    }
    // The attitude columns as the plant flies them: gravity's (the point models' differ by
    // their finite differences' noise).
    let exact_attitude = |a: &DMatrix<f64>, x0: &[f64]| stitching::with_gravity_attitude(a, x0);
    let a = exact_attitude(&m.a, &m.x0);
    let flap_a = exact_attitude(&flap.a, &flap.x0);
    Ok(Node {
        airspeed_m_s: v,
        rotor_speed_rad_s: w,
        x0: SVector::from_column_slice(&m.x0),
        u0: SVector::from(m.u0.to_array()),
        x0_per_m_s: Some(part(&below, &above, 0)),
        u0_per_m_s: Some(part(&below, &above, STATES)),
        a: SMatrix::from_fn(|r, c| a[(r, c)]),
        b: SMatrix::from_fn(|r, c| m.b[(r, c)]),
        flap: Some(FlapTables {
            x0: SVector::from_column_slice(&flap.x0[STATES..]),
            x0_per_m_s: Some(part(&below, &above, STATES + INPUTS)),
            a: SMatrix::from_fn(|r, c| flap_a[(r, c)]),
            b: SMatrix::from_fn(|r, c| flap.b[(r, c)]),
        }),
    })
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
            .map(|&(v, w)| TrimCondition::level_at(v, w))
            .collect();
        let opts = LinearizeOptions {
            order: ModelOrder::RigidBody,
            ..Default::default()
        };
        let results = point_model::point_models(plant, &conditions, &opts, threads, progress);
        let mut models = Vec::with_capacity(points.len());
        for (&(v, w), r) in points.iter().zip(results) {
            models.push((
                (v, w),
                r.map_err(|source| LpvError::PointModel {
                    airspeed_m_s: v,
                    rotor_speed_rad_s: w,
                    source,
                })?,
            ));
        }
        let nodes = crate::parallel::chunked(&models, threads, |chunk| {
            chunk
                .iter()
                .map(|&((v, w), ref pm)| node_of(plant, pm, v, w, &opts))
                .collect()
        })
        .into_iter()
        .collect::<Result<Vec<Node>, LpvError>>()?;
        let model = LpvModel {
            provenance,
            airspeed_m_s: grid.airspeed_m_s.clone(),
            rotor_speed_rad_s: grid.rotor_speed_rad_s.clone(),
            nodes,
        };
        model.validate()?;
        Ok(model)
    }
}
