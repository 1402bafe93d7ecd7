//! Unit conversions, once: SI inside, other units only at the edges.

/// One revolution per minute, rad/s.
pub const RPM: f64 = std::f64::consts::PI / 30.0;
