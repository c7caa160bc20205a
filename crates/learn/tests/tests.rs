//! The one integration-test binary of ferrobot-learn.

#[path = "tests/dqn.rs"]
mod dqn;
#[path = "tests/gridworld.rs"]
mod gridworld;
#[path = "tests/pick_and_sort.rs"]
mod pick_and_sort;
#[path = "tests/ppo.rs"]
mod ppo;
#[path = "tests/reinforce.rs"]
mod reinforce;
#[path = "tests/resume.rs"]
mod resume;
#[path = "tests/resume_deep.rs"]
mod resume_deep;
#[path = "tests/run.rs"]
mod run;
#[path = "tests/sac.rs"]
mod sac;
#[path = "tests/schedule.rs"]
mod schedule;
#[path = "tests/td3.rs"]
mod td3;
