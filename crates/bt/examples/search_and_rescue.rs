//! The tutorial's search-and-rescue drone: a safety layer first (land at once on high wind,
//! return to base when the battery is under 20 %), then patrol a grid, hover to confirm a heat
//! signature, drop supplies and mark the coordinates. Run with
//! `cargo run -p ferrobot-bt --example search_and_rescue`.

use ferrobot_bt::{
    BehaviorTreeFactory, Blackboard, BtError, Clock, NodeContext, NodeStatus, PortModel, StatefulAction,
};
use std::sync::{Arc, Mutex};

const TREE: &str = r#"
<root BTCPP_format="4" main_tree_to_execute="Drone">
  <BehaviorTree ID="Drone">
    <ReactiveFallback name="SafetyFirst">
      <Sequence name="WindSafety">
        <IsWindHigh max_wind_mps="12"/>
        <LandNow/>
      </Sequence>
      <Sequence name="BatterySafety">
        <ScriptCondition code="battery < 20"/>
        <ReturnToBase name="ReturnLowBattery"/>
      </Sequence>
      <SubTree ID="Mission" _autoremap="true"/>
    </ReactiveFallback>
  </BehaviorTree>
  <BehaviorTree ID="Mission">
    <Sequence>
      <ForceSuccess>
        <KeepRunningUntilFailure>
          <Sequence name="SearchStep">
            <PatrolToNextHeatSignature cell="{cell}"/>
            <Fallback>
              <Sequence name="Rescue">
                <HoverAndConfirm cell="{cell}"/>
                <DropSupplies cell="{cell}"/>
                <MarkCoordinates cell="{cell}"/>
              </Sequence>
              <AlwaysSuccess name="FalsePositive"/>
            </Fallback>
          </Sequence>
        </KeepRunningUntilFailure>
      </ForceSuccess>
      <ReturnToBase name="MissionComplete"/>
    </Sequence>
  </BehaviorTree>
</root>"#;

/// Grid side (cells); cells are 10 m apart.
const GRID: i64 = 4;
/// Battery used per cell flown (%).
const BATTERY_PER_MOVE: f64 = 3.0;

/// The simulated world and drone.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    /// Cells with a heat signature that is a survivor.
    pub survivors: Vec<(i64, i64)>,
    /// Cells with a heat signature that is not (a sun-warmed rock).
    pub hot_rocks: Vec<(i64, i64)>,
    /// Wind speed by tick: from `wind_gust.0` on, the wind is `wind_gust.1` m/s.
    pub wind_gust: Option<(u64, f64)>,
    /// Battery at take-off (%).
    pub battery_percent: f64,
}

/// What the drone did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outcome {
    /// How the flight ended: "landed", "returned: battery" or "returned: mission complete".
    pub ending: String,
    /// Marked survivor positions (m, x east / y north of the grid origin).
    pub marked_m: Vec<(f64, f64)>,
    /// Cells where supplies were dropped.
    pub supplies: Vec<(i64, i64)>,
    /// Heat signatures the camera rejected.
    pub false_positives: Vec<(i64, i64)>,
    /// Cells flown.
    pub moves: usize,
    /// Battery at the end (%).
    pub battery_percent: f64,
    /// Whether a running patrol was halted by the safety layer.
    pub patrol_halted: bool,
}

struct Drone {
    world: World,
    outcome: Outcome,
    wind_mps: f64,
}

/// Lawn-mower order over the grid.
fn cell(step: usize) -> Option<(i64, i64)> {
    let step = step as i64;
    if step >= GRID * GRID {
        return None;
    }
    let (row, i) = (step / GRID, step % GRID);
    Some((if row % 2 == 0 { i } else { GRID - 1 - i }, row))
}

fn encode(c: (i64, i64)) -> String {
    format!("{};{}", c.0, c.1)
}

fn decode(text: &str) -> (i64, i64) {
    let (x, y) = text.split_once(';').unwrap_or(("0", "0"));
    (x.parse().unwrap_or(0), y.parse().unwrap_or(0))
}

type Shared = Arc<Mutex<Drone>>;

/// Flies one cell per tick until a cell with a heat signature; FAILURE when the grid is done.
struct Patrol(Shared);

impl Patrol {
    fn step(&mut self, ctx: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> {
        let mut d = self.0.lock().unwrap();
        let Some(next) = cell(d.outcome.moves) else { return Ok(NodeStatus::Failure) };
        d.outcome.moves += 1;
        d.outcome.battery_percent -= BATTERY_PER_MOVE;
        ctx.blackboard().set("battery", d.outcome.battery_percent.into())?;
        if d.world.survivors.contains(&next) || d.world.hot_rocks.contains(&next) {
            ctx.set_output("cell", encode(next))?;
            return Ok(NodeStatus::Success);
        }
        Ok(NodeStatus::Running)
    }
}

impl StatefulAction for Patrol {
    fn on_start(&mut self, ctx: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> {
        self.step(ctx)
    }
    fn on_running(&mut self, ctx: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> {
        self.step(ctx)
    }
    fn on_halted(&mut self, _: &mut NodeContext<'_, '_>) {
        self.0.lock().unwrap().outcome.patrol_halted = true;
    }
}

/// Takes `ticks` ticks, then calls `done`.
struct Timed<F: FnMut(&mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> + Send> {
    ticks: u32,
    left: u32,
    done: F,
}

impl<F: FnMut(&mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> + Send> StatefulAction for Timed<F> {
    fn on_start(&mut self, _: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> {
        self.left = self.ticks;
        Ok(NodeStatus::Running)
    }
    fn on_running(&mut self, ctx: &mut NodeContext<'_, '_>) -> Result<NodeStatus, BtError> {
        self.left -= 1;
        if self.left > 0 { Ok(NodeStatus::Running) } else { (self.done)(ctx) }
    }
    fn on_halted(&mut self, _: &mut NodeContext<'_, '_>) {}
}

fn factory(drone: &Shared) -> BehaviorTreeFactory {
    let mut f = BehaviorTreeFactory::new();
    let cell_in = || [PortModel::input::<String>("cell")];
    let d = drone.clone();
    f.register_simple_condition("IsWindHigh", [PortModel::input::<f64>("max_wind_mps")], move |ctx| {
        Ok(d.lock().unwrap().wind_mps > ctx.get_input::<f64>("max_wind_mps")?)
    });
    let d = drone.clone();
    f.register_stateful_action("PatrolToNextHeatSignature", [PortModel::output::<String>("cell")], move || {
        Patrol(d.clone())
    });
    let d = drone.clone();
    f.register_stateful_action("HoverAndConfirm", cell_in(), move || {
        let d = d.clone();
        Timed {
            ticks: 2,
            left: 0,
            done: move |ctx: &mut NodeContext<'_, '_>| {
                let c = decode(&ctx.get_input::<String>("cell")?);
                let mut d = d.lock().unwrap();
                if d.world.survivors.contains(&c) {
                    Ok(NodeStatus::Success)
                } else {
                    d.outcome.false_positives.push(c);
                    Ok(NodeStatus::Failure)
                }
            },
        }
    });
    let d = drone.clone();
    f.register_simple_action("DropSupplies", cell_in(), move |ctx| {
        d.lock().unwrap().outcome.supplies.push(decode(&ctx.get_input::<String>("cell")?));
        Ok(NodeStatus::Success)
    });
    let d = drone.clone();
    f.register_simple_action("MarkCoordinates", cell_in(), move |ctx| {
        let (x, y) = decode(&ctx.get_input::<String>("cell")?);
        d.lock().unwrap().outcome.marked_m.push((x as f64 * 10.0, y as f64 * 10.0));
        Ok(NodeStatus::Success)
    });
    let d = drone.clone();
    f.register_stateful_action("LandNow", std::iter::empty(), move || {
        let d = d.clone();
        Timed {
            ticks: 2,
            left: 0,
            done: move |_: &mut NodeContext<'_, '_>| {
                d.lock().unwrap().outcome.ending = "landed".into();
                Ok(NodeStatus::Success)
            },
        }
    });
    let d = drone.clone();
    f.register_stateful_action("ReturnToBase", std::iter::empty(), move || {
        let d = d.clone();
        Timed {
            ticks: 3,
            left: 0,
            done: move |ctx: &mut NodeContext<'_, '_>| {
                let why = if ctx.name() == "ReturnLowBattery" { "battery" } else { "mission complete" };
                d.lock().unwrap().outcome.ending = format!("returned: {why}");
                Ok(NodeStatus::Success)
            },
        }
    });
    f
}

/// Flies the mission in `world` and reports what happened.
pub fn fly(world: World) -> Result<Outcome, BtError> {
    let battery = world.battery_percent;
    let drone = Arc::new(Mutex::new(Drone {
        outcome: Outcome { battery_percent: battery, ..Outcome::default() },
        world,
        wind_mps: 3.0,
    }));
    let mut f = factory(&drone);
    f.register_behavior_tree_from_text(TREE)?;
    let mut tree = f.create_tree_with("Drone", Blackboard::new(), Clock::manual())?;
    tree.blackboard().set("battery", battery.into())?;
    let gust = drone.lock().unwrap().world.wind_gust;
    for tick in 0..200u64 {
        if let Some((from, speed)) = gust {
            if tick >= from {
                drone.lock().unwrap().wind_mps = speed;
            }
        }
        if tree.tick_exactly_once()? != NodeStatus::Running {
            break;
        }
    }
    let outcome = drone.lock().unwrap().outcome.clone();
    Ok(outcome)
}

/// The default world: a survivor at cell (1, 2), a hot rock at (3, 0).
pub fn world() -> World {
    World { survivors: vec![(1, 2)], hot_rocks: vec![(3, 0)], wind_gust: None, battery_percent: 100.0 }
}

fn main() -> Result<(), BtError> {
    let calm = fly(world())?;
    println!("calm, full battery: {calm:?}");
    let low = fly(World { battery_percent: 40.0, ..world() })?;
    println!("40% battery: {low:?}");
    let windy = fly(World { wind_gust: Some((3, 15.0)), ..world() })?;
    println!("gust at tick 3: {windy:?}");
    Ok(())
}
