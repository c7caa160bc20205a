//! Integration tests of ferrobot-perception.

#[path = "tests/common.rs"]
mod common;
#[path = "tests/eval.rs"]
mod eval;
#[path = "tests/kmeans.rs"]
mod kmeans;
#[path = "tests/points.rs"]
mod points;
#[path = "tests/sim_camera.rs"]
mod sim_camera;
#[path = "tests/vision.rs"]
mod vision;
