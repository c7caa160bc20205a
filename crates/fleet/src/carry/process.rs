//! The carry's processes: the world with the beam, and the two carriers (leader, follower).

use std::time::{Duration, Instant};

use ferrobot_core::hardware::Command;
use ferrobot_core::robot::Robot;
use ferrobot_core::scene::SceneData;
use ferrobot_core::{Pose2, Vec2, normalize_angle};
use ferrobot_ros::msgs::std_msgs::StringMessage;
use ferrobot_ros::wire::Qos;
use ferrobot_ros::{Context, Frames, RobotNode, RobotState, RosRobot, RosRobotOptions};
use ferrobot_sim::World;
use serde::Serialize;

use super::*;
use crate::drive::{robot_error, stop};
use crate::protocol::now_s;

/// A partner not heard from for this long has stopped (s).
const PARTNER_SILENT_S: f64 = 2.0;

/// How the carry world runs.
#[derive(Clone, Debug)]
pub struct WorldOptions {
    /// The leader's robot (index into the world's robots): the beam's `+` end.
    pub leader: usize,
    /// The follower's robot: the beam's `-` end.
    pub follower: usize,
    /// The beam.
    pub beam: Beam,
    /// A `cmd_vel` older than this is dropped and the robot stops (s).
    pub cmd_timeout_s: f64,
    /// Stop after this many simulated seconds (none: run until killed).
    pub duration_s: Option<f64>,
}

/// The beam's contact with a wall: discs of the beam's half-width (2 cm) every 5 cm along it,
/// outside the robots' bodies.
fn beam_touches_wall(world: &World, a: Vec2, b: Vec2, radius_m: f64) -> bool {
    let length = a.distance(b);
    if length <= 2.0 * radius_m {
        return false;
    }
    let n = (length / 0.05).ceil() as usize;
    (0..=n).any(|k| {
        let s = length * k as f64 / n as f64;
        if s < radius_m || s > length - radius_m {
            return false;
        }
        let p = Vec2::new(a.x + (b.x - a.x) * s / length, a.y + (b.y - a.y) * s / length);
        !world.is_free_of_statics(p, 0.02)
    })
}

/// The carry world's loop: every robot of `world` on ROS 2 under `/<name>` (odometry, tf,
/// scans, the map; `cmd_vel` with a watchdog), as `ferrobot sim ros --namespaced` serves them,
/// and the beam on the leader's and the follower's robots, checked against their true poses
/// after every step and published on [`BEAM_TOPIC`]. Paced to the wall clock (never catching
/// up in a burst). Returns the last
/// beam state (with [`WorldOptions::duration_s`]); runs until killed otherwise.
///
/// No LiDAR safety filter stands between `cmd_vel` and the wheels (`sim ros` has one): it would
/// stop one end of the pair alone near the door, and the pair's plan keeps its own clearance.
pub fn run_carry_world(context: &Context, mut world: World, options: WorldOptions) -> Result<BeamState> {
    let count = world.robots.len();
    for (which, i) in [("leader", options.leader), ("follower", options.follower)] {
        if i >= count {
            return Err(FleetError::Parameter {
                name: "carry",
                message: format!("the {which}'s robot {i} is not in world `{}` ({count} robots)", world.name),
            });
        }
    }
    let (li, fi) = (options.leader, options.follower);
    let pose_of = |w: &World, i: usize| w.robots[i].pose;
    let first = options.beam.check(pose_of(&world, li), pose_of(&world, fi)).map_err(|why| FleetError::Parameter {
        name: "carry",
        message: format!(
            "robots {} and {} of world `{}` do not start holding the beam: {why}",
            world.robots[li].spec.name, world.robots[fi].spec.name, world.name
        ),
    })?;
    let node = context.node("/", WORLD_NODE)?;
    let beam_out = node.publisher::<StringMessage>(BEAM_TOPIC, Qos::reliable(10))?;
    let mut nodes = Vec::with_capacity(count);
    for (i, robot) in world.robots.iter().enumerate() {
        let name = if robot.spec.name.is_empty() { format!("robot_{i}") } else { robot.spec.name.clone() };
        nodes.push(RobotNode::new(context, &name, &format!("/{name}"), Frames::with_prefix(&name))?);
    }
    let grid = ferrobot_ros::bridge::scene_occupancy(&world, 0.05, 0.0);
    for node in &nodes {
        node.publish_map(&grid)?;
    }
    let step_s = world.step_s;
    let scan_every = ((0.1 / step_s).round() as u64).max(1);
    let cmd_timeout_ns = (options.cmd_timeout_s * 1e9) as i64;
    let mut last_cmd: Vec<Option<(Command, i64)>> = vec![None; count];
    let radius = world.robots[li].spec.radius_m;
    let mut state = BeamState {
        stamp_s: now_s(),
        sim_time_s: 0.0,
        held: true,
        dropped: None,
        reading: first,
        max_spacing_error_m: first.spacing_error_m.abs(),
        max_heading_difference_rad: first.heading_difference_rad,
        collisions: 0,
        pose: [0.0; 3],
    };
    let mut beam_contacts = 0u64;
    let mut beam_touching = false;
    let mut start = Instant::now();
    let mut paced_from_s = 0.0;
    let steps_total = options.duration_s.map(|d| (d / step_s).round() as u64);
    let mut step = 0u64;
    eprintln!(
        "carry world: {} robots on ROS 2, the beam on {} and {}",
        count,
        nodes[li].node().fqn(),
        nodes[fi].node().fqn()
    );
    while steps_total.is_none_or(|total| step < total) {
        let now_ns = ferrobot_ros::wire::system_time_ns();
        for (i, node) in nodes.iter().enumerate() {
            if let Some(cmd) = node.take_cmd_vel() {
                last_cmd[i] = Some(cmd);
            }
            let command = match last_cmd[i] {
                Some((command, at)) if now_ns - at <= cmd_timeout_ns => command,
                _ => Command::STOP,
            };
            world.set_command(i, command);
        }
        world.step();
        step += 1;
        let t = world.time_s();
        for (i, node) in nodes.iter().enumerate() {
            let robot = &world.robots[i];
            node.publish_state(&RobotState {
                time_s: t,
                pose: robot.pose,
                odometry: robot.odometry,
                velocity: robot.velocity,
            })?;
            if step.is_multiple_of(scan_every)
                && let Some(scan) = world.laser_scan(i)
            {
                node.publish_scan(&scan, scan_every as f64 * step_s)?;
            }
        }
        // The beam, from the true poses.
        let (a, b) = (pose_of(&world, li), pose_of(&world, fi));
        let (pa, pb) = (Vec2::new(a.x, a.y), Vec2::new(b.x, b.y));
        state.reading = options.beam.reading(a, b);
        state.pose = [0.5 * (a.x + b.x), 0.5 * (a.y + b.y), (a.y - b.y).atan2(a.x - b.x)];
        if state.held {
            match options.beam.check(a, b) {
                Ok(r) => {
                    state.max_spacing_error_m = state.max_spacing_error_m.max(r.spacing_error_m.abs());
                    state.max_heading_difference_rad = state.max_heading_difference_rad.max(r.heading_difference_rad);
                    let touching = beam_touches_wall(&world, pa, pb, radius);
                    beam_contacts += u64::from(touching && !beam_touching);
                    beam_touching = touching;
                }
                Err(why) => {
                    eprintln!("carry world: {why} at {t:.2} s");
                    state.held = false;
                    state.dropped = Some(why);
                }
            }
        }
        state.collisions = world.collisions() + beam_contacts;
        state.sim_time_s = t;
        state.stamp_s = now_s();
        if let Ok(data) = serde_json::to_string(&state) {
            beam_out.publish(&StringMessage { data })?;
        }
        // Paced to the wall clock, but a world that fell behind (a busy machine) does not catch
        // up in a burst of steps on stale commands: it takes the delay and goes on from now, so
        // the carriers' control never lags the world by more than a step.
        let due = Duration::from_secs_f64(t - paced_from_s);
        match due.checked_sub(start.elapsed()) {
            Some(wait) => std::thread::sleep(wait),
            None if start.elapsed() > due + Duration::from_secs_f64(step_s) => {
                start = Instant::now();
                paced_from_s = t;
            }
            None => {}
        }
    }
    Ok(state)
}

/// How a carrier process runs.
#[derive(Clone, Debug)]
pub struct CarrierOptions {
    /// Its robot (topics under `/<robot>`).
    pub robot: String,
    /// The other carrier's robot.
    pub partner: String,
    /// Leader or follower.
    pub role: Role,
    /// Where the beam's centre goes (the leader's; the follower follows).
    pub goal: Option<Vec2>,
    /// What the robot knows of the world beforehand (the leader plans in it).
    pub prior: SceneData,
    /// Footprint radius (m).
    pub radius_m: f64,
    /// Control period (s).
    pub step_s: f64,
    /// The beam.
    pub beam: Beam,
    /// The pair's speed limits.
    pub limits: PairLimits,
    /// The planner's seed.
    pub seed: u64,
    /// Give up when the partner or the world has not been heard for this long (s).
    pub join_timeout_s: f64,
    /// Give up this long after the start of the motion (s).
    pub time_limit_s: f64,
}

/// How a carrier process ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CarrierSummary {
    /// The robot.
    pub robot: String,
    /// Its last phase.
    pub phase: Phase,
}

/// What a carrier hears of the others.
struct Ears {
    partner_node: String,
    watch: ferrobot_ros::NodeWatch,
    partner_seen: bool,
    partner_lost: bool,
    partner: Option<(CarrierState, Instant)>,
    beam: Option<BeamState>,
}

impl Ears {
    fn listen(
        &mut self,
        partner_states: &ferrobot_ros::Subscription<StringMessage>,
        beams: &ferrobot_ros::Subscription<StringMessage>,
    ) {
        for event in self.watch.drain() {
            if event.node.node == self.partner_node {
                if event.alive {
                    self.partner_seen = true;
                } else if self.partner_seen {
                    self.partner_lost = true;
                }
            }
        }
        for r in partner_states.drain() {
            if let Ok(s) = serde_json::from_str::<CarrierState>(&r.message.data) {
                self.partner = Some((s, Instant::now()));
            }
        }
        for r in beams.drain() {
            if let Ok(s) = serde_json::from_str::<BeamState>(&r.message.data) {
                self.beam = Some(s);
            }
        }
    }

    /// Why the pair must stop, if it must: the partner's token vanished, it went silent, it
    /// stopped, or the beam fell.
    fn trouble(&self, partner: &str) -> Option<String> {
        if self.partner_lost {
            return Some(format!("carry: {partner} lost: its liveliness token vanished"));
        }
        if let Some((s, at)) = &self.partner {
            if let Phase::Failed(why) = &s.phase {
                return Some(why.clone());
            }
            if at.elapsed().as_secs_f64() > PARTNER_SILENT_S {
                return Some(format!(
                    "carry: {partner} stopped: no state heard from it for {:.1} s",
                    at.elapsed().as_secs_f64()
                ));
            }
        }
        if let Some(why) = self.beam.as_ref().and_then(|b| b.dropped.clone()) {
            return Some(format!("carry: {why}"));
        }
        None
    }
}

/// The robot's map-frame velocity and turn rate.
fn velocity_of(robot: &RosRobot) -> [f64; 3] {
    let v = robot.velocity();
    let th = robot.pose().theta;
    [v.vx * th.cos() - v.vy * th.sin(), v.vx * th.sin() + v.vy * th.cos(), v.omega]
}

/// A carrier process's loop. The leader waits for the follower and the world, plans the
/// pair's path from the beam's pose (the midpoint of the two robots, its axis from the
/// follower to the leader) to the goal, then drives its end of the timed plan, advancing plan
/// time more slowly (down to a halt) while the follower lags; the follower drives to its slot
/// one beam length behind the leader along the planned axis, with the leader's heading, from
/// the leader's published state. Either stops, says why on its topic and returns when the
/// other's liveliness token vanishes, the other stops or goes silent, or the beam falls.
pub fn run_carrier(context: &Context, options: CarrierOptions) -> Result<CarrierSummary> {
    let node = context.node("/", &carrier_node_name(&options.robot))?;
    let (mine, theirs) = match options.role {
        Role::Leader => (LEADER_TOPIC, FOLLOWER_TOPIC),
        Role::Follower => (FOLLOWER_TOPIC, LEADER_TOPIC),
    };
    let out = node.publisher::<StringMessage>(mine, Qos::reliable(10))?;
    let partner_states = node.subscription::<StringMessage>(theirs, Qos::reliable(100))?;
    let beams = node.subscription::<StringMessage>(BEAM_TOPIC, Qos::reliable(100))?;
    let mut ears = Ears {
        partner_node: carrier_node_name(&options.partner),
        watch: context.watch_nodes()?,
        partner_seen: false,
        partner_lost: false,
        partner: None,
        beam: None,
    };
    let mut ros_options = RosRobotOptions::new(&options.robot, &format!("/{}", options.robot));
    ros_options.radius_m = options.radius_m;
    ros_options.step_s = options.step_s;
    ros_options.connect_timeout = Duration::from_secs(30);
    let mut robot = RosRobot::connect(context, ros_options, options.prior.clone())?;
    let beam = options.beam;
    let mut state = CarrierState {
        robot: options.robot.clone(),
        stamp_s: now_s(),
        phase: Phase::Waiting,
        pose: [0.0; 3],
        axis: [0.0; 2],
        velocity: [0.0; 3],
        heading: 0.0,
        follower_feed_forward: [0.0; 2],
        progress_s: [0.0; 2],
        elapsed_s: None,
        plan: None,
    };
    let begun = Instant::now();
    let mut trajectory: Option<PairTrajectory> = None;
    let mut tau = 0.0;
    let mut moving_since: Option<Instant> = None;
    let mut settled_since: Option<Instant> = None;
    let publish = |state: &mut CarrierState, robot: &RosRobot| {
        let p = robot.pose();
        state.pose = [p.x, p.y, p.theta];
        state.stamp_s = now_s();
        if options.role == Role::Follower {
            state.velocity = velocity_of(robot);
        }
        if let Ok(data) = serde_json::to_string(state) {
            let _ = out.publish(&StringMessage { data });
        }
    };
    let finish = |state: &mut CarrierState, robot: &mut RosRobot, phase: Phase| -> CarrierSummary {
        stop(robot);
        state.phase = phase;
        state.velocity = [0.0; 3];
        state.follower_feed_forward = [0.0; 2];
        // Said a few times: a lost message must not leave the other driving.
        for _ in 0..5 {
            publish(state, robot);
            std::thread::sleep(Duration::from_millis(50));
        }
        CarrierSummary { robot: options.robot.clone(), phase: state.phase.clone() }
    };
    loop {
        ears.listen(&partner_states, &beams);
        if let Some(why) = ears.trouble(&options.partner) {
            eprintln!("carrier {}: {why}", options.robot);
            return Ok(finish(&mut state, &mut robot, Phase::Failed(why)));
        }
        let waited = begun.elapsed().as_secs_f64();
        if state.phase == Phase::Waiting && waited > options.join_timeout_s {
            let missing = if ears.partner.is_none() { options.partner.as_str() } else { "the carry world" };
            let why = format!("carry: {missing} not heard within {:.0} s", options.join_timeout_s);
            return Ok(finish(&mut state, &mut robot, Phase::Failed(why)));
        }
        if moving_since.is_some_and(|t| t.elapsed().as_secs_f64() > options.time_limit_s) {
            let why = format!("carry: the beam was not at the goal after {:.0} s", options.time_limit_s);
            return Ok(finish(&mut state, &mut robot, Phase::Failed(why)));
        }
        let pose = robot.pose();
        let mut command = Command::STOP;
        match options.role {
            Role::Leader => {
                let partner = ears.partner.as_ref().map(|(s, _)| s.clone());
                if trajectory.is_none()
                    && let (Some(partner), Some(_)) = (&partner, &ears.beam)
                {
                    let f = partner.pose;
                    let axis = (pose.y - f[1]).atan2(pose.x - f[0]);
                    let start = Pose2::new(0.5 * (pose.x + f[0]), 0.5 * (pose.y + f[1]), axis);
                    let goal = options.goal.ok_or_else(|| FleetError::Parameter {
                        name: "carry",
                        message: "the leader needs a goal".into(),
                    })?;
                    let planning = Instant::now();
                    let path = match plan_pair(&options.prior, &beam, options.radius_m, start, goal, options.seed) {
                        Ok(path) => path,
                        Err(e) => return Ok(finish(&mut state, &mut robot, Phase::Failed(format!("carry: {e}")))),
                    };
                    let t = PairTrajectory::new(&path, pose.theta, &options.limits)?;
                    state.plan = Some(PlanSummary {
                        length_m: t.length_m(),
                        turning_rad: t.turning_rad(),
                        pieces: t.kinds().len(),
                        duration_s: t.duration_s(),
                        planning_s: planning.elapsed().as_secs_f64(),
                    });
                    eprintln!(
                        "carrier {}: planned {} pieces ({:?}), {:.2} m, {:.2} rad, {:.1} s",
                        options.robot,
                        t.kinds().len(),
                        t.kinds(),
                        t.length_m(),
                        t.turning_rad(),
                        t.duration_s()
                    );
                    state.progress_s = [0.0, t.duration_s()];
                    trajectory = Some(t);
                    state.phase = Phase::Moving;
                    moving_since = Some(Instant::now());
                }
                if let (Some(t), Some(partner)) = (&trajectory, &partner) {
                    // The follower where it is now (its state moved on by its velocity).
                    let dt = (now_s() - partner.stamp_s).clamp(0.0, 0.2);
                    let f = Vec2::new(
                        partner.pose[0] + partner.velocity[0] * dt,
                        partner.pose[1] + partner.velocity[1] * dt,
                    );
                    let f_heading = partner.pose[2] + partner.velocity[2] * dt;
                    let spacing = (f.distance(Vec2::new(pose.x, pose.y)) - beam.length_m).abs();
                    let heading = normalize_angle(pose.theta - f_heading).abs();
                    let reference = t.sample(tau).end(&beam, 1.0);
                    let own = Vec2::new(pose.x, pose.y).distance(Vec2::new(reference.pose.x, reference.pose.y));
                    // Plan time runs at full rate while both ends hold, slows as the spacing
                    // error passes 1 cm (or the headings 0.06 rad, or the leader lags its own
                    // reference by 2 cm), and stops at 3 cm (0.14 rad, 4 cm).
                    let ramp = |x: f64, from: f64, to: f64| (1.0 - (x - from) / (to - from)).clamp(0.0, 1.0);
                    let rate = ramp(spacing, 0.01, 0.03) * ramp(heading, 0.06, 0.14) * ramp(own, 0.02, 0.04);
                    tau = (tau + rate * options.step_s).min(t.duration_s());
                    let now = t.sample(tau);
                    let lead = now.end(&beam, 1.0);
                    let follow = now.end(&beam, -1.0);
                    let (v, w) = track(pose, lead.pose, rate * lead.forward, rate * lead.turn);
                    command = Command::new(v, w);
                    state.axis = [now.axis, rate * now.axis_rate];
                    state.heading = now.heading;
                    state.velocity = [rate * lead.velocity.x, rate * lead.velocity.y, rate * lead.turn];
                    state.follower_feed_forward = [rate * follow.forward, rate * follow.turn];
                    state.progress_s = [tau, t.duration_s()];
                    state.elapsed_s = moving_since.map(|m| m.elapsed().as_secs_f64());
                    if tau >= t.duration_s() {
                        let at_rest = own < 0.02 && spacing < 0.02 && heading < 0.05;
                        let since = *settled_since.get_or_insert_with(Instant::now);
                        if at_rest || since.elapsed().as_secs_f64() > 3.0 {
                            eprintln!("carrier {}: the beam is at the goal", options.robot);
                            return Ok(finish(&mut state, &mut robot, Phase::Done));
                        }
                    }
                }
            }
            Role::Follower => {
                if let Some((leader, _)) = &ears.partner {
                    if leader.phase == Phase::Done {
                        return Ok(finish(&mut state, &mut robot, Phase::Done));
                    }
                    if leader.phase == Phase::Moving {
                        state.phase = Phase::Moving;
                        // The leader where it is now, and its slot one beam length behind it.
                        let dt = (now_s() - leader.stamp_s).clamp(0.0, 0.2);
                        let lx = leader.pose[0] + leader.velocity[0] * dt;
                        let ly = leader.pose[1] + leader.velocity[1] * dt;
                        let heading = normalize_angle(leader.heading + leader.velocity[2] * dt);
                        let axis = leader.axis[0] + leader.axis[1] * dt;
                        let slot =
                            Pose2::new(lx - beam.length_m * axis.cos(), ly - beam.length_m * axis.sin(), heading);
                        let [forward, turn] = leader.follower_feed_forward;
                        let (v, w) = track(pose, slot, forward, turn);
                        command = Command::new(v, w);
                    }
                }
            }
        }
        if let Some(drive) = robot.drive() {
            drive.send_command(&command).map_err(robot_error)?;
        }
        if let Err(e) = robot.step() {
            let why = format!("carry: {} stopped: {e}", options.robot);
            return Ok(finish(&mut state, &mut robot, Phase::Failed(why)));
        }
        publish(&mut state, &robot);
    }
}
