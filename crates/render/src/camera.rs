//! Pinhole cameras in the ROS optical convention.
//!
//! The camera frame has **z forward** (along the optical axis), **x right** and **y down** in the
//! image, as ROS's `*_optical_frame` (REP 103) and OpenCV. A point `(x, y, z)` in the camera frame
//! with `z > 0` lands at the continuous image coordinates `u = fx·x/z + cx`, `v = fy·y/z + cy`, and
//! **integer coordinates are pixel centres** (OpenCV's convention): pixel `(0, 0)` covers
//! `[-0.5, 0.5)²`, so a centred principal point is `cx = (width − 1)/2`.

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::RenderError;

/// The largest image side accepted (the rasterizer's fixed-point range is sized for it).
pub const MAX_IMAGE_SIDE: u32 = 8192;

/// Pinhole intrinsics: focal lengths and principal point in pixels, and the image size.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Intrinsics {
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels (pixel centres at integers).
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
}

impl Intrinsics {
    /// Checked intrinsics: focal lengths finite and positive, principal point finite, both sides
    /// between 1 and [`MAX_IMAGE_SIDE`].
    pub fn new(fx: f64, fy: f64, cx: f64, cy: f64, width: u32, height: u32) -> Result<Self, RenderError> {
        let k = Self { fx, fy, cx, cy, width, height };
        k.validate()?;
        Ok(k)
    }

    /// A camera with square pixels, the principal point at the image centre and the given
    /// horizontal field of view (degrees, in (0, 180)).
    pub fn from_hfov(width: u32, height: u32, hfov_deg: f64) -> Result<Self, RenderError> {
        if !(hfov_deg.is_finite() && hfov_deg > 0.0 && hfov_deg < 180.0) {
            return Err(RenderError::BadIntrinsic {
                field: "hfov_deg",
                requirement: "finite and in (0, 180)",
                value: hfov_deg,
            });
        }
        let f = f64::from(width) / 2.0 / (hfov_deg.to_radians() / 2.0).tan();
        Self::new(f, f, (f64::from(width) - 1.0) / 2.0, (f64::from(height) - 1.0) / 2.0, width, height)
    }

    /// Checks the fields (for intrinsics built as a struct literal or deserialized).
    pub fn validate(&self) -> Result<(), RenderError> {
        for (field, value) in [("fx", self.fx), ("fy", self.fy)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(RenderError::BadIntrinsic { field, requirement: "finite and positive", value });
            }
        }
        for (field, value) in [("cx", self.cx), ("cy", self.cy)] {
            if !value.is_finite() {
                return Err(RenderError::BadIntrinsic { field, requirement: "finite", value });
            }
        }
        if self.width == 0 || self.height == 0 || self.width > MAX_IMAGE_SIDE || self.height > MAX_IMAGE_SIDE {
            return Err(RenderError::BadImageSize { width: self.width, height: self.height, max: MAX_IMAGE_SIDE });
        }
        Ok(())
    }

    /// Continuous image coordinates of a camera-frame point, `None` behind or on the camera plane.
    pub fn project(&self, p: &Point3<f64>) -> Option<(f64, f64)> {
        (p.z > 0.0).then(|| (self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy))
    }

    /// The camera-frame point at image coordinates `(u, v)` and depth `depth_m` along the optical
    /// axis (not along the ray).
    pub fn unproject(&self, u: f64, v: f64, depth_m: f64) -> Point3<f64> {
        Point3::new((u - self.cx) / self.fx * depth_m, (v - self.cy) / self.fy * depth_m, depth_m)
    }
}

/// A pinhole camera: intrinsics, clip distances and its pose in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    /// Intrinsics and image size.
    pub intrinsics: Intrinsics,
    /// Near clip distance along the optical axis, metres: nearer surfaces are cut away.
    pub near_m: f64,
    /// Far clip distance along the optical axis, metres: farther surfaces give no return.
    pub far_m: f64,
    /// The camera's optical frame (z forward, x right, y down) in the world.
    pub world_from_camera: Isometry3<f64>,
}

impl Camera {
    /// A checked camera.
    pub fn new(
        intrinsics: Intrinsics,
        near_m: f64,
        far_m: f64,
        world_from_camera: Isometry3<f64>,
    ) -> Result<Self, RenderError> {
        let camera = Self { intrinsics, near_m, far_m, world_from_camera };
        camera.validate()?;
        Ok(camera)
    }

    /// A camera at `eye` looking at `target`, its image "up" (−y of the optical frame) as close to
    /// `up` as the view direction allows. Fails when the eye is at the target or `up` is along the
    /// view direction (e.g. an overhead camera looking straight down with `up = +z`: give it
    /// the direction the top of the image should face instead).
    pub fn look_at(
        intrinsics: Intrinsics,
        near_m: f64,
        far_m: f64,
        eye: Point3<f64>,
        target: Point3<f64>,
        up: Vector3<f64>,
    ) -> Result<Self, RenderError> {
        let world_from_camera = look_at_pose(eye, target, up)?;
        Self::new(intrinsics, near_m, far_m, world_from_camera)
    }

    /// Checks intrinsics, clip distances and pose.
    pub fn validate(&self) -> Result<(), RenderError> {
        self.intrinsics.validate()?;
        if !(self.near_m.is_finite() && self.far_m.is_finite() && self.near_m > 0.0 && self.near_m < self.far_m) {
            return Err(RenderError::BadClip { near: self.near_m, far: self.far_m });
        }
        check_pose("camera", &self.world_from_camera)
    }

    /// The world point seen at image coordinates `(u, v)` at depth `depth_m` along the optical axis.
    pub fn unproject_world(&self, u: f64, v: f64, depth_m: f64) -> Point3<f64> {
        self.world_from_camera * self.intrinsics.unproject(u, v, depth_m)
    }

    /// Image coordinates of a world point, `None` behind the camera plane.
    pub fn project_world(&self, p: &Point3<f64>) -> Option<(f64, f64)> {
        self.intrinsics.project(&self.world_from_camera.inverse_transform_point(p))
    }
}

/// The optical-frame pose (z forward, x right, y down) at `eye` looking at `target` with image up near `up`.
pub fn look_at_pose(eye: Point3<f64>, target: Point3<f64>, up: Vector3<f64>) -> Result<Isometry3<f64>, RenderError> {
    let forward = target - eye;
    if !(forward.iter().all(|c| c.is_finite()) && up.iter().all(|c| c.is_finite())) {
        return Err(RenderError::BadLookAt { reason: "eye, target and up must be finite" });
    }
    let z =
        forward.try_normalize(1e-12).ok_or(RenderError::BadLookAt { reason: "eye and target are the same point" })?;
    let x = z
        .cross(&up)
        .try_normalize(1e-9)
        .ok_or(RenderError::BadLookAt { reason: "up is zero or along the view direction" })?;
    let y = z.cross(&x);
    let rotation = Rotation3::from_basis_unchecked(&[x, y, z]);
    Ok(Isometry3::from_parts(Translation3::from(eye.coords), UnitQuaternion::from_rotation_matrix(&rotation)))
}

pub(crate) fn check_pose(what: &str, pose: &Isometry3<f64>) -> Result<(), RenderError> {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    if t.iter().chain(q.coords.iter()).all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(RenderError::NonFinitePose { what: what.to_string(), translation: [t.x, t.y, t.z] })
    }
}
