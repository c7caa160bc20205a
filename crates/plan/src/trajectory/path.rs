use super::PlanError;
use super::profile::{Limits, MotionProfile, finite};

/// Every joint's position, velocity and acceleration at one instant.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointState {
    /// Joint positions.
    pub positions: Vec<f64>,
    /// Joint velocities (per second).
    pub velocities: Vec<f64>,
    /// Joint accelerations (per second²).
    pub accelerations: Vec<f64>,
}

/// One straight piece of the path, travelled rest-to-rest by a path-length profile.
#[derive(Clone, Debug, PartialEq)]
struct Leg {
    start_time: f64,
    start: Vec<f64>,
    end: Vec<f64>,
    /// Unit direction in joint space.
    direction: Vec<f64>,
    /// Path length s(t) along the leg.
    profile: MotionProfile,
}

/// A time-parameterized piecewise-linear joint-space path; see [`time_parameterize_path`].
#[derive(Clone, Debug, PartialEq)]
pub struct JointTrajectory {
    legs: Vec<Leg>,
    duration: f64,
    end: Vec<f64>,
}

/// Times a piecewise-linear joint-space path (`waypoints[k][joint]`) under per-joint limits.
///
/// Method: on a straight leg with unit direction `u`, joint velocity is `u·ṡ` and acceleration
/// `u·s̈`, so the per-joint box limits become the scalar limits `ṡ ≤ minᵢ vᵢ/|uᵢ|` and
/// `|s̈| ≤ minᵢ aᵢ/|uᵢ|`, and each leg is a time-optimal trapezoid in the path length `s`.
/// At a corner the direction jumps, so any non-zero path speed there would need an infinite
/// joint acceleration: the robot stops at every corner (collinear legs are merged first, so it
/// does not stop needlessly). This is the time-optimal timing *for following the polyline
/// exactly*; it is what a TOPP forward/backward pass yields on this path (the velocity limit
/// curve drops to zero at each corner). Blending corners (e.g. Kunz & Stilman's circular blends)
/// is faster but leaves the polyline, and is not done here.
pub fn time_parameterize_path(waypoints: &[Vec<f64>], limits: &[Limits]) -> Result<JointTrajectory, PlanError> {
    let dof = limits.len();
    if waypoints.is_empty() {
        return Err(PlanError::BadShape { reason: "the path has no waypoints".to_string() });
    }
    for (k, point) in waypoints.iter().enumerate() {
        if point.len() != dof {
            return Err(PlanError::BadShape {
                reason: format!("waypoint {k} has {} joints, the limits {dof}", point.len()),
            });
        }
        for &q in point {
            finite("waypoint joint position", q)?;
        }
    }
    for l in limits {
        l.validate(false)?;
    }
    // Drop repeated points and merge collinear legs: corners are where the path must stop.
    let mut corners: Vec<&Vec<f64>> = vec![&waypoints[0]];
    for point in &waypoints[1..] {
        let last = corners[corners.len() - 1];
        if distance(last, point) == 0.0 {
            continue;
        }
        if corners.len() >= 2 {
            let before = corners[corners.len() - 2];
            let (d1, d2) = (unit(before, last), unit(last, point));
            let cos: f64 = d1.iter().zip(&d2).map(|(a, b)| a * b).sum();
            if cos > 1.0 - 1e-12 {
                let end = corners.len() - 1;
                corners[end] = point;
                continue;
            }
        }
        corners.push(point);
    }
    let mut legs = Vec::with_capacity(corners.len().saturating_sub(1));
    let mut time = 0.0;
    for pair in corners.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let direction = unit(a, b);
        let (mut max_speed, mut max_accel) = (f64::INFINITY, f64::INFINITY);
        for (u, l) in direction.iter().zip(limits) {
            if *u != 0.0 {
                max_speed = max_speed.min(l.max_velocity / u.abs());
                max_accel = max_accel.min(l.max_acceleration / u.abs());
            }
        }
        let profile = MotionProfile::trapezoidal(0.0, distance(a, b), Limits::new(max_speed, max_accel))?;
        let duration = profile.duration();
        legs.push(Leg { start_time: time, start: a.clone(), end: b.clone(), direction, profile });
        time += duration;
    }
    Ok(JointTrajectory { legs, duration: time, end: corners[corners.len() - 1].clone() })
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (y - x) * (y - x)).sum::<f64>().sqrt()
}

fn unit(a: &[f64], b: &[f64]) -> Vec<f64> {
    let length = distance(a, b);
    a.iter().zip(b).map(|(x, y)| (y - x) / length).collect()
}

impl JointTrajectory {
    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Number of straight legs after merging collinear ones (the robot stops between legs).
    pub fn leg_count(&self) -> usize {
        self.legs.len()
    }

    /// State at `t_s`; exactly the last waypoint (at rest) from `duration()` on.
    pub fn sample(&self, t_s: f64) -> JointState {
        let dof = self.end.len();
        let at_rest =
            |positions: Vec<f64>| JointState { positions, velocities: vec![0.0; dof], accelerations: vec![0.0; dof] };
        if self.legs.is_empty() || t_s.is_nan() || t_s >= self.duration {
            return at_rest(self.end.clone());
        }
        let t = t_s.max(0.0);
        let index = self.legs.partition_point(|leg| leg.start_time <= t).saturating_sub(1);
        let leg = &self.legs[index];
        let tau = t - leg.start_time;
        if tau >= leg.profile.duration() {
            return at_rest(leg.end.clone());
        }
        let s = leg.profile.sample(tau);
        JointState {
            positions: leg.start.iter().zip(&leg.direction).map(|(q, u)| q + u * s.position).collect(),
            velocities: leg.direction.iter().map(|u| u * s.velocity).collect(),
            accelerations: leg.direction.iter().map(|u| u * s.acceleration).collect(),
        }
    }
}
