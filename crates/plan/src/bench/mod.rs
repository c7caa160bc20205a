//! What the planners' benchmarks need besides the planners: baselines written in other
//! languages, built and run on demand.

pub mod ompl;
