//! The arm world as the robot seam's 3-D view ([`ferrobot_core::view3d`]): one body per collider
//! (the floor left out), shaped and coloured as the cameras draw it, posed from the physics.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::ColliderHandle;

use ferrobot_core::view3d::{Body3, BodyRole, Pose3, Shape3};

use crate::camera::part_colour;
use crate::convert::from_pose;
use crate::world::{ArmWorld, Part};

/// The bodies of a world and, for each, its collider and the shape's pose in the collider's frame.
pub(crate) struct View {
    pub(crate) bodies: Vec<Body3>,
    frames: Vec<(ColliderHandle, Isometry3<f64>)>,
}

/// A collider's shape in the view's terms, with the shape's pose in the collider's frame (the
/// view's cylinders and capsules stand on z, rapier's on y or along a segment).
pub(crate) fn shape_of(shape: &dyn rapier3d::parry::shape::Shape) -> Option<(Shape3, Isometry3<f64>)> {
    if let Some(c) = shape.as_cuboid() {
        let h = c.half_extents;
        return Some((Shape3::Box { half_extents: [h.x as f64, h.y as f64, h.z as f64] }, Isometry3::identity()));
    }
    if let Some(c) = shape.as_cylinder() {
        let to_y = Isometry3::rotation(Vector3::x() * -std::f64::consts::FRAC_PI_2);
        return Some((Shape3::Cylinder { radius: c.radius as f64, half_height: c.half_height as f64 }, to_y));
    }
    if let Some(c) = shape.as_ball() {
        return Some((Shape3::Sphere { radius: c.radius as f64 }, Isometry3::identity()));
    }
    if let Some(c) = shape.as_capsule() {
        let (a, b) = (c.segment.a, c.segment.b);
        let (a, b) = (Point3::new(a.x as f64, a.y as f64, a.z as f64), Point3::new(b.x as f64, b.y as f64, b.z as f64));
        let axis = b - a;
        let rot = UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(UnitQuaternion::identity);
        let mid = Translation3::from(nalgebra::center(&a, &b).coords);
        let shape = Shape3::Capsule { radius: c.radius as f64, half_height: axis.norm() / 2.0 };
        return Some((shape, Isometry3::from_parts(mid, rot)));
    }
    None
}

impl View {
    pub(crate) fn new(world: &ArmWorld) -> View {
        let mut bodies = Vec::new();
        let mut frames = Vec::new();
        for (h, part) in world.part_handles() {
            if matches!(&part, Part::Fixture(n) if n == "floor") {
                continue;
            }
            let Some((shape, local)) = world.phys.colliders.get(h).and_then(|c| shape_of(c.shape())) else { continue };
            let (name, role, object, label) = match &part {
                Part::Fixture(n) => (n.clone(), BodyRole::Fixture, None, None),
                Part::Link(n) => (n.clone(), BodyRole::Link, None, None),
                Part::Palm => ("palm".to_owned(), BodyRole::Gripper, None, None),
                Part::Pad(i) => (format!("pad_{i}"), BodyRole::Gripper, None, None),
                Part::Object(i) => {
                    let o = &world.objects()[*i];
                    (o.spec.name.clone(), BodyRole::Object, Some(*i), o.spec.title.clone())
                }
            };
            bodies.push(Body3 { name, role, shape, colour: part_colour(&part, world), object, label });
            frames.push((h, local));
        }
        View { bodies, frames }
    }

    /// Every body's pose now.
    pub(crate) fn poses(&self, world: &ArmWorld) -> Vec<Pose3> {
        self.frames
            .iter()
            .map(|(h, local)| {
                let pose = world.phys.colliders.get(*h).map_or_else(Isometry3::identity, |c| from_pose(c.position()));
                let p = pose * local;
                let q = p.rotation.quaternion();
                Pose3 {
                    position: [p.translation.x, p.translation.y, p.translation.z],
                    orientation: [q.i, q.j, q.k, q.w],
                }
            })
            .collect()
    }
}
