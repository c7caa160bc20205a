//! How `rmw_zenoh_cpp` lays ROS 2 onto Zenoh, byte for byte: names, data key expressions,
//! liveliness tokens (the ROS graph), QoS strings, publisher GIDs and the sample attachment.
//!
//! Everything here follows rmw_zenoh's own source for the zenoh 1.x releases (Jazzy 0.2.x and
//! Rolling): `liveliness_utils.cpp` for tokens, QoS strings and GIDs, `attachment_helpers.cpp`
//! for the attachment, `rmw_publisher_data.cpp` and `rmw_subscription_data.cpp` for the
//! options. Where REP or design documents say otherwise (the design doc still shows the
//! pre-0.2.3 durability default), the source wins.
//!
//! ```
//! use ferrobot_ros::wire::{self, EntityKind, Qos};
//! let token = wire::liveliness_token(&wire::TokenParts {
//!     domain: 0,
//!     zid: "8b20917502ee955ac4476e0266340d5c",
//!     node_id: 0,
//!     entity_id: 10,
//!     kind: EntityKind::Publisher,
//!     enclave: "/",
//!     namespace: "/",
//!     node: "talker",
//!     topic: Some(wire::TopicParts {
//!         name: "/chatter",
//!         type_name: "std_msgs::msg::dds_::String_",
//!         type_hash: "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
//!         qos: Qos::reliable(7),
//!     }),
//! });
//! assert_eq!(
//!     token,
//!     "@ros2_lv/0/8b20917502ee955ac4476e0266340d5c/0/10/MP/%/%/talker/%chatter/\
//!      std_msgs::msg::dds_::String_/RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18/::,7:,:,:,,"
//! );
//! ```

use std::fmt;

use crate::error::{Result, RosError};

/// The prefix of every ROS 2 liveliness token.
pub const LIVELINESS_PREFIX: &str = "@ros2_lv";

/// Where rmw_zenoh expects its router.
pub const DEFAULT_ROUTER_ENDPOINT: &str = "tcp/localhost:7447";

/// What a liveliness token announces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum EntityKind {
    /// A node (`NN`).
    Node,
    /// A publisher (`MP`).
    Publisher,
    /// A subscription (`MS`).
    Subscription,
    /// A service server (`SS`).
    ServiceServer,
    /// A service client (`SC`).
    ServiceClient,
}

impl EntityKind {
    /// The two letters in the token.
    pub fn code(self) -> &'static str {
        match self {
            EntityKind::Node => "NN",
            EntityKind::Publisher => "MP",
            EntityKind::Subscription => "MS",
            EntityKind::ServiceServer => "SS",
            EntityKind::ServiceClient => "SC",
        }
    }

    fn from_code(code: &str) -> Option<EntityKind> {
        Some(match code {
            "NN" => EntityKind::Node,
            "MP" => EntityKind::Publisher,
            "MS" => EntityKind::Subscription,
            "SS" => EntityKind::ServiceServer,
            "SC" => EntityKind::ServiceClient,
            _ => return None,
        })
    }
}

/// Delivery guarantee.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Reliability {
    /// Every sample, in order, while the link holds (TCP).
    Reliable,
    /// Newest wins; a sample may be lost (sensor data).
    BestEffort,
}

/// Whether late joiners get what was published before they came.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Durability {
    /// Only samples published after the subscription exists.
    Volatile,
    /// The publisher keeps its last `depth` samples for late joiners ("latched": maps, `tf_static`).
    TransientLocal,
}

/// How many samples a queue keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum History {
    /// The newest `n`.
    KeepLast(usize),
    /// All of them.
    KeepAll,
}

/// A ROS 2 QoS profile: what rmw_zenoh maps onto Zenoh and writes into the liveliness token.
/// Deadline, lifespan and liveliness are rmw_zenoh's defaults (infinite, automatic).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Qos {
    /// Reliable or best effort.
    pub reliability: Reliability,
    /// Volatile or transient local.
    pub durability: Durability,
    /// Queue depth.
    pub history: History,
}

/// rmw_zenoh's default depth (`QoS::QoS()` in `qos.cpp`): a field equal to it is written empty.
const DEFAULT_DEPTH: usize = 42;

impl Qos {
    /// Reliable, volatile, keep the last `depth` (rclcpp's default with depth 10).
    pub const fn reliable(depth: usize) -> Qos {
        Qos { reliability: Reliability::Reliable, durability: Durability::Volatile, history: History::KeepLast(depth) }
    }

    /// Best effort, volatile, keep the last 5: rclcpp's `SensorDataQoS`.
    pub const fn sensor_data() -> Qos {
        Qos { reliability: Reliability::BestEffort, durability: Durability::Volatile, history: History::KeepLast(5) }
    }

    /// Reliable, transient local, keep the last `depth`: a latched topic (`map`, `tf_static`).
    pub const fn latched(depth: usize) -> Qos {
        Qos {
            reliability: Reliability::Reliable,
            durability: Durability::TransientLocal,
            history: History::KeepLast(depth),
        }
    }

    /// The queue depth (`KeepAll` counts as unbounded).
    pub fn depth(&self) -> usize {
        match self.history {
            History::KeepLast(n) => n.max(1),
            History::KeepAll => usize::MAX,
        }
    }

    /// The QoS part of a liveliness token (`qos_to_keyexpr`): `rel:dur:hist,depth:deadline:
    /// lifespan:liveliness`, each value written only where it differs from rmw_zenoh's
    /// default (reliable, volatile, keep last 42, infinite durations, automatic liveliness).
    pub fn token_string(&self) -> String {
        let reliability = match self.reliability {
            Reliability::Reliable => "",
            Reliability::BestEffort => "2",
        };
        let durability = match self.durability {
            Durability::Volatile => "",
            Durability::TransientLocal => "1",
        };
        let (history, depth) = match self.history {
            History::KeepLast(n) if n == DEFAULT_DEPTH || n == 0 => ("", String::new()),
            History::KeepLast(n) => ("", n.to_string()),
            History::KeepAll => ("2", String::new()),
        };
        format!("{reliability}:{durability}:{history},{depth}:,:,:,,")
    }

    /// Reads the QoS part of someone's token; `None` when it is not rmw_zenoh's format.
    pub fn parse_token_string(text: &str) -> Option<Qos> {
        let parts: Vec<&str> = text.split(':').collect();
        if parts.len() < 6 {
            return None;
        }
        let reliability = match parts[0] {
            "" | "1" | "0" | "4" => Reliability::Reliable,
            "2" => Reliability::BestEffort,
            _ => return None,
        };
        let durability = match parts[1] {
            "" | "2" | "0" | "4" => Durability::Volatile,
            "1" => Durability::TransientLocal,
            _ => return None,
        };
        let (kind, depth) = parts[2].split_once(',')?;
        let depth = if depth.is_empty() { DEFAULT_DEPTH } else { depth.parse().ok()? };
        let history = match kind {
            "" | "1" | "0" => History::KeepLast(depth),
            "2" => History::KeepAll,
            _ => return None,
        };
        Some(Qos { reliability, durability, history })
    }
}

/// `/` → `%` in a token's name fields (rmw_zenoh's `mangle_name`): the root namespace is `%`.
pub fn mangle(name: &str) -> String {
    name.replace('/', "%")
}

/// `%` → `/`, the inverse of [`mangle`].
pub fn demangle(name: &str) -> String {
    name.replace('%', "/")
}

fn invalid(name: &str, reason: impl Into<String>) -> RosError {
    RosError::InvalidName { name: name.to_string(), reason: reason.into() }
}

fn check_tokens(name: &str, tokens: &str) -> Result<()> {
    for token in tokens.split('/') {
        if token.is_empty() {
            return Err(invalid(name, "it has an empty part (`//` or a trailing `/`)"));
        }
        let first = token.as_bytes()[0];
        if first.is_ascii_digit() {
            return Err(invalid(name, format!("part `{token}` starts with a digit")));
        }
        if let Some(bad) = token.chars().find(|c| !(c.is_ascii_alphanumeric() || *c == '_')) {
            return Err(invalid(name, format!("`{bad}` is not allowed (letters, digits and `_` only)")));
        }
        if token.contains("__") {
            return Err(invalid(name, "`__` is reserved"));
        }
    }
    Ok(())
}

/// Checks a node name (one token: letters, digits, `_`, not starting with a digit).
pub fn validate_node_name(name: &str) -> Result<()> {
    if name.is_empty() {
        return Err(invalid(name, "a node name cannot be empty"));
    }
    if name.contains('/') {
        return Err(invalid(name, "a node name has no `/` (put the path in the namespace)"));
    }
    check_tokens(name, name)
}

/// A namespace as ROS 2 writes it: `/` or `/a/b` (a missing leading `/` is added).
pub fn normalize_namespace(namespace: &str) -> Result<String> {
    let trimmed = namespace.trim_end_matches('/');
    if trimmed.is_empty() {
        return Ok("/".to_string());
    }
    let absolute = if trimmed.starts_with('/') { trimmed.to_string() } else { format!("/{trimmed}") };
    check_tokens(namespace, &absolute[1..])?;
    Ok(absolute)
}

/// The fully qualified name of `topic` for a node `node` in `namespace`: absolute names stay,
/// relative ones go under the namespace, `~/x` under the node.
pub fn resolve_topic(namespace: &str, node: &str, topic: &str) -> Result<String> {
    let namespace = normalize_namespace(namespace)?;
    let base = if namespace == "/" { String::new() } else { namespace };
    let full = if let Some(private) = topic.strip_prefix("~/") {
        format!("{base}/{node}/{private}")
    } else if topic.starts_with('/') {
        topic.to_string()
    } else {
        format!("{base}/{topic}")
    };
    if full.len() < 2 {
        return Err(invalid(topic, "a topic needs a name"));
    }
    check_tokens(topic, &full[1..])?;
    Ok(full)
}

/// The key expression a topic's samples travel on: `<domain>/<topic without its leading
/// slash>/<DDS type name>/<type hash>` (inner slashes kept; `TopicInfo::TopicInfo`).
pub fn data_key(domain: u32, topic: &str, dds_type_name: &str, type_hash: &str) -> String {
    let topic = topic.strip_prefix('/').unwrap_or(topic);
    let topic = topic.strip_suffix('/').unwrap_or(topic);
    format!("{domain}/{topic}/{dds_type_name}/{type_hash}")
}

/// The topic half of a publisher's or subscription's token.
#[derive(Clone, Copy, Debug)]
pub struct TopicParts<'a> {
    /// Fully qualified topic name (`/burger/scan`).
    pub name: &'a str,
    /// DDS type name (`sensor_msgs::msg::dds_::LaserScan_`).
    pub type_name: &'a str,
    /// `RIHS01_…`.
    pub type_hash: &'a str,
    /// Its QoS.
    pub qos: Qos,
}

/// Everything a liveliness token says.
#[derive(Clone, Copy, Debug)]
pub struct TokenParts<'a> {
    /// ROS domain id.
    pub domain: u32,
    /// The Zenoh session id as Zenoh prints it (lowercase hex, no leading zeros).
    pub zid: &'a str,
    /// The node's entity id.
    pub node_id: u64,
    /// This entity's id (a node's equals its `node_id`).
    pub entity_id: u64,
    /// What it is.
    pub kind: EntityKind,
    /// Security enclave (`/` by default).
    pub enclave: &'a str,
    /// Node namespace (`/` for the root).
    pub namespace: &'a str,
    /// Node name.
    pub node: &'a str,
    /// The topic, for publishers and subscriptions.
    pub topic: Option<TopicParts<'a>>,
}

/// The liveliness token's key expression (`Entity::Entity`, `liveliness_utils.cpp`).
pub fn liveliness_token(parts: &TokenParts<'_>) -> String {
    let mut key = format!(
        "{LIVELINESS_PREFIX}/{}/{}/{}/{}/{}/{}/{}/{}",
        parts.domain,
        parts.zid,
        parts.node_id,
        parts.entity_id,
        parts.kind.code(),
        mangle(parts.enclave),
        mangle(parts.namespace),
        mangle(parts.node)
    );
    if let Some(topic) = &parts.topic {
        key.push('/');
        key.push_str(&mangle(topic.name));
        key.push('/');
        key.push_str(&mangle(topic.type_name));
        key.push('/');
        key.push_str(&mangle(topic.type_hash));
        key.push('/');
        key.push_str(&topic.qos.token_string());
    }
    key
}

/// The 16-byte GID of the entity with this liveliness token: XXH3-128 (seed 0) of the token's
/// text, low 64 bits then high 64 bits, each little endian.
pub fn gid(liveliness_token: &str) -> [u8; 16] {
    xxhash_rust::xxh3::xxh3_128(liveliness_token.as_bytes()).to_le_bytes()
}

/// One entity of the ROS graph, read back from someone's liveliness token.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GraphEntity {
    /// ROS domain id.
    pub domain: u32,
    /// Zenoh session id.
    pub zid: String,
    /// Node id.
    pub node_id: u64,
    /// Entity id.
    pub entity_id: u64,
    /// What it is.
    pub kind: EntityKind,
    /// Enclave.
    pub enclave: String,
    /// Namespace (`/` for the root).
    pub namespace: String,
    /// Node name.
    pub node: String,
    /// Topic name, DDS type name, type hash and QoS, for publishers and subscriptions.
    pub topic: Option<(String, String, String, Option<Qos>)>,
}

impl GraphEntity {
    /// The node's fully qualified name (`/burger`, `/ns/node`).
    pub fn node_fqn(&self) -> String {
        if self.namespace == "/" { format!("/{}", self.node) } else { format!("{}/{}", self.namespace, self.node) }
    }

    /// The ROS type name (`sensor_msgs/msg/LaserScan`) from the DDS one.
    pub fn ros_type_name(&self) -> Option<String> {
        self.topic.as_ref().map(|(_, dds, _, _)| ros_type_name(dds))
    }
}

/// `sensor_msgs::msg::dds_::LaserScan_` → `sensor_msgs/msg/LaserScan`.
pub fn ros_type_name(dds_type_name: &str) -> String {
    let without = dds_type_name.replace("::dds_::", "::");
    without.strip_suffix('_').unwrap_or(&without).replace("::", "/")
}

/// Reads a liveliness token; `None` for tokens that are not rmw_zenoh's (other Zenoh users
/// share the router) or are malformed.
pub fn parse_liveliness_token(key: &str) -> Option<GraphEntity> {
    let parts: Vec<&str> = key.split('/').collect();
    if parts.len() < 9 || parts[0] != LIVELINESS_PREFIX || parts.iter().any(|p| p.is_empty()) {
        return None;
    }
    let kind = EntityKind::from_code(parts[5])?;
    let topic = if kind == EntityKind::Node {
        None
    } else {
        if parts.len() < 13 {
            return None;
        }
        Some((demangle(parts[9]), demangle(parts[10]), demangle(parts[11]), Qos::parse_token_string(parts[12])))
    };
    Some(GraphEntity {
        domain: parts[1].parse().ok()?,
        zid: parts[2].to_string(),
        node_id: parts[3].parse().ok()?,
        entity_id: parts[4].parse().ok()?,
        kind,
        enclave: demangle(parts[6]),
        namespace: demangle(parts[7]),
        node: demangle(parts[8]),
        topic,
    })
}

/// What rmw_zenoh attaches to every sample: 33 bytes (zenoh-ext serialization of an `i64`
/// sequence number, an `i64` source timestamp and the 16-byte GID with its LEB128 length
/// prefix `0x10`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Attachment {
    /// Per-publisher sequence number, from 1.
    pub sequence: i64,
    /// When the sample was published (ns since the Unix epoch, system clock).
    pub source_timestamp_ns: i64,
    /// The publisher's GID.
    pub gid: [u8; 16],
}

/// The attachment's length in bytes.
pub const ATTACHMENT_LEN: usize = 33;

impl Attachment {
    /// The 33 bytes on the wire.
    pub fn encode(&self) -> [u8; ATTACHMENT_LEN] {
        let mut out = [0u8; ATTACHMENT_LEN];
        out[..8].copy_from_slice(&self.sequence.to_le_bytes());
        out[8..16].copy_from_slice(&self.source_timestamp_ns.to_le_bytes());
        out[16] = 16;
        out[17..].copy_from_slice(&self.gid);
        out
    }

    /// Reads an attachment; anything but the 33-byte form is an error (never a panic).
    pub fn decode(bytes: &[u8]) -> Result<Attachment> {
        if bytes.len() != ATTACHMENT_LEN || bytes[16] != 16 {
            return Err(RosError::Malformed {
                reason: format!(
                    "an attachment is {} bytes{}, expected 33 with a 16-byte GID",
                    bytes.len(),
                    if bytes.len() > 16 && bytes[16] != 16 { " with a wrong GID length" } else { "" }
                ),
            });
        }
        let mut sequence = [0u8; 8];
        sequence.copy_from_slice(&bytes[..8]);
        let mut timestamp = [0u8; 8];
        timestamp.copy_from_slice(&bytes[8..16]);
        let mut gid = [0u8; 16];
        gid.copy_from_slice(&bytes[17..]);
        Ok(Attachment {
            sequence: i64::from_le_bytes(sequence),
            source_timestamp_ns: i64::from_le_bytes(timestamp),
            gid,
        })
    }
}

impl fmt::Display for EntityKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.code())
    }
}

/// Nanoseconds since the Unix epoch on the system clock (what rmw_zenoh stamps samples with).
pub fn system_time_ns() -> i64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as i64).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn qos_strings_are_rmw_zenohs() {
        assert_eq!(Qos::reliable(10).token_string(), "::,10:,:,:,,");
        assert_eq!(Qos::sensor_data().token_string(), "2::,5:,:,:,,");
        assert_eq!(Qos::latched(1).token_string(), ":1:,1:,:,:,,");
        assert_eq!(Qos::reliable(42).token_string(), "::,:,:,:,,");
        let keep_all = Qos { history: History::KeepAll, ..Qos::reliable(1) };
        assert_eq!(keep_all.token_string(), "::2,:,:,:,,");
        for qos in [Qos::reliable(10), Qos::sensor_data(), Qos::latched(1), keep_all] {
            assert_eq!(Qos::parse_token_string(&qos.token_string()), Some(qos));
        }
    }

    #[test]
    fn gid_is_xxh3_128_of_the_token_low_half_first() {
        // The spec's worked example, computed with Python's `xxhash` package.
        let token = "@ros2_lv/0/8b20917502ee955ac4476e0266340d5c/0/10/MP/%/%/talker/%chatter/std_msgs::msg::dds_::String_/RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18/::,7:,:,:,,";
        assert_eq!(
            gid(token),
            [0xeb, 0x85, 0xfa, 0x88, 0x3b, 0x78, 0x46, 0xdc, 0x44, 0x8a, 0x45, 0x01, 0x89, 0x0a, 0xd0, 0x62]
        );
    }

    #[test]
    fn attachment_is_33_bytes_and_round_trips() {
        let gid: [u8; 16] = std::array::from_fn(|i| i as u8);
        let a = Attachment { sequence: 1, source_timestamp_ns: 1_700_000_000_123_456_789, gid };
        let bytes = a.encode();
        let expected = [
            0x01, 0, 0, 0, 0, 0, 0, 0, 0x15, 0xcd, 0x85, 0x3d, 0xfe, 0x9c, 0x97, 0x17, 0x10, 0, 1, 2, 3, 4, 5, 6, 7, 8,
            9, 10, 11, 12, 13, 14, 15,
        ];
        assert_eq!(bytes, expected);
        assert_eq!(Attachment::decode(&bytes).unwrap(), a);
        assert!(Attachment::decode(&bytes[..32]).is_err());
        let mut wrong = bytes;
        wrong[16] = 15;
        assert!(Attachment::decode(&wrong).is_err());
    }

    #[test]
    fn names_resolve_as_rcl_does() {
        assert_eq!(resolve_topic("/", "burger", "scan").unwrap(), "/scan");
        assert_eq!(resolve_topic("/burger", "burger", "scan").unwrap(), "/burger/scan");
        assert_eq!(resolve_topic("burger", "n", "/map").unwrap(), "/map");
        assert_eq!(resolve_topic("/a/b", "n", "~/state").unwrap(), "/a/b/n/state");
        assert_eq!(
            resolve_topic("/", "n", "cmd vel").unwrap_err().to_string(),
            "invalid ROS 2 name `cmd vel`: ` ` is not allowed (letters, digits and `_` only)"
        );
        assert_eq!(
            validate_node_name("2bot").unwrap_err().to_string(),
            "invalid ROS 2 name `2bot`: part `2bot` starts with a digit"
        );
        assert_eq!(
            data_key(0, "/burger/odom", "nav_msgs::msg::dds_::Odometry_", "RIHS01_x"),
            "0/burger/odom/nav_msgs::msg::dds_::Odometry_/RIHS01_x"
        );
    }

    #[test]
    fn tokens_parse_back() {
        let key = "@ros2_lv/0/aac3178e146ba6f1fc6e6a4085e77f21/0/7/MS/%/%robot1/nav/%robot1%odom/nav_msgs::msg::dds_::Odometry_/RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0/2::,5:,:,:,,";
        let entity = parse_liveliness_token(key).unwrap();
        assert_eq!(entity.kind, EntityKind::Subscription);
        assert_eq!(entity.node_fqn(), "/robot1/nav");
        assert_eq!(entity.ros_type_name().as_deref(), Some("nav_msgs/msg/Odometry"));
        let (topic, _, _, qos) = entity.topic.unwrap();
        assert_eq!(topic, "/robot1/odom");
        assert_eq!(qos, Some(Qos::sensor_data()));
        assert!(parse_liveliness_token("@ros2_lv/0/x/0/0/NN/%/%").is_none());
        assert!(parse_liveliness_token("@other/0/x/0/0/NN/%/%/n").is_none());
    }
}
