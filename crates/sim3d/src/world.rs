//! The arm world in rapier3d: a UR5 as a multibody in reduced coordinates with position motors,
//! a parallel-jaw gripper hanging from its flange through a wrist force/torque sensor, a table, a
//! bookcase and books, boxes and cylinders as rigid bodies.
//!
//! Frames follow REP-103: world z up; the arm's base frame is the URDF's `base_link`; the flange
//! frame is `ee_link` (x along the tool); the gripper's pads close along the flange's y axis.

use std::f32::consts::FRAC_PI_2;
use std::path::Path;

use ::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use ferrobot_kin::{Chain, UrKinematics};
use rand::Rng;
use rapier3d::prelude::*;
use xxhash_rust::xxh3::Xxh3;

use crate::convert::{from_pose, from_vec, to_pose, to_vec};
use crate::error::{Result, Sim3dError};
use crate::spec::{ObjectKind, ObjectSpec, Placement, WorldSpec};

/// The bundled UR5 URDF (kinematics; masses and shapes are added here).
pub const UR5_URDF: &str = include_str!("../data/ur5.urdf");

/// UR5 link masses, shoulder to wrist 3 (kg): Universal Robots' published values.
pub const UR5_LINK_MASSES_KG: [f64; 6] = [3.7, 8.393, 2.275, 1.219, 1.219, 0.1879];

/// Capsule radius of each UR5 link, shoulder to wrist 3 (m): the casting's outer radius.
pub const UR5_LINK_RADII_M: [f64; 6] = [0.060, 0.054, 0.045, 0.040, 0.040, 0.035];

/// Largest joint torque of each UR5 joint (N·m), the URDF's `effort`.
pub const UR5_EFFORT_NM: [f64; 6] = [150.0, 150.0, 150.0, 28.0, 28.0, 28.0];

/// Palm depth along the approach axis (m): from the flange to where the pads begin.
pub const PALM_DEPTH_M: f64 = 0.06;

/// Each finger's share of the gripper's mass (a finger with its slide and pad).
pub const FINGER_MASS_FRACTION: f64 = 0.05;

/// Pad thickness across the closing axis (m).
pub const PAD_THICKNESS_M: f64 = 0.012;

/// Pad width along the flange's z axis (m).
pub const PAD_WIDTH_M: f64 = 0.05;

/// Collision groups: what touches what.
mod groups {
    use rapier3d::prelude::*;
    pub const STATIC: Group = Group::GROUP_1;
    pub const ARM: Group = Group::GROUP_2;
    pub const GRIPPER: Group = Group::GROUP_3;
    pub const OBJECT: Group = Group::GROUP_4;
    pub const PEDESTAL: Group = Group::GROUP_5;
}

/// What a collider belongs to.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case", tag = "kind", content = "name")]
pub enum Part {
    /// Floor, table, a shelf board or panel, the pedestal.
    Fixture(String),
    /// An arm link (URDF name).
    Link(String),
    /// The gripper's palm.
    Palm,
    /// A finger pad (0 = +y, 1 = −y).
    Pad(usize),
    /// An object (index into [`ArmWorld::objects`]).
    Object(usize),
}

/// An object in the world.
#[derive(Clone, Debug)]
pub struct WorldObject {
    /// Its description (after randomization).
    pub spec: ObjectSpec,
    /// Mass (kg), after randomization and fault injection: the truth.
    pub mass_kg: f64,
    /// Mass (kg) as the world file declares it: what a skill may know.
    pub declared_mass_kg: f64,
    /// Half extents of its box (or radius, radius, half height) in its own frame (m).
    pub half_extents: [f64; 3],
    /// RGB.
    pub colour: [u8; 3],
    pub(crate) body: RigidBodyHandle,
}

/// The gripper's command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GripCommand {
    /// Drive the pads to `width_m` apart.
    Open {
        /// Opening between the pads (m).
        width_m: f64,
    },
    /// Close until each pad pushes with `force_n`.
    Close {
        /// Grip force per pad (N).
        force_n: f64,
    },
}

/// A joint-space command for the next step: position and velocity targets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointCommand {
    /// Target joint positions (rad).
    pub position: [f64; 6],
    /// Target joint velocities (rad/s).
    pub velocity: [f64; 6],
}

/// Joint-space position gains of the arm's motors (acceleration-based: independent of the link
/// inertias, as a UR controller's inner loop is).
const MOTOR_STIFFNESS: f32 = 6400.0; // ω = 80 rad/s
const MOTOR_DAMPING: f32 = 160.0; // ζ = 1
/// The motors' cap, in the acceleration-based model's units (rad/s² per unit inertia): high
/// enough never to bind; the effort limits are the safety monitor's (on [`ArmWorld::joint_torques`]).
const MOTOR_MAX_ACCELERATION: f32 = 1.0e5;
/// Integral gain of the outer position loop (1/s): removes the static sag under gravity and load.
const JOINT_KI: f64 = 25.0;

/// The world.
pub struct ArmWorld {
    spec: WorldSpec,
    seed: u64,
    pub(crate) phys: PhysicsWorld,
    chain: Chain,
    /// The chain's closed-form IK, derived once (its derivation checks the geometry by FK).
    ur: UrKinematics,
    world_from_base: Isometry3<f64>,
    flange_offset: Isometry3<f64>,
    links: Vec<RigidBodyHandle>,
    link_names: Vec<String>,
    joints: Vec<MultibodyJointHandle>,
    palm: RigidBodyHandle,
    fingers: [RigidBodyHandle; 2],
    finger_joints: [MultibodyJointHandle; 2],
    parts: Vec<(ColliderHandle, Part)>,
    /// Index into `parts` of each collider, for the contact lists built every step.
    part_index: std::collections::HashMap<ColliderHandle, usize>,
    pub(crate) objects: Vec<WorldObject>,
    command: JointCommand,
    grip: GripCommand,
    steps: u64,
    hasher: Xxh3,
    braked: bool,
    /// Integral of the joint position error (rad·s): the outer loop that removes the gravity sag.
    integral: [f64; 6],
    /// Linear velocities one step ago of the six links and the two pads (the palm rides on the
    /// last link), for the F/T sensor and the joint torques.
    last_vel: [Vector3<f64>; 8],
    /// Their accelerations over the last step (m/s²).
    acc: [Vector3<f64>; 8],
}

fn err(field: &str, message: impl Into<String>) -> Sim3dError {
    Sim3dError::World { path: "<world>".into(), line: 0, column: 0, field: field.into(), message: message.into() }
}

impl ArmWorld {
    /// The bundled bookshelf world.
    pub fn bookshelf(seed: u64) -> Result<ArmWorld> {
        ArmWorld::new(crate::spec::bookshelf(), seed, None)
    }

    /// Builds a world; `dir` anchors a relative URDF path. Randomization draws from `seed`.
    pub fn new(mut spec: WorldSpec, seed: u64, dir: Option<&Path>) -> Result<ArmWorld> {
        let chain = if spec.arm.urdf == "ur5" {
            Chain::from_urdf_str(UR5_URDF, "ur5.urdf", Some("ee_link"))?
        } else {
            let path = dir.map_or_else(|| Path::new(&spec.arm.urdf).to_path_buf(), |d| d.join(&spec.arm.urdf));
            Chain::from_urdf_file(&path, Some("ee_link"))?
        };
        if chain.dof() != 6 {
            return Err(err(
                "arm.urdf",
                format!("the arm must have 6 movable joints, `{}` has {}", chain.source_name(), chain.dof()),
            ));
        }
        let ur = UrKinematics::from_chain(&chain)?;
        if !chain.within_limits(&spec.arm.home) {
            return Err(err("arm.home", "is outside the URDF's joint limits"));
        }
        let declared: Vec<f64> = spec.objects.iter().map(ObjectSpec::mass).collect();
        randomize(&mut spec, seed);
        let p = &spec.physics;
        let mut phys = PhysicsWorld::new();
        phys.gravity = Vector::new(0.0, 0.0, -p.gravity_mps2 as f32);
        phys.integration_parameters.dt = p.dt_s as f32;
        phys.integration_parameters.num_solver_iterations = p.solver_iterations;
        // Stiffer contacts than rapier's game-tuned default (30 Hz, ζ = 10, which lets a squeezed
        // book creep into the pads by millimetres a second): 100 Hz, ζ = 2.
        phys.integration_parameters.contact_softness = SpringCoefficients::new(100.0, 2.0);
        // One Coulomb cone per contact point (rapier's default solves one per four points plus
        // a twist): a book held by friction between two pads is what this world is for.
        phys.integration_parameters.friction_model = FrictionModel::Coulomb;
        let mut parts = Vec::new();
        let fixed = phys.insert_body(RigidBodyBuilder::fixed());
        let static_groups = InteractionGroups::new(
            groups::STATIC,
            groups::ARM | groups::GRIPPER | groups::OBJECT,
            InteractionTestMode::And,
        );
        let mut fixture = |phys: &mut PhysicsWorld, name: &str, center: [f64; 3], half: [f64; 3], friction: f64| {
            let c = ColliderBuilder::cuboid(half[0] as f32, half[1] as f32, half[2] as f32)
                .translation(Vector::new(center[0] as f32, center[1] as f32, center[2] as f32))
                .friction(friction as f32)
                .collision_groups(static_groups);
            let h = phys.insert_collider(c, Some(fixed));
            parts.push((h, Part::Fixture(name.to_string())));
        };
        fixture(&mut phys, "floor", [0.0, 0.0, -0.05], [5.0, 5.0, 0.05], 0.5);
        let t = &spec.table;
        fixture(
            &mut phys,
            "table",
            [t.center_xy[0], t.center_xy[1], t.height_m / 2.0],
            [t.size_m[0] / 2.0, t.size_m[1] / 2.0, t.height_m / 2.0],
            t.friction,
        );
        let s = &spec.shelf;
        let (cx, cy, hw, hd, b) = (s.center_xy[0], s.center_xy[1], s.width_m / 2.0, s.depth_m / 2.0, s.board_m);
        let top = s.levels_m.last().copied().unwrap_or(0.0);
        for (i, &level) in s.levels_m.iter().enumerate() {
            fixture(&mut phys, &format!("shelf board {i}"), [cx, cy, level - b / 2.0], [hw, hd, b / 2.0], s.friction);
        }
        // Sides and back rise to the top board; below the bottom board the case is closed.
        fixture(
            &mut phys,
            "shelf base",
            [cx, cy, (s.levels_m[0] - b) / 2.0],
            [hw, hd, (s.levels_m[0] - b) / 2.0],
            s.friction,
        );
        for (name, x) in [("shelf left side", cx - hw + b / 2.0), ("shelf right side", cx + hw - b / 2.0)] {
            fixture(&mut phys, name, [x, cy, top / 2.0], [b / 2.0, hd, top / 2.0], s.friction);
        }
        fixture(&mut phys, "shelf back", [cx, cy + hd - b / 2.0, top / 2.0], [hw, b / 2.0, top / 2.0], s.friction);

        // The arm: a multibody rooted at a fixed base on its pedestal.
        let world_from_base = Isometry3::from_parts(
            Translation3::new(spec.arm.base_xyz[0], spec.arm.base_xyz[1], spec.arm.base_xyz[2]),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), spec.arm.base_yaw),
        );
        let base = phys.insert_body(RigidBodyBuilder::fixed().pose(to_pose(&world_from_base)));
        let pedestal_h = spec.arm.base_xyz[2].max(0.01);
        let pedestal = ColliderBuilder::cylinder(pedestal_h as f32 / 2.0, 0.08)
            .rotation(Vector::new(FRAC_PI_2, 0.0, 0.0))
            .translation(Vector::new(0.0, 0.0, -pedestal_h as f32 / 2.0))
            .collision_groups(InteractionGroups::new(groups::PEDESTAL, groups::OBJECT, InteractionTestMode::And));
        let h = phys.insert_collider(pedestal, Some(base));
        parts.push((h, Part::Fixture("pedestal".into())));
        let link_poses = chain.fk_links(&[0.0; 6])?;
        let movable: Vec<usize> =
            chain.joints().iter().enumerate().filter(|(_, j)| j.kind.is_movable()).map(|(i, _)| i).collect();
        let arm_groups = InteractionGroups::new(groups::ARM, groups::STATIC | groups::OBJECT, InteractionTestMode::And);
        let mut links = Vec::new();
        let mut link_names = Vec::new();
        let mut joints = Vec::new();
        let mut parent = base;
        for (k, &ji) in movable.iter().enumerate() {
            let joint = &chain.joints()[ji];
            let world_from_link = world_from_base * link_poses[ji + 1];
            let body = phys.insert_body(
                RigidBodyBuilder::dynamic().pose(to_pose(&world_from_link)).additional_solver_iterations(2),
            );
            // The capsule runs from this link's origin to the next joint's origin.
            let next = chain.joints().get(ji + 1).map(|j| j.origin.translation.vector).unwrap_or_else(Vector3::zeros);
            let radius = UR5_LINK_RADII_M[k] as f32;
            let end = if next.norm() > 1e-6 { to_vec(&next) } else { Vector::new(0.0, 0.0, 0.01) };
            let collider = ColliderBuilder::capsule_from_endpoints(Vector::ZERO, end, radius)
                .mass(UR5_LINK_MASSES_KG[k] as f32)
                .collision_groups(arm_groups);
            let h = phys.insert_collider(collider, Some(body));
            parts.push((h, Part::Link(joint.child_link.clone())));
            let axis = joint.axis.into_inner();
            let r_axis = UnitQuaternion::rotation_between(&Vector3::x(), &axis)
                .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI));
            let frame1 = joint.origin * Isometry3::from_parts(Translation3::identity(), r_axis);
            let frame2 = Isometry3::from_parts(Translation3::identity(), r_axis);
            let data = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(to_pose(&frame1))
                .local_frame2(to_pose(&frame2))
                .motor_model(JointAxis::AngX, MotorModel::AccelerationBased)
                .motor_position(JointAxis::AngX, 0.0, MOTOR_STIFFNESS, MOTOR_DAMPING)
                .motor_max_force(JointAxis::AngX, MOTOR_MAX_ACCELERATION)
                .build();
            let handle = phys
                .insert_multibody_joint(parent, body, data)
                .ok_or_else(|| err("arm.urdf", format!("joint `{}` closes a loop", joint.name)))?;
            links.push(body);
            link_names.push(joint.child_link.clone());
            joints.push(handle);
            parent = body;
        }
        // The flange (ee_link) in the last link's frame: the fixed joints after the last movable one.
        let last = *movable.last().unwrap_or(&0);
        let flange_offset = link_poses[last + 1].inverse() * link_poses[chain.joints().len()];

        let mut world = ArmWorld {
            command: JointCommand { position: spec.arm.home, velocity: [0.0; 6] },
            grip: GripCommand::Open { width_m: spec.gripper.stroke_m },
            spec,
            seed,
            phys,
            chain,
            ur,
            world_from_base,
            flange_offset,
            links,
            link_names,
            joints,
            palm: RigidBodyHandle::invalid(),
            fingers: [RigidBodyHandle::invalid(); 2],
            finger_joints: [MultibodyJointHandle::invalid(); 2],
            parts,
            part_index: Default::default(),
            objects: Vec::new(),
            steps: 0,
            hasher: Xxh3::new(),
            braked: false,
            integral: [0.0; 6],
            last_vel: [Vector3::zeros(); 8],
            acc: [Vector3::zeros(); 8],
        };
        let home = world.spec.arm.home;
        world.set_joint_positions(&home);
        world.build_gripper();
        world.build_objects()?;
        world.part_index = world.parts.iter().enumerate().map(|(i, (h, _))| (*h, i)).collect();
        for (o, m) in world.objects.iter_mut().zip(declared) {
            o.declared_mass_kg = m;
        }
        Ok(world)
    }

    /// Teleports the arm to `q` at rest (setup only: it ignores the physics).
    pub fn set_joint_positions(&mut self, q: &[f64; 6]) {
        let Some((mb, _)) = self.phys.multibody_joints.get_mut(self.joints[0]) else { return };
        // Settles the root's type (fixed base: no degrees of freedom of its own) first.
        mb.forward_kinematics(&self.phys.bodies, true);
        // The arm's joints are the first six generalized coordinates; the pads' follow.
        let mut disp = vec![0.0f32; mb.ndofs()];
        for (i, d) in disp.iter_mut().enumerate().take(6) {
            let current = mb.link(i + 1).map_or(0.0, |l| l.joint.coords()[3]);
            *d = q[i] as f32 - current;
        }
        mb.apply_displacements(&disp);
        mb.generalized_velocity_mut().fill(0.0);
        mb.forward_kinematics(&self.phys.bodies, false);
        mb.update_rigid_bodies(&mut self.phys.bodies, true);
        self.command = JointCommand { position: *q, velocity: [0.0; 6] };
        self.integral = [0.0; 6];
        self.apply_joint_command();
    }

    fn build_gripper(&mut self) {
        let g = self.spec.gripper.clone();
        let wrist = self.links[5];
        let grip_groups =
            InteractionGroups::new(groups::GRIPPER, groups::STATIC | groups::OBJECT, InteractionTestMode::And);
        // The palm is rigid with the last link (the F/T sensor between them is computed, not a
        // joint: see `wrist_wrench`); the pads ride prismatic joints of the same multibody, so
        // the whole arm and gripper are solved exactly in reduced coordinates.
        let half_span = (g.stroke_m / 2.0 + PAD_THICKNESS_M + 0.01) as f32;
        let palm_local = self.flange_offset * Isometry3::translation(PALM_DEPTH_M / 2.0, 0.0, 0.0);
        let palm_collider = ColliderBuilder::cuboid((PALM_DEPTH_M / 2.0) as f32, half_span, 0.035)
            .position(to_pose(&palm_local))
            .mass(g.mass_kg as f32)
            .collision_groups(grip_groups);
        let h = self.phys.insert_collider(palm_collider, Some(wrist));
        self.parts.push((h, Part::Palm));
        self.palm = wrist;
        let flange = to_pose(&self.flange_pose());
        let start = (g.stroke_m / 2.0) as f32;
        for i in 0..2 {
            let side = if i == 0 { 1.0f32 } else { -1.0 };
            let pose = flange * Pose::from_translation(Vector::new(0.0, side * start, 0.0));
            let finger = self.phys.insert_body(RigidBodyBuilder::dynamic().pose(pose).can_sleep(false));
            let pad = ColliderBuilder::cuboid(
                (g.pad_length_m / 2.0) as f32,
                (PAD_THICKNESS_M / 2.0) as f32,
                (PAD_WIDTH_M / 2.0) as f32,
            )
            .translation(Vector::new(
                (PALM_DEPTH_M + g.pad_length_m / 2.0) as f32,
                side * (PAD_THICKNESS_M / 2.0) as f32,
                0.0,
            ))
            .mass((g.mass_kg * FINGER_MASS_FRACTION) as f32)
            .friction(g.pad_friction as f32)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(grip_groups);
            let h = self.phys.insert_collider(pad, Some(finger));
            self.parts.push((h, Part::Pad(i)));
            // Coordinate = this pad's inner face distance from the centre line (half the opening).
            let r_axis = if i == 0 {
                Rotation::from_rotation_arc(Vector::X, Vector::Y)
            } else {
                Rotation::from_rotation_arc(Vector::X, -Vector::Y)
            };
            let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_PRISMATIC_AXES)
                .local_frame1(to_pose(&self.flange_offset) * Pose::from_rotation(r_axis))
                .local_frame2(Pose::from_rotation(r_axis))
                .limits(JointAxis::LinX, [0.0, (g.stroke_m / 2.0) as f32])
                .motor_model(JointAxis::LinX, MotorModel::ForceBased)
                .motor_max_force(JointAxis::LinX, g.max_force_n as f32)
                .build();
            let handle = self
                .phys
                .insert_multibody_joint(wrist, finger, joint)
                .unwrap_or_else(|| unreachable!("a pad on the last link closes no loop"));
            self.finger_joints[i] = handle;
            self.fingers[i] = finger;
        }
        self.apply_grip();
    }

    fn build_objects(&mut self) -> Result<()> {
        let specs = self.spec.objects.clone();
        for (index, o) in specs.into_iter().enumerate() {
            let half = o.half_extents();
            let (pose, half) = match &o.on {
                Placement::Table { xy, yaw } => {
                    let z = self.spec.table.height_m + half[2];
                    (
                        Isometry3::from_parts(
                            Translation3::new(xy[0], xy[1], z),
                            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), *yaw),
                        ),
                        half,
                    )
                }
                Placement::Shelf { level, x } => {
                    let s = &self.spec.shelf;
                    let z = s.levels_m[*level] + half[2];
                    // Spine flush with the shelf's front edge, 1 cm in.
                    let y = s.center_xy[1] - s.depth_m / 2.0 + 0.01 + half[1];
                    (Isometry3::translation(*x, y, z), half)
                }
            };
            let collider = match o.kind {
                ObjectKind::Cylinder => {
                    ColliderBuilder::cylinder(half[2] as f32, half[0] as f32).rotation(Vector::new(FRAC_PI_2, 0.0, 0.0))
                }
                _ => ColliderBuilder::cuboid(half[0] as f32, half[1] as f32, half[2] as f32),
            }
            .mass(o.mass() as f32)
            .friction(o.friction as f32)
            .collision_groups(InteractionGroups::all());
            // Objects at rest fall asleep (a shelf of 40 books costs nothing until touched); a
            // contact, a joint motor or `place_object` wakes them.
            let body = self.phys.insert_body(RigidBodyBuilder::dynamic().pose(to_pose(&pose)));
            let h = self.phys.insert_collider(collider, Some(body));
            self.parts.push((h, Part::Object(index)));
            let colour = ferrobot_core::colour::parse(&o.colour).unwrap_or([128, 128, 128]);
            self.objects.push(WorldObject {
                mass_kg: o.mass(),
                declared_mass_kg: o.mass(),
                half_extents: half,
                colour,
                spec: o,
                body,
            });
        }
        Ok(())
    }

    /// The world's description (after randomization).
    pub fn spec(&self) -> &WorldSpec {
        &self.spec
    }

    /// The seed it was built from.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The arm's kinematic chain (base_link → ee_link).
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The arm's closed-form inverse kinematics (base_link → ee_link).
    pub fn ur(&self) -> &UrKinematics {
        &self.ur
    }

    /// The arm base's pose in the world.
    pub fn world_from_base(&self) -> Isometry3<f64> {
        self.world_from_base
    }

    /// The step (s).
    pub fn dt_s(&self) -> f64 {
        self.spec.physics.dt_s
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.spec.physics.dt_s
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The objects.
    pub fn objects(&self) -> &[WorldObject] {
        &self.objects
    }

    /// The index of the object called `name` (case-insensitive).
    pub fn object_index(&self, name: &str) -> Result<usize> {
        self.objects.iter().position(|o| o.spec.name.eq_ignore_ascii_case(name)).ok_or_else(|| {
            let names: Vec<&str> = self.objects.iter().map(|o| o.spec.name.as_str()).collect();
            let hint = ferrobot_core::suggest::closest(name, names.iter().copied(), 3)
                .map(|s| format!(", did you mean `{s}`?"))
                .unwrap_or_default();
            Sim3dError::UnknownObject { name: name.to_string(), hint }
        })
    }

    /// An object's pose (world).
    pub fn object_pose(&self, index: usize) -> Isometry3<f64> {
        self.objects
            .get(index)
            .and_then(|o| self.phys.bodies.get(o.body))
            .map_or_else(Isometry3::identity, |b| from_pose(b.position()))
    }

    /// An object's linear velocity (m/s).
    pub fn object_velocity(&self, index: usize) -> Vector3<f64> {
        self.objects
            .get(index)
            .and_then(|o| self.phys.bodies.get(o.body))
            .map_or_else(Vector3::zeros, |b| from_vec(b.linvel()))
    }

    /// Sets the joint command for the coming steps.
    pub fn command_joints(&mut self, command: JointCommand) {
        if self.braked {
            return;
        }
        self.command = command;
        self.apply_joint_command();
    }

    /// The last joint command.
    pub fn joint_command(&self) -> JointCommand {
        self.command
    }

    fn apply_joint_command(&mut self) {
        let Some((mb, _)) = self.phys.multibody_joints.get_mut(self.joints[0]) else { return };
        for i in 0..6 {
            if let Some(link) = mb.link_mut(i + 1) {
                link.joint.data.set_motor(
                    JointAxis::AngX,
                    (self.command.position[i] + JOINT_KI * self.integral[i]) as f32,
                    self.command.velocity[i] as f32,
                    MOTOR_STIFFNESS,
                    MOTOR_DAMPING,
                );
            }
        }
        if let Some(b) = self.phys.bodies.get_mut(self.links[0]) {
            b.wake_up(true);
        }
    }

    /// Sets the gripper's command.
    pub fn command_gripper(&mut self, command: GripCommand) {
        self.grip = command;
        self.apply_grip();
    }

    /// The gripper's command.
    pub fn grip_command(&self) -> GripCommand {
        self.grip
    }

    fn apply_grip(&mut self) {
        let g = self.spec.gripper.clone();
        for i in 0..2 {
            let Some((mb, link)) = self.phys.multibody_joints.get_mut(self.finger_joints[i]) else { continue };
            let Some(link) = mb.link_mut(link) else { continue };
            let data = &mut link.joint.data;
            match self.grip {
                GripCommand::Open { width_m } => {
                    let target = (width_m.clamp(0.0, g.stroke_m) / 2.0) as f32;
                    data.set_motor(JointAxis::LinX, target, 0.0, 2000.0, 60.0);
                    data.set_motor_max_force(JointAxis::LinX, g.max_force_n as f32);
                }
                GripCommand::Close { force_n } => {
                    // A velocity motor that saturates at the grip force: once the pads touch,
                    // each pushes with exactly `force_n`.
                    data.set_motor(JointAxis::LinX, 0.0, -0.05, 0.0, 1.0e4);
                    data.set_motor_max_force(JointAxis::LinX, force_n.clamp(0.0, g.max_force_n) as f32);
                }
            }
        }
        if let Some(b) = self.phys.bodies.get_mut(self.links[0]) {
            b.wake_up(true);
        }
    }

    /// The e-stop: the motors hold where the arm is now (brakes engage within this step) and
    /// ignore commands until [`ArmWorld::release_brake`].
    pub fn brake(&mut self) {
        let q = self.joint_positions();
        self.command = JointCommand { position: q, velocity: [0.0; 6] };
        self.integral = [0.0; 6];
        self.apply_joint_command();
        self.braked = true;
    }

    /// Releases the e-stop.
    pub fn release_brake(&mut self) {
        self.braked = false;
    }

    /// Whether the e-stop holds.
    pub fn braked(&self) -> bool {
        self.braked
    }

    /// Advances one step.
    pub fn step(&mut self) {
        let dt = self.spec.physics.dt_s;
        let q = self.joint_positions();
        for (((integral, target), now), speed) in
            self.integral.iter_mut().zip(self.command.position).zip(q).zip(self.command.velocity)
        {
            // The integral is for the static sag under gravity and load: it integrates only
            // while the joint is told to stand (a lag in motion would wind it up and overshoot
            // the stop), and never asks for more than 0.1 rad of offset.
            if speed.abs() < 0.02 {
                *integral = (*integral + (target - now) * dt).clamp(-0.1 / JOINT_KI, 0.1 / JOINT_KI);
            }
        }
        self.apply_joint_command();
        self.phys.step();
        self.steps += 1;
        for (k, h) in self.tracked().into_iter().enumerate() {
            let v = self.phys.bodies.get(h).map_or_else(Vector3::zeros, |b| from_vec(b.linvel()));
            self.acc[k] = (v - self.last_vel[k]) / dt;
            self.last_vel[k] = v;
        }
        // The trajectory hash: every body's pose, every step, in a fixed order (XXH3-128: a
        // SHA-256 of the same bytes cost 3 % of a step of the 40-book world).
        for (_, body) in self.phys.bodies.iter() {
            let p = body.position();
            let mut bytes = [0u8; 28];
            for (chunk, v) in bytes.chunks_exact_mut(4).zip([
                p.translation.x,
                p.translation.y,
                p.translation.z,
                p.rotation.x,
                p.rotation.y,
                p.rotation.z,
                p.rotation.w,
            ]) {
                chunk.copy_from_slice(&v.to_le_bytes());
            }
            self.hasher.update(&bytes);
        }
    }

    /// Advances `n` steps.
    pub fn run(&mut self, n: u64) {
        for _ in 0..n {
            self.step();
        }
    }

    /// The trajectory hash so far: XXH3-128 of every body's pose at every step (f32, little
    /// endian), its first 64 bits as 16 hex digits.
    pub fn trajectory_hash(&self) -> String {
        format!("{:016x}", (self.hasher.digest128() >> 64) as u64)
    }

    /// Joint positions (rad), measured.
    pub fn joint_positions(&self) -> [f64; 6] {
        let mut q = [0.0; 6];
        if let Some((mb, _)) = self.phys.multibody_joints.get(self.joints[0]) {
            for (i, v) in q.iter_mut().enumerate() {
                *v = mb.link(i + 1).map_or(0.0, |l| l.joint.coords()[3] as f64);
            }
        }
        q
    }

    /// Joint velocities (rad/s), measured.
    pub fn joint_velocities(&self) -> [f64; 6] {
        let mut v = [0.0; 6];
        if let Some((mb, _)) = self.phys.multibody_joints.get(self.joints[0]) {
            let all = mb.generalized_velocity();
            for (i, out) in v.iter_mut().enumerate() {
                *out = all.get(i).copied().unwrap_or(0.0) as f64;
            }
        }
        v
    }

    /// The six links and two pads, in the order of the acceleration buffers.
    fn tracked(&self) -> [RigidBodyHandle; 8] {
        let l = &self.links;
        [l[0], l[1], l[2], l[3], l[4], l[5], self.fingers[0], self.fingers[1]]
    }

    /// The joint torques (N·m) the last step needed, by Newton–Euler over the bodies beyond each
    /// joint: their weight and acceleration (as point masses at their centres) and every contact
    /// force on them, about the joint's axis. Rotational inertia terms are left out.
    pub fn joint_torques(&self) -> [f64; 6] {
        let g = Vector3::new(0.0, 0.0, -self.spec.physics.gravity_mps2);
        let tracked = self.tracked();
        // (point, force the joint must supply there) for every body and contact beyond joint i.
        let mut loads: Vec<(usize, Vector3<f64>, Vector3<f64>)> = Vec::new();
        for (k, h) in tracked.iter().enumerate() {
            let Some(b) = self.phys.bodies.get(*h) else { continue };
            // Pads hang from the last link.
            let link = k.min(5);
            loads.push((link, from_vec(b.center_of_mass()), b.mass() as f64 * (self.acc[k] - g)));
            for c in b.colliders() {
                for (point, f) in self.contact_forces_on(*c) {
                    loads.push((link, point, -f));
                }
            }
        }
        let mut tau = [0.0; 6];
        for (i, t) in tau.iter_mut().enumerate() {
            let Some(body) = self.phys.bodies.get(self.links[i]) else { continue };
            let Some(joint) = self.chain.movable_joints().nth(i) else { continue };
            let pose = from_pose(body.position());
            let axis = pose.rotation * joint.axis.into_inner();
            let origin = pose.translation.vector;
            let moment: Vector3<f64> =
                loads.iter().filter(|(link, _, _)| *link >= i).map(|(_, p, f)| (p - origin).cross(f)).sum();
            *t = moment.dot(&axis);
        }
        tau
    }

    /// The flange (`ee_link`) pose in the world, measured.
    pub fn flange_pose(&self) -> Isometry3<f64> {
        self.phys
            .bodies
            .get(self.links[5])
            .map_or_else(Isometry3::identity, |b| from_pose(b.position()) * self.flange_offset)
    }

    /// The tool centre point (between the pads' centres) in the world, measured.
    pub fn tcp_pose(&self) -> Isometry3<f64> {
        self.flange_pose() * self.tcp_offset()
    }

    /// Where the TCP would be at the commanded joint values (world): forward kinematics.
    pub fn commanded_tcp_pose(&self) -> Isometry3<f64> {
        match self.chain.fk(&self.command.position) {
            Ok(flange) => self.world_from_base * flange * self.tcp_offset(),
            Err(_) => self.tcp_pose(),
        }
    }

    /// The TCP in the flange frame.
    pub fn tcp_offset(&self) -> Isometry3<f64> {
        Isometry3::translation(PALM_DEPTH_M + self.spec.gripper.pad_length_m / 2.0, 0.0, 0.0)
    }

    /// The opening between the pads (m), measured.
    pub fn finger_opening_m(&self) -> f64 {
        let palm = self.flange_pose();
        let mut width = 0.0;
        for (i, &f) in self.fingers.iter().enumerate() {
            if let Some(b) = self.phys.bodies.get(f) {
                let local = palm.inverse() * from_pose(b.position());
                let side = if i == 0 { 1.0 } else { -1.0 };
                width += side * local.translation.y;
            }
        }
        width
    }

    /// The wrist force/torque sensor's reading in the flange frame (N, N·m): the force and torque
    /// the gripper exerts on the flange, from the gripper's momentum balance — gravity and the
    /// accelerations of the palm and pads, and every contact force on them (normal and friction,
    /// at its contact point). The gripper's rotational inertia terms are left out (its bodies are
    /// small and slow; below 0.05 N·m at the arm's speed limit).
    pub fn wrist_wrench(&self) -> ferrobot_core::hardware::Wrench {
        let flange = self.flange_pose();
        let g = Vector3::new(0.0, 0.0, -self.spec.physics.gravity_mps2);
        let origin = flange.translation.vector;
        let mut force = Vector3::zeros();
        let mut torque = Vector3::zeros();
        // The palm is a collider on the last link: its own mass at its own centre, moving with
        // that link; the pads are bodies of their own.
        let palm_centre = (flange * Isometry3::translation(PALM_DEPTH_M / 2.0, 0.0, 0.0)).translation.vector;
        let f = self.spec.gripper.mass_kg * (g - self.acc[5]);
        force += f;
        torque += (palm_centre - origin).cross(&f);
        for (k, h) in [self.fingers[0], self.fingers[1]].into_iter().enumerate() {
            let Some(b) = self.phys.bodies.get(h) else { continue };
            let f = b.mass() as f64 * (g - self.acc[6 + k]);
            force += f;
            torque += (from_vec(b.center_of_mass()) - origin).cross(&f);
        }
        let gripper: Vec<ColliderHandle> =
            self.parts.iter().filter(|(_, p)| matches!(p, Part::Palm | Part::Pad(_))).map(|(h, _)| *h).collect();
        for &h in &gripper {
            for (point, f) in self.contact_forces_on(h) {
                force += f;
                torque += (point - origin).cross(&f);
            }
        }
        let r = flange.rotation.inverse();
        let (f, t) = (r * force, r * torque);
        ferrobot_core::hardware::Wrench { force_n: [f.x, f.y, f.z], torque_nm: [t.x, t.y, t.z] }
    }

    /// Every contact force on collider `h` this step: (world point, force on `h`'s body, N),
    /// normal and friction, from the solver's impulses over the step.
    fn contact_forces_on(&self, h: ColliderHandle) -> Vec<(Vector3<f64>, Vector3<f64>)> {
        let dt = self.spec.physics.dt_s;
        let mut out = Vec::new();
        for pair in self.phys.narrow_phase.contact_pairs_with(h) {
            let first = pair.collider1 == h;
            let Some(body) =
                self.phys.colliders.get(pair.collider1).and_then(|c| c.parent()).and_then(|b| self.phys.bodies.get(b))
            else {
                continue;
            };
            let com1 = from_vec(body.center_of_mass());
            for m in pair.solver_manifolds() {
                let n = from_vec(m.data.normal);
                for p in &m.points {
                    // The impulse on the first collider's body: pushed away from the second
                    // (against the normal, which points from the first to the second).
                    // Friction: the solver keeps its world-space vector for the last substep
                    // only; over the step it scales as the normal impulse does.
                    let scale = if p.data.warmstart_impulse > 1e-12 {
                        (p.data.impulse / p.data.warmstart_impulse) as f64
                    } else {
                        self.spec.physics.solver_iterations as f64
                    };
                    let on_first = -n * p.data.impulse as f64 + from_vec(p.data.warmstart_tangent_world) * scale;
                    let f = if first { on_first } else { -on_first } / dt;
                    out.push((com1 + from_vec(p.data.solver_dp1), f));
                }
            }
        }
        out
    }

    /// Each pad's finger-force sensor (N): the force pushing the pad open along the closing
    /// axis, from all its contacts (what a load cell behind the pad reads; a pad pressed on the
    /// table from above reads nothing).
    pub fn pad_forces_n(&self) -> [f64; 2] {
        let open_axis = self.flange_pose().rotation * Vector3::y();
        let mut out = [0.0; 2];
        for (h, part) in &self.parts {
            if let Part::Pad(i) = part {
                let side = if *i == 0 { 1.0 } else { -1.0 };
                let f: Vector3<f64> = self.contact_forces_on(*h).into_iter().map(|(_, f)| f).sum();
                out[*i] = (side * f.dot(&open_axis)).max(0.0);
            }
        }
        out
    }

    /// Contacts this step with a normal force above zero: (part, part, force N).
    pub fn contacts(&self) -> Vec<(Part, Part, f64)> {
        let dt = self.spec.physics.dt_s;
        let part_of = |h: ColliderHandle| self.part_index.get(&h).map(|&i| self.parts[i].1.clone());
        let mut out = Vec::new();
        for pair in self.phys.narrow_phase.contact_pairs() {
            let imp = pair.total_impulse_magnitude() as f64;
            if imp > 0.0
                && let (Some(a), Some(b)) = (part_of(pair.collider1), part_of(pair.collider2))
            {
                out.push((a, b, imp / dt));
            }
        }
        out
    }

    /// Normal contact force between the table and object `index` (N).
    pub fn support_force_n(&self, index: usize) -> f64 {
        self.contacts()
            .into_iter()
            .filter(|(a, b, _)| matches!((a, b), (Part::Object(i), Part::Fixture(_)) | (Part::Fixture(_), Part::Object(i)) if *i == index))
            .map(|(_, _, f)| f)
            .sum()
    }

    /// The object held between the pads (touching both), if any.
    pub fn held_object(&self) -> Option<usize> {
        let mut touching: [Vec<usize>; 2] = [Vec::new(), Vec::new()];
        for (a, b, _) in self.contacts() {
            if let (Part::Pad(p), Part::Object(o)) | (Part::Object(o), Part::Pad(p)) = (a, b) {
                touching[p].push(o);
            }
        }
        touching[1].iter().copied().find(|o| touching[0].contains(o))
    }

    /// The arm links' names, shoulder to wrist 3.
    pub fn link_names(&self) -> &[String] {
        &self.link_names
    }

    /// Poses of the arm links (world), shoulder to wrist 3, then the palm and both fingers.
    pub fn link_poses(&self) -> Vec<Isometry3<f64>> {
        self.links
            .iter()
            .chain([&self.palm])
            .chain(self.fingers.iter())
            .filter_map(|h| self.phys.bodies.get(*h))
            .map(|b| from_pose(b.position()))
            .collect()
    }

    /// Every collider's handle and what it belongs to.
    pub(crate) fn part_handles(&self) -> Vec<(ColliderHandle, Part)> {
        self.parts.clone()
    }

    /// Every collider and what it belongs to.
    pub fn parts(&self) -> impl Iterator<Item = (&Part, &Collider)> {
        self.parts.iter().filter_map(|(h, p)| self.phys.colliders.get(*h).map(|c| (p, c)))
    }

    /// Moves object `index` to `pose` at rest (setup and fault injection).
    pub fn place_object(&mut self, index: usize, pose: &Isometry3<f64>) {
        if let Some(b) = self.objects.get(index).and_then(|o| self.phys.bodies.get_mut(o.body)) {
            b.set_position(to_pose(pose), true);
            b.set_linvel(Vector::ZERO, true);
            b.set_angvel(Vector::ZERO, true);
        }
    }

    /// Changes object `index`'s mass (kg): a book heavier than declared.
    pub fn set_object_mass(&mut self, index: usize, mass_kg: f64) {
        let Some(o) = self.objects.get_mut(index) else { return };
        o.mass_kg = mass_kg;
        let handles: Vec<ColliderHandle> =
            self.phys.bodies.get(o.body).map(|b| b.colliders().to_vec()).unwrap_or_default();
        for h in handles {
            if let Some(c) = self.phys.colliders.get_mut(h) {
                c.set_mass(mass_kg as f32);
            }
        }
    }

    /// Changes the pads' friction coefficient: a slipping grasp.
    pub fn set_pad_friction(&mut self, friction: f64) {
        for (h, part) in &self.parts {
            if matches!(part, Part::Pad(_))
                && let Some(c) = self.phys.colliders.get_mut(*h)
            {
                c.set_friction(friction as f32);
            }
        }
    }
}

/// Draws the spec's randomization from `seed`: frictions and masses scaled, table objects moved.
fn randomize(spec: &mut WorldSpec, seed: u64) {
    let r = spec.randomize.clone();
    if r.friction == 0.0 && r.mass == 0.0 && r.position_m == 0.0 {
        return;
    }
    let mut rng = ferrobot_core::seeded_stream(seed, 0x3D);
    let scale = |spread: f64, rng: &mut rand_chacha::ChaCha8Rng| {
        if spread > 0.0 { 1.0 + rng.random_range(-spread..=spread) } else { 1.0 }
    };
    spec.table.friction *= scale(r.friction, &mut rng);
    spec.shelf.friction *= scale(r.friction, &mut rng);
    for o in &mut spec.objects {
        o.friction *= scale(r.friction, &mut rng);
        let m = o.mass();
        o.mass_kg = Some(m * scale(r.mass, &mut rng));
        if let Placement::Table { xy, .. } = &mut o.on
            && r.position_m > 0.0
        {
            xy[0] += rng.random_range(-r.position_m..=r.position_m);
            xy[1] += rng.random_range(-r.position_m..=r.position_m);
        }
    }
}
