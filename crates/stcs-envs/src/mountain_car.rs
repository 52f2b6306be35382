//! Placeholder (mountain_car).
