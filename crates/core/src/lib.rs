//! ferrobot's foundation: poses and twists in SI units, occupancy/cost grids with the formats
//! robotics people already have (MovingAI, ROS map_server, PNG, ASCII), weighted graphs, seeded
//! randomness and the hardware traits that the simulator and real robots implement.
//!
//! ```
//! use ferrobot_core::{Cell, GridMap, Pose2};
//! let mut map = GridMap::from_ascii("....\n.@@.\n....")?.with_frame(0.05, Pose2::default());
//! assert_eq!(map.traversable_count(), 10);
//! map.set(0, 0, Cell::Cost(3.0))?; // grass
//! assert_eq!(map.cell_to_world(0, 2), (0.025, 0.025)); // row 2 is the bottom row
//! # Ok::<(), ferrobot_core::CoreError>(())
//! ```
#![deny(missing_docs)]

pub mod animated_gif;
pub mod colour;
mod error;
mod geometry;
mod graph;
mod grid;
pub mod hardware;
pub mod machine;
mod map_file;
pub mod movingai;
mod raster;
mod rng;
pub mod robot;
mod ros_map;
pub mod scene;
pub mod shape;
pub mod stats;
pub mod suggest;
pub mod view3d;
pub mod yaml;

pub use error::{CoreError, Result};
pub use geometry::{Pose2, Twist2, angle_difference, normalize_angle};
pub use graph::Graph;
pub use grid::{Cell, GridMap, MapFormat};
pub use hardware::Command;
pub use movingai::{Scenario, ScenarioFile, read_map as read_movingai_map, read_scenarios};
pub use nalgebra;
pub use raster::{cell_colour, read_png, render as render_map, write_png};
pub use rng::{ChaCha8Rng, seeded_rng, seeded_stream};
pub use ros_map::{read_ros_map, write_ros_map};
pub use shape::{Aabb, Primitive, Shape, Vec2};

/// Reads a whole text file, naming the file when it can't be read.
pub(crate) fn read_text(path: &std::path::Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|source| CoreError::Io { path: path.to_path_buf(), reason: source })?;
    String::from_utf8(bytes).map_err(|e| CoreError::Invalid {
        path: path.to_path_buf(),
        line: 0,
        message: format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
    })
}
