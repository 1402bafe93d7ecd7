//! Bindings of `turbo-bem`: `Airfoil`, `Rotor`, `OperatingPoint`, `BladeLoads`, `CpSurface`.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayLikeDyn, PyArrayMethods,
    PyReadonlyArray1, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple};
use turbo_bem as core_bem;
use turbo_bem::{BemError, BemOptions, NodeState, PolarFit, RotorTotals};

use crate::boundary::{core, run};
use crate::errors::{config_error, shape_error, CoreError};

// ---------------------------------------------------------------------------------------------
// Argument helpers

fn polar_fit(name: &str) -> PyResult<PolarFit> {
    match name {
        "smoothing" | "ccblade" => Ok(PolarFit::CCBLADE),
        "linear" => Ok(PolarFit::Linear),
        "cubic" => Ok(PolarFit::Cubic),
        other => Err(config_error(format!(
            "polar_fit must be 'smoothing', 'cubic' or 'linear', got {other:?}"
        ))),
    }
}

fn slice<'a>(name: &str, a: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
    a.as_slice().map_err(|_| {
        shape_error(format!(
            "{name} must be a contiguous 1-D float64 array (np.ascontiguousarray makes one)"
        ))
    })
}

const OPTION_NAMES: [&str; 12] = [
    "tip_loss",
    "hub_loss",
    "wake_rotation",
    "use_cd",
    "precone_deg",
    "tilt_deg",
    "yaw_deg",
    "shear_exp",
    "hub_height",
    "n_sectors",
    "air_density",
    "dynamic_viscosity",
];

/// Applies keyword options onto `base`; unknown names raise `ConfigError`.
fn apply_options(base: BemOptions, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<BemOptions> {
    let mut o = base;
    let Some(kwargs) = kwargs else { return Ok(o) };
    for (k, v) in kwargs.iter() {
        let key: String = k.extract()?;
        let num = |v: &Bound<'_, PyAny>| -> PyResult<f64> {
            v.extract::<f64>()
                .map_err(|_| config_error(format!("option {key} must be a number")))
        };
        let flag = |v: &Bound<'_, PyAny>| -> PyResult<bool> {
            v.extract::<bool>()
                .map_err(|_| config_error(format!("option {key} must be True or False")))
        };
        match key.as_str() {
            "tip_loss" => o.tip_loss = flag(&v)?,
            "hub_loss" => o.hub_loss = flag(&v)?,
            "wake_rotation" => o.wake_rotation = flag(&v)?,
            "use_cd" => o.use_cd = flag(&v)?,
            "precone_deg" => o.precone_rad = num(&v)?.to_radians(),
            "tilt_deg" => o.tilt_rad = num(&v)?.to_radians(),
            "yaw_deg" => o.yaw_rad = num(&v)?.to_radians(),
            "shear_exp" => o.shear_exp = num(&v)?,
            "hub_height" => o.hub_height_m = num(&v)?,
            "n_sectors" => {
                o.n_sectors =
                    if v.is_none() {
                        None
                    } else {
                        let n: i64 = v.extract().map_err(|_| {
                            config_error("option n_sectors must be an integer or None")
                        })?;
                        Some(usize::try_from(n).map_err(|_| {
                            config_error(format!("n_sectors must be >= 1, got {n}"))
                        })?)
                    }
            }
            "air_density" => o.air_density_kg_m3 = num(&v)?,
            "dynamic_viscosity" => o.dynamic_viscosity_pa_s = num(&v)?,
            other => {
                return Err(config_error(format!(
                    "unknown BEM option {other:?}; known options: {}",
                    OPTION_NAMES.join(", ")
                )))
            }
        }
    }
    Ok(o)
}

fn options_dict<'py>(py: Python<'py>, o: &BemOptions) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("tip_loss", o.tip_loss)?;
    d.set_item("hub_loss", o.hub_loss)?;
    d.set_item("wake_rotation", o.wake_rotation)?;
    d.set_item("use_cd", o.use_cd)?;
    d.set_item("precone_deg", o.precone_rad.to_degrees())?;
    d.set_item("tilt_deg", o.tilt_rad.to_degrees())?;
    d.set_item("yaw_deg", o.yaw_rad.to_degrees())?;
    d.set_item("shear_exp", o.shear_exp)?;
    d.set_item("hub_height", o.hub_height_m)?;
    d.set_item("n_sectors", o.n_sectors)?;
    d.set_item("air_density", o.air_density_kg_m3)?;
    d.set_item("dynamic_viscosity", o.dynamic_viscosity_pa_s)?;
    Ok(d)
}

fn nodes_frame<'py>(
    py: Python<'py>,
    radius: &[f64],
    nodes: &[NodeState],
) -> PyResult<Bound<'py, PyAny>> {
    let col = |f: fn(&NodeState) -> f64| nodes.iter().map(f).collect::<Vec<f64>>().into_pyarray(py);
    let d = PyDict::new(py);
    d.set_item("r", radius.to_vec().into_pyarray(py))?;
    d.set_item("alpha_deg", col(|n| n.alpha_rad.to_degrees()))?;
    d.set_item("phi_deg", col(|n| n.phi_rad.to_degrees()))?;
    d.set_item("a", col(|n| n.a))?;
    d.set_item("ap", col(|n| n.ap))?;
    d.set_item("cl", col(|n| n.cl))?;
    d.set_item("cd", col(|n| n.cd))?;
    d.set_item("w", col(|n| n.w_m_s))?;
    d.set_item("re", col(|n| n.reynolds))?;
    d.set_item("np", col(|n| n.np_n_m))?;
    d.set_item("tp", col(|n| n.tp_n_m))?;
    d.set_item("loss_factor", col(|n| n.loss_factor))?;
    d.set_item(
        "converged",
        nodes.iter().map(|n| n.converged).collect::<Vec<bool>>(),
    )?;
    py.import("polars")?.getattr("DataFrame")?.call1((d,))
}

// ---------------------------------------------------------------------------------------------
// Airfoil

/// A fitted airfoil polar (one or more tables over Reynolds number), full-circle in alpha.
#[pyclass(module = "turbo.bem", frozen)]
pub struct Airfoil {
    inner: Arc<core_bem::Airfoil>,
}

#[pymethods]
impl Airfoil {
    /// Reads an AeroDyn 15, AeroDyn 13 or CSV (`alpha_deg, cl, cd[, cm]`) polar file.
    #[staticmethod]
    #[pyo3(signature = (path, *, polar_fit = "smoothing", cd_max = 1.29))]
    fn from_file(py: Python<'_>, path: PathBuf, polar_fit: &str, cd_max: f64) -> PyResult<Self> {
        let fit = self::polar_fit(polar_fit)?;
        let inner = run(py, || {
            let tables = core_bem::airfoil_io::read_polar_file(&path)?;
            let name = path.file_stem().map_or_else(
                || path.display().to_string(),
                |s| s.to_string_lossy().into_owned(),
            );
            core_bem::Airfoil::new(&name, tables, fit, core_bem::Viterna { cd_max })
        })?;
        Ok(Self {
            inner: Arc::new(inner),
        })
    }

    /// An airfoil from one table; angles in degrees.
    #[staticmethod]
    #[pyo3(signature = (alpha_deg, cl, cd, cm = None, *, reynolds = None, name = "airfoil", polar_fit = "smoothing", cd_max = 1.29))]
    fn from_table(
        py: Python<'_>,
        alpha_deg: PyReadonlyArray1<'_, f64>,
        cl: PyReadonlyArray1<'_, f64>,
        cd: PyReadonlyArray1<'_, f64>,
        cm: Option<PyReadonlyArray1<'_, f64>>,
        reynolds: Option<f64>,
        name: &str,
        polar_fit: &str,
        cd_max: f64,
    ) -> PyResult<Self> {
        let fit = self::polar_fit(polar_fit)?;
        let alpha_rad: Vec<f64> = slice("alpha_deg", &alpha_deg)?
            .iter()
            .map(|a| a.to_radians())
            .collect();
        let n = alpha_rad.len();
        let table = core_bem::PolarTable {
            reynolds,
            alpha_rad,
            cl: slice("cl", &cl)?.to_vec(),
            cd: slice("cd", &cd)?.to_vec(),
            cm: match &cm {
                Some(c) => slice("cm", c)?.to_vec(),
                None => vec![0.0; n],
            },
        };
        let inner = run(py, || {
            core_bem::Airfoil::new(name, vec![table], fit, core_bem::Viterna { cd_max })
        })?;
        Ok(Self {
            inner: Arc::new(inner),
        })
    }

    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    #[getter]
    fn polar_fit(&self) -> &'static str {
        self.inner.fit().name()
    }

    /// `(cl, cd, cm)` arrays at `alpha_deg` (any shape) and Reynolds number `reynolds`.
    #[pyo3(signature = (alpha_deg, reynolds = 1.0e6))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        alpha_deg: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        reynolds: f64,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let shape = alpha_deg.shape().to_vec();
        let a = alpha_deg.as_array();
        let mut out = [
            Vec::with_capacity(a.len()),
            Vec::with_capacity(a.len()),
            Vec::with_capacity(a.len()),
        ];
        for &x in &a {
            if !x.is_finite() {
                return Err(CoreError::Bem(BemError::NonFinite {
                    name: "alpha_deg",
                    value: x,
                })
                .into());
            }
            let c = self.inner.coefficients(x.to_radians(), reynolds);
            for k in 0..3 {
                out[k].push(c[k]);
            }
        }
        let [cl, cd, cm] = out;
        let to = |v: Vec<f64>| -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
            v.into_pyarray(py).reshape(shape.clone())
        };
        PyTuple::new(py, [to(cl)?, to(cd)?, to(cm)?])
    }

    /// The full-circle tables behind the fit, as dicts of `alpha_deg`, `cl`, `cd`, `cm`, `reynolds`.
    fn tables<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .tables()
            .iter()
            .map(|t| {
                let d = PyDict::new(py);
                d.set_item(
                    "alpha_deg",
                    t.alpha_rad
                        .iter()
                        .map(|a| a.to_degrees())
                        .collect::<Vec<_>>()
                        .into_pyarray(py),
                )?;
                d.set_item("cl", t.cl.clone().into_pyarray(py))?;
                d.set_item("cd", t.cd.clone().into_pyarray(py))?;
                d.set_item("cm", t.cm.clone().into_pyarray(py))?;
                d.set_item("reynolds", t.reynolds)?;
                Ok(d)
            })
            .collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Airfoil({:?}, tables={}, polar_fit={:?})",
            self.inner.name(),
            self.inner.tables().len(),
            self.inner.fit().name()
        )
    }
}

// ---------------------------------------------------------------------------------------------
// Rotor

/// A wind-turbine rotor solved with Blade Element Momentum theory (Ning's guaranteed-convergence
/// method with CCBlade's options). SI units; angles in degrees at this interface.
#[pyclass(module = "turbo.bem", frozen)]
pub struct Rotor {
    inner: Arc<core_bem::Rotor>,
}

#[pymethods]
impl Rotor {
    /// A rotor from blade stations. `airfoil_index[i]` selects the airfoil of station `i`.
    #[new]
    #[pyo3(signature = (r, chord, twist_deg, airfoils, airfoil_index, *, hub_radius, tip_radius, n_blades = 3, **options))]
    fn new(
        py: Python<'_>,
        r: PyReadonlyArray1<'_, f64>,
        chord: PyReadonlyArray1<'_, f64>,
        twist_deg: PyReadonlyArray1<'_, f64>,
        airfoils: Vec<PyRef<'_, Airfoil>>,
        airfoil_index: Vec<usize>,
        hub_radius: f64,
        tip_radius: f64,
        n_blades: usize,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let opts = apply_options(core_bem::nrel5mw::default_options(), options)?;
        let (r, chord, twist) = (
            slice("r", &r)?,
            slice("chord", &chord)?,
            slice("twist_deg", &twist_deg)?,
        );
        let n = r.len();
        for (what, len) in [
            ("chord length vs r", chord.len()),
            ("twist_deg length vs r", twist.len()),
            ("airfoil_index length vs r", airfoil_index.len()),
        ] {
            if len != n {
                return core(Err(BemError::ShapeMismatch {
                    what,
                    expected: n,
                    got: len,
                }));
            }
        }
        let sections = (0..n)
            .map(|i| core_bem::Section {
                r_m: r[i],
                chord_m: chord[i],
                twist_rad: twist[i].to_radians(),
                airfoil: airfoil_index[i],
            })
            .collect();
        let foils: Vec<core_bem::Airfoil> = airfoils.iter().map(|a| (*a.inner).clone()).collect();
        let inner = run(py, || {
            core_bem::Rotor::new(sections, foils, hub_radius, tip_radius, n_blades, opts)
        })?;
        Ok(Self {
            inner: Arc::new(inner),
        })
    }

    /// The NREL 5-MW rotor (17 stations, 8 polars), shipped with turbo.
    #[staticmethod]
    #[pyo3(signature = (*, polar_fit = "smoothing", **options))]
    fn nrel5mw(
        py: Python<'_>,
        polar_fit: &str,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let fit = self::polar_fit(polar_fit)?;
        let opts = apply_options(core_bem::nrel5mw::default_options(), options)?;
        let inner = run(py, || core_bem::Rotor::nrel5mw(opts, fit))?;
        Ok(Self {
            inner: Arc::new(inner),
        })
    }

    /// A rotor from an AeroDyn 15 blade file and the airfoil files its `BlAFID` column indexes.
    #[staticmethod]
    #[pyo3(signature = (blade_file, airfoil_files, *, hub_radius, n_blades = 3, polar_fit = "smoothing", cd_max = 1.29, **options))]
    fn from_aerodyn(
        py: Python<'_>,
        blade_file: PathBuf,
        airfoil_files: Vec<PathBuf>,
        hub_radius: f64,
        n_blades: usize,
        polar_fit: &str,
        cd_max: f64,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let fit = self::polar_fit(polar_fit)?;
        let opts = apply_options(BemOptions::default(), options)?;
        let inner = run(py, || {
            core_bem::Rotor::from_aerodyn(
                &blade_file,
                &airfoil_files,
                hub_radius,
                n_blades,
                fit,
                core_bem::Viterna { cd_max },
                opts,
            )
        })?;
        Ok(Self {
            inner: Arc::new(inner),
        })
    }

    /// The same blade with some options changed.
    #[pyo3(signature = (**options))]
    fn with_options(&self, options: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let opts = apply_options(*self.inner.options(), options)?;
        Ok(Self {
            inner: Arc::new(core(self.inner.with_options(opts))?),
        })
    }

    /// Solver options as a dict (the keyword names the constructors take).
    #[getter]
    fn options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        options_dict(py, self.inner.options())
    }

    /// Rotor radius in the rotor plane (tip radius times cos(precone)), m.
    #[getter]
    fn radius(&self) -> f64 {
        self.inner.radius_m()
    }

    #[getter]
    fn hub_radius(&self) -> f64 {
        self.inner.hub_radius_m()
    }

    #[getter]
    fn tip_radius(&self) -> f64 {
        self.inner.tip_radius_m()
    }

    #[getter]
    fn n_blades(&self) -> usize {
        self.inner.n_blades()
    }

    #[getter]
    fn n_sectors(&self) -> usize {
        self.inner.options().sectors()
    }

    /// Station radii, m.
    #[getter]
    fn r<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner
            .sections()
            .iter()
            .map(|s| s.r_m)
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }

    #[getter]
    fn chord<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner
            .sections()
            .iter()
            .map(|s| s.chord_m)
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }

    #[getter]
    fn twist_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner
            .sections()
            .iter()
            .map(|s| s.twist_rad.to_degrees())
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }

    #[getter]
    fn airfoils(&self) -> Vec<Airfoil> {
        self.inner
            .airfoils()
            .iter()
            .map(|a| Airfoil {
                inner: Arc::new(a.clone()),
            })
            .collect()
    }

    /// Solves one operating point: wind speed (m/s), rotor speed (rad/s), pitch (deg).
    #[pyo3(signature = (wind_speed, rotor_speed, pitch_deg = 0.0))]
    fn evaluate(
        &self,
        wind_speed: f64,
        rotor_speed: f64,
        pitch_deg: f64,
    ) -> PyResult<OperatingPoint> {
        let op = core_bem::OperatingPoint {
            wind_speed_m_s: wind_speed,
            rotor_speed_rad_s: rotor_speed,
            pitch_rad: pitch_deg.to_radians(),
        };
        let (totals, nodes) = core(self.inner.evaluate(&op))?;
        Ok(OperatingPoint {
            rotor: Arc::clone(&self.inner),
            totals,
            nodes,
            frame: PyOnceLock::new(),
        })
    }

    /// Solves many operating points in parallel; returns a dict of 1-D arrays
    /// (power, thrust, torque, cp, ct, cq, flap_moment, edge_moment).
    fn evaluate_many<'py>(
        &self,
        py: Python<'py>,
        wind_speed: PyReadonlyArray1<'py, f64>,
        rotor_speed: PyReadonlyArray1<'py, f64>,
        pitch_deg: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (u, w, p) = (
            slice("wind_speed", &wind_speed)?,
            slice("rotor_speed", &rotor_speed)?,
            slice("pitch_deg", &pitch_deg)?,
        );
        let n = u.len();
        for (what, len) in [
            ("rotor_speed length vs wind_speed", w.len()),
            ("pitch_deg length vs wind_speed", p.len()),
        ] {
            if len != n {
                return core(Err(BemError::ShapeMismatch {
                    what,
                    expected: n,
                    got: len,
                }));
            }
        }
        let ops: Vec<_> = (0..n)
            .map(|i| core_bem::OperatingPoint {
                wind_speed_m_s: u[i],
                rotor_speed_rad_s: w[i],
                pitch_rad: p[i].to_radians(),
            })
            .collect();
        let rotor = Arc::clone(&self.inner);
        let totals = run(py, move || rotor.totals_many(&ops))?;
        let d = PyDict::new(py);
        let col = |f: fn(&RotorTotals) -> f64| {
            totals.iter().map(f).collect::<Vec<f64>>().into_pyarray(py)
        };
        d.set_item("power", col(|t| t.power_w))?;
        d.set_item("thrust", col(|t| t.thrust_n))?;
        d.set_item("torque", col(|t| t.torque_nm))?;
        d.set_item("cp", col(|t| t.cp))?;
        d.set_item("ct", col(|t| t.ct))?;
        d.set_item("cq", col(|t| t.cq))?;
        d.set_item("flap_moment", col(|t| t.flap_moment_nm))?;
        d.set_item("edge_moment", col(|t| t.edge_moment_nm))?;
        Ok(d)
    }

    /// One blade at `azimuth_deg` (0 = pointing up), with its force in the hub frame.
    #[pyo3(signature = (wind_speed, rotor_speed, pitch_deg = 0.0, azimuth_deg = 0.0))]
    fn blade_loads(
        &self,
        wind_speed: f64,
        rotor_speed: f64,
        pitch_deg: f64,
        azimuth_deg: f64,
    ) -> PyResult<BladeLoads> {
        let op = core_bem::OperatingPoint {
            wind_speed_m_s: wind_speed,
            rotor_speed_rad_s: rotor_speed,
            pitch_rad: pitch_deg.to_radians(),
        };
        let inner = core(self.inner.blade_loads(&op, azimuth_deg.to_radians()))?;
        Ok(BladeLoads {
            rotor: Arc::clone(&self.inner),
            inner,
        })
    }

    /// Cp/Ct/Cq over a (tsr, pitch_deg) grid at `wind_speed`, computed in parallel.
    #[pyo3(signature = (tsr, pitch_deg, *, wind_speed = 10.5))]
    fn surface(
        &self,
        py: Python<'_>,
        tsr: PyReadonlyArray1<'_, f64>,
        pitch_deg: PyReadonlyArray1<'_, f64>,
        wind_speed: f64,
    ) -> PyResult<CpSurface> {
        let tsr = slice("tsr", &tsr)?.to_vec();
        let pitch: Vec<f64> = slice("pitch_deg", &pitch_deg)?
            .iter()
            .map(|d| d.to_radians())
            .collect();
        let rotor = Arc::clone(&self.inner);
        let inner = run(py, move || {
            core_bem::CpSurface::compute(&rotor, &tsr, &pitch, wind_speed)
        })?;
        Ok(CpSurface { inner })
    }

    fn __repr__(&self) -> String {
        format!(
            "Rotor(stations={}, hub_radius={}, tip_radius={}, n_blades={}, n_sectors={})",
            self.inner.sections().len(),
            self.inner.hub_radius_m(),
            self.inner.tip_radius_m(),
            self.inner.n_blades(),
            self.inner.options().sectors()
        )
    }
}

// ---------------------------------------------------------------------------------------------
// Results

/// The solution at one operating point: rotor totals (averaged over azimuth sectors) and the
/// reference blade's nodes at azimuth 0.
#[pyclass(module = "turbo.bem", frozen)]
pub struct OperatingPoint {
    rotor: Arc<core_bem::Rotor>,
    totals: RotorTotals,
    nodes: Vec<NodeState>,
    frame: PyOnceLock<Py<PyAny>>,
}

#[pymethods]
impl OperatingPoint {
    /// Aerodynamic power, W.
    #[getter]
    fn power(&self) -> f64 {
        self.totals.power_w
    }
    /// Rotor thrust, N.
    #[getter]
    fn thrust(&self) -> f64 {
        self.totals.thrust_n
    }
    /// Aerodynamic torque, N m.
    #[getter]
    fn torque(&self) -> f64 {
        self.totals.torque_nm
    }
    #[getter]
    fn cp(&self) -> f64 {
        self.totals.cp
    }
    #[getter]
    fn ct(&self) -> f64 {
        self.totals.ct
    }
    #[getter]
    fn cq(&self) -> f64 {
        self.totals.cq
    }
    /// Blade-root flapwise moment of one blade (sector mean), N m.
    #[getter]
    fn flap_moment(&self) -> f64 {
        self.totals.flap_moment_nm
    }
    /// Blade-root edgewise moment of one blade (sector mean), N m.
    #[getter]
    fn edge_moment(&self) -> f64 {
        self.totals.edge_moment_nm
    }
    /// Per-node state and loads of the reference blade at azimuth 0, as a polars DataFrame
    /// (built on first access): r [m], alpha_deg, phi_deg, a, ap, cl, cd, w [m/s], re,
    /// np and tp [N/m], loss_factor, converged.
    #[getter]
    fn nodes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let frame = self.frame.get_or_try_init(py, || {
            let r: Vec<f64> = self.rotor.sections().iter().map(|s| s.r_m).collect();
            nodes_frame(py, &r, &self.nodes).map(Bound::unbind)
        })?;
        Ok(frame.bind(py).clone())
    }

    fn __repr__(&self) -> String {
        format!(
            "OperatingPoint(power={:.1}, thrust={:.1}, cp={:.5}, ct={:.5})",
            self.totals.power_w, self.totals.thrust_n, self.totals.cp, self.totals.ct
        )
    }
}

/// One blade's loads at one azimuth.
#[pyclass(module = "turbo.bem", frozen)]
pub struct BladeLoads {
    rotor: Arc<core_bem::Rotor>,
    inner: core_bem::BladeLoads,
}

#[pymethods]
impl BladeLoads {
    #[getter]
    fn azimuth_deg(&self) -> f64 {
        self.inner.azimuth_rad.to_degrees()
    }
    /// The blade's force in the hub frame `(Fx, Fy, Fz)`, N: x downwind along the shaft, z up at
    /// azimuth 0, y completing a right-handed frame.
    #[getter]
    fn hub_force<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.hub_force_n.to_vec().into_pyarray(py)
    }
    /// Torque of this blade about the shaft, N m.
    #[getter]
    fn torque(&self) -> f64 {
        self.inner.integrals.torque_nm
    }
    /// Axial force of this blade, N.
    #[getter]
    fn thrust(&self) -> f64 {
        self.inner.integrals.axial_n
    }
    #[getter]
    fn flap_moment(&self) -> f64 {
        self.inner.integrals.flap_moment_nm
    }
    #[getter]
    fn edge_moment(&self) -> f64 {
        self.inner.integrals.edge_moment_nm
    }
    /// Per-node state and loads, as in `OperatingPoint.nodes`.
    #[getter]
    fn nodes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let r: Vec<f64> = self.rotor.sections().iter().map(|s| s.r_m).collect();
        nodes_frame(py, &r, &self.inner.nodes)
    }
}

/// Cp, Ct and Cq over a (tsr, pitch) grid, with bilinear lookup and ROSCO's text format.
#[pyclass(module = "turbo.bem", frozen)]
pub struct CpSurface {
    inner: core_bem::CpSurface,
}

fn grid<'py>(
    py: Python<'py>,
    v: &[f64],
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    v.to_vec().into_pyarray(py).reshape([rows, cols])
}

impl CpSurface {
    fn lookup_channel<'py>(
        &self,
        py: Python<'py>,
        tsr: &PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        pitch_deg: &PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<(Vec<usize>, [Vec<f64>; 3])> {
        if tsr.shape() != pitch_deg.shape() {
            return core(Err(BemError::ShapeMismatch {
                what: "pitch_deg size vs tsr size (shapes must match)",
                expected: tsr.len(),
                got: pitch_deg.len(),
            }));
        }
        let shape = tsr.shape().to_vec();
        let t: Vec<f64> = tsr.as_array().iter().copied().collect();
        let p: Vec<f64> = pitch_deg
            .as_array()
            .iter()
            .map(|d| d.to_radians())
            .collect();
        let n = t.len();
        let (mut cp, mut ct, mut cq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let s = &self.inner;
        run(py, || s.lookup_into(&t, &p, &mut cp, &mut ct, &mut cq))?;
        Ok((shape, [cp, ct, cq]))
    }
}

#[pymethods]
impl CpSurface {
    /// A surface from tables of shape `(len(tsr), len(pitch_deg))`.
    #[new]
    #[pyo3(signature = (tsr, pitch_deg, cp, ct, cq, *, wind_speed = 10.5))]
    fn new(
        tsr: PyReadonlyArray1<'_, f64>,
        pitch_deg: PyReadonlyArray1<'_, f64>,
        cp: numpy::PyReadonlyArray2<'_, f64>,
        ct: numpy::PyReadonlyArray2<'_, f64>,
        cq: numpy::PyReadonlyArray2<'_, f64>,
        wind_speed: f64,
    ) -> PyResult<Self> {
        let flat = |a: &numpy::PyReadonlyArray2<'_, f64>| -> Vec<f64> {
            a.as_array().iter().copied().collect()
        };
        let (nt, np) = (tsr.len(), pitch_deg.len());
        for (what, a) in [
            ("cp rows vs len(tsr)", &cp),
            ("ct rows vs len(tsr)", &ct),
            ("cq rows vs len(tsr)", &cq),
        ] {
            if a.shape()[0] != nt || a.shape()[1] != np {
                return core(Err(BemError::ShapeMismatch {
                    what,
                    expected: nt * np,
                    got: a.len(),
                }));
            }
        }
        let inner = core(core_bem::CpSurface::new(
            slice("tsr", &tsr)?.to_vec(),
            slice("pitch_deg", &pitch_deg)?
                .iter()
                .map(|d| d.to_radians())
                .collect(),
            wind_speed,
            flat(&cp),
            flat(&ct),
            flat(&cq),
            vec![],
        ))?;
        Ok(Self { inner })
    }

    /// Reads ROSCO's `Cp_Ct_Cq.*.txt` format.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: run(py, || core_bem::CpSurface::load(&path))?,
        })
    }

    /// Writes ROSCO's `Cp_Ct_Cq.*.txt` format, with the solver options in the header.
    #[pyo3(signature = (path, *, turbine_name = "NREL-5MW"))]
    fn save(&self, py: Python<'_>, path: PathBuf, turbine_name: &str) -> PyResult<()> {
        let s = &self.inner;
        run(py, || s.save(&path, turbine_name))
    }

    #[getter]
    fn tsr<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.tsr().to_vec().into_pyarray(py)
    }
    #[getter]
    fn pitch_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner
            .pitch_rad()
            .iter()
            .map(|p| p.to_degrees())
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }
    #[getter]
    fn wind_speed(&self) -> f64 {
        self.inner.wind_speed_m_s()
    }
    #[getter]
    fn cp<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        grid(
            py,
            self.inner.cp(),
            self.inner.tsr().len(),
            self.inner.pitch_rad().len(),
        )
    }
    #[getter]
    fn ct<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        grid(
            py,
            self.inner.ct(),
            self.inner.tsr().len(),
            self.inner.pitch_rad().len(),
        )
    }
    #[getter]
    fn cq<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        grid(
            py,
            self.inner.cq(),
            self.inner.tsr().len(),
            self.inner.pitch_rad().len(),
        )
    }
    /// Provenance lines (solver and options).
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.inner.notes().to_vec()
    }
    /// Grid maximum `(cp, tsr, pitch_deg)`.
    #[getter]
    fn cp_max(&self) -> (f64, f64, f64) {
        let (cp, t, p) = self.inner.cp_max();
        (cp, t, p.to_degrees())
    }

    /// Bilinear `(cp, ct, cq)` at `tsr` and `pitch_deg` (arrays of one shape, or scalars);
    /// points outside the grid take the nearest edge value.
    fn lookup<'py>(
        &self,
        py: Python<'py>,
        tsr: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        pitch_deg: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (shape, [cp, ct, cq]) = self.lookup_channel(py, &tsr, &pitch_deg)?;
        let to = |v: Vec<f64>| -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
            v.into_pyarray(py).reshape(shape.clone())
        };
        PyTuple::new(py, [to(cp)?, to(ct)?, to(cq)?])
    }

    /// Bilinear Cp at `tsr`, `pitch_deg`.
    fn cp_at<'py>(
        &self,
        py: Python<'py>,
        tsr: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        pitch_deg: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (shape, [cp, _, _]) = self.lookup_channel(py, &tsr, &pitch_deg)?;
        cp.into_pyarray(py).reshape(shape)
    }

    /// Bilinear Ct at `tsr`, `pitch_deg`.
    fn ct_at<'py>(
        &self,
        py: Python<'py>,
        tsr: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        pitch_deg: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (shape, [_, ct, _]) = self.lookup_channel(py, &tsr, &pitch_deg)?;
        ct.into_pyarray(py).reshape(shape)
    }

    /// Bilinear Cq at `tsr`, `pitch_deg`.
    fn cq_at<'py>(
        &self,
        py: Python<'py>,
        tsr: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        pitch_deg: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (shape, [_, _, cq]) = self.lookup_channel(py, &tsr, &pitch_deg)?;
        cq.into_pyarray(py).reshape(shape)
    }

    fn __repr__(&self) -> String {
        let (cp, t, p) = self.inner.cp_max();
        format!(
            "CpSurface({} tsr x {} pitch, cp_max={cp:.4} at tsr={t}, pitch={:.2} deg)",
            self.inner.tsr().len(),
            self.inner.pitch_rad().len(),
            p.to_degrees()
        )
    }
}
