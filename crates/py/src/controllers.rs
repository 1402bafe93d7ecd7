//! Bindings of the native controllers: `NativePolicy`, a batch of controllers (made by
//! `turbo_plant::controller::NativeController`) acting on observation arrays from Python.

use std::sync::Arc;

use numpy::{IntoPyArray, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::prelude::*;
use turbo_plant::controller::TOWER_TOP_FA_ACC;
use turbo_plant::controller::{normalised_action, setpoint_action, Controller, Measurement};
use turbo_plant::env::{EnvConfig, MOTION_CHANNELS};

use crate::args::{instance, text, Count, Fixed, Matrix};
use crate::boundary::{core, guard, matrix};
use crate::errors::{config_error, shape_error};
use crate::plant::EnvSpec;

/// A native controller per sub-env ("baseline", "pi", "linear" or "tower_feedback"), acting on
/// observation arrays `(n, obs_dim)` that include the pitch and torque channels. Actions come back
/// normalised by the rate limits and clipped to [-1, 1], as the environments take them; `act` on a native rollout's
/// observations gives the rollout's actions bit for bit.
///
/// Args:
///     spec: the `EnvSpec` the controllers run in (rate actions, one plant step per step).
///     controller: "baseline" (NREL 5-MW), "pi" (the seed's), "linear" or "tower_feedback" (the
///         baseline with a tower fore-aft feedback on pitch; needs the `YawBrTAxp` channel).
///     num_envs: how many sub-envs (one controller each).
///     w: the linear law's gains, a row-major 2x2 matrix (4 numbers) from the normalised state
///         `(u - u0) / su, (omega - omega0) / somega` to the normalised setpoints ("linear");
///         `[k_v rad/(m/s), k_a rad/(m/s^2), corner rad/s, limit rad]` ("tower_feedback": the
///         pitch offset `clamp(k_v v + k_a a, ±limit)` on the tower-top acceleration `a` and its
///         leaky integral `v`, high-passed at `corner`).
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
    /// The tower-top acceleration's column, where the spec observes it.
    tower_acc: Option<usize>,
    name: String,
}

/// One `Measurement` per row of `obs` `(n, obs_dim)`, from its wind, rotor-speed, pitch and torque
/// columns and, where `acc` names one, the tower-top acceleration's; a non-finite value is refused.
fn measurements(
    cfg: &EnvConfig,
    obs: &PyReadonlyArray2<'_, f64>,
    n: usize,
    [cu, cw, cp, ct]: [usize; 4],
    acc: Option<usize>,
) -> PyResult<Vec<Measurement>> {
    let d = cfg.obs_dim();
    let o = matrix("obs", obs, n, d)?;
    let dt_s = cfg.plant.dt_s;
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
                tower_top_fa_acc_m_s2: acc.map_or(0.0, |k| row[k]),
                dt_s,
            };
            core(m.validate(&cfg.plant.params))?;
            Ok(m)
        })
        .collect()
}

/// Refuses a spec whose observations lack the pitch and torque channels.
fn check_channels(cfg: &EnvConfig, who: &str) -> PyResult<()> {
    if cfg.channels.pitch && cfg.channels.torque {
        Ok(())
    } else {
        Err(config_error(format!(
            "{who} read pitch and torque: make the EnvSpec with channels=[\"pitch\", \"torque\"]"
        )))
    }
}

impl NativePolicy {
    fn measurements(&self, obs: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Measurement>> {
        measurements(
            &self.cfg,
            obs,
            self.controllers.len(),
            self.columns,
            self.tower_acc,
        )
    }
}

/// Normalised rate actions `(n, 2)` for an env of `spec` (rate actions, with the pitch and
/// torque channels) that drive the actuators from the pitch and torque of observations `obs`
/// `(n, obs_dim)` to `setpoints` `(n, 2)` (pitch rad, generator torque N m) in one step,
/// clipped to [-1, 1]: what a controller that demands positions (ROSCO's DISCON interface)
/// gives an env of rate actions. Where the rate limits allow, the next observation's pitch and
/// torque are the setpoints (to rounding).
///
/// Example:
///     >>> import numpy as np
///     >>> from turbo.controllers import setpoint_actions
///     >>> from turbo.plant import BatchEnv, EnvSpec
///     >>> spec = EnvSpec(episode_steps=100, channels=["pitch", "torque"])
///     >>> env = BatchEnv(spec, num_envs=1)
///     >>> obs = env.reset(seed=0)
///     >>> target = obs[:, 2:4] + [[0.001, -50.0]]
///     >>> obs, *_ = env.step(setpoint_actions(spec, obs, target))
///     >>> bool(np.allclose(obs[:, 2:4], target, rtol=0, atol=1e-9))
///     True
#[pyfunction]
pub fn setpoint_actions<'py>(
    py: Python<'py>,
    #[pyo3(from_py_with = instance::<EnvSpec>)] spec: PyRef<'_, EnvSpec>,
    obs: Matrix<'_>,
    setpoints: Matrix<'_>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let cfg = &spec.inner;
    check_channels(cfg, "setpoint_actions")?;
    core(cfg.check_rate_actions())?;
    let n = {
        use numpy::PyUntypedArrayMethods;
        obs.shape()[0]
    };
    let m = measurements(cfg, &obs, n, [0, 1, 2, 3], None)?;
    let sp = matrix("setpoints", &setpoints, n, 2)?;
    if let Some(v) = sp.iter().find(|v| !v.is_finite()) {
        return Err(crate::errors::non_finite_error(format!(
            "setpoints has a non-finite value: {v}"
        )));
    }
    let p = &cfg.plant.params;
    let mut out = Vec::with_capacity(2 * n);
    for (m, s) in m.iter().zip(sp.chunks(2)) {
        out.extend(setpoint_action(p, m, s[0], s[1]));
    }
    out.into_pyarray(py).reshape([n, 2])
}

#[pymethods]
impl NativePolicy {
    #[new]
    #[pyo3(signature = (spec, controller, num_envs, *, w = None, state_offset = None, state_scale = None, setpoint_offset = None, setpoint_scale = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        #[pyo3(from_py_with = instance::<EnvSpec>)] spec: PyRef<'_, EnvSpec>,
        #[pyo3(from_py_with = text)] controller: &str,
        num_envs: Count<usize>,
        w: Option<Fixed<4>>,
        state_offset: Option<Fixed<2>>,
        state_scale: Option<Fixed<2>>,
        setpoint_offset: Option<Fixed<2>>,
        setpoint_scale: Option<Fixed<2>>,
    ) -> PyResult<Self> {
        let num_envs = num_envs.0;
        let cfg = Arc::clone(&spec.inner);
        check_channels(&cfg, "native controllers")?;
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
            tower_acc: cfg
                .channels
                .names()
                .iter()
                .position(|c| *c == MOTION_CHANNELS[TOWER_TOP_FA_ACC].0),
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
