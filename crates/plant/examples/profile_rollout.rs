//! Runs native rollouts for profilers: `cargo run --release -p turbo-plant --example profile_rollout`.
use std::sync::Arc;

use turbo_bem::nrel5mw::default_options;
use turbo_bem::{CpSurface, PolarFit, Rotor};
use turbo_plant::aero::Aero;
use turbo_plant::controller::Baseline;
use turbo_plant::env::EnvConfig;
use turbo_plant::plant::PlantConfig;
use turbo_plant::reward::{Reward, Tracking};
use turbo_plant::rollout::rollout;
use turbo_plant::wind::TurbulenceClass;
use turbo_plant::TurbineParams;

fn main() {
    let rotor = Rotor::nrel5mw(default_options(), PolarFit::CCBLADE).unwrap();
    let (tsr, pitch) = turbo_bem::nrel5mw::lookup_grid();
    let surface = Arc::new(CpSurface::compute(&rotor, &tsr, &pitch, 10.5).unwrap());
    let plant = PlantConfig::new(
        TurbineParams::nrel5mw(),
        Aero::Surface {
            surface,
            radius_m: 63.0,
        },
        0.025,
    )
    .unwrap();
    let wind = EnvConfig::kaimal_wind(10.5, TurbulenceClass::B, 90.0, 4000, 0.025);
    let reward = Reward::Tracking(Tracking {
        weight_tsr: 1.0,
        weight_power: 1.0,
    });
    let cfg = Arc::new(EnvConfig::seed_setup(plant, wind, reward, 7.7, 0.478).unwrap());
    let mut acc = 0.0;
    for seed in 0..50 {
        acc += rollout(&cfg, &mut Baseline::nrel5mw(), seed, false)
            .unwrap()
            .0
            .mean_power_w;
    }
    println!("{acc}");
}
