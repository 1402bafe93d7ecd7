//! The solver options as keyword arguments: `BemOptions` from and to the names the
//! constructors take.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use turbo_bem::BemOptions;

use crate::errors::config_error;

const OPTION_NAMES: [&str; 12] = [
    "tip_loss",
    "hub_loss",
    "wake_rotation",
    "use_cd",
    "precone_deg",
    "tilt_deg",
    "yaw_deg",
    "shear_exp",
    "hub_height_m",
    "n_sectors",
    "air_density_kg_m3",
    "dynamic_viscosity_pa_s",
];

/// Option names of earlier releases and their current names.
const RENAMED: [(&str, &str); 3] = [
    ("hub_height", "hub_height_m"),
    ("air_density", "air_density_kg_m3"),
    ("dynamic_viscosity", "dynamic_viscosity_pa_s"),
];

/// Applies keyword options onto `base`; unknown names raise `ConfigError`.
pub(super) fn apply_options(
    base: BemOptions,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<BemOptions> {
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
            "hub_height_m" => o.hub_height_m = num(&v)?,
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
            "air_density_kg_m3" => o.air_density_kg_m3 = num(&v)?,
            "dynamic_viscosity_pa_s" => o.dynamic_viscosity_pa_s = num(&v)?,
            other => {
                if let Some((_, new)) = RENAMED.iter().find(|(old, _)| *old == other) {
                    return Err(config_error(format!(
                        "BEM option {other:?} is now called {new:?}"
                    )));
                }
                return Err(config_error(format!(
                    "unknown BEM option {other:?}; known options: {}",
                    OPTION_NAMES.join(", ")
                )));
            }
        }
    }
    Ok(o)
}

pub(super) fn options_dict<'py>(py: Python<'py>, o: &BemOptions) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("tip_loss", o.tip_loss)?;
    d.set_item("hub_loss", o.hub_loss)?;
    d.set_item("wake_rotation", o.wake_rotation)?;
    d.set_item("use_cd", o.use_cd)?;
    d.set_item("precone_deg", o.precone_rad.to_degrees())?;
    d.set_item("tilt_deg", o.tilt_rad.to_degrees())?;
    d.set_item("yaw_deg", o.yaw_rad.to_degrees())?;
    d.set_item("shear_exp", o.shear_exp)?;
    d.set_item("hub_height_m", o.hub_height_m)?;
    d.set_item("n_sectors", o.n_sectors)?;
    d.set_item("air_density_kg_m3", o.air_density_kg_m3)?;
    d.set_item("dynamic_viscosity_pa_s", o.dynamic_viscosity_pa_s)?;
    Ok(d)
}
