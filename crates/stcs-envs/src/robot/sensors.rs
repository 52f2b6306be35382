//! Khepera I infra-red and light sensors 0, 2 and 5 with Webots' models.
//!
//! - **IR** (docs/DEVIATIONS.md §5.3): one ray along the sensor's
//!   axis against the walls and the box (white, reflection factor 1); lookup
//!   table `[0 1023, range 0]`, linear, clamped, with the range
//!   [`IR_RANGE`] = 5 cm of `Khepera1.proto` unless the robot's config
//!   sets another (`RobotConfig::ir_range`).
//! - **Light**: Webots' `PointLight` irradiance `E = att·I·max(0, N·L)` with
//!   realistic attenuation `att = 1/(4π d²)`, `N` the sensor's horizontal axis
//!   and `L` the 3-D unit vector to the light; lookup table
//!   `[0 500, 0.2 10]` (bright = low), linear, clamped. The box does not shadow
//!   the light (Webots' default `occlusion FALSE`).
//!
//! Observations are in `[0, 1]` before noise. IR is `value/1023`, so *near*
//! reads high. Light depends on [`LightInput`]: by default flipped so that
//! *bright* reads high, `(500 − LS)/490`; or the Webots reading scaled as it
//! is, `(LS − 10)/490`, so that *dark* reads high.

use super::kinematics::Pose;
use super::world::{World, LIGHT_POSITION};

/// How a light reading becomes a network input.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LightInput {
    /// `(500 − LS)/490`: bright reads 1, dark 0 (our reading of "near and
    /// bright meaning high").
    #[default]
    BrightHigh,
    /// `(LS − 10)/490`: the Webots sensor range scaled into `[0, 1]` as the
    /// paper says, without a flip, so dark reads 1 and bright 0.
    DarkHigh,
}

/// A sensor's mount on the robot, in the robot frame (forward = +x, left = +y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorPose {
    /// Forward offset from the centre, m.
    pub forward: f64,
    /// Leftward offset from the centre, m.
    pub left: f64,
    /// Pointing direction, radians counter-clockwise from forward.
    pub direction: f64,
}

/// Khepera I sensors 0 (left, +85°), 2 (front, 0°) and 5 (right, −85°), from
/// Webots' `Khepera1.proto` (docs/DEVIATIONS.md §5.3).
pub const SENSOR_POSES: [SensorPose; 3] = [
    SensorPose {
        forward: 0.0120,
        left: 0.0245,
        direction: 85.0 * std::f64::consts::PI / 180.0,
    },
    SensorPose {
        forward: 0.0270,
        left: 0.0075,
        direction: 0.0,
    },
    SensorPose {
        forward: 0.0120,
        left: -0.0245,
        direction: -85.0 * std::f64::consts::PI / 180.0,
    },
];

/// Height of the light sensors above the floor, m.
pub const SENSOR_HEIGHT: f64 = 0.0144;
/// IR range of `Khepera1.proto`: the lookup table reaches 0 at this
/// distance, m (the default of `RobotConfig::ir_range`).
pub const IR_RANGE: f64 = 0.05;
/// IR reading at contact (lookup-table top).
pub const IR_MAX: f64 = 1023.0;
/// Light-sensor reading in the dark (lookup-table top).
pub const LS_DARK: f64 = 500.0;
/// Light-sensor reading at or above [`LS_SATURATION`] W/m².
pub const LS_BRIGHT: f64 = 10.0;
/// Irradiance at which the light sensor saturates, W/m².
pub const LS_SATURATION: f64 = 0.2;

/// World position and unit pointing direction of sensor `s` at `pose`.
#[inline]
pub fn sensor_frame(pose: Pose, s: &SensorPose) -> (f64, f64, f64, f64) {
    let (sin, cos) = pose.heading.sin_cos();
    let x = pose.x + s.forward * cos - s.left * sin;
    let y = pose.y + s.forward * sin + s.left * cos;
    let (dy, dx) = (pose.heading + s.direction).sin_cos();
    (x, y, dx, dy)
}

/// Noise-free IR reading (Webots units, `0..=1023`) of sensor `s` at
/// `pose`, for a lookup table that falls linearly from 1023 at contact to 0
/// at `range` m.
#[inline]
pub fn ir_value(world: &World, pose: Pose, s: &SensorPose, range: f64) -> f64 {
    let (x, y, dx, dy) = sensor_frame(pose, s);
    let d = world.ray(x, y, dx, dy, range);
    (IR_MAX * (1.0 - d / range)).clamp(0.0, IR_MAX)
}

/// What the sensors are: the light's intensity, how light readings become
/// inputs, and the IR range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorModel {
    /// Light intensity, W.
    pub intensity: f64,
    /// How a light reading becomes an input.
    pub light: LightInput,
    /// Where the IR lookup table reaches 0, m.
    pub ir_range: f64,
}

/// Irradiance (W/m²) at sensor `s` at `pose` from a point light of
/// `intensity` W at [`LIGHT_POSITION`] with attenuation `1/(4π d²)`.
#[inline]
pub fn irradiance(pose: Pose, s: &SensorPose, intensity: f64) -> f64 {
    let (x, y, dx, dy) = sensor_frame(pose, s);
    let lx = LIGHT_POSITION[0] - x;
    let ly = LIGHT_POSITION[1] - y;
    let lz = LIGHT_POSITION[2] - SENSOR_HEIGHT;
    let d2 = lx * lx + ly * ly + lz * lz;
    let cos_phi = (dx * lx + dy * ly) / d2.sqrt();
    intensity * cos_phi.max(0.0) / (4.0 * std::f64::consts::PI * d2)
}

/// Webots light-sensor lookup: irradiance (W/m²) to reading, `500` dark to
/// `10` at [`LS_SATURATION`] and above.
#[inline]
pub fn light_value(irradiance: f64) -> f64 {
    LS_DARK - (LS_DARK - LS_BRIGHT) * (irradiance.clamp(0.0, LS_SATURATION) / LS_SATURATION)
}

/// Noise multipliers for one reading of the six sensors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorNoise {
    /// Multipliers `1 + U(−ir_noise, ir_noise)` of the three IR readings.
    pub ir: [f64; 3],
    /// Multipliers `1 + U(−light_noise, light_noise)` of the three light readings.
    pub light: [f64; 3],
}

impl SensorNoise {
    /// No noise.
    pub const NONE: Self = Self {
        ir: [1.0; 3],
        light: [1.0; 3],
    };
}

/// Write the observation `[ir_left, ir_front, ir_right, light_left,
/// light_front, light_right]` at `pose` into `obs` (length 6): IR as
/// `value/1023`, light as `model.light` says, with the Webots readings
/// multiplied by `noise` first. Noisy values can leave `[0, 1]` slightly; the
/// engine clamps when scaling.
#[inline]
pub fn observe(
    world: &World,
    pose: Pose,
    model: &SensorModel,
    noise: &SensorNoise,
    obs: &mut [f64],
) {
    for (i, s) in SENSOR_POSES.iter().enumerate() {
        obs[i] = ir_value(world, pose, s, model.ir_range) * noise.ir[i] / IR_MAX;
        let ls = light_value(irradiance(pose, s, model.intensity)) * noise.light[i];
        obs[3 + i] = match model.light {
            LightInput::BrightHigh => (LS_DARK - ls) / (LS_DARK - LS_BRIGHT),
            LightInput::DarkHigh => (ls - LS_BRIGHT) / (LS_DARK - LS_BRIGHT),
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookup_tables() {
        assert_eq!(light_value(0.0), 500.0);
        assert_eq!(light_value(0.1), 255.0);
        assert_eq!(light_value(0.2), 10.0);
        assert_eq!(light_value(3.0), 10.0);
    }

    #[test]
    fn irradiance_matches_the_webots_light_model() {
        // 15 cos(phi) / (4 pi d^2) facing the light: E ≈ 0.137 at (−0.9, −0.9).
        let front = SENSOR_POSES[1];
        let heading = std::f64::consts::FRAC_PI_4;
        // Place the sensor (not the centre) near (−0.9, −0.9).
        let pose = Pose::new(
            -0.9 - 0.027 * heading.cos(),
            -0.9 - 0.027 * heading.sin(),
            heading,
        );
        let e = irradiance(pose, &front, 15.0);
        assert!((e - 0.137).abs() < 0.003, "E = {e}");
        // Facing away gives nothing.
        let away = Pose::new(-0.9, -0.9, heading + std::f64::consts::PI);
        assert_eq!(irradiance(away, &front, 15.0), 0.0);
    }

    #[test]
    fn sensor_frames_point_where_documented() {
        let pose = Pose::new(0.0, 0.0, 0.0);
        let (x, y, dx, dy) = sensor_frame(pose, &SENSOR_POSES[0]);
        assert!(x > 0.0 && y > 0.0 && dy > 0.99 && dx > 0.0);
        let (_, y, dx, _) = sensor_frame(pose, &SENSOR_POSES[1]);
        assert!(y > 0.0 && dx == 1.0);
        let (_, y, _, dy) = sensor_frame(pose, &SENSOR_POSES[2]);
        assert!(y < 0.0 && dy < -0.99);
        // Every sensor sits inside the body.
        for s in &SENSOR_POSES {
            assert!(s.forward.hypot(s.left) < super::super::kinematics::BODY_RADIUS);
        }
    }
}
