//! What `/metrics` exposes (Prometheus text format 0.0.4, through `prometheus-client`): HTTP
//! latencies by route, tasks by status, the simulator's step rate, and the production monitor's
//! signals per robot (perception rate, planning latency, task success over a window, safety
//! interventions) and the process's CPU and memory; plus the monitor state the alerts
//! ([`crate::alerts`]) are evaluated on.

use std::collections::{BTreeMap, VecDeque};
use std::sync::Mutex;
use std::sync::atomic::AtomicU64;
use std::time::Instant;

use prometheus_client::encoding::EncodeLabelSet;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::gauge::Gauge;
use prometheus_client::metrics::histogram::Histogram;
use prometheus_client::registry::Registry;

use crate::alerts::{Alert, AlertThresholds, RobotSignals, SUCCESS_WINDOW, Signals};

/// Upper bounds (s) of the latency buckets: 0.1 ms … 1 s, dense where the targets are (≤ 50 ms).
const BUCKETS_S: [f64; 14] =
    [0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.02, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5];
/// Upper bounds (s) of the planning buckets: 1 ms … 10 s, around the 1 s alert.
const PLANNING_BUCKETS_S: [f64; 13] = [0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0];
/// Robot time a perception rate is measured over (s).
const PERCEPTION_WINDOW_S: f64 = 1.0;

type FloatGauge = Gauge<f64, AtomicU64>;

#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
struct RequestLabels {
    method: String,
    route: String,
    status: u16,
}

#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
struct StatusLabels {
    status: String,
}

#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
struct RobotLabels {
    robot: String,
}

#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
struct RobotStatusLabels {
    robot: String,
    status: String,
}

#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
struct InterventionLabels {
    robot: String,
    action: String,
}

#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
struct AlertLabels {
    alert: String,
    robot: String,
}

fn request_histogram() -> Histogram {
    Histogram::new(BUCKETS_S)
}

fn planning_histogram() -> Histogram {
    Histogram::new(PLANNING_BUCKETS_S)
}

/// A robot's monitor state between samples.
#[derive(Default)]
struct RobotMonitor {
    /// The stamp of the last sensor frame seen, and the window being counted: its first
    /// frame's stamp and the frames since.
    last_stamp_s: Option<f64>,
    window: Option<(f64, u32)>,
    perception_hz: Option<f64>,
    planning_last_s: Option<f64>,
    /// The last [`SUCCESS_WINDOW`] finished tasks (succeeded or failed), oldest first.
    outcomes: VecDeque<bool>,
}

impl RobotMonitor {
    /// Counts a frame with this stamp (a repeated stamp is the same frame); returns the rate
    /// when a window closes, rounded to 1 mHz so that the steps' rounding does not show.
    fn frame(&mut self, stamp_s: f64) -> Option<f64> {
        if self.last_stamp_s == Some(stamp_s) {
            return None;
        }
        if self.last_stamp_s.is_some_and(|last| stamp_s < last) {
            // The clock went back (a new world): start over.
            self.window = None;
        }
        self.last_stamp_s = Some(stamp_s);
        let Some((start, frames)) = self.window.as_mut() else {
            self.window = Some((stamp_s, 0));
            return None;
        };
        *frames += 1;
        let span = stamp_s - *start;
        if span < PERCEPTION_WINDOW_S - 1e-9 {
            return None;
        }
        let hz = (f64::from(*frames) / span * 1000.0).round() / 1000.0;
        self.window = Some((stamp_s, 0));
        self.perception_hz = Some(hz);
        Some(hz)
    }

    fn success_ratio(&self) -> Option<f64> {
        if self.outcomes.is_empty() {
            return None;
        }
        Some(self.outcomes.iter().filter(|&&ok| ok).count() as f64 / self.outcomes.len() as f64)
    }
}

/// The process's CPU time and memory, from Linux's `/proc` (nothing elsewhere).
#[derive(Default)]
struct ProcessSampler {
    /// The previous sample: when, and the CPU seconds then.
    last: Option<(Instant, f64)>,
    cpu_ratio: Option<f64>,
    memory_ratio: Option<f64>,
}

/// User + system CPU time of this process (s): fields 14 and 15 of `/proc/self/stat`, in
/// `USER_HZ` ticks, which Linux fixes at 100 for user space on every architecture it exports.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) may hold spaces; fields are counted after its `)`.
    let rest = &stat[stat.rfind(')')? + 1..];
    let mut fields = rest.split_whitespace().skip(11);
    let utime: f64 = fields.next()?.parse().ok()?;
    let stime: f64 = fields.next()?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// The `kB` value of `key` in a `/proc` file of `key: value kB` lines, in bytes.
fn proc_kib(path: &str, key: &str) -> Option<u64> {
    let text = std::fs::read_to_string(path).ok()?;
    let line = text.lines().find(|l| l.starts_with(key))?;
    Some(line[key.len()..].trim_start_matches(':').split_whitespace().next()?.parse::<u64>().ok()? * 1024)
}

/// Resident memory of this process (bytes).
fn resident_bytes() -> Option<u64> {
    proc_kib("/proc/self/status", "VmRSS")
}

/// The memory this process may use (bytes): the machine's, or its cgroup's limit when lower.
fn memory_limit_bytes() -> Option<u64> {
    let total = proc_kib("/proc/meminfo", "MemTotal")?;
    let cgroup = std::fs::read_to_string("/sys/fs/cgroup/memory.max").ok().and_then(|s| s.trim().parse::<u64>().ok());
    Some(cgroup.map_or(total, |limit| limit.min(total)))
}

impl ProcessSampler {
    fn sample(&mut self) {
        let now = Instant::now();
        if let Some(cpu) = cpu_seconds() {
            if let Some((then, cpu_then)) = self.last {
                let wall = now.duration_since(then).as_secs_f64();
                let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
                if wall > 0.0 {
                    self.cpu_ratio = Some(((cpu - cpu_then) / wall / cores).max(0.0));
                }
            }
            self.last = Some((now, cpu));
        }
        self.memory_ratio = resident_bytes().zip(memory_limit_bytes()).map(|(rss, limit)| rss as f64 / limit as f64);
    }
}

#[derive(Default)]
struct Monitor {
    robots: BTreeMap<String, RobotMonitor>,
    process: ProcessSampler,
    /// The alerts active since the last evaluation.
    active: Vec<Alert>,
}

/// What changed at an evaluation.
#[derive(Debug)]
pub(crate) struct AlertChange {
    pub(crate) active: Vec<Alert>,
    pub(crate) raised: Vec<Alert>,
    pub(crate) cleared: Vec<Alert>,
}

/// Every metric the server exposes, and the monitor state behind the robot-level ones.
pub(crate) struct Metrics {
    registry: Registry,
    requests: Family<RequestLabels, Histogram, fn() -> Histogram>,
    tasks: Family<StatusLabels, Gauge>,
    sim_steps_per_second: FloatGauge,
    sim_steps: Counter,
    perception_hz: Family<RobotLabels, FloatGauge>,
    planning: Family<RobotLabels, Histogram, fn() -> Histogram>,
    planning_last: Family<RobotLabels, FloatGauge>,
    success_ratio: Family<RobotLabels, FloatGauge>,
    finished: Family<RobotStatusLabels, Counter>,
    interventions: Family<InterventionLabels, Counter>,
    cpu_seconds: Counter<f64, AtomicU64>,
    /// The CPU seconds already added to `cpu_seconds` (a counter only goes up by deltas).
    cpu_seconds_seen: Mutex<f64>,
    resident: Gauge,
    cpu_ratio: FloatGauge,
    memory_ratio: FloatGauge,
    alert_active: Family<AlertLabels, Gauge>,
    monitor: Mutex<Monitor>,
    /// One scrape at a time: the task gauges are rewritten from the database on each.
    render_lock: Mutex<()>,
}

impl Default for Metrics {
    fn default() -> Self {
        let mut m = Metrics {
            registry: Registry::default(),
            requests: Family::new_with_constructor(request_histogram),
            tasks: Family::default(),
            sim_steps_per_second: FloatGauge::default(),
            sim_steps: Counter::default(),
            perception_hz: Family::default(),
            planning: Family::new_with_constructor(planning_histogram),
            planning_last: Family::default(),
            success_ratio: Family::default(),
            finished: Family::default(),
            interventions: Family::default(),
            cpu_seconds: Counter::default(),
            cpu_seconds_seen: Mutex::new(0.0),
            resident: Gauge::default(),
            cpu_ratio: FloatGauge::default(),
            memory_ratio: FloatGauge::default(),
            alert_active: Family::default(),
            monitor: Mutex::new(Monitor::default()),
            render_lock: Mutex::new(()),
        };
        // Names as Prometheus shows them: counters gain `_total`, and the help text a full stop.
        let r = &mut m.registry;
        r.register(
            "ferrobot_http_request_duration_seconds",
            "HTTP request latency by route template",
            m.requests.clone(),
        );
        r.register("ferrobot_tasks", "Tasks in the database by status", m.tasks.clone());
        r.register(
            "ferrobot_sim_steps_per_second",
            "Simulator steps per wall-clock second, last second",
            m.sim_steps_per_second.clone(),
        );
        r.register("ferrobot_sim_steps", "Simulator steps since the server started", m.sim_steps.clone());
        r.register(
            "ferrobot_perception_rate_hz",
            "New sensor frames (LiDAR scans) per second of the robot's clock, last second",
            m.perception_hz.clone(),
        );
        r.register(
            "ferrobot_planning_duration_seconds",
            "Wall-clock time of each path planning computation",
            m.planning.clone(),
        );
        r.register(
            "ferrobot_planning_last_seconds",
            "Wall-clock time of the robot's last path planning computation",
            m.planning_last.clone(),
        );
        r.register(
            "ferrobot_task_success_ratio",
            "Succeeded share of the robot's last 20 finished tasks (cancelled ones not counted)",
            m.success_ratio.clone(),
        );
        r.register("ferrobot_tasks_finished", "Tasks the robot finished, by outcome", m.finished.clone());
        r.register(
            "ferrobot_safety_interventions",
            "Commands the safety monitor clamped or vetoed, and e-stop latches, by action",
            m.interventions.clone(),
        );
        r.register("process_cpu_seconds", "User and system CPU time of the process in seconds", m.cpu_seconds.clone());
        r.register("process_resident_memory_bytes", "Resident memory of the process in bytes", m.resident.clone());
        r.register(
            "ferrobot_process_cpu_ratio",
            "CPU time per wall second as a share of the cores the process may use, last sample",
            m.cpu_ratio.clone(),
        );
        r.register(
            "ferrobot_process_memory_ratio",
            "Resident memory as a share of the machine's or the cgroup's limit",
            m.memory_ratio.clone(),
        );
        r.register(
            "ferrobot_alert_active",
            "Alerts the server's own evaluation finds firing (1), by rule and robot",
            m.alert_active.clone(),
        );
        m
    }
}

impl Metrics {
    /// Records one request.
    pub(crate) fn observe(&self, method: &str, route: &str, status: u16, seconds: f64) {
        let labels = RequestLabels { method: method.to_owned(), route: route.to_owned(), status };
        self.requests.get_or_create(&labels).observe(seconds);
    }

    /// Counts a simulator step; returns the steps so far.
    pub(crate) fn count_step(&self) -> u64 {
        self.sim_steps.inc() + 1
    }

    /// Sets the step-rate gauge.
    pub(crate) fn set_steps_per_second(&self, rate: f64) {
        self.sim_steps_per_second.set(rate);
    }

    fn monitor(&self) -> std::sync::MutexGuard<'_, Monitor> {
        self.monitor.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The robot's newest sensor frame after a step (its stamp, on the robot's clock).
    pub(crate) fn sensor_frame(&self, robot: &str, stamp_s: f64) {
        let mut monitor = self.monitor();
        let state = match monitor.robots.get_mut(robot) {
            Some(state) => state,
            None => monitor.robots.entry(robot.to_owned()).or_default(),
        };
        if let Some(hz) = state.frame(stamp_s) {
            self.perception_hz.get_or_create(&RobotLabels { robot: robot.to_owned() }).set(hz);
        }
    }

    /// One planning computation's wall-clock time.
    pub(crate) fn planned(&self, robot: &str, seconds: f64) {
        let labels = RobotLabels { robot: robot.to_owned() };
        self.planning.get_or_create(&labels).observe(seconds);
        self.planning_last.get_or_create(&labels).set(seconds);
        self.monitor().robots.entry(robot.to_owned()).or_default().planning_last_s = Some(seconds);
    }

    /// A safety intervention (`action` as the task event names it).
    pub(crate) fn intervention(&self, robot: &str, action: &str) {
        self.interventions
            .get_or_create(&InterventionLabels { robot: robot.to_owned(), action: action.to_owned() })
            .inc();
    }

    /// A finished task (`status` as stored: `succeeded`, `failed`, `cancelled`).
    pub(crate) fn task_finished(&self, robot: &str, status: &str) {
        self.finished.get_or_create(&RobotStatusLabels { robot: robot.to_owned(), status: status.to_owned() }).inc();
        let ok = match status {
            "succeeded" => true,
            "failed" => false,
            _ => return,
        };
        let mut monitor = self.monitor();
        let state = monitor.robots.entry(robot.to_owned()).or_default();
        state.outcomes.push_back(ok);
        while state.outcomes.len() > SUCCESS_WINDOW {
            state.outcomes.pop_front();
        }
        if let Some(ratio) = state.success_ratio() {
            self.success_ratio.get_or_create(&RobotLabels { robot: robot.to_owned() }).set(ratio);
        }
    }

    /// Samples the process's CPU and memory (the CPU share is over the time since the last
    /// sample, so the first gives none).
    pub(crate) fn sample_process(&self) {
        let mut monitor = self.monitor();
        monitor.process.sample();
        if let Some(ratio) = monitor.process.cpu_ratio {
            self.cpu_ratio.set(ratio);
        }
        if let Some(ratio) = monitor.process.memory_ratio {
            self.memory_ratio.set(ratio);
        }
    }

    /// The signals the alerts read, now.
    fn signals(monitor: &Monitor) -> Signals {
        Signals {
            robots: monitor
                .robots
                .iter()
                .map(|(name, r)| RobotSignals {
                    robot: name.clone(),
                    perception_hz: r.perception_hz,
                    planning_last_s: r.planning_last_s,
                    success_ratio: r.success_ratio(),
                })
                .collect(),
            cpu_ratio: monitor.process.cpu_ratio,
            memory_ratio: monitor.process.memory_ratio,
        }
    }

    /// Evaluates the alerts; what changed since the last evaluation, if anything did.
    pub(crate) fn evaluate(&self, thresholds: &AlertThresholds) -> Option<AlertChange> {
        let mut monitor = self.monitor();
        let now = crate::alerts::evaluate(thresholds, &Self::signals(&monitor));
        let raised: Vec<Alert> =
            now.iter().filter(|a| !monitor.active.iter().any(|b| b.key() == a.key())).cloned().collect();
        let cleared: Vec<Alert> =
            monitor.active.iter().filter(|a| !now.iter().any(|b| b.key() == a.key())).cloned().collect();
        for alert in &raised {
            self.alert_active.get_or_create(&alert_labels(alert)).set(1);
        }
        for alert in &cleared {
            self.alert_active.remove(&alert_labels(alert));
        }
        monitor.active = now.clone();
        (!raised.is_empty() || !cleared.is_empty()).then_some(AlertChange { active: now, raised, cleared })
    }

    /// The alerts active at the last evaluation.
    pub(crate) fn active_alerts(&self) -> Vec<Alert> {
        self.monitor().active.clone()
    }

    /// The exposition text; `tasks` are the current counts by status.
    pub(crate) fn render(&self, tasks: &[(&str, i64)]) -> String {
        let _one = self.render_lock.lock().unwrap_or_else(|e| e.into_inner());
        self.tasks.clear();
        for (status, count) in tasks {
            self.tasks.get_or_create(&StatusLabels { status: (*status).to_owned() }).set(*count);
        }
        if let Some(cpu) = cpu_seconds() {
            let mut seen = self.cpu_seconds_seen.lock().unwrap_or_else(|e| e.into_inner());
            if cpu > *seen {
                self.cpu_seconds.inc_by(cpu - *seen);
                *seen = cpu;
            }
        }
        if let Some(rss) = resident_bytes() {
            self.resident.set(i64::try_from(rss).unwrap_or(i64::MAX));
        }
        let mut out = String::new();
        // Writing to a String cannot fail.
        let _ = prometheus_client::encoding::prometheus_text::encode(&mut out, &self.registry);
        out
    }
}

fn alert_labels(alert: &Alert) -> AlertLabels {
    AlertLabels { alert: alert.name.to_owned(), robot: alert.robot.clone().unwrap_or_default() }
}

#[cfg(test)]
mod tests {
    use super::{Metrics, RobotMonitor};
    use crate::alerts::AlertThresholds;

    #[test]
    fn histogram_buckets_are_cumulative_and_end_at_the_count() {
        let metrics = Metrics::default();
        metrics.observe("GET", "/api/v1/health", 200, 0.0003);
        metrics.observe("GET", "/api/v1/health", 200, 0.03);
        metrics.observe("GET", "/api/v1/health", 200, 9.0);
        let text = metrics.render(&[("queued", 2)]);
        let labels = "method=\"GET\",route=\"/api/v1/health\",status=\"200\"";
        assert!(text.contains(&format!("ferrobot_http_request_duration_seconds_bucket{{{labels},le=\"0.0005\"}} 1\n")));
        assert!(text.contains(&format!("ferrobot_http_request_duration_seconds_bucket{{{labels},le=\"0.05\"}} 2\n")));
        assert!(text.contains(&format!("ferrobot_http_request_duration_seconds_bucket{{{labels},le=\"+Inf\"}} 3\n")));
        assert!(text.contains(&format!("ferrobot_http_request_duration_seconds_count{{{labels}}} 3\n")), "{text}");
        assert!(text.contains("ferrobot_tasks{status=\"queued\"} 2\n"));
        assert!(text.contains("# TYPE ferrobot_sim_steps_total counter\n"), "{text}");
    }

    #[test]
    fn a_20_hz_sensor_reads_20_hz_on_the_robots_clock_and_a_repeated_stamp_is_one_frame() {
        let mut robot = RobotMonitor::default();
        let mut t = 0.0;
        let mut rates = Vec::new();
        for _ in 0..100 {
            t += 0.05;
            rates.extend(robot.frame(t));
            assert_eq!(robot.frame(t), None, "the same stamp again");
        }
        assert_eq!(rates, vec![20.0; 4], "a window closes every second after the first frame");
        let mut slow = RobotMonitor::default();
        let rates: Vec<f64> = (1..=40).filter_map(|k| slow.frame(f64::from(k) * 0.1)).collect();
        assert_eq!(rates, vec![10.0; 3]);
    }

    #[test]
    fn robot_signals_are_exposed_per_robot_and_raise_alerts_once() {
        let metrics = Metrics::default();
        for k in 0..=20 {
            metrics.sensor_frame("r0", f64::from(k) * 0.05);
        }
        metrics.planned("r0", 0.25);
        metrics.intervention("r0", "clamp_velocity");
        metrics.intervention("r0", "clamp_velocity");
        for status in ["succeeded", "failed", "cancelled", "succeeded"] {
            metrics.task_finished("r0", status);
        }
        let thresholds = AlertThresholds::default();
        let change = metrics.evaluate(&thresholds).expect("alerts raised");
        let raised: Vec<_> = change.raised.iter().map(|a| a.name).collect();
        assert_eq!(raised, ["PerceptionRateLow", "TaskSuccessRateLow"], "20 Hz < 25 Hz and 2 of 3 < 80 %");
        assert!(change.cleared.is_empty());
        assert!(metrics.evaluate(&thresholds).is_none(), "nothing changed");
        let text = metrics.render(&[]);
        for line in [
            "ferrobot_perception_rate_hz{robot=\"r0\"} 20.0\n",
            "ferrobot_planning_last_seconds{robot=\"r0\"} 0.25\n",
            "ferrobot_planning_duration_seconds_bucket{robot=\"r0\",le=\"0.25\"} 1\n",
            "ferrobot_safety_interventions_total{robot=\"r0\",action=\"clamp_velocity\"} 2\n",
            "ferrobot_tasks_finished_total{robot=\"r0\",status=\"cancelled\"} 1\n",
            "ferrobot_task_success_ratio{robot=\"r0\"} 0.6666666666666666\n",
            "ferrobot_alert_active{alert=\"TaskSuccessRateLow\",robot=\"r0\"} 1\n",
        ] {
            assert!(text.contains(line), "{line} in\n{text}");
        }
        for _ in 0..20 {
            metrics.task_finished("r0", "succeeded");
        }
        let change = metrics.evaluate(&thresholds).expect("one cleared");
        assert_eq!(change.cleared.iter().map(|a| a.name).collect::<Vec<_>>(), ["TaskSuccessRateLow"]);
        assert!(!metrics.render(&[]).contains("ferrobot_alert_active{alert=\"TaskSuccessRateLow\""));
    }
}
