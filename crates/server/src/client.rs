//! A small client of the API: submit a task (and wait for it), and a closed-loop load generator
//! for `ferrobot bench server`. Both are blocking calls that run their own Tokio runtime, so
//! the command line needs no async code.

use std::time::{Duration, Instant};

use serde::Serialize;
use serde_json::{Value, json};

use crate::error::ServerError;

fn client_error(url: &str, message: impl std::fmt::Display) -> ServerError {
    ServerError::Io { address: url.to_owned(), message: message.to_string() }
}

fn runtime(url: &str) -> Result<tokio::runtime::Runtime, ServerError> {
    tokio::runtime::Builder::new_current_thread().enable_all().build().map_err(|e| client_error(url, e))
}

/// What to submit.
#[derive(Clone, Debug)]
pub struct SubmitRequest {
    /// Server base URL (`http://127.0.0.1:8080`).
    pub url: String,
    /// Bearer token.
    pub token: String,
    /// The command.
    pub command: String,
    /// The conversation it belongs to ("it", "there" refer to that session's earlier commands).
    pub session: Option<String>,
    /// Wait until the task finishes.
    pub wait: bool,
    /// Give up waiting after this long.
    pub timeout: Duration,
}

/// Submits a command; returns the task as stored (after it finished, with `wait`). An API
/// error (401, 422, …) becomes an error with the server's message.
pub fn submit(request: &SubmitRequest) -> Result<Value, ServerError> {
    let base = request.url.trim_end_matches('/').to_owned();
    runtime(&base)?.block_on(async {
        let client = reqwest::Client::new();
        let response = client
            .post(format!("{base}/api/v1/tasks"))
            .bearer_auth(&request.token)
            .json(&match &request.session {
                Some(session) => json!({"command": request.command, "session": session}),
                None => json!({"command": request.command}),
            })
            .send()
            .await
            .map_err(|e| client_error(&base, e))?;
        let mut task = api_json(&base, response).await?;
        if request.wait {
            let id = task["id"].as_i64().ok_or_else(|| client_error(&base, "the answer has no task id"))?;
            let deadline = Instant::now() + request.timeout;
            while !is_finished(&task) {
                if Instant::now() > deadline {
                    return Err(client_error(&base, format!("task {id} did not finish within {:?}", request.timeout)));
                }
                tokio::time::sleep(Duration::from_millis(100)).await;
                let response = client
                    .get(format!("{base}/api/v1/tasks/{id}"))
                    .bearer_auth(&request.token)
                    .send()
                    .await
                    .map_err(|e| client_error(&base, e))?;
                task = api_json(&base, response).await?;
            }
        }
        Ok(task)
    })
}

fn is_finished(task: &Value) -> bool {
    !matches!(task["status"].as_str(), Some("queued" | "running"))
}

async fn api_json(base: &str, response: reqwest::Response) -> Result<Value, ServerError> {
    let status = response.status();
    let body: Value = response.json().await.map_err(|e| client_error(base, format!("HTTP {status}: {e}")))?;
    if status.is_success() {
        Ok(body)
    } else {
        let code = body["error"]["code"].as_str().unwrap_or("error");
        let message = body["error"]["message"].as_str().unwrap_or("(no message)");
        Err(client_error(base, format!("HTTP {} {code}: {message}", status.as_u16())))
    }
}

/// A load to generate.
#[derive(Clone, Debug)]
pub struct BenchConfig {
    /// Server base URL.
    pub url: String,
    /// Bearer token.
    pub token: String,
    /// How long to load (after a one-second warm-up that is not counted).
    pub duration: Duration,
    /// Requests in flight at once (each a loop: send, wait for the answer, send the next).
    pub concurrency: usize,
    /// Fraction of requests that submit a task (the rest read).
    pub write_fraction: f64,
    /// Submit this command instead of a short `wait` spec.
    pub command: Option<String>,
}

/// What a load measured.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Requests answered within the measured window.
    pub requests: u64,
    /// Of those, how many failed (transport error or non-2xx).
    pub errors: u64,
    /// Requests per second.
    pub rps: f64,
    /// Latency percentiles (ms), nearest rank.
    pub p50_ms: f64,
    /// 95th percentile (ms).
    pub p95_ms: f64,
    /// 99th percentile (ms).
    pub p99_ms: f64,
    /// Largest latency (ms).
    pub max_ms: f64,
    /// Task submissions among the requests.
    pub submissions: u64,
    /// Concurrency used.
    pub concurrency: usize,
    /// Measured window (s).
    pub duration_s: f64,
    /// First error seen, for diagnosis.
    pub first_error: Option<String>,
}

#[derive(Clone, Copy)]
enum Kind {
    Health,
    List,
    Get,
    Robots,
    World,
    Summary,
    Submit,
}

const READS: [Kind; 6] = [Kind::Health, Kind::List, Kind::Get, Kind::Robots, Kind::World, Kind::Summary];

/// Runs a closed-loop load against a running server.
pub fn bench(config: &BenchConfig) -> Result<BenchReport, ServerError> {
    let base = config.url.trim_end_matches('/').to_owned();
    if config.concurrency == 0 {
        return Err(ServerError::Config { field: "--concurrency", message: "must be at least 1".to_owned() });
    }
    runtime(&base)?.block_on(async {
        let client = reqwest::Client::builder()
            .pool_max_idle_per_host(config.concurrency)
            .build()
            .map_err(|e| client_error(&base, e))?;
        // One known task to read back, and proof the token works before the clock starts.
        let body = submission_body(config);
        let response = client
            .post(format!("{base}/api/v1/tasks"))
            .bearer_auth(&config.token)
            .json(&body)
            .send()
            .await
            .map_err(|e| client_error(&base, e))?;
        let first = api_json(&base, response).await?;
        let known_id = first["id"].as_i64().unwrap_or(1);
        let warmup = Duration::from_secs(1);
        let start = Instant::now();
        let measure_from = start + warmup;
        let end = measure_from + config.duration;
        let mut workers = Vec::new();
        for worker in 0..config.concurrency {
            let (client, base, token, body) = (client.clone(), base.clone(), config.token.clone(), body.clone());
            let write_every =
                if config.write_fraction > 0.0 { (1.0 / config.write_fraction).round() as u64 } else { 0 };
            workers.push(tokio::spawn(async move {
                let mut latencies = Vec::new();
                let (mut errors, mut submissions, mut first_error) = (0u64, 0u64, None);
                // A fixed rotation (offset per worker): the same mix every run, no RNG needed.
                let mut n = worker as u64 * 7;
                loop {
                    let now = Instant::now();
                    if now >= end {
                        break;
                    }
                    n += 1;
                    let kind =
                        if write_every > 0 && n % write_every == 0 { Kind::Submit } else { READS[(n % 6) as usize] };
                    // Reads carry the token too: a server off loopback refuses them without it.
                    let request = match kind {
                        Kind::Health => client.get(format!("{base}/api/v1/health")),
                        Kind::List => client.get(format!("{base}/api/v1/tasks?limit=20")).bearer_auth(&token),
                        Kind::Get => client.get(format!("{base}/api/v1/tasks/{known_id}")).bearer_auth(&token),
                        Kind::Robots => client.get(format!("{base}/api/v1/robots")).bearer_auth(&token),
                        Kind::World => client.get(format!("{base}/api/v1/world")).bearer_auth(&token),
                        Kind::Summary => client.get(format!("{base}/api/v1/metrics/summary")).bearer_auth(&token),
                        Kind::Submit => client.post(format!("{base}/api/v1/tasks")).bearer_auth(&token).json(&body),
                    };
                    let sent = Instant::now();
                    let outcome = match request.send().await {
                        Ok(response) => {
                            let status = response.status();
                            match response.bytes().await {
                                Ok(_) if status.is_success() => Ok(()),
                                Ok(bytes) => Err(format!("HTTP {status}: {}", String::from_utf8_lossy(&bytes))),
                                Err(e) => Err(e.to_string()),
                            }
                        }
                        Err(e) => Err(e.to_string()),
                    };
                    let latency = sent.elapsed();
                    if sent < measure_from {
                        continue;
                    }
                    latencies.push(latency.as_secs_f64() * 1000.0);
                    if matches!(kind, Kind::Submit) {
                        submissions += 1;
                    }
                    if let Err(e) = outcome {
                        errors += 1;
                        first_error.get_or_insert(e);
                    }
                }
                (latencies, errors, submissions, first_error)
            }));
        }
        let mut latencies = Vec::new();
        let (mut errors, mut submissions, mut first_error) = (0, 0, None);
        for worker in workers {
            let (l, e, s, f) = worker.await.map_err(|e| client_error(&base, e))?;
            latencies.extend(l);
            errors += e;
            submissions += s;
            if first_error.is_none() {
                first_error = f;
            }
        }
        let window = Instant::now().saturating_duration_since(measure_from).as_secs_f64().max(1e-9);
        latencies.sort_by(f64::total_cmp);
        let percentile = |p: f64| -> f64 {
            if latencies.is_empty() {
                return 0.0;
            }
            let rank = ((p * latencies.len() as f64).ceil() as usize).clamp(1, latencies.len());
            (latencies[rank - 1] * 1000.0).round() / 1000.0
        };
        Ok(BenchReport {
            requests: latencies.len() as u64,
            errors,
            rps: (latencies.len() as f64 / window * 10.0).round() / 10.0,
            p50_ms: percentile(0.50),
            p95_ms: percentile(0.95),
            p99_ms: percentile(0.99),
            max_ms: percentile(1.0),
            submissions,
            concurrency: config.concurrency,
            duration_s: (window * 1000.0).round() / 1000.0,
            first_error,
        })
    })
}

fn submission_body(config: &BenchConfig) -> Value {
    match &config.command {
        Some(command) => json!({"command": command}),
        None => json!({"spec": {"steps": [{"action": "wait", "seconds": 0.5}]}}),
    }
}
