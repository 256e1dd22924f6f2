//! Point models over a set of flight conditions (the paper's Eq. 8): trim each condition, then
//! linearise about it, in parallel chunks of conditions (each chunk one warm-start chain of
//! trims), results in the order of the conditions.

use crate::linearize::{self, LinearModel, LinearizeError, LinearizeOptions};
use crate::nonlinear::NonlinearPlant;
use crate::parallel;
use crate::trim::{self, Trim, TrimCondition, TrimError};
use thiserror::Error;

/// A trim and the linear model about it.
#[derive(Debug, Clone)]
pub struct PointModel {
    pub trim: Trim,
    pub model: LinearModel,
}

/// Why a condition gave no point model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PointModelError {
    #[error(transparent)]
    Trim(#[from] TrimError),
    #[error(transparent)]
    Linearize(#[from] LinearizeError),
}

/// Trims and linearises every condition; `progress` is called once per condition when done.
pub fn point_models(
    plant: &NonlinearPlant,
    conditions: &[TrimCondition],
    opts: &LinearizeOptions,
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Vec<Result<PointModel, PointModelError>> {
    let silent = || {};
    parallel::chunked(conditions, threads, |chunk| {
        trim::sweep(plant, chunk, &silent)
            .into_iter()
            .map(|t| {
                let r = t.map_err(PointModelError::from).and_then(|trim| {
                    let model = linearize::linearize(plant, &trim, opts)?;
                    Ok(PointModel { trim, model })
                });
                progress();
                r
            })
            .collect()
    })
}
