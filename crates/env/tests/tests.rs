//! The one integration-test binary of ferrobot-env.

#[path = "tests/golden.rs"]
mod golden;
#[path = "tests/reach.rs"]
mod reach;
#[path = "tests/vector.rs"]
mod vector;
