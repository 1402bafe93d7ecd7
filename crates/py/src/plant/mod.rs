//! Bindings of `turbo-plant`, one file per core module: turbine parameters (`params`), wind
//! records (`wind`), the Butterworth filter (`filter`), the environment spec (`env`), the
//! batched environment (`batch`) and native rollouts with their summaries (`rollouts`; the
//! name `rollout` is the function's).

use pyo3::prelude::*;

use crate::errors::config_error;

mod batch;
mod env;
mod filter;
mod params;
mod rollouts;
mod wind;

pub use batch::BatchEnv;
pub use env::EnvSpec;
pub use filter::{butter_lowpass, lowpass};
pub use params::TurbineParams;
pub use rollouts::{rollout, summarise_episode};
pub use wind::{kaimal_psd, WindSeries};

fn parse<T: std::str::FromStr<Err = String>>(v: &str) -> PyResult<T> {
    v.parse().map_err(config_error)
}
