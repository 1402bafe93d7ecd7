//! Criterion benchmarks of the BEM core on the NREL 5-MW rotor (17 nodes).
//! Peer timings (CCBlade) come from `benches/bench_bem.py`, which prints ratios.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use turbo_bem::nrel5mw::default_options;
use turbo_bem::{BemOptions, CpSurface, NodeState, OperatingPoint, PolarFit, Rotor};

fn operating_point() -> OperatingPoint {
    // U = 10.5 m/s at the Cp-optimal tip-speed ratio 7.55 (omega = 7.55 * 10.5 / 63).
    OperatingPoint {
        wind_speed_m_s: 10.5,
        rotor_speed_rad_s: 7.55 * 10.5 / 63.0,
        pitch_rad: 0.0,
    }
}

fn bench_solve(c: &mut Criterion) {
    let rotor = Rotor::nrel5mw(default_options(), PolarFit::CCBLADE).unwrap();
    let op = operating_point();
    let mut nodes = vec![NodeState::default(); rotor.sections().len()];
    c.bench_function("solve one operating point (17 nodes, 1 sector)", |b| {
        b.iter(|| rotor.totals_with(black_box(&op), &mut nodes).unwrap());
    });

    let opts = BemOptions {
        precone_rad: 2.5_f64.to_radians(),
        tilt_rad: 5.0_f64.to_radians(),
        shear_exp: 0.2,
        n_sectors: Some(8),
        ..default_options()
    };
    let rotor8 = Rotor::nrel5mw(opts, PolarFit::CCBLADE).unwrap();
    c.bench_function(
        "solve one operating point (8 sectors, precone 2.5, tilt 5, shear 0.2)",
        |b| {
            b.iter(|| rotor8.totals_with(black_box(&op), &mut nodes).unwrap());
        },
    );

    let tsr: Vec<f64> = (0..25).map(|i| 2.0 + 0.5 * f64::from(i)).collect();
    let pitch: Vec<f64> = (-2..=24).map(|d| f64::from(d).to_radians()).collect();
    c.bench_function("Cp surface, 675 points (rayon)", |b| {
        b.iter(|| CpSurface::compute(&rotor, black_box(&tsr), black_box(&pitch), 10.5).unwrap());
    });

    let surf = CpSurface::compute(&rotor, &tsr, &pitch, 10.5).unwrap();
    let xs: Vec<f64> = (0..4096)
        .map(|i| 2.0 + 12.0 * f64::from(i) / 4096.0)
        .collect();
    let ps: Vec<f64> = (0..4096)
        .map(|i| (f64::from(i) / 4096.0 * 20.0).to_radians())
        .collect();
    let (mut cp, mut ct, mut cq) = (vec![0.0; 4096], vec![0.0; 4096], vec![0.0; 4096]);
    c.bench_function("surface lookup, 4096 points", |b| {
        b.iter(|| {
            surf.lookup_into(black_box(&xs), black_box(&ps), &mut cp, &mut ct, &mut cq)
                .unwrap();
        });
    });
}

fn bench_fit(c: &mut Criterion) {
    c.bench_function("NREL 5-MW rotor construction (8 smoothing fits)", |b| {
        b.iter(|| Rotor::nrel5mw(default_options(), PolarFit::CCBLADE).unwrap());
    });
}

criterion_group!(benches, bench_solve, bench_fit);
criterion_main!(benches);
