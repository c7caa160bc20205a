//! MCAP recordings of ferrobot tasks, in the layout ROS 2 tools expect: one channel per topic with
//! a `ros2msg` schema (the concatenated `.msg` text) and CDR messages (`/tf`, `/odom`, `/scan`,
//! `/map`, `/plan`), plus the task layer's events as JSON channels (`/task/status`,
//! `/bt/transitions`, `/safety/interventions`, `/task/events`, `/objects`), so `ros2 bag info`,
//! Foxglove, Lichtblick and Python's `mcap-ros2-support` read them.
//!
//! A recording is deterministic: log times are simulated time since the task started (ns), the
//! header and metadata hold no wall clock, and chunks are uncompressed, so the same world, seed
//! and command give the same bytes. The `ferrobot` metadata record holds what re-running the
//! task needs (world, seed, command, options), which is how `ferrobot replay --check` makes
//! determinism visible.
//!
//! ```
//! use ferrobot_record::{Recorder, RunInfo, read_recording};
//! let robot = ferrobot_core::robot::doc_robot();
//! let info = RunInfo { command: "stay".into(), ..RunInfo::default() };
//! let mut recorder = Recorder::new(std::io::Cursor::new(Vec::new()), &info, &robot)?;
//! recorder.step(&robot);
//! let bytes = recorder.finish(&robot, &ferrobot_record::Outcome::default())?.into_inner();
//! let recording = read_recording(&bytes)?;
//! assert_eq!(recording.metadata["ferrobot"]["command"], "stay");
//! assert_eq!(recording.count("/odom"), 1);
//! # Ok::<(), ferrobot_record::RecordError>(())
//! ```
#![deny(missing_docs)]

mod error;
mod live;
mod read;
mod write;

pub use error::{RecordError, Result};
/// The Foxglove WebSocket server a [`LiveStream`] streams on.
pub use ferrobot_ros::FoxgloveServer;
pub use live::LiveStream;
pub use read::{ChannelSummary, RecordedMessage, Recording, first_difference, read_recording};
pub use write::{Outcome, Recorder, RunInfo, Tee, topics};

/// A good `BufWriter` capacity for a recording's file (1 MiB): the writer streams each chunk
/// straight into it, so with `BufWriter::new`'s 8 KiB a recording is a `write` system call
/// every 8 KiB (≈ 2.5 MB per simulated minute).
pub const WRITE_BUFFER_BYTES: usize = 1 << 20;
