//! The skills the behavior tree's leaves run, on top of [`Navigator`]: navigation, line
//! following, detection, pick, place, wait, stop, dock and (through [`crate::perceive`]) search.
//! Each is a small state machine advanced once per control step; the command it wants goes
//! through the safety monitor (see [`Exec::command`]).

use ferrobot_core::scene::Bin;
use ferrobot_core::{Command, CoreError, Vec2, normalize_angle};

use crate::navigate::{END_GAP_M, Navigator, Poll, approach_point, fmt_p, object_pos, pos, v};
use crate::planning_map::line_of_sight;
use crate::run_state::{Cause, Exec, SkillSpec};

/// Whether the robot works where it stands: an arm at a table, with no drive base. Its skills
/// neither approach nor back away; its arm reaches (or says it cannot), and it sees its
/// workspace from cameras of its own rather than from a viewpoint it drives to.
fn stationary(ex: &Exec) -> bool {
    !ex.robot.robot().capabilities().has(ferrobot_core::robot::Capability::Drive)
}

/// Time to back off after letting go (s); the retreat also ends after 0.1 m.
const RETREAT_S: f64 = 0.8;
/// How far inside a bin's edge an object is put down (m).
const BIN_MARGIN_M: f64 = 0.05;
/// Clearance between the robot's edge and an object it approaches (m).
const APPROACH_GAP_M: f64 = 0.075;
/// Control steps spent looking before the detector answers.
const DETECT_STEPS: u32 = 8;
/// Control steps the gripper takes to close.
const GRASP_STEPS: u32 = 6;
/// Farthest the detector sees an object (m).
const DETECT_RANGE_M: f64 = 3.0;

/// Standoff from an object's centre to stand at to grasp it (m).
fn grasp_standoff(ex: &Exec, object: usize) -> f64 {
    let radius = ex.radius_m();
    radius + ex.robot.limits().min_obstacle_m + APPROACH_GAP_M - 0.04
        + ex.scene().objects()[object].shape.bounding_radius()
}

/// A skill in progress.
pub(crate) enum Run {
    Nav {
        nav: Navigator,
        then_log: Option<String>,
    },
    Line {
        to_start: Option<Navigator>,
        points: Vec<Vec2>,
        nav: Option<Navigator>,
        label: String,
    },
    Detect {
        steps: u32,
        object: usize,
    },
    Pick {
        object: usize,
        nav: Option<Navigator>,
        closing: u32,
    },
    Place {
        spots: Vec<Vec2>,
        current: usize,
        nav: Option<Navigator>,
        label: String,
        bin: Option<String>,
        retreat: Option<(f64, Vec2)>,
    },
    Wait {
        until_s: f64,
    },
    BackAway {
        until_s: f64,
        from: Vec2,
    },
    Search(crate::perceive::Search),
    Done,
}

/// Starts skill `index`; `Err` when it fails at once (the failure is recorded).
pub(crate) fn start_skill(ex: &mut Exec, index: usize) -> Result<Run, (Cause, String)> {
    let Some(spec) = ex.skills.get(index).cloned() else {
        return Err((Cause::Fatal, format!("no skill {index}")));
    };
    let via = ex.progress[index].via;
    if let SkillSpec::Navigate { label, .. } | SkillSpec::FollowLine { label, .. } = &spec
        && stationary(ex)
    {
        let robot = ex.robot.robot().name().to_string();
        return Err((Cause::Fatal, format!("robot `{robot}` has no drive base: it cannot go to {label}")));
    }
    if matches!(spec, SkillSpec::Dock { .. }) && stationary(ex) {
        let robot = ex.robot.robot().name().to_string();
        return Err((Cause::Fatal, format!("robot `{robot}` has no drive base: it cannot dock")));
    }
    match spec {
        SkillSpec::Navigate { goal, label } => {
            let nav = Navigator::plan(ex, v(goal), via, None, None, &format!("go to {label}"))
                .map_err(|m| (Cause::NoPath, m))?;
            reachable(&nav, &label)?;
            Ok(Run::Nav { nav, then_log: Some(format!("arrived at {label}")) })
        }
        SkillSpec::Dock { at } => {
            let nav = Navigator::plan(ex, v(at), via, None, None, "dock").map_err(|m| (Cause::NoPath, m))?;
            reachable(&nav, "the dock")?;
            Ok(Run::Nav { nav, then_log: Some("docked: charging".into()) })
        }
        SkillSpec::Approach { object } => {
            if ex.scene().objects()[object].held_by.is_some() || stationary(ex) {
                return Ok(Run::Done);
            }
            // Look from where the arm can reach: the pick that follows then only has to turn.
            let target = object_pos(ex, object);
            let standoff = grasp_standoff(ex, object);
            let name = ex.scene().objects()[object].name.clone();
            if (pos(ex).distance(target) - standoff).abs() < 0.05 {
                return Ok(Run::Done);
            }
            let k = ex.progress[index].angle;
            let p = approach_point(ex, target, standoff, k, None)
                .ok_or_else(|| (Cause::NoPath, format!("no free side to approach `{name}` from")))?;
            let nav = Navigator::plan(ex, p, via, Some(object), Some(target), &format!("approach {name}"))
                .map_err(|m| (Cause::NoPath, m))?;
            Ok(Run::Nav { nav, then_log: None })
        }
        SkillSpec::FollowLine { goal, label } => start_line(ex, v(goal), &label),
        SkillSpec::Detect { object } => Ok(Run::Detect { steps: 0, object }),
        SkillSpec::Search { query, hints } => Ok(Run::Search(crate::perceive::Search::new(ex, query, &hints))),
        SkillSpec::Pick { object } => start_pick(ex, index, object),
        SkillSpec::Place { to } => start_place(ex, index, &to),
        SkillSpec::Wait { seconds } => Ok(Run::Wait { until_s: ex.now() + seconds.max(0.0) }),
        SkillSpec::Stop => {
            ex.command(Command::STOP);
            ex.log("stopped".into());
            Ok(Run::Done)
        }
    }
}

/// A goal the person named must be reached, not the nearest free point to it: driving there and
/// saying "arrived" would report a success that did not happen.
fn reachable(nav: &Navigator, label: &str) -> Result<(), (Cause, String)> {
    if nav.end_gap_m > END_GAP_M {
        return Err((
            Cause::Fatal,
            format!(
                "{label} is not reachable: it is not free space (the nearest free point is {} m away, at {})",
                format_args!("{:.2}", nav.end_gap_m),
                fmt_p(nav.goal)
            ),
        ));
    }
    Ok(())
}

fn start_line(ex: &mut Exec, goal: Vec2, label: &str) -> Result<Run, (Cause, String)> {
    let graph = ex.scene().line_graph().clone();
    let target = (0..graph.nodes.len())
        .min_by(|&a, &b| graph.nodes[a].position.distance(goal).total_cmp(&graph.nodes[b].position.distance(goal)))
        .filter(|&i| graph.nodes[i].position.distance(goal) < 0.05)
        .ok_or_else(|| (Cause::Fatal, format!("{label} is not a node of the floor lines")))?;
    let on_lines = |i: usize| graph.edges.iter().any(|&(a, b)| a == i || b == i);
    if !on_lines(target) {
        return Err((Cause::Fatal, format!("{label} is not on the floor lines")));
    }
    let here = pos(ex);
    let start = (0..graph.nodes.len())
        .filter(|&i| on_lines(i))
        .min_by(|&a, &b| graph.nodes[a].position.distance(here).total_cmp(&graph.nodes[b].position.distance(here)))
        .ok_or_else(|| (Cause::Fatal, "the world has no floor lines".to_string()))?;
    let timer = ex.plan_timer();
    let route = ferrobot_plan::graph::dijkstra(&graph.to_graph(), start).ok().and_then(|s| s.path_to(target));
    ex.add_planning(timer);
    let route = route.ok_or_else(|| (Cause::Fatal, format!("{label} cannot be reached along the floor lines")))?;
    let start_pos = graph.nodes[start].position;
    let mut points: Vec<Vec2> = route.iter().map(|&i| graph.nodes[i].position).collect();
    let to_start = if here.distance(start_pos) > 0.08 {
        Some(
            Navigator::plan(ex, start_pos, None, None, None, &format!("to the line at {}", graph.nodes[start].name))
                .map_err(|m| (Cause::NoPath, m))?,
        )
    } else {
        points.insert(0, here);
        None
    };
    if points.len() < 2 {
        points.insert(0, start_pos);
    }
    Ok(Run::Line { to_start, points, nav: None, label: label.to_string() })
}

fn start_pick(ex: &mut Exec, index: usize, object: usize) -> Result<Run, (Cause, String)> {
    let o = &ex.scene().objects()[object];
    let name = o.name.clone();
    let me = ex.robot.robot();
    if o.held_by == Some(me.scene_index()) {
        return Ok(Run::Done);
    }
    let Some((arm, held)) = me.manipulator_state() else {
        return Err((Cause::Fatal, format!("robot `{}` has no arm to pick `{name}` with", me.name())));
    };
    if let Some(h) = held {
        return Err((Cause::Fatal, format!("the gripper already holds `{}`", ex.scene().objects()[h].name)));
    }
    if !o.graspable {
        return Err((Cause::Fatal, format!("`{name}` cannot be picked up: it is not graspable")));
    }
    if o.mass_kg > arm.payload_kg {
        return Err((Cause::Fatal, format!("`{name}` weighs {} kg; the arm lifts {} kg", o.mass_kg, arm.payload_kg)));
    }
    if o.shape.grasp_width() > arm.gripper_max_width_m {
        return Err((Cause::Fatal, format!("`{name}` is wider than the gripper opens")));
    }
    let target = object_pos(ex, object);
    let standoff = grasp_standoff(ex, object);
    let k = ex.progress[index].angle;
    let here = pos(ex);
    let via = ex.progress[index].via;
    let close_enough = (here.distance(target) - standoff).abs() < 0.05 && ex.progress[index].recoveries == 0;
    let nav = if stationary(ex) {
        None
    } else if close_enough {
        Navigator::plan(ex, here, None, Some(object), Some(target), &format!("face {name}")).ok()
    } else {
        let p = approach_point(ex, target, standoff, k, None)
            .ok_or_else(|| (Cause::NoPath, format!("no free side to reach `{name}` from")))?;
        Some(
            Navigator::plan(ex, p, via, Some(object), Some(target), &format!("reach {name}"))
                .map_err(|m| (Cause::NoPath, m))?,
        )
    };
    Ok(Run::Pick { object, nav, closing: 0 })
}

fn place_spots(ex: &Exec, to: &crate::grounded_plan::Destination) -> Vec<Vec2> {
    let held = ex.held();
    let clearance = held.map_or(0.05, |h| ex.scene().objects()[h].shape.bounding_radius()) + 0.015;
    let b = ex.scene().bounds();
    // A mobile robot puts things down on free floor it can drive up to. An arm reaches over
    // furniture into drop zones (a table top, a board) whose occupancy a top-down scene cannot
    // tell apart from the boards below: the zone is chosen here, the free spot within it by the
    // arm, which sees the boards in 3-D.
    let reaches_over = stationary(ex);
    let ok = |p: Vec2| {
        p.x > b.min.x + 0.1
            && p.x < b.max.x - 0.1
            && p.y > b.min.y + 0.1
            && p.y < b.max.y - 0.1
            && (reaches_over || ex.scene().is_free(p, clearance))
    };
    let mut spots = Vec::new();
    let bin = to.bin.as_ref().and_then(|name| ex.scene().bins().iter().find(|b| &b.name == name));
    if let Some(bin) = bin {
        let centre = Vec2::new(bin.pose.x, bin.pose.y);
        let reach = bin.shape.bounding_radius();
        let mut candidates = Vec::new();
        let step = 0.06;
        let n = (reach / step).ceil() as i64;
        for iy in -n..=n {
            for ix in -n..=n {
                let p = centre + Vec2::new(ix as f64 * step, iy as f64 * step);
                if bin.shape.contains(&bin.pose, p) {
                    candidates.push(p);
                }
            }
        }
        // The spot nearest the robot that is still well inside the bin: driving to the bin's
        // centre costs up to a bin's half-width there and back on every delivery.
        let here = pos(ex);
        let inside: Vec<Vec2> = candidates.iter().copied().filter(|&p| well_inside(bin, p, BIN_MARGIN_M)).collect();
        if !inside.is_empty() {
            candidates = inside;
        }
        candidates.sort_by(|a, c| a.distance(here).total_cmp(&c.distance(here)));
        spots.extend(candidates.into_iter().filter(|&p| ok(p)));
    } else {
        let centre = v(to.point);
        if ok(centre) {
            spots.push(centre);
        }
        for ring in 1..=4 {
            let r = 0.09 * ring as f64;
            for k in 0..8 {
                let p = centre + Vec2::from_angle(k as f64 * std::f64::consts::FRAC_PI_4) * r;
                if ok(p) {
                    spots.push(p);
                }
            }
        }
    }
    spots.truncate(6);
    spots
}

fn start_place(ex: &mut Exec, index: usize, to: &crate::grounded_plan::Destination) -> Result<Run, (Cause, String)> {
    if ex.held().is_none() {
        return Err((Cause::Fatal, format!("nothing in the gripper to put at {}", to.label)));
    }
    let spots = place_spots(ex, to);
    if spots.is_empty() {
        return Err((Cause::Fatal, format!("no free spot at {}", to.label)));
    }
    let mut run =
        Run::Place { spots, current: 0, nav: None, label: to.label.clone(), bin: to.bin.clone(), retreat: None };
    approach_spot(ex, index, &mut run)?;
    Ok(run)
}

/// Plans the approach to the current place spot.
fn approach_spot(ex: &mut Exec, index: usize, run: &mut Run) -> Result<(), (Cause, String)> {
    let Run::Place { spots, current, nav, label, .. } = run else { return Ok(()) };
    let spot = spots[*current];
    if stationary(ex) {
        *nav = None;
        return Ok(());
    }
    let k = ex.progress[index].angle;
    let p = approach_point(ex, spot, 0.2, k, None)
        .ok_or_else(|| (Cause::NoPath, format!("no free side to reach {label} from")))?;
    let via = ex.progress[index].via;
    *nav = Some(Navigator::plan(ex, p, via, None, Some(spot), &format!("to {label}")).map_err(|m| (Cause::NoPath, m))?);
    Ok(())
}

/// Advances a skill by one control step.
pub(crate) fn update_skill(ex: &mut Exec, index: usize, run: &mut Run) -> Result<Poll, (Cause, String)> {
    match run {
        Run::Done => Ok(Poll::Done),
        Run::Nav { nav, then_log } => {
            let p = nav.update(ex)?;
            if p == Poll::Done
                && let Some(m) = then_log.take()
            {
                ex.log(m);
            }
            Ok(p)
        }
        Run::Line { to_start, points, nav, label } => {
            if let Some(n) = to_start {
                if n.update(ex)? == Poll::Done {
                    *to_start = None;
                }
                return Ok(Poll::Running);
            }
            if nav.is_none() {
                let mut pts = points.clone();
                pts.insert(0, pos(ex));
                pts.dedup_by(|a, b| a.distance(*b) < 1e-6);
                *nav = Some(Navigator::along(ex, pts, None, &format!("follow the line to {label}")));
            }
            let p = nav.as_mut().map_or(Ok(Poll::Done), |n| n.update(ex))?;
            if p == Poll::Done {
                ex.log(format!("followed the line to {label}"));
            }
            Ok(p)
        }
        Run::Wait { until_s } => {
            ex.command(Command::STOP);
            Ok(if ex.now() + 1e-9 >= *until_s { Poll::Done } else { Poll::Running })
        }
        Run::BackAway { until_s, from } => {
            if ex.now() >= *until_s || pos(ex).distance(*from) >= 0.15 {
                ex.command(Command::STOP);
                return Ok(Poll::Done);
            }
            ex.command(Command::new(-0.1, 0.0));
            Ok(Poll::Running)
        }
        Run::Detect { steps, object } => {
            ex.command(Command::STOP);
            ex.detection_s += ex.step_s();
            *steps += 1;
            if *steps < DETECT_STEPS {
                return Ok(Poll::Running);
            }
            let o = *object;
            let name = ex.scene().objects()[o].name.clone();
            if ex.scene().objects()[o].held_by.is_some() {
                return Ok(Poll::Done);
            }
            let here = pos(ex);
            let target = object_pos(ex, o);
            if crate::faults::FaultState::take(&mut ex.faults.detector_misses) {
                return Err((
                    Cause::NotDetected,
                    format!("the detector did not see `{name}` from {} (injected miss)", fmt_p(here)),
                ));
            }
            if ex.detector == crate::run_state::Detector::Camera {
                let seen = camera_sees(ex, o)?;
                ex.log(format!("camera: {seen}"));
            } else if !stationary(ex)
                && (here.distance(target) > DETECT_RANGE_M
                    || !line_of_sight(ex.scene(), ex.robot.robot().scene_index(), here, o))
            {
                return Err((Cause::NotDetected, format!("`{name}` is not in view from {}", fmt_p(here))));
            }
            ex.log(format!("detected `{name}` at {}", fmt_p(target)));
            Ok(Poll::Done)
        }
        Run::Pick { object, nav, closing } => {
            if let Some(n) = nav {
                if n.update(ex)? == Poll::Done {
                    *nav = None;
                }
                return Ok(Poll::Running);
            }
            ex.command(Command::STOP);
            *closing += 1;
            if *closing < GRASP_STEPS {
                return Ok(Poll::Running);
            }
            let o = *object;
            let name = ex.scene().objects()[o].name.clone();
            let force = ex.apply_grip_force(ex.grip_force_n);
            ex.grasps += 1;
            if crate::faults::FaultState::take(&mut ex.faults.force_trips) {
                let reading = force * 1.8;
                if let Some(i) = ex.robot.check_force_reading(reading) {
                    ex.intervene(i.action, i.reason.clone());
                    return Err((Cause::ForceLimit, format!("grasping `{name}`: {} (injected)", i.reason)));
                }
            }
            let needed = ex.scene().objects()[o].mass_kg * 9.81 / (2.0 * 0.5) * 1.5;
            if force + 1e-9 < needed {
                return Err((
                    Cause::GraspFailed,
                    format!("grip force {force:.1} N too low to hold `{name}` ({needed:.1} N needed)"),
                ));
            }
            if crate::faults::FaultState::take(&mut ex.faults.grasp_failures) {
                return Err((Cause::GraspFailed, format!("`{name}` slipped out of the gripper (injected)")));
            }
            match ex.robot.pick(o) {
                Ok(()) => {
                    ex.log(format!("picked `{name}` with {force:.1} N"));
                    Ok(Poll::Done)
                }
                Err(CoreError::Manipulation { out_of_reach_m: Some(distance_m), .. }) => {
                    Err((Cause::OutOfReach, format!("`{name}` is {distance_m:.3} m from the shoulder: out of reach")))
                }
                Err(e) => Err((Cause::Fatal, format!("cannot pick `{name}`: {e}"))),
            }
        }
        Run::Place { .. } => update_place(ex, index, run),
        Run::Search(search) => search.update(ex),
    }
}

/// Looks for object `o` in the robot's camera image: a blob of its colour (ferrobot-perception's
/// HSV segmentation) whose columns cover the object's bearing.
fn camera_sees(ex: &mut Exec, o: usize) -> Result<String, (Cause, String)> {
    let object = ex.scene().objects()[o].clone();
    let name = object.name.clone();
    let miss = |why: String| (Cause::NotDetected, format!("the camera does not see `{name}`: {why}"));
    let colour = object.colour_name.clone().ok_or_else(|| miss("it has no named colour".into()))?;
    let spec = ex.robot.robot().camera_spec().ok_or_else(|| miss("the robot has no camera".into()))?;
    let frame = ex.robot.capture().ok_or_else(|| miss("no image".into()))?;
    let image = ferrobot_perception::from_color_image(&frame).map_err(|e| miss(e.to_string()))?;
    let colors = ferrobot_perception::palette_for(&[colour.as_str()]).map_err(|e| miss(e.to_string()))?;
    let config = ferrobot_perception::DetectorConfig { colors, ..ferrobot_perception::DetectorConfig::default() };
    let found = ferrobot_perception::detect(&image, &config).map_err(|e| miss(e.to_string()))?;
    // The column the object's centre projects to (pinhole camera at the robot's front edge).
    let pose = ex.pose();
    let eye = Vec2::new(pose.x, pose.y) + Vec2::from_angle(pose.theta) * ex.radius_m();
    let bearing = normalize_angle((object.pose.y - eye.y).atan2(object.pose.x - eye.x) - pose.theta);
    let w = f64::from(spec.width);
    let focal = (w / 2.0) / (spec.fov_rad / 2.0).tan();
    if bearing.abs() >= std::f64::consts::FRAC_PI_2 {
        return Err(miss("it is behind the camera".into()));
    }
    let column = w / 2.0 - focal * bearing.tan();
    let hit = found.iter().find(|d| d.color == colour && d.bbox.x_min - 2.0 <= column && column <= d.bbox.x_max + 2.0);
    match hit {
        Some(d) => Ok(format!(
            "{} {:?} at columns {:.0}–{:.0} (expected {column:.0})",
            d.color, d.class, d.bbox.x_min, d.bbox.x_max
        )),
        None => Err(miss(format!("no {colour} blob at column {column:.0} ({} blobs)", found.len()))),
    }
}

fn update_place(ex: &mut Exec, index: usize, run: &mut Run) -> Result<Poll, (Cause, String)> {
    let Run::Place { spots, current, nav, label, bin, retreat } = run else { return Ok(Poll::Done) };
    // After letting go, back off a little so the next drive does not start nose to the object.
    if let Some((until_s, from)) = *retreat {
        if ex.now() >= until_s || pos(ex).distance(from) >= 0.1 {
            ex.command(Command::STOP);
            return Ok(Poll::Done);
        }
        ex.command(Command::new(-0.08, 0.0));
        return Ok(Poll::Running);
    }
    if let Some(n) = nav {
        if n.update(ex)? == Poll::Done {
            *nav = None;
        }
        return Ok(Poll::Running);
    }
    ex.command(Command::STOP);
    let spot = spots[*current];
    let held = ex.held();
    let name = held.map_or_else(|| "?".to_string(), |h| ex.scene().objects()[h].name.clone());
    match ex.robot.place(spot) {
        Ok(landed) => {
            let where_ = landed.map_or_else(|| label.clone(), |b| ex.scene().bins()[b].name.clone());
            if bin.is_some() && landed.map(|b| ex.scene().bins()[b].name.clone()) != *bin {
                // Never report a delivery that did not happen.
                return Err((
                    Cause::Fatal,
                    format!("put `{name}` down at {} but it landed outside {label}", fmt_p(spot)),
                ));
            }
            ex.log(format!("placed `{name}` in {where_} at {}", fmt_p(spot)));
            if stationary(ex) {
                return Ok(Poll::Done);
            }
            *retreat = Some((ex.now() + RETREAT_S, pos(ex)));
            Ok(Poll::Running)
        }
        Err(e) => {
            *current += 1;
            if *current >= spots.len() {
                return Err((Cause::Fatal, format!("cannot put `{name}` at {label}: {e}")));
            }
            ex.log(format!("place at {} failed ({e}); trying another spot", fmt_p(spot)));
            approach_spot(ex, index, run)?;
            Ok(Poll::Running)
        }
    }
}

/// Whether a disc of radius `margin_m` about `p` lies inside the bin (probed in 8 directions).
fn well_inside(bin: &Bin, p: Vec2, margin_m: f64) -> bool {
    bin.shape.contains(&bin.pose, p)
        && (0..8).all(|k| {
            let q = p + Vec2::from_angle(k as f64 * std::f64::consts::FRAC_PI_4) * margin_m;
            bin.shape.contains(&bin.pose, q)
        })
}
