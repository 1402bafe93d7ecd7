//! The NREL 5-MW reference rotor (Jonkman et al. 2009, NREL/TP-500-38060), shipped in the crate:
//! the 17-station AeroDyn blade and its eight polars (converted from the AeroDyn 15 files that
//! NREL's ROSCO toolbox distributes; see NOTICE).

use std::path::Path;

use crate::airfoil::{Airfoil, PolarFit, Viterna};
use crate::airfoil_io::parse_csv;
use crate::error::{BemError, Result};
use crate::options::BemOptions;
use crate::rotor::{Rotor, Section};

pub const HUB_RADIUS_M: f64 = 1.5;
pub const TIP_RADIUS_M: f64 = 63.0;
pub const N_BLADES: usize = 3;
pub const HUB_HEIGHT_M: f64 = 90.0;

const BLADE_CSV: &str = include_str!("../data/nrel5mw/blade.csv");

/// Airfoil names in AeroDyn's `AFNames` order, with their data.
pub const AIRFOILS: [(&str, &str); 8] = [
    (
        "Cylinder1",
        include_str!("../data/nrel5mw/airfoils/Cylinder1.csv"),
    ),
    (
        "Cylinder2",
        include_str!("../data/nrel5mw/airfoils/Cylinder2.csv"),
    ),
    (
        "DU40_A17",
        include_str!("../data/nrel5mw/airfoils/DU40_A17.csv"),
    ),
    (
        "DU35_A17",
        include_str!("../data/nrel5mw/airfoils/DU35_A17.csv"),
    ),
    (
        "DU30_A17",
        include_str!("../data/nrel5mw/airfoils/DU30_A17.csv"),
    ),
    (
        "DU25_A17",
        include_str!("../data/nrel5mw/airfoils/DU25_A17.csv"),
    ),
    (
        "DU21_A17",
        include_str!("../data/nrel5mw/airfoils/DU21_A17.csv"),
    ),
    (
        "NACA64_A17",
        include_str!("../data/nrel5mw/airfoils/NACA64_A17.csv"),
    ),
];

/// Reynolds number of every shipped table (AeroDyn files: 0.75 million).
const REYNOLDS: f64 = 0.75e6;

/// The eight fitted airfoils.
pub fn airfoils(fit: PolarFit) -> Result<Vec<Airfoil>> {
    AIRFOILS
        .iter()
        .map(|(name, text)| {
            let mut table = parse_csv(text, Path::new(&format!("{name}.csv")))?;
            table.reynolds = Some(REYNOLDS);
            Airfoil::new(name, vec![table], fit, Viterna::default())
        })
        .collect()
}

/// The 17 blade stations (element centres).
pub fn sections() -> Result<Vec<Section>> {
    let path = Path::new("nrel5mw/blade.csv");
    BLADE_CSV
        .lines()
        .enumerate()
        .skip(1)
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, line)| {
            let f: Vec<&str> = line.split(',').collect();
            let num = |k: usize| -> Result<f64> {
                f.get(k)
                    .and_then(|s| s.trim().parse().ok())
                    .ok_or_else(|| BemError::Parse {
                        path: path.to_owned(),
                        line: i + 1,
                        message: format!("column {k} is not a number"),
                    })
            };
            let name = f.get(4).map_or("", |s| s.trim());
            let airfoil = AIRFOILS
                .iter()
                .position(|(n, _)| *n == name)
                .ok_or_else(|| BemError::Parse {
                    path: path.to_owned(),
                    line: i + 1,
                    message: format!("unknown airfoil `{name}`"),
                })?;
            Ok(Section {
                r_m: num(0)?,
                chord_m: num(2)?,
                twist_rad: num(3)?.to_radians(),
                airfoil,
            })
        })
        .collect()
}

/// NREL 5-MW defaults for the options: hub height 90 m, everything else [`BemOptions::default`].
pub fn default_options() -> BemOptions {
    BemOptions {
        hub_height_m: HUB_HEIGHT_M,
        ..BemOptions::default()
    }
}

impl Rotor {
    /// The NREL 5-MW rotor with the given options and polar fit.
    pub fn nrel5mw(options: BemOptions, fit: PolarFit) -> Result<Self> {
        Rotor::new(
            sections()?,
            airfoils(fit)?,
            HUB_RADIUS_M,
            TIP_RADIUS_M,
            N_BLADES,
            options,
        )
    }
}

/// The grid of the plants' lookup surface: tsr 0.5..30 in steps of 0.05 (the points of the
/// earlier 2..14 grid among them) and pitch -2..28 deg in steps of 0.5 deg (as radians). The
/// tsr axis reaches twice the ratio at cut-in wind and cut-in speed (15.2), so a rotor in
/// region 1, or a gust that halves the wind there, stays on the surface rather than on its
/// clamped edge. Both axes are uniform, so lookups need no search.
pub fn lookup_grid() -> (Vec<f64>, Vec<f64>) {
    let tsr = (-30..=560).map(|i| 2.0 + 0.05 * f64::from(i)).collect();
    let pitch_rad = (0..=60)
        .map(|i| (-2.0 + 0.5 * f64::from(i)).to_radians())
        .collect();
    (tsr, pitch_rad)
}
