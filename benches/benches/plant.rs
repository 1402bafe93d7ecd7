//! Criterion benchmarks of the plant: native rollouts (steps per second on one core) with
//! lookup and BEM-coupled aerodynamics. The ROSCO comparison lives in a Python bench script.

use std::hint::black_box;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use turbo_bem::nrel5mw::default_options;
use turbo_bem::{CpSurface, PolarFit, Rotor};
use turbo_plant::aero::Aero;
use turbo_plant::batch::{BatchBuffers, BatchEnv};
use turbo_plant::controller::Baseline;
use turbo_plant::env::EnvConfig;
use turbo_plant::plant::PlantConfig;
use turbo_plant::reward::{Reward, Tracking};
use turbo_plant::rollout::rollout;
use turbo_plant::wind::TurbulenceClass;
use turbo_plant::TurbineParams;

fn config(aero: Aero, cp_max: f64, tsr_opt: f64) -> Arc<EnvConfig> {
    let plant = PlantConfig::new(TurbineParams::nrel5mw(), aero, 0.025).unwrap();
    let wind = EnvConfig::kaimal_wind(10.5, TurbulenceClass::B, 90.0, 4000, 0.025);
    let reward = Reward::Tracking(Tracking {
        weight_tsr: 1.0,
        weight_power: 1.0,
    });
    Arc::new(EnvConfig::seed_setup(plant, wind, reward, tsr_opt, cp_max).unwrap())
}

fn bench(c: &mut Criterion) {
    let rotor = Arc::new(Rotor::nrel5mw(default_options(), PolarFit::CCBLADE).unwrap());
    let (tsr_opt, cp_max) = rotor.cp_optimum(0.0, 4.0, 11.0).unwrap();
    let (tsr, pitch) = turbo_bem::nrel5mw::lookup_grid();
    let surface = Arc::new(CpSurface::compute(&rotor, &tsr, &pitch, 10.5).unwrap());
    let lookup = config(
        Aero::Surface {
            surface,
            radius_m: 63.0,
        },
        cp_max,
        tsr_opt,
    );
    let bem = config(Aero::Bem { rotor }, cp_max, tsr_opt);
    let mut g = c.benchmark_group("native rollout, 4000 steps, one core");
    g.throughput(Throughput::Elements(4000));
    g.bench_function("lookup aerodynamics, baseline controller", |b| {
        b.iter(|| rollout(black_box(&lookup), &mut Baseline::nrel5mw(), 7, false).unwrap());
    });
    g.sample_size(10);
    g.bench_function("BEM-coupled, baseline controller", |b| {
        b.iter(|| rollout(black_box(&bem), &mut Baseline::nrel5mw(), 7, false).unwrap());
    });
    g.finish();
    let mut g = c.benchmark_group("BatchEnv step, lookup aerodynamics, all cores");
    for n in [1024, 8192] {
        let mut env = BatchEnv::new(Arc::clone(&lookup), n, 0).unwrap();
        let actions = vec![0.0; 2 * n];
        let mut out = BatchBuffers::for_batch(&env);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("{n} envs"), |b| {
            b.iter(|| {
                env.step(black_box(&actions), &mut out.outputs()).unwrap();
            });
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
