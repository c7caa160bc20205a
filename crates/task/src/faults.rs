//! Faults to inject into a run, to show that recovery works: a detector that misses, a grasp
//! that slips, a corridor that gets blocked, a gripper force sensor that trips, a path planner
//! that gives up.

use serde::{Deserialize, Serialize};

use crate::error::TaskError;

/// Which faults a run injects. Written on the command line as `detector-miss:K`,
/// `grasp-fail:K`, `block-corridor`, `force-limit:K` and `planner-fail:K`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Faults {
    /// The detector misses the first K detections.
    pub detector_misses: u32,
    /// The first K grasps slip out of the gripper.
    pub grasp_failures: u32,
    /// A new obstacle appears across the robot's path during its first drive of 1.4 m or more.
    pub block_corridor: bool,
    /// The gripper's force sensor reads over the limit on the first K grasps.
    pub force_trips: u32,
    /// The path planner gives up on the first K plans (as a planner with a deadline does in a
    /// hard query), which the replan-via-waypoint recovery answers.
    #[serde(default)]
    pub planner_failures: u32,
}

impl Faults {
    /// Whether nothing is injected.
    pub fn is_none(&self) -> bool {
        *self == Faults::default()
    }

    /// Adds one fault written as on the command line (`grasp-fail:2`, `block-corridor`).
    pub fn add(&mut self, spec: &str) -> Result<(), TaskError> {
        let spec = spec.trim();
        let (name, count) = match spec.split_once(':') {
            Some((n, c)) => {
                let k = c.trim().parse::<u32>().map_err(|_| bad(spec, &format!("`{c}` is not a count")))?;
                (n.trim(), Some(k))
            }
            None => (spec, None),
        };
        match name {
            "detector-miss" | "detector_miss" => self.detector_misses = count.unwrap_or(1),
            "grasp-fail" | "grasp_fail" => self.grasp_failures = count.unwrap_or(1),
            "force-limit" | "force_limit" => self.force_trips = count.unwrap_or(1),
            "planner-fail" | "planner_fail" => self.planner_failures = count.unwrap_or(1),
            "block-corridor" | "block_corridor" => {
                if count.is_some() {
                    return Err(bad(spec, "block-corridor takes no count"));
                }
                self.block_corridor = true
            }
            _ => {
                return Err(bad(
                    spec,
                    "known faults: detector-miss:K, grasp-fail:K, block-corridor, force-limit:K, planner-fail:K",
                ));
            }
        }
        Ok(())
    }

    /// Parses a list of fault specs.
    pub fn parse(specs: &[String]) -> Result<Faults, TaskError> {
        let mut faults = Faults::default();
        for s in specs {
            faults.add(s)?;
        }
        Ok(faults)
    }
}

fn bad(spec: &str, message: &str) -> TaskError {
    TaskError::BadFault { spec: spec.to_string(), message: message.to_string() }
}

/// What is left of the injected faults during a run.
#[derive(Clone, Debug, Default)]
pub(crate) struct FaultState {
    pub detector_misses: u32,
    pub grasp_failures: u32,
    pub block_corridor: bool,
    pub force_trips: u32,
    pub planner_failures: u32,
}

impl FaultState {
    pub fn new(f: &Faults) -> FaultState {
        FaultState {
            detector_misses: f.detector_misses,
            grasp_failures: f.grasp_failures,
            block_corridor: f.block_corridor,
            force_trips: f.force_trips,
            planner_failures: f.planner_failures,
        }
    }

    /// Takes one unit of a counted fault: whether it fires now.
    pub fn take(counter: &mut u32) -> bool {
        if *counter > 0 {
            *counter -= 1;
            true
        } else {
            false
        }
    }
}
