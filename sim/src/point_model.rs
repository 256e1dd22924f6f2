//! Point models over a set of flight conditions (the paper's Eq. 8): trim each condition, then
//! linearise about it, results in the order of the conditions.
//!
//! The conditions are trimmed in `threads` contiguous chunks ([`parallel::chunks`]), each one
//! warm-start chain of trims run by one thread; every revolution of every linearisation is a
//! job of its own, taken by whichever thread is free ([`parallel::chains_then_jobs`]), so that
//! the threads stay busy while the last chain is still trimming: the revolutions from the
//! center, then, queued by the last of them, the perturbed points from their predicted
//! periodic states ([`Linearization`]'s two stages). The trims depend on the chunking alone and
//! each prediction and each linearisation is assembled in a fixed order: the models do not
//! depend on which thread ran what.

use crate::linearize::{
    LinearModel, Linearization, LinearizeError, LinearizeOptions, Prediction, Revolution,
};
use crate::nonlinear::NonlinearPlant;
use crate::parallel;
use crate::trim::{self, Trim, TrimCondition, TrimError};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};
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

/// One condition's trim, its linearisation and the results of its two stages as the jobs
/// deliver them.
struct Linearized<'a> {
    trim: Trim,
    linearization: Linearization<'a>,
    revolutions: Vec<OnceLock<Revolution>>,
    /// Revolutions not yet run.
    remaining_revolutions: AtomicUsize,
    /// Set by the last revolution.
    prediction: OnceLock<Result<Prediction, LinearizeError>>,
    derivatives: Vec<OnceLock<Vec<f64>>>,
    /// Perturbed points not yet evaluated.
    remaining_points: AtomicUsize,
}

/// A job: revolution or perturbed point `k` of condition `i`.
enum Job {
    Revolution { i: usize, k: usize },
    Point { i: usize, k: usize },
}

/// Trims and linearises every condition; `progress` is called once per condition when done.
pub fn point_models(
    plant: &NonlinearPlant,
    conditions: &[TrimCondition],
    opts: &LinearizeOptions,
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Vec<Result<PointModel, PointModelError>> {
    // Set by the chains, in the order of the conditions.
    let points: Vec<OnceLock<Result<Linearized, PointModelError>>> =
        conditions.iter().map(|_| OnceLock::new()).collect();
    let mut start = 0;
    let chains: Vec<(usize, &[TrimCondition])> = parallel::chunks(conditions, threads)
        .map(|c| {
            start += c.len();
            (start - c.len(), c)
        })
        .collect();
    parallel::chains_then_jobs(
        threads,
        chains,
        |(start, chain), jobs| {
            let mut i = start;
            trim::sweep_each(plant, chain, |t| {
                let point = t.map_err(PointModelError::from).and_then(|trim| {
                    let linearization = Linearization::new(plant, &trim, opts)?;
                    let (n, m) = (linearization.revolutions(), linearization.points());
                    Ok(Linearized {
                        trim,
                        linearization,
                        revolutions: (0..n).map(|_| OnceLock::new()).collect(),
                        remaining_revolutions: AtomicUsize::new(n),
                        prediction: OnceLock::new(),
                        derivatives: (0..m).map(|_| OnceLock::new()).collect(),
                        remaining_points: AtomicUsize::new(m),
                    })
                });
                let revolutions = point.as_ref().ok().map(|l| l.revolutions.len());
                let _ = points[i].set(point);
                match revolutions {
                    Some(n) => (0..n).for_each(|k| jobs.push(Job::Revolution { i, k })),
                    None => progress(),
                }
                i += 1;
            });
        },
        |job, jobs| match job {
            Job::Revolution { i, k } => {
                let Some(Ok(l)) = points[i].get() else {
                    return;
                };
                let _ = l.revolutions[k].set(l.linearization.revolve(k));
                if l.remaining_revolutions.fetch_sub(1, Ordering::AcqRel) != 1 {
                    return;
                }
                let revolutions = l
                    .revolutions
                    .iter()
                    .map(|r| r.get().expect("every revolution ran").clone());
                let prediction = l.linearization.predict(revolutions);
                let ok = prediction.is_ok();
                let _ = l.prediction.set(prediction);
                if ok {
                    (0..l.derivatives.len()).for_each(|k| jobs.push(Job::Point { i, k }));
                } else {
                    progress();
                }
            }
            Job::Point { i, k } => {
                let Some(Ok(l)) = points[i].get() else {
                    return;
                };
                let Some(Ok(prediction)) = l.prediction.get() else {
                    return;
                };
                let _ = l.derivatives[k].set(l.linearization.evaluate(prediction, k));
                if l.remaining_points.fetch_sub(1, Ordering::AcqRel) == 1 {
                    progress();
                }
            }
        },
    );
    points
        .into_iter()
        .map(|p| {
            let l = p.into_inner().expect("every condition was trimmed")?;
            l.prediction.into_inner().expect("every revolution ran")?;
            let derivatives = l
                .derivatives
                .into_iter()
                .map(|d| d.into_inner().expect("every perturbed point was evaluated"));
            let model = l.linearization.model(derivatives)?;
            Ok(PointModel {
                trim: l.trim,
                model,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aircraft::Aircraft;
    use crate::linearize;

    /// The pool's models are those of each chunk's chain of trims linearised one by one, bit
    /// for bit, with one progress call per condition.
    #[test]
    fn point_models_equal_the_chained_trims_linearised_one_by_one() {
        let plant = NonlinearPlant::new(Aircraft::default_aircraft());
        let conditions: Vec<TrimCondition> = [0.0, 10.0, 20.0]
            .iter()
            .map(|&v| TrimCondition::level(v))
            .collect();
        let opts = LinearizeOptions::default();
        let calls = AtomicUsize::new(0);
        let got = point_models(&plant, &conditions, &opts, 2, &|| {
            calls.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(calls.into_inner(), conditions.len());
        let want = parallel::chunks(&conditions, 2)
            .flat_map(|chain| trim::sweep(&plant, chain, &|| {}))
            .map(|t| {
                let t = t.expect("trims");
                let m = linearize::linearize(&plant, &t, &opts).expect("linearises");
                (t, m)
            })
            .collect::<Vec<_>>();
        assert_eq!(got.len(), want.len());
        for (g, (t, m)) in got.into_iter().zip(want) {
            let g = g.expect("a point model");
            assert_eq!(g.trim.state, t.state);
            assert_eq!(g.model, m);
        }
    }
}
