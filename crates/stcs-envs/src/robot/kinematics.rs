//! The Khepera I body and Webots' kinematic differential drive.
//!
//! Body and wheel figures come from Webots' `Khepera1.proto` (docs/DEVIATIONS.md
//! §5.3); the update rule is Webots' `WbKinematicDifferentialWheels` (same section):
//!
//! ```text
//! Δ = (ω_R − ω_L)·dt·r/(2·axle);  v = r·(ω_L + ω_R)/2
//! p += v·dt·(cos(θ+Δ), sin(θ+Δ));  θ += 2Δ
//! ```

use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Radius of the Khepera I bounding cylinder, m.
pub const BODY_RADIUS: f64 = 0.0285;
/// Wheel radius, m.
pub const WHEEL_RADIUS: f64 = 0.0075;
/// Distance between the wheels, m.
pub const AXLE_LENGTH: f64 = 0.052;
/// Largest wheel speed (Webots `RotationalMotor` default `maxVelocity`), rad/s.
pub const MAX_WHEEL_SPEED: f64 = 10.0;

/// The robot's true pose on the floor.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Heading, radians counter-clockwise from +x, kept in `[0, 2π)`.
    pub heading: f64,
}

impl Pose {
    /// A pose with the heading wrapped into `[0, 2π)`.
    pub fn new(x: f64, y: f64, heading: f64) -> Self {
        Self {
            x,
            y,
            heading: wrap_heading(heading),
        }
    }
}

/// Wrap an angle into `[0, 2π)`.
#[inline]
pub fn wrap_heading(a: f64) -> f64 {
    let w = a.rem_euclid(TAU);
    // rem_euclid can round up to exactly TAU for tiny negative inputs.
    if w >= TAU {
        0.0
    } else {
        w
    }
}

/// Wrap an angle into `(-π, π]`.
#[inline]
pub fn wrap_signed(a: f64) -> f64 {
    let w = wrap_heading(a);
    if w > std::f64::consts::PI {
        w - TAU
    } else {
        w
    }
}

/// Wheel speeds `(left, right)` in rad/s for one of the three actions:
/// `0` forward (both wheels at the maximum), `1` left (left wheel halved),
/// `2` right (right wheel halved).
///
/// # Panics
/// If `action > 2` (the engine only produces `0..n_actions()`).
#[inline]
pub fn action_wheels(action: usize) -> (f64, f64) {
    match action {
        0 => (MAX_WHEEL_SPEED, MAX_WHEEL_SPEED),
        1 => (0.5 * MAX_WHEEL_SPEED, MAX_WHEEL_SPEED),
        2 => (MAX_WHEEL_SPEED, 0.5 * MAX_WHEEL_SPEED),
        _ => panic!("robot action {action} out of range 0..3"),
    }
}

/// One kinematic substep of `dt` seconds with wheel speeds `left`, `right`
/// (rad/s): Webots' midpoint-heading update.
#[inline]
pub fn integrate(pose: Pose, left: f64, right: f64, dt: f64) -> Pose {
    let delta = (right - left) * dt * WHEEL_RADIUS / (2.0 * AXLE_LENGTH);
    let v = WHEEL_RADIUS * (left + right) / 2.0;
    let mid = pose.heading + delta;
    Pose {
        x: pose.x + v * dt * mid.cos(),
        y: pose.y + v * dt * mid.sin(),
        heading: wrap_heading(pose.heading + 2.0 * delta),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_moves_4_8_mm_per_64_ms() {
        let mut p = Pose::new(0.0, 0.0, 0.0);
        for _ in 0..4 {
            p = integrate(p, MAX_WHEEL_SPEED, MAX_WHEEL_SPEED, 0.016);
        }
        assert!((p.x - 0.0048).abs() < 1e-12);
        assert!(p.y.abs() < 1e-15);
        assert_eq!(p.heading, 0.0);
    }

    #[test]
    fn left_turn_is_counter_clockwise() {
        let (l, r) = action_wheels(1);
        let p = integrate(Pose::new(0.0, 0.0, 0.0), l, r, 0.064);
        assert!(p.heading > 0.0 && p.heading < 0.1);
        assert!(p.y > 0.0);
        let (l, r) = action_wheels(2);
        let p = integrate(Pose::new(0.0, 0.0, 0.0), l, r, 0.064);
        assert!(p.heading > TAU - 0.1);
        assert!(p.y < 0.0);
    }

    #[test]
    fn wrapping() {
        assert_eq!(wrap_heading(-1e-20), 0.0);
        assert!((wrap_heading(-0.5) - (TAU - 0.5)).abs() < 1e-12);
        assert!((wrap_signed(TAU - 0.5) + 0.5).abs() < 1e-12);
        assert!((wrap_signed(std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
    }
}
