//! The integration tests of the whole simulator, in one test binary (one link instead of one
//! per file): the plant against closed forms and the paper, the point models through hover,
//! the SCAS, the scenario runner and `validate` through the real binary.

mod hover_smoothness;
mod paper;
mod plant;
mod scas;
mod scenario;
mod support;
mod validate;
