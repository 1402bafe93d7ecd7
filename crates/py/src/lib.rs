//! `turbo._core`: thin bindings over the turbo crates. Every body converts its arguments, calls
//! the core and converts the result back; batched calls release the GIL through
//! [`boundary::run`].

// The doc comments here are Python docstrings, with Python examples in them.
#![allow(clippy::doc_link_with_quotes)]

mod args;
mod bem;
mod boundary;
mod controllers;
mod errors;
mod plant;

use pyo3::prelude::*;

/// The core's values of the keyword defaults that the signatures write out (so that `help()`
/// shows them); `tests/test_docs.py` checks every signature against this table.
fn seed_defaults() -> std::collections::HashMap<&'static str, f64> {
    use turbo_plant::nrel5mw as seed;
    let speed = turbo_plant::reward::SpeedConstraint::default();
    [
        ("dt_s", seed::DT_S),
        ("episode_steps", (seed::EPISODE_S / seed::DT_S).round()),
        ("duration_s", seed::EPISODE_S),
        ("noise_sigma_m_s", seed::NOISE_SIGMA_M_S),
        ("wind_mean_m_s", seed::WIND_MEAN_M_S),
        ("mean_m_s", seed::WIND_MEAN_M_S),
        ("wind_speed_m_s", seed::WIND_MEAN_M_S),
        ("hub_height_m", seed::HUB_HEIGHT_M),
        ("wind_record_s", seed::WIND_RECORD_S),
        ("order", seed::FILTER_ORDER as f64),
        ("cutoff_hz", seed::FILTER_CUTOFF_HZ),
        ("fs_hz", 1.0 / seed::DT_S),
        ("cd_max", turbo_bem::Viterna::default().cd_max),
        ("trip_penalty", speed.trip_penalty),
        ("weight_overspeed", speed.weight_overspeed),
    ]
    .into_iter()
    .collect()
}

#[pymodule]
mod _core {
    #[pymodule_export]
    use crate::bem::{Airfoil, BladeLoads, CpSurface, OperatingPoint, Rotor};
    #[pymodule_export]
    use crate::controllers::{setpoint_actions, NativePolicy};
    #[pymodule_export]
    use crate::plant::{
        butter_lowpass, kaimal_psd, lowpass, rollout, summarise_episode, BatchEnv, EnvSpec,
        TurbineParams, WindSeries,
    };

    #[pymodule_init]
    fn init(m: &pyo3::Bound<'_, pyo3::types::PyModule>) -> pyo3::PyResult<()> {
        use pyo3::types::PyModuleMethods;
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        m.add("SEED_DEFAULTS", crate::seed_defaults())
    }
}
