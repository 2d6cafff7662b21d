//! Evaluation: the pipeline run over recordings and scenarios and scored, for the figures in
//! docs/BENCHMARKS.md and the thresholds of the tests. Nothing the pipeline runs imports these
//! modules; they import the pipeline.

pub mod filters;
pub mod identity;
pub mod multiview;
pub mod pose_fidelity;
pub mod twist;
