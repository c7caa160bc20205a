//! Where the ROS 2 layer's time goes, one publisher → one subscriber of `geometry_msgs/Twist`
//! through a loopback router: raw Zenoh put, raw put with rmw_zenoh's 33-byte attachment, and
//! `Publisher::publish` → `Subscription` (CDR, attachment, hash check, decode, queue). The
//! figure users see is `ferrobot bench ros`; this splits it.
//!
//! `cargo run --release -p ferrobot-ros --features zenoh --example wire_overhead`

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use ferrobot_ros::msgs::geometry_msgs::Twist;
use ferrobot_ros::wire::{History, Qos};
use ferrobot_ros::{Context, ContextOptions, Message, Router};
use zenoh::Wait;

fn main() {
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let _router = Router::start(std::slice::from_ref(&endpoint), None).unwrap();
    let options = ContextOptions { domain: 0, connect: vec![endpoint], ..ContextOptions::default() };
    let a = Context::open(&options).unwrap();
    let b = Context::open(&options).unwrap();
    let n = 200_000u64;
    let payload = Twist::default().to_cdr();
    let attachment = vec![7u8; 33];
    let only_ours = std::env::args().any(|a| a == "ours");
    for (label, with_attachment, wildcard) in [
        ("raw put", false, false),
        ("raw put + 33-byte attachment", true, false),
        ("raw put, wildcard subscriber", false, true),
    ] {
        if only_ours {
            break;
        }
        let count = Arc::new(AtomicU64::new(0));
        let c = count.clone();
        let key = format!("bench/{with_attachment}{wildcard}/x");
        let sub_key = if wildcard { format!("bench/{with_attachment}{wildcard}/*") } else { key.clone() };
        let _sub = b
            .session()
            .declare_subscriber(sub_key)
            .callback(move |_| {
                c.fetch_add(1, Ordering::Relaxed);
            })
            .wait()
            .unwrap();
        let publisher =
            a.session().declare_publisher(key).congestion_control(zenoh::qos::CongestionControl::Block).wait().unwrap();
        while count.load(Ordering::Relaxed) == 0 {
            publisher.put(payload.clone()).wait().unwrap();
            std::thread::sleep(Duration::from_millis(10));
        }
        std::thread::sleep(Duration::from_millis(100));
        let before = count.load(Ordering::Relaxed);
        let start = Instant::now();
        for _ in 0..n {
            let put = publisher.put(payload.clone());
            if with_attachment { put.attachment(attachment.clone()).wait().unwrap() } else { put.wait().unwrap() }
        }
        let sent = start.elapsed();
        while count.load(Ordering::Relaxed) < before + n {
            std::thread::sleep(Duration::from_micros(200));
        }
        println!(
            "{label}: {:.0} msg/s (publish loop {:.0} msg/s)",
            n as f64 / start.elapsed().as_secs_f64(),
            n as f64 / sent.as_secs_f64()
        );
    }
    let talker = a.node("/", "talker").unwrap();
    let listener = b.node("/", "listener").unwrap();
    let keep_all = Qos { history: History::KeepAll, ..Qos::reliable(10) };
    let publisher = talker.publisher::<Twist>("/t", keep_all).unwrap();
    let sub = listener.subscription::<Twist>("/t", keep_all).unwrap();
    while sub.stats().delivered == 0 {
        publisher.publish(&Twist::default()).unwrap();
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(100));
    let before = sub.stats().delivered;
    let start = Instant::now();
    for _ in 0..n {
        publisher.publish(&Twist::default()).unwrap();
    }
    let sent = start.elapsed();
    while sub.stats().delivered < before + n {
        std::thread::sleep(Duration::from_micros(200));
    }
    println!(
        "ours: {:.0} msg/s (publish loop {:.0} msg/s)",
        n as f64 / start.elapsed().as_secs_f64(),
        n as f64 / sent.as_secs_f64()
    );
    let _ = sub.drain();
}
