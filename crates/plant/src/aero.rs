//! Aerodynamic torque and loads, two ways: a Cp/Cq surface lookup (fast) or a full BEM solve
//! of every blade at its azimuth (the seed's "AeroDyn coupling").

use std::f64::consts::PI;
use std::sync::Arc;

use turbo_bem::{CpSurface, HubMotion, NodeState, OperatingPoint, Rotor};

use crate::error::Result;
use crate::wind::FullField;

/// A full field at one time of its record: what each BEM node meets.
#[derive(Clone, Copy, Debug)]
pub struct FieldAt<'a> {
    pub field: &'a FullField,
    pub time_s: f64,
}

/// Where the rotor's aerodynamics come from.
#[derive(Clone, Debug)]
pub enum Aero {
    /// Bilinear lookup of Cq and Ct in a surface computed for a rotor of radius `radius_m`;
    /// above the surface's top tip-speed ratio the loads scale as the rotor speed squared.
    ///
    /// On a moving hub the rotor sees the wind less the apex's velocity along the shaft, and a
    /// nacelle turning at `omega` about an in-plane axis meets the moment
    /// `-moment_arm_sq_m2 * dT/du * omega` (the blades on one side meet less wind, on the other
    /// more; `dT/du` from the surface).
    Surface {
        surface: Arc<CpSurface>,
        radius_m: f64,
        /// `(1/2) <(r cos cone)^2>` weighted by the normal load's sensitivity to the wind along
        /// the span, m^2 (see [`moment_arm_sq_m2`]); 0 leaves the moment out.
        moment_arm_sq_m2: f64,
    },
    /// Full BEM at every evaluation.
    Bem { rotor: Arc<Rotor> },
}

/// Aerodynamic state at one evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AeroLoads {
    pub torque_nm: f64,
    pub thrust_n: f64,
    pub cp: f64,
    pub ct: f64,
    /// Reference blade (blade 0): root flapwise and edgewise moments, N m (BEM only, else 0).
    pub flap_moment_nm: f64,
    pub edge_moment_nm: f64,
    /// Reference blade force in the hub frame, N (BEM only, else 0).
    pub blade_force_n: [f64; 3],
    /// Rotor-total force in the hub frame `(Fx, Fy, Fz)`, N: `Fx` is the thrust (both paths);
    /// the in-plane `Fy, Fz` come from BEM only (else 0) and cancel under uniform inflow.
    pub rotor_force_n: [f64; 3],
    /// Rotor tilt and yaw moments `(My, Mz)` in the hub frame from the blade-root out-of-plane
    /// moments, `sum_k M_flap,k (cos psi_k, sin psi_k)`, N m (BEM only, else 0).
    pub rotor_moment_nm: [f64; 2],
    /// Blades 1-3's aerodynamic root moments `(flap, edge)` in the coned frame, N m (BEM only,
    /// else 0).
    pub blade_root_nm: [[f64; 2]; 3],
}

/// Per-plant scratch of the BEM path: node states of every blade, kept for warm starts.
#[derive(Clone, Debug, Default)]
pub struct AeroScratch {
    nodes: Vec<NodeState>,
    /// One blade's node winds from a full field.
    winds: Vec<[f64; 3]>,
    warm: bool,
}

impl AeroScratch {
    /// Forgets the previous solution (the next solve starts cold).
    pub fn reset(&mut self) {
        self.warm = false;
    }
    /// Node states of the reference blade after the last BEM evaluation.
    pub fn reference_nodes(&self, n_nodes: usize) -> &[NodeState] {
        &self.nodes[..n_nodes.min(self.nodes.len())]
    }
}

impl Aero {
    /// Lookup in `surface`, computed for `rotor`.
    pub fn lookup(surface: &Arc<CpSurface>, rotor: &Rotor) -> Self {
        Self::Surface {
            surface: Arc::clone(surface),
            radius_m: rotor.radius_m(),
            moment_arm_sq_m2: moment_arm_sq_m2(rotor, surface).unwrap_or(0.0),
        }
    }

    /// Full BEM of `rotor`.
    pub fn bem(rotor: &Arc<Rotor>) -> Self {
        Self::Bem {
            rotor: Arc::clone(rotor),
        }
    }

    /// By name: `"surface"` ([`lookup`](Self::lookup)) or `"bem"` ([`bem`](Self::bem)).
    pub fn by_name(
        name: &str,
        rotor: &Arc<Rotor>,
        surface: &Arc<CpSurface>,
    ) -> std::result::Result<Self, String> {
        match name {
            "surface" => Ok(Self::lookup(surface, rotor)),
            "bem" => Ok(Self::bem(rotor)),
            other => Err(format!("aero must be 'surface' or 'bem', got {other:?}")),
        }
    }

    pub fn radius_m(&self) -> f64 {
        match self {
            Self::Surface { radius_m, .. } => *radius_m,
            Self::Bem { rotor } => rotor.radius_m(),
        }
    }

    pub fn is_bem(&self) -> bool {
        matches!(self, Self::Bem { .. })
    }

    /// Torque, thrust and loads at wind `u`, rotor speed `omega`, pitch and reference-blade
    /// azimuth. Wind at or below 0.01 m/s gives no load.
    pub fn evaluate(
        &self,
        u_m_s: f64,
        omega_rad_s: f64,
        pitch_rad: f64,
        azimuth_rad: f64,
        rho: f64,
        scratch: &mut AeroScratch,
    ) -> Result<AeroLoads> {
        self.evaluate_moving(
            u_m_s,
            omega_rad_s,
            pitch_rad,
            azimuth_rad,
            rho,
            &HubMotion::default(),
            None,
            scratch,
        )
    }

    /// [`evaluate`](Self::evaluate) on a hub moving with `motion` (the structural plant's
    /// nacelle); `u_m_s` is the free wind. With `field`, the BEM path's nodes meet the full
    /// field's wind where they are (the surface path and the coefficients use `u_m_s`).
    #[allow(clippy::too_many_arguments)] // the operating point, spelled out as in `evaluate`
    #[allow(clippy::too_many_lines)] // the two paths, read top to bottom
    pub fn evaluate_moving(
        &self,
        u_m_s: f64,
        omega_rad_s: f64,
        pitch_rad: f64,
        azimuth_rad: f64,
        rho: f64,
        motion: &HubMotion,
        field: Option<FieldAt<'_>>,
        scratch: &mut AeroScratch,
    ) -> Result<AeroLoads> {
        if let Self::Surface {
            moment_arm_sq_m2, ..
        } = self
        {
            if !motion.is_still() {
                let op = (u_m_s, omega_rad_s, pitch_rad, azimuth_rad, rho);
                return self.surface_moving(op, *moment_arm_sq_m2, motion, scratch);
            }
        }
        if !(u_m_s > 0.01) {
            return Ok(AeroLoads::default());
        }
        match self {
            Self::Surface {
                surface, radius_m, ..
            } => {
                let r = *radius_m;
                let tsr = omega_rad_s * (r / u_m_s);
                // Above the surface's top ratio the blades see mostly their own speed, so the
                // loads scale as omega^2: those at the top ratio in the wind omega R / top.
                let top = surface.tsr().last().copied().unwrap_or(f64::INFINITY);
                let (tsr_at, u_at, scale) = if tsr > top {
                    let u_at = omega_rad_s * (r / top);
                    (top, u_at, (u_at / u_m_s) * (u_at / u_m_s))
                } else {
                    (tsr, u_m_s, 1.0)
                };
                let [_, ct_at, cq_at] = surface.lookup(tsr_at, pitch_rad);
                let q_a = 0.5 * rho * PI * r * r * u_at * u_at;
                let thrust_n = q_a * ct_at;
                let cq = cq_at * scale;
                Ok(AeroLoads {
                    torque_nm: q_a * r * cq_at,
                    thrust_n,
                    cp: cq * tsr,
                    ct: ct_at * scale,
                    rotor_force_n: [thrust_n, 0.0, 0.0],
                    ..AeroLoads::default()
                })
            }
            Self::Bem { rotor } => {
                let n = rotor.sections().len();
                let b = rotor.n_blades();
                // Axisymmetric inflow: every blade sees the same, so one solve serves all.
                let solves =
                    if rotor.options().is_axisymmetric() && motion.is_still() && field.is_none() {
                        1
                    } else {
                        b
                    };
                scratch.nodes.resize(solves * n, NodeState::default());
                let op = OperatingPoint {
                    wind_speed_m_s: u_m_s,
                    rotor_speed_rad_s: omega_rad_s.max(0.0),
                    pitch_rad,
                };
                let mut torque = 0.0;
                let mut thrust = 0.0;
                let mut reference = None;
                let mut force = [0.0; 3];
                let mut moment = [0.0; 2];
                let mut blade_root_nm = [[0.0; 2]; 3];
                for k in 0..b {
                    let az = azimuth_rad + 2.0 * PI * k as f64 / b as f64;
                    // With one solve, every blade carries the reference blade's loads.
                    let i = if k < solves {
                        let nodes = &mut scratch.nodes[k * n..(k + 1) * n];
                        if let Some(f) = field {
                            scratch.winds.clear();
                            scratch.winds.extend(rotor.node_positions(az).map(|(y, h)| {
                                let [u, v, w] = f.field.velocity(f.time_s, y, h);
                                [u.max(0.0), v, w]
                            }));
                            let winds = Some(scratch.winds.as_slice());
                            rotor.solve_blade_moving(
                                &op,
                                az,
                                motion,
                                winds,
                                nodes,
                                scratch.warm,
                            )?;
                        } else if motion.is_still() {
                            if scratch.warm {
                                rotor.solve_blade_warm(&op, az, nodes)?;
                            } else {
                                rotor.solve_blade(&op, az, nodes)?;
                            }
                        } else {
                            rotor.solve_blade_moving(&op, az, motion, None, nodes, scratch.warm)?;
                        }
                        let i = rotor.integrate(nodes);
                        torque += i.torque_nm;
                        thrust += i.axial_n;
                        if k == 0 {
                            reference = Some(i);
                        }
                        i
                    } else {
                        reference.unwrap_or_default()
                    };
                    for (acc, f) in force.iter_mut().zip(i.hub_force_n(az)) {
                        *acc += f;
                    }
                    let (s, c) = az.sin_cos();
                    moment[0] += i.flap_moment_nm * c;
                    moment[1] += i.flap_moment_nm * s;
                    if let Some(slot) = blade_root_nm.get_mut(k) {
                        *slot = [i.flap_moment_nm, i.edge_moment_nm];
                    }
                }
                scratch.warm = true;
                let scale = b as f64 / solves as f64;
                let (torque, thrust) = (torque * scale, thrust * scale);
                let reference = reference.unwrap_or_default();
                let blade_force_n = reference.hub_force_n(azimuth_rad);
                let q = 0.5 * rho * u_m_s * u_m_s;
                let area = rotor.swept_area_m2();
                Ok(AeroLoads {
                    torque_nm: torque,
                    thrust_n: thrust,
                    cp: torque * omega_rad_s / (q * area * u_m_s),
                    ct: thrust / (q * area),
                    flap_moment_nm: reference.flap_moment_nm,
                    edge_moment_nm: reference.edge_moment_nm,
                    blade_force_n,
                    rotor_force_n: force,
                    rotor_moment_nm: moment,
                    blade_root_nm,
                })
            }
        }
    }
}

impl Aero {
    /// The surface path on a moving hub: the loads at the wind less the apex's velocity along
    /// the shaft, and the pitching's moment `-a dT/du omega` (see [`Aero::Surface`]).
    fn surface_moving(
        &self,
        (u_m_s, omega_rad_s, pitch_rad, azimuth_rad, rho): (f64, f64, f64, f64, f64),
        moment_arm_sq_m2: f64,
        motion: &HubMotion,
        scratch: &mut AeroScratch,
    ) -> Result<AeroLoads> {
        let u_rel = u_m_s - motion.velocity_m_s[0];
        let mut loads = self.evaluate(u_rel, omega_rad_s, pitch_rad, azimuth_rad, rho, scratch)?;
        let [_, wy, wz] = motion.angular_velocity_rad_s;
        if moment_arm_sq_m2 > 0.0 && (wy != 0.0 || wz != 0.0) && u_rel > 0.01 {
            let du = 1e-3 * u_rel;
            let up = self.evaluate(u_rel + du, omega_rad_s, pitch_rad, 0.0, rho, scratch)?;
            let arm = moment_arm_sq_m2 * (up.thrust_n - loads.thrust_n) / du;
            loads.rotor_moment_nm = [-arm * wy, -arm * wz];
        }
        Ok(loads)
    }
}

/// The surface path's moment arm (see [`Aero::Surface`]): `(1/2) sum dN_i (r_i cos cone)^2 /
/// sum dN_i`, `dN_i` the change of node i's normal load (times its span weight) as the wind
/// rises 1 % at the surface's Cp optimum in 8 m/s. The `1/2` is the blades' mean of
/// `cos^2 azimuth` (three or more blades). `None` where the BEM fails there.
pub fn moment_arm_sq_m2(rotor: &Rotor, surface: &CpSurface) -> Option<f64> {
    let (_, tsr, pitch_rad) = surface.cp_max();
    let u = 8.0;
    let op = |u_m_s: f64| OperatingPoint {
        wind_speed_m_s: u_m_s,
        rotor_speed_rad_s: tsr * 8.0 / rotor.radius_m(),
        pitch_rad,
    };
    let n = rotor.sections().len();
    let (mut lo, mut hi) = (vec![NodeState::default(); n], vec![NodeState::default(); n]);
    rotor.solve_blade(&op(u), 0.0, &mut lo).ok()?;
    rotor.solve_blade(&op(1.01 * u), 0.0, &mut hi).ok()?;
    let cc = rotor.options().precone_rad.cos();
    let (mut num, mut den) = (0.0, 0.0);
    let r: Vec<f64> = rotor.sections().iter().map(|s| s.r_m).collect();
    for i in 0..n {
        // Span weight of node i: half the distance to each neighbour (trapezoid).
        let left = if i == 0 {
            rotor.hub_radius_m()
        } else {
            r[i - 1]
        };
        let right = if i + 1 == n {
            rotor.tip_radius_m()
        } else {
            r[i + 1]
        };
        let dn = (hi[i].np_n_m - lo[i].np_n_m) * 0.5 * (right - left);
        num += dn * (r[i] * cc).powi(2);
        den += dn;
    }
    (den > 0.0 && num.is_finite()).then(|| 0.5 * num / den)
}
