//! Hub-height wind: IEC 61400-1 Kaimal turbulence, deterministic shapes, and readers for the
//! wind files users already have (TurbSim `.bts`, InflowWind uniform `.hh`/`.wnd`, CSV).

use std::path::Path;
use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, UnitCircle};
use realfft::num_complex::Complex64;
use realfft::RealFftPlanner;

use crate::error::{finite, positive, within, Num, PlantError, Result};

/// The largest wind-speed sample a record may hold, m/s (the BEM solver's limit). Samples must
/// also be > 0: a hub-height record does not blow backwards.
pub const MAX_SPEED_M_S: f64 = turbo_bem::rotor::MAX_WIND_SPEED_M_S;
/// The mean speeds of a Kaimal record, m/s: below 1 m/s the turbulence model (sigma of at least
/// 0.67 m/s) is meaningless, above 50 m/s no turbine operates.
pub const KAIMAL_MEAN_RANGE_M_S: (f64, f64) = (1.0, 50.0);
/// Hub heights of a Kaimal record, m.
pub const HUB_HEIGHT_RANGE_M: (f64, f64) = (1.0, 1000.0);
/// Sample intervals of a synthesised record, s.
pub const DT_RANGE_S: (f64, f64) = (1e-4, 10.0);
/// Rotor radii of a rotor-effective Kaimal record, m.
pub const ROTOR_RADIUS_RANGE_M: (f64, f64) = (0.1, 500.0);

/// 8-point Gauss-Legendre nodes and weights on [-1, 1] (Abramowitz and Stegun, Table 25.4).
const GAUSS8: [(f64, f64); 4] = [
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_3),
];

/// The mean of `exp(-kappa d)` over the distance `d` between two points drawn uniformly on a
/// disc of radius `radius_m`: the disc average of IEC 61400-1's exponential coherence
/// `exp(-kappa r)` (see [`Kaimal::rotor_admittance`]). The distance has the density
/// `p(d) = 4 d / (pi R^2) (acos(s) - s sqrt(1 - s^2))`, `s = d / 2R` (disc line picking:
/// Solomon 1978, *Geometric Probability*, SIAM, ch. 2), integrated by 8-point Gauss-Legendre on
/// sub-intervals that halve towards `d = 0` (where `exp(-kappa d)` concentrates for large
/// `kappa R`) and towards `d = 2R` (where `p` vanishes as `(2R - d)^(3/2)`). 1 at `kappa = 0`,
/// falling to `2 / (kappa R)^2` for large `kappa R`.
pub fn disc_coherence(kappa_per_m: f64, radius_m: f64) -> f64 {
    let diameter = 2.0 * radius_m;
    let density = |d: f64| {
        let s = (d / diameter).min(1.0);
        4.0 * d / (std::f64::consts::PI * radius_m * radius_m)
            * (s.acos() - s * (1.0 - s * s).max(0.0).sqrt())
    };
    // Break points: 2R 2^-k down to where kappa d < 1e-3 (at least to 2R 2^-8), and
    // 2R (1 - 2^-k) up to 2R (1 - 2^-24).
    let halvings = ((kappa_per_m * diameter).max(1.0).log2().ceil() as i32 + 10).min(60);
    let mut edges: Vec<f64> = (0..=halvings).map(|k| diameter * 0.5_f64.powi(k)).collect();
    edges.push(0.0);
    edges.extend((2..=24).map(|k| diameter * (1.0 - 0.5_f64.powi(k))));
    edges.sort_by(f64::total_cmp);
    edges
        .windows(2)
        .map(|w| {
            let (mid, half) = (0.5 * (w[0] + w[1]), 0.5 * (w[1] - w[0]));
            GAUSS8
                .iter()
                .map(|&(x, wt)| {
                    let f = |d: f64| density(d) * (-kappa_per_m * d).exp();
                    wt * half * (f(mid - half * x) + f(mid + half * x))
                })
                .sum::<f64>()
        })
        .sum()
}

/// The table of [`disc_coherence`] as a function of `x = kappa R` alone (the disc's distances
/// scale with its radius): `ln g` against `ln x` at [`TABLE_PER_DECADE`] points per decade from
/// `1e-4` to `1e8`, built once per process; below, `g = 1 - <d/R> x + x^2 / 2` (its series),
/// above, `2 / x^2` (its limit).
struct CoherenceTable {
    ln_g: Vec<f64>,
}

const TABLE_LO_LN_X: f64 = -9.210_340_371_976_184; // ln 1e-4
const TABLE_DECADES: usize = 12;
const TABLE_PER_DECADE: usize = 128;

impl CoherenceTable {
    fn shared() -> &'static Self {
        static TABLE: std::sync::OnceLock<CoherenceTable> = std::sync::OnceLock::new();
        TABLE.get_or_init(|| {
            let n = TABLE_DECADES * TABLE_PER_DECADE + 1;
            let ln_g = (0..n)
                .map(|i| disc_coherence(Self::x(i as f64), 1.0).ln())
                .collect();
            Self { ln_g }
        })
    }

    fn step() -> f64 {
        std::f64::consts::LN_10 / TABLE_PER_DECADE as f64
    }

    fn x(i: f64) -> f64 {
        (TABLE_LO_LN_X + i * Self::step()).exp()
    }

    /// `g(x)` by cubic (Catmull-Rom) interpolation of `ln g` in `ln x`.
    fn at(&self, x: f64) -> f64 {
        let n = self.ln_g.len();
        let t = (x.ln() - TABLE_LO_LN_X) / Self::step();
        if !(t >= 1.0) {
            let mean_d = 128.0 / (45.0 * std::f64::consts::PI);
            return 1.0 - mean_d * x + 0.5 * x * x;
        }
        if t >= (n - 2) as f64 {
            return 2.0 / (x * x);
        }
        let k = t.floor() as usize;
        let u = t - k as f64;
        let [p0, p1, p2, p3] = [
            self.ln_g[k - 1],
            self.ln_g[k],
            self.ln_g[k + 1],
            self.ln_g[k + 2],
        ];
        let v = p1
            + 0.5
                * u
                * (p2 - p0
                    + u * (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3 + u * (3.0 * (p1 - p2) + p3 - p0)));
        v.exp()
    }
}

/// [`disc_coherence`] from a table built once per process, to about 1e-7 relative: what the
/// synthesis uses, since a record's every frequency bin needs it and a new mean wind (a
/// mean-wind distribution) needs them all again.
pub fn disc_coherence_fast(kappa_per_m: f64, radius_m: f64) -> f64 {
    CoherenceTable::shared().at(kappa_per_m * radius_m)
}

/// How each episode's mean wind is chosen when the env synthesises Kaimal turbulence. The draw
/// is made from the episode's own seed, so it is the same wherever the episode is replayed
/// (`reset_at`, a batch lane, a rollout).
#[derive(Clone, Debug, Default, PartialEq)]
pub enum MeanWind {
    /// The Kaimal record's own mean, every episode.
    #[default]
    Fixed,
    /// Uniform over `[lo, hi]`, m/s.
    Uniform { lo_m_s: f64, hi_m_s: f64 },
    /// Weibull of mean `mean_m_s` and shape `shape` (Rayleigh: 2), truncated to `[lo, hi]` and
    /// drawn by inverting its distribution function there. IEC 61400-1 (ed. 4, 6.3.2.1) takes the
    /// hub-height mean wind of the normal-turbulence load cases (DLC 1.1) as Rayleigh,
    /// `P(V) = 1 - exp(-pi (V / (2 V_ave))^2)`, between cut-in and cut-out.
    Weibull {
        mean_m_s: f64,
        shape: f64,
        lo_m_s: f64,
        hi_m_s: f64,
    },
    /// One of these speeds, each with equal chance, m/s.
    Bins(Vec<f64>),
}

impl MeanWind {
    /// By name: `"fixed"`, `"uniform"` (over `range`), `"rayleigh"` (of mean `mean_m_s`, over
    /// `range`), `"weibull"` (of mean `mean_m_s` and `shape`, over `range`) or `"bins"`
    /// (`bins`, which the others do not take).
    pub fn from_name(
        name: &str,
        mean_m_s: f64,
        range_m_s: (f64, f64),
        shape: f64,
        bins: Option<Vec<f64>>,
    ) -> std::result::Result<Self, String> {
        let (lo_m_s, hi_m_s) = range_m_s;
        if bins.is_some() && name != "bins" {
            return Err(format!(
                "wind_mean_bins_m_s is for wind_mean_distribution=\"bins\", not {name:?}"
            ));
        }
        Ok(match name {
            "fixed" => Self::Fixed,
            "uniform" => Self::Uniform { lo_m_s, hi_m_s },
            "rayleigh" => Self::Weibull {
                mean_m_s,
                shape: 2.0,
                lo_m_s,
                hi_m_s,
            },
            "weibull" => Self::Weibull {
                mean_m_s,
                shape,
                lo_m_s,
                hi_m_s,
            },
            "bins" => Self::Bins(bins.ok_or_else(|| {
                "wind_mean_distribution=\"bins\" needs wind_mean_bins_m_s".to_owned()
            })?),
            other => {
                return Err(format!(
                    "wind_mean_distribution must be 'fixed', 'uniform', 'rayleigh', 'weibull' or \
                     'bins', got {other:?}"
                ))
            }
        })
    }

    pub fn name(&self) -> &'static str {
        match self {
            Self::Fixed => "fixed",
            Self::Uniform { .. } => "uniform",
            Self::Weibull { shape, .. } if *shape == 2.0 => "rayleigh",
            Self::Weibull { .. } => "weibull",
            Self::Bins(_) => "bins",
        }
    }

    /// The speeds an episode's mean may take, by the argument they come from: the range's
    /// bounds or every bin (none for [`Self::Fixed`]).
    pub fn support(&self) -> Vec<(&'static str, f64)> {
        match self {
            Self::Fixed => Vec::new(),
            Self::Uniform { lo_m_s, hi_m_s } | Self::Weibull { lo_m_s, hi_m_s, .. } => vec![
                ("wind_mean_range_m_s", *lo_m_s),
                ("wind_mean_range_m_s", *hi_m_s),
            ],
            Self::Bins(b) => b.iter().map(|u| ("wind_mean_bins_m_s", *u)).collect(),
        }
    }

    pub fn validate(&self) -> Result<()> {
        let (lo, hi) = KAIMAL_MEAN_RANGE_M_S;
        for (name, u) in self.support() {
            within(name, u, lo, hi, "1 to 50 m/s")?;
        }
        match self {
            Self::Uniform { lo_m_s, hi_m_s } | Self::Weibull { lo_m_s, hi_m_s, .. }
                if !(lo_m_s < hi_m_s) =>
            {
                return Err(PlantError::OutOfRange {
                    name: "wind_mean_range_m_s",
                    value: *hi_m_s,
                    expected: "(lo, hi) with lo < hi",
                })
            }
            Self::Weibull {
                mean_m_s, shape, ..
            } => {
                within("weibull_shape", *shape, 0.5, 20.0, "0.5 to 20")?;
                within("wind_mean_m_s", *mean_m_s, lo, hi, "1 to 50 m/s")?;
            }
            Self::Bins(b) if b.is_empty() => {
                return Err(PlantError::OutOfRange {
                    name: "wind_mean_bins_m_s",
                    value: 0.0,
                    expected: "at least one speed",
                })
            }
            _ => {}
        }
        Ok(())
    }

    /// The mean of episode `episode_seed`'s record; `None` for [`Self::Fixed`].
    pub fn draw(&self, episode_seed: u64) -> Option<f64> {
        if *self == Self::Fixed {
            return None;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(episode_seed);
        rng.set_stream(2);
        let p: f64 = rand_distr::StandardUniform.sample(&mut rng);
        Some(match self {
            Self::Fixed => return None,
            Self::Uniform { lo_m_s, hi_m_s } => lo_m_s + p * (hi_m_s - lo_m_s),
            Self::Weibull {
                mean_m_s,
                shape,
                lo_m_s,
                hi_m_s,
            } => {
                let scale = mean_m_s / libm::tgamma(1.0 + 1.0 / shape);
                let cdf = |u: f64| 1.0 - (-(u / scale).powf(*shape)).exp();
                let q = cdf(*lo_m_s) + p * (cdf(*hi_m_s) - cdf(*lo_m_s));
                (scale * (-(1.0 - q).ln()).powf(1.0 / shape)).clamp(*lo_m_s, *hi_m_s)
            }
            Self::Bins(b) => {
                let i = ((p * b.len() as f64) as usize).min(b.len() - 1);
                b[i]
            }
        })
    }

    /// The record's Kaimal mean that stands for the distribution (the linear law's operating
    /// point, `EnvConfig::mean_wind_m_s`): the range's middle, the bins' mean, the Weibull's
    /// mean; `fixed` for [`Self::Fixed`].
    pub fn nominal_m_s(&self, fixed: f64) -> f64 {
        match self {
            Self::Fixed => fixed,
            Self::Uniform { lo_m_s, hi_m_s } => 0.5 * (lo_m_s + hi_m_s),
            Self::Weibull { mean_m_s, .. } => *mean_m_s,
            Self::Bins(b) => b.iter().sum::<f64>() / b.len().max(1) as f64,
        }
    }
}

/// Checks one wind-speed sample against `0 < u <= MAX_SPEED_M_S`.
pub fn check_speed(name: &'static str, u_m_s: f64) -> Result<f64> {
    if finite(name, u_m_s)? > 0.0 && u_m_s <= MAX_SPEED_M_S {
        Ok(u_m_s)
    } else {
        Err(PlantError::OutOfRange {
            name,
            value: u_m_s,
            expected: "0 < u <= 100 m/s",
        })
    }
}

/// A wind-speed record: samples `speed_m_s[k]` at times `time_s[k]` (strictly increasing);
/// read from a TurbSim full field, it also carries the field ([`WindSeries::field`]).
#[derive(Clone, Debug, PartialEq)]
pub struct WindSeries {
    time_s: Vec<f64>,
    speed_m_s: Vec<f64>,
    field: Option<Arc<FullField>>,
}

/// A TurbSim full field's longitudinal velocity on its grid, on the record's clock: the rotor
/// meets the file's time `t + lead_s` at time `t` ([`read_turbsim_bts`]).
#[derive(Debug, PartialEq)]
pub struct FullField {
    ny: usize,
    nz: usize,
    nt: usize,
    dy_m: f64,
    dz_m: f64,
    dt_s: f64,
    /// Height of the grid's lowest row above the ground, m.
    z0_m: f64,
    hub_height_m: f64,
    lead_s: f64,
    /// The file's mean hub-height speed, m/s (the grid's advection speed).
    mean_speed_m_s: f64,
    /// The velocity `(u, v, w)[c] = (raw - offset[c]) / slope[c]`, TurbSim's packing;
    /// `raw[((step * nz + iz) * ny + iy) * 3 + c]`.
    raw: Vec<i16>,
    slope: [f64; 3],
    offset: [f64; 3],
}

impl FullField {
    /// The longitudinal wind at time `t_s` of the record, `y_m` to the left of the hub
    /// (looking downwind) and `height_m` above the hub, m/s (`velocity`'s first component).
    #[inline]
    pub fn sample(&self, t_s: f64, y_m: f64, height_m: f64) -> f64 {
        self.velocity(t_s, y_m, height_m)[0]
    }

    /// The wind `(u, v, w)` at time `t_s` of the record, `y_m` to the left of the hub (looking
    /// downwind) and `height_m` above the hub, m/s: `u` downwind, `v` to the left, `w` up;
    /// bilinear in the grid, linear in time, held at the grid's edges and ends.
    #[inline]
    pub fn velocity(&self, t_s: f64, y_m: f64, height_m: f64) -> [f64; 3] {
        let cell = |x: f64, n: usize| -> (usize, usize, f64) {
            let x = x.clamp(0.0, (n - 1) as f64);
            let i = (x.floor() as usize).min(n.saturating_sub(2));
            // the cell's two indices (one where the grid has one point) and the weight of the
            // second
            (
                i,
                (i + 1).min(n - 1),
                if n > 1 { x - i as f64 } else { 0.0 },
            )
        };
        let (t0, t1, ft) = cell((t_s + self.lead_s) / self.dt_s, self.nt);
        let (y0, y1, fy) = cell(y_m / self.dy_m + 0.5 * (self.ny as f64 - 1.0), self.ny);
        let (z0, z1, fz) = cell(
            (self.hub_height_m + height_m - self.z0_m) / self.dz_m,
            self.nz,
        );
        let (ny, nz) = (self.ny, self.nz);
        let mut sum = [0.0; 3];
        for (step, wt) in [(t0, 1.0 - ft), (t1, ft)] {
            for (z, wz) in [(z0, 1.0 - fz), (z1, fz)] {
                let row = (step * nz + z) * ny;
                for (y, wy) in [(y0, 1.0 - fy), (y1, fy)] {
                    let w = wt * wz * wy;
                    let k = (row + y) * 3;
                    for (c, acc) in sum.iter_mut().enumerate() {
                        *acc += w * f64::from(self.raw[k + c]);
                    }
                }
            }
        }
        std::array::from_fn(|c| (sum[c] - self.offset[c]) / self.slope[c])
    }

    /// A field from velocities on a grid: `velocity[c][(step * nz + iz) * ny + iy]`, m/s
    /// (`u`, `v`, `w`), quantised as TurbSim packs them (16 bits a value, each component on its
    /// own scale); `y` centred on the hub, rows from `z0_m` up, met on InflowWind's clock
    /// (`lead_s`) by a grid moving at `mean_speed_m_s`.
    #[allow(clippy::too_many_arguments)] // a grid's whole description
    pub(crate) fn from_grid(
        (ny, nz, nt): (usize, usize, usize),
        (dy_m, dz_m, dt_s): (f64, f64, f64),
        z0_m: f64,
        hub_height_m: f64,
        lead_s: f64,
        mean_speed_m_s: f64,
        velocity: [&[f64]; 3],
    ) -> Self {
        let mut slope = [1.0; 3];
        let mut offset = [0.0; 3];
        for c in 0..3 {
            let (lo, hi) = velocity[c]
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            let half = (0.5 * (hi - lo)).max(1e-6);
            slope[c] = 32_000.0 / half;
            offset[c] = -0.5 * (hi + lo) * slope[c];
        }
        let mut raw = vec![0i16; nt * nz * ny * 3];
        for (k, chunk) in raw.chunks_exact_mut(3).enumerate() {
            for c in 0..3 {
                chunk[c] = (velocity[c][k] * slope[c] + offset[c]).round() as i16;
            }
        }
        Self {
            ny,
            nz,
            nt,
            dy_m,
            dz_m,
            dt_s,
            z0_m,
            hub_height_m,
            lead_s,
            mean_speed_m_s,
            raw,
            slope,
            offset,
        }
    }

    /// The speed the grid moves at (the file's mean hub-height speed), m/s.
    pub fn mean_speed_m_s(&self) -> f64 {
        self.mean_speed_m_s
    }

    /// The grid's width and height, m.
    pub fn extent_m(&self) -> (f64, f64) {
        (
            (self.ny as f64 - 1.0) * self.dy_m,
            (self.nz as f64 - 1.0) * self.dz_m,
        )
    }
}

/// IEC 61400-1 (ed. 3) turbulence categories: the reference intensity `I_ref`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TurbulenceClass {
    A,
    B,
    C,
}

impl TurbulenceClass {
    pub fn reference_intensity(self) -> f64 {
        match self {
            Self::A => 0.16,
            Self::B => 0.14,
            Self::C => 0.12,
        }
    }
}

impl std::str::FromStr for TurbulenceClass {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "A" | "a" => Ok(Self::A),
            "B" | "b" => Ok(Self::B),
            "C" | "c" => Ok(Self::C),
            other => Err(format!(
                "turbulence_class must be 'A', 'B' or 'C', got {other:?}"
            )),
        }
    }
}

/// A Kaimal hub-height turbulence record (IEC 61400-1 ed. 3, normal turbulence model).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kaimal {
    pub mean_m_s: f64,
    pub class: TurbulenceClass,
    pub hub_height_m: f64,
    pub duration_s: f64,
    pub dt_s: f64,
    /// Scale the amplitudes so that the record's variance is `sigma1^2` exactly (IEC's sigma1
    /// is a 10-min standard deviation; a record of finite length otherwise misses the energy
    /// below `1 / duration`).
    pub match_sigma: bool,
    /// `None`: the wind at the hub point. `Some(R)`: the rotor-effective wind of a disc of
    /// radius `R` m, the point wind averaged over the rotor disc under IEC's coherence
    /// ([`Kaimal::rotor_admittance`]); the point record's variance is matched (with
    /// `match_sigma`) before the averaging, so the disc's is lower.
    pub rotor_radius_m: Option<f64>,
}

impl Kaimal {
    /// NTM standard deviation: `sigma1 = I_ref (0.75 V_hub + 5.6 m/s)`.
    pub fn sigma_m_s(&self) -> f64 {
        self.class.reference_intensity() * (0.75 * self.mean_m_s + 5.6)
    }

    /// Longitudinal integral scale `L_u = 8.1 Lambda_1`, `Lambda_1 = 0.7 min(z, 60 m)`.
    pub fn length_scale_m(&self) -> f64 {
        8.1 * 0.7 * self.hub_height_m.min(60.0)
    }

    /// One-sided Kaimal spectrum `S(f) = 4 sigma^2 (L/V) / (1 + 6 f L / V)^(5/3)`, (m/s)^2/Hz.
    pub fn psd(&self, f_hz: f64) -> f64 {
        let lv = self.length_scale_m() / self.mean_m_s;
        4.0 * self.sigma_m_s().powi(2) * lv / (1.0 + 6.0 * f_hz * lv).powf(5.0 / 3.0)
    }

    /// IEC 61400-1's exponential coherence of the longitudinal wind at two points `r` apart
    /// across the flow is `Coh(r, f) = exp(-kappa r)` with
    /// `kappa = 12 sqrt((f / V)^2 + (0.12 / L_c)^2)` and the coherence scale `L_c = 8.1 Lambda_1`
    /// (ed. 3, Annex B; ed. 4, Annex C), here [`length_scale_m`](Self::length_scale_m).
    /// Returns `kappa`, 1/m.
    pub fn coherence_decay_per_m(&self, f_hz: f64) -> f64 {
        12.0 * ((f_hz / self.mean_m_s).powi(2) + (0.12 / self.length_scale_m()).powi(2)).sqrt()
    }

    /// The ratio of the rotor-effective wind's spectrum to the point wind's at `f_hz`: the
    /// cross-spectrum of the point wind averaged over every pair of points of a disc of radius
    /// `rotor_radius_m` ([`disc_coherence_fast`] of IEC's coherence, taken real as IEC's model is),
    /// `S_rotor(f) = S(f) <Coh(|x1 - x2|, f)>_disc`. It is 1 at the hub point (`None`) and
    /// falls with frequency and with the radius. RAFT (WISDEM) writes the same average in closed
    /// form with modified Struve and Bessel functions.
    pub fn rotor_admittance(&self, f_hz: f64) -> f64 {
        self.rotor_radius_m.map_or(1.0, |r| {
            disc_coherence_fast(self.coherence_decay_per_m(f_hz), r)
        })
    }

    /// The spectrum of the record this spec synthesises: [`psd`](Self::psd) times
    /// [`rotor_admittance`](Self::rotor_admittance), (m/s)^2/Hz.
    pub fn effective_psd(&self, f_hz: f64) -> f64 {
        self.psd(f_hz) * self.rotor_admittance(f_hz)
    }

    fn check_rotor_radius(&self) -> Result<()> {
        if let Some(r) = self.rotor_radius_m {
            let (lo, hi) = ROTOR_RADIUS_RANGE_M;
            within("rotor_radius_m", r, lo, hi, "0.1 to 500 m")?;
        }
        Ok(())
    }

    /// [`effective_psd`](Self::effective_psd) at each of `f_hz` (finite, >= 0), with the mean,
    /// hub height and rotor radius checked against their ranges first.
    pub fn spectrum(&self, f_hz: &[f64]) -> Result<Vec<f64>> {
        let (lo, hi) = KAIMAL_MEAN_RANGE_M_S;
        within("mean_m_s", self.mean_m_s, lo, hi, "1 to 50 m/s")?;
        let (lo, hi) = HUB_HEIGHT_RANGE_M;
        within("hub_height_m", self.hub_height_m, lo, hi, "1 to 1000 m")?;
        self.check_rotor_radius()?;
        f_hz.iter()
            .map(|&f| {
                within("f_hz", f, 0.0, f64::MAX, "finite and >= 0 Hz")
                    .map(|f| self.effective_psd(f))
            })
            .collect()
    }

    /// Checks the ranges and gives the record's sample count (`duration / dt`).
    pub fn validate(&self) -> Result<usize> {
        let (lo, hi) = KAIMAL_MEAN_RANGE_M_S;
        within("mean_m_s", self.mean_m_s, lo, hi, "1 to 50 m/s")?;
        let (lo, hi) = HUB_HEIGHT_RANGE_M;
        within("hub_height_m", self.hub_height_m, lo, hi, "1 to 1000 m")?;
        positive("duration_s", self.duration_s)?;
        let (lo, hi) = DT_RANGE_S;
        within("dt_s", self.dt_s, lo, hi, "1e-4 to 10 s")?;
        self.check_rotor_radius()?;
        let n = (self.duration_s / self.dt_s).round() as usize;
        if !(2..=50_000_000).contains(&n) {
            return Err(PlantError::OutOfRange {
                name: "duration / dt",
                value: n as f64,
                expected: "2 to 5e7 samples",
            });
        }
        Ok(n)
    }

    /// A record of `duration / dt + 1` samples, reproducible bit for bit from `seed`: random
    /// phases on the Kaimal amplitudes, summed by an inverse real FFT. rustfft is built without
    /// its SIMD paths, so the result does not depend on the CPU. The synthesis is periodic; the
    /// last sample repeats the first.
    pub fn generate(&self, seed: u64) -> Result<WindSeries> {
        let mut speed_m_s = vec![0.0; self.validate()? + 1];
        self.generate_into(seed, &mut speed_m_s)?;
        let time_s = (0..speed_m_s.len()).map(|k| k as f64 * self.dt_s).collect();
        Ok(WindSeries {
            time_s,
            speed_m_s,
            field: None,
        })
    }

    /// [`generate`](Self::generate) into `out` (`duration / dt + 1` samples), with no
    /// allocation once a thread has synthesised a record of this length.
    pub fn generate_into(&self, seed: u64, out: &mut [f64]) -> Result<()> {
        let n = self.validate()?;
        if out.len() != n + 1 {
            return Err(PlantError::ShapeMismatch {
                what: "Kaimal record samples (duration / dt + 1)",
                expected: n + 1,
                got: out.len(),
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        SYNTHESIS.with(|cache| {
            let cache = &mut *cache.borrow_mut();
            cache.prepare(self, n);
            // x_k = sum_j a_j cos(2 pi j k / n + phi_j) over 0 < j < n/2: the inverse real FFT
            // doubles each bin, so each gets a_j / 2. DC and an even n's Nyquist bin stay 0.
            for (c, &amp) in cache.spectrum.iter_mut().zip(&cache.amps) {
                let [re, im]: [f64; 2] = UnitCircle.sample(&mut rng);
                *c = Complex64::new(0.5 * amp * re, 0.5 * amp * im);
            }
            cache.spectrum[0] = Complex64::new(0.0, 0.0);
            if n % 2 == 0 {
                cache.spectrum[n / 2] = Complex64::new(0.0, 0.0);
            }
            let fft = cache.planner.plan_fft_inverse(n);
            fft.process_with_scratch(&mut cache.spectrum, &mut out[..n], &mut cache.scratch)
                .map_err(|_| PlantError::ShapeMismatch {
                    what: "Kaimal spectrum",
                    expected: n / 2 + 1,
                    got: cache.spectrum.len(),
                })
        })?;
        let first = out[0];
        out[n] = first;
        for u in out.iter_mut() {
            *u += self.mean_m_s;
        }
        Ok(())
    }

    /// The key of the amplitude cache: every input of the amplitudes, bit for bit.
    fn key(&self, n: usize) -> [u64; 7] {
        let class = self.class.reference_intensity();
        [
            self.mean_m_s.to_bits(),
            class.to_bits(),
            self.hub_height_m.to_bits(),
            self.dt_s.to_bits(),
            n as u64,
            u64::from(self.match_sigma),
            self.rotor_radius_m.map_or(u64::MAX, f64::to_bits),
        ]
    }
}

/// Per-thread synthesis state: the FFT planner (it caches plans), the amplitudes of the last
/// Kaimal spec (every episode of an environment shares them) and the transform's buffers.
struct Synthesis {
    planner: RealFftPlanner<f64>,
    key: [u64; 7],
    /// One-sided amplitudes `sqrt(2 S(f_j) df)` for `j = 0..=n/2` (0 at DC).
    amps: Vec<f64>,
    spectrum: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

impl Synthesis {
    fn prepare(&mut self, k: &Kaimal, n: usize) {
        let key = k.key(n);
        if self.key == key && self.amps.len() == n / 2 + 1 {
            return;
        }
        let df = 1.0 / (n as f64 * k.dt_s);
        self.amps = (0..=n / 2)
            .map(|j| {
                if j == 0 || 2 * j == n {
                    0.0
                } else {
                    (2.0 * k.psd(j as f64 * df) * df).sqrt()
                }
            })
            .collect();
        if k.match_sigma {
            // The record's variance is sum_j a_j^2 / 2.
            let var: f64 = self.amps.iter().map(|a| 0.5 * a * a).sum();
            if var > 0.0 {
                let scale = k.sigma_m_s() / var.sqrt();
                self.amps.iter_mut().for_each(|a| *a *= scale);
            }
        }
        if k.rotor_radius_m.is_some() {
            // The disc average of the (sigma-matched) point wind.
            for (j, a) in self.amps.iter_mut().enumerate() {
                *a *= k.rotor_admittance(j as f64 * df).sqrt();
            }
        }
        self.spectrum = vec![Complex64::new(0.0, 0.0); n / 2 + 1];
        let fft = self.planner.plan_fft_inverse(n);
        self.scratch = fft.make_scratch_vec();
        self.key = key;
    }
}

thread_local! {
    static SYNTHESIS: std::cell::RefCell<Synthesis> = std::cell::RefCell::new(Synthesis {
        planner: RealFftPlanner::new(),
        key: [0; 7],
        amps: Vec::new(),
        spectrum: Vec::new(),
        scratch: Vec::new(),
    });
}

impl WindSeries {
    /// Checks that times increase strictly and every value is finite.
    pub fn new(time_s: Vec<f64>, speed_m_s: Vec<f64>) -> Result<Self> {
        if time_s.len() != speed_m_s.len() {
            return Err(PlantError::ShapeMismatch {
                what: "wind speeds vs times",
                expected: time_s.len(),
                got: speed_m_s.len(),
            });
        }
        if time_s.is_empty() {
            return Err(PlantError::ShapeMismatch {
                what: "wind record needs at least 1 sample",
                expected: 1,
                got: 0,
            });
        }
        for k in 0..time_s.len() {
            finite("wind time", time_s[k])?;
            check_speed("wind speed", speed_m_s[k])?;
            if k > 0 && time_s[k] <= time_s[k - 1] {
                return Err(PlantError::OutOfRange {
                    name: "wind time",
                    value: time_s[k],
                    expected: "strictly increasing times",
                });
            }
        }
        Ok(Self {
            time_s,
            speed_m_s,
            field: None,
        })
    }

    /// The full field this record was read from (`.bts`), on its clock; `None` otherwise.
    pub fn field(&self) -> Option<&Arc<FullField>> {
        self.field.as_ref()
    }

    pub fn steady(speed_m_s: f64) -> Result<Self> {
        check_speed("wind speed", speed_m_s)?;
        Ok(Self {
            time_s: vec![0.0],
            speed_m_s: vec![speed_m_s],
            field: None,
        })
    }

    /// `from` until `at_s`, then `to`.
    pub fn step(from_m_s: f64, to_m_s: f64, at_s: f64) -> Result<Self> {
        finite("step time", at_s)?;
        Self::new(
            vec![0.0_f64.min(at_s - 1.0), at_s, at_s + 1e-9],
            vec![from_m_s, from_m_s, to_m_s],
        )
    }

    /// `from` until `start_s`, linear to `to` at `end_s`, then `to`.
    pub fn ramp(from_m_s: f64, to_m_s: f64, start_s: f64, end_s: f64) -> Result<Self> {
        if !(end_s > start_s) {
            return Err(PlantError::OutOfRange {
                name: "ramp end",
                value: end_s,
                expected: "> ramp start",
            });
        }
        Self::new(
            vec![0.0_f64.min(start_s - 1.0), start_s, end_s],
            vec![from_m_s, from_m_s, to_m_s],
        )
    }

    pub fn times(&self) -> &[f64] {
        &self.time_s
    }

    pub fn speeds(&self) -> &[f64] {
        &self.speed_m_s
    }

    /// Speed at `t_s`, linear between samples, held before the first and after the last.
    pub fn at(&self, t_s: f64) -> f64 {
        let t = &self.time_s;
        let i = t.partition_point(|&x| x <= t_s);
        if i == 0 {
            return self.speed_m_s[0];
        }
        if i == t.len() {
            return self.speed_m_s[t.len() - 1];
        }
        let f = (t_s - t[i - 1]) / (t[i] - t[i - 1]);
        self.speed_m_s[i - 1] + f * (self.speed_m_s[i] - self.speed_m_s[i - 1])
    }

    /// Samples at `t0 + k dt`, `k = 0..n`.
    pub fn resample(&self, t0_s: f64, dt_s: f64, n: usize) -> Vec<f64> {
        let mut out = vec![0.0; n];
        self.resample_into(t0_s, dt_s, &mut out);
        out
    }

    /// [`resample`](Self::resample) into `out`, one sample per entry.
    pub fn resample_into(&self, t0_s: f64, dt_s: f64, out: &mut [f64]) {
        for (k, u) in out.iter_mut().enumerate() {
            *u = self.at(t0_s + k as f64 * dt_s);
        }
    }

    /// CSV with columns `time_s, wind_speed_m_s` (an optional header row naming them first, `#`
    /// comments). Every row has as many fields as the header (or the first row); further
    /// columns are ignored.
    pub fn read_csv(path: &Path) -> Result<Self> {
        let text = read_text(path)?;
        let mut rows = Vec::new();
        let mut width: Option<usize> = None;
        for (i, line) in text.lines().enumerate() {
            let l = line.trim();
            if l.is_empty() || l.starts_with('#') {
                continue;
            }
            let f: Vec<&str> = l.split(',').map(str::trim).collect();
            let parsed: Option<Vec<f64>> = f.iter().take(2).map(|s| s.parse().ok()).collect();
            match parsed {
                Some(v) if v.len() == 2 && width.is_none_or(|w| w == f.len()) => {
                    width = Some(f.len());
                    rows.push((i, v[0], v[1]));
                }
                Some(v) if v.len() == 2 => {
                    return Err(line_err(
                        path,
                        i,
                        format!(
                            "expected {} fields as in the rows above, got {}",
                            width.unwrap_or(0),
                            f.len()
                        ),
                    ))
                }
                _ if rows.is_empty()
                    && width.is_none()
                    && f.first().is_some_and(|s| s.parse::<f64>().is_err()) =>
                {
                    // A header names the columns: they must be the ones read.
                    let names: Vec<String> = f.iter().take(2).map(|s| s.to_lowercase()).collect();
                    if names != ["time_s", "wind_speed_m_s"] {
                        return Err(line_err(
                            path,
                            i,
                            format!(
                                "the header names the columns `{}`; expected `time_s, \
                                 wind_speed_m_s` first (seconds, m/s)",
                                f.join(", ")
                            ),
                        ));
                    }
                    width = Some(f.len());
                }
                _ => {
                    return Err(line_err(
                        path,
                        i,
                        format!("expected `time_s, wind_speed_m_s`, got `{l}`"),
                    ))
                }
            }
        }
        check_last_line(&text, path, rows.last().map(|r| r.0))?;
        Self::from_rows(path, &rows)
    }

    /// InflowWind uniform wind (`.hh`, `.wnd`): `!` comments, then rows of time, speed and
    /// further columns (direction, shears, gust) that a hub-height record does not use. Every
    /// row has as many columns as the first.
    pub fn read_uniform_wind(path: &Path) -> Result<Self> {
        let text = read_text(path)?;
        let mut rows = Vec::new();
        let mut width: Option<usize> = None;
        for (i, line) in text.lines().enumerate() {
            let l = line.trim();
            if l.is_empty() || l.starts_with('!') || l.starts_with('#') {
                continue;
            }
            let v: Option<Vec<f64>> = l.split_whitespace().map(|s| s.parse().ok()).collect();
            match v {
                Some(v) if v.len() >= 2 && width.is_none_or(|w| w == v.len()) => {
                    width = Some(v.len());
                    rows.push((i, v[0], v[1]));
                }
                Some(v) if v.len() >= 2 => {
                    return Err(line_err(
                        path,
                        i,
                        format!(
                            "expected {} columns as in the rows above, got {}",
                            width.unwrap_or(0),
                            v.len()
                        ),
                    ))
                }
                _ => {
                    return Err(line_err(
                        path,
                        i,
                        format!("expected time and wind speed columns, got `{l}`"),
                    ))
                }
            }
        }
        check_last_line(&text, path, rows.last().map(|r| r.0))?;
        Self::from_rows(path, &rows)
    }

    /// A record from `(0-based line, time, speed)` rows; errors name the row's line.
    fn from_rows(path: &Path, rows: &[(usize, f64, f64)]) -> Result<Self> {
        if rows.is_empty() {
            return Err(line_err(path, 0, "no wind samples".to_owned()));
        }
        for (k, &(i, t, u)) in rows.iter().enumerate() {
            let at = |e: PlantError| line_err(path, i, e.to_string());
            finite("wind time", t).map_err(at)?;
            check_speed("wind speed", u).map_err(at)?;
            if k > 0 && t <= rows[k - 1].1 {
                return Err(line_err(
                    path,
                    i,
                    format!("time {} s does not increase", Num(t)),
                ));
            }
        }
        Self::new(
            rows.iter().map(|r| r.1).collect(),
            rows.iter().map(|r| r.2).collect(),
        )
    }
}

/// A wind table whose last data row (0-based `last_row`) ends the file without a newline may
/// have been cut in the middle of a number (`10.24` read as `1.0`): an error, not a misread.
fn check_last_line(text: &str, path: &Path, last_row: Option<usize>) -> Result<()> {
    let n = text.lines().count();
    if !text.ends_with('\n') && last_row.is_some_and(|r| r + 1 == n) {
        return Err(line_err(
            path,
            n - 1,
            "the last row has no newline and may be truncated in the middle of a number".to_owned(),
        ));
    }
    Ok(())
}

fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| PlantError::Io {
        path: path.to_owned(),
        source,
    })
}

fn line_err(path: &Path, i: usize, message: String) -> PlantError {
    PlantError::WindFile {
        path: path.to_owned(),
        unit: "line",
        offset: i as u64 + 1,
        message,
    }
}

/// The floor of a record reduced from a full field, m/s: a turbulent field's hub point can
/// dip below zero for a moment (at 4 m/s in class B, sigma is 1.2 m/s), and a record's speeds
/// are positive. The field itself keeps its values.
pub const MIN_RECORD_SPEED_M_S: f64 = 0.1;

/// Which velocity a TurbSim full field reduces to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FieldReduction {
    /// The grid point nearest the hub.
    HubPoint,
    /// The rotor-effective speed: the root mean square of `u` over the grid points within
    /// `radius_m` of the hub. Thrust and, at a given rotor speed and pitch, torque scale with
    /// `u^2`; on the OpenFAST turbulent reference, played open loop, it gives the power to
    /// 0.5 % where the plain mean gives it 3.1 % low (docs/validation.md).
    RotorEffective { radius_m: f64 },
}

/// Reads the longitudinal velocity of a TurbSim binary full field (`.bts`) and reduces it to
/// one hub-height record.
///
/// With `inflowwind_time`, the record is timed as OpenFAST's InflowWind plays the file: the
/// rotor starts at the middle of the grid, which moves at the file's mean hub speed `U`, so it
/// meets slice `k` at `k dt - W / (2 U)`, `W` the grid's width (the earlier slices have passed;
/// the record starts at t = 0, interpolated). Without it, slice `k` is at `k dt`.
#[allow(clippy::too_many_lines)] // one file format, read top to bottom
pub fn read_turbsim_bts(
    path: &Path,
    reduction: FieldReduction,
    inflowwind_time: bool,
) -> Result<WindSeries> {
    let bytes = std::fs::read(path).map_err(|source| PlantError::Io {
        path: path.to_owned(),
        source,
    })?;
    let mut r = Reader {
        bytes: &bytes,
        pos: 0,
        path,
    };
    let id = r.i16()?;
    if !(7..=8).contains(&id) {
        return Err(r.err(
            0,
            format!("not a TurbSim .bts file (format identifier {id}, expected 7 or 8)"),
        ));
    }
    let nz = r.count()?;
    let ny = r.count()?;
    let ntwr = r.i32()?;
    let nt = r.count()?;
    let ntwr = usize::try_from(ntwr)
        .map_err(|_| r.err(10, format!("negative tower point count {ntwr}")))?;
    let dz = f64::from(r.f32()?);
    let dy = f64::from(r.f32()?);
    let dt = f64::from(r.f32()?);
    let uhub = f64::from(r.f32()?);
    let zhub = f64::from(r.f32()?);
    let z0 = f64::from(r.f32()?);
    let mut slope = [0.0; 3];
    let mut offset = [0.0; 3];
    for k in 0..3 {
        slope[k] = f64::from(r.f32()?);
        offset[k] = f64::from(r.f32()?);
    }
    let bad_scale = slope.iter().any(|k| !(k.is_finite() && *k != 0.0))
        || offset.iter().any(|k| !k.is_finite());
    if !(dt > 0.0) || bad_scale || !(dy > 0.0) || !(dz > 0.0) {
        return Err(r.err(
            r.pos as u64,
            format!(
                "invalid header (dt = {}, u, v, w scales = {}, {}, {}, dy = {}, dz = {})",
                Num(dt),
                Num(slope[0]),
                Num(slope[1]),
                Num(slope[2]),
                Num(dy),
                Num(dz)
            ),
        ));
    }
    let nchar = r.count_allow_zero()?;
    r.skip(nchar)?;
    let per_step = (nz * ny + ntwr) * 3;
    let need = per_step
        .checked_mul(nt)
        .and_then(|v| v.checked_mul(2))
        .ok_or_else(|| r.err(r.pos as u64, "grid too large".to_owned()))?;
    if bytes.len() - r.pos < need {
        return Err(r.err(bytes.len() as u64, format!("file ends early: {} bytes of velocity data, {need} needed for {nt} steps of {nz} x {ny} points", bytes.len() - r.pos)));
    }
    // Grid: y across, z up; the grid is centred on the hub laterally, starting at z0 vertically.
    let y = |j: usize| (j as f64 - (ny as f64 - 1.0) / 2.0) * dy;
    let z = |i: usize| z0 + i as f64 * dz;
    let points: Vec<usize> = match reduction {
        FieldReduction::HubPoint => {
            let mut best = (f64::INFINITY, 0);
            for i in 0..nz {
                for j in 0..ny {
                    let d = y(j).hypot(z(i) - zhub);
                    if d < best.0 {
                        best = (d, i * ny + j);
                    }
                }
            }
            vec![best.1]
        }
        FieldReduction::RotorEffective { radius_m } => {
            positive("disc radius", radius_m)?;
            let pts: Vec<usize> = (0..nz)
                .flat_map(|i| (0..ny).map(move |j| (i, j)))
                .filter(|&(i, j)| y(j).hypot(z(i) - zhub) <= radius_m)
                .map(|(i, j)| i * ny + j)
                .collect();
            if pts.is_empty() {
                return Err(r.err(
                    0,
                    format!("no grid point lies within {} m of the hub", Num(radius_m)),
                ));
            }
            pts
        }
    };
    let data = &bytes[r.pos..];
    let u_at = |step: usize, point: usize| {
        let k = 2 * (step * per_step + point * 3);
        let raw = i16::from_le_bytes([data[k], data[k + 1]]);
        (f64::from(raw) - offset[0]) / slope[0]
    };
    let mut speed: Vec<f64> = (0..nt)
        .map(|s| match reduction {
            FieldReduction::HubPoint => u_at(s, points[0]),
            FieldReduction::RotorEffective { .. } => {
                (points.iter().map(|&p| u_at(s, p).powi(2)).sum::<f64>() / points.len() as f64)
                    .sqrt()
            }
        })
        .map(|u| u.max(MIN_RECORD_SPEED_M_S))
        .collect();
    let mut time: Vec<f64> = (0..nt).map(|s| s as f64 * dt).collect();
    if inflowwind_time {
        if !(uhub > 0.0) {
            return Err(r.err(
                0,
                format!(
                    "mean hub speed {} m/s: InflowWind's timing needs a positive one",
                    Num(uhub)
                ),
            ));
        }
        // The rotor starts at the grid's middle: the slices before it have passed.
        let lead = 0.5 * (ny as f64 - 1.0) * dy / uhub;
        if time.partition_point(|t| *t < lead) >= nt {
            return Err(r.err(
                0,
                format!(
                    "the field lasts {} s, no longer than InflowWind's lead of {} s",
                    Num(nt as f64 * dt),
                    Num(lead)
                ),
            ));
        }
        (time, speed) = led_by(&time, &speed, lead);
    }
    let mut series = WindSeries::new(time, speed).map_err(|e| e.in_file(path, 0))?;
    let raw = (0..nt)
        .flat_map(|step| (0..nz * ny * 3).map(move |p| (step, p)))
        .map(|(step, p)| {
            let k = 2 * (step * per_step + p);
            i16::from_le_bytes([data[k], data[k + 1]])
        })
        .collect();
    series.field = Some(Arc::new(FullField {
        ny,
        nz,
        nt,
        dy_m: dy,
        dz_m: dz,
        dt_s: dt,
        z0_m: z0,
        hub_height_m: zhub,
        lead_s: if inflowwind_time {
            0.5 * (ny as f64 - 1.0) * dy / uhub
        } else {
            0.0
        },
        mean_speed_m_s: uhub,
        raw,
        slope,
        offset,
    }));
    Ok(series)
}

impl WindSeries {
    /// This record carrying `field`.
    pub(crate) fn with_field(mut self, field: FullField) -> Self {
        self.field = Some(Arc::new(field));
        self
    }
}

/// The record `(time, speed)` met `lead` seconds early, from t = 0 (interpolated there); `lead`
/// is less than the last time.
pub(crate) fn led_by(time: &[f64], speed: &[f64], lead: f64) -> (Vec<f64>, Vec<f64>) {
    let first = time.partition_point(|t| *t < lead);
    let at_lead = if first == 0 {
        speed[0]
    } else {
        let (t0, t1) = (time[first - 1], time[first]);
        let w = (lead - t0) / (t1 - t0);
        speed[first - 1] + w * (speed[first] - speed[first - 1])
    };
    let mut t = vec![0.0];
    let mut u = vec![at_lead];
    for (&tk, &uk) in time[first..].iter().zip(&speed[first..]) {
        if tk - lead > 0.0 {
            t.push(tk - lead);
            u.push(uk);
        }
    }
    (t, u)
}

struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
    path: &'a Path,
}

impl Reader<'_> {
    fn err(&self, offset: u64, message: String) -> PlantError {
        PlantError::WindFile {
            path: self.path.to_owned(),
            unit: "byte",
            offset,
            message,
        }
    }
    fn take<const N: usize>(&mut self) -> Result<[u8; N]> {
        let end = self.pos + N;
        let b = self
            .bytes
            .get(self.pos..end)
            .ok_or_else(|| self.err(self.pos as u64, "file ends inside the header".to_owned()))?;
        self.pos = end;
        let mut out = [0u8; N];
        out.copy_from_slice(b);
        Ok(out)
    }
    fn i16(&mut self) -> Result<i16> {
        Ok(i16::from_le_bytes(self.take()?))
    }
    fn i32(&mut self) -> Result<i32> {
        Ok(i32::from_le_bytes(self.take()?))
    }
    fn f32(&mut self) -> Result<f32> {
        Ok(f32::from_le_bytes(self.take()?))
    }
    fn count(&mut self) -> Result<usize> {
        let at = self.pos as u64;
        let v = self.i32()?;
        match usize::try_from(v) {
            Ok(n) if n > 0 => Ok(n),
            _ => Err(self.err(at, format!("expected a positive count, got {v}"))),
        }
    }
    fn count_allow_zero(&mut self) -> Result<usize> {
        let at = self.pos as u64;
        let v = self.i32()?;
        usize::try_from(v).map_err(|_| self.err(at, format!("expected a count, got {v}")))
    }
    fn skip(&mut self, n: usize) -> Result<()> {
        if self.pos + n > self.bytes.len() {
            return Err(self.err(
                self.pos as u64,
                "file ends inside the description".to_owned(),
            ));
        }
        self.pos += n;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(class: TurbulenceClass, duration_s: f64) -> Kaimal {
        Kaimal {
            mean_m_s: 10.5,
            class,
            hub_height_m: 90.0,
            duration_s,
            dt_s: 0.025,
            match_sigma: false,
            rotor_radius_m: None,
        }
    }

    #[test]
    fn reproducible_from_seed() {
        let k = spec(TurbulenceClass::B, 100.0);
        assert_eq!(k.generate(7).unwrap(), k.generate(7).unwrap());
        assert_ne!(k.generate(7).unwrap(), k.generate(8).unwrap());
        assert_eq!(k.generate(7).unwrap().speeds().len(), 4001);
    }

    #[test]
    fn mean_and_intensity() {
        // Long records: the variance below 1/T is negligible; TI within 5 % of the target.
        for class in [TurbulenceClass::A, TurbulenceClass::C] {
            let k = spec(class, 3600.0);
            let mut ti = 0.0;
            for seed in 0..8 {
                let u = k.generate(seed).unwrap();
                let s = u.speeds();
                let s = &s[..s.len() - 1];
                let mean = s.iter().sum::<f64>() / s.len() as f64;
                let var = s.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / s.len() as f64;
                assert!((mean - 10.5).abs() < 1e-9);
                ti += var.sqrt() / mean / 8.0;
            }
            let target = k.sigma_m_s() / 10.5;
            assert!(
                (ti / target - 1.0).abs() < 0.05,
                "{class:?}: TI {ti} vs {target}"
            );
        }
    }

    #[test]
    fn step_and_ramp_shapes() {
        let s = WindSeries::step(8.0, 12.0, 10.0).unwrap();
        assert_eq!(
            (s.at(0.0), s.at(9.99), s.at(10.1), s.at(1e6)),
            (8.0, 8.0, 12.0, 12.0)
        );
        let r = WindSeries::ramp(8.0, 12.0, 10.0, 20.0).unwrap();
        assert!((r.at(15.0) - 10.0).abs() < 1e-12);
        assert_eq!(WindSeries::steady(9.0).unwrap().at(123.0), 9.0);
    }
}
