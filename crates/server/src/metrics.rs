//! Prometheus text exposition (format 0.0.4), written by hand: one histogram family, a few
//! gauges and a counter do not justify a metrics framework.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// Upper bounds (s) of the latency buckets: 0.1 ms … 1 s, dense where the targets are (≤ 50 ms).
const BUCKETS_S: [f64; 14] =
    [0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.02, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5];

#[derive(Default)]
struct Histogram {
    counts: [u64; BUCKETS_S.len()],
    count: u64,
    sum_s: f64,
}

/// Request latencies by (method, route template, status), and the simulator's step counters.
#[derive(Default)]
pub(crate) struct Metrics {
    requests: Mutex<BTreeMap<(String, String, u16), Histogram>>,
    /// Simulator steps since start (worker-written).
    pub(crate) sim_steps_total: AtomicU64,
    /// Steps per wall second over the last second, as `f64` bits.
    pub(crate) sim_steps_per_second_bits: AtomicU64,
}

impl Metrics {
    /// Records one request.
    pub(crate) fn observe(&self, method: &str, route: &str, status: u16, seconds: f64) {
        let mut requests = self.requests.lock().unwrap_or_else(|e| e.into_inner());
        // Look up before allocating the key: this runs on every request.
        let histogram = match requests.iter_mut().find(|((m, r, s), _)| m == method && r == route && *s == status) {
            Some((_, h)) => h,
            None => requests.entry((method.to_owned(), route.to_owned(), status)).or_default(),
        };
        histogram.count += 1;
        histogram.sum_s += seconds;
        if let Some(i) = BUCKETS_S.iter().position(|&b| seconds <= b) {
            histogram.counts[i] += 1;
        }
    }

    /// Sets the step-rate gauge.
    pub(crate) fn set_steps_per_second(&self, rate: f64) {
        self.sim_steps_per_second_bits.store(rate.to_bits(), Ordering::Relaxed);
    }

    /// The exposition text; `tasks` are the current counts by status.
    pub(crate) fn render(&self, tasks: &[(&str, i64)]) -> String {
        let mut out = String::new();
        out.push_str("# HELP ferrobot_http_request_duration_seconds HTTP request latency by route template.\n");
        out.push_str("# TYPE ferrobot_http_request_duration_seconds histogram\n");
        {
            let requests = self.requests.lock().unwrap_or_else(|e| e.into_inner());
            for ((method, route, status), h) in requests.iter() {
                let labels = format!("method=\"{method}\",route=\"{}\",status=\"{status}\"", escape(route));
                let mut cumulative = 0;
                for (bound, count) in BUCKETS_S.iter().zip(h.counts) {
                    cumulative += count;
                    let _ = writeln!(
                        out,
                        "ferrobot_http_request_duration_seconds_bucket{{{labels},le=\"{bound}\"}} {cumulative}"
                    );
                }
                let _ =
                    writeln!(out, "ferrobot_http_request_duration_seconds_bucket{{{labels},le=\"+Inf\"}} {}", h.count);
                let _ = writeln!(out, "ferrobot_http_request_duration_seconds_sum{{{labels}}} {}", h.sum_s);
                let _ = writeln!(out, "ferrobot_http_request_duration_seconds_count{{{labels}}} {}", h.count);
            }
        }
        out.push_str("# HELP ferrobot_tasks Tasks in the database by status.\n# TYPE ferrobot_tasks gauge\n");
        for (status, count) in tasks {
            let _ = writeln!(out, "ferrobot_tasks{{status=\"{status}\"}} {count}");
        }
        let rate = f64::from_bits(self.sim_steps_per_second_bits.load(Ordering::Relaxed));
        out.push_str("# HELP ferrobot_sim_steps_per_second Simulator steps per wall-clock second, last second.\n");
        out.push_str("# TYPE ferrobot_sim_steps_per_second gauge\n");
        let _ = writeln!(out, "ferrobot_sim_steps_per_second {rate}");
        out.push_str("# HELP ferrobot_sim_steps_total Simulator steps since the server started.\n");
        out.push_str("# TYPE ferrobot_sim_steps_total counter\n");
        let _ = writeln!(out, "ferrobot_sim_steps_total {}", self.sim_steps_total.load(Ordering::Relaxed));
        out
    }
}

fn escape(label: &str) -> String {
    label.replace('\\', "\\\\").replace('"', "\\\"").replace('\n', "\\n")
}

#[cfg(test)]
mod tests {
    use super::Metrics;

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
        assert!(text.contains(&format!("ferrobot_http_request_duration_seconds_count{{{labels}}} 3\n")));
        assert!(text.contains("ferrobot_tasks{status=\"queued\"} 2\n"));
    }
}
