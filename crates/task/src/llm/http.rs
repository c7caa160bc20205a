//! The planner's HTTP client: one JSON POST to an OpenAI-compatible endpoint over `http://` or
//! `https://` — reqwest's blocking client with rustls (the `llm-http` feature) — with connect and
//! answer timeouts and a cap on the reply's size. Proxies from the environment are not used: the
//! planner talks to the endpoint it was given, as a local model server expects.

#[cfg(feature = "llm-http")]
use std::io::Read;
#[cfg(feature = "llm-http")]
use std::time::Duration;

use crate::error::TaskError;

/// How long to wait for the connection.
#[cfg(feature = "llm-http")]
const CONNECT_TIMEOUT: Duration = Duration::from_secs(10);
/// How long to wait for the model's whole answer (generation can be slow on a CPU).
#[cfg(feature = "llm-http")]
const ANSWER_TIMEOUT: Duration = Duration::from_secs(120);
/// Replies larger than this are refused rather than buffered (bytes).
#[cfg(feature = "llm-http")]
const MAX_REPLY_BYTES: usize = 8 << 20;

/// Where to POST: scheme, host, port and path of `…/v1/chat/completions`.
pub(super) struct Endpoint {
    https: bool,
    host: String,
    pub(super) port: u16,
    pub(super) path: String,
}

impl Endpoint {
    /// Reads a planner URL: `http://` or `https://`, a host, an optional port, and a base path
    /// with or without `/v1` (or the whole `…/chat/completions` path).
    pub(super) fn parse(url: &str) -> Result<Endpoint, TaskError> {
        let url = url.trim();
        let (https, rest) = match (url.strip_prefix("https://"), url.strip_prefix("http://")) {
            (Some(rest), _) => (true, rest),
            (None, Some(rest)) => (false, rest),
            (None, None) => {
                return Err(TaskError::Llm(format!("{url}: the planner URL must start with http:// or https://")));
            }
        };
        let (authority, path) = rest.split_once('/').map_or((rest, ""), |(a, p)| (a, p));
        let (host, port) = if let Some(v6) = authority.strip_prefix('[') {
            let (h, after) =
                v6.split_once(']').ok_or_else(|| TaskError::Llm(format!("{url}: unclosed '[' in the host")))?;
            (h.to_string(), after.strip_prefix(':').unwrap_or(""))
        } else {
            match authority.rsplit_once(':') {
                Some((h, p)) => (h.to_string(), p),
                None => (authority.to_string(), ""),
            }
        };
        if host.is_empty() {
            return Err(TaskError::Llm(format!("{url}: no host in the planner URL")));
        }
        let port = if port.is_empty() {
            if https { 443 } else { 80 }
        } else {
            port.parse::<u16>().map_err(|_| TaskError::Llm(format!("{url}: bad port '{port}'")))?
        };
        let mut path = path.trim_end_matches('/').to_string();
        if !path.ends_with("chat/completions") {
            if path.ends_with("v1") {
                path.truncate(path.len() - 2);
            }
            let base = path.trim_end_matches('/');
            path = if base.is_empty() { "v1/chat/completions".into() } else { format!("{base}/v1/chat/completions") };
        }
        Ok(Endpoint { https, host, port, path: format!("/{}", path.trim_start_matches('/')) })
    }

    /// The endpoint as a URL, for requests and messages.
    pub(super) fn describe(&self) -> String {
        let scheme = if self.https { "https" } else { "http" };
        let host = if self.host.contains(':') { format!("[{}]", self.host) } else { self.host.clone() };
        format!("{scheme}://{host}:{}{}", self.port, self.path)
    }

    /// POSTs `body` (JSON) and returns the status and the reply's text.
    #[cfg(feature = "llm-http")]
    pub(super) fn post_json(&self, body: &str, api_key: Option<&str>) -> Result<(u16, String), TaskError> {
        use reqwest::header::{ACCEPT, CONTENT_TYPE};
        let url = self.describe();
        let fail = |what: &str, e: &dyn std::error::Error| TaskError::Llm(format!("{url}: {what}: {}", causes(e)));
        let client = reqwest::blocking::Client::builder()
            .connect_timeout(CONNECT_TIMEOUT)
            .timeout(ANSWER_TIMEOUT)
            .no_proxy()
            .http1_title_case_headers()
            .build()
            .map_err(|e| fail("cannot start the HTTP client", &e))?;
        let mut request = client
            .post(&url)
            .header(CONTENT_TYPE, "application/json")
            .header(ACCEPT, "application/json")
            .body(body.to_string());
        if let Some(key) = api_key {
            request = request.bearer_auth(key);
        }
        let reply = request.send().map_err(|e| {
            // The message starts with the URL already.
            let e = e.without_url();
            if e.is_connect() {
                fail("cannot connect", &e)
            } else if e.is_timeout() {
                fail(&format!("no answer within {} s", ANSWER_TIMEOUT.as_secs()), &e)
            } else {
                fail("sending the request", &e)
            }
        })?;
        let status = reply.status().as_u16();
        let too_large = || TaskError::Llm(format!("{url}: reply larger than {MAX_REPLY_BYTES} bytes"));
        if reply.content_length().is_some_and(|n| n > MAX_REPLY_BYTES as u64) {
            return Err(too_large());
        }
        let mut bytes = Vec::new();
        reply.take(MAX_REPLY_BYTES as u64 + 1).read_to_end(&mut bytes).map_err(|e| fail("reading the reply", &e))?;
        if bytes.len() > MAX_REPLY_BYTES {
            return Err(too_large());
        }
        let text =
            String::from_utf8(bytes).map_err(|_| TaskError::Llm(format!("{url}: the reply body is not UTF-8")))?;
        Ok((status, text))
    }

    /// Without the `llm-http` feature there is no HTTP client: the planner says so.
    #[cfg(not(feature = "llm-http"))]
    pub(super) fn post_json(&self, _body: &str, _api_key: Option<&str>) -> Result<(u16, String), TaskError> {
        Err(TaskError::Llm(format!(
            "{}: this build of ferrobot-task has no HTTP client (built without its `llm-http` feature)",
            self.describe()
        )))
    }
}

/// An error and its causes, joined: reqwest's own message names only the URL, the cause says
/// what went wrong (connection refused, certificate, timeout).
#[cfg(feature = "llm-http")]
fn causes(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let more = s.to_string();
        if !text.contains(&more) {
            text.push_str(": ");
            text.push_str(&more);
        }
        source = s.source();
    }
    text
}
