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
        start: Option<f64>,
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
            lambda_r: vy / vx,
            inv_lambda_r: vx / vy,
            use_cd: o.use_cd,
            wake_rotation: o.wake_rotation,
        };
        // The last evaluation is kept, so that the converged state needs no extra solve.
        let last = Cell::new((f64::NAN, Induction::default(), 0.0, 0.0));
        let residual = |phi: f64| {
            let (cl, cd) = airfoil.cl_cd(phi - s.theta, weights);
            let ind = s.induction(phi, (cl, cd));
            last.set((phi, ind, cl, cd));
            ind.fzero
        };

        let mut converged = true;
        let phi = if op.rotor_speed_rad_s == 0.0 {
            PI / 2.0
        } else {
            let root = Self::bracket_and_solve(&residual, s.lambda_r, start).ok_or(
                BemError::Convergence {
                    node: i,
                    r_m: sec.r_m,
                    reason: "no sign change of the residual in any of Ning's brackets",
                },
            )?;
            converged = root.converged;
            root.x
        };

        let (phi_last, ind_last, cl_last, cd_last) = last.get();
        // The last evaluation's sine and cosine are phi's: the same bits as computing them again.
        let (a, ap, loss, cl0, cd0, (sphi, cphi)) = if op.rotor_speed_rad_s == 0.0 {
            let (cl, cd) = airfoil.cl_cd(phi - s.theta, weights);
            (0.0, 0.0, 1.0, cl, cd, phi.sin_cos())
        } else if phi_last == phi {
            let i = ind_last;
            (i.a, i.ap, i.loss, cl_last, cd_last, (i.sphi, i.cphi))
        } else {
            let (cl, cd) = airfoil.cl_cd(phi - s.theta, weights);
            let i = s.induction(phi, (cl, cd));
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
            converged,
        })
    }

    /// Finds the inflow angle. The search starts at `start` (a previous solution) or else at
    /// the momentum guess `tan(phi) = (2/3) / lambda_r` (a = 1/3, no swirl), and walks towards
    /// the sign change inside Ning's first bracket `(eps, pi/2]` with growing steps; Brent then
    /// works on the small bracket found. Where that fails, CCBlade's full sequence of brackets is
    /// tried.
    fn bracket_and_solve(
        residual: &impl Fn(f64) -> f64,
        lambda_r: f64,
        start: Option<f64>,
    ) -> Option<Root> {
        let half = PI / 2.0;
        let from = match start {
            Some(phi) if phi > EPS && phi < half => Some((phi, (0.1 * phi).max(1e-4))),
            _ if lambda_r > 0.0 => {
                let guess = (2.0_f64 / 3.0).atan2(lambda_r).clamp(0.01, half - 0.01);
                Some((guess, 0.3 * guess))
            }
            _ => None,
        };
        if let Some(root) = from.and_then(|(x, h)| walk_to_root(residual, x, h)) {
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

const EPS: f64 = 1e-6;
const XTOL: f64 = 2e-12;
const RTOL: f64 = 4.0 * f64::EPSILON;
const MAX_ITER: u32 = 100;

/// From `x` with residual rising through the root (Ning's first bracket), steps towards the sign
/// change, quadrupling the step each time, and hands the bracket to Brent. `None` when the
/// walk reaches the edge of `(eps, pi/2]` without a sign change.
fn walk_to_root(residual: &impl Fn(f64) -> f64, x: f64, step: f64) -> Option<Root> {
    let half = PI / 2.0;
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
        let x1 = if up {
            (x0 + h).min(half)
        } else {
            (x0 - h).max(EPS)
        };
        let f1 = residual(x1);
        if f1 == 0.0 {
            return Some(Root {
                x: x1,
                converged: true,
                evaluations: 1,
            });
        }
        if up && f1 > 0.0 {
            return brentq(residual, x0, x1, f0, f1, XTOL, RTOL, MAX_ITER);
        }
        if !up && f1 < 0.0 {
            return brentq(residual, x1, x0, f1, f0, XTOL, RTOL, MAX_ITER);
        }
        if x1 == half || x1 == EPS || f1.is_nan() {
            return None;
        }
        (x0, f0, h) = (x1, f1, 4.0 * h);
    }
}

/// Per-node constants of the BEM residual.
struct Strip {
    sigma_p: f64,
    tip_factor: Option<f64>,
    hub_factor: Option<f64>,
    theta: f64,
    lambda_r: f64,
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
    fn induction(&self, phi: f64, (cl, cd): (f64, f64)) -> Induction {
        let (sphi, cphi) = phi.sin_cos();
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
}
