//! Arm skills on the physics: pick an object lying on the table, place what the gripper holds
//! on a shelf board, each with its recovery (a regrasp with more force after a slip).

use nalgebra::{Isometry3, Vector3};
use serde::Serialize;

use crate::control::{Arm, top_down};
use crate::error::{Result, Sim3dError};
use crate::spec::ObjectKind;

/// Clearance above an object for the approach (m).
const APPROACH_M: f64 = 0.12;
/// Lift after a grasp (m).
const LIFT_M: f64 = 0.15;
/// Cartesian speed of approaches and lifts (m/s).
const LINEAR_MPS: f64 = 0.15;

/// What a pick did.
#[derive(Clone, Debug, Serialize)]
pub struct PickReport {
    /// The object.
    pub object: String,
    /// Grip force used per pad in the end (N).
    pub grip_force_n: f64,
    /// Opening at the grasp (m).
    pub opening_m: f64,
    /// Attempts (1 = no regrasp).
    pub attempts: usize,
    /// Why each earlier attempt was retried.
    pub recoveries: Vec<String>,
}

/// The horizontal axis the pads should close along for object `index` (world yaw, rad) and the
/// width across it (m).
fn grasp_axis(arm: &Arm, index: usize) -> (f64, f64) {
    let o = &arm.world.objects()[index];
    let pose = arm.world.object_pose(index);
    let [hx, hy, _] = o.half_extents;
    if o.spec.kind == ObjectKind::Cylinder {
        return (0.0, 2.0 * hx);
    }
    // Across the narrower horizontal side.
    let (axis, width) = if hx <= hy { (Vector3::x(), 2.0 * hx) } else { (Vector3::y(), 2.0 * hy) };
    let world_axis = pose.rotation * axis;
    let mut yaw = world_axis.y.atan2(world_axis.x);
    // The pads are symmetric: keep the wrist near its zero turn.
    if yaw > std::f64::consts::FRAC_PI_2 {
        yaw -= std::f64::consts::PI;
    } else if yaw < -std::f64::consts::FRAC_PI_2 {
        yaw += std::f64::consts::PI;
    }
    (yaw, width)
}

/// The grip force that holds `mass_kg` with a friction safety factor of 2 at μ = 0.5 (N per pad),
/// and at least the seed's 20 N: a light thin book pinched on a narrow strip of pad needs the
/// squeeze to keep from turning about the pads when the arm accelerates.
fn grip_force_for(mass_kg: f64, max_n: f64) -> f64 {
    (2.0 * mass_kg * 9.81).clamp(20.0, max_n)
}

/// Picks object `index` lying on the table: approach from above, down to the grasp height, close
/// to the grip force its declared mass needs (the world file's, not the truth), lift. A slip during the lift (the object no longer
/// between both pads, or left behind) is recovered by putting it down and regrasping with 2×
/// the force, up to the gripper's limit.
pub fn pick(arm: &mut Arm, index: usize) -> Result<PickReport> {
    let name = arm.world.objects()[index].spec.name.clone();
    let max_force = arm.world.spec().gripper.max_force_n;
    let mut force = grip_force_for(arm.world.objects()[index].declared_mass_kg, max_force);
    let mut recoveries = Vec::new();
    for attempt in 1..=5 {
        let pose = arm.world.object_pose(index);
        let (yaw, width) = grasp_axis(arm, index);
        let stroke = arm.world.spec().gripper.stroke_m;
        if width > stroke - 0.01 {
            return Err(Sim3dError::Refused {
                what: format!("pick `{name}`"),
                reason: format!("it is {:.0} mm across, the gripper opens {:.0} mm", width * 1000.0, stroke * 1000.0),
            });
        }
        let half_h = arm.world.objects()[index].half_extents[2];
        let table = arm.world.spec().table.height_m;
        let pad = arm.world.spec().gripper.pad_length_m;
        // Pad centres at the object's centre, but the pad tips 6 mm above the table.
        // and the palm 1 cm above a tall object's top.
        let top = pose.translation.z + half_h;
        let grasp_z = pose.translation.z.max(table + pad / 2.0 + 0.006).max(top + 0.01 - pad / 2.0);
        if grasp_z - pad / 2.0 > pose.translation.z + half_h - 0.005 {
            return Err(Sim3dError::Refused {
                what: format!("pick `{name}`"),
                reason: "it is too low for the pads to reach over the table".into(),
            });
        }
        let (x, y) = (pose.translation.x, pose.translation.y);
        // Above it by the planner's clearance (capsule + padding), with the object itself an
        // obstacle on the way there; the last stretch down is a straight line between the pads.
        let above = top_down(x, y, (grasp_z + APPROACH_M).max(top + 0.13), yaw);
        let at = top_down(x, y, grasp_z, yaw);
        arm.open((width + 0.03).min(stroke))?;
        arm.move_planned(&above, None, None, attempt as u64)?;
        arm.move_linear(&at, LINEAR_MPS)?;
        let opening = match arm.grasp(force) {
            Ok(opening) => opening,
            // The pads stalled short of the force (on a corner, pushing the object along):
            // let go and try again from its new pose.
            Err(Sim3dError::SkillFailed { reason, .. }) => {
                recoveries.push(format!("attempt {attempt}: {reason}"));
                arm.open((width + 0.03).min(stroke))?;
                arm.move_linear(&above, LINEAR_MPS)?;
                continue;
            }
            Err(e) => return Err(e),
        };
        // Grasp check by the fingers' width: much wider than the object means the pads pinch
        // its corners (it turned as they closed), and it would slip out on the lift.
        if opening > width + 0.004 {
            recoveries.push(format!(
                "attempt {attempt}: pinched a corner (pads {:.1} mm apart for {:.1} mm across)",
                opening * 1000.0,
                width * 1000.0
            ));
            arm.open((width + 0.03).min(stroke))?;
            arm.move_linear(&above, LINEAR_MPS)?;
            continue;
        }
        // Up by LIFT_M at least, and until what it holds clears everything else on the table
        // by the planner's padding, so the next planned motion starts free.
        let tallest = (0..arm.world.objects().len())
            .filter(|&i| i != index)
            .map(|i| {
                let p = arm.world.object_pose(i);
                let h = arm.world.objects()[i].half_extents;
                p.translation.z + h[2].max(h[0].min(h[1]).min(h[2]))
            })
            .filter(|&top| top < table + 0.4)
            .fold(table, f64::max);
        let bottom_below_tcp = grasp_z - (pose.translation.z - half_h);
        let lift_z = (grasp_z + LIFT_M).max(tallest + crate::plan::PALM_SPAN_PAD_M + 0.04 + bottom_below_tcp);
        let lifted = top_down(x, y, lift_z, yaw);
        arm.move_linear(&lifted, LINEAR_MPS)?;
        arm.hold(100)?;
        let rise = arm.world.object_pose(index).translation.z - pose.translation.z;
        let wanted = lift_z - grasp_z;
        // A grip just below its friction limit creeps: watch it for another 0.2 s.
        arm.hold(100)?;
        let creep = rise - (arm.world.object_pose(index).translation.z - pose.translation.z);
        let held = arm.world.held_object() == Some(index);
        if held && rise > wanted - 0.03 && creep < 0.002 {
            return Ok(PickReport {
                object: name,
                grip_force_n: force,
                opening_m: opening,
                attempts: attempt,
                recoveries,
            });
        }
        let why = format!(
            "attempt {attempt}: slipped at {force:.1} N per pad (rose {:.0} mm of {:.0}, then slid {:.1} mm in 0.2 s, {})",
            rise * 1000.0,
            wanted * 1000.0,
            creep * 1000.0,
            if held { "still between the pads" } else { "not between the pads" }
        );
        recoveries.push(why);
        // Put it back down (until the table pushes back) and regrasp harder.
        arm.guarded_down(0.05, 5.0, wanted + 0.02)?;
        arm.open((width + 0.03).min(stroke))?;
        arm.move_linear(&above, LINEAR_MPS)?;
        // Regrasps go up to 60 % of the gripper's force: above it a slipping heavy book between
        // squeezing pads shakes the wrist past its speed limit in this solver (seen at 90 N).
        let cap = 0.6 * max_force;
        if force >= cap {
            break;
        }
        force = (force * 2.0).min(cap);
    }
    Err(Sim3dError::SkillFailed { skill: format!("pick `{name}`"), reason: recoveries.join("; ") })
}

/// Places what the gripper holds lying on shelf board `level` at world x `x`, near the board's
/// front edge.
pub fn place_on_shelf(arm: &mut Arm, level: usize, x: f64) -> Result<()> {
    let s = arm.world.spec().shelf.clone();
    let Some(&board) = s.levels_m.get(level) else {
        return Err(Sim3dError::Refused {
            what: "place".into(),
            reason: format!("the shelf has boards 0–{}", s.levels_m.len().saturating_sub(1)),
        });
    };
    if level + 1 < s.levels_m.len() {
        return Err(Sim3dError::Refused {
            what: format!("place on board {level}"),
            reason: "the gripper reaches boards from above, and only the top board is open above".into(),
        });
    }
    // Near the front edge: the book's far edge stays well inside the board.
    let y = s.center_xy[1] - s.depth_m / 2.0 + 0.08;
    place_at(arm, board, x, y)
}

/// Places what the gripper holds lying on the table at (x, y).
pub fn place_on_table(arm: &mut Arm, x: f64, y: f64) -> Result<()> {
    let table = arm.world.spec().table.height_m;
    place_at(arm, table, x, y)
}

/// The first free spot (world x) along the top board for object `index` lying there: clear of
/// everything on the board by 3 cm, within the arm's comfortable reach (x ≤ 0.45 m).
pub fn free_spot_on_top_board(world: &crate::ArmWorld, index: usize) -> Option<f64> {
    let s = &world.spec().shelf;
    let board = *s.levels_m.last()?;
    let half = world.objects()[index].half_extents[0].max(world.objects()[index].half_extents[1]);
    let taken: Vec<(f64, f64)> = (0..world.objects().len())
        .filter(|&i| i != index)
        .filter_map(|i| {
            let p = world.object_pose(i);
            let h = world.objects()[i].half_extents;
            let bottom = p.translation.z - h[2].min(h[0].max(h[1]));
            ((bottom - board).abs() < 0.03)
                .then(|| (p.translation.x - h[0].max(h[1]), p.translation.x + h[0].max(h[1])))
        })
        .collect();
    let left = s.center_xy[0] - s.width_m / 2.0 + s.board_m + half + 0.02;
    let mut x = left.max(0.0);
    while x <= 0.45 {
        if taken.iter().all(|&(a, b)| x + half + 0.03 < a || x - half - 0.03 > b) {
            return Some(x);
        }
        x += 0.01;
    }
    None
}

/// A free spot on the table for object `index` (world x, y): every other object's footprint
/// (as a disc) clear by 3 cm, within the arm's comfortable reach; the one nearest the table's
/// centre.
pub fn free_spot_on_table(world: &crate::ArmWorld, index: usize) -> Option<(f64, f64)> {
    let t = &world.spec().table;
    let radius = |i: usize| {
        let h = world.objects()[i].half_extents;
        (h[0] * h[0] + h[1] * h[1]).sqrt()
    };
    let r = radius(index);
    let table_top = t.height_m;
    let others: Vec<(f64, f64, f64)> = (0..world.objects().len())
        .filter(|&i| i != index)
        .filter_map(|i| {
            let p = world.object_pose(i);
            // Only what is on the table.
            (p.translation.z < table_top + 0.3).then(|| (p.translation.x, p.translation.y, radius(i)))
        })
        .collect();
    let mut best: Option<((f64, f64), f64)> = None;
    let (mut x, x_max) = (t.center_xy[0] - t.size_m[0] / 2.0 + r, t.center_xy[0] + t.size_m[0] / 2.0 - r);
    while x <= x_max {
        let (mut y, y_max) = (t.center_xy[1] - t.size_m[1] / 2.0 + r, t.center_xy[1] + t.size_m[1] / 2.0 - r);
        while y <= y_max {
            let reach = (x * x + y * y).sqrt();
            let clear = others.iter().all(|&(ox, oy, or)| ((x - ox).powi(2) + (y - oy).powi(2)).sqrt() > r + or + 0.03);
            if clear && (0.35..=0.65).contains(&reach) {
                let d = (x - t.center_xy[0]).hypot(y - t.center_xy[1]);
                if best.is_none_or(|(_, bd)| d < bd) {
                    best = Some(((x, y), d));
                }
            }
            y += 0.01;
        }
        x += 0.01;
    }
    best.map(|(p, _)| p)
}

/// Places what the gripper holds lying on a surface at height `surface_z` at (x, y): above the
/// spot, a guarded move down until the surface pushes back 5 N, open, retreat.
pub fn place_at(arm: &mut Arm, surface_z: f64, x: f64, y: f64) -> Result<()> {
    let Some(index) = arm.world.held_object() else {
        return Err(Sim3dError::Refused { what: "place".into(), reason: "the gripper holds nothing".into() });
    };
    let tcp = arm.world.tcp_pose();
    let obj = arm.world.object_pose(index);
    // How far the object's bottom hangs below the TCP.
    let below = tcp.translation.z - (obj.translation.z - arm.world.objects()[index].half_extents[2]);
    let yaw = {
        let axis = tcp.rotation * Vector3::y();
        axis.y.atan2(axis.x)
    };
    // Above the spot, clear of the surface by the planner's load capsule, then the drop.
    let above = top_down(x, y, surface_z + below + 0.14, yaw);
    arm.move_planned(&above, Some(index), None, 1)?;
    // Slowly and lightly: a thin book lands on a strip of pad a centimetre high.
    arm.guarded_down(0.03, 3.0, 0.2)?;
    let width = arm.world.finger_opening_m() + 0.03;
    arm.open(width.min(arm.world.spec().gripper.stroke_m))?;
    let retreat: Isometry3<f64> = top_down(x, y, surface_z + below + 0.15, yaw);
    arm.move_linear(&retreat, LINEAR_MPS)?;
    Ok(())
}
