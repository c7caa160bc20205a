use super::PlanError;

/// Per-axis limits. Units are the axis's: m, m/s, m/s², m/s³ for prismatic axes, rad… for revolute.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Largest |velocity|.
    pub max_velocity: f64,
    /// Largest |acceleration|.
    pub max_acceleration: f64,
    /// Largest |jerk|; `f64::INFINITY` for trapezoidal profiles, which ignore it.
    pub max_jerk: f64,
}

impl Limits {
    /// Velocity and acceleration limits, unbounded jerk.
    pub fn new(max_velocity: f64, max_acceleration: f64) -> Self {
        Self { max_velocity, max_acceleration, max_jerk: f64::INFINITY }
    }

    /// Velocity, acceleration and jerk limits, for S-curves.
    pub fn with_jerk(max_velocity: f64, max_acceleration: f64, max_jerk: f64) -> Self {
        Self { max_velocity, max_acceleration, max_jerk }
    }

    pub(crate) fn validate(&self, need_jerk: bool) -> Result<(), PlanError> {
        positive("max_velocity", self.max_velocity)?;
        positive("max_acceleration", self.max_acceleration)?;
        if need_jerk {
            positive("max_jerk", self.max_jerk)?;
        }
        Ok(())
    }
}

fn positive(field: &'static str, value: f64) -> Result<(), PlanError> {
    if value.is_finite() && value > 0.0 { Ok(()) } else { Err(PlanError::InvalidLimit { field, value }) }
}

pub(crate) fn finite(field: &'static str, value: f64) -> Result<(), PlanError> {
    if value.is_finite() { Ok(()) } else { Err(PlanError::InvalidValue { field, reason: "must be finite", value }) }
}

/// Position, velocity and acceleration of one axis at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct State1 {
    /// Position.
    pub position: f64,
    /// Velocity (per second).
    pub velocity: f64,
    /// Acceleration (per second²).
    pub acceleration: f64,
}

/// Which shape a profile took; the degenerate shapes are where a limit is never reached.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProfileShape {
    /// Nothing to do: start equals goal at rest.
    Stationary,
    /// Accelerate, cruise at the velocity limit, decelerate.
    Trapezoidal,
    /// Too short to reach the velocity limit: accelerate then decelerate.
    Triangular,
    /// Stretched to a longer duration for synchronization: cruises below the velocity limit.
    Stretched,
    /// Jerk-limited seven-segment profile.
    SCurve {
        /// Whether the cruise (maximum) velocity is reached.
        reaches_max_velocity: bool,
        /// Whether the acceleration limit is reached (constant-acceleration segments exist).
        reaches_max_acceleration: bool,
    },
}

/// A constant-jerk piece: the state at its start and the jerk held over it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Segment {
    start_time: f64,
    duration: f64,
    start: State1,
    jerk: f64,
}

impl Segment {
    fn eval(&self, tau: f64) -> State1 {
        let State1 { position: p, velocity: v, acceleration: a } = self.start;
        let j = self.jerk;
        State1 {
            position: p + tau * (v + tau * (a / 2.0 + tau * j / 6.0)),
            velocity: v + tau * (a + tau * j / 2.0),
            acceleration: a + j * tau,
        }
    }
}

/// A one-axis motion profile made of constant-jerk segments (constant-acceleration ones for
/// trapezoids). Sampling before the start gives the start state, after the end the exact goal.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionProfile {
    segments: Vec<Segment>,
    end: State1,
    duration: f64,
    peak_velocity: f64,
    shape: ProfileShape,
}

impl MotionProfile {
    /// Builds from pieces `(duration, acceleration at piece start, jerk)`; acceleration is given
    /// explicitly per piece so that it never drifts, and the final state is set exactly.
    fn from_pieces(
        start: State1,
        pieces: &[(f64, f64, f64)],
        end: State1,
        peak_velocity: f64,
        shape: ProfileShape,
    ) -> Self {
        let mut segments = Vec::with_capacity(pieces.len());
        let mut state = start;
        let mut time = 0.0;
        for &(duration, acceleration, jerk) in pieces {
            if duration <= 0.0 {
                continue;
            }
            state.acceleration = acceleration;
            let segment = Segment { start_time: time, duration, start: state, jerk };
            state = segment.eval(duration);
            time += duration;
            segments.push(segment);
        }
        Self { segments, end: State1 { acceleration: 0.0, ..end }, duration: time, peak_velocity, shape }
    }

    fn stationary(position: f64, duration: f64) -> Self {
        let rest = State1 { position, velocity: 0.0, acceleration: 0.0 };
        Self::from_pieces(rest, &[(duration, 0.0, 0.0)], rest, 0.0, ProfileShape::Stationary)
    }

    /// Time-optimal rest-to-rest trapezoid (bang-coast-bang) from `from` to `to`.
    pub fn trapezoidal(from: f64, to: f64, limits: Limits) -> Result<Self, PlanError> {
        Self::trapezoidal_with_velocities(from, to, 0.0, 0.0, limits)
    }

    /// Time-optimal trapezoid with start velocity `from_velocity` and end velocity `to_velocity`.
    ///
    /// Both must point along the motion (or be zero) and be within the velocity limit; when the
    /// velocity change can't be made within the distance without overshooting the goal, this
    /// returns [`PlanError::Infeasible`] rather than plan a reversal.
    pub fn trapezoidal_with_velocities(
        from: f64,
        to: f64,
        from_velocity: f64,
        to_velocity: f64,
        limits: Limits,
    ) -> Result<Self, PlanError> {
        limits.validate(false)?;
        finite("from", from)?;
        finite("to", to)?;
        finite("from_velocity", from_velocity)?;
        finite("to_velocity", to_velocity)?;
        let (vmax, amax) = (limits.max_velocity, limits.max_acceleration);
        for (field, v) in [("from_velocity", from_velocity), ("to_velocity", to_velocity)] {
            if v.abs() > vmax {
                return Err(PlanError::InvalidValue { field, reason: "exceeds max_velocity", value: v });
            }
        }
        let distance = to - from;
        // Work along the direction of motion so that the profile is a positive trapezoid.
        let sign = if distance != 0.0 { distance.signum() } else { (from_velocity + to_velocity).signum() };
        if distance == 0.0 && from_velocity == 0.0 && to_velocity == 0.0 {
            return Ok(Self::stationary(from, 0.0));
        }
        let (d, u0, u1) = (distance.abs(), sign * from_velocity, sign * to_velocity);
        let infeasible = PlanError::Infeasible { distance, from_velocity, to_velocity, max_acceleration: amax };
        if u0 < 0.0 || u1 < 0.0 || (u1 * u1 - u0 * u0).abs() / (2.0 * amax) > d * (1.0 + 1e-12) + 1e-15 {
            return Err(infeasible);
        }
        // Peak of the triangle through both boundary velocities: d = (vp²-u0²)/2a + (vp²-u1²)/2a.
        let triangle_peak = (amax * d + (u0 * u0 + u1 * u1) / 2.0).sqrt().max(u0).max(u1);
        let (peak, shape) = if triangle_peak > vmax {
            (vmax, ProfileShape::Trapezoidal)
        } else {
            (triangle_peak, ProfileShape::Triangular)
        };
        let t_accel = (peak - u0) / amax;
        let t_decel = (peak - u1) / amax;
        let d_accel = (peak * peak - u0 * u0) / (2.0 * amax);
        let d_decel = (peak * peak - u1 * u1) / (2.0 * amax);
        let t_cruise = if peak > 0.0 { ((d - d_accel - d_decel) / peak).max(0.0) } else { 0.0 };
        let start = State1 { position: from, velocity: from_velocity, acceleration: 0.0 };
        let end = State1 { position: to, velocity: to_velocity, acceleration: 0.0 };
        let pieces = [(t_accel, sign * amax, 0.0), (t_cruise, 0.0, 0.0), (t_decel, -sign * amax, 0.0)];
        Ok(Self::from_pieces(start, &pieces, end, peak, shape))
    }

    /// Rest-to-rest trapezoid that takes exactly `duration_s` (≥ the time-optimal duration):
    /// full acceleration, then the lowest cruise velocity that still arrives on time. Used to
    /// synchronize joints.
    pub fn trapezoidal_with_duration(from: f64, to: f64, duration_s: f64, limits: Limits) -> Result<Self, PlanError> {
        let fastest = Self::trapezoidal(from, to, limits)?;
        finite("duration_s", duration_s)?;
        if duration_s < fastest.duration() * (1.0 - 1e-12) {
            return Err(PlanError::DurationTooShort { requested_s: duration_s, minimum_s: fastest.duration() });
        }
        let distance = to - from;
        if distance == 0.0 {
            return Ok(Self::stationary(from, duration_s));
        }
        if duration_s <= fastest.duration() {
            return Ok(fastest);
        }
        let (d, a, sign) = (distance.abs(), limits.max_acceleration, distance.signum());
        // d = vp·(T − vp/a): take the smaller root, written without cancellation.
        let discriminant = (duration_s * duration_s - 4.0 * d / a).max(0.0);
        let peak = (2.0 * d / (duration_s + discriminant.sqrt())).min(limits.max_velocity);
        // Keep T and d exact; the acceleration that makes them consistent is ≤ a up to rounding.
        let t_accel = (duration_s - d / peak).clamp(0.0, duration_s / 2.0);
        let accel = (peak / t_accel).min(a);
        let t_cruise = duration_s - 2.0 * t_accel;
        let start = State1 { position: from, velocity: 0.0, acceleration: 0.0 };
        let end = State1 { position: to, velocity: 0.0, acceleration: 0.0 };
        let pieces = [(t_accel, sign * accel, 0.0), (t_cruise, 0.0, 0.0), (t_accel, -sign * accel, 0.0)];
        let mut profile = Self::from_pieces(start, &pieces, end, peak, ProfileShape::Stretched);
        profile.duration = duration_s;
        Ok(profile)
    }

    /// Time-optimal rest-to-rest jerk-limited seven-segment profile (jerk up, constant
    /// acceleration, jerk down, cruise, and the mirror image), with the degenerate cases where
    /// the velocity or acceleration limit is never reached. Needs a finite `limits.max_jerk`.
    pub fn s_curve(from: f64, to: f64, limits: Limits) -> Result<Self, PlanError> {
        limits.validate(true)?;
        finite("from", from)?;
        finite("to", to)?;
        let distance = to - from;
        if distance == 0.0 {
            return Ok(Self::stationary(from, 0.0));
        }
        let (d, sign) = (distance.abs(), distance.signum());
        let (vmax, amax, jmax) = (limits.max_velocity, limits.max_acceleration, limits.max_jerk);
        // Accelerating from rest to `v` takes `2·tj + tc` and, by the symmetry of that velocity
        // curve, covers v·(2·tj + tc)/2.
        let accel_phase = |v: f64| -> (f64, f64) {
            if v * jmax >= amax * amax { (amax / jmax, v / amax - amax / jmax) } else { ((v / jmax).sqrt(), 0.0) }
        };
        let (tj, tc) = accel_phase(vmax);
        let phase_distance = vmax * (2.0 * tj + tc);
        let (peak, tj, tc, cruise, reaches_max_velocity) = if phase_distance <= d {
            (vmax, tj, tc, (d - phase_distance) / vmax, true)
        } else {
            // No cruise: solve d = v·T_acc(v) for the peak velocity, first with the acceleration
            // limit reached (v²/a + v·a/j = d), else without (d = 2·v^{3/2}/√j).
            let with_amax = (-amax * amax / jmax + (amax.powi(4) / (jmax * jmax) + 4.0 * d * amax).sqrt()) / 2.0;
            let peak =
                if with_amax * jmax >= amax * amax { with_amax } else { (d * jmax.sqrt() / 2.0).powf(2.0 / 3.0) };
            let (tj, tc) = accel_phase(peak);
            (peak, tj, tc.max(0.0), 0.0, false)
        };
        let top = jmax * tj; // peak acceleration, = amax when it is reached
        let reaches_max_acceleration = tc > 0.0;
        let (j, a) = (sign * jmax, sign * top);
        let pieces =
            [(tj, 0.0, j), (tc, a, 0.0), (tj, a, -j), (cruise, 0.0, 0.0), (tj, 0.0, -j), (tc, -a, 0.0), (tj, -a, j)];
        let start = State1 { position: from, velocity: 0.0, acceleration: 0.0 };
        let end = State1 { position: to, velocity: 0.0, acceleration: 0.0 };
        let shape = ProfileShape::SCurve { reaches_max_velocity, reaches_max_acceleration };
        Ok(Self::from_pieces(start, &pieces, end, peak, shape))
    }

    /// The same rest-to-rest motion slowed down uniformly to last `duration_s`: `p'(t) = p(t/k)`
    /// with `k = duration_s / duration()`, so velocity scales by `1/k`, acceleration by `1/k²` and
    /// jerk by `1/k³` — every limit the original kept still holds. Used to synchronize S-curves.
    /// Only for profiles that start and end at rest (else the boundary velocities would change).
    pub fn time_scaled(&self, duration_s: f64) -> Result<Self, PlanError> {
        finite("duration_s", duration_s)?;
        if duration_s < self.duration * (1.0 - 1e-12) {
            return Err(PlanError::DurationTooShort { requested_s: duration_s, minimum_s: self.duration });
        }
        let start_velocity = self.segments.first().map_or(0.0, |s| s.start.velocity);
        for (field, value) in [("start velocity", start_velocity), ("end velocity", self.end.velocity)] {
            if value != 0.0 {
                return Err(PlanError::InvalidValue { field, reason: "must be zero to rescale time", value });
            }
        }
        if self.segments.is_empty() || self.duration <= 0.0 {
            return Ok(Self::stationary(self.end.position, duration_s));
        }
        let k = duration_s / self.duration;
        let segments = self
            .segments
            .iter()
            .map(|s| Segment {
                start_time: s.start_time * k,
                duration: s.duration * k,
                start: State1 {
                    position: s.start.position,
                    velocity: s.start.velocity / k,
                    acceleration: s.start.acceleration / (k * k),
                },
                jerk: s.jerk / (k * k * k),
            })
            .collect();
        let shape = if k > 1.0 { ProfileShape::Stretched } else { self.shape };
        Ok(Self { segments, end: self.end, duration: duration_s, peak_velocity: self.peak_velocity / k, shape })
    }

    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Largest |velocity| reached.
    pub fn peak_velocity(&self) -> f64 {
        self.peak_velocity
    }

    /// Which shape the profile took.
    pub fn shape(&self) -> ProfileShape {
        self.shape
    }

    /// Position, velocity and acceleration at time `t_s` (s from the start); clamped to the
    /// start before 0 and exactly the goal from `duration()` on.
    pub fn sample(&self, t_s: f64) -> State1 {
        if t_s.is_nan() || t_s >= self.duration || self.segments.is_empty() {
            return self.end;
        }
        let t = t_s.max(0.0);
        let index = self.segments.partition_point(|s| s.start_time <= t).saturating_sub(1);
        let segment = &self.segments[index];
        segment.eval((t - segment.start_time).min(segment.duration))
    }
}

/// Several axes moved rest-to-rest so that all start and finish together, each within its own
/// limits: the slowest axis runs time-optimally, the others are slowed to match it.
#[derive(Clone, Debug, PartialEq)]
pub struct SynchronizedProfile {
    axes: Vec<MotionProfile>,
    duration: f64,
}

impl SynchronizedProfile {
    /// Synchronized trapezoids from `from[i]` to `to[i]` under `limits[i]`.
    pub fn trapezoidal(from: &[f64], to: &[f64], limits: &[Limits]) -> Result<Self, PlanError> {
        if from.len() != to.len() || from.len() != limits.len() {
            return Err(PlanError::BadShape {
                reason: format!("from, to and limits have {}, {} and {} axes", from.len(), to.len(), limits.len()),
            });
        }
        let mut duration: f64 = 0.0;
        for i in 0..from.len() {
            duration = duration.max(MotionProfile::trapezoidal(from[i], to[i], limits[i])?.duration());
        }
        let axes = (0..from.len())
            .map(|i| MotionProfile::trapezoidal_with_duration(from[i], to[i], duration, limits[i]))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { axes, duration })
    }

    /// Synchronized jerk-limited S-curves: each axis's time-optimal S-curve, uniformly slowed
    /// ([`MotionProfile::time_scaled`]) to the slowest axis's duration.
    pub fn s_curve(from: &[f64], to: &[f64], limits: &[Limits]) -> Result<Self, PlanError> {
        if from.len() != to.len() || from.len() != limits.len() {
            return Err(PlanError::BadShape {
                reason: format!("from, to and limits have {}, {} and {} axes", from.len(), to.len(), limits.len()),
            });
        }
        let fastest = (0..from.len())
            .map(|i| MotionProfile::s_curve(from[i], to[i], limits[i]))
            .collect::<Result<Vec<_>, _>>()?;
        let duration = fastest.iter().map(MotionProfile::duration).fold(0.0, f64::max);
        let axes = fastest.iter().map(|axis| axis.time_scaled(duration)).collect::<Result<Vec<_>, _>>()?;
        Ok(Self { axes, duration })
    }

    /// Common duration (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The per-axis profiles.
    pub fn axes(&self) -> &[MotionProfile] {
        &self.axes
    }

    /// Every axis's state at `t_s`.
    pub fn sample(&self, t_s: f64) -> Vec<State1> {
        self.axes.iter().map(|axis| axis.sample(t_s)).collect()
    }
}
