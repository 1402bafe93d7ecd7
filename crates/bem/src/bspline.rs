//! B-spline curves (knots + coefficients) and their conversion to fast piecewise polynomials.
//!
//! Every polar fit mode (linear, interpolating cubic, FITPACK smoothing) ends up as a
//! [`BSpline`]; [`PiecewisePoly`] then re-expresses one or more of them on a shared set of
//! breakpoints so that the hot path is one interval lookup and a few Horner steps.

/// A clamped B-spline of degree `k`: `t.len() == c.len() + k + 1`.
#[derive(Clone, Debug, PartialEq)]
pub struct BSpline {
    pub t: Vec<f64>,
    pub c: Vec<f64>,
    pub k: usize,
}

impl BSpline {
    /// Linear interpolant through `(x, y)`; `x` strictly increasing, `len >= 2`.
    pub fn linear(x: &[f64], y: &[f64]) -> Self {
        let mut t = Vec::with_capacity(x.len() + 2);
        t.push(x[0]);
        t.extend_from_slice(x);
        t.push(x[x.len() - 1]);
        Self {
            t,
            c: y.to_vec(),
            k: 1,
        }
    }

    /// First and last point of the support.
    pub fn support(&self) -> (f64, f64) {
        (self.t[self.k], self.t[self.t.len() - self.k - 1])
    }

    /// Value at `x` (de Boor), clamped to the end intervals outside the support.
    pub fn eval(&self, x: f64) -> f64 {
        let k = self.k;
        if k == 0 {
            return self.c[self.span(x)];
        }
        let l = self.span(x);
        let mut d = [0.0_f64; 6];
        for (j, dj) in d.iter_mut().enumerate().take(k + 1) {
            *dj = self.c[l + j - k];
        }
        for r in 1..=k {
            for j in (r..=k).rev() {
                let i = l + j - k;
                let denom = self.t[i + k + 1 - r] - self.t[i];
                let a = if denom > 0.0 {
                    (x - self.t[i]) / denom
                } else {
                    0.0
                };
                d[j] = (1.0 - a) * d[j - 1] + a * d[j];
            }
        }
        d[k]
    }

    /// The derivative spline (degree `k - 1`); a constant zero for `k == 0`.
    #[must_use]
    pub fn derivative(&self) -> Self {
        let k = self.k;
        if k == 0 {
            return Self {
                t: self.t.clone(),
                c: vec![0.0; self.c.len()],
                k: 0,
            };
        }
        let n = self.c.len();
        let c = (0..n - 1)
            .map(|i| {
                let dt = self.t[i + k + 1] - self.t[i + 1];
                if dt > 0.0 {
                    k as f64 * (self.c[i + 1] - self.c[i]) / dt
                } else {
                    0.0
                }
            })
            .collect();
        Self {
            t: self.t[1..self.t.len() - 1].to_vec(),
            c,
            k: k - 1,
        }
    }

    /// Distinct knots inside the support (the polynomial pieces' ends).
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut b: Vec<f64> = self.t[self.k..self.t.len() - self.k].to_vec();
        b.dedup();
        b
    }

    /// Index `l` with `t[l] <= x < t[l+1]` and `k <= l < n` (n = number of coefficients).
    fn span(&self, x: f64) -> usize {
        let n = self.c.len();
        let lo = self.k;
        let hi = n - 1;
        // partition_point over the interior knots t[lo+1..=hi]
        let idx = self.t[lo + 1..=hi].partition_point(|&tk| tk <= x);
        lo + idx
    }
}

/// Several curves as piecewise cubics on one set of breakpoints, each piece expanded about its
/// midpoint. Lookup uses a uniform bucket table, so evaluation costs no search.
#[derive(Clone, Debug)]
pub struct PiecewisePoly<const C: usize> {
    breaks: Vec<f64>,
    mids: Vec<f64>,
    coefs: Vec<[[f64; 4]; C]>,
    lo: f64,
    inv_bucket: f64,
    bucket_first: Vec<u32>,
}

const BUCKETS: usize = 1024;

impl<const C: usize> PiecewisePoly<C> {
    /// Builds the union of the curves' breakpoints and Taylor-expands every curve on each piece.
    /// Curves of degree above 3 are not supported (nothing here produces them).
    pub fn from_bsplines(curves: [&BSpline; C]) -> Self {
        let mut breaks: Vec<f64> = curves.iter().flat_map(|s| s.breakpoints()).collect();
        breaks.sort_by(f64::total_cmp);
        breaks.dedup_by(|a, b| (*a - *b).abs() <= 1e-14 * (1.0 + b.abs()));
        let derivs: Vec<[BSpline; 4]> = curves
            .iter()
            .map(|s| {
                let d1 = s.derivative();
                let d2 = d1.derivative();
                let d3 = d2.derivative();
                [(*s).clone(), d1, d2, d3]
            })
            .collect();
        let mut mids = Vec::with_capacity(breaks.len() - 1);
        let mut coefs = Vec::with_capacity(breaks.len() - 1);
        for w in breaks.windows(2) {
            let m = 0.5 * (w[0] + w[1]);
            mids.push(m);
            let mut piece = [[0.0; 4]; C];
            for (p, d) in piece.iter_mut().zip(&derivs) {
                *p = [
                    d[0].eval(m),
                    d[1].eval(m),
                    d[2].eval(m) / 2.0,
                    d[3].eval(m) / 6.0,
                ];
            }
            coefs.push(piece);
        }
        let lo = breaks[0];
        let hi = breaks[breaks.len() - 1];
        let inv_bucket = BUCKETS as f64 / (hi - lo);
        let bucket_first = (0..BUCKETS)
            .map(|b| {
                let x = lo + b as f64 / inv_bucket;
                let i = breaks.partition_point(|&v| v <= x).saturating_sub(1);
                i.min(mids.len() - 1) as u32
            })
            .collect();
        Self {
            breaks,
            mids,
            coefs,
            lo,
            inv_bucket,
            bucket_first,
        }
    }

    /// Index of the piece containing `x` (end pieces extend outwards).
    #[inline]
    fn piece(&self, x: f64) -> usize {
        let last = self.mids.len() - 1;
        let b = (x - self.lo) * self.inv_bucket;
        if !(b >= 0.0) {
            return 0;
        }
        let b = (b as usize).min(BUCKETS - 1);
        let mut i = self.bucket_first[b] as usize;
        while i < last && x >= self.breaks[i + 1] {
            i += 1;
        }
        i
    }

    /// All `C` curves at `x`.
    #[inline]
    pub fn eval(&self, x: f64) -> [f64; C] {
        let i = self.piece(x);
        let h = x - self.mids[i];
        let p = &self.coefs[i];
        let mut out = [0.0; C];
        for (o, c) in out.iter_mut().zip(p) {
            *o = c[0] + h * (c[1] + h * (c[2] + h * c[3]));
        }
        out
    }

    /// Breakpoints shared by all curves.
    pub fn breaks(&self) -> &[f64] {
        &self.breaks
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_bspline_interpolates() {
        let x = [0.0, 1.0, 3.0];
        let y = [1.0, 3.0, -1.0];
        let s = BSpline::linear(&x, &y);
        assert!((s.eval(0.5) - 2.0).abs() < 1e-14);
        assert!((s.eval(2.0) - 1.0).abs() < 1e-14);
        assert!((s.eval(3.0) + 1.0).abs() < 1e-14);
        let p = PiecewisePoly::from_bsplines([&s]);
        for xi in [0.0, 0.25, 1.0, 1.7, 2.9, 3.0] {
            assert!((p.eval(xi)[0] - s.eval(xi)).abs() < 1e-13, "{xi}");
        }
    }

    #[test]
    fn cubic_bspline_reproduces_polynomial() {
        // Clamped cubic with interior knots reproduces any cubic exactly; check the PP form of
        // a spline whose coefficients come from a least-squares-free construction: x^3 on [0, 2].
        // Greville abscissae of knots [0,0,0,0,1,2,2,2,2] and blossom coefficients of x^3.
        let t = vec![0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 2.0, 2.0, 2.0];
        // Blossom of x^3: f(a,b,c) = a*b*c on consecutive knot triples t[i+1..i+4].
        let c: Vec<f64> = (0..5).map(|i| t[i + 1] * t[i + 2] * t[i + 3]).collect();
        let s = BSpline { t, c, k: 3 };
        let p = PiecewisePoly::from_bsplines([&s, &s.derivative()]);
        for xi in [0.0, 0.3, 1.0, 1.5, 2.0] {
            let [v, d] = p.eval(xi);
            assert!((v - xi * xi * xi).abs() < 1e-12, "{xi}: {v}");
            assert!((d - 3.0 * xi * xi).abs() < 1e-12, "{xi}: {d}");
        }
    }
}
