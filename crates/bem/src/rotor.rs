//! Rotor geometry and the BEM solution of a whole rotor: blade solves, integration, totals.
//! The options are in [`options`](crate::options), the node solve in `solve.rs`, the
//! construction from AeroDyn files in `rotor_io.rs`, the Cp optimum in `surface.rs`.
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

use std::f64::consts::PI;

use nalgebra::{Rotation3, Vector3};

use crate::airfoil::Airfoil;
use crate::error::{finite, BemError, Num, Result};
use crate::solve::Start;
// Re-exported: `turbo_bem::rotor::BemOptions` was its path before the options had a file.
pub use crate::options::BemOptions;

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

/// The wind speeds the solver takes, m/s: from [`MIN_WIND_SPEED_M_S`] (below it a rotor carries
/// no load worth solving for) to [`MAX_WIND_SPEED_M_S`] (well above any survival wind).
pub const MIN_WIND_SPEED_M_S: f64 = 0.01;
pub const MAX_WIND_SPEED_M_S: f64 = 100.0;
/// The largest rotor speed the solver takes, rad/s (about 9,500 rpm).
pub const MAX_ROTOR_SPEED_RAD_S: f64 = 1000.0;
/// The largest tip radius a rotor may have, m.
pub const MAX_TIP_RADIUS_M: f64 = 500.0;
/// The most blades a rotor may have.
pub const MAX_BLADES: usize = 100;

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
        let u = finite("wind_speed_m_s", self.wind_speed_m_s)?;
        if !(MIN_WIND_SPEED_M_S..=MAX_WIND_SPEED_M_S).contains(&u) {
            return Err(BemError::OutOfRange {
                name: "wind_speed_m_s",
                value: u,
                expected: "0.01 to 100 m/s",
            });
        }
        let w = finite("rotor_speed_rad_s", self.rotor_speed_rad_s)?;
        if !(0.0..=MAX_ROTOR_SPEED_RAD_S).contains(&w) {
            return Err(BemError::OutOfRange {
                name: "rotor_speed_rad_s",
                value: w,
                expected: "0 to 1000 rad/s",
            });
        }
        // A pitch past a half turn is no blade angle (9.8e129 deg gave NaN loads).
        let p = finite("pitch", self.pitch_rad)?;
        if p.abs() > std::f64::consts::PI {
            return Err(BemError::OutOfRange {
                name: "pitch_deg",
                value: p.to_degrees(),
                expected: "-180 to 180 deg",
            });
        }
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
    /// Slope of Ning's residual in phi at the root, 1/rad, from the search's last two
    /// evaluations (a warm start's first step; 0 where the search had none).
    pub residual_slope_per_rad: f64,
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

/// Rigid motion of the hub frame (a moving nacelle), in the hub frame: the apex's velocity and
/// the frame's angular velocity, its spin about the shaft left out (that is the rotor speed's).
/// Each node sees the wind less its own velocity `v + omega x r`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HubMotion {
    pub velocity_m_s: [f64; 3],
    pub angular_velocity_rad_s: [f64; 3],
}

impl HubMotion {
    pub fn is_still(&self) -> bool {
        self.velocity_m_s == [0.0; 3] && self.angular_velocity_rad_s == [0.0; 3]
    }
}

/// A node at `r_m` along the blade's height above the hub, m, at an azimuth of cosine `ca`, with
/// the tilt's and the cone's `(sin, cos)` (CCBlade's windComponents).
#[inline]
fn node_height(r_m: f64, ca: f64, (st, ct): (f64, f64), (sc, cc): (f64, f64)) -> f64 {
    r_m * cc * ca * ct + r_m * sc * st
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
        if tip_radius_m > MAX_TIP_RADIUS_M {
            return Err(BemError::OutOfRange {
                name: "tip_radius",
                value: tip_radius_m,
                expected: "<= 500 m",
            });
        }
        if !(1..=MAX_BLADES).contains(&n_blades) {
            return Err(BemError::OutOfRange {
                name: "n_blades",
                value: n_blades as f64,
                expected: "1 to 100",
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
                    "station {i} at r = {} m lies outside the open interval hub..tip ({}..{} m)",
                    Num(s.r_m),
                    Num(hub_radius_m),
                    Num(tip_radius_m)
                )));
            }
            if i > 0 && s.r_m <= sections[i - 1].r_m {
                return Err(BemError::Geometry(format!(
                    "station radii must increase; station {i} at r = {} m",
                    Num(s.r_m)
                )));
            }
            // A chord longer than the rotor's radius or a twist past a half turn is no blade (a
            // chord of 1e18 m left the BEM without a bracket).
            if !(s.chord_m > 0.0 && s.chord_m <= tip_radius_m) {
                return Err(BemError::Geometry(format!(
                    "station {i} has chord {} m; chords must be > 0 and at most the tip radius ({} m)",
                    Num(s.chord_m),
                    Num(tip_radius_m)
                )));
            }
            if s.twist_rad.abs() > std::f64::consts::PI {
                return Err(BemError::Geometry(format!(
                    "station {i} has twist {} deg; twists must lie in -180..180 deg",
                    Num(s.twist_rad.to_degrees())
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
        self.solve_blade_from(op, azimuth_rad, nodes, |_| Start::Cold)
    }

    /// As [`solve_blade`](Self::solve_blade), starting each node's root search from the inflow
    /// angle already in `nodes`: the same blade's solution a time step before (a plant's warm
    /// start), from which secant steps find a small bracket for Brent. The root is the same to
    /// the solver tolerance (2e-12 rad); the search needs fewer evaluations. Any start works
    /// (an angle outside Ning's first bracket starts cold; far from the root, the steps grow
    /// fourfold, and Ning's brackets remain the fallback), but a near one is what it is for.
    pub fn solve_blade_warm(
        &self,
        op: &OperatingPoint,
        azimuth_rad: f64,
        nodes: &mut [NodeState],
    ) -> Result<()> {
        self.solve_blade_from(op, azimuth_rad, nodes, |n| Start::Previous(*n))
    }

    /// As [`solve_blade`](Self::solve_blade) (or, with `warm`, [`solve_blade_warm`]
    /// (Self::solve_blade_warm)) on a hub moving with `motion`, and with `winds`, each node's
    /// free wind `(u, v, w)` at [`node_positions`](Self::node_positions) (m/s: `u` downwind,
    /// `v` to the left looking downwind, `w` up; it replaces the operating point's wind and the
    /// shear).
    pub fn solve_blade_moving(
        &self,
        op: &OperatingPoint,
        azimuth_rad: f64,
        motion: &HubMotion,
        winds: Option<&[[f64; 3]]>,
        nodes: &mut [NodeState],
        warm: bool,
    ) -> Result<()> {
        let start: fn(&NodeState) -> Start = if warm {
            |n| Start::Previous(*n)
        } else {
            |_| Start::Cold
        };
        self.solve_blade_in(op, azimuth_rad, motion, winds, nodes, start)
    }

    /// Solves one blade, each node's search starting from `start(node)`, `node` what its slot
    /// of `nodes` holds.
    fn solve_blade_from(
        &self,
        op: &OperatingPoint,
        azimuth_rad: f64,
        nodes: &mut [NodeState],
        start: fn(&NodeState) -> Start,
    ) -> Result<()> {
        self.solve_blade_in(op, azimuth_rad, &HubMotion::default(), None, nodes, start)
    }

    /// Where each node of a blade at `azimuth_rad` is, relative to the hub: `(y, height)`, m,
    /// `y` to the left looking downwind, the height along the vertical (tilt and precone
    /// included, yaw left out), the positions the shear is taken at.
    pub fn node_positions(&self, azimuth_rad: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
        let (sa, ca) = azimuth_rad.sin_cos();
        let tilt = self.options.tilt_rad.sin_cos();
        let cone = self.options.precone_rad.sin_cos();
        self.sections
            .iter()
            .map(move |sec| (-sa * sec.r_m * cone.1, node_height(sec.r_m, ca, tilt, cone)))
    }

    fn solve_blade_in(
        &self,
        op: &OperatingPoint,
        azimuth_rad: f64,
        motion: &HubMotion,
        winds: Option<&[[f64; 3]]>,
        nodes: &mut [NodeState],
        start: fn(&NodeState) -> Start,
    ) -> Result<()> {
        if nodes.len() != self.sections.len() {
            return Err(BemError::ShapeMismatch {
                what: "node buffer",
                expected: self.sections.len(),
                got: nodes.len(),
            });
        }
        if let Some(w) = winds {
            if w.len() != nodes.len() {
                return Err(BemError::ShapeMismatch {
                    what: "node winds",
                    expected: nodes.len(),
                    got: w.len(),
                });
            }
            for &[u, v, w] in w {
                let u = finite("node wind_speed_m_s", u)?;
                if !(0.0..=MAX_WIND_SPEED_M_S).contains(&u) {
                    return Err(BemError::OutOfRange {
                        name: "node wind_speed_m_s",
                        value: u,
                        expected: "0 to 100 m/s",
                    });
                }
                for (name, c) in [("node lateral wind_m_s", v), ("node vertical wind_m_s", w)] {
                    if finite(name, c)?.abs() > MAX_WIND_SPEED_M_S {
                        return Err(BemError::OutOfRange {
                            name,
                            value: c,
                            expected: "-100 to 100 m/s",
                        });
                    }
                }
            }
        }
        let o = &self.options;
        let (sy, cy) = o.yaw_rad.sin_cos();
        let (st, ct) = o.tilt_rad.sin_cos();
        let (sa, ca) = azimuth_rad.sin_cos();
        let (sc, cc) = o.precone_rad.sin_cos();
        // The motion in the azimuth frame (the hub frame turned by the azimuth about x): the
        // node at r (-sin cone, 0, cos cone) moves at v + omega x r; its inflow loses the part
        // along the blade normal (cos cone, 0, sin cone) and gains it against its motion (-y).
        let moving = !motion.is_still();
        let to_az = |a: [f64; 3]| [a[0], ca * a[1] + sa * a[2], -sa * a[1] + ca * a[2]];
        let (v_az, w_az) = (
            to_az(motion.velocity_m_s),
            to_az(motion.angular_velocity_rad_s),
        );
        for (i, (sec, node)) in self.sections.iter().zip(nodes.iter_mut()).enumerate() {
            // CCBlade's windComponents, without precurve or presweep.
            let x_az = -sec.r_m * sc;
            let z_az = sec.r_m * cc;
            let (mut vx, mut vy) = if let Some(w) = winds {
                // (u, v, w) turned by the yaw, then the tilt, into the hub frame, then about x
                // by the azimuth; its part along the blade normal, and its in-plane part.
                let [u, v, w] = w[i];
                let (yx, yy) = (cy * u + sy * v, cy * v - sy * u);
                let az = to_az([ct * yx - st * w, yy, st * yx + ct * w]);
                (az[0] * cc + az[2] * sc, az[1] + op.rotor_speed_rad_s * z_az)
            } else {
                let v = if o.shear_exp == 0.0 {
                    op.wind_speed_m_s
                } else {
                    let height = node_height(sec.r_m, ca, (st, ct), (sc, cc));
                    op.wind_speed_m_s * (1.0 + height / o.hub_height_m).powf(o.shear_exp)
                };
                (
                    v * ((cy * st * ca + sy * sa) * sc + cy * ct * cc),
                    v * (cy * st * sa - sy * ca) + op.rotor_speed_rad_s * z_az,
                )
            };
            if moving {
                // omega x (x_az, 0, z_az)
                let node_v = [
                    v_az[0] + w_az[1] * z_az,
                    v_az[1] + w_az[2] * x_az - w_az[0] * z_az,
                    v_az[2] - w_az[1] * x_az,
                ];
                vx -= node_v[0] * cc + node_v[2] * sc;
                vy -= node_v[1];
            }
            *node = self.solve_node(i, sec, vx, vy, op, start(node))?;
        }
        Ok(())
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
            let start: fn(&NodeState) -> Start = if j > 0 {
                |n| Start::Neighbour(n.phi_rad)
            } else {
                |_| Start::Cold
            };
            self.solve_blade_from(op, azimuth, scratch, start)?;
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
