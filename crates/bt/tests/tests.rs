//! The crate's one integration-test binary; modules live in `tests/tests/`.

#[path = "tests/common.rs"]
mod common;
#[path = "tests/controls.rs"]
mod controls;
#[path = "tests/data_files.rs"]
mod data_files;
#[path = "tests/decorators.rs"]
mod decorators;
#[allow(dead_code)]
#[path = "../examples/delivery_robot.rs"]
mod delivery_robot;
#[path = "tests/examples.rs"]
mod examples;
#[path = "tests/fsm.rs"]
mod fsm;
#[path = "tests/loggers.rs"]
mod loggers;
#[path = "tests/mocks.rs"]
mod mocks;
#[path = "tests/nav2.rs"]
mod nav2;
#[path = "tests/ports.rs"]
mod ports;
#[path = "tests/properties.rs"]
mod properties;
#[path = "tests/scripting.rs"]
mod scripting;
#[allow(dead_code)]
#[path = "../examples/search_and_rescue.rs"]
mod search_and_rescue;
#[path = "tests/xml_loading.rs"]
mod xml_loading;
