//! Bindings of the native controllers: `NativePolicy`, a batch of controllers (made by
//! `turbo_plant::controller::NativeController`) acting on observation arrays from Python.

use std::sync::Arc;

use numpy::{IntoPyArray, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::prelude::*;
use turbo_plant::controller::{normalised_action, Controller, Measurement};
use turbo_plant::env::EnvConfig;

use crate::args::{Count, Fixed, Matrix};
use crate::boundary::{core, guard, matrix};
use crate::errors::{config_error, shape_error};
use crate::plant::EnvSpec;

/// A native controller per sub-env ("baseline", "pi" or "linear"), acting on observation
/// arrays `(n, obs_dim)` that include the pitch and torque channels. Actions come back
/// normalised by the rate limits and clipped to [-1, 1], as the environments take them; `act` on a native rollout's
/// observations gives the rollout's actions bit for bit.
///
/// Args:
///     spec: the `EnvSpec` the controllers run in (rate actions, one plant step per step).
///     controller: "baseline" (NREL 5-MW), "pi" (the seed's) or "linear".
///     num_envs: how many sub-envs (one controller each).
///     w: the linear law's gains, a row-major 2x2 matrix (4 numbers) from the normalised state
///         `(u - u0) / su, (omega - omega0) / somega` to the normalised setpoints; "linear" only.
///     state_offset: `(u0 m/s, omega0 rad/s)`; default: the optimum at the spec's mean wind.
///     state_scale: `(su m/s, somega rad/s)`; default: `EnvSpec.linear_scales()`.
///     setpoint_offset: `(pitch0 rad, torque0 N m)`; default: `EnvSpec.linear_scales()`.
///     setpoint_scale: `(pitch rad, torque N m)` per unit setpoint; default likewise.
///
/// Example:
///     >>> import numpy as np
///     >>> from turbo.controllers import NativePolicy
///     >>> from turbo.plant import BatchEnv, EnvSpec
///     >>> spec = EnvSpec(episode_steps=100, channels=["pitch", "torque"])
///     >>> env, policy = BatchEnv(spec, num_envs=2), NativePolicy(spec, "pi", 2)
///     >>> obs = env.reset(seed=0)
///     >>> policy.reset(obs)
///     >>> policy.act(obs).shape
///     (2, 2)
#[pyclass(module = "turbo.plant")]
pub struct NativePolicy {
    controllers: Vec<Box<dyn Controller>>,
    cfg: Arc<EnvConfig>,
    /// Observation columns of wind, rotor speed, pitch and torque.
    columns: [usize; 4],
    name: String,
}

impl NativePolicy {
    fn measurements(&self, obs: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Measurement>> {
        let d = self.cfg.obs_dim();
        let o = matrix("obs", obs, self.controllers.len(), d)?;
        let [cu, cw, cp, ct] = self.columns;
        let dt_s = self.cfg.plant.dt_s;
        o.chunks(d)
            .map(|row| {
                if row.iter().any(|v| !v.is_finite()) {
                    return Err(crate::errors::non_finite_error(format!(
                        "observation has a non-finite value: {row:?}"
                    )));
                }
                let m = Measurement {
                    rotor_speed_rad_s: row[cw],
                    pitch_rad: row[cp],
                    generator_torque_nm: row[ct],
                    wind_m_s: row[cu],
                    dt_s,
                };
                core(m.validate(&self.cfg.plant.params))?;
                Ok(m)
            })
            .collect()
    }
}

#[pymethods]
impl NativePolicy {
    #[new]
    #[pyo3(signature = (spec, controller, num_envs, *, w = None, state_offset = None, state_scale = None, setpoint_offset = None, setpoint_scale = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        spec: PyRef<'_, EnvSpec>,
        controller: &str,
        num_envs: Count<usize>,
        w: Option<Fixed<4>>,
        state_offset: Option<Fixed<2>>,
        state_scale: Option<Fixed<2>>,
        setpoint_offset: Option<Fixed<2>>,
        setpoint_scale: Option<Fixed<2>>,
    ) -> PyResult<Self> {
        let num_envs = num_envs.0;
        let (w, state_offset, state_scale, setpoint_offset, setpoint_scale) = (
            w.map(|f| f.0),
            state_offset.map(|f| f.0),
            state_scale.map(|f| f.0),
            setpoint_offset.map(|f| f.0),
            setpoint_scale.map(|f| f.0),
        );
        let cfg = Arc::clone(&spec.inner);
        if !(cfg.channels.pitch && cfg.channels.torque) {
            return Err(config_error(
                "native controllers read pitch and torque: make the EnvSpec with channels=[\"pitch\", \"torque\"]",
            ));
        }
        core(turbo_plant::env::check_num_envs(num_envs))?;
        core(cfg.check_rate_actions())?;
        let native = spec.native_controller(
            controller,
            w,
            (state_offset, state_scale),
            (setpoint_offset, setpoint_scale),
        )?;
        Ok(Self {
            controllers: (0..num_envs).map(|_| native.make()).collect(),
            // Columns: wind, rotor speed, then pitch and torque (the first extra channels).
            columns: [0, 1, 2, 3],
            cfg,
            name: controller.to_owned(),
        })
    }

    /// The controller's name.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// The number of sub-envs.
    #[getter]
    fn num_envs(&self) -> usize {
        self.controllers.len()
    }

    /// Starts an episode for the sub-envs where `mask` is true (all when `mask` is None), from
    /// their first observations `obs`.
    #[pyo3(signature = (obs, mask = None))]
    fn reset(&mut self, obs: Matrix<'_>, mask: Option<Vec<bool>>) -> PyResult<()> {
        let m = self.measurements(&obs)?;
        let n = self.controllers.len();
        let mask = mask.unwrap_or_else(|| vec![true; n]);
        if mask.len() != n {
            return Err(shape_error(format!(
                "mask must have {n} entries, got {}",
                mask.len()
            )));
        }
        let controllers = &mut self.controllers;
        guard(|| {
            for ((c, m), on) in controllers.iter_mut().zip(&m).zip(mask) {
                if on {
                    c.reset(m);
                }
            }
        })
    }

    /// Normalised actions `(n, 2)` in [-1, 1] for observations `obs` `(n, obs_dim)`.
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        obs: Matrix<'_>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let m = self.measurements(&obs)?;
        let p = &self.cfg.plant.params;
        let mut out = Vec::with_capacity(2 * m.len());
        let controllers = &mut self.controllers;
        guard(|| {
            for (c, m) in controllers.iter_mut().zip(&m) {
                out.extend(normalised_action(p, c.act(m)));
            }
        })?;
        out.into_pyarray(py).reshape([m.len(), 2])
    }
}
