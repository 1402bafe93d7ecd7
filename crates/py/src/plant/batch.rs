//! `BatchEnv`: `num_envs` turbines stepped in parallel (`turbo_plant::batch`).

use std::sync::Arc;

use numpy::{IntoPyArray, Ix1, Ix2, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use turbo_plant::batch::{BatchEnv as CoreBatch, BatchOutputs, EpisodeInfo, InfoLayout, ObsValue};
use turbo_plant::env::INFO_CHANNELS;

use super::EnvSpec;
use crate::args::{count_u64, instance, text, Count, Matrix, Out};
use crate::boundary::{matrix, run};
use crate::errors::{config_error, shape_error};

/// `num_envs` turbines of one `EnvSpec` stepped in parallel (in Rust, without the GIL), with
/// Gymnasium's NEXT_STEP autoreset: the step after an episode ends starts the next one.
///
/// Args:
///     spec: the `EnvSpec` every sub-env runs.
///     num_envs: how many sub-envs (>= 1).
///     seed: sub-env `i`'s wind and noise sequence is seeded with `seed + i`.
///
/// Example:
///     >>> import numpy as np
///     >>> from turbo.plant import BatchEnv, EnvSpec
///     >>> env = BatchEnv(EnvSpec(episode_steps=100), num_envs=2, seed=7)
///     >>> env.reset(seed=7).shape
///     (2, 2)
///     >>> env.episode_info()["env_seed"].tolist()
///     [7, 8]
#[pyclass(module = "turbo.plant")]
pub struct BatchEnv {
    inner: CoreBatch,
    obs_dim: usize,
}

#[pymethods]
impl BatchEnv {
    #[new]
    #[pyo3(signature = (spec, num_envs, *, seed = 0))]
    fn new(
        py: Python<'_>,
        #[pyo3(from_py_with = instance::<EnvSpec>)] spec: PyRef<'_, EnvSpec>,
        num_envs: Count<usize>,
        #[pyo3(from_py_with = count_u64)] seed: u64,
    ) -> PyResult<Self> {
        let num_envs = num_envs.0;
        let cfg = Arc::clone(&spec.inner);
        let obs_dim = cfg.obs_dim();
        Ok(Self {
            inner: run(py, move || CoreBatch::new(cfg, num_envs, seed))?,
            obs_dim,
        })
    }

    /// The number of sub-envs.
    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.len()
    }

    /// An independent batch in the same state: each sub-env plays on exactly as this one would.
    fn __copy__(&self) -> Self {
        Self {
            inner: self.inner.clone(),
            obs_dim: self.obs_dim,
        }
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.__copy__()
    }

    /// Refused with a message: a batch lives in this process (copy it with `copy.deepcopy`).
    fn __reduce__(_slf: &Bound<'_, Self>) -> PyResult<()> {
        Err(pyo3::exceptions::PyTypeError::new_err(
            "a BatchEnv cannot be pickled: it lives in this process; build one from its EnvSpec \
             keywords in the other process, or copy it here with copy.deepcopy",
        ))
    }

    /// Resets every sub-env; returns observations `(num_envs, obs_dim)`. With `seed`, sub-env
    /// `i` restarts its sequence from `seed + i`; without, each plays its next episode.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<Count<u64>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let seed = seed.map(|s| s.0);
        let mut obs = vec![0.0; self.inner.len() * self.obs_dim];
        let inner = &mut self.inner;
        run(py, || inner.reset(seed, &mut obs))?;
        obs.into_pyarray(py)
            .reshape([self.inner.len(), self.obs_dim])
    }

    /// Where each sub-env's current episode comes from and how it starts, as a dict of arrays
    /// `(num_envs,)`: `env_seed` and `episode` (the episode's place in that seed's sequence, 0
    /// the first), `wind_mean_m_s` and `wind_ti` (mean and turbulence intensity of its true
    /// wind over its steps), `initial_rotor_speed_rad_s`, `initial_pitch_rad` and
    /// `initial_torque_nm` (generator torque).
    fn episode_info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let infos: Vec<EpisodeInfo> = (0..self.inner.len())
            .filter_map(|i| self.inner.episode_info(i))
            .collect();
        let d = PyDict::new(py);
        let u = |f: fn(&EpisodeInfo) -> u64| infos.iter().map(f).collect::<Vec<u64>>();
        let x = |f: fn(&EpisodeInfo) -> f64| infos.iter().map(f).collect::<Vec<f64>>();
        d.set_item("env_seed", u(|e| e.env_seed).into_pyarray(py))?;
        d.set_item("episode", u(|e| e.episode).into_pyarray(py))?;
        d.set_item("wind_mean_m_s", x(|e| e.wind_mean_m_s).into_pyarray(py))?;
        d.set_item("wind_ti", x(|e| e.wind_ti).into_pyarray(py))?;
        let start = [
            (
                "initial_rotor_speed_rad_s",
                x(|e| e.start.rotor_speed_rad_s),
            ),
            ("initial_pitch_rad", x(|e| e.start.pitch_rad)),
            ("initial_torque_nm", x(|e| e.start.torque_nm)),
        ];
        for (name, v) in start {
            d.set_item(name, v.into_pyarray(py))?;
        }
        Ok(d)
    }

    /// Starts the next episode of the sub-envs where `mask` `(num_envs,)` is True (what their
    /// autoreset would start) and writes their observations into those rows of `obs`
    /// `(num_envs, obs_dim)`; a sub-env reset so has no autoreset pending. Releases the GIL.
    fn reset_lanes(
        &mut self,
        py: Python<'_>,
        mask: Out<'_, bool, Ix1>,
        obs: Out<'_, f64, Ix2>,
    ) -> PyResult<()> {
        let (obs, mask) = (&obs.0, mask.0.readonly());
        let n = self.inner.len();
        if obs.shape() != [n, self.obs_dim] {
            return Err(shape_error(format!(
                "obs must have shape ({n}, {}), got {:?}",
                self.obs_dim,
                obs.shape()
            )));
        }
        let mask = mask
            .as_slice()
            .map_err(|_| shape_error("mask must be a C-contiguous bool array"))?;
        if mask.len() != n {
            return Err(shape_error(format!(
                "mask must have shape ({n},), got ({},)",
                mask.len()
            )));
        }
        let mut obs = obs
            .try_readwrite()
            .map_err(|_| shape_error("obs is not writeable"))?;
        let obs = obs
            .as_slice_mut()
            .map_err(|_| shape_error("obs must be a C-contiguous array"))?;
        let inner = &mut self.inner;
        run(py, || inner.reset_lanes(mask, obs))
    }

    /// Steps with normalised actions `(num_envs, 2)` into the given output arrays:
    /// obs `(n, obs_dim)`, float64 or float32 (the cast rounds to nearest, as `astype`),
    /// rewards `(n,)`, terminated and truncated `(n,)` bool, info
    /// `(n, len(EnvSpec.info_channels()))`, or `(channels, n)` with `info_layout="channel"`,
    /// or `None` (the step builds no info). Releases the GIL.
    #[pyo3(signature = (actions, obs, rewards, terminated, truncated, info, *, info_layout = "env"))]
    #[allow(clippy::too_many_arguments)]
    fn step_into(
        &mut self,
        py: Python<'_>,
        actions: Matrix<'_>,
        obs: &Bound<'_, PyAny>,
        rewards: Out<'_, f64, Ix1>,
        terminated: Out<'_, bool, Ix1>,
        truncated: Out<'_, bool, Ix1>,
        info: Option<Out<'_, f64, Ix2>>,
        #[pyo3(from_py_with = text)] info_layout: &str,
    ) -> PyResult<()> {
        let (rewards, terminated, truncated) = (&rewards.0, &terminated.0, &truncated.0);
        let info = info.as_ref().map(|i| &i.0);
        let n = self.inner.len();
        let m = INFO_CHANNELS.len();
        let (layout, info_shape) = match info_layout {
            "env" => (InfoLayout::EnvMajor, [n, m]),
            "channel" => (InfoLayout::ChannelMajor, [m, n]),
            other => {
                return Err(config_error(format!(
                    "info_layout must be 'env' or 'channel', got {other:?}"
                )))
            }
        };
        let layout = if info.is_some() {
            layout
        } else {
            InfoLayout::Skip
        };
        if let Some(info) = info {
            if info.shape() != info_shape {
                return Err(shape_error(format!(
                    "info must have shape {info_shape:?} for info_layout={info_layout:?}, got {:?}",
                    info.shape()
                )));
            }
        }
        let a = matrix("actions", &actions, n, 2)?;
        let writable = |what: &str| shape_error(format!("{what} is not writeable"));
        let contiguous = |what: &str| shape_error(format!("{what} must be a C-contiguous array"));
        let mut rewards = rewards.try_readwrite().map_err(|_| writable("rewards"))?;
        let mut terminated = terminated
            .try_readwrite()
            .map_err(|_| writable("terminated"))?;
        let mut truncated = truncated
            .try_readwrite()
            .map_err(|_| writable("truncated"))?;
        let mut info = info
            .map(|i| i.try_readwrite().map_err(|_| writable("info")))
            .transpose()?;
        let rewards = rewards.as_slice_mut().map_err(|_| contiguous("rewards"))?;
        let terminated = terminated
            .as_slice_mut()
            .map_err(|_| contiguous("terminated"))?;
        let truncated = truncated
            .as_slice_mut()
            .map_err(|_| contiguous("truncated"))?;
        let info: &mut [f64] = match info.as_mut() {
            Some(i) => i.as_slice_mut().map_err(|_| contiguous("info"))?,
            None => &mut [],
        };
        let shape = [n, self.obs_dim];
        let rest = (rewards, terminated, truncated, info);
        if let Ok(obs) = obs.cast::<PyArray2<f32>>() {
            return step_rows(py, &mut self.inner, a, layout, obs, shape, rest);
        }
        let obs = obs.cast::<PyArray2<f64>>().map_err(|_| {
            shape_error("obs must be a float64 or float32 array of shape (num_envs, obs_dim)")
        })?;
        step_rows(py, &mut self.inner, a, layout, obs, shape, rest)
    }
}

/// `step_into`'s step for either observation type: `obs` checked against `shape`, then the
/// rewards, flags and info of `rest` written beside it.
fn step_rows<T: numpy::Element + ObsValue>(
    py: Python<'_>,
    inner: &mut CoreBatch,
    actions: &[f64],
    layout: InfoLayout,
    obs: &Bound<'_, PyArray2<T>>,
    shape: [usize; 2],
    rest: (&mut [f64], &mut [bool], &mut [bool], &mut [f64]),
) -> PyResult<()> {
    let mut obs = obs_rows(obs, shape)?;
    let (rewards, terminated, truncated, info) = rest;
    let mut out = BatchOutputs {
        obs: obs
            .as_slice_mut()
            .map_err(|_| shape_error("obs must be a C-contiguous array"))?,
        rewards,
        terminated,
        truncated,
        info,
    };
    run(py, || inner.step_with(actions, &mut out, layout))
}

fn obs_rows<'py, T: numpy::Element>(
    obs: &Bound<'py, PyArray2<T>>,
    shape: [usize; 2],
) -> PyResult<numpy::PyReadwriteArray2<'py, T>> {
    if obs.shape() != shape {
        return Err(shape_error(format!(
            "obs must have shape ({}, {}), got {:?}",
            shape[0],
            shape[1],
            obs.shape()
        )));
    }
    obs.try_readwrite()
        .map_err(|_| shape_error("obs is not writeable"))
}
