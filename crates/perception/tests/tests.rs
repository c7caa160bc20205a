//! Integration tests of ferrobot-perception.

#[path = "tests/anomaly.rs"]
mod anomaly;
#[path = "tests/common.rs"]
mod common;
#[path = "tests/eval.rs"]
mod eval;
#[path = "tests/first_person.rs"]
mod first_person;
#[path = "tests/forest.rs"]
mod forest;
#[path = "tests/grasp.rs"]
mod grasp;
#[path = "tests/kmeans.rs"]
mod kmeans;
#[path = "tests/plane.rs"]
mod plane;
#[path = "tests/points.rs"]
mod points;
#[path = "tests/sim_camera.rs"]
mod sim_camera;
#[path = "tests/vision.rs"]
mod vision;
