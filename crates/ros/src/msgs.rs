//! The ROS 2 messages ferrobot speaks, field for field as their `.msg` files declare them
//! (ROS 2 Jazzy; these definitions have not changed since Humble). One declaration gives the
//! struct, its CDR encoding and decoding, and its type description, so the three cannot drift.
//!
//! ```
//! use ferrobot_ros::msgs::geometry_msgs::{Twist, Vector3};
//! use ferrobot_ros::Message;
//! let twist = Twist { linear: Vector3 { x: 0.2, y: 0.0, z: 0.0 }, angular: Vector3 { x: 0.0, y: 0.0, z: 0.5 } };
//! let bytes = twist.to_cdr();
//! assert_eq!(bytes.len(), 4 + 6 * 8);
//! assert_eq!(Twist::from_cdr(&bytes)?, twist);
//! assert_eq!(Twist::dds_type_name(), "geometry_msgs::msg::dds_::Twist_");
//! # Ok::<(), ferrobot_ros::RosError>(())
//! ```

use std::collections::BTreeMap;
use std::sync::OnceLock;

use crate::cdr::{CdrReader, CdrWriter};
use crate::error::Result;
use crate::message::{Field, FieldDescription, FieldType, Message, Multiplicity, TypeId, cached_hash};

macro_rules! message {
    (
        $(#[$meta:meta])*
        $name:ident = $type_name:literal $(, $default:ident)? {
            $( $(#[$fmeta:meta])* $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug, PartialEq $(, $default)?)]
        pub struct $name {
            $(
                #[doc = concat!("`", stringify!($field), "` of the `.msg` file.")]
                #[doc = ""]
                $(#[$fmeta])*
                pub $field: $ty,
            )*
        }

        impl Field for $name {
            fn field_type() -> FieldType {
                FieldType { id: TypeId::Nested, multiplicity: Multiplicity::Single, nested: Some($type_name) }
            }
            const MIN_BYTES: usize = 0 $( + <$ty as Field>::MIN_BYTES )*;
            fn write(&self, w: &mut CdrWriter) {
                $( self.$field.write(w); )*
            }
            fn read(r: &mut CdrReader<'_>) -> Result<Self> {
                Ok($name { $( $field: <$ty as Field>::read(r)?, )* })
            }
            fn referenced(out: &mut BTreeMap<&'static str, Vec<FieldDescription>>) {
                if out.insert($type_name, <$name as Message>::fields()).is_none() {
                    $( <$ty as Field>::referenced(out); )*
                }
            }
        }

        impl Message for $name {
            const TYPE_NAME: &'static str = $type_name;
            fn fields() -> Vec<FieldDescription> {
                vec![ $( FieldDescription { name: stringify!($field), field_type: <$ty as Field>::field_type() }, )* ]
            }
            fn type_hash() -> &'static str {
                static HASH: OnceLock<String> = OnceLock::new();
                cached_hash::<$name>(&HASH)
            }
        }
    };
}

/// `builtin_interfaces`: time.
pub mod builtin_interfaces {
    use super::*;

    message! {
        /// A point in time: seconds and nanoseconds since the epoch (or since the start of a
        /// simulation).
        Time = "builtin_interfaces/msg/Time", Default {
            /// Seconds.
            sec: i32,
            /// Nanoseconds within the second, `0..1e9`.
            nanosec: u32,
        }
    }

    impl Time {
        /// The time `seconds` after zero.
        pub fn from_secs_f64(seconds: f64) -> Time {
            let whole = seconds.floor();
            let nanosec = ((seconds - whole) * 1e9).round().min(999_999_999.0) as u32;
            Time { sec: whole as i32, nanosec }
        }
        /// The time in seconds.
        pub fn as_secs_f64(&self) -> f64 {
            f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
        }
    }
}

/// `std_msgs`: headers and strings.
pub mod std_msgs {
    use super::builtin_interfaces::Time;
    use super::*;

    message! {
        /// Stamp and frame of a message's data.
        Header = "std_msgs/msg/Header", Default {
            /// When the data was taken.
            stamp: Time,
            /// The frame the data is in (REP-103/105 names: `map`, `odom`, `base_link`, …).
            frame_id: String,
        }
    }

    message! {
        /// A string.
        StringMessage = "std_msgs/msg/String", Default {
            /// The text.
            data: String,
        }
    }

    impl Header {
        /// A header at `seconds` in `frame`.
        pub fn at(seconds: f64, frame: &str) -> Header {
            Header { stamp: Time::from_secs_f64(seconds), frame_id: frame.to_string() }
        }
    }
}

/// `geometry_msgs`: points, poses, twists, transforms and wrenches.
pub mod geometry_msgs {
    use super::std_msgs::Header;
    use super::*;

    message! {
        /// A vector in free space (m, m/s, rad/s, N or N·m by context).
        Vector3 = "geometry_msgs/msg/Vector3", Default { x: f64, y: f64, z: f64 }
    }
    message! {
        /// A position (m).
        Point = "geometry_msgs/msg/Point", Default { x: f64, y: f64, z: f64 }
    }
    message! {
        /// An orientation as a unit quaternion (the default is the identity, w = 1).
        Quaternion = "geometry_msgs/msg/Quaternion" { x: f64, y: f64, z: f64, w: f64 }
    }
    impl Default for Quaternion {
        fn default() -> Self {
            Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }
        }
    }
    impl Quaternion {
        /// A rotation of `yaw` rad about +z.
        pub fn from_yaw(yaw: f64) -> Quaternion {
            let half = 0.5 * yaw;
            Quaternion { x: 0.0, y: 0.0, z: half.sin(), w: half.cos() }
        }
        /// The rotation's yaw (rad), ZYX convention.
        pub fn yaw(&self) -> f64 {
            (2.0 * (self.w * self.z + self.x * self.y)).atan2(1.0 - 2.0 * (self.y * self.y + self.z * self.z))
        }
    }
    message! {
        /// A position and orientation.
        Pose = "geometry_msgs/msg/Pose", Default {
            /// Position (m).
            position: Point,
            /// Orientation.
            orientation: Quaternion,
        }
    }
    impl Pose {
        /// A planar pose: `x`, `y` (m) and `yaw` (rad).
        pub fn planar(x: f64, y: f64, yaw: f64) -> Pose {
            Pose { position: Point { x, y, z: 0.0 }, orientation: Quaternion::from_yaw(yaw) }
        }
    }
    message! {
        /// A pose with a header.
        PoseStamped = "geometry_msgs/msg/PoseStamped", Default { header: Header, pose: Pose }
    }
    message! {
        /// Linear (m/s) and angular (rad/s) velocity.
        Twist = "geometry_msgs/msg/Twist", Default { linear: Vector3, angular: Vector3 }
    }
    message! {
        /// A twist with a header.
        TwistStamped = "geometry_msgs/msg/TwistStamped", Default { header: Header, twist: Twist }
    }
    message! {
        /// A rigid transform: translation (m) and rotation.
        Transform = "geometry_msgs/msg/Transform", Default { translation: Vector3, rotation: Quaternion }
    }
    message! {
        /// The transform from `header.frame_id` to `child_frame_id`.
        TransformStamped = "geometry_msgs/msg/TransformStamped", Default {
            header: Header,
            child_frame_id: String,
            transform: Transform,
        }
    }
    message! {
        /// Force (N) and torque (N·m).
        Wrench = "geometry_msgs/msg/Wrench", Default { force: Vector3, torque: Vector3 }
    }
    message! {
        /// A wrench with a header (a force/torque sensor's reading).
        WrenchStamped = "geometry_msgs/msg/WrenchStamped", Default { header: Header, wrench: Wrench }
    }
    message! {
        /// A pose with its 6×6 covariance (row-major; x, y, z, roll, pitch, yaw).
        PoseWithCovariance = "geometry_msgs/msg/PoseWithCovariance" {
            pose: Pose,
            covariance: [f64; 36],
        }
    }
    message! {
        /// A twist with its 6×6 covariance.
        TwistWithCovariance = "geometry_msgs/msg/TwistWithCovariance" {
            twist: Twist,
            covariance: [f64; 36],
        }
    }
    impl Default for PoseWithCovariance {
        fn default() -> Self {
            PoseWithCovariance { pose: Pose::default(), covariance: [0.0; 36] }
        }
    }
    impl Default for TwistWithCovariance {
        fn default() -> Self {
            TwistWithCovariance { twist: Twist::default(), covariance: [0.0; 36] }
        }
    }
}

/// `nav_msgs`: odometry, paths and maps.
pub mod nav_msgs {
    use super::builtin_interfaces::Time;
    use super::geometry_msgs::{Pose, PoseStamped, PoseWithCovariance, TwistWithCovariance};
    use super::std_msgs::Header;
    use super::*;

    message! {
        /// Where the robot is (in `header.frame_id`, usually `odom`) and how it moves (in
        /// `child_frame_id`, usually `base_link`).
        Odometry = "nav_msgs/msg/Odometry", Default {
            header: Header,
            child_frame_id: String,
            pose: PoseWithCovariance,
            twist: TwistWithCovariance,
        }
    }
    message! {
        /// A path of poses.
        Path = "nav_msgs/msg/Path", Default { header: Header, poses: Vec<PoseStamped> }
    }
    message! {
        /// An occupancy grid's geometry.
        MapMetaData = "nav_msgs/msg/MapMetaData", Default {
            /// When the map was loaded.
            map_load_time: Time,
            /// Cell size (m/cell).
            resolution: f32,
            /// Cells along x.
            width: u32,
            /// Cells along y.
            height: u32,
            /// The pose of cell (0, 0)'s corner in the map frame.
            origin: Pose,
        }
    }
    message! {
        /// A 2-D occupancy grid: row-major from the origin, 0 free, 100 occupied, -1 unknown.
        OccupancyGrid = "nav_msgs/msg/OccupancyGrid", Default { header: Header, info: MapMetaData, data: Vec<i8> }
    }
}

/// `sensor_msgs`: scans, images and joint states.
pub mod sensor_msgs {
    use super::std_msgs::Header;
    use super::*;

    message! {
        /// One sweep of a planar laser scanner (angles in rad, ranges in m, times in s).
        LaserScan = "sensor_msgs/msg/LaserScan", Default {
            header: Header,
            angle_min: f32,
            angle_max: f32,
            angle_increment: f32,
            time_increment: f32,
            scan_time: f32,
            range_min: f32,
            range_max: f32,
            ranges: Vec<f32>,
            intensities: Vec<f32>,
        }
    }
    message! {
        /// An uncompressed image (`encoding` such as `rgb8`, `mono8`, `32FC1`).
        Image = "sensor_msgs/msg/Image", Default {
            header: Header,
            height: u32,
            width: u32,
            encoding: String,
            is_bigendian: u8,
            /// Bytes per row.
            step: u32,
            data: Vec<u8>,
        }
    }
    message! {
        /// Joint names with positions (rad or m), velocities and efforts.
        JointState = "sensor_msgs/msg/JointState", Default {
            header: Header,
            name: Vec<String>,
            position: Vec<f64>,
            velocity: Vec<f64>,
            effort: Vec<f64>,
        }
    }
}

/// `tf2_msgs`: transform trees.
pub mod tf2_msgs {
    use super::geometry_msgs::TransformStamped;
    use super::*;

    message! {
        /// Transforms, as published on `/tf` and `/tf_static`.
        TfMessage = "tf2_msgs/msg/TFMessage", Default { transforms: Vec<TransformStamped> }
    }
}
