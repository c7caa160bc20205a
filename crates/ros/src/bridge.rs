//! A robot as a ROS 2 node: the topics a TurtleBot3 driver publishes (`scan`, `odom`, `tf`,
//! `camera/image_raw`, `joint_states`, a latched `map`) and the `cmd_vel` it obeys, with
//! conversions between ferrobot's types and the ROS messages.
//!
//! Frames follow REP-105: `map → odom` (localization: the simulator's truth composed with the
//! odometry's drift), `odom → base_link` (odometry), `base_link → base_scan` (the LiDAR, at
//! the base's centre). With a frame prefix (several robots in one world) every frame is
//! `<robot>/<frame>` except `map`, as multi-robot TurtleBot3 launches do.

use ferrobot_core::hardware::{ColorImage, Command, LaserScan as CoreScan};
use ferrobot_core::scene::Scene;
use ferrobot_core::shape::Vec2;
use ferrobot_core::{Cell, GridMap, Pose2};

use crate::msgs::builtin_interfaces::Time;
use crate::msgs::geometry_msgs::{
    Pose, PoseWithCovariance, Quaternion, Transform, TransformStamped, Twist, TwistWithCovariance, Vector3,
};
use crate::msgs::nav_msgs::{MapMetaData, OccupancyGrid, Odometry};
use crate::msgs::sensor_msgs::{Image, LaserScan};
use crate::msgs::std_msgs::Header;
use crate::msgs::tf2_msgs::TfMessage;

/// The frame names one robot uses.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Frames {
    /// The fixed world frame (`map`).
    pub map: String,
    /// The odometry frame (`odom`).
    pub odom: String,
    /// The body frame (`base_link`, as TurtleBot3's odometry names its child frame
    /// `base_footprint`; both name the base's centre on the floor here).
    pub base: String,
    /// The LiDAR's frame (`base_scan`).
    pub laser: String,
    /// The camera's optical frame.
    pub camera: String,
}

impl Frames {
    /// Frames of a robot, prefixed with `prefix/` unless `prefix` is empty.
    pub fn with_prefix(prefix: &str) -> Frames {
        let name = |frame: &str| if prefix.is_empty() { frame.to_string() } else { format!("{prefix}/{frame}") };
        Frames {
            map: "map".to_string(),
            odom: name("odom"),
            base: name("base_link"),
            laser: name("base_scan"),
            camera: name("camera_rgb_optical_frame"),
        }
    }
}

/// The planar pose as a ROS pose.
pub fn pose_of(p: Pose2) -> Pose {
    Pose::planar(p.x, p.y, p.theta)
}

/// The planar part of a ROS pose.
pub fn pose2_of(p: &Pose) -> Pose2 {
    Pose2::new(p.position.x, p.position.y, p.orientation.yaw())
}

/// A ferrobot scan as `sensor_msgs/LaserScan` (ranges beyond `range_max` become `inf`, as REP
/// 117 says for "no return").
pub fn scan_message(scan: &CoreScan, frame: &str, scan_time_s: f64) -> LaserScan {
    let n = scan.ranges_m.len();
    LaserScan {
        header: Header::at(scan.stamp_s, frame),
        angle_min: scan.angle_min_rad as f32,
        angle_max: (scan.angle_min_rad + scan.angle_increment_rad * n.saturating_sub(1) as f64) as f32,
        angle_increment: scan.angle_increment_rad as f32,
        time_increment: 0.0,
        scan_time: scan_time_s as f32,
        range_min: scan.range_min_m as f32,
        range_max: scan.range_max_m as f32,
        ranges: scan
            .ranges_m
            .iter()
            .map(|&r| if r.is_finite() && r <= scan.range_max_m { r as f32 } else { f32::INFINITY })
            .collect(),
        intensities: Vec::new(),
    }
}

/// A `sensor_msgs/LaserScan` as a ferrobot scan.
pub fn core_scan(scan: &LaserScan) -> CoreScan {
    CoreScan {
        angle_min_rad: f64::from(scan.angle_min),
        angle_increment_rad: f64::from(scan.angle_increment),
        range_min_m: f64::from(scan.range_min),
        range_max_m: f64::from(scan.range_max),
        ranges_m: scan.ranges.iter().map(|&r| if r.is_nan() { f64::INFINITY } else { f64::from(r) }).collect(),
        stamp_s: scan.header.stamp.as_secs_f64(),
    }
}

/// A ferrobot image as `sensor_msgs/Image` (`rgb8`).
pub fn image_message(image: &ColorImage, frame: &str) -> Image {
    Image {
        header: Header::at(image.stamp_s, frame),
        height: image.height,
        width: image.width,
        encoding: "rgb8".to_string(),
        is_bigendian: 0,
        step: image.width * 3,
        data: image.rgb.clone(),
    }
}

/// A `sensor_msgs/Image` in `rgb8` or `bgr8` as a ferrobot image; `None` for other encodings
/// or a data length that does not match.
pub fn core_image(image: &Image) -> Option<ColorImage> {
    let (w, h, step) = (image.width as usize, image.height as usize, image.step as usize);
    if w == 0 || h == 0 {
        return Some(ColorImage { width: 0, height: 0, rgb: Vec::new(), stamp_s: image.header.stamp.as_secs_f64() });
    }
    // A zero or short row stride, or rows the data does not hold, is not an image (the fuzzer's
    // `step: 0` once reached `chunks(0)`).
    if step == 0 || step < w.saturating_mul(3) || image.data.len() < step.saturating_mul(h) {
        return None;
    }
    let mut rgb = Vec::with_capacity(w * h * 3);
    for row in image.data.chunks(step).take(h) {
        for px in row[..w * 3].chunks_exact(3) {
            match image.encoding.as_str() {
                "rgb8" => rgb.extend_from_slice(px),
                "bgr8" => rgb.extend_from_slice(&[px[2], px[1], px[0]]),
                _ => return None,
            }
        }
    }
    Some(ColorImage { width: image.width, height: image.height, rgb, stamp_s: image.header.stamp.as_secs_f64() })
}

/// An occupancy grid of a scene's static geometry (walls, obstacles, its map) at `resolution_m`:
/// a cell is occupied (100) when a disc of half a cell at its centre touches something.
pub fn scene_occupancy(scene: &dyn Scene, resolution_m: f64, stamp_s: f64) -> OccupancyGrid {
    let bounds = scene.bounds();
    let width = ((bounds.max.x - bounds.min.x) / resolution_m).ceil().max(1.0) as usize;
    let height = ((bounds.max.y - bounds.min.y) / resolution_m).ceil().max(1.0) as usize;
    let mut data = Vec::with_capacity(width * height);
    for row in 0..height {
        for col in 0..width {
            let centre = Vec2::new(
                bounds.min.x + (col as f64 + 0.5) * resolution_m,
                bounds.min.y + (row as f64 + 0.5) * resolution_m,
            );
            data.push(if scene.is_free_of_statics(centre, 0.5 * resolution_m) { 0 } else { 100 });
        }
    }
    OccupancyGrid {
        header: Header::at(stamp_s, "map"),
        info: MapMetaData {
            map_load_time: Time::from_secs_f64(stamp_s),
            resolution: resolution_m as f32,
            width: width as u32,
            height: height as u32,
            origin: Pose::planar(bounds.min.x, bounds.min.y, 0.0),
        },
        data,
    }
}

/// A `nav_msgs/OccupancyGrid` as a [`GridMap`] (ROS rows run up from the origin, ours down from
/// the top): ≥ 65 occupied, 0..65 free, -1 unknown (map_server's thresholds). `None` for a grid
/// whose data does not match its size.
pub fn grid_map(grid: &OccupancyGrid) -> Option<GridMap> {
    let (w, h) = (grid.info.width as usize, grid.info.height as usize);
    if w == 0 || h == 0 || grid.data.len() != w.checked_mul(h)? || w * h > GridMap::MAX_CELLS {
        return None;
    }
    let mut map = GridMap::new(w, h).with_frame(f64::from(grid.info.resolution), pose2_of(&grid.info.origin));
    for ros_row in 0..h {
        for x in 0..w {
            let cell = match grid.data[ros_row * w + x] {
                v if v < 0 => Cell::Unknown,
                v if v >= 65 => Cell::Lethal,
                _ => Cell::Free,
            };
            map.set(x, h - 1 - ros_row, cell).ok()?;
        }
    }
    Some(map)
}

/// `cmd_vel` as a ferrobot command (forward speed and yaw rate).
pub fn command_of(twist: &Twist) -> Command {
    Command::new(twist.linear.x, twist.angular.z)
}

/// A ferrobot command as `cmd_vel`.
pub fn twist_of(command: Command) -> Twist {
    Twist { linear: Vector3 { x: command.vx, y: 0.0, z: 0.0 }, angular: Vector3 { x: 0.0, y: 0.0, z: command.omega } }
}

/// What one robot looks like at one instant: what odometry and tf are built from.
#[derive(Clone, Copy, Debug)]
pub struct RobotState {
    /// Time (s since the start of the run).
    pub time_s: f64,
    /// Where it is in the map frame (m, rad).
    pub pose: Pose2,
    /// Where its odometry says it is, in the odom frame (m, rad).
    pub odometry: Pose2,
    /// Its body-frame velocity.
    pub velocity: Command,
}

/// The transform from `parent` to `child` at `stamp_s`: a planar pose.
pub fn transform_stamped(stamp_s: f64, parent: &str, child: &str, pose: Pose2) -> TransformStamped {
    TransformStamped {
        header: Header::at(stamp_s, parent),
        child_frame_id: child.to_string(),
        transform: Transform {
            translation: Vector3 { x: pose.x, y: pose.y, z: 0.0 },
            rotation: Quaternion::from_yaw(pose.theta),
        },
    }
}

/// The robot's odometry (odom frame → base frame, with its velocity).
pub fn odometry_message(state: &RobotState, frames: &Frames) -> Odometry {
    Odometry {
        header: Header::at(state.time_s, &frames.odom),
        child_frame_id: frames.base.clone(),
        pose: PoseWithCovariance { pose: pose_of(state.odometry), covariance: [0.0; 36] },
        twist: TwistWithCovariance { twist: twist_of(state.velocity), covariance: [0.0; 36] },
    }
}

/// `map → odom` (the drift: truth ∘ odometry⁻¹, exactly the identity when odometry is the
/// truth) and `odom → base`.
pub fn tf_message(state: &RobotState, frames: &Frames) -> TfMessage {
    let map_to_odom =
        if state.pose == state.odometry { Pose2::default() } else { state.pose.compose(&state.odometry.inverse()) };
    TfMessage {
        transforms: vec![
            transform_stamped(state.time_s, &frames.map, &frames.odom, map_to_odom),
            transform_stamped(state.time_s, &frames.odom, &frames.base, state.odometry),
        ],
    }
}
