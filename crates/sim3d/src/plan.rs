//! Collision-free arm motions in the arm world: `ferrobot-kin`'s IK + RRT-Connect + shortcutting
//! over the arm's capsules, here with the gripper (and what it holds) as two more capsules,
//! against the table, the bookcase and every object but the one in hand, as boxes.

use ferrobot_kin::{Aabb, ArmCollisionModel, ArmPlan, ArmPlanner, ArmPlannerSettings, Chain};
use nalgebra::{Isometry3, Point3};

use crate::error::Result;
use crate::world::{ArmWorld, PALM_DEPTH_M, Part, UR5_LINK_RADII_M, UR5_URDF};

/// The UR5 with one more fixed link, `tcp` (between the pads), so the planner's last capsule
/// covers the gripper and what it holds.
pub fn planning_chain(pad_length_m: f64) -> Result<Chain> {
    let tcp = PALM_DEPTH_M + pad_length_m / 2.0;
    let extra = format!(
        r#"  <joint name="tcp_joint" type="fixed"><parent link="ee_link"/><child link="tcp"/><origin xyz="{tcp} 0 0" rpy="0 0 0"/></joint>
  <link name="tcp"/>
</robot>"#
    );
    let text = UR5_URDF.replace("</robot>", &extra);
    Ok(Chain::from_urdf_str(&text, "ur5.urdf + gripper", Some("tcp"))?.clone())
}

/// How much further than the palm's capsule the open pads reach across it (m): every obstacle
/// box is padded by it.
pub const PALM_SPAN_PAD_M: f64 = 0.04;

/// Axis-aligned boxes (arm base frame) around the fixtures and every object but `skip`.
pub fn obstacles(world: &ArmWorld, skip: Option<usize>) -> Vec<Aabb> {
    let base_from_world = world.world_from_base().inverse();
    let mut out = Vec::new();
    for (part, collider) in world.parts() {
        let keep = match part {
            Part::Fixture(name) => name != "pedestal" && name != "floor",
            Part::Object(i) => Some(*i) != skip,
            _ => false,
        };
        if !keep {
            continue;
        }
        let aabb = collider.compute_aabb();
        let (lo, hi) = (aabb.mins, aabb.maxs);
        // Corners into the base frame, and their box.
        let mut min = [f64::INFINITY; 3];
        let mut max = [f64::NEG_INFINITY; 3];
        for corner in 0..8 {
            let p = Point3::new(
                if corner & 1 == 0 { lo.x } else { hi.x } as f64,
                if corner & 2 == 0 { lo.y } else { hi.y } as f64,
                if corner & 4 == 0 { lo.z } else { hi.z } as f64,
            );
            let b = base_from_world * p;
            for k in 0..3 {
                min[k] = min[k].min(b[k]);
                max[k] = max[k].max(b[k]);
            }
        }
        if let Ok(b) = Aabb::new(min, max) {
            // Padded by what the palm's capsule leaves out: its span across the open pads.
            out.push(b.inflated(PALM_SPAN_PAD_M));
        }
    }
    out
}

/// A planner for the world as it is now, the gripper holding `holding` (or nothing); `ignore`
/// is an object the motion may come close to (the one about to be grasped).
pub fn planner(world: &ArmWorld, holding: Option<usize>, ignore: Option<usize>) -> Result<ArmPlanner> {
    let chain = planning_chain(world.spec().gripper.pad_length_m)?;
    let links = ArmCollisionModel::capsule_links(&chain);
    let stroke = world.spec().gripper.stroke_m;
    let radii: Vec<f64> = links
        .iter()
        .map(|(from, to)| match (from.as_str(), to.as_str()) {
            // The palm and pads (and what they hold) around the approach axis. A capsule as wide
            // as the open pads would overlap the forearm in every top-down pose, so this is the
            // palm's thickness; the pads' span is the safety monitor's to watch.
            ("ee_link", "tcp") => {
                let load = holding.map_or(0.0, |i| world.objects()[i].half_extents[2] + 0.02);
                0.06f64.max(load).min(stroke)
            }
            (_, to) => {
                let k = world.link_names().iter().position(|n| n == to).unwrap_or(0);
                UR5_LINK_RADII_M[k.saturating_sub(1).min(5)]
            }
        })
        .collect();
    let settings = ArmPlannerSettings { max_iterations: 5000, time_limit_s: 5.0, ..ArmPlannerSettings::default() };
    Ok(ArmPlanner::with_radii(&chain, &radii, &obstacles(world, holding.or(ignore)), settings)?)
}

/// Plans from the arm's current command to the TCP pose `tcp` (world).
pub fn plan_to(
    world: &ArmWorld,
    tcp: &Isometry3<f64>,
    holding: Option<usize>,
    ignore: Option<usize>,
    seed: u64,
) -> Result<ArmPlan> {
    let planner = planner(world, holding, ignore)?;
    let target = world.world_from_base().inverse() * tcp;
    Ok(planner.plan_to_pose(&world.joint_command().position, &target, seed)?)
}
