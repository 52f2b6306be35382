//! Placeholder (robot).
