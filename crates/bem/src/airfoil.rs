//! Airfoil polars: raw tables, Viterna extrapolation, fits and fast evaluation.

use std::f64::consts::PI;

use crate::bspline::{BSpline, PiecewisePoly};
use crate::error::{BemError, Num, Result};

/// The largest |cl|, |cd| or |cm| a polar may hold. Measured polars stay within about 2.5; a
/// larger value is a unit or transcription error, and values near `f64::MAX` stall the fits.
pub const MAX_ABS_COEFFICIENT: f64 = 10.0;

/// Reynolds numbers a table may carry: `(0, MAX_REYNOLDS]`.
pub const MAX_REYNOLDS: f64 = 1e10;

/// One polar table at one Reynolds number. Angles in radians.
#[derive(Clone, Debug, PartialEq)]
pub struct PolarTable {
    /// Reynolds number of the table (not in millions). `None` where the source gives none.
    pub reynolds: Option<f64>,
    pub alpha_rad: Vec<f64>,
    pub cl: Vec<f64>,
    pub cd: Vec<f64>,
    /// Pitching moment about the quarter chord; zeros where the source has none.
    pub cm: Vec<f64>,
}

impl PolarTable {
    /// Checks lengths, finiteness and strict ordering in alpha. `source_name` names the
    /// airfoil or file in errors.
    pub fn validate(&self, source_name: &str) -> Result<()> {
        let n = self.alpha_rad.len();
        for (what, len) in [
            ("cl", self.cl.len()),
            ("cd", self.cd.len()),
            ("cm", self.cm.len()),
        ] {
            if len != n {
                return Err(BemError::ShapeMismatch {
                    what: polar_len_name(what),
                    expected: n,
                    got: len,
                });
            }
        }
        if n < 2 {
            return Err(BemError::PolarTooShort {
                source_name: source_name.to_owned(),
                rows: n,
                min: 2,
            });
        }
        for i in 0..n {
            for (column, v) in [
                ("alpha", self.alpha_rad[i]),
                ("cl", self.cl[i]),
                ("cd", self.cd[i]),
                ("cm", self.cm[i]),
            ] {
                if !v.is_finite() {
                    return Err(BemError::PolarNonFinite {
                        source_name: source_name.to_owned(),
                        row: i + 1,
                        column,
                    });
                }
                if column != "alpha" && v.abs() > MAX_ABS_COEFFICIENT {
                    return Err(BemError::PolarOutOfRange {
                        source_name: source_name.to_owned(),
                        row: i + 1,
                        column,
                        value: v,
                        max: MAX_ABS_COEFFICIENT,
                    });
                }
            }
            if i > 0 && self.alpha_rad[i] <= self.alpha_rad[i - 1] {
                return Err(BemError::PolarUnsorted {
                    source_name: source_name.to_owned(),
                    row: i + 1,
                    prev_deg: self.alpha_rad[i - 1].to_degrees(),
                    next_deg: self.alpha_rad[i].to_degrees(),
                });
            }
        }
        if let Some(re) = self.reynolds {
            if !(re.is_finite() && re > 0.0 && re <= MAX_REYNOLDS) {
                return Err(BemError::OutOfRange {
                    name: "reynolds",
                    value: re,
                    expected: "0 < reynolds <= 1e10",
                });
            }
        }
        Ok(())
    }

    /// True when the table spans the full circle, -180..180 deg.
    pub fn is_full_circle(&self) -> bool {
        const TOL: f64 = 1e-6;
        self.alpha_rad.first().is_some_and(|&a| a <= -PI + TOL)
            && self.alpha_rad.last().is_some_and(|&a| a >= PI - TOL)
    }
}

fn polar_len_name(what: &str) -> &'static str {
    match what {
        "cl" => "polar cl column length vs alpha",
        "cd" => "polar cd column length vs alpha",
        _ => "polar cm column length vs alpha",
    }
}

/// How a polar is interpolated in alpha.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PolarFit {
    /// Piecewise linear through the table points.
    Linear,
    /// Interpolating cubic spline (FITPACK with s = 0: passes through every point).
    Cubic,
    /// FITPACK (Dierckx curfit) smoothing cubic over alpha in radians, with smoothing factors
    /// `s` (sum of squared residuals) per coefficient.
    Smoothing { s_cl: f64, s_cd: f64, s_cm: f64 },
}

impl PolarFit {
    /// The smoothing that CCBlade applies: its `RectBivariateSpline` (s = 0.01, 0.001, 0.0001 over
    /// a duplicated single-Re column) equals a 1-D `splrep` with half those factors.
    pub const CCBLADE: Self = Self::Smoothing {
        s_cl: 0.005,
        s_cd: 0.0005,
        s_cm: 0.00005,
    };

    /// The mode's name, as used by the Python API and file headers.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Linear => "linear",
            Self::Cubic => "cubic",
            Self::Smoothing { .. } => "smoothing",
        }
    }
}

impl Default for PolarFit {
    fn default() -> Self {
        Self::CCBLADE
    }
}

/// Viterna-Corrigan post-stall extrapolation settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Viterna {
    /// Drag coefficient at 90 deg. The default, 1.11 + 0.018 * 10 = 1.29, is the flat-plate
    /// estimate for a blade aspect ratio of 10 (Viterna & Corrigan 1982).
    pub cd_max: f64,
}

impl Default for Viterna {
    fn default() -> Self {
        Self {
            cd_max: 1.11 + 0.018 * 10.0,
        }
    }
}

/// Extends `table` to -180..180 deg with the Viterna method wherever it stops short. Full-circle
/// tables come back unchanged.
pub fn extrapolate_viterna(
    table: &PolarTable,
    viterna: Viterna,
    source_name: &str,
) -> Result<PolarTable> {
    if table.is_full_circle() {
        return Ok(table.clone());
    }
    let n = table.alpha_rad.len();
    let (a_lo, a_hi) = (table.alpha_rad[0], table.alpha_rad[n - 1]);
    let half = PI / 2.0;
    if !(a_hi > 0.0 && a_hi < half && a_lo < 0.0 && a_lo > -half) {
        return Err(BemError::PolarFit {
            source_name: source_name.to_owned(),
            quantity: "Viterna extrapolation",
            reason: format!(
                "a table that stops short of +-180 deg must span alpha = 0 and stay within +-90 deg, got {:.2}..{:.2} deg",
                a_lo.to_degrees(),
                a_hi.to_degrees()
            ),
        });
    }
    if !(viterna.cd_max > 0.0 && viterna.cd_max <= MAX_ABS_COEFFICIENT) {
        return Err(BemError::OutOfRange {
            name: "cd_max",
            value: viterna.cd_max,
            expected: "0 < cd_max <= 10",
        });
    }
    let hi = Stall::new(a_hi, table.cl[n - 1], table.cd[n - 1], viterna.cd_max);
    // The low side is the mirror image: a stall at -a_lo with lift -cl_lo.
    let lo = Stall::new(-a_lo, -table.cl[0], table.cd[0], viterna.cd_max);
    let step = 1.0_f64.to_radians();

    let mut out = PolarTable {
        reynolds: table.reynolds,
        alpha_rad: vec![],
        cl: vec![],
        cd: vec![],
        cm: vec![],
    };
    let mut push = |a: f64, cl: f64, cd: f64, cm: f64| {
        out.alpha_rad.push(a);
        out.cl.push(cl);
        out.cd.push(cd);
        out.cm.push(cm);
    };
    // -180 deg up to (not including) the table's first angle; extrapolated cm is 0.
    let n_lo = ((a_lo + PI) / step).ceil() as usize;
    for i in 0..n_lo {
        let a = -PI + (a_lo + PI) * i as f64 / n_lo as f64;
        let (cl, cd) = lo.mirrored(-a);
        push(a, -cl, cd, 0.0);
    }
    for i in 0..n {
        push(table.alpha_rad[i], table.cl[i], table.cd[i], table.cm[i]);
    }
    let n_hi = ((PI - a_hi) / step).ceil() as usize;
    for i in 1..=n_hi {
        let a = if i == n_hi {
            PI
        } else {
            a_hi + (PI - a_hi) * i as f64 / n_hi as f64
        };
        let (cl, cd) = hi.mirrored(a);
        push(a, cl, cd, 0.0);
    }
    // A stall angle close to +-90 deg makes Viterna's coefficients blow up.
    if let Some(v) = out
        .cl
        .iter()
        .chain(&out.cd)
        .find(|v| !(v.abs() <= MAX_ABS_COEFFICIENT))
    {
        return Err(BemError::PolarFit {
            source_name: source_name.to_owned(),
            quantity: "Viterna extrapolation",
            reason: format!(
                "it gives a coefficient of {}, beyond +-{MAX_ABS_COEFFICIENT}: end the table further from +-90 deg",
                Num(*v)
            ),
        });
    }
    Ok(out)
}

/// Viterna coefficients from a stall point `(alpha_s, cl_s, cd_s)` with `0 < alpha_s < 90 deg`.
struct Stall {
    alpha_s: f64,
    cl_s: f64,
    cd_s: f64,
    a1: f64,
    a2: f64,
    b1: f64,
    b2: f64,
}

impl Stall {
    fn new(alpha_s: f64, cl_s: f64, cd_s: f64, cd_max: f64) -> Self {
        let (s, c) = alpha_s.sin_cos();
        let b1 = cd_max;
        let a1 = b1 / 2.0;
        let b2 = (cd_s - cd_max * s * s) / c;
        let a2 = (cl_s - cd_max * s * c) * s / (c * c);
        Self {
            alpha_s,
            cl_s,
            cd_s,
            a1,
            a2,
            b1,
            b2,
        }
    }

    /// Viterna on `alpha_s..=90 deg`.
    fn viterna(&self, a: f64) -> (f64, f64) {
        let (s, c) = a.sin_cos();
        (
            self.a1 * (2.0 * a).sin() + self.a2 * c * c / s,
            self.b1 * s * s + self.b2 * c,
        )
    }

    /// The full positive half, `alpha_s..=180 deg`: Viterna up to 90 deg, its mirror scaled by
    /// 0.7 in lift beyond (the AirfoilPrep convention), and a linear return to zero lift over
    /// the last `alpha_s` before 180 deg.
    fn mirrored(&self, a: f64) -> (f64, f64) {
        let half = PI / 2.0;
        if a <= half {
            self.viterna(a.max(self.alpha_s))
        } else if a <= PI - self.alpha_s {
            let (cl, cd) = self.viterna(PI - a);
            (-0.7 * cl, cd)
        } else {
            let f = (PI - a) / self.alpha_s;
            (-0.7 * self.cl_s * f, self.cd_s)
        }
    }
}

/// One fitted table of an [`Airfoil`].
#[derive(Clone, Debug)]
struct FittedTable {
    ln_re: f64,
    lift_drag: PiecewisePoly<2>,
    moment: PiecewisePoly<1>,
}

/// A fitted airfoil: one or more tables over Reynolds number, each full-circle in alpha.
#[derive(Clone, Debug)]
pub struct Airfoil {
    name: String,
    fit: PolarFit,
    tables: Vec<FittedTable>,
    raw: Vec<PolarTable>,
}

impl Airfoil {
    /// Validates, extends (Viterna) and fits `tables`. Several tables must all carry distinct
    /// Reynolds numbers; they are interpolated linearly in ln(Re), clamped at the ends.
    pub fn new(
        name: &str,
        tables: Vec<PolarTable>,
        fit: PolarFit,
        viterna: Viterna,
    ) -> Result<Self> {
        if tables.is_empty() {
            return Err(BemError::PolarTooShort {
                source_name: name.to_owned(),
                rows: 0,
                min: 2,
            });
        }
        if let PolarFit::Smoothing { s_cl, s_cd, s_cm } = fit {
            for (n, v) in [("s_cl", s_cl), ("s_cd", s_cd), ("s_cm", s_cm)] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(BemError::OutOfRange {
                        name: n,
                        value: v,
                        expected: "finite and >= 0",
                    });
                }
            }
        }
        let mut raw = Vec::with_capacity(tables.len());
        for t in &tables {
            t.validate(name)?;
            raw.push(extrapolate_viterna(t, viterna, name)?);
        }
        if raw.len() > 1 {
            raw.sort_by(|a, b| {
                a.reynolds
                    .unwrap_or(f64::NAN)
                    .total_cmp(&b.reynolds.unwrap_or(f64::NAN))
            });
            for w in raw.windows(2) {
                match (w[0].reynolds, w[1].reynolds) {
                    (Some(a), Some(b)) if b > a => {}
                    _ => {
                        return Err(BemError::PolarFit {
                            source_name: name.to_owned(),
                            quantity: "Reynolds interpolation",
                            reason: "several tables need distinct Reynolds numbers".to_owned(),
                        })
                    }
                }
            }
        }
        let fitted = raw
            .iter()
            .map(|t| {
                let cl = fit_curve(&t.alpha_rad, &t.cl, fit, 0, name)?;
                let cd = fit_curve(&t.alpha_rad, &t.cd, fit, 1, name)?;
                let cm = fit_curve(&t.alpha_rad, &t.cm, fit, 2, name)?;
                Ok(FittedTable {
                    ln_re: t.reynolds.map_or(0.0, f64::ln),
                    lift_drag: PiecewisePoly::from_bsplines([&cl, &cd]),
                    moment: PiecewisePoly::from_bsplines([&cm]),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            name: name.to_owned(),
            fit,
            tables: fitted,
            raw,
        })
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn fit(&self) -> PolarFit {
        self.fit
    }

    /// The full-circle tables the fit was made from (after Viterna extrapolation).
    pub fn tables(&self) -> &[PolarTable] {
        &self.raw
    }

    /// Interpolation weights for Reynolds number `re`: (lower table, upper table, weight of upper).
    #[inline]
    pub fn reynolds_weights(&self, re: f64) -> (usize, usize, f64) {
        let n = self.tables.len();
        if n == 1 {
            return (0, 0, 0.0);
        }
        let x = re.max(1.0).ln();
        let i = self.tables.partition_point(|t| t.ln_re <= x);
        if i == 0 {
            (0, 0, 0.0)
        } else if i == n {
            (n - 1, n - 1, 0.0)
        } else {
            let (a, b) = (self.tables[i - 1].ln_re, self.tables[i].ln_re);
            (i - 1, i, (x - a) / (b - a))
        }
    }

    /// As [`reynolds_weights`](Self::reynolds_weights), computing the Reynolds number only
    /// where there is more than one table to choose from.
    #[inline]
    pub(crate) fn reynolds_weights_of(&self, re: impl FnOnce() -> f64) -> (usize, usize, f64) {
        if self.tables.len() == 1 {
            (0, 0, 0.0)
        } else {
            self.reynolds_weights(re())
        }
    }

    /// `[cl, cd, cm]` at `alpha_rad` (any angle; wrapped to -pi..pi) and Reynolds number `re`.
    #[inline]
    pub fn coefficients(&self, alpha_rad: f64, re: f64) -> [f64; 3] {
        let weights = self.reynolds_weights(re);
        let (cl, cd) = self.cl_cd(alpha_rad, weights);
        let a = wrap_pi(alpha_rad);
        let (i, j, w) = weights;
        let lo = self.tables[i].moment.eval(a)[0];
        let cm = if w == 0.0 {
            lo
        } else {
            lo + w * (self.tables[j].moment.eval(a)[0] - lo)
        };
        [cl, cd, cm]
    }

    /// `(cl, cd)` with precomputed Reynolds weights (the BEM hot path).
    #[inline]
    pub(crate) fn cl_cd(&self, alpha_rad: f64, weights: (usize, usize, f64)) -> (f64, f64) {
        let a = wrap_pi(alpha_rad);
        let (i, j, w) = weights;
        let lo = self.tables[i].lift_drag.eval(a);
        if w == 0.0 {
            return (lo[0], lo[1]);
        }
        let hi = self.tables[j].lift_drag.eval(a);
        (lo[0] + w * (hi[0] - lo[0]), lo[1] + w * (hi[1] - lo[1]))
    }
}

/// Wraps an angle into -pi..=pi.
#[inline]
pub fn wrap_pi(a: f64) -> f64 {
    if a.abs() <= PI {
        a
    } else {
        let two_pi = 2.0 * PI;
        a - two_pi * (a / two_pi).round()
    }
}

fn fit_curve(x: &[f64], y: &[f64], fit: PolarFit, which: usize, name: &str) -> Result<BSpline> {
    let quantity = ["cl", "cd", "cm"][which];
    // FITPACK cubics need more than k + 1 = 4 points; shorter tables are fitted linearly.
    if matches!(fit, PolarFit::Linear) || x.len() < 5 {
        return Ok(BSpline::linear(x, y));
    }
    let s = match fit {
        PolarFit::Smoothing { s_cl, s_cd, s_cm } => [s_cl, s_cd, s_cm][which],
        _ => 0.0,
    };
    let builder = splinefit::CubicSplineFit::new(x.to_vec(), y.to_vec());
    let fitted = if s > 0.0 {
        // splinefit takes the RMS residual; FITPACK's s is its square times the point count.
        builder.smoothing_spline((s / x.len() as f64).sqrt())
    } else {
        builder.interpolating_spline()
    };
    let curve = fitted.map_err(|e| BemError::PolarFit {
        source_name: name.to_owned(),
        quantity,
        reason: e.to_string(),
    })?;
    let spline = BSpline {
        t: curve.t,
        c: curve.c,
        k: 3,
    };
    if spline.c.iter().any(|v| !v.is_finite()) {
        return Err(BemError::PolarFit {
            source_name: name.to_owned(),
            quantity,
            reason: "non-finite coefficients".to_owned(),
        });
    }
    Ok(spline)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn short_table() -> PolarTable {
        let alpha_deg: Vec<f64> = (-10..=15).map(f64::from).collect();
        let cl: Vec<f64> = alpha_deg.iter().map(|a| 0.11 * a + 0.2).collect();
        let cd: Vec<f64> = alpha_deg.iter().map(|a| 0.008 + 0.0002 * a * a).collect();
        let n = cl.len();
        PolarTable {
            reynolds: None,
            alpha_rad: alpha_deg.iter().map(|a| a.to_radians()).collect(),
            cl,
            cd,
            cm: vec![0.0; n],
        }
    }

    #[test]
    fn viterna_extends_to_full_circle_continuously() {
        let t = short_table();
        let e = extrapolate_viterna(&t, Viterna::default(), "test").unwrap();
        assert!(e.is_full_circle());
        e.validate("test").unwrap();
        // cd at 90 deg is cd_max; drag stays positive everywhere.
        let i90 = e
            .alpha_rad
            .iter()
            .position(|&a| (a - PI / 2.0).abs() < 0.01)
            .unwrap();
        assert!((e.cd[i90] - Viterna::default().cd_max).abs() < 0.02);
        assert!(e.cd.iter().all(|&c| c > 0.0));
        // The first extrapolated point beyond the table continues its last value smoothly.
        let last = t.alpha_rad.len() - 1;
        let j = e
            .alpha_rad
            .iter()
            .position(|&a| a == t.alpha_rad[last])
            .unwrap();
        assert!((e.cl[j + 1] - e.cl[j]).abs() < 0.1);
        assert!((e.cd[j + 1] - e.cd[j]).abs() < 0.05);
    }

    #[test]
    fn fits_reproduce_table_points() {
        let t = short_table();
        for fit in [PolarFit::Linear, PolarFit::Cubic] {
            let af = Airfoil::new("t", vec![t.clone()], fit, Viterna::default()).unwrap();
            for i in 0..t.alpha_rad.len() {
                let [cl, cd, _] = af.coefficients(t.alpha_rad[i], 1e6);
                assert!((cl - t.cl[i]).abs() < 1e-9, "{fit:?} {i}");
                assert!((cd - t.cd[i]).abs() < 1e-9, "{fit:?} {i}");
            }
        }
    }

    #[test]
    fn unsorted_table_names_the_row() {
        let mut t = short_table();
        t.alpha_rad.swap(3, 4);
        let err = Airfoil::new("foil", vec![t], PolarFit::Linear, Viterna::default()).unwrap_err();
        assert!(
            matches!(err, BemError::PolarUnsorted { row: 5, .. }),
            "{err}"
        );
    }

    #[test]
    fn reynolds_interpolation_blends_tables() {
        let mut a = short_table();
        a.reynolds = Some(1e6);
        let mut b = a.clone();
        b.reynolds = Some(4e6);
        b.cl.iter_mut().for_each(|c| *c += 0.1);
        let af = Airfoil::new("re", vec![a, b], PolarFit::Linear, Viterna::default()).unwrap();
        let base = af.coefficients(0.0, 1e6)[0];
        assert!((af.coefficients(0.0, 2e6)[0] - base - 0.05).abs() < 1e-12);
        assert!((af.coefficients(0.0, 1e9)[0] - base - 0.1).abs() < 1e-12);
        assert!((af.coefficients(0.0, 1e3)[0] - base).abs() < 1e-12);
    }
}
