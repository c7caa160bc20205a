//! The formation's processes: the follower's and the leader's loops on the wire, with what they
//! share (the robot over ROS 2, the states heard, the state published).

use super::*;
use crate::contacts::Contacts;
use crate::drive::{robot_error, stop};
use crate::protocol::now_s;

/// The robot's velocity in the map frame.
fn world_velocity(robot: &dyn Robot) -> Vec2 {
    let v = robot.velocity();
    let theta = robot.pose().theta;
    Vec2::new(v.vx * theta.cos() - v.vy * theta.sin(), v.vx * theta.sin() + v.vy * theta.cos())
}

/// Connects to robot `name` (topics under `/<name>`) over ROS 2.
fn connect_robot(context: &Context, name: &str, radius_m: f64, step_s: f64, prior: SceneData) -> Result<RosRobot> {
    let mut options = RosRobotOptions::new(name, &format!("/{name}"));
    options.radius_m = radius_m;
    options.step_s = step_s;
    options.connect_timeout = Duration::from_secs(30);
    Ok(RosRobot::connect(context, options, prior)?)
}

/// Members heard lately, by name (not `me`).
#[derive(Debug, Default)]
struct Heard {
    states: HashMap<String, (MemberState, Instant)>,
}

impl Heard {
    fn take(&mut self, state: MemberState, me: &str) {
        if state.robot != me {
            self.states.insert(state.robot.clone(), (state, Instant::now()));
        }
    }

    fn others(&mut self, keep_clear: &[[f64; 2]], radius_m: f64) -> Vec<Other> {
        self.states.retain(|_, (_, at)| at.elapsed().as_secs_f64() < STATE_STALE_S);
        let mut out: Vec<Other> = self
            .states
            .values()
            .map(|(s, _)| Other {
                position: Vec2::new(s.pose[0], s.pose[1]),
                velocity: Vec2::new(s.velocity[0], s.velocity[1]),
                radius_m: s.radius_m,
            })
            .collect();
        out.extend(keep_clear.iter().map(|p| Other {
            position: Vec2::new(p[0], p[1]),
            velocity: Vec2::new(0.0, 0.0),
            radius_m,
        }));
        out
    }
}

/// How a follower process reaches its robot.
#[derive(Clone, Debug)]
pub struct FollowerOptions {
    /// The robot's name (its topics live under `/<name>`).
    pub robot: String,
    /// What the robot knows of the world beforehand.
    pub prior: SceneData,
    /// Footprint radius (m).
    pub radius_m: f64,
    /// Control period (s).
    pub step_s: f64,
    /// The formation's tolerance (m).
    pub tolerance_m: f64,
    /// Give up when no leader has been heard for this long after the start (s).
    pub leader_timeout_s: f64,
    /// How it drives to its slot.
    pub controller: FollowerController,
}

/// A follower's controller.
#[derive(Clone, Debug)]
pub enum FollowerController {
    /// The slot driver: a straight wish to the slot, ORCA against the other members' states,
    /// the LiDAR's veto ([`SlotDriver`]).
    Orca,
    /// A learned policy on the thesis's LiDAR observation, with the same arrival rule and veto
    /// ([`PolicyDriver`](super::PolicyDriver)), handing over to the slot driver within the
    /// second value's distance of the slot (m; 0: never).
    Policy(Box<ferrobot_swarm::SavedFormationPolicy>, f64),
}

/// The follower's driver, either kind.
enum Driver {
    Orca(SlotDriver),
    Policy(Box<super::PolicyDriver>),
}

impl Driver {
    fn reset(&mut self) {
        match self {
            Driver::Orca(d) => d.reset(),
            Driver::Policy(d) => d.reset(),
        }
    }
}

/// How a follower process ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FollowerSummary {
    /// The robot.
    pub robot: String,
    /// The last epoch it drove to.
    pub epoch: u32,
    /// Steps its LiDAR stopped it.
    pub scan_stops: u32,
    /// Why it stopped: the leader finished, or the leader's token vanished.
    pub reason: String,
}

/// Whether the leader is on the network, from its liveliness token.
struct LeaderWatch {
    watch: NodeWatch,
    seen: bool,
    gone_since: Option<Instant>,
}

impl LeaderWatch {
    fn update(&mut self) {
        for event in self.watch.drain() {
            if event.node.node == LEADER_NODE {
                self.seen |= event.alive;
                self.gone_since = if event.alive { None } else { Some(event.at) };
            }
        }
    }
}

/// A follower process's loop: connects to its robot, drives to the slot of the highest epoch
/// heard, avoiding the other members (ORCA from their states, lost robots from the target's
/// keep-clear list) and whatever its own LiDAR sees ahead, and publishes its state, until the
/// leader finishes or its liveliness token has been gone for 2 s.
pub fn run_follower(context: &Context, options: FollowerOptions) -> Result<FollowerSummary> {
    let node = context.node("/", &follower_node_name(&options.robot))?;
    let targets = node.subscription::<StringMessage>(TARGET_TOPIC, Qos::reliable(50))?;
    let states = node.subscription::<StringMessage>(STATE_TOPIC, Qos::reliable(500))?;
    let state_out = node.publisher::<StringMessage>(STATE_TOPIC, Qos::reliable(10))?;
    let mut leader = LeaderWatch { watch: context.watch_nodes()?, seen: false, gone_since: None };
    let mut robot = connect_robot(context, &options.robot, options.radius_m, options.step_s, options.prior.clone())?;
    let mut driver = match &options.controller {
        FollowerController::Orca => {
            Driver::Orca(SlotDriver::new(options.radius_m, options.tolerance_m, options.step_s))
        }
        FollowerController::Policy(saved, handover_m) => {
            let mut d = super::PolicyDriver::new(saved, options.radius_m, options.tolerance_m, options.step_s);
            d.handover_m = *handover_m;
            Driver::Policy(Box::new(d))
        }
    };
    let mut heard = Heard::default();
    let mut path = PathLength::default();
    let mut target: Option<FormationTarget> = None;
    let mut slot: Option<Vec2> = None;
    let mut scan_stops = 0u32;
    let mut last_state: Option<Instant> = None;
    let started = Instant::now();
    let summary = |epoch: u32, scan_stops: u32, reason: &str| FollowerSummary {
        robot: options.robot.clone(),
        epoch,
        scan_stops,
        reason: reason.to_string(),
    };
    loop {
        leader.update();
        for r in targets.drain() {
            let Ok(t) = serde_json::from_str::<FormationTarget>(&r.message.data) else { continue };
            if target.as_ref().is_none_or(|old| t.epoch >= old.epoch) {
                let mine = t.slots.iter().find(|s| s.robot == options.robot).map(|s| Vec2::new(s.slot[0], s.slot[1]));
                if mine != slot {
                    driver.reset();
                    slot = mine;
                }
                target = Some(t);
            }
        }
        let epoch = target.as_ref().map_or(0, |t| t.epoch);
        if target.as_ref().is_some_and(|t| t.finished) {
            stop(&mut robot);
            return Ok(summary(epoch, scan_stops, "the leader finished"));
        }
        if leader.gone_since.is_some_and(|t| t.elapsed() > Duration::from_secs(2)) {
            stop(&mut robot);
            return Ok(summary(epoch, scan_stops, "the leader's liveliness token vanished"));
        }
        if !leader.seen && started.elapsed().as_secs_f64() > options.leader_timeout_s {
            stop(&mut robot);
            return Err(FleetError::Parameter {
                name: "leader",
                message: format!("no formation leader on the network after {:.0} s", options.leader_timeout_s),
            });
        }
        for r in states.drain() {
            if let Ok(s) = serde_json::from_str::<MemberState>(&r.message.data) {
                heard.take(s, &options.robot);
            }
        }
        let keep_clear = target.as_ref().map(|t| t.keep_clear.clone()).unwrap_or_default();
        let others = heard.others(&keep_clear, options.radius_m);
        let pose = robot.pose();
        let velocity = world_velocity(&robot);
        let scan = robot.last_scan();
        let decision = match &mut driver {
            Driver::Orca(d) => d.command(pose, velocity, slot, &others, scan.as_ref()),
            Driver::Policy(d) => d.command(pose, robot.velocity(), slot, scan.as_ref(), (velocity, &others)),
        };
        scan_stops += u32::from(decision.scan_stop);
        drive_and_step(&mut robot, &decision.command)?;
        path.add(robot.pose());
        if last_state.is_none_or(|t| t.elapsed().as_secs_f64() >= STATE_PERIOD_S) {
            last_state = Some(Instant::now());
            let pose = robot.pose();
            let v = world_velocity(&robot);
            let state = MemberState {
                path_m: path.metres,
                robot: options.robot.clone(),
                role: Role::Follower,
                stamp_s: now_s(),
                epoch,
                pose: [pose.x, pose.y, pose.theta],
                velocity: [v.x, v.y],
                radius_m: options.radius_m,
                slot: slot.map(|s| [s.x, s.y]),
                error_m: slot.map(|s| s.distance(Vec2::new(pose.x, pose.y))),
                arrived: decision.arrived,
                scan_stops,
                closest_ahead_m: decision.closest_ahead_m,
            };
            publish_state(&state_out, &state);
        }
    }
}

/// The length of a robot's path from its odometry, pose by pose.
#[derive(Debug, Default)]
struct PathLength {
    last: Option<Vec2>,
    metres: f64,
}

impl PathLength {
    fn add(&mut self, pose: Pose2) {
        let here = Vec2::new(pose.x, pose.y);
        if let Some(last) = self.last {
            self.metres += last.distance(here);
        }
        self.last = Some(here);
    }
}

/// Sends `command` to the robot's drive and advances one control step.
fn drive_and_step(robot: &mut RosRobot, command: &Command) -> Result<()> {
    if let Some(drive) = robot.drive() {
        drive.send_command(command).map_err(robot_error)?;
    }
    robot.step().map_err(robot_error)
}

/// Publishes a member's state; one lost is replaced a state period later.
fn publish_state(out: &Publisher<StringMessage>, state: &MemberState) {
    if let Ok(data) = serde_json::to_string(state) {
        let _ = out.publish(&StringMessage { data });
    }
}

/// How the leader process runs.
#[derive(Clone, Debug)]
pub struct LeaderOptions {
    /// The leader's own robot (its topics live under `/<name>`).
    pub robot: String,
    /// The follower robots.
    pub followers: Vec<String>,
    /// What it plans.
    pub spec: FormationSpec,
    /// What the robot knows of the world beforehand.
    pub prior: SceneData,
    /// Control period (s).
    pub step_s: f64,
    /// Wait this long for every follower to report (s).
    pub join_timeout_s: f64,
    /// Give up this long after the start (s).
    pub time_limit_s: f64,
}

/// A follower the leader lost.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LostFollower {
    /// The robot.
    pub robot: String,
    /// When its token vanished (s after the formation's start; negative: before it).
    pub lost_s: f64,
    /// The epoch the leader planned without it.
    pub epoch: u32,
}

/// What the leader measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeaderReport {
    /// Robots, the leader included.
    pub robots: usize,
    /// The shape.
    pub shape: String,
    /// The leader declared the formation complete.
    pub converged: bool,
    /// From hearing every follower to completion (or to giving up) (s, wall clock).
    pub time_s: f64,
    /// From the leader's start until it heard every follower (s): the processes' start-up.
    pub startup_s: f64,
    /// The leader's drive to the team's centroid (s), part of `time_s`.
    pub gather_s: f64,
    /// Largest distance of a live follower's reported pose from its slot at the end (m; none
    /// before the first plan).
    pub formation_error_m: Option<f64>,
    /// Contacts between members from their states (footprints overlapping by more than 1 cm),
    /// counted once until they part.
    pub collisions: u32,
    /// Smallest gap between two members' footprints over the run (m; none with no two heard).
    pub min_clearance_m: Option<f64>,
    /// Plans broadcast (1 + reassignments).
    pub epochs: u32,
    /// Followers lost (liveliness token gone) and the plan made without them.
    pub lost: Vec<LostFollower>,
    /// Live followers at the end.
    pub followers: usize,
    /// Steps the followers' LiDARs stopped them, summed from their last states.
    pub scan_stops: u32,
    /// Member states heard.
    pub states_heard: u64,
    /// How far each robot drove (m, from its odometry): the leader's own until it stopped, each
    /// follower's from its last state.
    pub path_m: BTreeMap<String, f64>,
    /// Why the run ended without completion.
    pub aborted: Option<String>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    Listening,
    Gathering,
    Monitoring,
}

/// The leader process's loop: drives its robot, waits for every follower, gathers at the
/// team's centroid, plans and broadcasts the slots, re-plans when a follower's liveliness token
/// vanishes, and returns when the formation is complete (or the time limit passes).
pub fn run_leader(context: &Context, options: LeaderOptions) -> Result<LeaderReport> {
    let node = context.node("/", LEADER_NODE)?;
    let target_out = node.publisher::<StringMessage>(TARGET_TOPIC, Qos::reliable(10))?;
    let states = node.subscription::<StringMessage>(STATE_TOPIC, Qos::reliable(1000))?;
    let state_out = node.publisher::<StringMessage>(STATE_TOPIC, Qos::reliable(10))?;
    let watch = context.watch_nodes()?;
    let radius = options.spec.radius_m;
    let mut robot = connect_robot(context, &options.robot, radius, options.step_s, options.prior.clone())?;
    let mut leader = FormationLeader::new(options.spec.clone(), &options.followers);
    let mut driver = SlotDriver::new(radius, options.spec.tolerance_m, options.step_s);
    let mut heard = Heard::default();
    let mut path = PathLength::default();
    let mut last_paths: BTreeMap<String, f64> = BTreeMap::new();
    let mut contacts = Contacts::new();
    let mut lost: Vec<LostFollower> = Vec::new();
    let mut phase = Phase::Listening;
    let begun = Instant::now();
    let mut started: Option<Instant> = None;
    let mut startup_s = 0.0;
    let mut gather_goal: Option<Vec2> = None;
    let mut gather_s = 0.0;
    // The gathering ends when the leader is there, or has not come 2 cm closer in 3 s (a
    // follower stands on the centroid): then it stands where it is, as the in-process one does.
    let mut best_gather = (f64::INFINITY, Instant::now());
    let mut last_target: Option<Instant> = None;
    let mut last_state: Option<Instant> = None;
    let mut states_heard = 0u64;
    let mut aborted = None;
    let mut converged: Option<f64> = None;
    let node_of: HashMap<String, String> =
        options.followers.iter().map(|f| (follower_node_name(f), f.clone())).collect();
    let elapsed = |started: Option<Instant>| started.map(|t| t.elapsed().as_secs_f64());
    loop {
        let here = robot.pose();
        let here_v = Vec2::new(here.x, here.y);
        let mut replan = false;
        for event in watch.drain() {
            if !event.alive
                && let Some(name) = node_of.get(&event.node.node)
                && leader.on_lost(name)
            {
                let lost_s = started
                    .map_or(-begun.elapsed().as_secs_f64(), |t| event.at.saturating_duration_since(t).as_secs_f64());
                eprintln!("formation leader: {name}'s liveliness token vanished ({lost_s:.2} s)");
                lost.push(LostFollower { robot: name.clone(), lost_s, epoch: 0 });
                heard.states.remove(name);
                replan |= phase == Phase::Monitoring;
            }
        }
        for r in states.drain() {
            let Ok(s) = serde_json::from_str::<MemberState>(&r.message.data) else { continue };
            states_heard += 1;
            if s.role == Role::Follower {
                last_paths.insert(s.robot.clone(), s.path_m);
            }
            leader.on_state(s.clone());
            heard.take(s, &options.robot);
        }
        let others = heard.others(&[], radius);
        let mut goal = None;
        match phase {
            Phase::Listening => {
                if leader.all_heard() {
                    started = Some(Instant::now());
                    startup_s = begun.elapsed().as_secs_f64();
                    gather_goal = Some(leader.centroid(here_v));
                    best_gather = (f64::INFINITY, Instant::now());
                    phase = Phase::Gathering;
                    eprintln!("formation leader: every follower heard after {startup_s:.2} s; gathering");
                } else if begun.elapsed().as_secs_f64() > options.join_timeout_s {
                    let missing: Vec<String> =
                        leader.live().into_iter().filter(|f| !heard.states.contains_key(f)).collect();
                    aborted = Some(format!(
                        "followers {} not heard within {:.0} s",
                        missing.join(", "),
                        options.join_timeout_s
                    ));
                }
            }
            Phase::Gathering => {
                let spot = gather_goal.unwrap_or(here_v);
                let d = here_v.distance(spot);
                if d < best_gather.0 - 0.02 {
                    best_gather = (d, Instant::now());
                }
                if d <= 0.5 * options.spec.tolerance_m || best_gather.1.elapsed() > Duration::from_secs(3) {
                    gather_s = elapsed(started).unwrap_or(0.0);
                    phase = Phase::Monitoring;
                    replan = true;
                } else {
                    goal = Some(spot);
                }
            }
            Phase::Monitoring => {}
        }
        if replan {
            if leader.live().is_empty() {
                aborted = Some("every follower was lost".into());
            } else {
                let epoch = leader.plan(here_v)?;
                for l in lost.iter_mut().filter(|l| l.epoch == 0) {
                    l.epoch = epoch;
                }
                eprintln!(
                    "formation leader: epoch {epoch}: {}",
                    leader
                        .slots()
                        .iter()
                        .map(|s| format!("{} → ({:.2}, {:.2})", s.robot, s.slot[0], s.slot[1]))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
                last_target = None;
            }
        }
        if phase == Phase::Monitoring && !replan && converged.is_none() {
            converged = leader.complete();
        }
        // Contacts, from the freshest states moved to one instant, and the leader's own pose.
        let t = now_s();
        let mut placed: Vec<(String, Vec2, f64)> = heard
            .states
            .values()
            .filter(|(s, _)| t - s.stamp_s < 0.5)
            .map(|(s, _)| {
                let dt = (t - s.stamp_s).max(0.0);
                (s.robot.clone(), Vec2::new(s.pose[0] + s.velocity[0] * dt, s.pose[1] + s.velocity[1] * dt), s.radius_m)
            })
            .collect();
        placed.push((options.robot.clone(), here_v, radius));
        contacts.measure(&placed);
        let done = converged.is_some() || aborted.is_some();
        let timed_out = begun.elapsed().as_secs_f64() > options.time_limit_s;
        let target = |finished: bool| FormationTarget {
            epoch: leader.epoch(),
            stamp_s: now_s(),
            elapsed_s: elapsed(started),
            shape: options.spec.shape_name.clone(),
            spacing_m: options.spec.spacing_m,
            leader: [here.x, here.y, here.theta],
            slots: leader.slots().to_vec(),
            keep_clear: leader.keep_clear().iter().map(|p| [p.x, p.y]).collect(),
            complete: converged.is_some(),
            finished,
        };
        if done || timed_out || last_target.is_none_or(|t| t.elapsed().as_secs_f64() >= TARGET_PERIOD_S) {
            last_target = Some(Instant::now());
            if let Ok(data) = serde_json::to_string(&target(done || timed_out)) {
                target_out.publish(&StringMessage { data })?;
            }
        }
        if done || timed_out {
            if timed_out && !done {
                aborted = Some(format!("the formation was not complete after {:.0} s", options.time_limit_s));
            }
            // Tell the followers a few more times that it is over (a lost message must not
            // leave one driving), then stop.
            for _ in 0..5 {
                std::thread::sleep(Duration::from_millis(100));
                if let Ok(data) = serde_json::to_string(&target(true)) {
                    target_out.publish(&StringMessage { data })?;
                }
            }
            stop(&mut robot);
            let scan_stops = heard.states.values().map(|(s, _)| s.scan_stops).sum();
            let mut path_m = last_paths.clone();
            path_m.insert(options.robot.clone(), path.metres);
            return Ok(LeaderReport {
                robots: options.followers.len() + 1,
                shape: options.spec.shape_name.clone(),
                converged: converged.is_some(),
                time_s: elapsed(started).unwrap_or(0.0),
                startup_s,
                gather_s,
                formation_error_m: Some(converged.unwrap_or_else(|| leader.formation_error()))
                    .filter(|e| e.is_finite()),
                collisions: contacts.collisions,
                min_clearance_m: Some(contacts.min_clearance_m).filter(|c| c.is_finite()),
                epochs: leader.epoch(),
                lost,
                followers: leader.live().len(),
                scan_stops,
                states_heard,
                path_m,
                aborted,
            });
        }
        let scan = robot.last_scan();
        let velocity = world_velocity(&robot);
        let decision = driver.command(here, velocity, goal, &others, scan.as_ref());
        drive_and_step(&mut robot, &decision.command)?;
        path.add(robot.pose());
        if last_state.is_none_or(|t| t.elapsed().as_secs_f64() >= STATE_PERIOD_S) {
            last_state = Some(Instant::now());
            let pose = robot.pose();
            let v = world_velocity(&robot);
            let state = MemberState {
                robot: options.robot.clone(),
                role: Role::Leader,
                stamp_s: now_s(),
                epoch: leader.epoch(),
                pose: [pose.x, pose.y, pose.theta],
                velocity: [v.x, v.y],
                radius_m: radius,
                slot: None,
                error_m: None,
                arrived: phase == Phase::Monitoring,
                scan_stops: 0,
                closest_ahead_m: decision.closest_ahead_m,
                path_m: path.metres,
            };
            publish_state(&state_out, &state);
        }
    }
}
