//! Wrist force/torque sensor: bias and payload (gravity) compensation by linear least squares.
//!
//! At rest a sensor with base-frame orientation R reads, in its own frame,
//! f = b_f + m·g_s and τ = b_τ + c × (m·g_s), where g_s = Rᵀ·g is gravity in the sensor frame,
//! b_f, b_τ the biases, m the payload's mass and c its centre of mass. Both are linear: in
//! (b_f, m) for the force and in (b_τ, m·c) for the torque, since c × (m g_s) = −[g_s]×·(m c).

use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{CalibError, Result};

const WHAT: &str = "F/T calibration";

/// Standard gravity (m/s²).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// One F/T reading with the sensor at rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FtReading {
    /// Sensor frame → robot base frame rotation (from FK).
    pub base_from_sensor: UnitQuaternion<f64>,
    /// Measured force in the sensor frame (N).
    pub force_n: Vector3<f64>,
    /// Measured torque in the sensor frame (N·m).
    pub torque_nm: Vector3<f64>,
}

/// The sensor's bias and its payload.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FtCalibration {
    /// Force bias in the sensor frame (N).
    pub force_bias_n: [f64; 3],
    /// Torque bias in the sensor frame (N·m).
    pub torque_bias_nm: [f64; 3],
    /// Payload mass (kg).
    pub payload_mass_kg: f64,
    /// Payload centre of mass in the sensor frame (m).
    pub payload_com_m: [f64; 3],
}

impl FtCalibration {
    /// What the sensor reads at rest with orientation `base_from_sensor` under `gravity`
    /// (base frame, m/s²).
    pub fn predict(
        &self,
        base_from_sensor: &UnitQuaternion<f64>,
        gravity: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let weight = base_from_sensor.inverse() * gravity * self.payload_mass_kg;
        let force = Vector3::from(self.force_bias_n) + weight;
        let torque = Vector3::from(self.torque_bias_nm) + Vector3::from(self.payload_com_m).cross(&weight);
        (force, torque)
    }

    /// The external wrench in a reading: the reading less bias and the payload's weight.
    pub fn compensate(&self, reading: &FtReading, gravity: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let (force, torque) = self.predict(&reading.base_from_sensor, gravity);
        (reading.force_n - force, reading.torque_nm - torque)
    }
}

fn cross_matrix(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Least-squares solve that refuses a rank-deficient system, saying which quantity is lost.
fn solve(a: DMatrix<f64>, b: DVector<f64>, lost: &str) -> Result<DVector<f64>> {
    let svd = a.svd(true, true);
    let sigma = &svd.singular_values;
    let (max, min) = sigma.iter().fold((0.0_f64, f64::MAX), |(hi, lo), &s| (hi.max(s), lo.min(s)));
    if max.is_nan() || max <= 0.0 || min < 1e-6 * max {
        return Err(CalibError::Degenerate { what: WHAT, reason: lost.into() });
    }
    svd.solve(&b, 0.0).map_err(|e| CalibError::Degenerate { what: WHAT, reason: e.into() })
}

/// Estimates bias, mass and centre of mass from ≥ 3 readings in which gravity takes at least
/// three different directions in the sensor frame (two leave the centre of mass along their
/// difference unobservable).
pub fn calibrate_ft(readings: &[FtReading], gravity: &Vector3<f64>) -> Result<FtCalibration> {
    if readings.len() < 3 {
        return Err(CalibError::TooFewViews { what: WHAT, needed: 3, got: readings.len(), unit: "readings" });
    }
    if let Some(index) = readings.iter().position(|r| {
        !(r.force_n.iter().chain(r.torque_nm.iter()).chain(r.base_from_sensor.coords.iter()).all(|v| v.is_finite()))
    }) {
        return Err(CalibError::InvalidParameter {
            field: format!("reading {index}"),
            reason: "a value is not finite".into(),
        });
    }
    let n = readings.len();
    let mut a_force = DMatrix::<f64>::zeros(3 * n, 4);
    let mut b_force = DVector::<f64>::zeros(3 * n);
    let mut a_torque = DMatrix::<f64>::zeros(3 * n, 6);
    let mut b_torque = DVector::<f64>::zeros(3 * n);
    for (k, reading) in readings.iter().enumerate() {
        let g_s = reading.base_from_sensor.inverse() * gravity;
        a_force.view_mut((3 * k, 0), (3, 3)).copy_from(&Matrix3::identity());
        a_force.view_mut((3 * k, 3), (3, 1)).copy_from(&g_s);
        b_force.rows_mut(3 * k, 3).copy_from(&reading.force_n);
        a_torque.view_mut((3 * k, 0), (3, 3)).copy_from(&Matrix3::identity());
        a_torque.view_mut((3 * k, 3), (3, 3)).copy_from(&(-cross_matrix(&g_s)));
        b_torque.rows_mut(3 * k, 3).copy_from(&reading.torque_nm);
    }
    let force =
        solve(a_force, b_force, "gravity has the same direction in every reading: bias and mass are inseparable")?;
    let torque = solve(
        a_torque,
        b_torque,
        "gravity takes fewer than three directions in the sensor frame: the centre of mass along their difference is unobservable",
    )?;
    let mass = force[3];
    if mass.abs() < 1e-9 {
        return Err(CalibError::Degenerate {
            what: WHAT,
            reason: format!("the payload's mass came out as {mass:.3e} kg: no centre of mass without a weight"),
        });
    }
    Ok(FtCalibration {
        force_bias_n: [force[0], force[1], force[2]],
        torque_bias_nm: [torque[0], torque[1], torque[2]],
        payload_mass_kg: mass,
        payload_com_m: [torque[3] / mass, torque[4] / mass, torque[5] / mass],
    })
}
