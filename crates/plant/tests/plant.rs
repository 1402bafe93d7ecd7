//! Checks of the plant that can fail: steady-state tsr, energy balance, surface vs BEM torque,
//! batch vs single env, autoreset, bad actions, native controllers.

use std::sync::{Arc, OnceLock};

use turbo_bem::nrel5mw::default_options;
use turbo_bem::{CpSurface, OperatingPoint, PolarFit, Rotor};
use turbo_plant::aero::{Aero, AeroScratch};
use turbo_plant::batch::{BatchBuffers, BatchEnv, BatchOutputs, InfoLayout};
use turbo_plant::controller::{Baseline, OptimalTorque, SeedPi};
use turbo_plant::env::{ActionForm, Env, EnvConfig, Outcome, WindSource, INFO_CHANNELS};
use turbo_plant::plant::{Integrator, PlantConfig};
use turbo_plant::reward::{LoadMitigation, LoadReference, LoadSet, Reward, Tracking};
use turbo_plant::rollout::{rollout, rollouts};
use turbo_plant::wind::{Kaimal, TurbulenceClass, WindSeries};
use turbo_plant::TurbineParams;

const DT: f64 = 0.025;

struct Fixture {
    rotor: Arc<Rotor>,
    surface: Arc<CpSurface>,
    tsr_opt: f64,
    cp_max: f64,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let rotor = Arc::new(Rotor::nrel5mw(default_options(), PolarFit::CCBLADE).unwrap());
        let (tsr, pitch) = turbo_bem::nrel5mw::lookup_grid();
        let surface = Arc::new(CpSurface::compute(&rotor, &tsr, &pitch, 10.5).unwrap());
        let (tsr_opt, cp_max) = rotor.cp_optimum(0.0, 4.0, 11.0).unwrap();
        Fixture {
            rotor,
            surface,
            tsr_opt,
            cp_max,
        }
    })
}

/// Generator-side optimal-torque gain K = rho pi R^5 Cp_max / (2 tsr*^3 N^3).
fn region2_k(f: &Fixture, p: &TurbineParams) -> f64 {
    0.5 * p.air_density_kg_m3 * std::f64::consts::PI * 63.0_f64.powi(5) * f.cp_max
        / f.tsr_opt.powi(3)
        / p.gearbox_ratio.powi(3)
}

fn config(aero: Aero, wind: WindSource, steps: usize, reward: Reward) -> Arc<EnvConfig> {
    let f = fixture();
    let plant = PlantConfig::new(TurbineParams::nrel5mw(), aero, DT).unwrap();
    let mut cfg = EnvConfig::seed_setup(plant, wind, reward, f.tsr_opt, f.cp_max).unwrap();
    cfg.episode_steps = steps;
    assert!((cfg.region2_k - region2_k(f, &cfg.plant.params)).abs() < 1e-12);
    Arc::new(cfg)
}

fn surface_aero() -> Aero {
    Aero::Surface {
        surface: Arc::clone(&fixture().surface),
        radius_m: 63.0,
        moment_arm_sq_m2: 0.0,
    }
}

fn tracking() -> Reward {
    Reward::Tracking(Tracking {
        weight_tsr: 1.0,
        weight_power: 1.0,
    })
}

fn kaimal(steps: usize) -> WindSource {
    WindSource::Kaimal(Kaimal {
        mean_m_s: 10.5,
        class: TurbulenceClass::B,
        hub_height_m: 90.0,
        duration_s: steps as f64 * DT,
        dt_s: DT,
        match_sigma: false,
        rotor_radius_m: None,
    })
}

#[test]
fn settles_at_the_optimal_tsr_under_the_optimal_torque_law() {
    let f = fixture();
    let p = TurbineParams::nrel5mw();
    let steady = WindSource::Series(Arc::new(WindSeries::steady(8.0).unwrap()));
    for aero in [
        surface_aero(),
        Aero::Bem {
            rotor: Arc::clone(&f.rotor),
        },
    ] {
        let cfg = config(aero, steady.clone(), 12_000, tracking());
        // Start away from the optimum: 20 % fast.
        let mut ctl = OptimalTorque {
            gearbox_ratio: p.gearbox_ratio,
            region2_k: region2_k(f, &p),
            max_torque_nm: p.max_generator_torque_nm,
        };
        let (s, log) = rollout(&cfg, &mut ctl, 1, 0, true).unwrap();
        let log = log.unwrap();
        let tsr = &log.columns[4 + INFO_CHANNELS.iter().position(|c| *c == "tsr").unwrap()];
        let last = tsr[tsr.len() - 1];
        assert!(
            (last - f.tsr_opt).abs() / f.tsr_opt < 0.01,
            "settled at tsr {last}, optimum {}",
            f.tsr_opt
        );
        assert!(
            s.capture_fraction > 0.98 && s.capture_fraction < 1.01,
            "capture {}",
            s.capture_fraction
        );
    }
}

#[test]
fn energy_balance_over_an_episode() {
    for integrator in [Integrator::Euler, Integrator::Rk4] {
        let mut cfg = (*config(surface_aero(), kaimal(4000), 4000, tracking())).clone();
        cfg.plant.integrator = integrator;
        let cfg = Arc::new(cfg);
        let (s, _) = rollout(&cfg, &mut Baseline::nrel5mw(), 3, 0, false).unwrap();
        let lhs = s.aero_energy_j;
        let rhs = s.electrical_energy_j + s.loss_energy_j + s.delta_kinetic_energy_j;
        let rel = (lhs - rhs).abs() / lhs;
        assert!(rel < 1e-6, "{integrator:?}: relative imbalance {rel:e}");
        assert!(s.delta_kinetic_energy_j.abs() > 0.0);
    }
}

#[test]
fn surface_and_bem_agree_on_torque() {
    let f = fixture();
    let rho = 1.225;
    let bem = Aero::Bem {
        rotor: Arc::clone(&f.rotor),
    };
    let surf = surface_aero();
    let rated_torque = 5.0e6 / (12.1 * std::f64::consts::PI / 30.0);
    let mut worst: f64 = 0.0;
    for iu in 0..8 {
        let u = 5.0 + 2.0 * f64::from(iu);
        for it in 0..12 {
            let tsr = 3.0 + 0.77 * f64::from(it);
            for ip in 0..6 {
                let pitch = (2.7 * f64::from(ip)).to_radians();
                let w = tsr * u / 63.0;
                // The operating range: rotor speeds up to the 20 % over-speed limit.
                if w > 1.2 * 12.1 * std::f64::consts::PI / 30.0 {
                    continue;
                }
                let a = bem
                    .evaluate(u, w, pitch, 0.0, rho, &mut AeroScratch::default())
                    .unwrap()
                    .torque_nm;
                let b = surf
                    .evaluate(u, w, pitch, 0.0, rho, &mut AeroScratch::default())
                    .unwrap()
                    .torque_nm;
                // Relative where the torque matters, against rated torque where it is small.
                worst = worst.max((a - b).abs() / a.abs().max(0.1 * rated_torque));
            }
        }
    }
    assert!(worst < 0.005, "worst torque difference {worst:.4}");
}

#[test]
fn bem_aero_reference_blade_matches_the_rotor() {
    let f = fixture();
    let aero = Aero::Bem {
        rotor: Arc::clone(&f.rotor),
    };
    let (u, w, pitch, az) = (10.5, 1.2, 0.02, 1.1);
    let loads = aero
        .evaluate(u, w, pitch, az, 1.225, &mut AeroScratch::default())
        .unwrap();
    let op = OperatingPoint {
        wind_speed_m_s: u,
        rotor_speed_rad_s: w,
        pitch_rad: pitch,
    };
    let blade = f.rotor.blade_loads(&op, az).unwrap();
    for k in 0..3 {
        assert!(
            (loads.blade_force_n[k] - blade.hub_force_n[k]).abs()
                < 1e-6 * blade.hub_force_n[0].abs()
        );
    }
    let (totals, _) = f.rotor.evaluate(&op).unwrap();
    assert!((loads.torque_nm - totals.torque_nm).abs() < 1e-9 * totals.torque_nm);
}

/// Steps a batch of `n` and `n` single envs side by side with the same actions (some NaN, some
/// out of range); every output must agree bit for bit. Returns the number of autoresets.
fn assert_batch_equals_singles(cfg: &Arc<EnvConfig>, n: usize, steps: usize) -> usize {
    let mut batch = BatchEnv::new(Arc::clone(cfg), n, 100).unwrap();
    // The same batch with its info written channel-major, and without info into float32
    // observations.
    let mut by_channel = batch.clone();
    let mut skipped = batch.clone();
    let mut singles: Vec<Env> = (0..n as u64)
        .map(|i| Env::new(Arc::clone(cfg), 100 + i).unwrap())
        .collect();
    let d = cfg.obs_dim();
    let m = INFO_CHANNELS.len();
    let mut out = BatchBuffers::for_batch(&batch);
    let mut out_c = BatchBuffers::for_batch(&by_channel);
    let mut obs_f32 = vec![0.0_f32; n * d];
    let (mut rew_s, mut term_s, mut trunc_s) = (vec![0.0; n], vec![false; n], vec![false; n]);
    let mut single_obs = vec![0.0; d];
    let mut single_info = vec![0.0; m];
    let mut resets = 0;
    for t in 0..steps {
        let actions: Vec<f64> = (0..2 * n)
            .map(|k| match (t * 7 + k * 3) % 13 {
                12 => f64::NAN,
                r => r as f64 / 5.0 - 1.2,
            })
            .collect();
        batch.step(&actions, &mut out.outputs()).unwrap();
        by_channel
            .step_with(&actions, &mut out_c.outputs(), InfoLayout::ChannelMajor)
            .unwrap();
        let mut out_s = BatchOutputs {
            obs: &mut obs_f32,
            rewards: &mut rew_s,
            terminated: &mut term_s,
            truncated: &mut trunc_s,
            info: &mut [],
        };
        skipped
            .step_with(&actions, &mut out_s, InfoLayout::Skip)
            .unwrap();
        let (obs, info) = (&out.obs, &out.info);
        assert_eq!(out_c.obs, out.obs);
        for (a, b) in obs_f32.iter().zip(obs) {
            assert_eq!(a.to_bits(), (*b as f32).to_bits());
        }
        assert!(rew_s
            .iter()
            .zip(&out.rewards)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!((&term_s, &trunc_s), (&out.terminated, &out.truncated));
        let info_c = &out_c.info;
        for i in 0..n {
            for k in 0..m {
                assert_eq!(info_c[k * n + i].to_bits(), info[i * m + k].to_bits());
            }
        }
        for (i, env) in singles.iter_mut().enumerate() {
            let o = env
                .step([actions[2 * i], actions[2 * i + 1]], &mut single_obs)
                .unwrap();
            let s = env.state();
            o.write_info(
                s.rotor_speed_rad_s,
                s.pitch_rad,
                s.generator_torque_nm,
                &mut single_info,
            );
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(&obs[d * i..d * (i + 1)]),
                bits(&single_obs),
                "obs, env {i}, step {t}"
            );
            assert_eq!(
                bits(&info[m * i..m * (i + 1)]),
                bits(&single_info),
                "info, env {i}, step {t}"
            );
            assert_eq!(out.rewards[i].to_bits(), o.reward.to_bits());
            assert_eq!(
                (out.terminated[i], out.truncated[i]),
                (o.terminated, o.truncated)
            );
            assert_eq!(batch.episode_wind(i).unwrap(), env.episode_wind());
            resets += usize::from(o.reset);
        }
    }
    resets
}

#[test]
fn batch_equals_single_envs_bit_for_bit() {
    // 70 envs span two blocks of lanes.
    let cfg = config(surface_aero(), kaimal(50), 50, tracking());
    // 50-step episodes: truncated at steps 50 and 101, autoreset on the following step.
    assert_eq!(assert_batch_equals_singles(&cfg, 70, 130), 2 * 70);
}

#[test]
fn batch_equals_single_envs_with_rk4_bem_loads_and_termination() {
    let f = fixture();
    let reward = Reward::LoadMitigation(LoadMitigation {
        weight_power: 1.0,
        weight_loads: 0.5,
        loads: LoadSet::Blade,
        reference: LoadReference {
            blade_force_n: [3e5, 1e5, 1e5],
            ..LoadReference::default()
        },
    });
    let mut cfg = (*config(
        Aero::Bem {
            rotor: Arc::clone(&f.rotor),
        },
        kaimal(30),
        30,
        reward,
    ))
    .clone();
    cfg.plant.integrator = Integrator::Rk4;
    cfg.channels = turbo_plant::env::Channels {
        pitch: true,
        torque: true,
        wind_raw: true,
        tsr: true,
        motion: {
            let mut m = [false; turbo_plant::env::MOTION_CHANNELS.len()];
            m[..2].fill(true);
            m
        },
    };
    assert!(assert_batch_equals_singles(&Arc::new(cfg), 3, 40) >= 3);
    // Over-speed termination on the lookup path: a low limit ends episodes early.
    let mut cfg = (*config(surface_aero(), kaimal(200), 200, tracking())).clone();
    cfg.speed.trip = true;
    cfg.plant.params.rated_rotor_speed_rad_s = 1.0;
    cfg.plant.params.max_rotor_speed_rad_s = 1.2;
    assert!(assert_batch_equals_singles(&Arc::new(cfg), 4, 150) > 4);
}

#[test]
fn autoreset_is_next_step() {
    let cfg = config(surface_aero(), kaimal(3), 3, tracking());
    let mut env = Env::new(Arc::clone(&cfg), 9).unwrap();
    let mut obs = vec![0.0; 2];
    let first_wind = env.episode_wind().to_vec();
    let outs: Vec<_> = (0..5)
        .map(|_| env.step([0.0, 0.0], &mut obs).unwrap())
        .collect();
    assert!(outs[2].truncated && !outs[2].reset);
    assert!(outs[3].reset && outs[3].reward == 0.0 && !outs[3].truncated);
    assert_ne!(env.episode_wind(), &first_wind[..]);
    // The same seed gives the same episodes.
    let mut again = Env::new(cfg, 9).unwrap();
    assert_eq!(again.episode_wind(), &first_wind[..]);
    let o = again.step([0.0, 0.0], &mut obs).unwrap();
    assert_eq!(o.reward.to_bits(), outs[0].reward.to_bits());
}

#[test]
fn nan_actions_are_flagged_and_never_reach_the_state() {
    let cfg = config(surface_aero(), kaimal(10), 10, tracking());
    let mut env = Env::new(cfg, 1).unwrap();
    let mut obs = vec![0.0; 2];
    let before = env.state().pitch_rad;
    let o = env.step([f64::NAN, 0.5], &mut obs).unwrap();
    assert!(o.invalid_action);
    assert_eq!(env.state().pitch_rad, before);
    assert!(obs.iter().all(|v| v.is_finite()));
    let o = env.step([5.0, -5.0], &mut obs).unwrap();
    assert!(!o.invalid_action && o.info.pitch_saturation.rate && o.info.torque_saturation.rate);
}

#[test]
fn native_controllers_run_in_parallel() {
    let cfg = config(surface_aero(), kaimal(4000), 4000, tracking());
    let jobs: Vec<(Box<dyn turbo_plant::controller::Controller>, u64, u64)> = vec![
        (Box::new(Baseline::nrel5mw()), 1, 0),
        (Box::new(SeedPi::nrel5mw()), 1, 0),
        (Box::new(Baseline::nrel5mw()), 2, 0),
    ];
    let out = rollouts(&cfg, jobs, false).unwrap();
    for (s, _) in &out {
        assert_eq!(s.steps, 4000);
        assert!(
            s.mean_power_w > 2.0e6 && s.mean_power_w < 5.5e6,
            "{}",
            s.mean_power_w
        );
        assert!(
            s.capture_fraction > 0.8 && s.capture_fraction < 1.05,
            "{}",
            s.capture_fraction
        );
        assert!(s.cp_max_bound_w > 3.0e6);
    }
    // Rollouts are deterministic: the same controller and seed reproduce the summary.
    let again = rollout(&cfg, &mut Baseline::nrel5mw(), 1, 0, false)
        .unwrap()
        .0;
    assert_eq!(again, out[0].0);
}

#[test]
fn load_reward_needs_bem() {
    let r = Reward::LoadMitigation(LoadMitigation {
        weight_power: 1.0,
        weight_loads: 1.0,
        loads: LoadSet::Blade,
        reference: LoadReference {
            blade_force_n: [1e5, 1e5, 1e5],
            ..LoadReference::default()
        },
    });
    let cfg = config(surface_aero(), kaimal(10), 10, r);
    assert!(Env::new(cfg, 0).is_err());
    let cfg = config(
        Aero::Bem {
            rotor: Arc::clone(&fixture().rotor),
        },
        kaimal(10),
        10,
        r,
    );
    let mut env = Env::new(cfg, 0).unwrap();
    let mut obs = vec![0.0; 2];
    let o = env.step([0.0, 0.0], &mut obs).unwrap();
    assert!(o.reward.is_finite() && o.info.loads.blade_force_n[1].abs() > 0.0);
}

#[test]
fn rotor_totals_cancel_in_plane_under_uniform_inflow() {
    let f = fixture();
    let aero = Aero::Bem {
        rotor: Arc::clone(&f.rotor),
    };
    let l = aero
        .evaluate(10.5, 1.2, 0.02, 0.7, 1.225, &mut AeroScratch::default())
        .unwrap();
    let [fx, fy, fz] = l.rotor_force_n;
    assert!((fx - l.thrust_n).abs() < 1e-9 * l.thrust_n);
    assert!(fy.abs() < 1e-9 * fx && fz.abs() < 1e-9 * fx, "{fy} {fz}");
    assert!(l
        .rotor_moment_nm
        .iter()
        .all(|m| m.abs() < 1e-9 * l.flap_moment_nm));
    // The reference blade alone carries in-plane force.
    assert!(l.blade_force_n[1].abs() > 1e3 || l.blade_force_n[2].abs() > 1e3);
    // Shear makes the rotor nod: a tilt moment, and in-plane forces that no longer cancel.
    let mut opts = turbo_bem::nrel5mw::default_options();
    opts.shear_exp = 0.2;
    let sheared = Aero::Bem {
        rotor: Arc::new(Rotor::nrel5mw(opts, PolarFit::CCBLADE).unwrap()),
    };
    let l = sheared
        .evaluate(10.5, 1.2, 0.02, 0.7, 1.225, &mut AeroScratch::default())
        .unwrap();
    assert!(l.rotor_moment_nm[0].abs() > 1e4, "{:?}", l.rotor_moment_nm);
}

#[test]
fn episodes_start_from_the_baselines_trim() {
    let f = fixture();
    for u in [7.0, 10.5, 16.0] {
        let steady = WindSource::Series(Arc::new(WindSeries::steady(u).unwrap()));
        let mut cfg = (*config(surface_aero(), steady, 400, tracking())).clone();
        cfg.noise_sigma_m_s = 0.0;
        let cfg = Arc::new(cfg);
        let (s, _) = rollout(&cfg, &mut Baseline::nrel5mw(), 1, 0, false).unwrap();
        let w0 = Env::new(Arc::clone(&cfg), 1)
            .unwrap()
            .state()
            .rotor_speed_rad_s;
        let rated = cfg.plant.params.rated_rotor_speed_rad_s;
        assert!(w0 <= 1.01 * rated, "u = {u}: starts at {w0}");
        // At rest: the rotor speed does not drift over 10 s.
        assert!(
            (s.max_rotor_speed_rad_s - s.min_rotor_speed_rad_s) < 1e-4 * w0,
            "u = {u}: {} .. {}",
            s.min_rotor_speed_rad_s,
            s.max_rotor_speed_rad_s
        );
        if u > 12.0 {
            assert!(
                (s.mean_power_w - 5.0e6).abs() < 0.01 * 5.0e6,
                "{}",
                s.mean_power_w
            );
            assert!(s.mean_pitch_rad > 0.05);
        } else {
            assert!(s.mean_pitch_rad == 0.0);
        }
        let _ = f;
    }
}

#[test]
fn an_overspeed_trip_ends_the_episode_with_its_penalty() {
    let mut cfg = (*config(surface_aero(), kaimal(4000), 4000, tracking())).clone();
    cfg.wind = EnvConfig::kaimal_wind(12.0, TurbulenceClass::B, 90.0, Some(600.0), 4000, DT);
    let cfg = Arc::new(cfg);
    let mut env = Env::new(Arc::clone(&cfg), 3).unwrap();
    let mut obs = vec![0.0; 2];
    // Torque to zero and pitch held: the rotor runs away.
    let mut last = None;
    for _ in 0..4000 {
        let o = env.step([0.0, -1.0], &mut obs).unwrap();
        if o.terminated || o.truncated {
            last = Some(o);
            break;
        }
    }
    let o = last.unwrap();
    assert!(o.terminated && o.info.overspeed);
    let left = (cfg.episode_steps - env.step_index()) as f64;
    assert!(
        o.reward < -2.0 * left + 1e-9 && o.reward > -2.0 * left - 5.0,
        "{}",
        o.reward
    );
    assert!(env.state().rotor_speed_rad_s > cfg.plant.params.max_rotor_speed_rad_s);
    // Without the trip the same run goes on.
    let mut free = (*cfg).clone();
    free.speed.trip = false;
    let mut env = Env::new(Arc::new(free), 3).unwrap();
    let o = (0..3000)
        .map(|_| env.step([0.0, -1.0], &mut obs).unwrap())
        .last()
        .unwrap();
    assert!(!o.terminated && o.reward < -0.5);
}

#[test]
fn rollouts_play_any_episode_of_a_seeds_sequence() {
    let cfg = config(surface_aero(), kaimal(100), 100, tracking());
    let mut env = Env::new(Arc::clone(&cfg), 42).unwrap();
    env.reset(None).unwrap();
    env.reset(None).unwrap();
    let third = env.episode_wind().to_vec();
    let mut again = Env::new(Arc::clone(&cfg), 0).unwrap();
    again.reset_at(42, 2).unwrap();
    assert_eq!(again.episode_wind(), &third[..]);
    let (a, _) = rollout(&cfg, &mut Baseline::nrel5mw(), 42, 2, false).unwrap();
    assert_eq!(a.episode, 2);
    let (b, _) = rollout(&cfg, &mut Baseline::nrel5mw(), 42, 0, false).unwrap();
    assert_ne!(a.total_reward, b.total_reward);
}

#[test]
fn the_pis_reference_loads_normalise_r2() {
    let f = fixture();
    let mut cfg = (*config(
        Aero::Bem {
            rotor: Arc::clone(&f.rotor),
        },
        kaimal(400),
        400,
        tracking(),
    ))
    .clone();
    cfg.wind = EnvConfig::kaimal_wind(10.5, TurbulenceClass::B, 90.0, Some(600.0), 400, DT);
    let r = turbo_plant::rollout::pi_reference(&cfg).unwrap();
    assert!(r.power_w > 2e6 && r.power_w < 5.1e6, "{r:?}");
    assert!(r.fx_n > 2e5 && r.fx_n < 1e6, "{r:?}");
    assert!(
        r.blade_force_n.iter().all(|v| *v > 1e3) && r.fx_rate_n_s > 0.0,
        "{r:?}"
    );
    cfg.reward = Reward::LoadMitigation(LoadMitigation {
        weight_power: 1.0,
        weight_loads: 1.0,
        loads: LoadSet::Thrust,
        reference: r,
    });
    let cfg = Arc::new(cfg);
    let (s, _) = rollout(&cfg, &mut SeedPi::for_config(&cfg), 0, 0, false).unwrap();
    // The PI on one of the reference winds: power share minus about one unit of load.
    let per_step = s.total_reward / s.steps as f64;
    assert!(per_step > -0.6 && per_step < 0.2, "{per_step}");
}

#[test]
fn batch_equals_single_envs_with_pi_residual_actions_and_action_repeat() {
    let mut cfg = (*config(surface_aero(), kaimal(95), 95, tracking())).clone();
    cfg.action = ActionForm::PiResidual {
        pitch_rad: 2f64.to_radians(),
        torque_nm: 4000.0,
    };
    cfg.action_repeat = 10;
    // 95-step episodes of 10-step decisions: the tenth decision ends after 5 plant steps.
    let resets = assert_batch_equals_singles(&Arc::new(cfg), 5, 25);
    assert_eq!(resets, 2 * 5);
}

#[test]
fn an_action_repeat_sums_the_rewards_of_its_plant_steps() {
    let cfg = config(surface_aero(), kaimal(40), 40, tracking());
    let mut repeated = (*cfg).clone();
    repeated.action_repeat = 4;
    let mut one = Env::new(Arc::clone(&cfg), 3).unwrap();
    let mut four = Env::new(Arc::new(repeated), 3).unwrap();
    let (mut obs1, mut obs4) = (vec![0.0; 2], vec![0.0; 2]);
    for k in 0..10 {
        let a = [0.1 * f64::from(k % 3) - 0.1, 0.2];
        let mut sum = 0.0;
        let mut last = Outcome::default();
        for _ in 0..4 {
            last = one.step(a, &mut obs1).unwrap();
            sum += last.reward;
        }
        let o = four.step(a, &mut obs4).unwrap();
        assert_eq!(o.reward.to_bits(), sum.to_bits(), "decision {k}");
        assert_eq!(obs4, obs1);
        assert_eq!(o.truncated, last.truncated);
    }
    assert!(four.step([0.0; 2], &mut obs4).unwrap().reset);
}

/// The return of one episode of env seed `seed` played with actions of 0.
fn zero_action_return(cfg: &Arc<EnvConfig>, seed: u64) -> f64 {
    let mut env = Env::new(Arc::clone(cfg), seed).unwrap();
    let mut obs = vec![0.0; cfg.obs_dim()];
    let mut total = 0.0;
    loop {
        let o = env.step([0.0, 0.0], &mut obs).unwrap();
        total += o.reward;
        if o.terminated || o.truncated {
            return total;
        }
    }
}

#[test]
fn a_zero_pi_residual_is_the_pi() {
    let cfg = config(surface_aero(), kaimal(400), 400, tracking());
    let (pi, _) = rollout(&cfg, &mut SeedPi::for_config(&cfg), 7, 0, false).unwrap();
    let mut residual = (*cfg).clone();
    residual.action = ActionForm::PiResidual {
        pitch_rad: 0.05,
        torque_nm: 5000.0,
    };
    let residual = Arc::new(residual);
    let total = zero_action_return(&residual, 7);
    // The PI's rates round-trip through the normalised action in the rollout: equal to round-off.
    assert!(
        (total - pi.total_reward).abs() < 1e-9 * pi.total_reward.abs(),
        "{total} {}",
        pi.total_reward
    );
    // Native controllers refuse an env whose actions are not rates.
    let err = rollout(&residual, &mut SeedPi::for_config(&residual), 7, 0, false).unwrap_err();
    assert!(err.to_string().contains("action"), "{err}");
}

#[test]
fn reset_lanes_starts_what_the_autoreset_would() {
    let cfg = config(surface_aero(), kaimal(20), 20, tracking());
    let mut a = BatchEnv::new(Arc::clone(&cfg), 3, 5).unwrap();
    let mut b = a.clone();
    let mut out_a = BatchBuffers::for_batch(&a);
    let mut out_b = BatchBuffers::for_batch(&b);
    let act = vec![0.1; 6];
    for _ in 0..7 {
        a.step(&act, &mut out_a.outputs()).unwrap();
        b.step(&act, &mut out_b.outputs()).unwrap();
    }
    // Lane 1 starts its next episode now in `b`; in `a` it plays on to its end and autoresets.
    let mut obs = out_b.obs.clone();
    b.reset_lanes(&[false, true, false], &mut obs).unwrap();
    assert_eq!(obs[..2], out_b.obs[..2]);
    assert_eq!(b.episode_wind(0), a.episode_wind(0));
    let mut guard = 0;
    while !out_a.truncated[1] {
        a.step(&act, &mut out_a.outputs()).unwrap();
        guard += 1;
        assert!(guard < 30);
    }
    a.step(&act, &mut out_a.outputs()).unwrap(); // the autoreset step
    assert_eq!(a.episode_wind(1), b.episode_wind(1));
    assert_eq!(out_a.obs[2..4], obs[2..4]);
    assert!(b.reset_lanes(&[true], &mut obs).is_err());
}

/// Episodes cut from one record (`episodes_per_record`): each plays the next window of the
/// record its group's first episode seeds, whatever order it is reached in; the batch equals
/// single envs bit for bit; rollouts give the same results however they are grouped.
#[test]
fn episodes_cut_from_one_record() {
    let mut c = (*config(surface_aero(), kaimal(200), 50, tracking())).clone();
    c.episodes_per_record = 4;
    let cfg = Arc::new(c);
    // The record of episodes 0-3 of seed 9: the first episode's window is its start.
    let mut env = Env::new(Arc::clone(&cfg), 9).unwrap();
    let mut windows = vec![env.episode_wind().to_vec()];
    for _ in 0..5 {
        env.reset(None).unwrap();
        windows.push(env.episode_wind().to_vec());
    }
    // Consecutive windows of one record join end to start; the fifth episode starts a new one.
    for j in 0..3 {
        assert_eq!(windows[j][50], windows[j + 1][0], "window {j}");
    }
    assert_ne!(windows[3][50], windows[4][0]);
    assert_ne!(windows[0], windows[4]);
    // Any episode reached directly plays the same window.
    for (j, w) in windows.iter().enumerate() {
        let direct = Env::new_at(Arc::clone(&cfg), 9, j as u64).unwrap();
        assert_eq!(direct.episode_wind(), &w[..], "episode {j}");
    }
    // With one episode per record, episode 0 is the same as the first window here.
    let mut one = (*cfg).clone();
    one.episodes_per_record = 1;
    let one = Arc::new(one);
    let e0 = Env::new(Arc::clone(&one), 9).unwrap();
    assert_eq!(e0.episode_wind(), &windows[0][..]);
    let mut e1 = Env::new(Arc::clone(&one), 9).unwrap();
    e1.reset(None).unwrap();
    assert_ne!(e1.episode_wind(), &windows[1][..]);
    // 50-step episodes: 2 autoresets per lane over 130 steps, with windows 0-2 of each record.
    assert_eq!(assert_batch_equals_singles(&cfg, 70, 130), 2 * 70);
    // Rollouts: grouped on one env or each alone, the same summaries.
    let jobs = |order: &[u64]| -> Vec<(Box<dyn turbo_plant::controller::Controller>, u64, u64)> {
        order
            .iter()
            .map(|&e| {
                (
                    Box::new(Baseline::nrel5mw()) as Box<dyn turbo_plant::controller::Controller>,
                    9,
                    e,
                )
            })
            .collect()
    };
    let grouped = rollouts(&cfg, jobs(&[0, 1, 2, 3, 4, 5]), false).unwrap();
    let scattered = rollouts(&cfg, jobs(&[5, 0, 3, 1, 4, 2]), false).unwrap();
    for (e, j) in [5usize, 0, 3, 1, 4, 2].iter().zip(0..) {
        assert_eq!(scattered[j].0, grouped[*e].0, "episode {e}");
        let (alone, _) = rollout(&cfg, &mut Baseline::nrel5mw(), 9, *e as u64, false).unwrap();
        assert_eq!(alone, grouped[*e].0);
    }
}

#[test]
fn episodes_per_record_is_checked() {
    let base = (*config(surface_aero(), kaimal(200), 50, tracking())).clone();
    for (k, ok) in [(0, false), (4, true), (5, false)] {
        let mut c = base.clone();
        c.episodes_per_record = k;
        assert_eq!(
            c.validate().is_ok(),
            ok,
            "{k} episodes of 50 steps in a 200-step record"
        );
        if !ok {
            assert!(c
                .validate()
                .unwrap_err()
                .to_string()
                .contains("wind_episodes_per_record"));
        }
    }
    let mut series = (*config(
        surface_aero(),
        WindSource::Series(Arc::new(WindSeries::steady(8.0).unwrap())),
        50,
        tracking(),
    ))
    .clone();
    series.episodes_per_record = 2;
    assert!(series.validate().is_err());
}

#[test]
fn a_zero_baseline_residual_is_the_baseline() {
    let cfg = config(surface_aero(), kaimal(400), 400, tracking());
    let (base, _) = rollout(&cfg, &mut cfg.baseline.clone(), 7, 0, false).unwrap();
    let mut residual = (*cfg).clone();
    residual.action = ActionForm::BaselineResidual {
        pitch_rad: 0.05,
        torque_nm: 5000.0,
    };
    let total = zero_action_return(&Arc::new(residual), 7);
    assert!(
        (total - base.total_reward).abs() < 1e-9 * base.total_reward.abs(),
        "{total} {}",
        base.total_reward
    );
}

#[test]
fn batch_equals_single_envs_with_baseline_residual_actions() {
    let mut cfg = (*config(surface_aero(), kaimal(95), 95, tracking())).clone();
    cfg.action = ActionForm::BaselineResidual {
        pitch_rad: 2f64.to_radians(),
        torque_nm: 4000.0,
    };
    cfg.action_repeat = 10;
    let resets = assert_batch_equals_singles(&Arc::new(cfg), 5, 25);
    assert_eq!(resets, 2 * 5);
}
