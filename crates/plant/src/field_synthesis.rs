//! Full-field turbulence: IEC 61400-1 (ed. 3) normal turbulence on a square grid, as TurbSim's
//! `IECKAI` model makes it, with no TurbSim needed.
//!
//! Veers' method: at each frequency the longitudinal component's points are correlated by
//! IEC's exponential coherence, `exp(-12 sqrt((f r / V)^2 + (0.12 r / L_c)^2))` with
//! `L_c = 8.1 Lambda_1` (the Cholesky factor of the coherence matrix colours independent
//! unit phasors); the lateral and vertical components have no coherence between points (the
//! standard gives none; TurbSim's default for its IEC models). Each component has IEC's Kaimal
//! spectrum at the hub speed `V`, `sigma_u = sigma_1 = I_ref (0.75 V + 5.6)`,
//! `sigma_v = 0.8 sigma_1`, `sigma_w = 0.5 sigma_1`, and length scales 8.1, 2.7 and 0.66
//! `Lambda_1`, `Lambda_1 = 0.7 min(z_hub, 60 m)`. The mean follows a power law in height.
//! A seed gives the same field on every machine (rustfft without SIMD, ChaCha8).

use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, UnitCircle};
use realfft::num_complex::Complex64;
use realfft::RealFftPlanner;

use crate::error::{PlantError, Result};
use crate::wind::{led_by, FullField, TurbulenceClass, WindSeries, MIN_RECORD_SPEED_M_S};

/// Off-diagonal coherence below which a frequency's points are taken as independent (the
/// Cholesky factor is then the identity to this accuracy).
const COHERENCE_FLOOR: f64 = 1e-6;
/// The most grid values (points per side squared times time steps) a field is made of.
const MAX_VALUES: f64 = 8e7;

/// A full field to synthesise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldSpec {
    /// The mean wind at hub height, m/s.
    pub mean_m_s: f64,
    pub class: TurbulenceClass,
    pub hub_height_m: f64,
    /// The square grid's side, m, centred on the hub.
    pub width_m: f64,
    /// Points along each side (odd, so that one sits at the hub).
    pub points: usize,
    pub dt_s: f64,
    /// The record's length as InflowWind plays it, s (the field is longer by the grid's width
    /// over the mean speed, as TurbSim's is).
    pub duration_s: f64,
    /// The mean's power-law shear exponent.
    pub shear_exp: f64,
}

impl FieldSpec {
    fn validate(&self) -> Result<()> {
        let check = |name: &'static str, v: f64, ok: bool, expected: &'static str| {
            if v.is_finite() && ok {
                Ok(())
            } else {
                Err(PlantError::OutOfRange {
                    name,
                    value: v,
                    expected,
                })
            }
        };
        check(
            "mean_m_s",
            self.mean_m_s,
            (0.5..=70.0).contains(&self.mean_m_s),
            "0.5 to 70 m/s",
        )?;
        check(
            "hub_height_m",
            self.hub_height_m,
            self.hub_height_m > 0.0,
            "> 0 m",
        )?;
        check(
            "width_m",
            self.width_m,
            self.width_m > 0.0 && self.width_m < 2.0 * self.hub_height_m,
            "> 0 and below twice the hub height (the grid stays above the ground)",
        )?;
        // A coherence matrix of points^2 rows is factored at each coherent frequency: 25 x 25
        // points take about 30 s.
        check(
            "points",
            self.points as f64,
            (3..=25).contains(&self.points) && self.points % 2 == 1,
            "odd, 3 to 25",
        )?;
        check(
            "dt_s",
            self.dt_s,
            self.dt_s > 0.0 && self.dt_s <= 1.0,
            "0 to 1 s",
        )?;
        check(
            "duration_s",
            self.duration_s,
            self.duration_s >= 10.0 * self.dt_s && self.duration_s <= 36_000.0,
            "10 dt to 36000 s",
        )?;
        check(
            "shear_exp",
            self.shear_exp,
            (0.0..=1.0).contains(&self.shear_exp),
            "0 to 1",
        )?;
        // About 48 bytes a value while it is made (the spectra and the velocities).
        let values = (self.points * self.points) as f64 * self.duration_s / self.dt_s;
        check(
            "points^2 x duration_s / dt_s (grid values)",
            values,
            values <= MAX_VALUES,
            "at most 8e7 grid values (about 4 GB while the field is made)",
        )
    }

    /// The field for `seed`, with its hub point as the record (floored at
    /// [`MIN_RECORD_SPEED_M_S`]), timed as InflowWind plays a TurbSim file: the rotor starts
    /// at the grid's middle, so slice `k` reaches it at `k dt - W / (2 V)`.
    #[allow(clippy::too_many_lines)] // one method, top to bottom
    pub fn generate(&self, seed: u64) -> Result<WindSeries> {
        self.validate()?;
        let (n, v) = (self.points, self.mean_m_s);
        let spacing = self.width_m / (n as f64 - 1.0);
        let lead = 0.5 * self.width_m / v;
        let mut nt = ((self.duration_s + 2.0 * lead) / self.dt_s).ceil() as usize + 1;
        nt += nt % 2;
        let df = 1.0 / (nt as f64 * self.dt_s);
        let z0 = self.hub_height_m - 0.5 * self.width_m;
        let pts = n * n;
        // Points in the grid's order, p = iz * n + iy: (y, z).
        let pos: Vec<(f64, f64)> = (0..pts)
            .map(|p| {
                let (iz, iy) = (p / n, p % n);
                (
                    (iy as f64 - 0.5 * (n as f64 - 1.0)) * spacing,
                    z0 + iz as f64 * spacing,
                )
            })
            .collect();
        let lambda = 0.7 * self.hub_height_m.min(60.0);
        let sigma1 = self.class.reference_intensity() * (0.75 * v + 5.6);
        let sigmas = [sigma1, 0.8 * sigma1, 0.5 * sigma1];
        let lengths = [8.1 * lambda, 2.7 * lambda, 0.66 * lambda];
        let coherence_length = 8.1 * lambda;
        let kaimal = |c: usize, f: f64| {
            let l = lengths[c] / v;
            4.0 * sigmas[c] * sigmas[c] * l / (1.0 + 6.0 * f * l).powf(5.0 / 3.0)
        };
        let dist: Vec<f64> = (0..pts * pts)
            .map(|k| {
                let (a, b) = (pos[k / pts], pos[k % pts]);
                (a.0 - b.0).hypot(a.1 - b.1)
            })
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let bins = nt / 2 + 1;
        // spectra[c][p][k]: each point's Fourier bins, for the inverse real FFT.
        let mut spectra = vec![vec![vec![Complex64::new(0.0, 0.0); bins]; pts]; 3];
        let mut phasors = vec![Complex64::new(0.0, 0.0); pts];
        for k in 1..(nt / 2) {
            let f = k as f64 * df;
            for (c, spectrum) in spectra.iter_mut().enumerate() {
                // The inverse real FFT doubles each bin: a cosine of amplitude sqrt(2 S df)
                // needs half of it.
                let amp = 0.5 * (2.0 * kaimal(c, f) * df).sqrt();
                for z in &mut phasors {
                    let [re, im]: [f64; 2] = UnitCircle.sample(&mut rng);
                    *z = Complex64::new(re, im);
                }
                let coherent =
                    c == 0 && coherence(f, spacing, v, coherence_length) > COHERENCE_FLOOR;
                if coherent {
                    let m = DMatrix::from_fn(pts, pts, |i, j| {
                        coherence(f, dist[i * pts + j], v, coherence_length)
                    });
                    let l = m.cholesky().ok_or(PlantError::OutOfRange {
                        name: "coherence matrix",
                        value: f,
                        expected: "positive definite (at this frequency, Hz)",
                    })?;
                    let l = l.l();
                    for (i, point) in spectrum.iter_mut().enumerate() {
                        let mut acc = Complex64::new(0.0, 0.0);
                        for (j, z) in phasors.iter().enumerate().take(i + 1) {
                            acc += l[(i, j)] * z;
                        }
                        point[k] = amp * acc;
                    }
                } else {
                    for (point, z) in spectrum.iter_mut().zip(&phasors) {
                        point[k] = amp * z;
                    }
                }
            }
        }
        let mut planner = RealFftPlanner::<f64>::new();
        let fft = planner.plan_fft_inverse(nt);
        let mut scratch = fft.make_scratch_vec();
        let mut series = vec![0.0; nt];
        let mut velocity: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; nt * pts]);
        for c in 0..3 {
            for p in 0..pts {
                let mut bins_p = std::mem::take(&mut spectra[c][p]);
                fft.process_with_scratch(&mut bins_p, &mut series, &mut scratch)
                    .map_err(|_| PlantError::ShapeMismatch {
                        what: "field spectrum",
                        expected: bins,
                        got: bins_p.len(),
                    })?;
                let mean = if c == 0 {
                    v * (pos[p].1 / self.hub_height_m).powf(self.shear_exp)
                } else {
                    0.0
                };
                for (step, x) in series.iter().enumerate() {
                    velocity[c][step * pts + p] = mean + x;
                }
            }
        }
        let hub = (n / 2) * n + n / 2;
        let time: Vec<f64> = (0..nt).map(|s| s as f64 * self.dt_s).collect();
        let speed: Vec<f64> = (0..nt)
            .map(|s| velocity[0][s * pts + hub].max(MIN_RECORD_SPEED_M_S))
            .collect();
        let (time, speed) = led_by(&time, &speed, lead);
        let field = FullField::from_grid(
            (n, n, nt),
            (spacing, spacing, self.dt_s),
            z0,
            self.hub_height_m,
            lead,
            v,
            [&velocity[0], &velocity[1], &velocity[2]],
        );
        Ok(WindSeries::new(time, speed)?.with_field(field))
    }
}

/// IEC's exponential coherence of the longitudinal component at frequency `f` between points
/// `r` apart, for the hub speed `v` and coherence scale `l_c`.
fn coherence(f: f64, r: f64, v: f64, l_c: f64) -> f64 {
    (-12.0 * ((f * r / v).powi(2) + (0.12 * r / l_c).powi(2)).sqrt()).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coherence_is_one_at_a_point_and_falls_with_distance_and_frequency() {
        assert_eq!(coherence(0.3, 0.0, 10.0, 340.0), 1.0);
        assert!(coherence(0.0, 12.0, 10.0, 340.0) < 1.0);
        assert!(coherence(0.1, 12.0, 10.0, 340.0) > coherence(0.2, 12.0, 10.0, 340.0));
        assert!(coherence(0.1, 24.0, 10.0, 340.0) < coherence(0.1, 12.0, 10.0, 340.0));
    }
}
