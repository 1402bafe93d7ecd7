//! Runs native rollouts for profilers: `cargo run --release -p turbo-plant --example profile_rollout`.
use std::sync::Arc;

use turbo_plant::controller::Baseline;
use turbo_plant::nrel5mw::Nrel5mw;
use turbo_plant::rollout::rollout;

fn main() {
    let turbine = Nrel5mw::build().unwrap();
    let cfg = Arc::new(turbine.env_config(turbine.surface_aero(), 4000).unwrap());
    let mut acc = 0.0;
    for seed in 0..50 {
        acc += rollout(&cfg, &mut Baseline::nrel5mw(), seed, 0, false)
            .unwrap()
            .0
            .mean_power_w;
    }
    println!("{acc}");
}
