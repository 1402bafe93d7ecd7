//! The synthetic turbulence has the Kaimal spectrum: periodogram within 15 % in log-spaced bins.

use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;
use turbo_plant::wind::{Kaimal, TurbulenceClass};

#[test]
fn periodogram_follows_kaimal() {
    let k = Kaimal {
        mean_m_s: 10.5,
        class: TurbulenceClass::A,
        hub_height_m: 90.0,
        duration_s: 600.0,
        dt_s: 0.025,
        match_sigma: false,
    };
    let seeds = 6;
    let u0 = k.generate(0).unwrap();
    let n = u0.speeds().len();
    let df = 1.0 / (n as f64 * k.dt_s);
    let mut psd = vec![0.0; n / 2];
    let fft = FftPlanner::new().plan_fft_forward(n);
    for seed in 0..seeds {
        let u = k.generate(seed).unwrap();
        let mean = u.speeds().iter().sum::<f64>() / n as f64;
        let mut x: Vec<Complex64> = u
            .speeds()
            .iter()
            .map(|v| Complex64::new(v - mean, 0.0))
            .collect();
        fft.process(&mut x);
        for (j, p) in psd.iter_mut().enumerate().skip(1) {
            *p += 2.0 * x[j].norm_sqr() / (n as f64 * n as f64 * df) / f64::from(seeds as u32);
        }
    }
    // Log-spaced bins from 0.01 Hz to 10 Hz.
    let edges: Vec<f64> = (0..=12)
        .map(|i| 0.01 * 1000f64.powf(f64::from(i) / 12.0))
        .collect();
    for w in edges.windows(2) {
        let (mut got, mut want, mut m) = (0.0, 0.0, 0);
        for (j, p) in psd.iter().enumerate().skip(1) {
            let f = j as f64 * df;
            if f >= w[0] && f < w[1] {
                got += p;
                want += k.psd(f);
                m += 1;
            }
        }
        assert!(m > 0);
        assert!(
            (got / want - 1.0).abs() < 0.15,
            "bin {:.3}-{:.3} Hz: ratio {}",
            w[0],
            w[1],
            got / want
        );
    }
}

/// IEC 61400-1 class B at 10.5 m/s: sigma1 = 0.14 (0.75 * 10.5 + 5.6) = 1.8865 m/s over 10 min.
#[test]
fn ten_minute_records_have_the_iec_sigma() {
    let k = Kaimal {
        mean_m_s: 10.5,
        class: TurbulenceClass::B,
        hub_height_m: 90.0,
        duration_s: 600.0,
        dt_s: 0.025,
        match_sigma: true,
    };
    assert!((k.sigma_m_s() - 1.8865).abs() < 1e-12);
    let std = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
    };
    let mut tis = Vec::new();
    let mut means = Vec::new();
    for seed in 0..8 {
        let u = k.generate(seed).unwrap();
        let n = u.speeds().len() - 1;
        let rec = &u.speeds()[..n];
        assert!((std(rec) - k.sigma_m_s()).abs() < 1e-9, "{}", std(rec));
        // A 100-s window differs from record to record in mean and intensity.
        let w = &rec[..4000];
        let m = w.iter().sum::<f64>() / 4000.0;
        means.push(m);
        tis.push(std(w) / m);
    }
    let spread = |v: &[f64]| {
        v.iter().copied().fold(f64::MIN, f64::max) - v.iter().copied().fold(f64::MAX, f64::min)
    };
    assert!(spread(&means) > 0.3, "window means {means:?}");
    assert!(spread(&tis) > 0.02, "window TIs {tis:?}");
    // Without the scaling a 10-min record misses the energy below 1/600 Hz.
    let unscaled = Kaimal {
        match_sigma: false,
        ..k
    }
    .generate(0)
    .unwrap();
    let n = unscaled.speeds().len() - 1;
    assert!(std(&unscaled.speeds()[..n]) < 0.95 * k.sigma_m_s());
}
