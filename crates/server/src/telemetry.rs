//! The world as the API shows it: `/api/v1/world`, `/api/v1/robots` and the WebSocket's state
//! frames, built on the worker thread from the robot's scene (world frame, metres, radians).

use ferrobot_core::hardware::Wrench;
use ferrobot_core::robot::{JointStates, Robot};
use ferrobot_core::scene::{RobotView, Scene};
use ferrobot_core::view3d::{MotionFrame, Pose3};
use ferrobot_core::{Pose2, Shape};
use ferrobot_task::WorldModel;
use serde_json::{Value, json};

/// A shape placed by a pose, as `{"type":"circle"|"box"|"polygon",…}`.
pub(crate) fn shape_json(shape: &Shape, pose: &Pose2) -> Value {
    match shape {
        Shape::Circle { radius } => json!({"type": "circle", "center": [pose.x, pose.y], "radius": radius}),
        Shape::Box { width, height } => {
            json!({"type": "box", "center": [pose.x, pose.y], "size": [width, height], "yaw": pose.theta})
        }
        Shape::Polygon { .. } => {
            let points: Vec<[f64; 2]> = shape.vertices(pose).iter().map(|p| [p.x, p.y]).collect();
            json!({"type": "polygon", "points": points})
        }
    }
}

/// Blocked cells of the world's grid map as boxes, one per horizontal run of blocked cells, so a
/// warehouse map of thousands of cells draws as a few hundred rectangles.
fn map_boxes(world: &dyn Scene) -> Vec<Value> {
    let Some(map) = world.static_map() else { return Vec::new() };
    let resolution = map.resolution();
    let yaw = map.origin().theta;
    let mut boxes = Vec::new();
    for y in 0..map.height() {
        let mut x = 0;
        while x < map.width() {
            if map.is_traversable(x, y) {
                x += 1;
                continue;
            }
            let start = x;
            while x < map.width() && !map.is_traversable(x, y) {
                x += 1;
            }
            let (x0, y0) = map.cell_to_world(start, y);
            let (x1, y1) = map.cell_to_world(x - 1, y);
            boxes.push(json!({
                "type": "box",
                "center": [(x0 + x1) / 2.0, (y0 + y1) / 2.0],
                "size": [(x - start) as f64 * resolution, resolution],
                "yaw": yaw,
            }));
        }
    }
    boxes
}

fn robot_name(robots: &[RobotView], index: Option<usize>) -> Value {
    index.and_then(|i| robots.get(i)).map_or(Value::Null, |r| Value::String(r.name.clone()))
}

fn holding(world: &dyn Scene, robot: usize) -> Value {
    world.objects().iter().find(|o| o.held_by == Some(robot)).map_or(Value::Null, |o| Value::String(o.name.clone()))
}

/// The parts of `/api/v1/world` that never move: bounds, obstacles, bins, floor lines, places.
pub(crate) fn world_static(world: &dyn Scene, model: &WorldModel) -> serde_json::Map<String, Value> {
    let mut obstacles: Vec<Value> = world.obstacles().iter().map(|o| shape_json(&o.shape, &o.pose)).collect();
    obstacles.extend(map_boxes(world));
    let bins: Vec<Value> = world
        .bins()
        .iter()
        .map(|b| json!({"name": b.name, "colour": b.colour, "shape": shape_json(&b.shape, &b.pose)}))
        .collect();
    let nodes: Vec<Value> = world
        .line_graph()
        .nodes
        .iter()
        .map(|n| json!({"name": n.name, "position": [n.position.x, n.position.y]}))
        .collect();
    let edges: Vec<[usize; 2]> = world.line_graph().edges.iter().map(|&(a, b)| [a, b]).collect();
    let places: Vec<Value> =
        model.places.iter().map(|p| json!({"name": p.name, "position": p.position, "kind": p.kind})).collect();
    let mut map = serde_json::Map::new();
    map.insert("name".into(), json!(world.name()));
    let b = world.bounds();
    map.insert("bounds".into(), json!({"min": [b.min.x, b.min.y], "max": [b.max.x, b.max.y]}));
    map.insert("obstacles".into(), Value::Array(obstacles));
    map.insert("bins".into(), Value::Array(bins));
    map.insert("line_graph".into(), json!({"nodes": nodes, "edges": edges}));
    map.insert("places".into(), Value::Array(places));
    map
}

/// The movable objects, full form, for `/api/v1/world`.
pub(crate) fn world_objects(world: &dyn Scene) -> Value {
    let robots = world.robots();
    Value::Array(
        world
            .objects()
            .iter()
            .map(|o| {
                json!({
                    "name": o.name,
                    "kind": o.kind,
                    "colour": o.colour,
                    "shape": shape_json(&o.shape, &o.pose),
                    "held_by": robot_name(&robots, o.held_by),
                })
            })
            .collect(),
    )
}

/// `/api/v1/robots`.
pub(crate) fn robots(world: &dyn Scene, estop: bool) -> Value {
    let robots: Vec<Value> = world
        .robots()
        .iter()
        .enumerate()
        .map(|(i, r)| {
            json!({
                "name": r.name,
                "pose": [r.pose.x, r.pose.y, r.pose.theta],
                "velocity": [r.velocity.vx, r.velocity.omega],
                "holding": holding(world, i),
                "estop": estop,
            })
        })
        .collect();
    json!({ "robots": robots })
}

/// One WebSocket state frame. The path is `planned` (what the task layer's last navigation
/// planned) for the task's robot, else the robot's own controller's path (a simulator's
/// pure-pursuit waypoints or floor-line route); empty when there is none.
pub(crate) fn state_frame(robot: &dyn Robot, estop: bool, planned: &[[f64; 2]]) -> Value {
    let world = robot.scene();
    let views = world.robots();
    let robots: Vec<Value> = views
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let scan = r.scan.as_ref().map_or(Value::Null, |lidar| {
                let ranges: Vec<Value> = lidar
                    .ranges_m
                    .iter()
                    .map(|&d| {
                        // No return is reported as the maximum range (or ∞); say so with null.
                        if d.is_finite() && d < lidar.range_max_m {
                            json!((d * 1000.0).round() / 1000.0)
                        } else {
                            Value::Null
                        }
                    })
                    .collect();
                json!({
                    "angle_min": lidar.angle_min_rad,
                    "angle_increment": lidar.angle_increment_rad,
                    "ranges": ranges,
                })
            });
            let path: Vec<[f64; 2]> = if i == robot.scene_index() && !planned.is_empty() {
                planned.to_vec()
            } else {
                r.path.iter().map(|p| [p.x, p.y]).collect()
            };
            json!({
                "name": r.name,
                "pose": [r.pose.x, r.pose.y, r.pose.theta],
                "scan": scan,
                "path": path,
                "holding": holding(world, i),
            })
        })
        .collect();
    let objects: Vec<Value> = world
        .objects()
        .iter()
        .map(|o| json!({"name": o.name, "position": [o.pose.x, o.pose.y], "held_by": robot_name(&views, o.held_by)}))
        .collect();
    let mut frame =
        json!({"type": "state", "t_s": robot.time_s(), "robots": robots, "objects": objects, "estop": estop});
    if let Some(poses) = robot.poses_3d() {
        put_3d(&mut frame, &poses, robot.joint_states().as_ref(), robot.wrench_reading());
    }
    frame
}

/// A frame's 3-D part: `poses3d`, `joints` and `wrench` (state and motion frames alike).
fn put_3d(frame: &mut Value, poses: &[Pose3], joints: Option<&JointStates>, wrench: Option<(Wrench, &str)>) {
    frame["poses3d"] = Value::Array(poses.iter().map(|p| json!(p.compact())).collect());
    frame["joints"] = joints.map_or(Value::Null, |j| {
        let r = |v: &[f64]| v.iter().map(|x| (x * 1e4).round() / 1e4).collect::<Vec<f64>>();
        json!({"names": j.names, "positions": r(&j.positions), "velocities": r(&j.velocities), "efforts": r(&j.efforts)})
    });
    frame["wrench"] = wrench.map_or(Value::Null, |(w, f)| {
        let r = |v: [f64; 3]| v.map(|x| (x * 1e3).round() / 1e3);
        json!({"frame": f, "force_n": r(w.force_n), "torque_nm": r(w.torque_nm)})
    });
}

/// The 3-D view's part of `/api/v1/world` (`scene3d`): every body with its shape and colour,
/// in the order of the frames' `poses3d`; `None` for a robot seen from above only.
pub(crate) fn scene3d(robot: &dyn Robot) -> Option<Value> {
    let bodies: Vec<Value> = robot
        .bodies_3d()?
        .iter()
        .map(|b| {
            let mut v = serde_json::to_value(b).unwrap_or(Value::Null);
            if let Some(face) = b.spine_face() {
                v["spine_face"] = json!(face);
            }
            v
        })
        .collect();
    Some(json!({"bodies": bodies, "frame": "world (REP-103: x forward, y left, z up; m)"}))
}

/// A WebSocket `motion` frame: the 3-D poses, joints and wrench at one instant of a motion that
/// runs inside one call of the robot (an arm's pick), between the worker's state frames.
pub(crate) fn motion_frame(frame: &MotionFrame) -> Value {
    let mut out = json!({"type": "motion", "t_s": frame.t_s});
    put_3d(&mut out, &frame.poses, frame.joints.as_ref(), frame.wrench.as_ref().map(|(w, f)| (*w, f.as_str())));
    out
}
