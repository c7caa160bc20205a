//! Learning-rate schedules for the deep agents: the rate as a function of training progress.
//!
//! Progress is the share of the step budget already spent, `step / total_steps` in `[0, 1]`;
//! the schedule multiplies the configured initial rate. Stable-Baselines3's `linear_schedule`
//! is [`LrSchedule::Linear`]; [`LrSchedule::Cosine`] is SGDR's half cosine without restarts
//! (Loshchilov & Hutter 2017).

/// How an agent's learning rate changes over training.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LrSchedule {
    /// The initial rate throughout.
    #[default]
    Constant,
    /// From the initial rate down to 0 linearly: `lr · (1 − progress)`.
    Linear,
    /// Half a cosine from the initial rate down to 0: `lr · (1 + cos(π · progress)) / 2`.
    Cosine,
}

impl LrSchedule {
    /// The names [`parse`](Self::parse) accepts.
    pub const NAMES: &'static [&'static str] = &["constant", "linear", "cosine"];

    /// The schedule called `name` (`constant`, `linear`, `cosine`), or `None`.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "constant" => Some(Self::Constant),
            "linear" => Some(Self::Linear),
            "cosine" => Some(Self::Cosine),
            _ => None,
        }
    }

    /// The factor applied to the initial rate at `progress` (clamped to `[0, 1]`).
    pub fn factor(&self, progress: f64) -> f64 {
        let p = if progress.is_nan() { 0.0 } else { progress.clamp(0.0, 1.0) };
        match self {
            Self::Constant => 1.0,
            Self::Linear => 1.0 - p,
            Self::Cosine => 0.5 * (1.0 + (std::f64::consts::PI * p).cos()),
        }
    }

    /// The rate at environment step `step` of `total_steps` for an initial rate `initial`.
    pub fn rate(&self, initial: f32, step: usize, total_steps: usize) -> f32 {
        let progress = step as f64 / total_steps.max(1) as f64;
        (f64::from(initial) * self.factor(progress)) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedules_hit_their_end_points_and_midpoints() {
        assert_eq!(LrSchedule::Constant.rate(0.1, 70, 100), 0.1);
        assert_eq!(LrSchedule::Linear.factor(0.0), 1.0);
        assert_eq!(LrSchedule::Linear.factor(0.25), 0.75);
        assert_eq!(LrSchedule::Linear.factor(1.0), 0.0);
        assert!((LrSchedule::Cosine.factor(0.5) - 0.5).abs() < 1e-15);
        assert!(LrSchedule::Cosine.factor(1.0).abs() < 1e-15);
        assert_eq!(LrSchedule::Cosine.factor(0.0), 1.0);
        // Past the budget (a resumed run with a larger budget) and NaN stay in range.
        assert_eq!(LrSchedule::Linear.factor(3.0), 0.0);
        assert_eq!(LrSchedule::Linear.factor(f64::NAN), 1.0);
        assert_eq!(LrSchedule::Linear.rate(1e-3, 50, 100), 5e-4);
        // Cosine stays above linear on the first half and below on the second.
        assert!(LrSchedule::Cosine.factor(0.3) > LrSchedule::Linear.factor(0.3));
        assert!(LrSchedule::Cosine.factor(0.7) < LrSchedule::Linear.factor(0.7));
    }

    #[test]
    fn names_round_trip() {
        for name in LrSchedule::NAMES {
            let schedule = LrSchedule::parse(name).unwrap();
            assert_eq!(serde_json::to_string(&schedule).unwrap(), format!("\"{name}\""));
        }
        assert_eq!(LrSchedule::parse("step"), None);
    }
}
