//! Rotor geometry, solver options and the BEM solution of a whole rotor.
//!
//! Frames and signs:
//! - Blade coordinates follow CCBlade: `Vx` is the inflow normal to the rotor plane (positive
//!   downwind), `Vy` the in-plane inflow seen by the moving blade (positive against the motion).
//! - Azimuth is 0 with the reference blade pointing up and grows in the direction of rotation.
//! - The hub frame is fixed to the (tilted, yawed) shaft but does not rotate with the rotor:
//!   x along the shaft, downwind; z up at azimuth 0; y = z x x. The rotor spins positively
//!   about +x, so the blade span direction is `R_x(azimuth) * z` and its direction of motion
//!   `R_x(azimuth) * (-y)`.
//! - Normal loads `Np` push downwind; tangential loads `Tp` drive the rotor (positive torque).

use std::cell::Cell;
use std::f64::consts::PI;

use nalgebra::{Rotation3, Vector3};

use crate::airfoil::Airfoil;
use crate::error::{finite, BemError, Result};
use crate::roots::{brentq, Root};

/// One blade station (an element centre, as CCBlade and AeroDyn 13 use them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// Distance from the rotor axis along the (un-coned) blade, m.
    pub r_m: f64,
    pub chord_m: f64,
    /// Structural twist, positive towards feather, rad.
    pub twist_rad: f64,
    /// Index into the rotor's airfoil list.
    pub airfoil: usize,
}

/// Solver options, named after CCBlade's (AeroDyn's in parentheses where they differ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BemOptions {
    /// Prandtl tip loss (`TipLoss`).
    pub tip_loss: bool,
    /// Prandtl hub loss (`HubLoss`).
    pub hub_loss: bool,
    /// Tangential induction (`TanInd`).
    pub wake_rotation: bool,
    /// Drag in the induction equations (`usecd`; AeroDyn's `AIDrag`/`TIDrag`).
    pub use_cd: bool,
    /// Precone, positive tilting the blades upwind (CCBlade's sign), rad.
    pub precone_rad: f64,
    /// Shaft tilt, rad.
    pub tilt_rad: f64,
    /// Yaw misalignment, rad.
    pub yaw_rad: f64,
    /// Power-law shear exponent of the inflow about the hub height.
    pub shear_exp: f64,
    pub hub_height_m: f64,
    /// Azimuthal sectors to average over; `None` picks 1 for an axisymmetric case and 8 (CCBlade's
    /// default) otherwise. An explicit value is always used as given.
    pub n_sectors: Option<usize>,
    pub air_density_kg_m3: f64,
    pub dynamic_viscosity_pa_s: f64,
}

impl Default for BemOptions {
    fn default() -> Self {
        Self {
            tip_loss: true,
            hub_loss: true,
            wake_rotation: true,
            use_cd: true,
            precone_rad: 0.0,
            tilt_rad: 0.0,
            yaw_rad: 0.0,
            shear_exp: 0.0,
            hub_height_m: 90.0,
            n_sectors: None,
            air_density_kg_m3: 1.225,
            dynamic_viscosity_pa_s: 1.81206e-5,
        }
    }
}

impl BemOptions {
    /// True when nothing varies with azimuth (no tilt, yaw or shear).
    pub fn is_axisymmetric(&self) -> bool {
        self.tilt_rad == 0.0 && self.yaw_rad == 0.0 && self.shear_exp == 0.0
    }

    /// The sector count actually used.
    pub fn sectors(&self) -> usize {
        self.n_sectors
            .unwrap_or(if self.is_axisymmetric() { 1 } else { 8 })
    }

    fn validate(&self, tip_radius_m: f64) -> Result<()> {
        let quarter = PI / 2.0;
        for (name, v) in [
            ("precone", self.precone_rad),
            ("tilt", self.tilt_rad),
            ("yaw", self.yaw_rad),
        ] {
            finite(name, v)?;
            if v.abs() >= quarter {
                return Err(BemError::OutOfRange {
                    name,
                    value: v.to_degrees(),
                    expected: "strictly between -90 and 90 deg",
                });
            }
        }
        finite("shear_exp", self.shear_exp)?;
        finite("hub_height", self.hub_height_m)?;
        if self.shear_exp != 0.0 && self.hub_height_m <= tip_radius_m {
            return Err(BemError::OutOfRange {
                name: "hub_height",
                value: self.hub_height_m,
                expected: "above the tip radius when shear is on (the lowest blade tip must stay above ground)",
            });
        }
        if self.n_sectors == Some(0) {
            return Err(BemError::OutOfRange {
                name: "n_sectors",
                value: 0.0,
                expected: ">= 1",
            });
        }
        for (name, v) in [
            ("air_density", self.air_density_kg_m3),
            ("dynamic_viscosity", self.dynamic_viscosity_pa_s),
        ] {
            if !(finite(name, v)? > 0.0) {
                return Err(BemError::OutOfRange {
                    name,
                    value: v,
                    expected: "> 0",
                });
            }
        }
        Ok(())
    }
}

/// Inflow and control state of the rotor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatingPoint {
    /// Free-stream speed at hub height, m/s.
    pub wind_speed_m_s: f64,
    pub rotor_speed_rad_s: f64,
    /// Collective blade pitch, positive towards feather, rad.
    pub pitch_rad: f64,
}

impl OperatingPoint {
    pub fn validate(&self) -> Result<()> {
        if !(finite("wind_speed", self.wind_speed_m_s)? > 0.0) {
            return Err(BemError::OutOfRange {
                name: "wind_speed",
                value: self.wind_speed_m_s,
                expected: "> 0 m/s",
            });
        }
        if finite("rotor_speed", self.rotor_speed_rad_s)? < 0.0 {
            return Err(BemError::OutOfRange {
                name: "rotor_speed",
                value: self.rotor_speed_rad_s,
                expected: ">= 0 rad/s",
            });
        }
        finite("pitch", self.pitch_rad)?;
        Ok(())
    }
}

/// The converged state and loads of one node.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NodeState {
    pub phi_rad: f64,
    pub alpha_rad: f64,
    /// Axial induction factor.
    pub a: f64,
    /// Tangential induction factor.
    pub ap: f64,
    pub cl: f64,
    pub cd: f64,
    /// Relative inflow speed, m/s.
    pub w_m_s: f64,
    pub reynolds: f64,
    /// Normal (out-of-plane) load per unit length, N/m.
    pub np_n_m: f64,
    /// Tangential (in-plane) load per unit length, N/m.
    pub tp_n_m: f64,
    /// Combined Prandtl tip and hub loss factor.
    pub loss_factor: f64,
    /// Brent converged to tolerance (false only if it ran out of iterations).
    pub converged: bool,
}

/// Integrated loads of one blade at one azimuth.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BladeIntegrals {
    /// Force along the shaft, N.
    pub axial_n: f64,
    /// Force along the blade span (from precone), N.
    pub radial_n: f64,
    /// In-plane force in the direction of motion, N.
    pub tangential_n: f64,
    /// Torque about the shaft, N m.
    pub torque_nm: f64,
    /// Blade-root out-of-plane (flapwise) moment, from `Np`, N m.
    pub flap_moment_nm: f64,
    /// Blade-root in-plane (edgewise) moment, from `Tp`, N m.
    pub edge_moment_nm: f64,
}

impl BladeIntegrals {
    /// This blade's force in the hub frame `(x, y, z)` at `azimuth_rad`, N.
    pub fn hub_force_n(&self, azimuth_rad: f64) -> [f64; 3] {
        let spin = Rotation3::from_axis_angle(&Vector3::x_axis(), azimuth_rad);
        let span = spin * Vector3::z();
        let motion = spin * -Vector3::y();
        let f = Vector3::x() * self.axial_n + span * self.radial_n + motion * self.tangential_n;
        [f.x, f.y, f.z]
    }
}

/// Rotor totals, averaged over the azimuth sectors.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RotorTotals {
    pub thrust_n: f64,
    pub torque_nm: f64,
    pub power_w: f64,
    pub cp: f64,
    pub ct: f64,
    pub cq: f64,
    /// Blade-root flapwise moment of one blade, sector average, N m.
    pub flap_moment_nm: f64,
    /// Blade-root edgewise moment of one blade, sector average, N m.
    pub edge_moment_nm: f64,
}

/// One blade's loads at an azimuth, with its force resolved in the hub frame.
#[derive(Clone, Debug, PartialEq)]
pub struct BladeLoads {
    pub azimuth_rad: f64,
    pub nodes: Vec<NodeState>,
    pub integrals: BladeIntegrals,
    /// The blade's aerodynamic force in the hub frame (x, y, z), N.
    pub hub_force_n: [f64; 3],
}

/// A rotor: blade stations, airfoils, hub and tip radii, blade count and solver options.
#[derive(Clone, Debug)]
pub struct Rotor {
    sections: Vec<Section>,
    airfoils: Vec<Airfoil>,
    hub_radius_m: f64,
    tip_radius_m: f64,
    n_blades: usize,
    options: BemOptions,
}

impl Rotor {
    /// Builds a rotor after checking every input once.
    pub fn new(
        sections: Vec<Section>,
        airfoils: Vec<Airfoil>,
        hub_radius_m: f64,
        tip_radius_m: f64,
        n_blades: usize,
        options: BemOptions,
    ) -> Result<Self> {
        if !(finite("hub_radius", hub_radius_m)? > 0.0) {
            return Err(BemError::OutOfRange {
                name: "hub_radius",
                value: hub_radius_m,
                expected: "> 0 m",
            });
        }
        if finite("tip_radius", tip_radius_m)? <= hub_radius_m {
            return Err(BemError::OutOfRange {
                name: "tip_radius",
                value: tip_radius_m,
                expected: "> hub_radius",
            });
        }
        if n_blades == 0 {
            return Err(BemError::OutOfRange {
                name: "n_blades",
                value: 0.0,
                expected: ">= 1",
            });
        }
        if sections.is_empty() {
            return Err(BemError::Geometry(
                "a blade needs at least one station".to_owned(),
            ));
        }
        for (i, s) in sections.iter().enumerate() {
            finite("station radius", s.r_m)?;
            finite("chord", s.chord_m)?;
            finite("twist", s.twist_rad)?;
            if !(s.r_m > hub_radius_m && s.r_m < tip_radius_m) {
                return Err(BemError::Geometry(format!(
                    "station {i} at r = {} m lies outside the open interval hub..tip ({hub_radius_m}..{tip_radius_m} m)",
                    s.r_m
                )));
            }
            if i > 0 && s.r_m <= sections[i - 1].r_m {
                return Err(BemError::Geometry(format!(
                    "station radii must increase; station {i} at r = {} m",
                    s.r_m
                )));
            }
            if !(s.chord_m > 0.0) {
                return Err(BemError::Geometry(format!(
                    "station {i} has chord {} m; chords must be > 0",
                    s.chord_m
                )));
            }
            if s.airfoil >= airfoils.len() {
                return Err(BemError::Geometry(format!(
                    "station {i} uses airfoil {} but only {} are given",
                    s.airfoil,
                    airfoils.len()
                )));
            }
        }
        options.validate(tip_radius_m)?;
        Ok(Self {
            sections,
            airfoils,
            hub_radius_m,
            tip_radius_m,
            n_blades,
            options,
        })
    }

    pub fn sections(&self) -> &[Section] {
        &self.sections
    }
    pub fn airfoils(&self) -> &[Airfoil] {
        &self.airfoils
    }
    pub fn hub_radius_m(&self) -> f64 {
        self.hub_radius_m
    }
    pub fn tip_radius_m(&self) -> f64 {
        self.tip_radius_m
    }
    pub fn n_blades(&self) -> usize {
        self.n_blades
    }
    pub fn options(&self) -> &BemOptions {
        &self.options
    }

    /// The same blade with other options.
    pub fn with_options(&self, options: BemOptions) -> Result<Self> {
        options.validate(self.tip_radius_m)?;
        Ok(Self {
            options,
            ..self.clone()
        })
    }

    /// Rotor radius in the rotor plane (the tip radius shortened by precone), m.
    pub fn radius_m(&self) -> f64 {
        self.tip_radius_m * self.options.precone_rad.cos()
    }

    /// Swept area, m^2.
    pub fn swept_area_m2(&self) -> f64 {
        PI * self.radius_m().powi(2)
    }

    /// Solves every node of one blade at `azimuth_rad` into `nodes` (length = station count).
    pub fn solve_blade(
        &self,
        op: &OperatingPoint,
        azimuth_rad: f64,
        nodes: &mut [NodeState],
    ) -> Result<()> {
        self.solve_blade_from(op, azimuth_rad, nodes, false)
    }

    /// As [`solve_blade`](Self::solve_blade), starting each node's root search from the inflow
    /// angle already in `nodes` (a neighbouring azimuth, or the previous time step). The root
    /// is the same to the solver tolerance (2e-12 rad); the search needs fewer evaluations.
    pub fn solve_blade_warm(
        &self,
        op: &OperatingPoint,
        azimuth_rad: f64,
        nodes: &mut [NodeState],
    ) -> Result<()> {
        self.solve_blade_from(op, azimuth_rad, nodes, true)
    }

    fn solve_blade_from(
        &self,
        op: &OperatingPoint,
        azimuth_rad: f64,
        nodes: &mut [NodeState],
        warm: bool,
    ) -> Result<()> {
        if nodes.len() != self.sections.len() {
            return Err(BemError::ShapeMismatch {
                what: "node buffer",
                expected: self.sections.len(),
                got: nodes.len(),
            });
        }
        let o = &self.options;
        let (sy, cy) = o.yaw_rad.sin_cos();
        let (st, ct) = o.tilt_rad.sin_cos();
        let (sa, ca) = azimuth_rad.sin_cos();
        let (sc, cc) = o.precone_rad.sin_cos();
        for (i, (sec, node)) in self.sections.iter().zip(nodes.iter_mut()).enumerate() {
            // CCBlade's windComponents, without precurve or presweep.
            let x_az = -sec.r_m * sc;
            let z_az = sec.r_m * cc;
            let height = z_az * ca * ct - x_az * st;
            let v = if o.shear_exp == 0.0 {
                op.wind_speed_m_s
            } else {
                op.wind_speed_m_s * (1.0 + height / o.hub_height_m).powf(o.shear_exp)
            };
            let vx = v * ((cy * st * ca + sy * sa) * sc + cy * ct * cc);
            let vy = v * (cy * st * sa - sy * ca) + op.rotor_speed_rad_s * z_az;
            let start = if warm { Some(node.phi_rad) } else { None };
            *node = self.solve_node(i, sec, vx, vy, op, start)?;
        }
        Ok(())
    }

    fn solve_node(
        &self,
        i: usize,
        sec: &Section,
        vx: f64,
        vy: f64,
        op: &OperatingPoint,
        start: Option<f64>,
    ) -> Result<NodeState> {
        let airfoil = &self.airfoils[sec.airfoil];
        let o = &self.options;
        let rho_c_mu = o.air_density_kg_m3 * sec.chord_m / o.dynamic_viscosity_pa_s;
        // CCBlade (iterRe = 1) evaluates the polar at the Reynolds number of the undisturbed inflow.
        let weights = airfoil.reynolds_weights(rho_c_mu * vx.hypot(vy));
        let b = self.n_blades as f64;
        let s = Strip {
            sigma_p: b / 2.0 / PI * sec.chord_m / sec.r_m,
            tip_factor: if o.tip_loss {
                Some(b / 2.0 * (self.tip_radius_m - sec.r_m) / sec.r_m)
            } else {
                None
            },
            hub_factor: if o.hub_loss {
                Some(b / 2.0 * (sec.r_m - self.hub_radius_m) / self.hub_radius_m)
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
        let (a, ap, loss, cl0, cd0) = if op.rotor_speed_rad_s == 0.0 {
            let (cl, cd) = airfoil.cl_cd(phi - s.theta, weights);
            (0.0, 0.0, 1.0, cl, cd)
        } else if phi_last == phi {
            (ind_last.a, ind_last.ap, ind_last.loss, cl_last, cd_last)
        } else {
            let (cl, cd) = airfoil.cl_cd(phi - s.theta, weights);
            let ind = s.induction(phi, (cl, cd));
            (ind.a, ind.ap, ind.loss, cl, cd)
        };
        let (sphi, cphi) = phi.sin_cos();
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

    /// Integrates one blade's node loads (trapezoidal, with zero load at hub and tip, as CCBlade).
    pub fn integrate(&self, nodes: &[NodeState]) -> BladeIntegrals {
        let (sc, cc) = self.options.precone_rad.sin_cos();
        let mut out = BladeIntegrals::default();
        // (span from the root, Np, Tp) at the previous point, starting at the hub.
        let (mut s0, mut np0, mut tp0) = (0.0, 0.0, 0.0);
        let mut r0 = self.hub_radius_m;
        let tip = NodeState::default();
        let ends = self
            .sections
            .iter()
            .map(|s| s.r_m)
            .zip(nodes.iter())
            .chain(std::iter::once((self.tip_radius_m, &tip)));
        for (r1, n) in ends {
            let s1 = r1 - self.hub_radius_m;
            let (np1, tp1) = (n.np_n_m, n.tp_n_m);
            let h = 0.5 * (s1 - s0);
            out.axial_n += h * (np0 + np1) * cc;
            out.radial_n += h * (np0 + np1) * sc;
            out.tangential_n += h * (tp0 + tp1);
            out.torque_nm += h * (tp0 * r0 + tp1 * r1) * cc;
            out.flap_moment_nm += h * (np0 * s0 + np1 * s1);
            out.edge_moment_nm += h * (tp0 * s0 + tp1 * s1);
            (s0, np0, tp0, r0) = (s1, np1, tp1, r1);
        }
        out
    }

    /// Rotor totals averaged over the sectors, reusing `scratch` for the node states.
    pub fn totals_with(
        &self,
        op: &OperatingPoint,
        scratch: &mut [NodeState],
    ) -> Result<RotorTotals> {
        op.validate()?;
        let n_sec = self.options.sectors();
        let mut acc = BladeIntegrals::default();
        for j in 0..n_sec {
            let azimuth = 2.0 * PI * j as f64 / n_sec as f64;
            // Each sector starts from the one before: the inflow changes little between them.
            self.solve_blade_from(op, azimuth, scratch, j > 0)?;
            let b = self.integrate(scratch);
            acc.axial_n += b.axial_n;
            acc.torque_nm += b.torque_nm;
            acc.flap_moment_nm += b.flap_moment_nm;
            acc.edge_moment_nm += b.edge_moment_nm;
        }
        let per = 1.0 / n_sec as f64;
        let blades = self.n_blades as f64;
        let thrust = blades * acc.axial_n * per;
        let torque = blades * acc.torque_nm * per;
        let power = torque * op.rotor_speed_rad_s;
        let u = op.wind_speed_m_s;
        let q = 0.5 * self.options.air_density_kg_m3 * u * u;
        let area = self.swept_area_m2();
        Ok(RotorTotals {
            thrust_n: thrust,
            torque_nm: torque,
            power_w: power,
            cp: power / (q * area * u),
            ct: thrust / (q * area),
            cq: torque / (q * self.radius_m() * area),
            flap_moment_nm: acc.flap_moment_nm * per,
            edge_moment_nm: acc.edge_moment_nm * per,
        })
    }

    /// Rotor totals and the reference blade's nodes at azimuth 0.
    pub fn evaluate(&self, op: &OperatingPoint) -> Result<(RotorTotals, Vec<NodeState>)> {
        let mut nodes = vec![NodeState::default(); self.sections.len()];
        let totals = self.totals_with(op, &mut nodes)?;
        if self.options.sectors() > 1 {
            self.solve_blade(op, 0.0, &mut nodes)?;
        }
        Ok((totals, nodes))
    }

    /// Rotor totals for many operating points, in parallel.
    pub fn totals_many(&self, ops: &[OperatingPoint]) -> Result<Vec<RotorTotals>> {
        use rayon::prelude::*;
        let n_nodes = self.sections.len();
        ops.par_iter()
            .with_min_len(4)
            .map_init(
                || vec![NodeState::default(); n_nodes],
                |scratch, op| self.totals_with(op, scratch),
            )
            .collect()
    }

    /// A rotor from an AeroDyn 15 blade file and its airfoil files (`BlAFID` indexes
    /// `airfoil_paths`, 1-based). Station radius is `hub_radius_m + BlSpn`, the tip radius that of
    /// the last node. AeroDyn's nodes are used as BEM stations; nodes on the hub or the tip are
    /// dropped, since tip and hub loss make their loads zero there (the integration ends at zero).
    pub fn from_aerodyn(
        blade_path: &std::path::Path,
        airfoil_paths: &[std::path::PathBuf],
        hub_radius_m: f64,
        n_blades: usize,
        fit: crate::PolarFit,
        viterna: crate::Viterna,
        options: BemOptions,
    ) -> Result<Self> {
        let nodes = crate::airfoil_io::read_aerodyn_blade(blade_path)?;
        let airfoils = airfoil_paths
            .iter()
            .map(|p| {
                let tables = crate::airfoil_io::read_polar_file(p)?;
                let name = p.file_stem().map_or_else(
                    || p.display().to_string(),
                    |s| s.to_string_lossy().into_owned(),
                );
                Airfoil::new(&name, tables, fit, viterna)
            })
            .collect::<Result<Vec<_>>>()?;
        let last = nodes.last().ok_or_else(|| {
            BemError::Geometry(format!("{}: no blade nodes", blade_path.display()))
        })?;
        let tip_radius_m = hub_radius_m + last.span_m;
        let mut sections = Vec::with_capacity(nodes.len());
        for n in &nodes {
            let r = hub_radius_m + n.span_m;
            if n.airfoil_id > airfoils.len() {
                return Err(BemError::Geometry(format!(
                    "{}: node at BlSpn = {} m uses BlAFID {} but {} airfoil files are given",
                    blade_path.display(),
                    n.span_m,
                    n.airfoil_id,
                    airfoils.len()
                )));
            }
            if r > hub_radius_m && r < tip_radius_m {
                sections.push(Section {
                    r_m: r,
                    chord_m: n.chord_m,
                    twist_rad: n.twist_rad,
                    airfoil: n.airfoil_id - 1,
                });
            }
        }
        Self::new(
            sections,
            airfoils,
            hub_radius_m,
            tip_radius_m,
            n_blades,
            options,
        )
    }

    /// The tip-speed ratio in `[tsr_lo, tsr_hi]` that maximises Cp at `pitch_rad` (golden-section
    /// search to 1e-6 in tsr, at a wind speed of 10 m/s): `(tsr, cp)`.
    pub fn cp_optimum(&self, pitch_rad: f64, tsr_lo: f64, tsr_hi: f64) -> Result<(f64, f64)> {
        finite("pitch", pitch_rad)?;
        if !(tsr_lo > 0.0 && tsr_hi > tsr_lo && tsr_hi.is_finite()) {
            return Err(BemError::OutOfRange {
                name: "tsr range",
                value: tsr_hi,
                expected: "0 < tsr_lo < tsr_hi",
            });
        }
        let u = 10.0;
        let mut scratch = vec![NodeState::default(); self.sections.len()];
        let mut cp = |tsr: f64| -> Result<f64> {
            let op = OperatingPoint {
                wind_speed_m_s: u,
                rotor_speed_rad_s: tsr * u / self.radius_m(),
                pitch_rad,
            };
            Ok(self.totals_with(&op, &mut scratch)?.cp)
        };
        let g = (5.0_f64.sqrt() - 1.0) / 2.0;
        let (mut a, mut b) = (tsr_lo, tsr_hi);
        let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
        let (mut fc, mut fd) = (cp(c)?, cp(d)?);
        while b - a > 1e-6 {
            if fc > fd {
                (b, d, fd) = (d, c, fc);
                c = b - g * (b - a);
                fc = cp(c)?;
            } else {
                (a, c, fc) = (c, d, fd);
                d = a + g * (b - a);
                fd = cp(d)?;
            }
        }
        let t = 0.5 * (a + b);
        Ok((t, cp(t)?))
    }

    /// One blade at `azimuth_rad`, with its force in the hub frame.
    pub fn blade_loads(&self, op: &OperatingPoint, azimuth_rad: f64) -> Result<BladeLoads> {
        op.validate()?;
        finite("azimuth", azimuth_rad)?;
        let mut nodes = vec![NodeState::default(); self.sections.len()];
        self.solve_blade(op, azimuth_rad, &mut nodes)?;
        let integrals = self.integrate(&nodes);
        Ok(BladeLoads {
            azimuth_rad,
            nodes,
            integrals,
            hub_force_n: integrals.hub_force_n(azimuth_rad),
        })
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
        }
    }
}
