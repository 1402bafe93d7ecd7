//! Turbine parameters, as a typed struct that loads from TOML or JSON.
//!
//! NREL 5-MW values: Jonkman et al. 2009, NREL/TP-500-38060 (Tables 1-1, 5-1, 7-1); users with
//! an OpenFAST deck take them from ElastoDyn (`RotSpeed`, `GBRatio`, `HubIner`, `GenIner`, blade
//! inertia) and ServoDyn (`GenEff`, `VS_RtGnSp`, `VS_RtTq`, `VS_MaxRat`, `PitchRate`).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{PlantError, Result};

/// Drivetrain, generator, actuator and operating limits. SI units, radians.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurbineParams {
    /// Rotor inertia about the shaft (hub and blades), kg m^2.
    pub rotor_inertia_kg_m2: f64,
    /// Generator inertia about the high-speed shaft, kg m^2.
    pub generator_inertia_kg_m2: f64,
    /// Gearbox ratio N (generator speed / rotor speed).
    pub gearbox_ratio: f64,
    /// Generator efficiency eta: P_g = eta * tau_gen * N * omega.
    pub generator_efficiency: f64,
    pub rated_power_w: f64,
    pub rated_rotor_speed_rad_s: f64,
    pub rated_generator_torque_nm: f64,
    pub max_generator_torque_nm: f64,
    pub max_generator_torque_rate_nm_s: f64,
    pub min_pitch_rad: f64,
    pub max_pitch_rad: f64,
    pub max_pitch_rate_rad_s: f64,
    pub air_density_kg_m3: f64,
    /// Over-speed trip level, rad/s (above rated): the `overspeed` flag, and the episode's end
    /// where the environment trips.
    pub max_rotor_speed_rad_s: f64,
}

use crate::units::RPM;

impl TurbineParams {
    /// The NREL 5-MW reference turbine.
    pub fn nrel5mw() -> Self {
        Self {
            rotor_inertia_kg_m2: 38_759_227.0,
            generator_inertia_kg_m2: 534.116,
            gearbox_ratio: 97.0,
            generator_efficiency: 0.944,
            rated_power_w: 5.0e6,
            rated_rotor_speed_rad_s: 12.1 * RPM,
            rated_generator_torque_nm: 43_093.55,
            max_generator_torque_nm: 47_402.91,
            max_generator_torque_rate_nm_s: 15_000.0,
            min_pitch_rad: 0.0,
            max_pitch_rad: 90.0_f64.to_radians(),
            max_pitch_rate_rad_s: 8.0_f64.to_radians(),
            air_density_kg_m3: 1.225,
            // 20 % over rated, a common over-speed trip level.
            max_rotor_speed_rad_s: 1.2 * 12.1 * RPM,
        }
    }

    /// This turbine's size against the NREL 5-MW's ([`Self::nrel5mw`]): `(rated rotor speed
    /// ratio, rated generator torque ratio)`. Both are exactly 1 on the NREL 5-MW (`x / x`), so
    /// a quantity sized for it and scaled by them (the linear law's scales, the residual
    /// action's torque) is unchanged there, bit for bit.
    pub fn size_ratios(&self) -> (f64, f64) {
        let five = Self::nrel5mw();
        (
            self.rated_rotor_speed_rad_s / five.rated_rotor_speed_rad_s,
            self.rated_generator_torque_nm / five.rated_generator_torque_nm,
        )
    }

    /// Inertia referred to the low-speed shaft, `J_rotor + N^2 J_gen`, kg m^2.
    pub fn total_inertia_kg_m2(&self) -> f64 {
        self.rotor_inertia_kg_m2 + self.gearbox_ratio.powi(2) * self.generator_inertia_kg_m2
    }

    /// Checks every value once.
    /// Each parameter with its valid range, closed, in its own unit ([`Self::validate`] checks
    /// them; docs/plant.md lists them).
    pub fn ranges(&self) -> [(&'static str, f64, f64, f64); 14] {
        let quarter = std::f64::consts::FRAC_PI_2;
        [
            ("rotor_inertia_kg_m2", self.rotor_inertia_kg_m2, 1.0, 1e11),
            (
                "generator_inertia_kg_m2",
                self.generator_inertia_kg_m2,
                0.0,
                1e9,
            ),
            ("gearbox_ratio", self.gearbox_ratio, 1.0, 1000.0),
            ("generator_efficiency", self.generator_efficiency, 0.01, 1.0),
            ("rated_power_w", self.rated_power_w, 1.0, 1e10),
            (
                "rated_rotor_speed_rad_s",
                self.rated_rotor_speed_rad_s,
                1e-3,
                100.0,
            ),
            (
                "rated_generator_torque_nm",
                self.rated_generator_torque_nm,
                1e-3,
                1e9,
            ),
            (
                "max_generator_torque_nm",
                self.max_generator_torque_nm,
                1e-3,
                1e9,
            ),
            (
                "max_generator_torque_rate_nm_s",
                self.max_generator_torque_rate_nm_s,
                1e-3,
                1e9,
            ),
            ("min_pitch_rad", self.min_pitch_rad, -quarter, quarter),
            ("max_pitch_rad", self.max_pitch_rad, -quarter, quarter),
            (
                "max_pitch_rate_rad_s",
                self.max_pitch_rate_rad_s,
                1e-4,
                10.0,
            ),
            ("air_density_kg_m3", self.air_density_kg_m3, 0.1, 10.0),
            (
                "max_rotor_speed_rad_s",
                self.max_rotor_speed_rad_s,
                1e-3,
                100.0,
            ),
        ]
    }

    pub fn validate(&self) -> Result<()> {
        for (name, v, lo, hi) in self.ranges() {
            if !v.is_finite() {
                return Err(PlantError::NonFinite { name, value: v });
            }
            if !(lo..=hi).contains(&v) {
                return Err(PlantError::OutOfRange {
                    name,
                    value: v,
                    expected: "see TurbineParams::ranges (docs/plant.md)",
                });
            }
        }
        if !(self.max_rotor_speed_rad_s > self.rated_rotor_speed_rad_s) {
            return Err(PlantError::OutOfRange {
                name: "trip speed (max_rotor_speed_rad_s)",
                value: self.max_rotor_speed_rad_s,
                expected: "above the rated rotor speed",
            });
        }
        if !(self.min_pitch_rad < self.max_pitch_rad) {
            return Err(PlantError::OutOfRange {
                name: "max_pitch_rad",
                value: self.max_pitch_rad,
                expected: "> min_pitch_rad",
            });
        }
        Ok(())
    }

    /// Loads from a `.toml` or `.json` file (by extension); every field is required.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| PlantError::Io {
            path: path.to_owned(),
            source,
        })?;
        let is_json = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        let params: Self = if is_json {
            serde_json::from_str(&text).map_err(|e| PlantError::Config {
                path: path.to_owned(),
                message: e.to_string(),
            })?
        } else {
            toml::from_str(&text).map_err(|e| PlantError::Config {
                path: path.to_owned(),
                message: e.to_string(),
            })?
        };
        params.validate().map_err(|e| {
            // Locate the failing key's line, so that the error names the file and the line.
            let line = match &e {
                PlantError::NonFinite { name, .. } | PlantError::OutOfRange { name, .. } => {
                    let key = name.split_whitespace().last().unwrap_or(name);
                    let key = key.trim_matches(|c| c == '(' || c == ')');
                    text.lines()
                        .position(|l| {
                            let l = l.trim_start().trim_start_matches('"');
                            l.starts_with(key)
                                && l[key.len()..]
                                    .trim_start_matches('"')
                                    .trim_start()
                                    .starts_with(['=', ':'])
                        })
                        .map_or(0, |i| i + 1)
                }
                _ => 0,
            };
            e.in_file(path, line)
        })?;
        Ok(params)
    }

    /// TOML text of these parameters (the format [`load`](Self::load) reads).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// Every field and its value, by name (SI units, radians).
    pub fn fields(&self) -> Vec<(String, f64)> {
        let Ok(serde_json::Value::Object(map)) = serde_json::to_value(self) else {
            return Vec::new();
        };
        map.into_iter()
            .filter_map(|(k, v)| v.as_f64().map(|x| (k, x)))
            .collect()
    }

    /// A copy with the named fields set, then validated. An unknown name or a non-finite value
    /// is an error that names it.
    pub fn with_fields(&self, updates: &[(String, f64)]) -> Result<Self> {
        let mut value = serde_json::to_value(self)
            .map_err(|e| PlantError::Unsupported(format!("TurbineParams: {e}")))?;
        let serde_json::Value::Object(map) = &mut value else {
            return Err(PlantError::Unsupported("TurbineParams: not a table".into()));
        };
        for (name, x) in updates {
            if !map.contains_key(name) {
                let known: Vec<&str> = map.keys().map(String::as_str).collect();
                return Err(PlantError::Unsupported(format!(
                    "TurbineParams has no field {name:?}; fields: {}",
                    known.join(", ")
                )));
            }
            let number = serde_json::Number::from_f64(*x).ok_or_else(|| {
                PlantError::Unsupported(format!("TurbineParams: {name} must be finite, got {x}"))
            })?;
            map.insert(name.clone(), serde_json::Value::Number(number));
        }
        let params: Self = serde_json::from_value(value)
            .map_err(|e| PlantError::Unsupported(format!("TurbineParams: {e}")))?;
        params.validate()?;
        Ok(params)
    }
}

impl Default for TurbineParams {
    fn default() -> Self {
        Self::nrel5mw()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_and_json_round_trip() {
        let p = TurbineParams::nrel5mw();
        let dir = std::env::temp_dir().join(format!("turbo-params-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let t = dir.join("p.toml");
        std::fs::write(&t, p.to_toml()).unwrap();
        assert_eq!(TurbineParams::load(&t).unwrap(), p);
        let j = dir.join("p.json");
        std::fs::write(&j, serde_json::to_string(&p).unwrap()).unwrap();
        assert_eq!(TurbineParams::load(&j).unwrap(), p);
        std::fs::write(&t, "gearbox_ratio = 97.0\n").unwrap();
        let err = TurbineParams::load(&t).unwrap_err().to_string();
        assert!(err.contains("missing field"), "{err}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn inertia_referred_to_low_speed_shaft() {
        let p = TurbineParams::nrel5mw();
        assert!((p.total_inertia_kg_m2() - (38_759_227.0 + 97.0 * 97.0 * 534.116)).abs() < 1e-6);
    }
}
