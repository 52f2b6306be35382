//! The Spiking TCS paper's tasks as [`stcs::env::Environment`]s: mountain car,
//! the continuous grid world and the light-seeking robot.

#![deny(missing_docs)]

pub mod grid_world;
pub mod mountain_car;
pub mod robot;
