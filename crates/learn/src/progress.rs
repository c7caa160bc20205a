//! How a training run reports its progress. The library draws nothing: the caller implements
//! [`Progress`] (the CLI draws an indicatif bar on stderr with it), so ferrobot-learn needs no
//! terminal crate and a server or a test can follow a run, or ignore it with [`NoProgress`].

/// Receives a training run's progress. The methods take `&self` because a run reports from
/// inside its per-episode callback; an implementation that keeps state uses interior
/// mutability (indicatif's bar already does).
pub trait Progress {
    /// The run starts, or resumes: `total_steps` is its environment-step budget, `step` the
    /// step it starts from (0, or the checkpoint's step when resumed).
    fn start(&self, total_steps: usize, step: usize);
    /// An episode ended at environment step `step`.
    fn advance(&self, step: usize);
    /// A short status line, such as `return (last 100) 12.34`.
    fn message(&self, text: String);
    /// The run finished training (evaluation and writing follow).
    fn finish(&self);
}

/// Reports nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _total_steps: usize, _step: usize) {}
    fn advance(&self, _step: usize) {}
    fn message(&self, _text: String) {}
    fn finish(&self) {}
}
