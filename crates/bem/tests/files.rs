//! File formats: AeroDyn polars and blades, ROSCO performance tables.

use std::path::{Path, PathBuf};

use turbo_bem::airfoil_io::{read_aerodyn_blade, read_polar_file};
use turbo_bem::nrel5mw::default_options;
use turbo_bem::{BemError, CpSurface, PolarFit, Rotor};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data")
        .join(name)
}

#[test]
fn aerodyn15_polar_equals_shipped_csv() {
    let ad = read_polar_file(&data("DU25_A17.ad15.dat")).unwrap();
    assert_eq!(ad.len(), 1);
    assert_eq!(ad[0].reynolds, Some(0.75e6));
    let csv = read_polar_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("data/nrel5mw/airfoils/DU25_A17.csv"),
    )
    .unwrap();
    assert_eq!(ad[0].alpha_rad, csv[0].alpha_rad);
    assert_eq!(ad[0].cl, csv[0].cl);
    assert_eq!(ad[0].cd, csv[0].cd);
}

#[test]
fn aerodyn15_blade_file() {
    let nodes = read_aerodyn_blade(&data("NRELOffshrBsline5MW_AeroDyn_blade.dat")).unwrap();
    assert_eq!(nodes.len(), 19);
    assert!((nodes[18].span_m - 61.4999).abs() < 1e-12);
    assert_eq!(nodes[18].airfoil_id, 8);
}

#[test]
fn rosco_round_trip_and_rosco_file() {
    let rotor = Rotor::nrel5mw(default_options(), PolarFit::CCBLADE).unwrap();
    let tsr: Vec<f64> = (0..5).map(|i| 4.0 + f64::from(i)).collect();
    let pitch: Vec<f64> = (0..3).map(|i| f64::from(i).to_radians()).collect();
    let s = CpSurface::compute(&rotor, &tsr, &pitch, 10.5).unwrap();
    let text = s.to_rosco_string("test");
    let back = CpSurface::from_rosco_str(&text, Path::new("mem.txt")).unwrap();
    for (a, b) in s.cp().iter().zip(back.cp()) {
        assert!((a - b).abs() < 1e-8);
    }
    assert_eq!(back.notes(), s.notes());
    assert!(!s.notes().is_empty());
    // The layout ROSCO's compiled reader (ReadCpFile) takes: fixed lines for the axes and the
    // tables, as in ROSCO's own file.
    let lines: Vec<&str> = text.lines().collect();
    let numbers = |l: &str| {
        l.split_whitespace()
            .map(|x| x.parse::<f64>().unwrap())
            .collect::<Vec<_>>()
            .len()
    };
    assert_eq!(numbers(lines[4]), 3, "line 5: the pitch vector");
    assert_eq!(numbers(lines[6]), 5, "line 7: the TSR vector");
    assert_eq!(numbers(lines[8]), 1, "line 9: the wind speed");
    for (table, first) in [
        ("Power", 12),
        ("Thrust", 12 + 5 + 4),
        ("Torque", 12 + 2 * (5 + 4)),
    ] {
        assert!(
            lines[first - 2].contains(table),
            "{table} at line {}",
            first - 1
        );
        assert_eq!(
            numbers(lines[first]),
            3,
            "{table}'s first row on line {}",
            first + 1
        );
    }
    let shipped = std::fs::read_to_string(data("rosco_Cp_Ct_Cq.NREL5MW.txt")).unwrap();
    let shipped: Vec<&str> = shipped.lines().collect();
    assert_eq!(numbers(shipped[4]), 36, "ROSCO's own file: pitch on line 5");
    assert_eq!(numbers(shipped[6]), 26, "ROSCO's own file: TSR on line 7");
    assert!(shipped[10].contains("Power") && numbers(shipped[12]) == 36);
    let rosco = CpSurface::load(&data("rosco_Cp_Ct_Cq.NREL5MW.txt")).unwrap();
    assert_eq!((rosco.tsr().len(), rosco.pitch_rad().len()), (26, 36));
}

#[test]
fn truncated_rosco_file_names_the_line() {
    let err = CpSurface::from_rosco_str("# Pitch angle vector\n0 1\n# TSR vector\n2 3\n# Wind speed vector\n10\n# Power coefficient\n\n0.1 0.2\n", Path::new("t.txt")).unwrap_err();
    assert!(matches!(err, BemError::Parse { .. }), "{err}");
    assert!(err.to_string().starts_with("t.txt:"), "{err}");
}

#[test]
fn missing_file_is_io() {
    let err = read_polar_file(Path::new("/nonexistent/x.dat")).unwrap_err();
    assert!(matches!(err, BemError::Io { .. }));
    assert!(err.to_string().contains("/nonexistent/x.dat"));
}
