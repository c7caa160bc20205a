//! ferrobot-voice's one integration-test binary.

mod audio;
mod speech;
mod text;
