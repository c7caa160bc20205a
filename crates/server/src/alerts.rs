//! The production monitor's alerts, evaluated by the server itself: the same rules and
//! thresholds as `deploy/prometheus/alerts.yml` (perception < 25 Hz, planning > 1 s, task
//! success < 80 %, CPU > 90 %, memory > 85 %), so a dashboard shows them without a Prometheus.

use serde::Serialize;

/// Where each alert fires. The defaults are the monitor's (and the rules file's).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AlertThresholds {
    /// `PerceptionRateLow`: new sensor frames per second of the robot's clock below this (Hz).
    pub perception_min_hz: f64,
    /// `PlanningSlow`: the last planning computation took longer than this (s).
    pub planning_max_s: f64,
    /// `TaskSuccessRateLow`: succeeded / (succeeded + failed) of the robot's last
    /// [`SUCCESS_WINDOW`] finished tasks below this (0–1); cancelled tasks do not count.
    pub success_min_ratio: f64,
    /// `ProcessCpuHigh`: the process's CPU time per wall second, as a share of the cores it may
    /// use, above this (0–1).
    pub cpu_max_ratio: f64,
    /// `ProcessMemoryHigh`: resident memory as a share of the machine's (or the cgroup's limit)
    /// above this (0–1).
    pub memory_max_ratio: f64,
}

/// How many of a robot's last finished tasks the success rate is over.
pub const SUCCESS_WINDOW: usize = 20;

impl Default for AlertThresholds {
    fn default() -> Self {
        AlertThresholds {
            perception_min_hz: 25.0,
            planning_max_s: 1.0,
            success_min_ratio: 0.8,
            cpu_max_ratio: 0.9,
            memory_max_ratio: 0.85,
        }
    }
}

/// One firing alert.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct Alert {
    /// The rule's name, as in the rules file (`PerceptionRateLow`, …).
    pub(crate) name: &'static str,
    /// The robot it is about; `None` for the process's own.
    pub(crate) robot: Option<String>,
    /// The measured value and the threshold it crossed, in the metric's unit.
    pub(crate) value: f64,
    pub(crate) threshold: f64,
    /// One line with the numbers.
    pub(crate) summary: String,
}

impl Alert {
    /// What identifies an alert while it stays active (its value may change).
    pub(crate) fn key(&self) -> (&'static str, Option<&str>) {
        (self.name, self.robot.as_deref())
    }
}

/// One robot's signals, as the metrics hold them (`None`: not measured yet).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct RobotSignals {
    pub(crate) robot: String,
    pub(crate) perception_hz: Option<f64>,
    pub(crate) planning_last_s: Option<f64>,
    pub(crate) success_ratio: Option<f64>,
}

/// Everything the rules read.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Signals {
    pub(crate) robots: Vec<RobotSignals>,
    pub(crate) cpu_ratio: Option<f64>,
    pub(crate) memory_ratio: Option<f64>,
}

/// The alerts `signals` raise, robots first (in their order), then the process's.
pub(crate) fn evaluate(thresholds: &AlertThresholds, signals: &Signals) -> Vec<Alert> {
    let mut alerts = Vec::new();
    for r in &signals.robots {
        let robot = Some(r.robot.clone());
        if let Some(hz) = r.perception_hz.filter(|&hz| hz < thresholds.perception_min_hz) {
            alerts.push(Alert {
                name: "PerceptionRateLow",
                robot: robot.clone(),
                value: hz,
                threshold: thresholds.perception_min_hz,
                summary: format!("{}: perception at {hz} Hz, below {} Hz", r.robot, thresholds.perception_min_hz),
            });
        }
        if let Some(s) = r.planning_last_s.filter(|&s| s > thresholds.planning_max_s) {
            alerts.push(Alert {
                name: "PlanningSlow",
                robot: robot.clone(),
                value: s,
                threshold: thresholds.planning_max_s,
                summary: format!("{}: the last plan took {s:.3} s, over {} s", r.robot, thresholds.planning_max_s),
            });
        }
        if let Some(ratio) = r.success_ratio.filter(|&x| x < thresholds.success_min_ratio) {
            alerts.push(Alert {
                name: "TaskSuccessRateLow",
                robot,
                value: ratio,
                threshold: thresholds.success_min_ratio,
                summary: format!(
                    "{}: {:.0} % of the last tasks succeeded, below {:.0} %",
                    r.robot,
                    100.0 * ratio,
                    100.0 * thresholds.success_min_ratio
                ),
            });
        }
    }
    if let Some(ratio) = signals.cpu_ratio.filter(|&x| x > thresholds.cpu_max_ratio) {
        alerts.push(Alert {
            name: "ProcessCpuHigh",
            robot: None,
            value: ratio,
            threshold: thresholds.cpu_max_ratio,
            summary: format!("CPU at {:.0} %, over {:.0} %", 100.0 * ratio, 100.0 * thresholds.cpu_max_ratio),
        });
    }
    if let Some(ratio) = signals.memory_ratio.filter(|&x| x > thresholds.memory_max_ratio) {
        alerts.push(Alert {
            name: "ProcessMemoryHigh",
            robot: None,
            value: ratio,
            threshold: thresholds.memory_max_ratio,
            summary: format!("memory at {:.0} %, over {:.0} %", 100.0 * ratio, 100.0 * thresholds.memory_max_ratio),
        });
    }
    alerts
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot(perception_hz: f64, planning_last_s: f64, success_ratio: f64) -> RobotSignals {
        RobotSignals {
            robot: "r0".into(),
            perception_hz: Some(perception_hz),
            planning_last_s: Some(planning_last_s),
            success_ratio: Some(success_ratio),
        }
    }

    #[test]
    fn each_rule_fires_past_its_threshold_and_not_on_it() {
        let t = AlertThresholds::default();
        let on_the_line =
            Signals { robots: vec![robot(25.0, 1.0, 0.8)], cpu_ratio: Some(0.9), memory_ratio: Some(0.85) };
        assert_eq!(evaluate(&t, &on_the_line), vec![]);
        let past = Signals { robots: vec![robot(20.0, 1.5, 0.75)], cpu_ratio: Some(0.95), memory_ratio: Some(0.9) };
        let alerts = evaluate(&t, &past);
        let names: Vec<_> = alerts.iter().map(|a| (a.name, a.robot.as_deref())).collect();
        assert_eq!(
            names,
            vec![
                ("PerceptionRateLow", Some("r0")),
                ("PlanningSlow", Some("r0")),
                ("TaskSuccessRateLow", Some("r0")),
                ("ProcessCpuHigh", None),
                ("ProcessMemoryHigh", None),
            ]
        );
        assert_eq!(alerts[0].summary, "r0: perception at 20 Hz, below 25 Hz");
        assert_eq!(alerts[1].summary, "r0: the last plan took 1.500 s, over 1 s");
        assert_eq!(alerts[2].summary, "r0: 75 % of the last tasks succeeded, below 80 %");
        assert_eq!(alerts[3].summary, "CPU at 95 %, over 90 %");
        assert_eq!(alerts[4].summary, "memory at 90 %, over 85 %");
        assert_eq!((alerts[2].value, alerts[2].threshold), (0.75, 0.8));
    }

    #[test]
    fn signals_not_measured_yet_raise_nothing() {
        let signals = Signals {
            robots: vec![RobotSignals { robot: "r0".into(), ..RobotSignals::default() }],
            ..Signals::default()
        };
        assert_eq!(evaluate(&AlertThresholds::default(), &signals), vec![]);
    }
}
