//! The solver options as keyword arguments: `BemOptions` from and to the names the
//! constructors take.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use turbo_bem::options::{OptionValue, RENAMED_OPTIONS};
use turbo_bem::BemOptions;

use crate::errors::config_error;

/// Applies keyword options onto `base`; unknown names raise `ConfigError`.
pub(super) fn apply_options(
    base: BemOptions,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<BemOptions> {
    let mut o = base;
    let Some(kwargs) = kwargs else { return Ok(o) };
    let fields = base.fields();
    for (k, v) in kwargs.iter() {
        let key: String = k.extract()?;
        let Some((_, kind)) = fields.iter().find(|(name, _)| *name == key) else {
            if let Some((_, new)) = RENAMED_OPTIONS.iter().find(|(old, _)| *old == key) {
                return Err(config_error(format!(
                    "BEM option {key:?} is now called {new:?}"
                )));
            }
            let known: Vec<&str> = fields.iter().map(|(name, _)| *name).collect();
            return Err(config_error(format!(
                "unknown BEM option {key:?}; known options: {}",
                known.join(", ")
            )));
        };
        let value = match kind {
            OptionValue::Flag(_) => OptionValue::Flag(
                v.extract()
                    .map_err(|_| config_error(format!("option {key} must be True or False")))?,
            ),
            OptionValue::Number(_) => OptionValue::Number(
                v.extract()
                    .map_err(|_| config_error(format!("option {key} must be a number")))?,
            ),
            OptionValue::Count(_) if v.is_none() => OptionValue::Count(None),
            OptionValue::Count(_) => {
                let n: i64 = v.extract().map_err(|_| {
                    config_error(format!("option {key} must be an integer or None"))
                })?;
                OptionValue::Count(Some(
                    usize::try_from(n)
                        .map_err(|_| config_error(format!("{key} must be >= 1, got {n}")))?,
                ))
            }
        };
        o.set_field(&key, value);
    }
    Ok(o)
}

pub(super) fn options_dict<'py>(py: Python<'py>, o: &BemOptions) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, value) in o.fields() {
        match value {
            OptionValue::Flag(v) => d.set_item(name, v)?,
            OptionValue::Number(v) => d.set_item(name, v)?,
            OptionValue::Count(v) => d.set_item(name, v)?,
        }
    }
    Ok(d)
}
