//! Collision-free arm motions in the arm world: `ferrobot-kin`'s IK + RRT-Connect + shortcutting
//! over the arm's capsules, here with the gripper (and what it holds) as two more capsules,
//! against the table, the bookcase and every object but the one in hand, as boxes.

use ferrobot_kin::{Aabb, ArmCollisionModel, ArmPlan, ArmPlanner, ArmPlannerSettings, Chain};
use nalgebra::{Isometry3, Point3};

use crate::error::Result;
use crate::world::{ArmWorld, PALM_DEPTH_M, Part, UR5_LINK_RADII_M, UR5_URDF};

/// The UR5 with one more fixed link, `tcp` (between the pads), so the planner's last capsule
/// covers the gripper; holding something, two more (`load_a`, `load_b`) run along the held
/// object's long axis through the TCP (the flange's z axis: the pads close along y), so it is a
/// capsule of its own. Returns the chain and the tip's pose in the TCP frame.
pub fn planning_chain(pad_length_m: f64, load_half_length_m: Option<f64>) -> Result<(Chain, Isometry3<f64>)> {
    let tcp = PALM_DEPTH_M + pad_length_m / 2.0;
    let mut extra = format!(
        r#"  <joint name="tcp_joint" type="fixed"><parent link="ee_link"/><child link="tcp"/><origin xyz="{tcp} 0 0" rpy="0 0 0"/></joint>
  <link name="tcp"/>
"#
    );
    let (tip, offset) = match load_half_length_m {
        Some(l) => {
            extra.push_str(&format!(
                r#"  <joint name="load_a_joint" type="fixed"><parent link="tcp"/><child link="load_a"/><origin xyz="0 0 {}" rpy="0 0 0"/></joint>
  <link name="load_a"/>
  <joint name="load_b_joint" type="fixed"><parent link="load_a"/><child link="load_b"/><origin xyz="0 0 {}" rpy="0 0 0"/></joint>
  <link name="load_b"/>
"#,
                -l,
                2.0 * l
            ));
            ("load_b", Isometry3::translation(0.0, 0.0, l))
        }
        None => ("tcp", Isometry3::identity()),
    };
    extra.push_str("</robot>");
    let text = UR5_URDF.replace("</robot>", &extra);
    Ok((Chain::from_urdf_str(&text, "ur5.urdf + gripper", Some(tip))?, offset))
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
/// is an object the motion may come close to (the one about to be grasped). Returns it with the
/// tip's pose in the TCP frame.
pub fn planner(
    world: &ArmWorld,
    holding: Option<usize>,
    ignore: Option<usize>,
) -> Result<(ArmPlanner, Isometry3<f64>)> {
    // A held object lies across the pads: its long horizontal side along the flange's z.
    let load = holding.map(|i| {
        let h = world.objects()[i].half_extents;
        (h[0].max(h[1]), h[2].min(h[0]).min(h[1]))
    });
    let (chain, offset) = planning_chain(world.spec().gripper.pad_length_m, load.map(|(l, _)| l))?;
    let links = ArmCollisionModel::capsule_links(&chain);
    let radii: Vec<f64> = links
        .iter()
        .map(|(from, to)| match (from.as_str(), to.as_str()) {
            // The palm and pads around the approach axis. A capsule as wide as the open pads
            // would overlap the forearm in every top-down pose, so this is the palm's
            // thickness; the pads' span is padded onto the obstacles instead.
            ("ee_link", "tcp") => 0.06,
            // The held object: its thickness around its long axis.
            ("tcp", "load_a") | ("load_a", "load_b") => load.map_or(0.02, |(_, t)| t + 0.01),
            (_, to) => {
                let k = world.link_names().iter().position(|n| n == to).unwrap_or(0);
                UR5_LINK_RADII_M[k.saturating_sub(1).min(5)]
            }
        })
        .collect();
    let settings = ArmPlannerSettings { max_iterations: 5000, time_limit_s: 5.0, ..ArmPlannerSettings::default() };
    Ok((ArmPlanner::with_radii(&chain, &radii, &obstacles(world, holding.or(ignore)), settings)?, offset))
}

/// Plans from the arm's current command to the TCP pose `tcp` (world).
pub fn plan_to(
    world: &ArmWorld,
    tcp: &Isometry3<f64>,
    holding: Option<usize>,
    ignore: Option<usize>,
    seed: u64,
) -> Result<ArmPlan> {
    let (planner, offset) = planner(world, holding, ignore)?;
    let target = world.world_from_base().inverse() * tcp * offset;
    Ok(planner.plan_to_pose(&world.joint_command().position, &target, seed)?)
}
