//! Serial kinematic chains: loading from URDF, planar N-link arms, FK and geometric Jacobians.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use nalgebra::{Isometry3, Matrix6xX, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::Rng;

use crate::error::KinError;
use crate::pose::pose_from_xyz_rpy;

/// How a joint moves its child link relative to its parent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum JointKind {
    /// No motion: the child is rigidly attached.
    Fixed,
    /// Rotation about the axis (rad) between limits.
    Revolute,
    /// Rotation about the axis (rad) without limits.
    Continuous,
    /// Translation along the axis (m) between limits.
    Prismatic,
}

impl JointKind {
    /// Whether the joint has a variable (everything but [`JointKind::Fixed`]).
    pub fn is_movable(self) -> bool {
        self != JointKind::Fixed
    }

    /// The URDF name of the joint type.
    pub fn urdf_name(self) -> &'static str {
        match self {
            JointKind::Fixed => "fixed",
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
        }
    }
}

/// A joint's position limits (rad for rotary joints, m for prismatic); infinite when unlimited.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lowest allowed value (rad or m).
    pub lower: f64,
    /// Highest allowed value (rad or m).
    pub upper: f64,
}

impl JointLimits {
    /// No limits at all (a continuous joint).
    pub const UNLIMITED: JointLimits = JointLimits { lower: f64::NEG_INFINITY, upper: f64::INFINITY };

    /// Whether `value` lies within the limits (inclusive).
    pub fn contains(&self, value: f64) -> bool {
        value >= self.lower && value <= self.upper
    }

    /// `value` moved to the nearest point within the limits.
    pub fn clamp(&self, value: f64) -> f64 {
        value.clamp(self.lower, self.upper)
    }

    /// The interval random configurations are drawn from: the limits where they are finite,
    /// otherwise [−π, π] (one full turn; for a prismatic joint without limits, ±π m).
    pub fn sampling_interval(&self) -> (f64, f64) {
        use std::f64::consts::PI;
        let lower = if self.lower.is_finite() { self.lower } else { -PI };
        let upper = if self.upper.is_finite() { self.upper } else { PI };
        (lower, upper.max(lower))
    }
}

/// One joint of a chain, with its parent and child links.
#[derive(Debug, Clone)]
pub struct ChainJoint {
    /// The joint's name (from the URDF, or `joint1`… for planar arms).
    pub name: String,
    /// How it moves.
    pub kind: JointKind,
    /// The link it hangs from.
    pub parent_link: String,
    /// The link it moves.
    pub child_link: String,
    /// Pose of the joint frame in the parent link's frame at zero joint value (URDF `<origin>`).
    pub origin: Isometry3<f64>,
    /// Motion axis in the joint frame (unit vector; +z for fixed joints).
    pub axis: Unit<Vector3<f64>>,
    /// Position limits (rad or m); [`JointLimits::UNLIMITED`] for continuous and fixed joints.
    pub limits: JointLimits,
    /// Largest speed (rad/s or m/s) from the URDF's `<limit velocity>`; infinite when the URDF
    /// gives none (continuous joints without `<limit>`, fixed joints, planar arms).
    pub max_velocity: f64,
}

impl ChainJoint {
    /// The child's pose in the parent's frame at joint value `q` (rad or m).
    fn transform(&self, q: f64) -> Isometry3<f64> {
        self.origin * self.transform_motion(q)
    }

    /// The joint's own motion (after its origin) at value `q`.
    fn transform_motion(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Fixed => Isometry3::identity(),
            JointKind::Revolute | JointKind::Continuous => {
                Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&self.axis, q))
            }
            JointKind::Prismatic => {
                Isometry3::from_parts(Translation3::from(self.axis.into_inner() * q), UnitQuaternion::identity())
            }
        }
    }
}

/// A serial chain of links from a base link to a tip link.
///
/// Joint vectors list the *movable* joints from base to tip, in rad (rotary) or m (prismatic).
/// Only the path from the base to the tip is kept; branches (grippers, sensors) are dropped, and
/// `<mimic>` joints are treated as independent joints.
#[derive(Debug, Clone)]
pub struct Chain {
    source_name: String,
    base_link: String,
    joints: Vec<ChainJoint>,
    /// Index into `joints` of each movable joint, in order.
    movable: Vec<usize>,
}

/// The line a movable joint acts along, in the base frame at some configuration.
#[derive(Debug, Clone, Copy)]
pub struct JointAxis {
    /// A point on the axis: the joint frame's origin (m).
    pub point: Point3<f64>,
    /// The axis direction (unit vector).
    pub direction: Unit<Vector3<f64>>,
    /// Whether the joint translates along the axis (prismatic) rather than rotating about it.
    pub prismatic: bool,
}

impl Chain {
    /// Loads the chain from the URDF's root link to `tip` (or to its only leaf link when `tip` is
    /// `None`).
    pub fn from_urdf_file(path: impl AsRef<Path>, tip: Option<&str>) -> Result<Chain, KinError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|error| KinError::Io { path: path.display().to_string(), message: error.to_string() })?;
        Chain::from_urdf_str(&text, &path.display().to_string(), tip)
    }

    /// Like [`Chain::from_urdf_file`], from URDF text; `source_name` names it in errors.
    pub fn from_urdf_str(text: &str, source_name: &str, tip: Option<&str>) -> Result<Chain, KinError> {
        // urdf-rs reports XML syntax errors without a position; roxmltree has one.
        if let Err(error) = roxmltree::Document::parse(text) {
            return Err(KinError::UrdfParse { source_name: source_name.to_string(), message: error.to_string() });
        }
        let robot = urdf_rs::read_from_string(text).map_err(|error| KinError::UrdfParse {
            source_name: source_name.to_string(),
            message: error.to_string(),
        })?;
        let source = source_name.to_string();
        let bad_tree = |message: String| KinError::BadTree { source_name: source.clone(), message };
        let link_names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        let link_set: HashSet<&str> = link_names.iter().copied().collect();
        let available = || link_names.join(", ");

        // child link -> the joint that moves it; a link with two parents is not a tree.
        let mut parent_joint: HashMap<&str, usize> = HashMap::new();
        let mut has_children: HashSet<&str> = HashSet::new();
        for (index, joint) in robot.joints.iter().enumerate() {
            for (role, link) in [("parent", &joint.parent.link), ("child", &joint.child.link)] {
                if !link_set.contains(link.as_str()) {
                    return Err(bad_tree(format!(
                        "joint `{}` names {role} link `{link}`, which is not defined (links: {})",
                        joint.name,
                        available()
                    )));
                }
            }
            if let Some(previous) = parent_joint.insert(joint.child.link.as_str(), index) {
                return Err(bad_tree(format!(
                    "link `{}` is the child of both `{}` and `{}`",
                    joint.child.link, robot.joints[previous].name, joint.name
                )));
            }
            has_children.insert(joint.parent.link.as_str());
        }
        let roots: Vec<&str> = link_names.iter().copied().filter(|l| !parent_joint.contains_key(l)).collect();
        let root = match roots.as_slice() {
            [one] => *one,
            [] => return Err(bad_tree("the joints form a cycle: no root link".into())),
            many => {
                return Err(bad_tree(format!(
                    "the URDF has several root links ({}); it must be one tree",
                    many.join(", ")
                )));
            }
        };
        let tip = match tip {
            Some(tip) => {
                if !link_set.contains(tip) {
                    return Err(KinError::UnknownLink {
                        source_name: source.clone(),
                        link: tip.to_string(),
                        available: available(),
                    });
                }
                tip
            }
            None => {
                let leaves: Vec<&str> = link_names.iter().copied().filter(|l| !has_children.contains(l)).collect();
                match leaves.as_slice() {
                    [one] => *one,
                    many => {
                        return Err(KinError::AmbiguousTip { source_name: source.clone(), leaves: many.join(", ") });
                    }
                }
            }
        };

        // Walk up from the tip; the path is at most as long as the joint list, which also
        // guards against cycles that slipped past the root check.
        let mut path = Vec::new();
        let mut link = tip;
        while link != root {
            let Some(&index) = parent_joint.get(link) else {
                return Err(bad_tree(format!("link `{link}` is not connected to `{root}`")));
            };
            path.push(index);
            if path.len() > robot.joints.len() {
                return Err(bad_tree("the joints form a cycle".into()));
            }
            link = robot.joints[index].parent.link.as_str();
        }
        path.reverse();

        let mut joints = Vec::with_capacity(path.len());
        for index in path {
            let joint = &robot.joints[index];
            let kind = match joint.joint_type {
                urdf_rs::JointType::Fixed => JointKind::Fixed,
                urdf_rs::JointType::Revolute => JointKind::Revolute,
                urdf_rs::JointType::Continuous => JointKind::Continuous,
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                ref other => {
                    return Err(KinError::UnsupportedJoint {
                        source_name: source.clone(),
                        joint: joint.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    });
                }
            };
            let axis_raw = joint.axis.xyz.0;
            let axis = if kind.is_movable() {
                let v = Vector3::from(axis_raw);
                if !(v.norm() > 1e-12 && v.iter().all(|c| c.is_finite())) {
                    return Err(KinError::BadAxis {
                        source_name: source.clone(),
                        joint: joint.name.clone(),
                        axis: axis_raw,
                    });
                }
                Unit::new_normalize(v)
            } else {
                Vector3::z_axis()
            };
            let limits = match kind {
                JointKind::Revolute | JointKind::Prismatic => {
                    // urdf-rs fills a missing <limit> with zeros; a real one always has a
                    // velocity, so all-zero means absent (the joint would silently lock at 0).
                    if joint.limit == urdf_rs::JointLimit::default() {
                        return Err(KinError::MissingLimit {
                            source_name: source.clone(),
                            joint: joint.name.clone(),
                            kind: kind.urdf_name(),
                        });
                    }
                    let (lower, upper) = (joint.limit.lower, joint.limit.upper);
                    if lower.is_nan() || upper.is_nan() || lower > upper {
                        return Err(KinError::BadLimits {
                            source_name: source.clone(),
                            joint: joint.name.clone(),
                            lower,
                            upper,
                        });
                    }
                    JointLimits { lower, upper }
                }
                JointKind::Continuous | JointKind::Fixed => JointLimits::UNLIMITED,
            };
            joints.push(ChainJoint {
                name: joint.name.clone(),
                kind,
                parent_link: joint.parent.link.clone(),
                child_link: joint.child.link.clone(),
                origin: pose_from_xyz_rpy(joint.origin.xyz.0, joint.origin.rpy.0),
                axis,
                limits,
                max_velocity: if kind.is_movable() && joint.limit.velocity > 0.0 {
                    joint.limit.velocity
                } else {
                    f64::INFINITY
                },
            });
        }
        Ok(Chain::from_joints(source, root.to_string(), joints))
    }

    /// A planar arm in the base's x–y plane: one continuous joint about +z per link, each link
    /// along its own +x. Links are `base`, `link1`…`linkN` and `tip` (the end of the last link).
    pub fn planar(link_lengths_m: &[f64]) -> Result<Chain, KinError> {
        if link_lengths_m.is_empty() {
            return Err(KinError::InvalidParameter {
                name: "link count".into(),
                value: 0.0,
                reason: "a planar arm needs at least one link",
            });
        }
        let mut joints = Vec::with_capacity(link_lengths_m.len() + 1);
        let mut previous_length = 0.0;
        for (index, &length) in link_lengths_m.iter().enumerate() {
            if !(length.is_finite() && length > 0.0) {
                return Err(KinError::InvalidParameter {
                    name: format!("link {} length (m)", index + 1),
                    value: length,
                    reason: "must be a finite number > 0",
                });
            }
            joints.push(ChainJoint {
                name: format!("joint{}", index + 1),
                kind: JointKind::Continuous,
                parent_link: if index == 0 { "base".into() } else { format!("link{index}") },
                child_link: format!("link{}", index + 1),
                origin: Isometry3::translation(previous_length, 0.0, 0.0),
                axis: Vector3::z_axis(),
                limits: JointLimits::UNLIMITED,
                max_velocity: f64::INFINITY,
            });
            previous_length = length;
        }
        joints.push(ChainJoint {
            name: "tip_joint".into(),
            kind: JointKind::Fixed,
            parent_link: format!("link{}", link_lengths_m.len()),
            child_link: "tip".into(),
            origin: Isometry3::translation(previous_length, 0.0, 0.0),
            axis: Vector3::z_axis(),
            limits: JointLimits::UNLIMITED,
            max_velocity: f64::INFINITY,
        });
        Ok(Chain::from_joints(format!("planar arm {link_lengths_m:?}"), "base".into(), joints))
    }

    fn from_joints(source_name: String, base_link: String, joints: Vec<ChainJoint>) -> Chain {
        let movable = joints.iter().enumerate().filter(|(_, j)| j.kind.is_movable()).map(|(i, _)| i).collect();
        Chain { source_name, base_link, joints, movable }
    }

    /// Where the chain came from (file name, or a description for planar arms).
    pub fn source_name(&self) -> &str {
        &self.source_name
    }

    /// Number of movable joints: the length of every joint vector.
    pub fn dof(&self) -> usize {
        self.movable.len()
    }

    /// The base link's name.
    pub fn base_link(&self) -> &str {
        &self.base_link
    }

    /// The tip link's name.
    pub fn tip_link(&self) -> &str {
        self.joints.last().map_or(self.base_link.as_str(), |j| j.child_link.as_str())
    }

    /// Every joint from base to tip, fixed ones included.
    pub fn joints(&self) -> &[ChainJoint] {
        &self.joints
    }

    /// The movable joints, in joint-vector order.
    pub fn movable_joints(&self) -> impl Iterator<Item = &ChainJoint> + '_ {
        self.movable.iter().map(|&i| &self.joints[i])
    }

    /// Names of the movable joints, in joint-vector order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.movable_joints().map(|j| j.name.as_str()).collect()
    }

    /// Limits of the movable joints, in joint-vector order.
    pub fn limits(&self) -> Vec<JointLimits> {
        self.movable_joints().map(|j| j.limits).collect()
    }

    /// Speed limits (rad/s or m/s) of the movable joints, in joint-vector order; infinite where
    /// the URDF gives none.
    pub fn velocity_limits(&self) -> Vec<f64> {
        self.movable_joints().map(|j| j.max_velocity).collect()
    }

    /// Replaces the limits of movable joint `index` (for planar arms, which start unlimited).
    pub fn set_limits(&mut self, index: usize, limits: JointLimits) -> Result<(), KinError> {
        let Some(&joint_index) = self.movable.get(index) else {
            return Err(KinError::InvalidParameter {
                name: "joint index".into(),
                value: index as f64,
                reason: "must be below the chain's number of movable joints",
            });
        };
        let joint = &mut self.joints[joint_index];
        if limits.lower.is_nan() || limits.upper.is_nan() || limits.lower > limits.upper {
            return Err(KinError::BadLimits {
                source_name: self.source_name.clone(),
                joint: joint.name.clone(),
                lower: limits.lower,
                upper: limits.upper,
            });
        }
        joint.limits = limits;
        if joint.kind == JointKind::Continuous && limits != JointLimits::UNLIMITED {
            joint.kind = JointKind::Revolute;
        }
        Ok(())
    }

    /// Names of every link on the chain, base first: the order of [`Chain::fk_links`].
    pub fn link_names(&self) -> Vec<&str> {
        std::iter::once(self.base_link.as_str()).chain(self.joints.iter().map(|j| j.child_link.as_str())).collect()
    }

    /// Checks that `q` has one finite value per movable joint.
    pub fn check_joints(&self, q: &[f64]) -> Result<(), KinError> {
        if q.len() != self.dof() {
            return Err(KinError::JointCount {
                expected: self.dof(),
                found: q.len(),
                base: self.base_link.clone(),
                tip: self.tip_link().to_string(),
                names: self.joint_names().join(", "),
            });
        }
        for (index, (&value, joint)) in q.iter().zip(self.movable_joints()).enumerate() {
            if !value.is_finite() {
                return Err(KinError::NonFiniteJoint { index, joint: joint.name.clone(), value });
            }
        }
        Ok(())
    }

    /// Whether every joint value lies within its limits.
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.dof() && self.movable_joints().zip(q).all(|(j, &v)| j.limits.contains(v))
    }

    /// A configuration drawn uniformly within the limits (see [`JointLimits::sampling_interval`]).
    pub fn random_configuration(&self, rng: &mut impl Rng) -> Vec<f64> {
        self.movable_joints()
            .map(|j| {
                let (lower, upper) = j.limits.sampling_interval();
                if upper > lower { rng.random_range(lower..=upper) } else { lower }
            })
            .collect()
    }

    /// Pose of the tip link in the base frame.
    pub fn fk(&self, q: &[f64]) -> Result<Isometry3<f64>, KinError> {
        self.check_joints(q)?;
        Ok(self.fk_unchecked(q))
    }

    /// Pose of every link in the base frame, in [`Chain::link_names`] order (base first).
    pub fn fk_links(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>, KinError> {
        self.check_joints(q)?;
        let mut poses = Vec::with_capacity(self.joints.len() + 1);
        let mut pose = Isometry3::identity();
        poses.push(pose);
        let mut values = q.iter();
        for joint in &self.joints {
            let value = if joint.kind.is_movable() { values.next().copied().unwrap_or(0.0) } else { 0.0 };
            pose *= joint.transform(value);
            poses.push(pose);
        }
        Ok(poses)
    }

    /// Pose of the named link in the base frame.
    pub fn link_pose(&self, q: &[f64], link: &str) -> Result<Isometry3<f64>, KinError> {
        let names = self.link_names();
        let Some(index) = names.iter().position(|&n| n == link) else {
            return Err(KinError::UnknownLink {
                source_name: self.source_name.clone(),
                link: link.to_string(),
                available: names.join(", "),
            });
        };
        Ok(self.fk_links(q)?[index])
    }

    /// Tip pose without validating `q` (the caller guarantees its length).
    pub(crate) fn fk_unchecked(&self, q: &[f64]) -> Isometry3<f64> {
        let mut pose = Isometry3::identity();
        let mut values = q.iter();
        for joint in &self.joints {
            let value = if joint.kind.is_movable() { values.next().copied().unwrap_or(0.0) } else { 0.0 };
            pose *= joint.transform(value);
        }
        pose
    }

    /// Axis of every movable joint in the base frame at configuration `q`.
    pub fn joint_axes(&self, q: &[f64]) -> Result<Vec<JointAxis>, KinError> {
        self.check_joints(q)?;
        Ok(self.tip_and_axes(q).1)
    }

    fn tip_and_axes(&self, q: &[f64]) -> (Isometry3<f64>, Vec<JointAxis>) {
        let mut axes = Vec::with_capacity(self.dof());
        let mut pose = Isometry3::identity();
        let mut values = q.iter();
        for joint in &self.joints {
            if joint.kind.is_movable() {
                // The joint frame is the parent pose times the origin; its motion neither moves
                // that frame's origin nor turns its axis, so the axis line is known before it.
                let frame = pose * joint.origin;
                axes.push(JointAxis {
                    point: Point3::from(frame.translation.vector),
                    direction: Unit::new_unchecked(frame.rotation * joint.axis.into_inner()),
                    prismatic: joint.kind == JointKind::Prismatic,
                });
                pose = frame * joint.transform_motion(values.next().copied().unwrap_or(0.0));
            } else {
                pose *= joint.origin;
            }
        }
        (pose, axes)
    }

    /// Geometric Jacobian of the tip link's origin in the base frame, 6 × dof.
    ///
    /// Rows 0–2 are the linear velocity (m/s per unit joint rate), rows 3–5 the angular velocity
    /// (rad/s per unit joint rate): `[v; ω] = J q̇`, the convention of KDL and MoveIt.
    pub fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>, KinError> {
        self.check_joints(q)?;
        Ok(self.jacobian_unchecked(q).1)
    }

    /// Tip pose and Jacobian together, without validating `q`.
    pub(crate) fn jacobian_unchecked(&self, q: &[f64]) -> (Isometry3<f64>, Matrix6xX<f64>) {
        let (tip, axes) = self.tip_and_axes(q);
        let tip_point = tip.translation.vector;
        let mut jacobian = Matrix6xX::zeros(axes.len());
        for (column, axis) in axes.iter().enumerate() {
            let z = axis.direction.into_inner();
            if axis.prismatic {
                jacobian.fixed_view_mut::<3, 1>(0, column).copy_from(&z);
            } else {
                let linear = z.cross(&(tip_point - axis.point.coords));
                jacobian.fixed_view_mut::<3, 1>(0, column).copy_from(&linear);
                jacobian.fixed_view_mut::<3, 1>(3, column).copy_from(&z);
            }
        }
        (tip, jacobian)
    }
}
