//! Rate-limited, range-clipped actuators (pitch, generator torque).

/// An integrator `x' = u` with `|u| <= rate_max` and `min <= x <= max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuator {
    pub min: f64,
    pub max: f64,
    pub rate_max: f64,
}

/// What one actuator step hit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Saturation {
    pub rate: bool,
    pub range: bool,
}

impl Actuator {
    /// Advances `value` by `rate * dt` after clipping the rate, then clips to the range.
    /// A rate at or beyond the limit counts as a rate saturation (so a normalised action
    /// clipped to +-1 counts as one); a NaN rate counts as zero and as a rate saturation
    /// (never carried into the state).
    #[inline]
    pub fn step(&self, value: f64, rate: f64, dt_s: f64) -> (f64, f64, Saturation) {
        let mut sat = Saturation::default();
        let r = if rate.is_nan() {
            sat.rate = true;
            0.0
        } else if rate.abs() >= self.rate_max {
            sat.rate = true;
            self.rate_max.copysign(rate)
        } else {
            rate
        };
        let raw = value + r * dt_s;
        let next = raw.clamp(self.min, self.max);
        sat.range = next != raw;
        ((next), (next - value) / dt_s, sat)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clips_rate_and_range() {
        let a = Actuator {
            min: 0.0,
            max: 1.0,
            rate_max: 2.0,
        };
        let (x, r, s) = a.step(0.5, 10.0, 0.1);
        assert!((x - 0.7).abs() < 1e-15 && (r - 2.0).abs() < 1e-12 && s.rate && !s.range);
        let (x, _, s) = a.step(0.95, 2.0, 0.1);
        assert!(x == 1.0 && s.range);
        let (x, r, s) = a.step(0.5, f64::NAN, 0.1);
        assert!(x == 0.5 && r == 0.0 && s.rate);
        let (x, _, s) = a.step(0.5, f64::NEG_INFINITY, 0.1);
        assert!((x - 0.3).abs() < 1e-15 && s.rate);
    }
}
