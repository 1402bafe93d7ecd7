//! Agreement with CCBlade (WISDEM 4.2.9) on the NREL 5-MW Cp surface.
//! Reference: tests/data/ccblade_nrel5mw_axisym_surface.csv (tsr 2..14 step 0.5, pitch -2..24 step 1,
//! U = 10.5 m/s, tip/hub loss, wake rotation and usecd on; see shared refs README).

use turbo_bem::nrel5mw::default_options;
use turbo_bem::{CpSurface, PolarFit, Rotor};

fn reference() -> Vec<[f64; 5]> {
    let text = include_str!("../../../tests/data/ccblade_nrel5mw_axisym_surface.csv");
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3], v[4]]
        })
        .collect()
}

#[test]
fn surface_matches_ccblade() {
    let rotor = Rotor::nrel5mw(default_options(), PolarFit::CCBLADE).unwrap();
    let tsr: Vec<f64> = (0..25).map(|i| 2.0 + 0.5 * f64::from(i)).collect();
    let pitch: Vec<f64> = (-2..=24).map(|d| f64::from(d).to_radians()).collect();
    let surf = CpSurface::compute(&rotor, &tsr, &pitch, 10.5).unwrap();
    let mut max_dcp: f64 = 0.0;
    let mut max_dct: f64 = 0.0;
    for (k, r) in reference().iter().enumerate() {
        let (cp, ct) = (surf.cp()[k], surf.ct()[k]);
        assert!(
            (tsr[k / 27] - r[0]).abs() < 1e-9 && (pitch[k % 27].to_degrees() - r[1]).abs() < 1e-9
        );
        if r[2] > 0.0 {
            max_dcp = max_dcp.max((cp - r[2]).abs());
        }
        max_dct = max_dct.max((ct - r[3]).abs());
    }
    let (cp_max, tsr_opt, pitch_opt) = surf.cp_max();
    eprintln!("max |dCp| = {max_dcp:.2e}, max |dCt| = {max_dct:.2e}, Cp_max = {cp_max:.5} at ({tsr_opt}, {:.1})", pitch_opt.to_degrees());
    assert!(max_dcp <= 0.002, "max |dCp| = {max_dcp}");
    assert!((cp_max - 0.4780).abs() <= 0.001, "Cp_max = {cp_max}");
    assert!((tsr_opt - 7.5).abs() < 1e-9 && pitch_opt.abs() < 1e-9);
}
