//! Hardening: every physical input is range-checked where it enters, and in-range input keeps
//! NaN and infinity out of the state, the observation and the reward.

use std::path::PathBuf;
use std::sync::Arc;

use proptest::prelude::*;
use turbo_plant::controller::{normalised_action, LinearScales, NativeController};
use turbo_plant::env::{check_num_envs, Env, EnvConfig, InitialState, WindSource};
use turbo_plant::filter::Sos;
use turbo_plant::nrel5mw::Nrel5mw;
use turbo_plant::params::TurbineParams;
use turbo_plant::plant::PlantConfig;
use turbo_plant::wind::{Kaimal, TurbulenceClass, WindSeries};
use turbo_plant::PlantError;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("turbo-hardening-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn config(steps: usize) -> EnvConfig {
    let n = Nrel5mw::shared().unwrap();
    n.env_config(n.surface_aero(), steps).unwrap()
}

fn kaimal(mean_m_s: f64, dt_s: f64) -> Kaimal {
    Kaimal {
        mean_m_s,
        class: TurbulenceClass::B,
        hub_height_m: 90.0,
        duration_s: 10.0,
        dt_s,
        match_sigma: false,
        rotor_radius_m: None,
    }
}

#[test]
fn out_of_range_inputs_are_refused() {
    for u in [-8.0, 0.0, 1e300, f64::NAN] {
        assert!(WindSeries::steady(u).is_err(), "{u}");
    }
    for mean in [1e308, 1e200, 0.5, -3.0] {
        assert!(
            matches!(
                kaimal(mean, 0.025).generate(0),
                Err(PlantError::OutOfRange { .. })
            ),
            "{mean}"
        );
    }
    let n = Nrel5mw::shared().unwrap();
    assert!(PlantConfig::new(TurbineParams::nrel5mw(), n.surface_aero(), 1e-300).is_err());
    let mut p = TurbineParams::nrel5mw();
    p.generator_inertia_kg_m2 = f64::INFINITY;
    assert!(matches!(p.validate(), Err(PlantError::NonFinite { .. })));
    let mut cfg = config(10);
    cfg.noise_sigma_m_s = 1e308;
    assert!(cfg.validate().is_err());
    let mut cfg = config(10);
    cfg.wind = WindSource::Kaimal(kaimal(1e200, 0.025));
    assert!(cfg.validate().is_err());
    assert!(Sos::butter_lowpass(5, 1e9, 1e308).is_err());
    assert!(Sos::butter_lowpass(5, 0.25, 40.0).is_ok());
    for n in [0, 100_001, usize::MAX] {
        assert!(check_num_envs(n).is_err());
    }
}

#[test]
fn params_file_errors_name_the_file_and_line() {
    let p = tmp("params.toml");
    let text = TurbineParams::nrel5mw().to_toml();
    let bad = text
        .lines()
        .map(|l| {
            if l.starts_with("rotor_inertia_kg_m2") {
                "rotor_inertia_kg_m2 = -1.0"
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&p, bad).unwrap();
    let msg = TurbineParams::load(&p).unwrap_err().to_string();
    let line = text
        .lines()
        .position(|l| l.starts_with("rotor_inertia_kg_m2"))
        .unwrap()
        + 1;
    assert!(
        msg.starts_with(&format!("{}:{line}: rotor_inertia_kg_m2", p.display())),
        "{msg}"
    );
}

#[test]
fn wind_files_truncated_or_out_of_range_name_the_line() {
    let csv = tmp("cut.csv");
    std::fs::write(&csv, "time_s,wind_speed_m_s\n0,9\n1,1").unwrap();
    let msg = WindSeries::read_csv(&csv).unwrap_err().to_string();
    assert!(msg.contains("line 3") && msg.contains("truncated"), "{msg}");
    std::fs::write(&csv, "time_s,wind_speed_m_s,dir\n0,9,0\n1,11\n").unwrap();
    let msg = WindSeries::read_csv(&csv).unwrap_err().to_string();
    assert!(msg.contains("line 3"), "{msg}");
    std::fs::write(&csv, "time_s,wind_speed_m_s\n0,9\n1,nan\n").unwrap();
    let msg = WindSeries::read_csv(&csv).unwrap_err().to_string();
    assert!(
        msg.contains("cut.csv") && msg.contains("line 3") && msg.contains("finite"),
        "{msg}"
    );
    let wnd = tmp("cut.wnd");
    std::fs::write(&wnd, "! t u\n0.0 10.24 0\n10.0 1").unwrap();
    let msg = WindSeries::read_uniform_wind(&wnd).unwrap_err().to_string();
    assert!(msg.contains("line 3"), "{msg}");
    std::fs::write(&wnd, "0.0 8.0\n10.0 -5.0\n").unwrap();
    let msg = WindSeries::read_uniform_wind(&wnd).unwrap_err().to_string();
    assert!(
        msg.contains("line 2") && msg.contains("0 < u <= 100"),
        "{msg}"
    );
}

#[test]
fn native_controllers_refuse_non_finite_w_and_clip_actions() {
    let cfg = config(10);
    for name in ["baseline", "pi", "linear"] {
        let s = LinearScales {
            w: Some([f64::INFINITY, 0.0, 0.0, 0.0]),
            ..LinearScales::default()
        };
        assert!(NativeController::new(name, &cfg, &s).is_err(), "{name}");
    }
    let p = TurbineParams::nrel5mw();
    assert_eq!(normalised_action(&p, (-1e9, 1e9)), [-1.0, 1.0]);
    let a = normalised_action(&p, (0.5 * p.max_pitch_rate_rad_s, 0.0));
    assert!((a[0] - 0.5).abs() < 1e-15);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// In-range inputs at their corners: a finite state, observation and reward at every step.
    #[test]
    fn in_range_envs_stay_finite(
        u in 1e-3f64..=100.0,
        dt in 1e-4f64..=1.0,
        weight in 0.0f64..=1e6,
        noise in 0.0f64..=10.0,
        actions in prop::collection::vec((-1.0f64..=1.0, -1.0f64..=1.0), 5),
    ) {
        let mut cfg = config(5);
        cfg.plant.dt_s = dt;
        cfg.wind = WindSource::Series(Arc::new(WindSeries::steady(u).unwrap()));
        cfg.noise_sigma_m_s = noise;
        // Trim has no steady state at some winds; the optimum start exists at every wind.
        cfg.initial = InitialState::Optimum;
        if let turbo_plant::reward::Reward::Tracking(t) = &mut cfg.reward {
            t.weight_power = weight;
            t.weight_tsr = weight;
        }
        cfg.filter = Sos::butter_lowpass(5, 0.25_f64.min(0.4 / dt), 1.0 / dt).unwrap();
        cfg.validate().unwrap();
        let mut env = Env::new(Arc::new(cfg), 0).unwrap();
        env.reset(Some(1)).unwrap();
        let mut obs = vec![0.0; env.config().obs_dim()];
        for (a, b) in actions {
            let o = env.step([a, b], &mut obs).unwrap();
            prop_assert!(o.reward.is_finite(), "reward {}", o.reward);
            prop_assert!(obs.iter().all(|v| v.is_finite()), "{obs:?}");
            let s = env.state();
            prop_assert!(s.rotor_speed_rad_s.is_finite() && s.pitch_rad.is_finite());
        }
    }

    /// Kaimal records over the whole valid mean range are finite.
    #[test]
    fn kaimal_in_range_is_finite(mean in 1.0f64..=50.0, seed in any::<u64>()) {
        let w = kaimal(mean, 0.05).generate(seed).unwrap();
        prop_assert!(w.speeds().iter().all(|v| v.is_finite()));
    }
}

#[test]
fn setpoint_actions_reach_setpoints_within_the_rate_limits() {
    use turbo_plant::controller::{setpoint_action, Measurement};
    let cfg = Arc::new(config(10));
    let p = cfg.plant.params.clone();
    let dt_s = cfg.plant.dt_s;
    let mut env = Env::new(Arc::clone(&cfg), 3).unwrap();
    let mut obs = vec![0.0; cfg.obs_dim()];
    let measure = |env: &Env| {
        let [rotor_speed_rad_s, pitch_rad, generator_torque_nm] = env.state().measured();
        Measurement {
            rotor_speed_rad_s,
            pitch_rad,
            generator_torque_nm,
            wind_m_s: 10.0,
            tower_top_fa_acc_m_s2: 0.0,
            dt_s,
        }
    };
    // Within the limits: the plant lands on the setpoints (to rounding).
    let m = measure(&env);
    let (pitch, torque) = (
        m.pitch_rad + 0.5 * p.max_pitch_rate_rad_s * dt_s,
        m.generator_torque_nm - 100.0,
    );
    env.step(setpoint_action(&p, &m, pitch, torque), &mut obs)
        .unwrap();
    let [_, got_pitch, got_torque] = env.state().measured();
    assert!((got_pitch - pitch).abs() < 1e-12, "{got_pitch} vs {pitch}");
    assert!(
        (got_torque - torque).abs() < 1e-9,
        "{got_torque} vs {torque}"
    );
    // Beyond them: clipped to full rate, toward the setpoint.
    let m = measure(&env);
    let a = setpoint_action(&p, &m, m.pitch_rad + 1.0, m.generator_torque_nm - 1e6);
    assert_eq!(a, [1.0, -1.0]);
}

#[test]
fn measurements_the_plant_cannot_make_are_refused() {
    // The fuzz pass of issue 13: an observed pitch of -1.2e16 rad made the baseline's gain
    // schedule negative and its anti-windup `clamp` panic.
    let p = turbo_plant::TurbineParams::nrel5mw();
    let good = turbo_plant::controller::Measurement {
        rotor_speed_rad_s: 1.2,
        pitch_rad: 0.0,
        generator_torque_nm: 40_000.0,
        wind_m_s: 10.0,
        tower_top_fa_acc_m_s2: 0.0,
        dt_s: 0.025,
    };
    assert!(good.validate(&p).is_ok());
    for bad in [
        turbo_plant::controller::Measurement {
            pitch_rad: -1.2e16,
            ..good
        },
        turbo_plant::controller::Measurement {
            pitch_rad: 2.0,
            ..good
        },
        turbo_plant::controller::Measurement {
            rotor_speed_rad_s: -1.0,
            ..good
        },
        turbo_plant::controller::Measurement {
            generator_torque_nm: 1e9,
            ..good
        },
        turbo_plant::controller::Measurement {
            wind_m_s: f64::NAN,
            ..good
        },
        turbo_plant::controller::Measurement {
            tower_top_fa_acc_m_s2: 1e300,
            ..good
        },
    ] {
        assert!(bad.validate(&p).is_err(), "{bad:?}");
    }
}
