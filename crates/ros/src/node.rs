//! ROS 2 nodes, publishers and subscriptions on a Zenoh session, as rmw_zenoh makes them.
//!
//! A [`Context`] is one Zenoh session (rmw_zenoh's `rmw_context`): it numbers every node and
//! endpoint from one counter and reads the ROS graph from liveliness tokens. A [`Node`]
//! declares its token; a [`Publisher`] declares its token and puts CDR payloads with the
//! 33-byte attachment; a [`Subscription`] queues what arrives, keeping the newest `depth`.
//!
//! A sample that cannot be used — no attachment, a malformed one, a payload that is not the
//! type's CDR, a type hash other than ours, or a payload over the size limit — is dropped and
//! counted in [`SubscriptionStats`], and logged once per subscription and kind: a peer's bad
//! data never panics us and never floods the log.

use std::collections::VecDeque;
use std::marker::PhantomData;
use std::path::Path;
use std::sync::atomic::{AtomicI64, AtomicU8, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use zenoh::Wait;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::Subscriber;
use zenoh::qos::CongestionControl;
use zenoh::query::{ConsolidationMode, QueryTarget, Queryable, ReplyKeyExpr};
use zenoh::sample::Sample;

use crate::error::{Result, RosError};
use crate::message::Message;
use crate::wire::{self, Attachment, Durability, EntityKind, GraphEntity, History, Qos, TokenParts, TopicParts};

/// The largest payload a subscription accepts by default (bytes): a 4K RGB image is 25 MB.
pub const DEFAULT_MAX_PAYLOAD: usize = 64 * 1024 * 1024;

/// How to reach the ROS 2 network.
#[derive(Clone, Debug)]
pub struct ContextOptions {
    /// ROS domain id (`ROS_DOMAIN_ID`).
    pub domain: u32,
    /// Endpoints to connect to (a Zenoh router; rmw_zenoh's default is `tcp/localhost:7447`).
    pub connect: Vec<String>,
    /// Endpoints to listen on for direct peer links (loopback with a free port by default).
    pub listen: Vec<String>,
    /// A standard Zenoh JSON5 configuration file (TLS, user/password, ACL, other endpoints);
    /// when given, `connect`, `listen` and the defaults below are applied only where the file
    /// leaves them unset.
    pub config_file: Option<std::path::PathBuf>,
    /// Client mode: every message goes through the router and the session keeps no direct
    /// links to other peers, so n processes hold n links instead of the n² a peer mesh grows
    /// (a fleet of many robot processes). Peer mode, rmw_zenoh's default, when `false`.
    pub client: bool,
}

impl Default for ContextOptions {
    fn default() -> Self {
        ContextOptions {
            domain: std::env::var("ROS_DOMAIN_ID").ok().and_then(|d| d.parse().ok()).unwrap_or(0),
            connect: vec![wire::DEFAULT_ROUTER_ENDPOINT.to_string()],
            listen: vec!["tcp/127.0.0.1:0".to_string()],
            config_file: None,
            client: false,
        }
    }
}

fn json_list(items: &[String]) -> String {
    serde_json::to_string(items).unwrap_or_else(|_| "[]".to_string())
}

/// A Zenoh configuration as rmw_zenoh's default session config sets it (peer mode, router at
/// `connect`, multicast scouting off, timestamps on), or the user's file.
pub fn session_config(options: &ContextOptions, mode: &str) -> Result<zenoh::Config> {
    let config_error = |message: String| RosError::Config {
        path: options.config_file.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "<built-in>".into()),
        message,
    };
    let mut config = match &options.config_file {
        Some(path) => load_config_file(path)?,
        None => zenoh::Config::default(),
    };
    let from_file = options.config_file.is_some();
    let mut set = |key: &str, value: String| -> Result<()> {
        config.insert_json5(key, &value).map_err(|e| config_error(format!("{key}: {e}")))
    };
    if !from_file {
        set("mode", format!("\"{mode}\""))?;
        set("connect/endpoints", json_list(&options.connect))?;
        // A client listens for nobody: it reaches the network through its router only.
        if mode != "client" {
            set("listen/endpoints", json_list(&options.listen))?;
        }
        set("scouting/multicast/enabled", "false".into())?;
        set("timestamping/enabled", "true".into())?;
    }
    Ok(config)
}

/// Reads a Zenoh JSON5 configuration file, with Zenoh's own error (which names the line).
pub fn load_config_file(path: &Path) -> Result<zenoh::Config> {
    zenoh::Config::from_file(path)
        .map_err(|e| RosError::Config { path: path.display().to_string(), message: e.to_string() })
}

/// Counts of what a subscription received and what it dropped, and why.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct SubscriptionStats {
    /// Samples that arrived.
    pub received: u64,
    /// Samples decoded and queued.
    pub delivered: u64,
    /// Queued samples pushed out by newer ones (keep-last history).
    pub overwritten: u64,
    /// Dropped: no attachment (rmw_zenoh drops these too).
    pub missing_attachment: u64,
    /// Dropped: an attachment that is not rmw_zenoh's 33 bytes.
    pub bad_attachment: u64,
    /// Dropped: the payload is not this type's CDR.
    pub malformed: u64,
    /// Publishers seen on the topic with another type hash (another version of the message):
    /// their samples cannot match ours, as under rmw_zenoh; counted once each, not per sample.
    pub wrong_type_hash: u64,
    /// Dropped: larger than the subscription's limit.
    pub oversized: u64,
}

impl SubscriptionStats {
    /// Samples dropped.
    pub fn dropped(&self) -> u64 {
        self.missing_attachment + self.bad_attachment + self.malformed + self.oversized
    }
}

#[derive(Default)]
struct Counters {
    received: AtomicU64,
    delivered: AtomicU64,
    overwritten: AtomicU64,
    missing_attachment: AtomicU64,
    bad_attachment: AtomicU64,
    malformed: AtomicU64,
    wrong_type_hash: AtomicU64,
    oversized: AtomicU64,
    logged: AtomicU8,
}

impl Counters {
    fn snapshot(&self) -> SubscriptionStats {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        SubscriptionStats {
            received: get(&self.received),
            delivered: get(&self.delivered),
            overwritten: get(&self.overwritten),
            missing_attachment: get(&self.missing_attachment),
            bad_attachment: get(&self.bad_attachment),
            malformed: get(&self.malformed),
            wrong_type_hash: get(&self.wrong_type_hash),
            oversized: get(&self.oversized),
        }
    }

    /// Counts a drop and logs the first of each kind on this subscription.
    fn drop_sample(&self, counter: &AtomicU64, bit: u8, topic: &str, why: impl FnOnce() -> String) {
        counter.fetch_add(1, Ordering::Relaxed);
        if self.logged.fetch_or(bit, Ordering::Relaxed) & bit == 0 {
            eprintln!("ros: {topic}: dropped a sample ({}); further drops of this kind are counted, not logged", why());
        }
    }
}

struct ContextInner {
    session: zenoh::Session,
    domain: u32,
    zid: String,
    next_id: AtomicU64,
}

/// One Zenoh session on the ROS 2 network (rmw_zenoh's context).
#[derive(Clone)]
pub struct Context {
    inner: Arc<ContextInner>,
}

impl std::fmt::Debug for Context {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Context").field("domain", &self.inner.domain).field("zid", &self.inner.zid).finish()
    }
}

impl Context {
    /// Opens a session in peer mode, as rmw_zenoh's default config does.
    pub fn open(options: &ContextOptions) -> Result<Context> {
        let config = session_config(options, if options.client { "client" } else { "peer" })?;
        let session = zenoh::open(config).wait().map_err(RosError::zenoh)?;
        let zid = session.zid().to_string();
        Ok(Context {
            inner: Arc::new(ContextInner { session, domain: options.domain, zid, next_id: AtomicU64::new(0) }),
        })
    }

    /// The ROS domain id.
    pub fn domain(&self) -> u32 {
        self.inner.domain
    }

    /// The Zenoh session id as tokens write it.
    pub fn zid(&self) -> &str {
        &self.inner.zid
    }

    /// The Zenoh session (for tools that need raw Zenoh: the benchmark's baseline).
    pub fn session(&self) -> &zenoh::Session {
        &self.inner.session
    }

    fn next_id(&self) -> u64 {
        self.inner.next_id.fetch_add(1, Ordering::Relaxed)
    }

    /// Creates a node `name` in `namespace` (`/` for the root) and announces it.
    pub fn node(&self, namespace: &str, name: &str) -> Result<Node> {
        wire::validate_node_name(name)?;
        let namespace = wire::normalize_namespace(namespace)?;
        let id = self.next_id();
        let key = wire::liveliness_token(&TokenParts {
            domain: self.inner.domain,
            zid: &self.inner.zid,
            node_id: id,
            entity_id: id,
            kind: EntityKind::Node,
            enclave: "/",
            namespace: &namespace,
            node: name,
            topic: None,
        });
        let token = self.inner.session.liveliness().declare_token(key).wait().map_err(RosError::zenoh)?;
        Ok(Node { context: self.clone(), namespace, name: name.to_string(), id, _token: token })
    }

    /// Every entity of the ROS graph in this domain that answers within `timeout`, from the
    /// liveliness tokens (what `ros2 node list` and `ros2 topic list` read under rmw_zenoh).
    pub fn graph(&self, timeout: Duration) -> Result<Vec<GraphEntity>> {
        let replies = self
            .inner
            .session
            .liveliness()
            .get(format!("{}/{}/**", wire::LIVELINESS_PREFIX, self.inner.domain))
            .timeout(timeout)
            .wait()
            .map_err(RosError::zenoh)?;
        let mut out = Vec::new();
        while let Ok(reply) = replies.recv() {
            if let Ok(sample) = reply.result()
                && let Some(entity) = wire::parse_liveliness_token(sample.key_expr().as_str())
            {
                out.push(entity);
            }
        }
        out.sort_by_key(|e| (e.node_fqn(), e.kind, e.topic.as_ref().map(|t| (t.0.clone(), t.1.clone())), e.entity_id));
        out.dedup();
        Ok(out)
    }

    /// Watches the graph's nodes come and go: every node's liveliness token in this domain,
    /// those alive now first (Zenoh's liveliness history), then each appearance and
    /// disappearance as the router reports it. A process that dies takes its session's tokens
    /// with it: the router drops them when the link closes (at once after a crash or SIGKILL,
    /// which closes the process's sockets) or when the session's lease runs out (a lost
    /// network), so this is how a fleet notices a robot's process is gone.
    pub fn watch_nodes(&self) -> Result<NodeWatch> {
        let events = Arc::new(Mutex::new(VecDeque::new()));
        let sink = events.clone();
        let subscriber = self
            .inner
            .session
            .liveliness()
            .declare_subscriber(format!("{}/{}/*/*/*/NN/**", wire::LIVELINESS_PREFIX, self.inner.domain))
            .history(true)
            .callback(move |token: Sample| {
                let Some(entity) = wire::parse_liveliness_token(token.key_expr().as_str()) else { return };
                let alive = token.kind() == zenoh::sample::SampleKind::Put;
                if let Ok(mut queue) = sink.lock() {
                    queue.push_back(NodeEvent { alive, node: entity, at: Instant::now() });
                }
            })
            .wait()
            .map_err(RosError::zenoh)?;
        Ok(NodeWatch { events, _subscriber: subscriber })
    }

    /// Closes the session: its tokens disappear from the graph at once.
    pub fn close(&self) -> Result<()> {
        self.inner.session.close().wait().map_err(RosError::zenoh)
    }
}

/// A node appearing in or leaving the graph (see [`Context::watch_nodes`]).
#[derive(Clone, Debug)]
pub struct NodeEvent {
    /// `true`: the node appeared (or was alive when the watch began); `false`: it is gone.
    pub alive: bool,
    /// The node's liveliness token, read.
    pub node: GraphEntity,
    /// When this process heard of it.
    pub at: Instant,
}

/// The node events a [`Context::watch_nodes`] has heard and nobody has taken yet.
pub struct NodeWatch {
    events: Arc<Mutex<VecDeque<NodeEvent>>>,
    _subscriber: Subscriber<()>,
}

impl std::fmt::Debug for NodeWatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NodeWatch").finish_non_exhaustive()
    }
}

impl NodeWatch {
    /// Every event heard since the last call, oldest first.
    pub fn drain(&self) -> Vec<NodeEvent> {
        self.events.lock().map(|mut q| q.drain(..).collect()).unwrap_or_default()
    }
}

/// A ROS 2 node.
pub struct Node {
    context: Context,
    namespace: String,
    name: String,
    id: u64,
    _token: LivelinessToken,
}

impl std::fmt::Debug for Node {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Node").field("name", &self.fqn()).field("id", &self.id).finish()
    }
}

impl Node {
    /// The node's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The fully qualified name (`/burger`).
    pub fn fqn(&self) -> String {
        if self.namespace == "/" { format!("/{}", self.name) } else { format!("{}/{}", self.namespace, self.name) }
    }

    /// The context it lives in.
    pub fn context(&self) -> &Context {
        &self.context
    }

    fn endpoint<M: Message>(&self, topic: &str, qos: Qos, kind: EntityKind) -> Result<Endpoint> {
        let topic = wire::resolve_topic(&self.namespace, &self.name, topic)?;
        let dds = M::dds_type_name();
        let token = wire::liveliness_token(&TokenParts {
            domain: self.context.inner.domain,
            zid: &self.context.inner.zid,
            node_id: self.id,
            entity_id: self.context.next_id(),
            kind,
            enclave: "/",
            namespace: &self.namespace,
            node: &self.name,
            topic: Some(TopicParts { name: &topic, type_name: &dds, type_hash: M::type_hash(), qos }),
        });
        let key = wire::data_key(self.context.inner.domain, &topic, &dds, M::type_hash());
        Ok(Endpoint { topic, key, token })
    }

    /// A publisher of `M` on `topic` (relative names go under the node's namespace).
    pub fn publisher<M: Message>(&self, topic: &str, qos: Qos) -> Result<Publisher<M>> {
        let Endpoint { topic, key, token } = self.endpoint::<M>(topic, qos, EntityKind::Publisher)?;
        let session = &self.context.inner.session;
        // rmw_zenoh drops under congestion except for reliable keep-all.
        let congestion = match (qos.reliability, qos.history) {
            (wire::Reliability::Reliable, History::KeepAll) => CongestionControl::Block,
            _ => CongestionControl::Drop,
        };
        let publisher =
            session.declare_publisher(key.clone()).congestion_control(congestion).wait().map_err(RosError::zenoh)?;
        let gid = wire::gid(&token);
        let liveliness = session.liveliness().declare_token(token).wait().map_err(RosError::zenoh)?;
        let latched = if qos.durability == Durability::TransientLocal {
            Some(LatchedCache::declare(session, &key, &self.context.inner.zid, qos.depth())?)
        } else {
            None
        };
        Ok(Publisher {
            publisher,
            _token: liveliness,
            gid,
            topic,
            sequence: AtomicI64::new(0),
            latched,
            _message: PhantomData,
        })
    }

    /// A subscription to `M` on `topic`, keeping the newest `qos` depth samples; payloads over
    /// [`DEFAULT_MAX_PAYLOAD`] are dropped.
    pub fn subscription<M: Message>(&self, topic: &str, qos: Qos) -> Result<Subscription<M>> {
        self.subscription_with_limit(topic, qos, DEFAULT_MAX_PAYLOAD)
    }

    /// A subscription that drops payloads over `max_payload` bytes.
    pub fn subscription_with_limit<M: Message>(
        &self,
        topic: &str,
        qos: Qos,
        max_payload: usize,
    ) -> Result<Subscription<M>> {
        let Endpoint { topic, key, token } = self.endpoint::<M>(topic, qos, EntityKind::Subscription)?;
        let session = &self.context.inner.session;
        let queue = Arc::new(Queue {
            items: Mutex::new(VecDeque::new()),
            ready: Condvar::new(),
            waiting: std::sync::atomic::AtomicUsize::new(0),
            depth: qos.depth(),
            newest: (qos.durability == Durability::TransientLocal).then(Mutex::default),
        });
        let counters = Arc::new(Counters::default());
        let handler = SampleHandler::<M> {
            queue: queue.clone(),
            counters: counters.clone(),
            topic: topic.clone(),
            max_payload,
            _message: PhantomData,
        };
        // The exact key, as rmw_zenoh subscribes: a wildcard over the hash would make Zenoh
        // match routes per sample (40 % of the throughput, measured in examples/wire_overhead).
        let live = handler.clone();
        let subscriber = session
            .declare_subscriber(key.clone())
            .callback(move |sample: Sample| live.handle(&sample))
            .wait()
            .map_err(RosError::zenoh)?;
        // A publisher of another version of the message (another type hash) never matches that
        // key; its liveliness token says it exists, so it is counted and logged once instead of
        // being silently unheard.
        let publishers = format!(
            "{}/{}/*/*/*/MP/*/*/*/{}/{}/*/*",
            wire::LIVELINESS_PREFIX,
            self.context.inner.domain,
            wire::mangle(&topic),
            M::dds_type_name()
        );
        let watch = handler.clone();
        let other_versions = session
            .liveliness()
            .declare_subscriber(publishers)
            .history(true)
            .callback(move |token: Sample| {
                if token.kind() != zenoh::sample::SampleKind::Put {
                    return;
                }
                if let Some(entity) = wire::parse_liveliness_token(token.key_expr().as_str())
                    && let Some((_, _, hash, _)) = &entity.topic
                    && hash != M::type_hash()
                {
                    let c = &watch.counters;
                    c.drop_sample(&c.wrong_type_hash, 1, &watch.topic, || {
                        format!(
                            "{} publishes {} with type hash {hash}, ours is {}: its samples cannot match",
                            entity.node_fqn(),
                            M::TYPE_NAME,
                            M::type_hash()
                        )
                    });
                }
            })
            .wait()
            .map_err(RosError::zenoh)?;
        let liveliness = session.liveliness().declare_token(token).wait().map_err(RosError::zenoh)?;
        let late_publishers = if qos.durability == Durability::TransientLocal {
            // What a late joiner gets from an rmw_zenoh (zenoh-ext advanced) publisher's cache:
            // a query on `<key>/@adv/**`, answered on the topic's own key; and, as zenoh-ext's
            // `detect_late_publishers` does, a query to every cache whose liveliness token
            // appears later (or was not yet known when the first query went out).
            let depth = qos.depth().min(u32::MAX as usize);
            query_history(session, format!("{key}/@adv/**?_max={depth}"), handler.clone())?;
            let watcher_session = session.clone();
            let watcher_handler = handler.clone();
            let watcher = session
                .liveliness()
                .declare_subscriber(format!("{key}/@adv/pub/**"))
                .history(true)
                .callback(move |token: Sample| {
                    if token.kind() == zenoh::sample::SampleKind::Put {
                        let selector = format!("{}?_max={depth}", token.key_expr().as_str());
                        if let Err(e) = query_history(&watcher_session, selector, watcher_handler.clone()) {
                            eprintln!("ros: could not query a late publisher's cache: {e}");
                        }
                    }
                })
                .wait()
                .map_err(RosError::zenoh)?;
            Some(watcher)
        } else {
            None
        };
        Ok(Subscription {
            queue,
            counters,
            topic,
            _subscriber: subscriber,
            _late_publishers: late_publishers,
            _other_versions: other_versions,
            _token: liveliness,
        })
    }
}

/// Asks publisher caches for their samples; the replies come on the topic's own key.
fn query_history<M: Message>(session: &zenoh::Session, selector: String, handler: SampleHandler<M>) -> Result<()> {
    session
        .get(selector)
        .target(QueryTarget::All)
        .consolidation(ConsolidationMode::None)
        .accept_replies(ReplyKeyExpr::Any)
        .callback(move |reply| {
            if let Ok(sample) = reply.result() {
                handler.handle(sample);
            }
        })
        .wait()
        .map_err(RosError::zenoh)
}

struct Endpoint {
    topic: String,
    key: String,
    token: String,
}

/// A transient-local publisher's cache, served to late joiners the way zenoh-ext's
/// `AdvancedPublisher` serves it (rmw_zenoh's publishers are advanced publishers): a queryable
/// and a liveliness token on `<key>/@adv/pub/<zid>/uhlc/_`, replies on the topic's own key.
/// Cached samples: payload and attachment, oldest first.
type CachedSamples = Arc<Mutex<VecDeque<(Vec<u8>, [u8; wire::ATTACHMENT_LEN])>>>;

struct LatchedCache {
    samples: CachedSamples,
    depth: usize,
    _queryable: Queryable<()>,
    _token: LivelinessToken,
}

impl LatchedCache {
    fn declare(session: &zenoh::Session, key: &str, zid: &str, depth: usize) -> Result<LatchedCache> {
        let samples: CachedSamples = Arc::default();
        let served = samples.clone();
        let topic_key = key.to_string();
        let cache_key = format!("{key}/@adv/pub/{zid}/uhlc/_");
        let queryable = session
            .declare_queryable(cache_key.clone())
            .callback(move |query| {
                let max = query.parameters().get("_max").and_then(|m| m.parse::<usize>().ok()).unwrap_or(usize::MAX);
                let cached: Vec<_> = match served.lock() {
                    Ok(cache) => cache.iter().rev().take(max).rev().cloned().collect(),
                    Err(_) => Vec::new(),
                };
                for (payload, attachment) in cached {
                    if let Err(e) = query.reply(topic_key.clone(), payload).attachment(attachment.to_vec()).wait() {
                        eprintln!("ros: {topic_key}: could not answer a late joiner: {e}");
                        break;
                    }
                }
            })
            .wait()
            .map_err(RosError::zenoh)?;
        let token = session.liveliness().declare_token(cache_key).wait().map_err(RosError::zenoh)?;
        Ok(LatchedCache { samples, depth, _queryable: queryable, _token: token })
    }

    fn keep(&self, payload: &[u8], attachment: [u8; wire::ATTACHMENT_LEN]) {
        if let Ok(mut cache) = self.samples.lock() {
            cache.push_back((payload.to_vec(), attachment));
            while cache.len() > self.depth {
                cache.pop_front();
            }
        }
    }
}

/// Publishes `M` on one topic.
pub struct Publisher<M> {
    publisher: zenoh::pubsub::Publisher<'static>,
    _token: LivelinessToken,
    gid: [u8; 16],
    topic: String,
    sequence: AtomicI64,
    latched: Option<LatchedCache>,
    _message: PhantomData<fn(M)>,
}

impl<M: Message> Publisher<M> {
    /// The fully qualified topic.
    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// The publisher's GID (what subscribers see as the source).
    pub fn gid(&self) -> [u8; 16] {
        self.gid
    }

    /// Publishes one message.
    pub fn publish(&self, message: &M) -> Result<()> {
        self.put(message.to_cdr())
    }

    /// Publishes an already encoded CDR payload of `M` (a recording's, a benchmark's).
    pub fn publish_payload(&self, payload: &[u8]) -> Result<()> {
        self.put(payload.to_vec())
    }

    fn put(&self, payload: Vec<u8>) -> Result<()> {
        let attachment = Attachment {
            sequence: self.sequence.fetch_add(1, Ordering::Relaxed) + 1,
            source_timestamp_ns: wire::system_time_ns(),
            gid: self.gid,
        }
        .encode();
        if let Some(cache) = &self.latched {
            cache.keep(&payload, attachment);
        }
        // The payload moves into Zenoh's buffer without a copy.
        self.publisher.put(payload).attachment(attachment.to_vec()).wait().map_err(RosError::zenoh)
    }

    /// How many messages it has published.
    pub fn published(&self) -> u64 {
        self.sequence.load(Ordering::Relaxed) as u64
    }
}

/// One received message with what its attachment said.
#[derive(Clone, Debug, PartialEq)]
pub struct Received<M> {
    /// The message.
    pub message: M,
    /// Sequence number, source timestamp and publisher GID.
    pub attachment: Attachment,
    /// When it arrived (ns since the Unix epoch, system clock).
    pub received_ns: i64,
}

struct Queue<M> {
    items: Mutex<VecDeque<Received<M>>>,
    ready: Condvar,
    /// Threads in `recv_timeout`: `Condvar::notify_all` is a futex syscall even with no waiter,
    /// which at 10⁵ samples/s was a tenth of the receive path.
    waiting: std::sync::atomic::AtomicUsize,
    depth: usize,
    /// The newest sequence number seen per publisher GID, for subscriptions that also ask
    /// caches for history (a sample may come both live and from a cache): `None` otherwise.
    newest: Option<Mutex<std::collections::HashMap<[u8; 16], i64>>>,
}

struct SampleHandler<M> {
    queue: Arc<Queue<M>>,
    counters: Arc<Counters>,
    topic: String,
    max_payload: usize,
    _message: PhantomData<fn(M)>,
}

impl<M> Clone for SampleHandler<M> {
    fn clone(&self) -> Self {
        SampleHandler {
            queue: self.queue.clone(),
            counters: self.counters.clone(),
            topic: self.topic.clone(),
            max_payload: self.max_payload,
            _message: PhantomData,
        }
    }
}

impl<M: Message> SampleHandler<M> {
    fn handle(&self, sample: &Sample) {
        let c = &self.counters;
        c.received.fetch_add(1, Ordering::Relaxed);
        let Some(attachment) = sample.attachment() else {
            c.drop_sample(&c.missing_attachment, 2, &self.topic, || "no attachment".to_string());
            return;
        };
        let attachment = match Attachment::decode(&attachment.to_bytes()) {
            Ok(a) => a,
            Err(e) => {
                c.drop_sample(&c.bad_attachment, 4, &self.topic, || e.to_string());
                return;
            }
        };
        let payload = sample.payload();
        if payload.len() > self.max_payload {
            let (len, max) = (payload.len(), self.max_payload);
            c.drop_sample(&c.oversized, 8, &self.topic, || format!("{len} bytes is over the {max}-byte limit"));
            return;
        }
        let message = match M::from_cdr(&payload.to_bytes()) {
            Ok(m) => m,
            Err(e) => {
                c.drop_sample(&c.malformed, 16, &self.topic, || e.to_string());
                return;
            }
        };
        if let Some(newest) = &self.queue.newest
            && let Ok(mut newest) = newest.lock()
        {
            let seen = newest.entry(attachment.gid).or_insert(i64::MIN);
            if attachment.sequence <= *seen {
                return; // already delivered (live and from the cache)
            }
            *seen = attachment.sequence;
        }
        let received = Received { message, attachment, received_ns: wire::system_time_ns() };
        let Ok(mut items) = self.queue.items.lock() else { return };
        items.push_back(received);
        c.delivered.fetch_add(1, Ordering::Relaxed);
        while items.len() > self.queue.depth {
            items.pop_front();
            c.overwritten.fetch_add(1, Ordering::Relaxed);
        }
        drop(items);
        if self.queue.waiting.load(Ordering::SeqCst) > 0 {
            self.queue.ready.notify_all();
        }
    }
}

/// Receives `M` from one topic.
pub struct Subscription<M> {
    queue: Arc<Queue<M>>,
    counters: Arc<Counters>,
    topic: String,
    _subscriber: Subscriber<()>,
    _late_publishers: Option<Subscriber<()>>,
    _other_versions: Subscriber<()>,
    _token: LivelinessToken,
}

impl<M: Message> Subscription<M> {
    /// The fully qualified topic.
    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// The oldest queued message, if any.
    pub fn try_recv(&self) -> Option<Received<M>> {
        self.queue.items.lock().ok()?.pop_front()
    }

    /// Every queued message, oldest first.
    pub fn drain(&self) -> Vec<Received<M>> {
        self.queue.items.lock().map(|mut q| q.drain(..).collect()).unwrap_or_default()
    }

    /// The newest queued message, dropping the older ones.
    pub fn latest(&self) -> Option<Received<M>> {
        self.drain().pop()
    }

    /// Waits up to `timeout` for a message.
    pub fn recv_timeout(&self, timeout: Duration) -> Option<Received<M>> {
        let deadline = Instant::now() + timeout;
        let mut items = self.queue.items.lock().ok()?;
        loop {
            if let Some(item) = items.pop_front() {
                return Some(item);
            }
            let left = deadline.checked_duration_since(Instant::now())?;
            // Registered while holding the lock, so a push after this sees the waiter.
            self.queue.waiting.fetch_add(1, Ordering::SeqCst);
            let woken = self.queue.ready.wait_timeout(items, left);
            self.queue.waiting.fetch_sub(1, Ordering::SeqCst);
            items = woken.ok()?.0;
        }
    }

    /// What arrived and what was dropped.
    pub fn stats(&self) -> SubscriptionStats {
        self.counters.snapshot()
    }
}

/// A Zenoh router, as `zenohd` runs it for rmw_zenoh: router mode, listening on `listen`
/// (loopback `tcp/localhost:7447` by default), multicast scouting off.
pub struct Router {
    session: zenoh::Session,
}

impl Router {
    /// Starts a router. With a config file, the file decides everything it sets.
    pub fn start(listen: &[String], config_file: Option<&Path>) -> Result<Router> {
        let options = ContextOptions {
            domain: 0,
            connect: Vec::new(),
            listen: listen.to_vec(),
            config_file: config_file.map(Path::to_path_buf),
            client: false,
        };
        let config = session_config(&options, "router")?;
        let session = zenoh::open(config).wait().map_err(RosError::zenoh)?;
        Ok(Router { session })
    }

    /// The router's Zenoh id.
    pub fn zid(&self) -> String {
        self.session.zid().to_string()
    }

    /// Stops it.
    pub fn close(self) -> Result<()> {
        self.session.close().wait().map_err(RosError::zenoh)
    }
}
