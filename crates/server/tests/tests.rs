//! ferrobot-server's contract: every endpoint in-process (`Router` + `oneshot`) and over a real
//! socket, the JSON errors, the WebSocket, and the storage behaviour on SQLite and (when
//! `FERROBOT_TEST_POSTGRES_URL` is set) PostgreSQL.

#[path = "tests/api.rs"]
mod api;
#[path = "tests/arm.rs"]
mod arm;
#[path = "tests/books.rs"]
mod books;
#[path = "tests/common.rs"]
mod common;
#[path = "tests/fleet.rs"]
mod fleet;
#[path = "tests/gestures.rs"]
mod gestures;
#[path = "tests/layers.rs"]
mod layers;
#[path = "tests/monitoring.rs"]
mod monitoring;
#[path = "tests/planner.rs"]
mod planner;
#[path = "tests/recording.rs"]
mod recording;
#[path = "tests/socket.rs"]
mod socket;
#[path = "tests/speech.rs"]
mod speech;
#[path = "tests/startup.rs"]
mod startup;
#[path = "tests/storage.rs"]
mod storage;
