//! `WindSeries`: hub-height wind records, generated or read from files (`turbo_plant::wind`).

use std::path::PathBuf;
use std::sync::Arc;

use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use turbo_plant::field_synthesis::FieldSpec;
use turbo_plant::wind::{read_turbsim_bts, FieldReduction, Kaimal, WindSeries as CoreWind};

use super::parse;
use crate::args::{count_u64, count_usize, flag, path, real, real_opt, text, Vector};
use crate::boundary::{core, run};
use crate::errors::shape_error;

/// A hub-height wind record: samples `time` (s, increasing) and `speed` (m/s), 1-D arrays of
/// one length, linear between samples. Also from IEC Kaimal turbulence (`kaimal`), simple
/// shapes (`steady`, `step`, `ramp`) and files (`from_csv`, `from_uniform_wind`,
/// `from_turbsim`).
///
/// Example:
///     >>> from turbo.plant import WindSeries
///     >>> w = WindSeries.kaimal(mean_m_s=10.5, turbulence_class="B", duration_s=600.0, seed=1)
///     >>> round(float(w.speed.mean()), 1), w.at(0.0) > 0
///     (10.5, True)
#[pyclass(module = "turbo.plant", frozen)]
#[derive(Clone)]
pub struct WindSeries {
    pub(super) inner: Arc<CoreWind>,
}

#[pymethods]
impl WindSeries {
    /// IEC 61400-1 Kaimal turbulence (normal turbulence model) about `mean_m_s` (m/s), of IEC
    /// `turbulence_class` "A", "B" or "C", at `hub_height_m` (m; sets the length scale), lasting
    /// `duration_s` and sampled every `dt_s` (s), reproducible from `seed`; with
    /// `match_sigma=True` the record's standard deviation is IEC's sigma1 exactly. With
    /// `rotor_radius_m` (m) it is the rotor-effective wind of a disc of that radius: the point
    /// wind averaged over the disc under IEC's coherence (`kaimal_psd`), its variance lower.
    #[staticmethod]
    #[pyo3(signature = (*, mean_m_s = 10.5, turbulence_class = "B", hub_height_m = 90.0, duration_s = 100.0, dt_s = 0.025, seed = 0, match_sigma = false, rotor_radius_m = None))]
    fn kaimal(
        py: Python<'_>,
        #[pyo3(from_py_with = real)] mean_m_s: f64,
        #[pyo3(from_py_with = text)] turbulence_class: &str,
        #[pyo3(from_py_with = real)] hub_height_m: f64,
        #[pyo3(from_py_with = real)] duration_s: f64,
        #[pyo3(from_py_with = real)] dt_s: f64,
        #[pyo3(from_py_with = count_u64)] seed: u64,
        #[pyo3(from_py_with = flag)] match_sigma: bool,
        #[pyo3(from_py_with = real_opt)] rotor_radius_m: Option<f64>,
    ) -> PyResult<Self> {
        let k = Kaimal {
            mean_m_s,
            class: parse(turbulence_class)?,
            hub_height_m,
            duration_s,
            dt_s,
            match_sigma,
            rotor_radius_m,
        };
        Ok(Self {
            inner: Arc::new(run(py, || k.generate(seed))?),
        })
    }

    /// A full field of IEC 61400-1 (ed. 3) normal turbulence of category `turbulence_class`
    /// (TurbSim's `IECKAI`: Kaimal spectra for u, v and w, IEC's exponential coherence on u),
    /// a square grid of `points` x
    /// `points` over `width_m` centred at `hub_height_m`, at `field_dt_s`, the mean a power law of
    /// exponent `shear_exp` through `mean_m_s` at the hub; the record is the hub point, timed
    /// as InflowWind plays a TurbSim file, `duration_s` long. The same `seed` gives the same
    /// field on every machine.
    #[staticmethod]
    #[pyo3(signature = (*, mean_m_s, duration_s, turbulence_class = "B", hub_height_m = 90.0, width_m = 145.0, points = 13, field_dt_s = 0.05, shear_exp = 0.2, seed = 0))]
    #[allow(clippy::too_many_arguments)] // a field's whole description
    fn iec_field(
        py: Python<'_>,
        #[pyo3(from_py_with = real)] mean_m_s: f64,
        #[pyo3(from_py_with = real)] duration_s: f64,
        #[pyo3(from_py_with = text)] turbulence_class: &str,
        #[pyo3(from_py_with = real)] hub_height_m: f64,
        #[pyo3(from_py_with = real)] width_m: f64,
        #[pyo3(from_py_with = count_usize)] points: usize,
        #[pyo3(from_py_with = real)] field_dt_s: f64,
        #[pyo3(from_py_with = real)] shear_exp: f64,
        #[pyo3(from_py_with = count_u64)] seed: u64,
    ) -> PyResult<Self> {
        let spec = FieldSpec {
            mean_m_s,
            class: parse(turbulence_class)?,
            hub_height_m,
            width_m,
            points,
            dt_s: field_dt_s,
            duration_s,
            shear_exp,
        };
        Ok(Self {
            inner: Arc::new(run(py, || spec.generate(seed))?),
        })
    }

    /// Whether the record carries a full field (a TurbSim file's, or `iec_field`'s).
    #[getter]
    fn has_field(&self) -> bool {
        self.inner.field().is_some()
    }

    /// The full field's `(u, v, w)` at record time `t_s`, `y_m` to the left of the hub (looking
    /// downwind) and `height_m` above it, m/s, as the structural plant's BEM nodes meet it; None
    /// without a field.
    fn field_at(
        &self,
        #[pyo3(from_py_with = real)] t_s: f64,
        #[pyo3(from_py_with = real)] y_m: f64,
        #[pyo3(from_py_with = real)] height_m: f64,
    ) -> Option<(f64, f64, f64)> {
        self.inner.field().map(|f| {
            let [u, v, w] = f.velocity(t_s, y_m, height_m);
            (u, v, w)
        })
    }

    /// A constant wind of `speed_m_s`, m/s.
    #[staticmethod]
    fn steady(#[pyo3(from_py_with = real)] speed_m_s: f64) -> PyResult<Self> {
        Ok(Self {
            inner: Arc::new(core(CoreWind::steady(speed_m_s))?),
        })
    }

    /// `before_m_s` until `at_s`, then `after_m_s`.
    #[staticmethod]
    fn step(
        #[pyo3(from_py_with = real)] before_m_s: f64,
        #[pyo3(from_py_with = real)] after_m_s: f64,
        #[pyo3(from_py_with = real)] at_s: f64,
    ) -> PyResult<Self> {
        Ok(Self {
            inner: Arc::new(core(CoreWind::step(before_m_s, after_m_s, at_s))?),
        })
    }

    /// `start_m_s` until `start_s`, linear to `end_m_s` at `end_s`.
    #[staticmethod]
    fn ramp(
        #[pyo3(from_py_with = real)] start_m_s: f64,
        #[pyo3(from_py_with = real)] end_m_s: f64,
        #[pyo3(from_py_with = real)] start_s: f64,
        #[pyo3(from_py_with = real)] end_s: f64,
    ) -> PyResult<Self> {
        Ok(Self {
            inner: Arc::new(core(CoreWind::ramp(start_m_s, end_m_s, start_s, end_s))?),
        })
    }

    #[new]
    fn new(time: Vector<'_>, speed: Vector<'_>) -> PyResult<Self> {
        let t = time
            .as_slice()
            .map_err(|_| shape_error("time must be a contiguous 1-D float64 array"))?
            .to_vec();
        let u = speed
            .as_slice()
            .map_err(|_| shape_error("speed must be a contiguous 1-D float64 array"))?
            .to_vec();
        Ok(Self {
            inner: Arc::new(core(CoreWind::new(t, u))?),
        })
    }

    /// Reads `path`, a CSV with `time_s, wind_speed_m_s` columns.
    #[staticmethod]
    fn from_csv(py: Python<'_>, #[pyo3(from_py_with = path)] path: PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: Arc::new(run(py, || CoreWind::read_csv(&path))?),
        })
    }

    /// Reads `path`, an OpenFAST/InflowWind uniform-wind file (`.hh`, `.wnd`): its time and
    /// speed columns.
    #[staticmethod]
    fn from_uniform_wind(
        py: Python<'_>,
        #[pyo3(from_py_with = path)] path: PathBuf,
    ) -> PyResult<Self> {
        Ok(Self {
            inner: Arc::new(run(py, || CoreWind::read_uniform_wind(&path))?),
        })
    }

    /// Reads `path`, a TurbSim `.bts` full field, reduced to the hub point, or (with
    /// `disc_radius_m`, m) the rotor-effective speed: the root mean square of `u` over the grid
    /// points within that radius of the hub (thrust and torque scale with `u^2`). With `inflowwind_time` (default), timed as OpenFAST's InflowWind
    /// plays the file: the rotor starts at the grid's middle, so slice `k` reaches it at
    /// `k dt - W / (2 U)`, W the grid's width and U its mean hub speed (6.9 s for a 145-m grid
    /// at 10.5 m/s); else at `k dt`. The record carries the field, which the structural
    /// plant's BEM nodes meet where they are.
    #[staticmethod]
    #[pyo3(signature = (path, *, disc_radius_m = None, inflowwind_time = true))]
    fn from_turbsim(
        py: Python<'_>,
        #[pyo3(from_py_with = path)] path: PathBuf,
        #[pyo3(from_py_with = real_opt)] disc_radius_m: Option<f64>,
        inflowwind_time: bool,
    ) -> PyResult<Self> {
        let red = disc_radius_m.map_or(FieldReduction::HubPoint, |radius_m| {
            FieldReduction::RotorEffective { radius_m }
        });
        Ok(Self {
            inner: Arc::new(run(py, || read_turbsim_bts(&path, red, inflowwind_time))?),
        })
    }

    /// Sample times, s.
    #[getter]
    fn time<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.times().to_vec().into_pyarray(py)
    }

    /// Sample speeds, m/s.
    #[getter]
    fn speed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.speeds().to_vec().into_pyarray(py)
    }

    /// Speed at time `t_s` (linear between samples, held outside).
    fn at(&self, #[pyo3(from_py_with = real)] t_s: f64) -> f64 {
        self.inner.at(t_s)
    }
}

/// IEC 61400-1's one-sided Kaimal spectrum of the longitudinal wind at `f_hz` (Hz, finite and
/// >= 0), in (m/s)^2/Hz: `S(f) = 4 sigma^2 (L/V) / (1 + 6 f L/V)^(5/3)`, with the normal
/// turbulence model's `sigma = I_ref (0.75 V + 5.6 m/s)` for `turbulence_class` ("A", "B" or
/// "C"), `L = 8.1 * 0.7 min(hub_height_m, 60 m)` and `V = mean_m_s` (1 to 50 m/s). It is the
/// spectrum `WindSeries.kaimal` synthesises. With `rotor_radius_m` (m, 0.1 to 500) it is the
/// rotor-effective wind's: `S(f)` times the mean over every pair of points of the rotor disc of
/// IEC 61400-1's coherence `exp(-12 sqrt((f r / V)^2 + (0.12 r / L)^2))` at their distance
/// `r`, which falls with frequency and with the radius.
///
/// Example:
///     >>> import numpy as np
///     >>> from turbo.plant import kaimal_psd
///     >>> s = kaimal_psd(np.array([0.0, 0.1, 1.0]), mean_m_s=10.5)
///     >>> bool(s[0] > s[1] > s[2] > 0.0)
///     True
#[pyfunction]
#[pyo3(signature = (f_hz, *, mean_m_s, turbulence_class = "B", hub_height_m = 90.0, rotor_radius_m = None))]
pub fn kaimal_psd<'py>(
    py: Python<'py>,
    f_hz: Vector<'py>,
    #[pyo3(from_py_with = real)] mean_m_s: f64,
    #[pyo3(from_py_with = text)] turbulence_class: &str,
    #[pyo3(from_py_with = real)] hub_height_m: f64,
    #[pyo3(from_py_with = real_opt)] rotor_radius_m: Option<f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let k = Kaimal {
        mean_m_s,
        class: parse(turbulence_class)?,
        hub_height_m,
        duration_s: 0.0,
        dt_s: 0.0,
        match_sigma: false,
        rotor_radius_m,
    };
    let f = f_hz
        .as_slice()
        .map_err(|_| shape_error("f_hz must be a contiguous 1-D float64 array"))?;
    Ok(core(k.spectrum(f))?.into_pyarray(py))
}
