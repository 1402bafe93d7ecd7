//! Causal Butterworth low-pass filters as second-order sections (direct form II transposed),
//! designed by SciPy's method (`butter(N, fc, fs=fs, output="sos")`): analog prototype,
//! frequency pre-warping, bilinear transform. The transfer function is SciPy's; the poles and
//! zeros are paired into sections differently, so outputs agree with `sosfilt` to rounding
//! (1e-12 relative in the tests), not bit for bit.

use realfft::num_complex::Complex64;

use crate::error::{PlantError, Result};

/// One step of a leaky integrator: `x` plus `rate` over `dt_s`, decaying toward 0 at
/// `corner_rad_s` (the integral high-passed there). A velocity estimated from an accelerometer
/// this way carries no drift from the static deflection or a sensor bias.
#[inline]
pub fn leaky_integral(x: f64, rate: f64, corner_rad_s: f64, dt_s: f64) -> f64 {
    (-corner_rad_s * dt_s).exp() * x + rate * dt_s
}

/// Cascaded second-order sections `[b0, b1, b2, a1, a2]` (a0 = 1).
#[derive(Clone, Debug, PartialEq)]
pub struct Sos {
    sections: Vec<[f64; 5]>,
}

/// The highest sample rate a filter is designed for, Hz.
pub const MAX_FS_HZ: f64 = 1e6;
/// The smallest cutoff as a fraction of the Nyquist frequency: lower ones lose the gain to
/// rounding.
pub const MIN_NORMALISED_CUTOFF: f64 = 1e-6;
/// The largest |sample| [`Sos::filter`] takes: far beyond any signal, and far enough below
/// `f64::MAX` that the sections' delays cannot overflow.
pub const MAX_ABS_SAMPLE: f64 = 1e150;

impl Sos {
    /// A Butterworth low-pass of `order` (1..=8) with cutoff `cutoff_hz` at sample rate `fs_hz`.
    pub fn butter_lowpass(order: usize, cutoff_hz: f64, fs_hz: f64) -> Result<Self> {
        if !(1..=8).contains(&order) {
            return Err(PlantError::OutOfRange {
                name: "filter order",
                value: order as f64,
                expected: "1..=8",
            });
        }
        if !(fs_hz > 0.0 && fs_hz <= MAX_FS_HZ) {
            return Err(PlantError::OutOfRange {
                name: "filter fs_hz",
                value: fs_hz,
                expected: "0 < fs_hz <= 1e6 Hz",
            });
        }
        let wn = 2.0 * cutoff_hz / fs_hz;
        if !(MIN_NORMALISED_CUTOFF..1.0).contains(&wn) {
            return Err(PlantError::OutOfRange {
                name: "filter cutoff_hz",
                value: cutoff_hz,
                expected: "between 1e-6 and 1 times the Nyquist frequency (fs_hz / 2)",
            });
        }
        let n = order as i32;
        // SciPy works at fs = 2: warped = 2 fs tan(pi wn / fs).
        let warped = 4.0 * (std::f64::consts::PI * wn / 2.0).tan();
        let fs2 = Complex64::new(4.0, 0.0);
        let mut gain = warped.powi(n);
        let mut poles = Vec::with_capacity(order);
        let mut denom = Complex64::new(1.0, 0.0);
        for m in (-n + 1..n).step_by(2) {
            let p = -Complex64::from_polar(
                1.0,
                std::f64::consts::PI * f64::from(m) / (2.0 * f64::from(n)),
            ) * warped;
            denom *= fs2 - p;
            poles.push((fs2 + p) / (fs2 - p));
        }
        gain *= (Complex64::new(1.0, 0.0) / denom).re;
        let mut sections = Vec::new();
        for p in poles.iter().filter(|p| p.im.abs() < 1e-12) {
            sections.push([1.0, 1.0, 0.0, -p.re, 0.0]);
        }
        for p in poles.iter().filter(|p| p.im > 1e-12) {
            sections.push([1.0, 2.0, 1.0, -2.0 * p.re, p.norm_sqr()]);
        }
        for c in &mut sections[0][..3] {
            *c *= gain;
        }
        Ok(Self { sections })
    }

    /// The seed's measurement filter: 5th order, 0.25 Hz, at 40 Hz.
    pub fn seed_wind_filter() -> Self {
        use crate::nrel5mw::{DT_S, FILTER_CUTOFF_HZ, FILTER_ORDER};
        Self::butter_lowpass(FILTER_ORDER, FILTER_CUTOFF_HZ, 1.0 / DT_S)
            .unwrap_or_else(|_| unreachable!("valid constant design"))
    }

    pub fn sections(&self) -> &[[f64; 5]] {
        &self.sections
    }

    /// Gain at zero frequency.
    pub fn dc_gain(&self) -> f64 {
        self.sections
            .iter()
            .map(|s| (s[0] + s[1] + s[2]) / (1.0 + s[3] + s[4]))
            .product()
    }
}

/// The state of one filter: two delays per section.
#[derive(Clone, Debug, PartialEq)]
pub struct SosState {
    z: Vec<[f64; 2]>,
}

impl SosState {
    /// Zero state (SciPy's `sosfilt` default).
    pub fn zeros(sos: &Sos) -> Self {
        Self {
            z: vec![[0.0; 2]; sos.sections.len()],
        }
    }

    /// The steady state for a constant input `x0` (SciPy's `sosfilt_zi(sos) * x0`).
    pub fn steady(sos: &Sos, x0: f64) -> Self {
        let mut st = Self::zeros(sos);
        sos.set_steady(&mut st.z, x0);
        st
    }

    /// Filters one sample.
    #[inline]
    pub fn step(&mut self, sos: &Sos, x: f64) -> f64 {
        sos.step_delays(&mut self.z, x)
    }
}

impl Sos {
    /// `x` filtered causally, from the steady state of `x[0]` (`steady`) or from zero. A
    /// non-finite sample, or one beyond [`MAX_ABS_SAMPLE`], is an error (a NaN would fill the
    /// rest of the output).
    pub fn filter(&self, x: &[f64], steady: bool) -> Result<Vec<f64>> {
        if let Some(&v) = x.iter().find(|v| !(v.abs() <= MAX_ABS_SAMPLE)) {
            return Err(if v.is_finite() {
                PlantError::OutOfRange {
                    name: "x",
                    value: v,
                    expected: "|x| <= 1e150",
                }
            } else {
                PlantError::NonFinite {
                    name: "x",
                    value: v,
                }
            });
        }
        let mut st = match (steady, x.first()) {
            (true, Some(&x0)) => SosState::steady(self, x0),
            _ => SosState::zeros(self),
        };
        Ok(x.iter().map(|&v| st.step(self, v)).collect())
    }

    /// Writes the steady state for a constant input `x0` into `z` (one pair per section).
    pub fn set_steady(&self, z: &mut [[f64; 2]], x0: f64) {
        let mut x = x0;
        for (s, z) in self.sections.iter().zip(z.iter_mut()) {
            let y = x * (s[0] + s[1] + s[2]) / (1.0 + s[3] + s[4]);
            *z = [y - s[0] * x, s[2] * x - s[4] * y];
            x = y;
        }
    }

    /// Filters one sample through the delays `z` (transposed direct form II per section).
    #[inline]
    pub fn step_delays(&self, z: &mut [[f64; 2]], x: f64) -> f64 {
        let mut v = x;
        for (s, z) in self.sections.iter().zip(z.iter_mut()) {
            let y = s[0] * v + z[0];
            z[0] = s[1] * v - s[3] * y + z[1];
            z[1] = s[2] * v - s[4] * y;
            v = y;
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // scipy 1.17: butter(5, 0.25, fs=40, output="sos"), sosfilt(sos, 10.5 + sin(0.3 k)), k = 0..40.
    const SCIPY_OUT: [(usize, f64); 4] = [
        (0, 2.877_534_557_167_635_5e-8),
        (1, 3.136_819_720_628_022e-7),
        (5, 4.564_182_784_434_064_4e-5),
        (39, 3.335_082_932_573_058_5e-1),
    ];

    #[test]
    fn matches_scipy_sosfilt() {
        let sos = Sos::seed_wind_filter();
        assert_eq!(sos.sections().len(), 3);
        let mut st = SosState::zeros(&sos);
        let out: Vec<f64> = (0..40)
            .map(|k| st.step(&sos, 10.5 + (0.3 * f64::from(k)).sin()))
            .collect();
        for (k, want) in SCIPY_OUT {
            assert!(
                (out[k] - want).abs() < 1e-12 * want.abs().max(1.0),
                "{k}: {} vs {want}",
                out[k]
            );
        }
        assert!((sos.dc_gain() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn steady_state_holds_a_constant() {
        let sos = Sos::seed_wind_filter();
        let mut st = SosState::steady(&sos, 10.5);
        for _ in 0..100 {
            assert!((st.step(&sos, 10.5) - 10.5).abs() < 1e-9);
        }
    }

    #[test]
    fn rejects_bad_designs() {
        assert!(Sos::butter_lowpass(0, 1.0, 10.0).is_err());
        assert!(Sos::butter_lowpass(3, 6.0, 10.0).is_err());
        assert!(Sos::butter_lowpass(3, f64::NAN, 10.0).is_err());
    }
}
