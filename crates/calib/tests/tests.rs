//! The one integration-test binary of ferrobot-calib; each module is a file in `tests/tests/`.

#[path = "tests/camera.rs"]
mod camera;
#[path = "tests/file.rs"]
mod file;
#[path = "tests/ft.rs"]
mod ft;
#[path = "tests/hand_eye.rs"]
mod hand_eye;
#[path = "tests/pipeline.rs"]
mod pipeline;
