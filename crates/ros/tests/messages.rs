//! Type hashes against the ones ROS 2 publishes, and CDR round trips.

use ferrobot_ros::Message;
use ferrobot_ros::msgs::builtin_interfaces::Time;
use ferrobot_ros::msgs::geometry_msgs::*;
use ferrobot_ros::msgs::nav_msgs::*;
use ferrobot_ros::msgs::sensor_msgs::*;
use ferrobot_ros::msgs::std_msgs::*;
use ferrobot_ros::msgs::tf2_msgs::TfMessage;
use proptest::prelude::*;

/// RIHS01 hashes of ROS 2 Jazzy's messages (SOURCE: tests/data/type_hashes.txt says where each
/// comes from).
#[test]
fn type_hashes_match_ros2_jazzy() {
    let expected: std::collections::BTreeMap<&str, &str> = include_str!("data/type_hashes.txt")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().collect::<Vec<_>>().get(..2).map(|p| (p[0], p[1])))
        .collect();
    let computed: Vec<(&str, &str)> = vec![
        (StringMessage::TYPE_NAME, StringMessage::type_hash()),
        (Header::TYPE_NAME, Header::type_hash()),
        (Time::TYPE_NAME, Time::type_hash()),
        (Twist::TYPE_NAME, Twist::type_hash()),
        (TwistStamped::TYPE_NAME, TwistStamped::type_hash()),
        (PoseStamped::TYPE_NAME, PoseStamped::type_hash()),
        (Pose::TYPE_NAME, Pose::type_hash()),
        (Point::TYPE_NAME, Point::type_hash()),
        (Quaternion::TYPE_NAME, Quaternion::type_hash()),
        (Vector3::TYPE_NAME, Vector3::type_hash()),
        (TransformStamped::TYPE_NAME, TransformStamped::type_hash()),
        (Transform::TYPE_NAME, Transform::type_hash()),
        (WrenchStamped::TYPE_NAME, WrenchStamped::type_hash()),
        (Wrench::TYPE_NAME, Wrench::type_hash()),
        (PoseWithCovariance::TYPE_NAME, PoseWithCovariance::type_hash()),
        (TwistWithCovariance::TYPE_NAME, TwistWithCovariance::type_hash()),
        (Odometry::TYPE_NAME, Odometry::type_hash()),
        (Path::TYPE_NAME, Path::type_hash()),
        (OccupancyGrid::TYPE_NAME, OccupancyGrid::type_hash()),
        (MapMetaData::TYPE_NAME, MapMetaData::type_hash()),
        (LaserScan::TYPE_NAME, LaserScan::type_hash()),
        (Image::TYPE_NAME, Image::type_hash()),
        (JointState::TYPE_NAME, JointState::type_hash()),
        (TfMessage::TYPE_NAME, TfMessage::type_hash()),
    ];
    for (name, hash) in &computed {
        assert_eq!(Some(hash), expected.get(name), "{name}");
    }
    assert_eq!(computed.len(), 24);
}

fn header() -> impl Strategy<Value = Header> {
    (any::<i32>(), 0u32..1_000_000_000, "[a-z_/]{0,12}")
        .prop_map(|(sec, nanosec, frame_id)| Header { stamp: Time { sec, nanosec }, frame_id })
}

fn vector3() -> impl Strategy<Value = Vector3> {
    (any::<f64>(), any::<f64>(), any::<f64>()).prop_map(|(x, y, z)| Vector3 { x, y, z })
}

fn pose() -> impl Strategy<Value = Pose> {
    (vector3(), vector3(), any::<f64>()).prop_map(|(p, q, w)| Pose {
        position: Point { x: p.x, y: p.y, z: p.z },
        orientation: Quaternion { x: q.x, y: q.y, z: q.z, w },
    })
}

/// Equality that treats NaN as equal to itself: CDR carries every bit pattern.
fn same_bits<M: Message>(a: &M, b: &M) -> bool {
    a.to_cdr() == b.to_cdr()
}

proptest! {
    #[test]
    fn odometry_round_trips(h in header(), child in "[a-z_]{0,10}", p in pose(), lin in vector3(), ang in vector3(), cov in proptest::array::uniform32(any::<f64>())) {
        let mut covariance = [0.0; 36];
        covariance[..32].copy_from_slice(&cov);
        let odom = Odometry {
            header: h,
            child_frame_id: child,
            pose: PoseWithCovariance { pose: p, covariance },
            twist: TwistWithCovariance { twist: Twist { linear: lin, angular: ang }, covariance },
        };
        let back = Odometry::from_cdr(&odom.to_cdr()).unwrap();
        prop_assert!(same_bits(&odom, &back));
    }

    #[test]
    fn laser_scan_round_trips(h in header(), a in any::<[f32; 7]>(), ranges in proptest::collection::vec(any::<f32>(), 0..400), intensities in proptest::collection::vec(any::<f32>(), 0..4)) {
        let scan = LaserScan {
            header: h, angle_min: a[0], angle_max: a[1], angle_increment: a[2], time_increment: a[3],
            scan_time: a[4], range_min: a[5], range_max: a[6], ranges, intensities,
        };
        prop_assert!(same_bits(&scan, &LaserScan::from_cdr(&scan.to_cdr()).unwrap()));
    }

    #[test]
    fn joint_state_image_grid_and_tf_round_trip(
        h in header(),
        names in proptest::collection::vec("[a-z_0-9]{0,8}", 0..7),
        values in proptest::collection::vec(any::<f64>(), 0..7),
        data in proptest::collection::vec(any::<u8>(), 0..300),
        cells in proptest::collection::vec(any::<i8>(), 0..300),
        p in pose(),
        frames in proptest::collection::vec(("[a-z]{0,5}", vector3()), 0..5),
    ) {
        let joints = JointState { header: h.clone(), name: names, position: values.clone(), velocity: values.clone(), effort: values };
        prop_assert!(same_bits(&joints, &JointState::from_cdr(&joints.to_cdr()).unwrap()));
        let image = Image { header: h.clone(), height: 1, width: data.len() as u32, encoding: "mono8".into(), is_bigendian: 0, step: data.len() as u32, data };
        prop_assert_eq!(&image, &Image::from_cdr(&image.to_cdr()).unwrap());
        let grid = OccupancyGrid { header: h.clone(), info: MapMetaData { map_load_time: h.stamp.clone(), resolution: 0.05, width: cells.len() as u32, height: 1, origin: p }, data: cells };
        prop_assert!(same_bits(&grid, &OccupancyGrid::from_cdr(&grid.to_cdr()).unwrap()));
        let tf = TfMessage { transforms: frames.into_iter().map(|(child, t)| TransformStamped {
            header: h.clone(), child_frame_id: child, transform: Transform { translation: t, rotation: Quaternion::default() },
        }).collect() };
        prop_assert!(same_bits(&tf, &TfMessage::from_cdr(&tf.to_cdr()).unwrap()));
    }

    /// Any bytes at all: decoding returns a message or an error, never panics, and never
    /// allocates what the payload cannot hold.
    #[test]
    fn decoding_garbage_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        let mut framed = vec![0, 1, 0, 0];
        framed.extend_from_slice(&bytes);
        for payload in [&bytes, &framed] {
            let _ = LaserScan::from_cdr(payload);
            let _ = Odometry::from_cdr(payload);
            let _ = TfMessage::from_cdr(payload);
            let _ = JointState::from_cdr(payload);
            let _ = OccupancyGrid::from_cdr(payload);
            let _ = Image::from_cdr(payload);
        }
    }
}

#[test]
fn twist_bytes_are_classic_cdr() {
    let twist = Twist { linear: Vector3 { x: 0.5, y: 0.0, z: 0.0 }, angular: Vector3 { x: 0.0, y: 0.0, z: -1.0 } };
    let bytes = twist.to_cdr();
    let mut expected = vec![0u8, 1, 0, 0];
    for v in [0.5f64, 0.0, 0.0, 0.0, 0.0, -1.0] {
        expected.extend_from_slice(&v.to_le_bytes());
    }
    assert_eq!(bytes, expected);
    // A header: stamp (i32, u32), frame string, then an f64 aligned to 8 from the body start.
    let stamped = TwistStamped { header: Header::at(1.5, "base_link"), twist };
    let bytes = stamped.to_cdr();
    assert_eq!(&bytes[4..12], &[1, 0, 0, 0, 0x00, 0x65, 0xcd, 0x1d]);
    assert_eq!(&bytes[12..16], &10u32.to_le_bytes());
    assert_eq!(&bytes[16..26], b"base_link\0");
    assert_eq!(bytes.len(), 4 + 24 + 48, "6 pad bytes bring the body to 24 before the twist");
}

#[test]
fn trailing_bytes_and_truncation_are_errors() {
    let bytes = Twist::default().to_cdr();
    assert_eq!(
        Twist::from_cdr(&bytes[..40]).unwrap_err().to_string(),
        "malformed message: payload ends at byte 36 but a field needs bytes 32..40"
    );
    let mut long = bytes.clone();
    long.extend_from_slice(&[0; 8]);
    assert_eq!(
        Twist::from_cdr(&long).unwrap_err().to_string(),
        "malformed message: 8 bytes left after a geometry_msgs/msg/Twist"
    );
    assert!(Twist::from_cdr(&[0x00, 0x07, 0, 0]).unwrap_err().to_string().contains("not plain CDR"));
}

#[test]
fn quaternion_yaw_round_trips() {
    for yaw in [-3.0, -1.0, 0.0, 0.7, 3.1] {
        assert!((Quaternion::from_yaw(yaw).yaw() - yaw).abs() < 1e-12);
    }
    assert_eq!(Quaternion::default().w, 1.0);
}

fn rosbags(name: &str) -> Vec<u8> {
    std::fs::read(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/cdr").join(format!("{name}.cdr")))
        .unwrap()
}

/// Decodes `name`.cdr (written by rosbags), checks it re-encodes to the same bytes (rosbags pads
/// the payload to a multiple of 4, rmw_zenoh does not: only that padding may differ).
fn decode_rosbags<M: Message>(name: &str) -> M {
    let bytes = rosbags(name);
    let message = M::from_cdr(&bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
    let ours = message.to_cdr();
    assert!(
        bytes.len() >= ours.len() && bytes.len() - ours.len() < 4,
        "{name}: {} vs {} bytes",
        bytes.len(),
        ours.len()
    );
    assert_eq!(&bytes[..ours.len()], &ours[..], "{name}: re-encoded bytes differ");
    assert!(bytes[ours.len()..].iter().all(|&b| b == 0), "{name}: padding is zeros");
    message
}

#[test]
fn rosbags_payloads_decode_field_for_field() {
    let scan: LaserScan = decode_rosbags("laser_scan");
    assert_eq!(scan.header, Header { stamp: Time { sec: 12, nanosec: 500_000_000 }, frame_id: "base_scan".into() });
    assert_eq!(
        (scan.angle_min, scan.angle_increment, scan.range_max),
        (-std::f32::consts::PI, 1.0f32.to_radians(), 3.5)
    );
    assert_eq!(scan.ranges[..2], [1.0, 2.5]);
    assert!(scan.ranges[2].is_infinite() && scan.intensities.is_empty());

    let odom: Odometry = decode_rosbags("odometry");
    assert_eq!(odom.child_frame_id, "base_footprint");
    assert_eq!((odom.pose.pose.position.x, odom.pose.pose.position.y), (1.5, -2.0));
    assert!((odom.pose.pose.orientation.yaw() - std::f64::consts::FRAC_PI_4).abs() < 1e-9);
    assert_eq!(odom.pose.covariance[35], 35.0);
    assert_eq!(odom.twist.covariance[35], 70.0);
    assert_eq!((odom.twist.twist.linear.x, odom.twist.twist.angular.z), (0.2, -0.5));

    let tf: TfMessage = decode_rosbags("tf_message");
    let frames: Vec<(&str, &str)> =
        tf.transforms.iter().map(|t| (t.header.frame_id.as_str(), t.child_frame_id.as_str())).collect();
    assert_eq!(frames, [("map", "odom"), ("odom", "base_link")]);
    assert_eq!(tf.transforms[1].transform.rotation.z, 1.0);

    let image: Image = decode_rosbags("image");
    assert_eq!((image.width, image.height, image.step, image.encoding.as_str()), (3, 2, 9, "rgb8"));
    assert_eq!(image.data, (0..18).collect::<Vec<u8>>());

    let grid: OccupancyGrid = decode_rosbags("occupancy_grid");
    assert_eq!((grid.info.width, grid.info.height, grid.info.resolution), (3, 2, 0.05));
    assert_eq!(grid.data, [0, 100, -1, 0, 0, 100]);
    assert_eq!(grid.info.origin.position.x, -1.0);

    let joints: JointState = decode_rosbags("joint_state");
    assert_eq!(joints.name, ["shoulder_pan_joint", "elbow_joint"]);
    assert_eq!(joints.position, [0.5, -1.25]);
    assert_eq!(joints.header.frame_id, "");

    let twist: Twist = decode_rosbags("twist");
    assert_eq!((twist.linear.x, twist.angular.z), (0.15, 0.3));

    let wrench: WrenchStamped = decode_rosbags("wrench_stamped");
    assert_eq!((wrench.wrench.force.z, wrench.wrench.torque.x), (-9.81, 0.01));

    let path: Path = decode_rosbags("path");
    assert_eq!(path.poses.iter().map(|p| p.pose.position.x).collect::<Vec<_>>(), [0.0, 1.0, 2.0]);
}

/// The concatenated definition rosbag2 and Foxglove carry, parsed back by rosbags into the same
/// type (checked by hand: rosbags' `get_types_from_msg` on these texts gives the RIHS01 hashes of
/// its own Jazzy store; the MCAP readers in CI parse them again).
#[test]
fn definitions_are_msg_text_with_their_dependencies() {
    let text = Odometry::definition();
    assert!(
        text.starts_with("std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"),
        "{text}"
    );
    assert!(
        text.contains("\nMSG: geometry_msgs/PoseWithCovariance\ngeometry_msgs/Pose pose\nfloat64[36] covariance\n"),
        "{text}"
    );
    assert!(text.contains("\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"), "{text}");
    assert_eq!(text.matches("MSG: ").count(), 9, "{text}");
    assert!(LaserScan::definition().contains("float32[] ranges\n"));
    assert_eq!(Twist::definition().lines().next(), Some("geometry_msgs/Vector3 linear"));
}

/// The mutation test's find: an image with a zero row stride is not an image (it panicked in
/// `chunks(0)`); an empty one is an empty image.
#[test]
fn an_image_with_a_zero_stride_is_refused_not_a_panic() {
    let image = Image { width: 2, height: 2, step: 0, encoding: "rgb8".into(), data: vec![0; 12], ..Image::default() };
    assert_eq!(ferrobot_ros::bridge::core_image(&image), None);
    let empty = Image { width: 0, height: 0, step: 0, encoding: "rgb8".into(), ..Image::default() };
    assert_eq!(ferrobot_ros::bridge::core_image(&empty).map(|i| i.rgb.len()), Some(0));
    let fine = Image { width: 1, height: 1, step: 3, encoding: "bgr8".into(), data: vec![1, 2, 3], ..Image::default() };
    assert_eq!(ferrobot_ros::bridge::core_image(&fine).unwrap().rgb, [3, 2, 1]);
}
