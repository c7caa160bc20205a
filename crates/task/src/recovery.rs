//! Recovery branches: what each `Recover` leaf of the tree does, and which failures it answers.
//! A recovery runs only for the cause it addresses (otherwise its leaf fails at once and the
//! tree's Fallback tries the next); each run emits [`TaskEvent::Recovery`](crate::TaskEvent)
//! and counts as a retry. The tree bounds them with `RetryUntilSuccessful`.

use ferrobot_core::Vec2;

use crate::navigate::{Navigator, approach_point};
use crate::report::TaskEvent;
use crate::run_state::{Cause, Exec, SkillSpec};
use crate::skills::Run;

/// Whether recovery `kind` addresses failure `cause`.
pub(crate) fn handles(kind: &str, cause: Cause) -> bool {
    matches!(
        (kind, cause),
        ("other_viewpoint", Cause::NotDetected)
            | ("back_away_and_replan", Cause::Blocked | Cause::Collision | Cause::Stuck)
            | ("replan_via_waypoint", Cause::NoPath | Cause::Stuck)
            | ("regrasp_other_angle", Cause::OutOfReach | Cause::GraspFailed)
            | ("release_lower_force", Cause::ForceLimit)
    )
}

/// The recoveries that apply to a skill.
pub(crate) fn kinds_for(spec: &SkillSpec) -> Vec<&'static str> {
    match spec {
        SkillSpec::Detect { .. } => vec!["other_viewpoint"],
        SkillSpec::Pick { .. } => {
            vec!["regrasp_other_angle", "release_lower_force", "back_away_and_replan", "replan_via_waypoint"]
        }
        SkillSpec::Place { .. } => vec!["back_away_and_replan", "replan_via_waypoint", "regrasp_other_angle"],
        SkillSpec::Navigate { .. }
        | SkillSpec::Dock { .. }
        | SkillSpec::Approach { .. }
        | SkillSpec::FollowLine { .. } => {
            vec!["back_away_and_replan", "replan_via_waypoint"]
        }
        // The search moves between viewpoints itself; running out of them is final.
        SkillSpec::Wait { .. } | SkillSpec::Stop | SkillSpec::Search { .. } => Vec::new(),
    }
}

/// Where a skill is heading, for intermediate waypoints.
fn skill_goal(ex: &Exec, index: usize) -> Option<Vec2> {
    let p = |a: [f64; 2]| Vec2::new(a[0], a[1]);
    match ex.skills.get(index)? {
        SkillSpec::Navigate { goal, .. } | SkillSpec::FollowLine { goal, .. } | SkillSpec::Dock { at: goal } => {
            Some(p(*goal))
        }
        SkillSpec::Detect { object } | SkillSpec::Pick { object } | SkillSpec::Approach { object } => {
            ex.scene().objects().get(*object).map(|o| Vec2::new(o.pose.x, o.pose.y))
        }
        SkillSpec::Place { to } => Some(p(to.point)),
        SkillSpec::Wait { .. } | SkillSpec::Stop | SkillSpec::Search { .. } => None,
    }
}

/// Starts recovery `kind` for skill `index`: `Ok(None)` when it does not address the skill's
/// last failure (the leaf fails without doing anything), `Err` when it cannot run.
pub(crate) fn start_recovery(ex: &mut Exec, kind: &str, index: usize) -> Result<Option<Run>, (Cause, String)> {
    let Some(progress) = ex.progress.get(index) else { return Ok(None) };
    let Some(cause) = progress.cause else { return Ok(None) };
    if !handles(kind, cause) {
        return Ok(None);
    }
    let what = ex.failure.clone().unwrap_or_else(|| format!("{cause:?}"));
    let t_s = ex.now();
    ex.events.push(TaskEvent::Recovery { t_s, kind: kind.to_string(), cause: what });
    ex.retries += 1;
    ex.progress[index].recoveries += 1;
    let attempt = ex.progress[index].recoveries;
    let here = {
        let p = ex.pose();
        Vec2::new(p.x, p.y)
    };
    match kind {
        "other_viewpoint" => {
            ex.progress[index].angle += 1;
            let Some(SkillSpec::Detect { object }) = ex.skills.get(index).cloned() else { return Ok(Some(Run::Done)) };
            let o = &ex.scene().objects()[object];
            let target = Vec2::new(o.pose.x, o.pose.y);
            let name = o.name.clone();
            // Alternate between a nearer and a farther ring of viewpoints.
            let distance = if attempt % 2 == 1 { 0.6 } else { 0.4 };
            let k = ex.progress[index].angle;
            let Some(p) = approach_point(ex, target, distance, k, None) else {
                return Err((Cause::NotDetected, format!("no other viewpoint of `{name}`")));
            };
            ex.log(format!("recovery: looking at `{name}` from another viewpoint"));
            let nav = Navigator::plan(ex, p, None, Some(object), Some(target), &format!("viewpoint of {name}"))
                .map_err(|m| (Cause::NotDetected, m))?;
            Ok(Some(Run::Nav { nav, then_log: None }))
        }
        "back_away_and_replan" => {
            let range = 1.0;
            let marked = {
                let scan = ex.robot.scan();
                let pose = ex.pose();
                let scene = ex.robot.scene();
                // With a fleet's traffic layer the other robots move on: they are not obstacles
                // to keep on the map.
                let fleet = crate::navigate::fleet_robots(ex.robot.robot(), 0.06);
                ex.map.mark_scan(scene, scan.as_ref(), pose, range, &fleet)
            };
            ex.progress[index].via = None;
            ex.log(format!("recovery: backing away; marked {marked} new obstacle points within {range} m on the map"));
            Ok(Some(Run::BackAway { until_s: ex.now() + 2.5, from: here }))
        }
        "replan_via_waypoint" => {
            let Some(goal) = skill_goal(ex, index) else { return Ok(Some(Run::Done)) };
            let mid = (here + goal) * 0.5;
            let d = goal - here;
            let len = d.length().max(1e-9);
            let normal = Vec2::new(-d.y / len, d.x / len);
            let side = if attempt % 2 == 1 { 1.0 } else { -1.0 };
            let offset = 0.6 + 0.3 * f64::from(attempt / 2);
            let grid = ex.map.grid(ex.scene(), None);
            let mut via = None;
            for scale in [1.0, 0.5, 1.5] {
                let p = mid + normal * (side * offset * scale);
                if let Some((x, y)) = grid.world_to_cell(p.x, p.y)
                    && grid.get(x, y).is_some_and(|c| c.is_traversable())
                {
                    via = Some(p);
                    break;
                }
            }
            let Some(via) = via else {
                return Err((Cause::NoPath, "no free intermediate waypoint".to_string()));
            };
            ex.progress[index].via = Some(via);
            ex.log(format!("recovery: replanning via ({:.2}, {:.2})", via.x, via.y));
            Ok(Some(Run::Done))
        }
        "regrasp_other_angle" => {
            ex.progress[index].angle += 1;
            ex.log("recovery: approaching from another angle".into());
            Ok(Some(Run::Done))
        }
        "release_lower_force" => {
            let before = ex.grip_force_n;
            ex.grip_force_n = (before * 0.7).max(4.0);
            ex.log(format!("recovery: released; grip force {before:.1} N → {:.1} N", ex.grip_force_n));
            Ok(Some(Run::Done))
        }
        _ => Ok(None),
    }
}
