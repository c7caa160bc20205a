//! The calibration file: camera intrinsics, the wrist camera's hand-eye transform and the F/T
//! sensor's bias and payload, as one JSON document that the world and perception load.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

use crate::camera::Intrinsics;
use crate::error::{CalibError, Result};
use crate::ft::FtCalibration;

/// A rigid transform as it is written to a file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidTransform {
    /// Translation (m).
    pub translation_m: [f64; 3],
    /// Rotation as a unit quaternion (x, y, z, w).
    pub rotation_xyzw: [f64; 4],
}

impl From<&Isometry3<f64>> for RigidTransform {
    fn from(pose: &Isometry3<f64>) -> RigidTransform {
        let t = pose.translation.vector;
        let mut q = pose.rotation.into_inner().coords;
        // q and −q are one rotation: w ≥ 0 makes the file's bytes unique.
        if q.w < 0.0 {
            q = -q;
        }
        RigidTransform { translation_m: [t.x, t.y, t.z], rotation_xyzw: [q.x, q.y, q.z, q.w] }
    }
}

impl RigidTransform {
    /// The transform as an isometry (the quaternion is normalized; [`CalibrationFile::validate`]
    /// has checked that it was close to unit length).
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let [x, y, z, w] = self.rotation_xyzw;
        let [tx, ty, tz] = self.translation_m;
        Isometry3::from_parts(
            Translation3::new(tx, ty, tz),
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
        )
    }
}

/// Everything the arm's sensors need before they are trusted.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationFile {
    /// The wrist camera's intrinsics and distortion.
    pub camera: Intrinsics,
    /// Camera frame → flange frame (X of AX = XB).
    pub hand_eye: RigidTransform,
    /// The wrist F/T sensor's bias and payload.
    pub ft: FtCalibration,
}

impl CalibrationFile {
    /// The file's text: pretty JSON with a final newline. The same values give the same bytes.
    pub fn to_json(&self) -> String {
        let mut text = serde_json::to_string_pretty(self).expect("plain numbers always serialize");
        text.push('\n');
        text
    }

    /// Parses and validates a file's text; `source` names it in errors.
    pub fn from_json(text: &str, source: impl AsRef<Path>) -> Result<CalibrationFile> {
        let path = source.as_ref().to_path_buf();
        let file: CalibrationFile = serde_json::from_str(text).map_err(|error| {
            let message = error.to_string();
            // serde_json appends " at line L column C"; the error carries those separately.
            let message = match message.rfind(" at line ") {
                Some(at) => message[..at].to_string(),
                None => message,
            };
            CalibError::Parse { path: path.clone(), line: error.line(), column: error.column(), message }
        })?;
        file.validate(&path)?;
        Ok(file)
    }

    /// Reads and validates a calibration file.
    pub fn load(path: impl AsRef<Path>) -> Result<CalibrationFile> {
        let path = path.as_ref();
        let text =
            std::fs::read_to_string(path).map_err(|source| CalibError::Io { path: path.to_path_buf(), source })?;
        CalibrationFile::from_json(&text, path)
    }

    /// Writes the file (see [`to_json`](Self::to_json)).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        std::fs::write(path, self.to_json()).map_err(|source| CalibError::Io { path: path.to_path_buf(), source })
    }

    /// Checks every value a parser cannot: positive finite focal lengths, a principal point in
    /// the image, a unit quaternion, a non-negative mass, nothing non-finite.
    pub fn validate(&self, path: &Path) -> Result<()> {
        let field =
            |name: &str, reason: String| CalibError::Field { path: PathBuf::from(path), field: name.into(), reason };
        let c = &self.camera;
        if c.width_px == 0 || c.height_px == 0 {
            return Err(field("camera.width_px", format!("the image is {}×{} px", c.width_px, c.height_px)));
        }
        for (name, value) in [("camera.fx", c.fx), ("camera.fy", c.fy)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(field(name, format!("a focal length must be finite and > 0 px, got {value}")));
            }
        }
        for (name, value, size) in [("camera.cx", c.cx, c.width_px), ("camera.cy", c.cy, c.height_px)] {
            if !(value.is_finite() && (0.0..=f64::from(size)).contains(&value)) {
                return Err(field(
                    name,
                    format!("the principal point must lie in the image (0 to {size} px), got {value}"),
                ));
            }
        }
        let d = c.distortion;
        for (name, value) in [
            ("camera.distortion.k1", d.k1),
            ("camera.distortion.k2", d.k2),
            ("camera.distortion.p1", d.p1),
            ("camera.distortion.p2", d.p2),
            ("camera.distortion.k3", d.k3),
        ] {
            if !value.is_finite() {
                return Err(field(name, format!("must be finite, got {value}")));
            }
        }
        if self.hand_eye.translation_m.iter().any(|v| !v.is_finite()) {
            return Err(field("hand_eye.translation_m", "must be finite (m)".into()));
        }
        let norm = self.hand_eye.rotation_xyzw.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm.is_finite() && (norm - 1.0).abs() <= 1e-6) {
            return Err(field(
                "hand_eye.rotation_xyzw",
                format!("must be a unit quaternion (x, y, z, w), its norm is {norm}"),
            ));
        }
        let ft = &self.ft;
        for (name, values) in [
            ("ft.force_bias_n", ft.force_bias_n),
            ("ft.torque_bias_nm", ft.torque_bias_nm),
            ("ft.payload_com_m", ft.payload_com_m),
        ] {
            if values.iter().any(|v| !v.is_finite()) {
                return Err(field(name, "must be finite".into()));
            }
        }
        if !(ft.payload_mass_kg.is_finite() && ft.payload_mass_kg >= 0.0) {
            return Err(field("ft.payload_mass_kg", format!("must be finite and ≥ 0 kg, got {}", ft.payload_mass_kg)));
        }
        Ok(())
    }
}
