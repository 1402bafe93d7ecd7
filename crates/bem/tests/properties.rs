//! Property tests: no panic and no NaN for any finite operating point, and physical limits.

use std::sync::OnceLock;

use proptest::prelude::*;
use turbo_bem::nrel5mw::default_options;
use turbo_bem::{BemOptions, NodeState, OperatingPoint, PolarFit, Rotor};

fn rotors() -> &'static [Rotor; 2] {
    static R: OnceLock<[Rotor; 2]> = OnceLock::new();
    R.get_or_init(|| {
        let asym = BemOptions {
            precone_rad: 2.5_f64.to_radians(),
            tilt_rad: 5.0_f64.to_radians(),
            yaw_rad: 20.0_f64.to_radians(),
            shear_exp: 0.2,
            n_sectors: Some(4),
            ..default_options()
        };
        [
            Rotor::nrel5mw(default_options(), PolarFit::CCBLADE).unwrap(),
            Rotor::nrel5mw(asym, PolarFit::Linear).unwrap(),
        ]
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn finite_results_below_betz(which in 0usize..2, u in 0.1f64..60.0, w in 0.0f64..5.0, pitch_deg in -30.0f64..95.0, azimuth_deg in -720.0f64..720.0) {
        let rotor = &rotors()[which];
        let op = OperatingPoint { wind_speed_m_s: u, rotor_speed_rad_s: w, pitch_rad: pitch_deg.to_radians() };
        let (t, nodes) = rotor.evaluate(&op).unwrap();
        for v in [t.thrust_n, t.torque_nm, t.power_w, t.cp, t.ct, t.cq, t.flap_moment_nm, t.edge_moment_nm] {
            prop_assert!(v.is_finite());
        }
        prop_assert!(t.cp < 16.0 / 27.0, "cp = {}", t.cp);
        for n in &nodes {
            prop_assert!(n.converged);
            for v in [n.phi_rad, n.alpha_rad, n.a, n.ap, n.cl, n.cd, n.w_m_s, n.reynolds, n.np_n_m, n.tp_n_m, n.loss_factor] {
                prop_assert!(v.is_finite());
            }
            prop_assert!((0.0..=1.0).contains(&n.loss_factor));
        }
        let blade = rotor.blade_loads(&op, azimuth_deg.to_radians()).unwrap();
        prop_assert!(blade.hub_force_n.iter().all(|f| f.is_finite()));
    }

    #[test]
    fn scratch_reuse_changes_nothing(u in 3.0f64..25.0, tsr in 1.0f64..14.0, pitch_deg in -2.0f64..30.0) {
        let rotor = &rotors()[0];
        let op = OperatingPoint { wind_speed_m_s: u, rotor_speed_rad_s: tsr * u / 63.0, pitch_rad: pitch_deg.to_radians() };
        let mut dirty = vec![NodeState { phi_rad: 1.0, a: 5.0, ..NodeState::default() }; rotor.sections().len()];
        let a = rotor.totals_with(&op, &mut dirty).unwrap();
        let (b, _) = rotor.evaluate(&op).unwrap();
        prop_assert_eq!(a, b);
    }

    #[test]
    fn non_finite_inputs_are_errors(bad in prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)], slot in 0usize..3) {
        let rotor = &rotors()[0];
        let mut v = [10.0, 1.0, 0.0];
        v[slot] = bad;
        let op = OperatingPoint { wind_speed_m_s: v[0], rotor_speed_rad_s: v[1], pitch_rad: v[2] };
        prop_assert!(rotor.evaluate(&op).is_err());
    }
}

#[test]
fn batch_equals_scalar() {
    let rotor = &rotors()[1];
    let ops: Vec<OperatingPoint> = (0..64)
        .map(|i| OperatingPoint {
            wind_speed_m_s: 4.0 + f64::from(i) * 0.3,
            rotor_speed_rad_s: 1.2,
            pitch_rad: (f64::from(i) * 0.25).to_radians(),
        })
        .collect();
    let batch = rotor.totals_many(&ops).unwrap();
    for (op, b) in ops.iter().zip(&batch) {
        assert_eq!(rotor.evaluate(op).unwrap().0, *b);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn warm_start_finds_the_same_root(u in 3.0f64..25.0, tsr in 1.0f64..14.0, pitch_deg in -2.0f64..30.0, az0 in 0.0f64..6.3, az1 in 0.0f64..6.3) {
        let rotor = &rotors()[1];
        let op = OperatingPoint { wind_speed_m_s: u, rotor_speed_rad_s: tsr * u / 63.0, pitch_rad: pitch_deg.to_radians() };
        let n = rotor.sections().len();
        let mut cold = vec![NodeState::default(); n];
        rotor.solve_blade(&op, az1, &mut cold).unwrap();
        let mut warm = vec![NodeState::default(); n];
        rotor.solve_blade(&op, az0, &mut warm).unwrap();
        rotor.solve_blade_warm(&op, az1, &mut warm).unwrap();
        for (c, w) in cold.iter().zip(&warm) {
            prop_assert!((c.phi_rad - w.phi_rad).abs() < 1e-10, "{} vs {}", c.phi_rad, w.phi_rad);
        }
    }

    /// A plant's warm start: the previous time step's solution at a nearby operating point.
    #[test]
    fn warm_start_from_the_previous_step_finds_the_cold_root(which in 0usize..2, u in 3.0f64..25.0, tsr in 1.0f64..14.0, pitch_deg in -2.0f64..30.0, az in 0.0f64..6.3, du in -0.2f64..0.2, dw in -0.01f64..0.01, dpitch_deg in -0.2f64..0.2, daz in 0.0f64..0.05) {
        let rotor = &rotors()[which];
        let before = OperatingPoint { wind_speed_m_s: u, rotor_speed_rad_s: tsr * u / 63.0, pitch_rad: pitch_deg.to_radians() };
        let op = OperatingPoint {
            wind_speed_m_s: u + du,
            rotor_speed_rad_s: (before.rotor_speed_rad_s + dw).max(0.0),
            pitch_rad: (pitch_deg + dpitch_deg).to_radians(),
        };
        let n = rotor.sections().len();
        let mut cold = vec![NodeState::default(); n];
        rotor.solve_blade(&op, az + daz, &mut cold).unwrap();
        let mut warm = vec![NodeState::default(); n];
        rotor.solve_blade(&before, az, &mut warm).unwrap();
        rotor.solve_blade_warm(&op, az + daz, &mut warm).unwrap();
        // Loads to 1e-8 of the blade's largest: at a root node carrying almost nothing (0.08 N/m
        // on the cylinder) the same phi to 1e-10 still moves its load by 2e-8 N/m.
        let scale = 1.0 + cold.iter().map(|c| c.np_n_m.abs().max(c.tp_n_m.abs())).fold(0.0, f64::max);
        for (c, w) in cold.iter().zip(&warm) {
            prop_assert!(w.converged);
            prop_assert!((c.phi_rad - w.phi_rad).abs() < 1e-10, "{} vs {}", c.phi_rad, w.phi_rad);
            prop_assert!((c.np_n_m - w.np_n_m).abs() <= 1e-8 * scale, "{} vs {}", c.np_n_m, w.np_n_m);
            prop_assert!((c.tp_n_m - w.tp_n_m).abs() <= 1e-8 * scale, "{} vs {}", c.tp_n_m, w.tp_n_m);
        }
    }
}

/// Warm starts step after step, as a plant makes them (0.025-s steps through a gust, a
/// speed-up and a pitch ramp, the blade turning): every step's roots are the cold solve's to
/// the solver's tolerance, on the axisymmetric and the tilted, yawed, sheared rotor.
#[test]
fn warm_starts_over_an_episode_track_the_cold_roots() {
    for rotor in rotors() {
        let n = rotor.sections().len();
        let mut warm = vec![NodeState::default(); n];
        let mut cold = vec![NodeState::default(); n];
        let mut worst = 0.0_f64;
        for k in 0..2000_u32 {
            let t = f64::from(k) * 0.025;
            let op = OperatingPoint {
                wind_speed_m_s: 10.5 + 3.0 * (0.7 * t).sin() + 0.4 * (5.3 * t).sin(),
                rotor_speed_rad_s: 1.0 + 0.3 * (0.2 * t).sin(),
                pitch_rad: (4.0 + 4.0 * (0.35 * t).sin()).to_radians(),
            };
            let azimuth = 1.2 * t;
            if k == 0 {
                rotor.solve_blade(&op, azimuth, &mut warm).unwrap();
            } else {
                rotor.solve_blade_warm(&op, azimuth, &mut warm).unwrap();
            }
            rotor.solve_blade(&op, azimuth, &mut cold).unwrap();
            for (c, w) in cold.iter().zip(&warm) {
                assert!(w.converged, "step {k}");
                worst = worst.max((c.phi_rad - w.phi_rad).abs());
            }
        }
        assert!(worst < 1e-10, "worst |phi_warm - phi_cold| = {worst:e} rad");
    }
}
