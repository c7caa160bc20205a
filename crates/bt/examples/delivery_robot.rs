//! The tutorial's delivery robot: check the battery, pick up, navigate, deliver — and fall back
//! to charging when the battery is low. Run with `cargo run -p ferrobot-bt --example delivery_robot`.

use ferrobot_bt::{
    BehaviorTreeFactory, Blackboard, BtError, Clock, NodeContext, NodeStatus, PortModel, StatefulAction,
};
use std::sync::{Arc, Mutex};
use std::time::Duration;

const TREE: &str = r#"
<root BTCPP_format="4" main_tree_to_execute="Delivery">
  <BehaviorTree ID="Delivery">
    <Fallback name="Root">
      <Sequence name="DeliveryMission">
        <BatteryOk min_percent="20"/>
        <PickUp/>
        <Navigate ticks="3" battery_cost="15"/>
        <Deliver/>
      </Sequence>
      <GoCharge/>
    </Fallback>
  </BehaviorTree>
</root>"#;

/// What the robot knows about itself.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotState {
    /// Battery charge (%).
    pub battery_percent: f64,
    /// Holding the package.
    pub has_package: bool,
    /// At the pickup point.
    pub at_pickup: bool,
    /// At the destination.
    pub at_destination: bool,
    /// Packages delivered so far.
    pub delivered: u32,
}

/// Driving takes several ticks: an asynchronous action.
struct Navigate {
    robot: Arc<Mutex<RobotState>>,
    ticks_left: u32,
}

impl StatefulAction for Navigate {
    fn on_start(&mut self, ctx: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> {
        self.ticks_left = ctx.get_input("ticks")?;
        Ok(NodeStatus::Running)
    }

    fn on_running(&mut self, ctx: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> {
        self.ticks_left -= 1;
        if self.ticks_left > 0 {
            return Ok(NodeStatus::Running);
        }
        let cost: f64 = ctx.get_input("battery_cost")?;
        let mut robot = self.robot.lock().unwrap();
        robot.at_destination = true;
        robot.battery_percent -= cost;
        Ok(NodeStatus::Success)
    }

    fn on_halted(&mut self, _: &mut NodeContext<'_, '_>) {}
}

fn factory(robot: &Arc<Mutex<RobotState>>) -> BehaviorTreeFactory {
    let mut f = BehaviorTreeFactory::new();
    let r = robot.clone();
    f.register_simple_condition("BatteryOk", [PortModel::input::<f64>("min_percent")], move |ctx| {
        Ok(r.lock().unwrap().battery_percent > ctx.get_input::<f64>("min_percent")?)
    });
    let r = robot.clone();
    f.register_simple_action("PickUp", std::iter::empty(), move |_| {
        let mut robot = r.lock().unwrap();
        if !robot.at_pickup {
            return Ok(NodeStatus::Failure);
        }
        robot.has_package = true;
        Ok(NodeStatus::Success)
    });
    let r = robot.clone();
    f.register_stateful_action(
        "Navigate",
        [PortModel::input::<u32>("ticks"), PortModel::input::<f64>("battery_cost")],
        move || Navigate { robot: r.clone(), ticks_left: 0 },
    );
    let r = robot.clone();
    f.register_simple_action("Deliver", std::iter::empty(), move |_| {
        let mut robot = r.lock().unwrap();
        if !(robot.has_package && robot.at_destination) {
            return Ok(NodeStatus::Failure);
        }
        robot.has_package = false;
        robot.delivered += 1;
        Ok(NodeStatus::Success)
    });
    let r = robot.clone();
    f.register_simple_action("GoCharge", std::iter::empty(), move |_| {
        r.lock().unwrap().battery_percent = 100.0;
        Ok(NodeStatus::Success)
    });
    f
}

/// One mission: the final status, root ticks, and the robot afterwards.
#[derive(Clone, Debug, PartialEq)]
pub struct Mission {
    /// What the tree returned.
    pub status: NodeStatus,
    /// Root ticks it took.
    pub ticks: u64,
    /// The robot afterwards.
    pub robot: RobotState,
}

/// Runs the tree once from `start` and returns what happened.
pub fn mission(start: RobotState) -> Result<Mission, BtError> {
    let robot = Arc::new(Mutex::new(start));
    let mut f = factory(&robot);
    f.register_behavior_tree_from_text(TREE)?;
    let mut tree = f.create_tree_with("Delivery", Blackboard::new(), Clock::manual())?;
    let status = tree.tick_while_running(Duration::from_millis(100))?;
    let robot = robot.lock().unwrap().clone();
    Ok(Mission { status, ticks: tree.tick_count(), robot })
}

/// The tutorial's two runs: battery 75 % at the pickup, then battery 10 %.
pub fn run() -> Result<(Mission, Mission), BtError> {
    let start =
        RobotState { battery_percent: 75.0, has_package: false, at_pickup: true, at_destination: false, delivered: 0 };
    let first = mission(start.clone())?;
    let second = mission(RobotState { battery_percent: 10.0, ..start })?;
    Ok((first, second))
}

fn main() -> Result<(), BtError> {
    let (first, second) = run()?;
    println!(
        "battery 75%: {} after {} ticks, battery now {}%, delivered {}",
        first.status, first.ticks, first.robot.battery_percent, first.robot.delivered
    );
    println!(
        "battery 10%: {} after {} ticks, battery now {}% (charged instead)",
        second.status, second.ticks, second.robot.battery_percent
    );
    Ok(())
}
