//! Progress bars for long jobs (sweeps), drawn on standard error only when it is a terminal, so
//! that logs and CI output stay clean.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sim::linearize::LinearizeOptions;
use sim::nonlinear::NonlinearPlant;
use sim::point_model::{self, PointModel, PointModelError};
use sim::trim::TrimCondition;
use std::io::IsTerminal;

/// A bar of `len` steps labelled `what`.
pub fn bar(len: usize, what: &str) -> ProgressBar {
    let pb = ProgressBar::with_draw_target(
        Some(len as u64),
        if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    let style = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({elapsed}, eta {eta})")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    pb.set_style(style);
    pb.set_message(what.to_string());
    pb
}

/// The point models of `conditions` on every core, with a bar labelled `what`.
pub fn point_models(
    plant: &NonlinearPlant,
    conditions: &[TrimCondition],
    opts: &LinearizeOptions,
    what: &str,
) -> Vec<Result<PointModel, PointModelError>> {
    let pb = bar(conditions.len(), what);
    let models = point_model::point_models(
        plant,
        conditions,
        opts,
        sim::parallel::available_threads(),
        &|| pb.inc(1),
    );
    pb.finish_and_clear();
    models
}
