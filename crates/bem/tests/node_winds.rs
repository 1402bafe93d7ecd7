//! Node winds with lateral and vertical parts: a yawed (or tilted) rotor in a downwind wind is
//! the same as an aligned one in that wind turned the other way.

use turbo_bem::nrel5mw::default_options;
use turbo_bem::{BemOptions, HubMotion, NodeState, OperatingPoint, PolarFit, Rotor};

fn blade(
    options: BemOptions,
    winds: Option<&[[f64; 3]]>,
    op: &OperatingPoint,
    az: f64,
) -> Vec<NodeState> {
    let rotor = Rotor::nrel5mw(options, PolarFit::CCBLADE).unwrap();
    let mut nodes = vec![NodeState::default(); rotor.sections().len()];
    rotor
        .solve_blade_moving(op, az, &HubMotion::default(), winds, &mut nodes, false)
        .unwrap();
    nodes
}

fn assert_same(a: &[NodeState], b: &[NodeState]) {
    for (x, y) in a.iter().zip(b) {
        assert!(
            (x.np_n_m - y.np_n_m).abs() <= 1e-8 * x.np_n_m.abs().max(1.0),
            "{} {}",
            x.np_n_m,
            y.np_n_m
        );
        assert!(
            (x.tp_n_m - y.tp_n_m).abs() <= 1e-8 * x.tp_n_m.abs().max(1.0),
            "{} {}",
            x.tp_n_m,
            y.tp_n_m
        );
    }
}

const OP: OperatingPoint = OperatingPoint {
    wind_speed_m_s: 10.0,
    rotor_speed_rad_s: 1.2,
    pitch_rad: 0.02,
};

#[test]
fn downwind_node_winds_are_the_operating_points_wind() {
    let options = BemOptions {
        precone_rad: 2.5_f64.to_radians(),
        tilt_rad: 5.0_f64.to_radians(),
        yaw_rad: 10.0_f64.to_radians(),
        ..default_options()
    };
    let n = Rotor::nrel5mw(options, PolarFit::CCBLADE)
        .unwrap()
        .sections()
        .len();
    let winds = vec![[10.0, 0.0, 0.0]; n];
    for az in [0.0, 1.0, 2.5] {
        assert_same(
            &blade(options, None, &OP, az),
            &blade(options, Some(&winds), &OP, az),
        );
    }
}

#[test]
fn lateral_wind_is_yaw() {
    let gamma = 15.0_f64.to_radians();
    let yawed = BemOptions {
        yaw_rad: gamma,
        ..default_options()
    };
    let aligned = default_options();
    let n = Rotor::nrel5mw(aligned, PolarFit::CCBLADE)
        .unwrap()
        .sections()
        .len();
    // A rotor yawed by gamma sees (u, 0, 0) as an aligned one sees (u cos gamma, -u sin gamma, 0).
    let turned = vec![[10.0 * gamma.cos(), -10.0 * gamma.sin(), 0.0]; n];
    for az in [0.0, 0.7, 2.0, 4.0] {
        assert_same(
            &blade(yawed, None, &OP, az),
            &blade(aligned, Some(&turned), &OP, az),
        );
    }
    // and the lateral wind changes the loads, as yaw does.
    let straight = vec![[10.0 * gamma.cos(), 0.0, 0.0]; n];
    let a = blade(aligned, Some(&turned), &OP, 0.0);
    let b = blade(aligned, Some(&straight), &OP, 0.0);
    assert!((a[12].tp_n_m - b[12].tp_n_m).abs() > 1e-2 * b[12].tp_n_m.abs());
}

#[test]
fn vertical_wind_is_tilt() {
    let tau = 5.0_f64.to_radians();
    let tilted = BemOptions {
        tilt_rad: tau,
        ..default_options()
    };
    let level = default_options();
    let n = Rotor::nrel5mw(level, PolarFit::CCBLADE)
        .unwrap()
        .sections()
        .len();
    // A shaft tilted by tau sees (u, 0, 0) as a level one sees (u cos tau, 0, u sin tau).
    let turned = vec![[10.0 * tau.cos(), 0.0, 10.0 * tau.sin()]; n];
    for az in [0.0, 0.7, 2.0, 4.0] {
        assert_same(
            &blade(tilted, None, &OP, az),
            &blade(level, Some(&turned), &OP, az),
        );
    }
}

#[test]
fn node_winds_out_of_range_are_refused() {
    let n = Rotor::nrel5mw(default_options(), PolarFit::CCBLADE)
        .unwrap()
        .sections()
        .len();
    let rotor = Rotor::nrel5mw(default_options(), PolarFit::CCBLADE).unwrap();
    let mut nodes = vec![NodeState::default(); n];
    for bad in [[10.0, f64::NAN, 0.0], [10.0, 0.0, 1e3], [-1.0, 0.0, 0.0]] {
        let winds = vec![bad; n];
        let e = rotor
            .solve_blade_moving(
                &OP,
                0.0,
                &HubMotion::default(),
                Some(&winds),
                &mut nodes,
                false,
            )
            .unwrap_err();
        assert!(e.to_string().contains("wind"), "{e}");
    }
}
