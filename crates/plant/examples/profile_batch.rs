//! Steps a lookup-aerodynamics batch for profilers:
//! `cargo run --release -p turbo-plant --example profile_batch`.
use std::sync::Arc;

use turbo_bem::nrel5mw::default_options;
use turbo_bem::{CpSurface, PolarFit, Rotor};
use turbo_plant::aero::Aero;
use turbo_plant::batch::{BatchBuffers, BatchEnv};
use turbo_plant::env::EnvConfig;
use turbo_plant::plant::PlantConfig;
use turbo_plant::reward::{Reward, Tracking};
use turbo_plant::wind::TurbulenceClass;
use turbo_plant::TurbineParams;

fn main() {
    let rotor = Rotor::nrel5mw(default_options(), PolarFit::CCBLADE).unwrap();
    let (tsr, pitch) = turbo_bem::nrel5mw::lookup_grid();
    let surface = Arc::new(CpSurface::compute(&rotor, &tsr, &pitch, 10.5).unwrap());
    let aero = Aero::Surface {
        surface,
        radius_m: 63.0,
    };
    let plant = PlantConfig::new(TurbineParams::nrel5mw(), aero, 0.025).unwrap();
    let wind = EnvConfig::kaimal_wind(10.5, TurbulenceClass::B, 90.0, 4000, 0.025);
    let reward = Reward::Tracking(Tracking {
        weight_tsr: 1.0,
        weight_power: 1.0,
    });
    let cfg = Arc::new(EnvConfig::seed_setup(plant, wind, reward, 7.7, 0.478).unwrap());
    let n: usize = std::env::var("N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1024);
    let mut env = BatchEnv::new(cfg, n, 0).unwrap();
    let actions = vec![0.0; 2 * n];
    let mut out = BatchBuffers::for_batch(&env);
    let t0 = std::time::Instant::now();
    let steps: usize = std::env::var("STEPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(400);
    for _ in 0..steps {
        env.step(&actions, &mut out.outputs()).unwrap();
    }
    let s = t0.elapsed().as_secs_f64();
    println!(
        "{:.2} M steps/s, mean reward {}",
        (steps * n) as f64 / s / 1e6,
        out.rewards.iter().sum::<f64>() / n as f64
    );
}
