//! Ning's guaranteed-convergence solve of one blade node (CCBlade's residual and induction
//! factors, with Buhl's high-induction correction): the root search for the inflow angle and
//! the node's state and loads at it.

use std::cell::Cell;
use std::f64::consts::PI;

use crate::error::{BemError, Result};
use crate::roots::{brentq, Root};
use crate::rotor::{NodeState, OperatingPoint, Rotor, Section};

impl Rotor {
    pub(crate) fn solve_node(
        &self,
        i: usize,
        sec: &Section,
        vx: f64,
        vy: f64,
        op: &OperatingPoint,
        start: Start,
    ) -> Result<NodeState> {
        let airfoil = &self.airfoils()[sec.airfoil];
        let o = self.options();
        let rho_c_mu = o.air_density_kg_m3 * sec.chord_m / o.dynamic_viscosity_pa_s;
        // CCBlade (iterRe = 1) evaluates the polar at the Reynolds number of the undisturbed inflow.
        let weights = airfoil.reynolds_weights_of(|| rho_c_mu * vx.hypot(vy));
        let b = self.n_blades() as f64;
        let s = Strip {
            sigma_p: b / 2.0 / PI * sec.chord_m / sec.r_m,
            tip_factor: if o.tip_loss {
                Some(b / 2.0 * (self.tip_radius_m() - sec.r_m) / sec.r_m)
            } else {
                None
            },
            hub_factor: if o.hub_loss {
                Some(b / 2.0 * (sec.r_m - self.hub_radius_m()) / self.hub_radius_m())
            } else {
                None
            },
            theta: sec.twist_rad + op.pitch_rad,
            inv_lambda_r: vx / vy,
            use_cd: o.use_cd,
            wake_rotation: o.wake_rotation,
        };
        // The last two evaluations are kept, so that the converged state needs no extra solve
        // (Brent's root is one of them) and their secant gives the residual's slope there.
        // Two slots, written in turn; `next` is the one the next evaluation overwrites.
        let none: Eval = (f64::NAN, Induction::default(), 0.0, 0.0);
        let evals = [Cell::new(none), Cell::new(none)];
        let next = Cell::new(0_usize);
        // From a previous step's root the search moves by small steps, so each evaluation's
        // sine and cosine come from the last one's by the angle-addition formulas (a few ulps
        // from libm's, far inside the solver's tolerance); elsewhere from libm.
        let near = matches!(start, Start::Previous(_));
        let last_angle = Cell::new((f64::NAN, 0.0, 0.0));
        let residual = |phi: f64| {
            let (cl, cd) = airfoil.cl_cd(phi - s.theta, weights);
            let sin_cos = if near {
                sin_cos_near(phi, last_angle.get())
            } else {
                phi.sin_cos()
            };
            let ind = s.induction(phi, sin_cos, (cl, cd));
            last_angle.set((phi, ind.sphi, ind.cphi));
            let k = next.get();
            evals[k].set((phi, ind, cl, cd));
            next.set(k ^ 1);
            ind.fzero
        };
        let last = || evals[next.get() ^ 1].get();

        let mut converged = true;
        let phi = if op.rotor_speed_rad_s == 0.0 {
            PI / 2.0
        } else {
            let slope = || s.slope_estimate(&last().1);
            let root = Self::bracket_and_solve(&residual, &slope, (vx, vy), start).ok_or(
                BemError::Convergence {
                    node: i,
                    r_m: sec.r_m,
                    reason: "no sign change of the residual in any of Ning's brackets",
                },
            )?;
            converged = root.converged;
            root.x
        };

        let (last, prev) = (last(), evals[next.get()].get());
        let residual_slope = secant_slope(last, prev);
        // An evaluation's sine and cosine are phi's: the same bits as computing them again.
        let (a, ap, loss, cl0, cd0, (sphi, cphi)) = if op.rotor_speed_rad_s == 0.0 {
            let (cl, cd) = airfoil.cl_cd(phi - s.theta, weights);
            (0.0, 0.0, 1.0, cl, cd, phi.sin_cos())
        } else if let Some((_, i, cl, cd)) = [last, prev].into_iter().find(|e| e.0 == phi) {
            (i.a, i.ap, i.loss, cl, cd, (i.sphi, i.cphi))
        } else {
            let (cl, cd) = airfoil.cl_cd(phi - s.theta, weights);
            let i = s.induction(phi, phi.sin_cos(), (cl, cd));
            (i.a, i.ap, i.loss, cl, cd, (i.sphi, i.cphi))
        };
        let w = if a.abs() > 10.0 {
            vy * (1.0 + ap) / cphi
        } else if ap.abs() > 10.0 {
            vx * (1.0 - a) / sphi
        } else {
            (vx * (1.0 - a)).hypot(vy * (1.0 + ap))
        };
        let re = rho_c_mu * w;
        // Loads use the polar at the induced Reynolds number, and always include drag.
        let final_weights = airfoil.reynolds_weights(re);
        let (cl, cd) = if final_weights == weights {
            (cl0, cd0)
        } else {
            airfoil.cl_cd(phi - s.theta, final_weights)
        };
        let q_c = 0.5 * o.air_density_kg_m3 * w * w * sec.chord_m;
        Ok(NodeState {
            phi_rad: phi,
            alpha_rad: phi - s.theta,
            a,
            ap,
            cl,
            cd,
            w_m_s: w,
            reynolds: re,
            np_n_m: (cl * cphi + cd * sphi) * q_c,
            tp_n_m: (cl * sphi - cd * cphi) * q_c,
            loss_factor: loss,
            residual_slope_per_rad: residual_slope,
            converged,
        })
    }

    /// Finds the inflow angle. The search starts at the start's angle, or else (cold, or a start
    /// outside `(eps, pi/2)`) at the momentum guess `tan(phi) = (2/3) / lambda_r` (a = 1/3, no
    /// swirl), inside Ning's first bracket `(eps, pi/2]`: from a neighbouring sector's root or
    /// the guess it walks towards the sign change with growing steps ([`walk_to_root`]); from
    /// the same node's root a time step before it takes secant steps ([`track_root`]). Brent
    /// then works on the small bracket found. Where that fails, CCBlade's full sequence of
    /// brackets is tried. `slope` reads the residual's slope estimate at the last evaluation.
    fn bracket_and_solve(
        residual: &impl Fn(f64) -> f64,
        slope: &impl Fn() -> f64,
        (vx, vy): (f64, f64),
        start: Start,
    ) -> Option<Root> {
        let lambda_r = vy / vx;
        let half = PI / 2.0;
        let found = match start {
            Start::Previous(then) if then.phi_rad > EPS && then.phi_rad < half => {
                // The previous root satisfies tan(phi) = vx (1 - a) / (vy (1 + a')) at the
                // previous inflow; at the new inflow with the same induction, this moves it.
                let moved = (vx * (1.0 - then.a)).atan2(vy * (1.0 + then.ap));
                let phi = if moved > EPS && moved < half {
                    moved
                } else {
                    then.phi_rad
                };
                let f0 = residual(phi);
                // The slope at the previous step's root, where it has one; else the estimate
                // at this evaluation.
                let slope_then = then.residual_slope_per_rad;
                let slope = if slope_then > 0.0 {
                    slope_then
                } else {
                    slope()
                };
                track_root(residual, phi, f0, slope)
            }
            Start::Neighbour(phi) if phi > EPS && phi < half => {
                walk_to_root(residual, phi, (0.1 * phi).max(1e-4))
            }
            _ if lambda_r > 0.0 => {
                let guess = (2.0_f64 / 3.0).atan2(lambda_r).clamp(0.01, half - 0.01);
                walk_to_root(residual, guess, 0.3 * guess)
            }
            _ => None,
        };
        if let Some(root) = found {
            return Some(root);
        }
        // Ning (2014): the residual has a root in one of three brackets; CCBlade takes the
        // brake region only with f(-pi/4) < 0 < f(-eps).
        let candidates = [(EPS, half), (-PI / 4.0, -EPS), (half, PI - EPS)];
        for (k, &(lo, hi)) in candidates.iter().enumerate() {
            let (flo, fhi) = (residual(lo), residual(hi));
            let ok = if k == 1 {
                flo < 0.0 && fhi > 0.0
            } else {
                flo * fhi <= 0.0
            };
            if ok {
                if let Some(root) = brentq(residual, lo, hi, flo, fhi, XTOL, RTOL, MAX_ITER) {
                    return Some(root);
                }
            }
        }
        None
    }
}

/// Where a node's root search starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Start {
    /// No previous solution: the momentum guess.
    Cold,
    /// The root at a neighbouring azimuth sector, rad.
    Neighbour(f64),
    /// The same node's state a time step before.
    Previous(NodeState),
}

const EPS: f64 = 1e-6;
const XTOL: f64 = 2e-12;
const RTOL: f64 = 4.0 * f64::EPSILON;
const MAX_ITER: u32 = 100;

/// From `x` with residual rising through the root (Ning's first bracket), steps towards the sign
/// change, quadrupling the step each time, and hands the bracket to Brent. `None` when the
/// walk reaches the edge of `(eps, pi/2]` without a sign change.
fn walk_to_root(residual: &impl Fn(f64) -> f64, x: f64, step: f64) -> Option<Root> {
    let (mut x0, mut f0, mut h) = (x, residual(x), step);
    if f0 == 0.0 {
        return Some(Root {
            x: x0,
            converged: true,
            evaluations: 1,
        });
    }
    let up = f0 < 0.0;
    loop {
        let (x1, f1) = match step_towards_root(residual, x0, f0, h, up) {
            Step::Done(root) => return root,
            Step::Short(x1, f1) => (x1, f1),
        };
        (x0, f0, h) = (x1, f1, 4.0 * h);
    }
}

/// What one step of a walk towards the sign change found.
enum Step {
    /// The search is over: Brent's root on the bracket found, an exact zero, or `None` at the
    /// edge of `(eps, pi/2]` (or a NaN) without a sign change.
    Done(Option<Root>),
    /// Still short of the sign change, at `(x, residual(x))`.
    Short(f64, f64),
}

/// One step of `h` from `(xa, fa)` towards the sign change (up where the residual is negative),
/// clipped to `(eps, pi/2]`: Brent on the bracket where the sign changes.
fn step_towards_root(residual: &impl Fn(f64) -> f64, xa: f64, fa: f64, h: f64, up: bool) -> Step {
    let half = PI / 2.0;
    let xb = if up {
        (xa + h).min(half)
    } else {
        (xa - h).max(EPS)
    };
    let fb = residual(xb);
    if fb == 0.0 {
        return Step::Done(Some(Root {
            x: xb,
            converged: true,
            evaluations: 1,
        }));
    }
    if up && fb > 0.0 {
        return Step::Done(brentq(residual, xa, xb, fa, fb, XTOL, RTOL, MAX_ITER));
    }
    if !up && fb < 0.0 {
        return Step::Done(brentq(residual, xb, xa, fb, fa, XTOL, RTOL, MAX_ITER));
    }
    if xb == half || xb == EPS || fb.is_nan() {
        return Step::Done(None);
    }
    Step::Short(xb, fb)
}

/// The most steps [`track_root`] takes before giving up on a sign change. Its steps grow at
/// least fourfold once the secant stops helping, so they reach the edge of `(eps, pi/2]` well
/// before this.
const MAX_TRACK_STEPS: u32 = 60;

/// From `x0` (the same node's root a time step before, inside Ning's first bracket, where the
/// residual rises through the root) with `f0 = residual(x0)` and `slope` an estimate of the
/// residual's derivative there: a first step of `|f0| / slope` towards the sign change (at
/// most `0.1 x0`, the walk's first step), then secant steps through the last two points, each
/// at most four times the step before (four times it where the secant points the wrong way),
/// and never shorter than `XTOL`, so that the search ends on a bracket, which Brent closes.
/// Between time steps the root moves little, so the first steps land close to it and Brent's
/// bracket is small. `None` when the steps reach the edge of `(eps, pi/2]` without a sign
/// change (the caller then tries Ning's brackets).
fn track_root(residual: &impl Fn(f64) -> f64, x0: f64, f0: f64, slope: f64) -> Option<Root> {
    if f0 == 0.0 {
        return Some(Root {
            x: x0,
            converged: true,
            evaluations: 1,
        });
    }
    if f0.is_nan() {
        return None;
    }
    let up = f0 < 0.0;
    let first = (0.1 * x0).max(1e-4);
    let mut h = if slope > 0.0 && slope.is_finite() {
        (f0.abs() / slope).clamp(XTOL, first)
    } else {
        first
    };
    let (mut xa, mut fa) = (x0, f0);
    for _ in 0..MAX_TRACK_STEPS {
        let (xb, fb) = match step_towards_root(residual, xa, fa, h, up) {
            Step::Done(root) => return root,
            Step::Short(xb, fb) => (xb, fb),
        };
        // Still short of the sign change: the secant through the last two points, if it points
        // on, else a fourfold step.
        let secant = (fb * (xb - xa) / (fa - fb)).abs();
        let on = if up { fb > fa } else { fb < fa };
        h = if on && secant.is_finite() {
            secant.clamp(XTOL, 4.0 * h)
        } else {
            4.0 * h
        };
        (xa, fa) = (xb, fb);
    }
    None
}

/// The residual's slope at a root from the search's last two evaluations (they bracket it or
/// lie within a step of it), 1/rad; 0 where there is none.
fn secant_slope((x1, e1, ..): Eval, (x0, e0, ..): Eval) -> f64 {
    let slope = (e1.fzero - e0.fzero) / (x1 - x0);
    if slope.is_finite() {
        slope
    } else {
        0.0
    }
}

/// One residual evaluation: phi, its induction, cl and cd.
type Eval = (f64, Induction, f64, f64);

/// Taylor coefficients of `sin h / h - 1` and `cos h - 1` in powers of `h^2`: `(-1)^n / (2n+1)!`
/// and `(-1)^n / (2n)!`.
const SIN_H: [f64; 4] = [-1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362_880.0];
const COS_H: [f64; 4] = [-1.0 / 2.0, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40_320.0];

/// `sin(phi)` and `cos(phi)` from `(x, sin x, cos x)` with `|phi - x| < 0.01`: `sin(x + h)` and
/// `cos(x + h)` by the angle-addition formulas, with `sin h` and `cos h - 1` by their Taylor
/// series to `h^9` and `h^8` (the next terms are below 1e-22 relative); libm's `sin_cos`
/// further away, or without a previous angle (NaN).
#[inline]
fn sin_cos_near(phi: f64, (x, s, c): (f64, f64, f64)) -> (f64, f64) {
    let h = phi - x;
    if !(h.abs() < 0.01) {
        return phi.sin_cos();
    }
    // Horner in h^2, with the coefficients folded at compile time (no divisions at run time).
    let h2 = h * h;
    let sh = h + h * h2 * (SIN_H[0] + h2 * (SIN_H[1] + h2 * (SIN_H[2] + h2 * SIN_H[3])));
    let cm1 = h2 * (COS_H[0] + h2 * (COS_H[1] + h2 * (COS_H[2] + h2 * COS_H[3])));
    (s + (s * cm1 + c * sh), c + (c * cm1 - s * sh))
}

/// Per-node constants of the BEM residual.
struct Strip {
    sigma_p: f64,
    tip_factor: Option<f64>,
    hub_factor: Option<f64>,
    theta: f64,
    inv_lambda_r: f64,
    use_cd: bool,
    wake_rotation: bool,
}

#[derive(Clone, Copy, Debug, Default)]
struct Induction {
    fzero: f64,
    a: f64,
    ap: f64,
    loss: f64,
    /// `sin(phi)` and `cos(phi)`.
    sphi: f64,
    cphi: f64,
}

impl Strip {
    /// Ning's residual and induction factors at inflow angle `phi` (CCBlade's `inductionFactors`,
    /// with Buhl's high-induction correction).
    #[inline]
    fn induction(&self, phi: f64, (sphi, cphi): (f64, f64), (cl, cd): (f64, f64)) -> Induction {
        let (inv_s, inv_c) = (1.0 / sphi, 1.0 / cphi);
        let (cn, ct) = if self.use_cd {
            (cl * cphi + cd * sphi, cl * sphi - cd * cphi)
        } else {
            (cl * cphi, cl * sphi)
        };
        let inv_abs_s = inv_s.abs();
        let prandtl = |f: f64| {
            let x = f * inv_abs_s;
            // Past x = 40, exp(-x) < 5e-18 and the factor rounds to exactly 1.0.
            if x > 40.0 {
                1.0
            } else {
                2.0 / PI * (-x).exp().acos()
            }
        };
        let f_tip = self.tip_factor.map_or(1.0, prandtl);
        let f_hub = self.hub_factor.map_or(1.0, prandtl);
        let f = f_tip * f_hub;
        let q = 0.25 * self.sigma_p / f * inv_s;
        let k = q * cn * inv_s;
        let mut kp = q * ct * inv_c;
        let a = if phi > 0.0 {
            if k <= 2.0 / 3.0 {
                k / (1.0 + k)
            } else {
                // Buhl's empirical high-induction correction.
                let g1 = 2.0 * f * k - (10.0 / 9.0 - f);
                let g2 = 2.0 * f * k - f * (4.0 / 3.0 - f);
                let g3 = 2.0 * f * k - (25.0 / 9.0 - 2.0 * f);
                if g3.abs() < 1e-6 {
                    1.0 - 0.5 / g2.sqrt()
                } else {
                    (g1 - g2.sqrt()) / g3
                }
            }
        } else if k > 1.0 {
            k / (k - 1.0)
        } else {
            0.0
        };
        let mut ap = kp / (1.0 - kp);
        if !self.wake_rotation {
            ap = 0.0;
            kp = 0.0;
        }
        let fzero = if phi > 0.0 {
            sphi / (1.0 - a) - cphi * self.inv_lambda_r * (1.0 - kp)
        } else {
            sphi * (1.0 - k) - cphi * self.inv_lambda_r * (1.0 - kp)
        };
        Induction {
            fzero,
            a,
            ap,
            loss: f,
            sphi,
            cphi,
        }
    }

    /// An estimate of the residual's derivative in phi at an evaluation in Ning's first
    /// bracket, with `a` and `kp` held (`1 - kp = 1 / (1 + a')`): a first step's size where
    /// no slope from a previous solution is at hand.
    fn slope_estimate(&self, i: &Induction) -> f64 {
        i.cphi / (1.0 - i.a) + i.sphi * self.inv_lambda_r / (1.0 + i.ap)
    }
}
