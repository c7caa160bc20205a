//! The physics checked against closed form: what `ferrobot sim3d check` prints and the tests pin.
//!
//! - a block at rest on the table reads m·g on its contact;
//! - a block on a tilted plane starts to slide at atan(μ);
//! - a pendulum swings with its compound-pendulum period;
//! - a book held by the gripper does not slip below the friction limit and does above it.

use rapier3d::prelude::*;
use serde::Serialize;

use crate::error::Result;
use crate::spec::{ObjectKind, ObjectSpec, Placement};
use crate::world::{ArmWorld, GripCommand, JointCommand};

/// One check: the measured value, the closed form and the relative or absolute error.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    /// What was checked.
    pub name: String,
    /// The measured value.
    pub measured: f64,
    /// The closed form's value.
    pub expected: f64,
    /// |measured − expected| in the unit of `tolerance`.
    pub error: f64,
    /// The largest error allowed.
    pub tolerance: f64,
    /// The unit of the error (`%`, `deg`, `mm`).
    pub unit: &'static str,
    /// Whether it passed.
    pub pass: bool,
}

fn check(
    name: impl Into<String>,
    measured: f64,
    expected: f64,
    error: f64,
    tolerance: f64,
    unit: &'static str,
) -> Check {
    Check { name: name.into(), measured, expected, error, tolerance, unit, pass: error <= tolerance }
}

fn plain_world(dt: f32) -> PhysicsWorld {
    let mut w = PhysicsWorld::new();
    w.gravity = Vector::new(0.0, 0.0, -9.81);
    w.integration_parameters.dt = dt;
    w
}

/// A 2 kg block resting on the bundled world's table for 1 s: the table's normal force on it
/// against m·g (tolerance 1 %).
pub fn resting_contact(seed: u64) -> Result<Check> {
    let mut world = ArmWorld::bookshelf(seed)?;
    let index = world.object_index("yellow box")?;
    world.set_object_mass(index, 2.0);
    world.run(500);
    let g = world.spec().physics.gravity_mps2;
    let measured = world.support_force_n(index);
    let expected = 2.0 * g;
    Ok(check(
        "block at rest: contact force (N)",
        measured,
        expected,
        100.0 * (measured - expected).abs() / expected,
        1.0,
        "%",
    ))
}

/// Whether a block on a plane tilted by `angle` (rad) with friction `mu` slides more than 5 mm
/// in 1 s.
fn slides(angle: f64, mu: f64) -> bool {
    let mut w = plain_world(1.0 / 500.0);
    let tilt = Rotation::from_axis_angle(Vector::Y, angle as f32);
    let plane = w.insert_body(RigidBodyBuilder::fixed().rotation(tilt.to_scaled_axis()));
    w.insert_collider(ColliderBuilder::cuboid(2.0, 1.0, 0.05).friction(mu as f32), Some(plane));
    let start = Pose::from_rotation(tilt) * Vector::new(0.0, 0.0, 0.05 + 0.05);
    let block =
        w.insert_body(RigidBodyBuilder::dynamic().rotation(tilt.to_scaled_axis()).translation(start).can_sleep(false));
    w.insert_collider(ColliderBuilder::cuboid(0.1, 0.1, 0.05).mass(1.0).friction(mu as f32), Some(block));
    for _ in 0..500 {
        w.step();
    }
    (w.bodies[block].translation() - start).length() > 0.005
}

/// The tilt at which a block with friction `mu` starts to slide, by bisection to 0.05°, against
/// atan(μ) (tolerance 0.5°).
pub fn slip_angle(mu: f64) -> Check {
    let expected = mu.atan();
    let (mut lo, mut hi) = (expected - 10f64.to_radians(), expected + 10f64.to_radians());
    while hi - lo > 0.05f64.to_radians() {
        let mid = 0.5 * (lo + hi);
        if slides(mid, mu) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let measured = 0.5 * (lo + hi);
    check(
        format!("tilted plane, mu = {mu}: slip angle (deg)"),
        measured.to_degrees(),
        expected.to_degrees(),
        (measured - expected).abs().to_degrees(),
        0.5,
        "deg",
    )
}

/// A ball of radius 2 cm on a massless rod of `length_m` about a revolute joint, released from
/// 5°: its period from zero crossings over 10 swings against the compound pendulum's
/// 2π·√(I/(m·g·L)) (tolerance 0.5 %). The small-amplitude correction (1 + θ₀²/16) is applied.
pub fn pendulum(length_m: f64) -> Check {
    let dt = 1.0f64 / 1000.0;
    let mut w = plain_world(dt as f32);
    let pivot = w.insert_body(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, 2.0)));
    let theta0 = 5f64.to_radians();
    let (s, c) = theta0.sin_cos();
    let bob_at = Vector::new((length_m * s) as f32, 0.0, (2.0 - length_m * c) as f32);
    let bob = w.insert_body(
        RigidBodyBuilder::dynamic().translation(bob_at).angular_damping(0.0).linear_damping(0.0).can_sleep(false),
    );
    let (m, r) = (1.0f64, 0.02f64);
    w.insert_collider(
        ColliderBuilder::ball(r as f32).mass(m as f32).collision_groups(InteractionGroups::none()),
        Some(bob),
    );
    // The joint's frame on the bob is the pivot, seen from the bob's centre at the start.
    let to_pivot = Vector::new(0.0, 0.0, 2.0) - bob_at;
    let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
        .local_frame1(Pose::from_rotation(Rotation::from_rotation_arc(Vector::X, Vector::Y)))
        .local_frame2(Pose::from_parts(to_pivot, Rotation::from_rotation_arc(Vector::X, Vector::Y)))
        .build();
    let _ = w.insert_multibody_joint(pivot, bob, joint);
    let mut crossings = Vec::new();
    let mut last_x = w.bodies[bob].translation().x as f64;
    let mut t = 0.0;
    while crossings.len() < 21 && t < 60.0 {
        w.step();
        t += dt;
        let x = w.bodies[bob].translation().x as f64;
        if last_x.signum() != x.signum() && last_x != 0.0 {
            // Linear interpolation inside the step.
            crossings.push(t - dt * x.abs() / (x - last_x).abs());
        }
        last_x = x;
    }
    let g = 9.81;
    let inertia = 0.4 * m * r * r + m * length_m * length_m;
    let expected = 2.0 * std::f64::consts::PI * (inertia / (m * g * length_m)).sqrt() * (1.0 + theta0 * theta0 / 16.0);
    let measured = if crossings.len() >= 21 { (crossings[20] - crossings[0]) / 10.0 } else { f64::NAN };
    let error = if measured.is_finite() { 100.0 * (measured - expected).abs() / expected } else { f64::INFINITY };
    check(format!("pendulum, L = {length_m} m: period (s)"), measured, expected, error, 0.5, "%")
}

/// The gripper holds a book (mass `mass_kg`, friction with the pads `mu`) in free air with grip
/// force `force_n` per pad for 1 s: how far it slid along the pads (m, in the TCP frame).
pub fn grip_slip_m(force_n: f64, mass_kg: f64, mu: f64, seed: u64) -> Result<f64> {
    let mut spec = crate::spec::bookshelf();
    spec.objects.retain(|o| o.name == "red book");
    spec.objects[0] = ObjectSpec {
        name: "held book".into(),
        kind: ObjectKind::Book,
        size_m: [0.03, 0.12, 0.18],
        mass_kg: Some(mass_kg),
        colour: "red".into(),
        title: None,
        friction: mu,
        on: Placement::Table { xy: [0.55, -0.25], yaw: 0.0 },
    };
    spec.gripper.pad_friction = mu;
    let mut world = ArmWorld::new(spec, seed, None)?;
    // Gripper pointing down over the table, the pads across the book's 12 cm width.
    let q =
        crate::control::solve_ik(&world, &crate::control::top_down(0.55, -0.25, 1.05, 0.0), &world.joint_positions())?;
    world.set_joint_positions(&q);
    world.command_gripper(GripCommand::Open { width_m: 0.15 });
    world.run(50);
    // The book appears between the pads, clear of the table.
    let tcp = world.tcp_pose();
    let book_pose = ::nalgebra::Isometry3::from_parts(tcp.translation, world.object_pose(0).rotation);
    world.place_object(0, &book_pose);
    world.command_joints(JointCommand { position: q, velocity: [0.0; 6] });
    world.command_gripper(GripCommand::Close { force_n });
    // Hold the book in place while the pads close, then let go.
    for _ in 0..150 {
        world.place_object(0, &book_pose);
        world.step();
    }
    // Slip is motion relative to the pads: the book in the TCP frame.
    let in_tcp = |w: &ArmWorld| (w.tcp_pose().inverse() * w.object_pose(0)).translation.vector;
    let start = in_tcp(&world);
    world.run(500);
    Ok((in_tcp(&world) - start).norm())
}

/// The friction limit of a grasp: the grip force per pad below which a book of `mass_kg` slips
/// (2·μ·F = m·g), checked just below and just above (±25 %).
pub fn grip_limit(mass_kg: f64, mu: f64, seed: u64) -> Result<Vec<Check>> {
    let limit = mass_kg * 9.81 / (2.0 * mu);
    let below = grip_slip_m(0.75 * limit, mass_kg, mu, seed)?;
    let above = grip_slip_m(1.25 * limit, mass_kg, mu, seed)?;
    Ok(vec![
        // Below the limit it must slide at least 20 mm in the second: `expected` is that floor
        // and `error` how far short of it the slide fell.
        check(
            format!("grip {:.2} N < limit {limit:.2} N: slid (mm, at least)", 0.75 * limit),
            below * 1000.0,
            20.0,
            (20.0 - below * 1000.0).max(0.0),
            0.0,
            "mm",
        ),
        check(
            format!("grip {:.2} N > limit {limit:.2} N: slid (mm)", 1.25 * limit),
            above * 1000.0,
            0.0,
            above * 1000.0,
            2.0,
            "mm",
        ),
    ])
}
