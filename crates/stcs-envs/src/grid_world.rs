//! Placeholder (grid_world).
