//! `ferrobot bench ros` (= `ferrobot ros bench`): the ROS 2 wire under a fleet's load, and our
//! overhead over raw Zenoh.
//!
//! 1. Fleet: N robots, each its own Zenoh session (as separate processes would be), publish
//!    360-beam scans at 10 Hz (best effort, as TurtleBot3 does), odometry at 50 Hz and tf at
//!    50 Hz (reliable) through a loopback router; one subscriber session takes all of it.
//!    Reported: published, delivered, lost per topic kind, and publish-to-receive latency
//!    percentiles from the attachment's source timestamp.
//! 2. Throughput: one publisher → one subscriber of `geometry_msgs/Twist` (reliable, keep all:
//!    Zenoh's blocking congestion control, so nothing is dropped), against raw Zenoh put and
//!    subscribe of the same bytes between the same two sessions, in the same run.
//! 3. Zenoh's own loopback round trip (raw put, echoed), the floor under every latency.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use clap::Args;
use ferrobot_ros::msgs::geometry_msgs::{
    Pose, PoseWithCovariance, Quaternion, Transform, TransformStamped, Twist, Vector3,
};
use ferrobot_ros::msgs::nav_msgs::Odometry;
use ferrobot_ros::msgs::sensor_msgs::LaserScan;
use ferrobot_ros::msgs::std_msgs::Header;
use ferrobot_ros::msgs::tf2_msgs::TfMessage;
use ferrobot_ros::wire::{History, Qos};
use ferrobot_ros::{Context, ContextOptions, Message, Router};
use serde::Serialize;
use zenoh::Wait;

use crate::output::{MachineInfo, emit};

/// Flags of `ferrobot bench ros`.
#[derive(Args, Debug)]
pub struct RosBenchArgs {
    /// Robots in the fleet part.
    #[arg(long, default_value_t = 10)]
    robots: usize,
    /// Seconds the fleet publishes.
    #[arg(long, default_value_t = 5.0)]
    seconds: f64,
    /// LiDAR beams per scan.
    #[arg(long, default_value_t = 360)]
    beams: usize,
    /// Twist messages in the throughput part.
    #[arg(long, default_value_t = 200_000)]
    messages: usize,
    /// Timed rounds of the throughput part (the median rate is reported).
    #[arg(long, default_value_t = 3)]
    rounds: usize,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize, Default, Clone)]
struct TopicFigures {
    published: u64,
    delivered: u64,
    lost: u64,
    latency_ms_p50: f64,
    latency_ms_p99: f64,
    latency_ms_max: f64,
}

#[derive(Serialize)]
struct FleetFigures {
    robots: usize,
    seconds: f64,
    beams: usize,
    scan: TopicFigures,
    odom: TopicFigures,
    tf: TopicFigures,
    /// Lost on the reliable topics (odom, tf) — the figure that must be 0.
    lost_reliable: u64,
    /// All topics together.
    latency_ms_p50: f64,
    latency_ms_p99: f64,
    dropped_by_subscriptions: u64,
}

#[derive(Serialize)]
struct ThroughputFigures {
    messages: usize,
    rounds: usize,
    payload_bytes: usize,
    ours_msgs_per_s: f64,
    raw_zenoh_msgs_per_s: f64,
    /// Raw Zenoh put with rmw_zenoh's 33-byte attachment on every sample (what any
    /// rmw_zenoh-compatible peer must send), same subscriber.
    raw_zenoh_with_attachment_msgs_per_s: f64,
    /// raw rate / our rate: how much slower the ROS 2 layer is than bare Zenoh.
    overhead_ratio: f64,
    /// raw-with-attachment rate / our rate: the cost of our layer beyond the wire format.
    overhead_ratio_vs_attachment: f64,
}

#[derive(Serialize)]
struct RosBenchReport {
    fleet: FleetFigures,
    throughput: ThroughputFigures,
    zenoh_loopback_rtt_ms_p50: f64,
    machine: MachineInfo,
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

fn free_endpoint() -> anyhow::Result<String> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")?.local_addr()?.port();
    Ok(format!("tcp/127.0.0.1:{port}"))
}

/// Runs the benchmark.
pub fn run(args: RosBenchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.robots >= 1, "--robots must be at least 1");
    anyhow::ensure!(args.seconds.is_finite() && args.seconds > 0.0, "--seconds must be positive");
    anyhow::ensure!(args.messages >= 1 && args.rounds >= 1, "--messages and --rounds must be at least 1");
    let endpoint = free_endpoint()?;
    let _router = Router::start(std::slice::from_ref(&endpoint), None).context("starting the loopback router")?;
    let options = ContextOptions { domain: 0, connect: vec![endpoint], ..ContextOptions::default() };
    eprintln!("bench ros: fleet of {} robots for {} s …", args.robots, args.seconds);
    let fleet = fleet(&options, &args)?;
    eprintln!("bench ros: throughput, {} Twists × {} rounds …", args.messages, args.rounds);
    let throughput = throughput(&options, args.messages, args.rounds)?;
    let rtt = loopback_rtt(&options, 2000)?;
    let report = RosBenchReport { fleet, throughput, zenoh_loopback_rtt_ms_p50: rtt, machine: MachineInfo::read() };
    emit(args.json, &report)
}

fn figures(published: u64, delivered: u64, mut latencies: Vec<f64>) -> TopicFigures {
    latencies.sort_by(f64::total_cmp);
    TopicFigures {
        published,
        delivered,
        lost: published.saturating_sub(delivered),
        latency_ms_p50: percentile(&latencies, 0.5),
        latency_ms_p99: percentile(&latencies, 0.99),
        latency_ms_max: latencies.last().copied().unwrap_or(f64::NAN),
    }
}

fn fleet(options: &ContextOptions, args: &RosBenchArgs) -> anyhow::Result<FleetFigures> {
    let server = Context::open(options)?;
    let listener = server.node("/", "fleet_listener")?;
    // Deep queues: the listener drains every few ms, and nothing should be overwritten.
    let deep = |qos: Qos| Qos { history: History::KeepLast(100_000), ..qos };
    let mut robots = Vec::new();
    let mut subs = Vec::new();
    for i in 0..args.robots {
        let context = Context::open(options)?;
        let name = format!("robot_{i}");
        let node = context.node("/", &name)?;
        let ns = format!("/{name}");
        let scan = node.publisher::<LaserScan>(&format!("{ns}/scan"), Qos::sensor_data())?;
        let odom = node.publisher::<Odometry>(&format!("{ns}/odom"), Qos::reliable(10))?;
        let tf = node.publisher::<TfMessage>(&format!("{ns}/tf"), Qos::reliable(100))?;
        subs.push((
            listener.subscription::<LaserScan>(&format!("{ns}/scan"), deep(Qos::sensor_data()))?,
            listener.subscription::<Odometry>(&format!("{ns}/odom"), deep(Qos::reliable(10)))?,
            listener.subscription::<TfMessage>(&format!("{ns}/tf"), deep(Qos::reliable(100)))?,
        ));
        robots.push((context, node, scan, odom, tf, name));
    }
    // Discovery: wait until every robot's odometry reaches the listener.
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        for (_, _, _, odom, _, _) in &robots {
            odom.publish(&Odometry::default())?;
        }
        std::thread::sleep(Duration::from_millis(20));
        if subs.iter().all(|(_, o, _)| o.stats().delivered > 0) {
            break;
        }
        anyhow::ensure!(Instant::now() < deadline, "the fleet's topics were not matched within 10 s");
    }
    std::thread::sleep(Duration::from_millis(200));
    for (s, o, t) in &subs {
        s.drain();
        o.drain();
        t.drain();
    }
    let base: Vec<(u64, u64, u64)> =
        robots.iter().map(|(_, _, s, o, t, _)| (s.published(), o.published(), t.published())).collect();
    let base_delivered: Vec<(u64, u64, u64)> =
        subs.iter().map(|(s, o, t)| (s.stats().delivered, o.stats().delivered, t.stats().delivered)).collect();

    let ranges: Vec<f32> = (0..args.beams).map(|k| 1.0 + (k % 7) as f32 * 0.25).collect();
    let ticks = (args.seconds * 50.0).round() as u64;
    let start = Instant::now();
    let mut latencies: [Vec<f64>; 3] = Default::default();
    let collect = |latencies: &mut [Vec<f64>; 3]| {
        for (s, o, t) in &subs {
            for r in s.drain() {
                latencies[0].push((r.received_ns - r.attachment.source_timestamp_ns) as f64 * 1e-6);
            }
            for r in o.drain() {
                latencies[1].push((r.received_ns - r.attachment.source_timestamp_ns) as f64 * 1e-6);
            }
            for r in t.drain() {
                latencies[2].push((r.received_ns - r.attachment.source_timestamp_ns) as f64 * 1e-6);
            }
        }
    };
    for tick in 0..ticks {
        let t = tick as f64 / 50.0;
        for (k, (_, _, scan, odom, tf, name)) in robots.iter().enumerate() {
            let pose = Pose {
                position: ferrobot_ros::msgs::geometry_msgs::Point { x: t, y: k as f64, z: 0.0 },
                orientation: Quaternion::from_yaw(t),
            };
            odom.publish(&Odometry {
                header: Header::at(t, &format!("{name}/odom")),
                child_frame_id: format!("{name}/base_link"),
                pose: PoseWithCovariance { pose: pose.clone(), covariance: [0.0; 36] },
                ..Odometry::default()
            })?;
            tf.publish(&TfMessage {
                transforms: vec![TransformStamped {
                    header: Header::at(t, &format!("{name}/odom")),
                    child_frame_id: format!("{name}/base_link"),
                    transform: Transform {
                        translation: Vector3 { x: pose.position.x, y: pose.position.y, z: 0.0 },
                        rotation: pose.orientation,
                    },
                }],
            })?;
            if tick % 5 == 0 {
                scan.publish(&LaserScan {
                    header: Header::at(t, &format!("{name}/base_scan")),
                    angle_min: 0.0,
                    angle_max: std::f32::consts::TAU,
                    angle_increment: std::f32::consts::TAU / args.beams as f32,
                    scan_time: 0.1,
                    range_min: 0.12,
                    range_max: 3.5,
                    ranges: ranges.clone(),
                    ..LaserScan::default()
                })?;
            }
        }
        collect(&mut latencies);
        let due = start + Duration::from_secs_f64((tick + 1) as f64 / 50.0);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    // Let the last samples land.
    std::thread::sleep(Duration::from_millis(500));
    collect(&mut latencies);
    let mut published = [0u64; 3];
    let mut delivered = [0u64; 3];
    let mut dropped = 0;
    for (i, (_, _, s, o, t, _)) in robots.iter().enumerate() {
        published[0] += s.published() - base[i].0;
        published[1] += o.published() - base[i].1;
        published[2] += t.published() - base[i].2;
    }
    for (i, (s, o, t)) in subs.iter().enumerate() {
        delivered[0] += s.stats().delivered - base_delivered[i].0;
        delivered[1] += o.stats().delivered - base_delivered[i].1;
        delivered[2] += t.stats().delivered - base_delivered[i].2;
        dropped += s.stats().dropped() + o.stats().dropped() + t.stats().dropped();
    }
    let mut all: Vec<f64> = latencies.iter().flatten().copied().collect();
    all.sort_by(f64::total_cmp);
    let [scan_l, odom_l, tf_l] = latencies;
    let scan = figures(published[0], delivered[0], scan_l);
    let odom = figures(published[1], delivered[1], odom_l);
    let tf = figures(published[2], delivered[2], tf_l);
    Ok(FleetFigures {
        robots: args.robots,
        seconds: args.seconds,
        beams: args.beams,
        lost_reliable: odom.lost + tf.lost,
        scan,
        odom,
        tf,
        latency_ms_p50: percentile(&all, 0.5),
        latency_ms_p99: percentile(&all, 0.99),
        dropped_by_subscriptions: dropped,
    })
}

fn throughput(options: &ContextOptions, messages: usize, rounds: usize) -> anyhow::Result<ThroughputFigures> {
    let a = Context::open(options)?;
    let b = Context::open(options)?;
    let talker = a.node("/", "talker")?;
    let listener = b.node("/", "listener")?;
    let keep_all = Qos { history: History::KeepAll, ..Qos::reliable(10) };
    let publisher = talker.publisher::<Twist>("/bench_twist", keep_all)?;
    let subscription = listener.subscription::<Twist>("/bench_twist", keep_all)?;
    let twist = Twist { linear: Vector3 { x: 0.2, y: 0.0, z: 0.0 }, angular: Vector3 { x: 0.0, y: 0.0, z: 0.5 } };
    let payload = twist.to_cdr();
    // Raw Zenoh between the same sessions: same bytes, same congestion control, no ROS layer.
    let raw_key = "bench/raw_twist";
    let raw_count = Arc::new(AtomicU64::new(0));
    let counter = raw_count.clone();
    let _raw_sub = b
        .session()
        .declare_subscriber(raw_key)
        .callback(move |sample| {
            let _ = sample.payload().len();
            counter.fetch_add(1, Ordering::Relaxed);
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("raw subscriber: {e}"))?;
    let raw_pub = a
        .session()
        .declare_publisher(raw_key)
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .wait()
        .map_err(|e| anyhow::anyhow!("raw publisher: {e}"))?;
    // Match both.
    let deadline = Instant::now() + Duration::from_secs(10);
    while subscription.stats().delivered == 0 || raw_count.load(Ordering::Relaxed) == 0 {
        publisher.publish(&twist)?;
        raw_pub.put(payload.clone()).wait().map_err(|e| anyhow::anyhow!("{e}"))?;
        std::thread::sleep(Duration::from_millis(20));
        anyhow::ensure!(Instant::now() < deadline, "the throughput topics were not matched within 10 s");
    }
    std::thread::sleep(Duration::from_millis(200));
    subscription.drain();
    let mut ours = Vec::new();
    let mut raw = Vec::new();
    let mut attached = Vec::new();
    let attachment = vec![0x5au8; ferrobot_ros::wire::ATTACHMENT_LEN];
    for _ in 0..rounds {
        // Ours: encode, attach, put; receive, check hash and attachment, decode, queue.
        let before = subscription.stats().delivered;
        let start = Instant::now();
        for _ in 0..messages {
            publisher.publish(&twist)?;
        }
        // Both sides wait the same way: poll a counter, sleep 0.2 ms (draining our queue while
        // it fills would put lock contention in our figure that raw Zenoh's count does not pay).
        while subscription.stats().delivered < before + messages as u64 {
            anyhow::ensure!(start.elapsed() < Duration::from_secs(120), "ROS 2 throughput round lost messages");
            std::thread::sleep(Duration::from_micros(200));
        }
        ours.push(messages as f64 / start.elapsed().as_secs_f64());
        subscription.drain();
        let before = raw_count.load(Ordering::Relaxed);
        let start = Instant::now();
        for _ in 0..messages {
            raw_pub.put(payload.clone()).wait().map_err(|e| anyhow::anyhow!("{e}"))?;
        }
        while raw_count.load(Ordering::Relaxed) < before + messages as u64 {
            anyhow::ensure!(start.elapsed() < Duration::from_secs(120), "raw Zenoh throughput round lost messages");
            std::thread::sleep(Duration::from_micros(200));
        }
        raw.push(messages as f64 / start.elapsed().as_secs_f64());
        let before = raw_count.load(Ordering::Relaxed);
        let start = Instant::now();
        for _ in 0..messages {
            raw_pub.put(payload.clone()).attachment(attachment.clone()).wait().map_err(|e| anyhow::anyhow!("{e}"))?;
        }
        while raw_count.load(Ordering::Relaxed) < before + messages as u64 {
            anyhow::ensure!(start.elapsed() < Duration::from_secs(120), "raw Zenoh throughput round lost messages");
            std::thread::sleep(Duration::from_micros(200));
        }
        attached.push(messages as f64 / start.elapsed().as_secs_f64());
    }
    attached.sort_by(f64::total_cmp);
    let a = attached[attached.len() / 2];
    ours.sort_by(f64::total_cmp);
    raw.sort_by(f64::total_cmp);
    let (o, r) = (ours[ours.len() / 2], raw[raw.len() / 2]);
    Ok(ThroughputFigures {
        messages,
        rounds,
        payload_bytes: payload.len(),
        ours_msgs_per_s: o,
        raw_zenoh_msgs_per_s: r,
        raw_zenoh_with_attachment_msgs_per_s: a,
        overhead_ratio: r / o,
        overhead_ratio_vs_attachment: a / o,
    })
}

fn loopback_rtt(options: &ContextOptions, rounds: usize) -> anyhow::Result<f64> {
    let a = Context::open(options)?;
    let b = Context::open(options)?;
    let echo_pub = b.session().declare_publisher("bench/pong").wait().map_err(|e| anyhow::anyhow!("{e}"))?;
    let _echo = b
        .session()
        .declare_subscriber("bench/ping")
        .callback(move |sample| {
            let _ = echo_pub.put(sample.payload().clone()).wait();
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let pongs = a.session().declare_subscriber("bench/pong").wait().map_err(|e| anyhow::anyhow!("{e}"))?;
    let ping = a.session().declare_publisher("bench/ping").wait().map_err(|e| anyhow::anyhow!("{e}"))?;
    // Match.
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        ping.put(vec![0u8; 8]).wait().map_err(|e| anyhow::anyhow!("{e}"))?;
        if pongs.recv_timeout(Duration::from_millis(50)).ok().flatten().is_some() {
            break;
        }
        anyhow::ensure!(Instant::now() < deadline, "the round-trip topics were not matched within 10 s");
    }
    while pongs.try_recv().ok().flatten().is_some() {}
    let mut rtts = Vec::with_capacity(rounds);
    for _ in 0..rounds {
        let start = Instant::now();
        ping.put(vec![0u8; 8]).wait().map_err(|e| anyhow::anyhow!("{e}"))?;
        if pongs.recv_timeout(Duration::from_secs(1)).ok().flatten().is_some() {
            rtts.push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    rtts.sort_by(f64::total_cmp);
    Ok(percentile(&rtts, 0.5))
}
