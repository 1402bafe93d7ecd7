//! Brent's bracketed root finder (Brent 1973), in the variant SciPy's `brentq` uses (the one
//! CCBlade calls), with one more way to stop: see the comment in the loop. Written out here because the BEM hot path calls it 17 times per
//! operating point and must not allocate or box closures.

/// Outcome of [`brentq`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Root {
    pub x: f64,
    pub converged: bool,
    pub evaluations: u32,
}

/// Finds a root of `f` in `[xa, xb]` given `fa = f(xa)` and `fb = f(xb)` of opposite sign.
/// Returns `None` when the values do not bracket a root.
pub fn brentq(
    mut f: impl FnMut(f64) -> f64,
    xa: f64,
    xb: f64,
    fa: f64,
    fb: f64,
    xtol: f64,
    rtol: f64,
    max_iter: u32,
) -> Option<Root> {
    let (mut xpre, mut xcur, mut fpre, mut fcur) = (xa, xb, fa, fb);
    if fpre * fcur > 0.0 || fpre.is_nan() || fcur.is_nan() {
        return None;
    }
    if fpre == 0.0 {
        return Some(Root {
            x: xpre,
            converged: true,
            evaluations: 0,
        });
    }
    if fcur == 0.0 {
        return Some(Root {
            x: xcur,
            converged: true,
            evaluations: 0,
        });
    }
    let (mut xblk, mut fblk, mut spre, mut scur) = (0.0, 0.0, 0.0, 0.0);
    for it in 0..max_iter {
        if fpre != 0.0 && fcur != 0.0 && (fpre.is_sign_negative() != fcur.is_sign_negative()) {
            xblk = xpre;
            fblk = fpre;
            spre = xcur - xpre;
            scur = spre;
        }
        if fblk.abs() < fcur.abs() {
            xpre = xcur;
            xcur = xblk;
            xblk = xpre;
            fpre = fcur;
            fcur = fblk;
            fblk = fpre;
        }
        let delta = f64::midpoint(xtol, rtol * xcur.abs());
        let sbis = (xblk - xcur) / 2.0;
        if fcur == 0.0 || sbis.abs() < delta {
            return Some(Root {
                x: xcur,
                converged: true,
                evaluations: it,
            });
        }
        if spre.abs() > delta && fcur.abs() < fpre.abs() {
            let stry = if xpre == xblk {
                -fcur * (xcur - xpre) / (fcur - fpre)
            } else {
                let dpre = (fpre - fcur) / (xpre - xcur);
                let dblk = (fblk - fcur) / (xblk - xcur);
                -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            };
            if 2.0 * stry.abs() < spre.abs().min(3.0 * sbis.abs() - delta) {
                // An accepted interpolation step below the tolerance means `xcur` is already
                // within it of the root: stop here rather than spend an evaluation closing the
                // bracket (SciPy's brentq steps by `delta` instead).
                if stry.abs() < delta {
                    return Some(Root {
                        x: xcur,
                        converged: true,
                        evaluations: it,
                    });
                }
                spre = scur;
                scur = stry;
            } else {
                spre = sbis;
                scur = sbis;
            }
        } else {
            spre = sbis;
            scur = sbis;
        }
        xpre = xcur;
        fpre = fcur;
        if scur.abs() > delta {
            xcur += scur;
        } else {
            xcur += if sbis > 0.0 { delta } else { -delta };
        }
        fcur = f(xcur);
    }
    Some(Root {
        x: xcur,
        converged: false,
        evaluations: max_iter,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_roots_of_smooth_functions() {
        let f = |x: f64| x * x * x - 2.0 * x - 5.0;
        let r = brentq(f, 2.0, 3.0, f(2.0), f(3.0), 1e-14, 4.0 * f64::EPSILON, 100).unwrap();
        assert!(r.converged);
        assert!((r.x - 2.094_551_481_542_326_5).abs() < 1e-12);
        let g = |x: f64| x.cos() - x;
        let r = brentq(g, 0.0, 1.0, g(0.0), g(1.0), 1e-14, 4.0 * f64::EPSILON, 100).unwrap();
        assert!((r.x - 0.739_085_133_215_160_6).abs() < 1e-12);
    }

    #[test]
    fn rejects_non_bracket() {
        let f = |x: f64| x * x + 1.0;
        assert!(brentq(f, -1.0, 1.0, f(-1.0), f(1.0), 1e-12, 1e-15, 50).is_none());
    }
}
