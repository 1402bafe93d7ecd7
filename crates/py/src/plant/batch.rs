//! `BatchEnv`: `num_envs` turbines stepped in parallel (`turbo_plant::batch`).

use std::sync::Arc;

use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use turbo_plant::batch::{BatchEnv as CoreBatch, BatchOutputs, InfoLayout};
use turbo_plant::env::INFO_CHANNELS;

use super::EnvSpec;
use crate::boundary::{matrix, run};
use crate::errors::{config_error, shape_error};

/// `num_envs` turbines stepped in parallel, with NEXT_STEP autoreset.
#[pyclass(module = "turbo.plant")]
pub struct BatchEnv {
    inner: CoreBatch,
    obs_dim: usize,
}

#[pymethods]
impl BatchEnv {
    /// Sub-env `i` is seeded with `seed + i`.
    #[new]
    #[pyo3(signature = (spec, num_envs, *, seed = 0))]
    fn new(py: Python<'_>, spec: PyRef<'_, EnvSpec>, num_envs: usize, seed: u64) -> PyResult<Self> {
        let cfg = Arc::clone(&spec.inner);
        let obs_dim = cfg.obs_dim();
        Ok(Self {
            inner: run(py, move || CoreBatch::new(cfg, num_envs, seed))?,
            obs_dim,
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.len()
    }

    /// Resets every sub-env; returns observations `(num_envs, obs_dim)`.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let mut obs = vec![0.0; self.inner.len() * self.obs_dim];
        let inner = &mut self.inner;
        run(py, || inner.reset(seed, &mut obs))?;
        obs.into_pyarray(py)
            .reshape([self.inner.len(), self.obs_dim])
    }

    /// Starts the next episode of the sub-envs where `mask` `(num_envs,)` is True (what their
    /// autoreset would start) and writes their observations into those rows of `obs`
    /// `(num_envs, obs_dim)`; a sub-env reset so has no autoreset pending. Releases the GIL.
    fn reset_lanes(
        &mut self,
        py: Python<'_>,
        mask: PyReadonlyArray1<'_, bool>,
        obs: &Bound<'_, PyArray2<f64>>,
    ) -> PyResult<()> {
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
    /// obs `(n, obs_dim)`, rewards `(n,)`, terminated and truncated `(n,)` bool, info
    /// `(n, len(EnvSpec.info_channels()))`, or `(channels, n)` with `info_layout="channel"`.
    /// Releases the GIL.
    #[pyo3(signature = (actions, obs, rewards, terminated, truncated, info, *, info_layout = "env"))]
    #[allow(clippy::too_many_arguments)]
    fn step_into(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray2<'_, f64>,
        obs: &Bound<'_, PyArray2<f64>>,
        rewards: &Bound<'_, PyArray1<f64>>,
        terminated: &Bound<'_, PyArray1<bool>>,
        truncated: &Bound<'_, PyArray1<bool>>,
        info: &Bound<'_, PyArray2<f64>>,
        info_layout: &str,
    ) -> PyResult<()> {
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
        if info.shape() != info_shape {
            return Err(shape_error(format!(
                "info must have shape {info_shape:?} for info_layout={info_layout:?}, got {:?}",
                info.shape()
            )));
        }
        if obs.shape() != [n, self.obs_dim] {
            return Err(shape_error(format!(
                "obs must have shape ({n}, {}), got {:?}",
                self.obs_dim,
                obs.shape()
            )));
        }
        let a = matrix("actions", &actions, n, 2)?;
        let mut obs = obs
            .try_readwrite()
            .map_err(|_| shape_error("obs is not writeable"))?;
        let mut rewards = rewards
            .try_readwrite()
            .map_err(|_| shape_error("rewards is not writeable"))?;
        let mut terminated = terminated
            .try_readwrite()
            .map_err(|_| shape_error("terminated is not writeable"))?;
        let mut truncated = truncated
            .try_readwrite()
            .map_err(|_| shape_error("truncated is not writeable"))?;
        let mut info = info
            .try_readwrite()
            .map_err(|_| shape_error("info is not writeable"))?;
        let contiguous = |what: &str| shape_error(format!("{what} must be a C-contiguous array"));
        let mut out = BatchOutputs {
            obs: obs.as_slice_mut().map_err(|_| contiguous("obs"))?,
            rewards: rewards.as_slice_mut().map_err(|_| contiguous("rewards"))?,
            terminated: terminated
                .as_slice_mut()
                .map_err(|_| contiguous("terminated"))?,
            truncated: truncated
                .as_slice_mut()
                .map_err(|_| contiguous("truncated"))?,
            info: info.as_slice_mut().map_err(|_| contiguous("info"))?,
        };
        let inner = &mut self.inner;
        run(py, || inner.step_with(a, &mut out, layout))
    }
}
