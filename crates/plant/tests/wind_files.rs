//! Wind readers: TurbSim `.bts`, InflowWind uniform wind, CSV; malformed files name the offset.

use std::path::PathBuf;

use turbo_plant::wind::{read_turbsim_bts, FieldReduction, WindSeries, MIN_RECORD_SPEED_M_S};
use turbo_plant::PlantError;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("turbo-wind-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A TurbSim full field with `u = 10 + 0.1 * step + 0.01 * z_index` on a 3 x 3 grid.
fn write_bts(path: &PathBuf, nt: usize, truncate: usize) {
    write_sheared_bts(path, nt, truncate, 0.01);
}

/// As `write_bts`, with `u = 10 + 0.1 * step + shear * z_index`.
fn write_sheared_bts(path: &PathBuf, nt: usize, truncate: usize, shear: f32) {
    let (nz, ny, ntwr) = (3i32, 3i32, 1i32);
    let (dz, dy, dt, uhub, zhub, z0) = (10.0f32, 10.0f32, 0.05f32, 10.0f32, 90.0f32, 80.0f32);
    let (slope, offset) = (1000.0f32, -10_000.0f32);
    let mut b = Vec::new();
    b.extend_from_slice(&7i16.to_le_bytes());
    for v in [nz, ny, ntwr, nt as i32] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    for v in [dz, dy, dt, uhub, zhub, z0] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    for _ in 0..3 {
        b.extend_from_slice(&slope.to_le_bytes());
        b.extend_from_slice(&offset.to_le_bytes());
    }
    let text = b"synthetic test field";
    b.extend_from_slice(&(text.len() as i32).to_le_bytes());
    b.extend_from_slice(text);
    for it in 0..nt {
        for iz in 0..nz {
            for _iy in 0..ny {
                let u = 10.0 + 0.1 * it as f32 + shear * iz as f32;
                for k in 0..3 {
                    let v = if k == 0 { u } else { 0.0 };
                    b.extend_from_slice(&((v * slope + offset).round() as i16).to_le_bytes());
                }
            }
        }
        for _ in 0..ntwr * 3 {
            b.extend_from_slice(&0i16.to_le_bytes());
        }
    }
    b.truncate(b.len() - truncate);
    std::fs::write(path, b).unwrap();
}

#[test]
fn turbsim_hub_point_and_disc_average() {
    let path = tmp("field.bts");
    write_bts(&path, 20, 0);
    let hub = read_turbsim_bts(&path, FieldReduction::HubPoint, false).unwrap();
    assert_eq!(hub.speeds().len(), 20);
    assert!((hub.times()[1] - 0.05).abs() < 1e-7);
    // The hub (z = 90 m) is the middle row, z index 1.
    assert!(
        (hub.speeds()[3] - (10.0 + 0.3 + 0.01)).abs() < 2e-3,
        "{}",
        hub.speeds()[3]
    );
    // Within 10.5 m: the centre and its four neighbours (three in row 1, one each in rows 0
    // and 2). With a shear of 3 m/s per row they are u - 3, u, u, u, u + 3 (u at the hub), whose
    // root mean square is sqrt(u^2 + 18 / 5), 0.17 m/s above their mean.
    let sheared = tmp("sheared.bts");
    write_sheared_bts(&sheared, 20, 0, 3.0);
    let disc = read_turbsim_bts(
        &sheared,
        FieldReduction::RotorEffective { radius_m: 10.5 },
        false,
    )
    .unwrap();
    let u: f64 = 10.0 + 0.3 + 3.0;
    assert!(
        (disc.speeds()[3] - (u * u + 18.0 / 5.0).sqrt()).abs() < 2e-3,
        "{}",
        disc.speeds()[3]
    );
}

/// InflowWind's timing: the rotor starts at the middle of a 20-m-wide grid moving at 10 m/s,
/// so it meets each slice 1 s before the file's time of it.
#[test]
fn turbsim_inflowwind_timing() {
    let path = tmp("timed.bts");
    write_bts(&path, 40, 0);
    let file = read_turbsim_bts(&path, FieldReduction::HubPoint, false).unwrap();
    let timed = read_turbsim_bts(&path, FieldReduction::HubPoint, true).unwrap();
    assert_eq!(timed.times()[0], 0.0);
    assert!((timed.times().last().unwrap() - (file.times().last().unwrap() - 1.0)).abs() < 1e-6);
    for t in [0.0, 0.3, 0.925] {
        assert!((timed.at(t) - file.at(t + 1.0)).abs() < 1e-6, "{t}");
    }
}

/// The full field a `.bts` record carries: at the grid points it is the file's value, between
/// them linear, on the record's clock (InflowWind's lead included), held past its edges.
#[test]
fn turbsim_full_field_samples_the_grid() {
    let path = tmp("sampled.bts");
    write_bts(&path, 40, 0);
    let timed = read_turbsim_bts(&path, FieldReduction::HubPoint, true).unwrap();
    let field = timed.field().unwrap();
    assert_eq!(field.extent_m(), (20.0, 20.0));
    // u = 10 + 0.1 step + 0.01 row; rows at 80, 90, 100 m, the hub at 90 m; the lead is 1 s.
    let u = |t: f64, row: f64| 10.0 + 0.1 * (t + 1.0) / 0.05 + 0.01 * row;
    let close = |a: f64, b: f64| (a - b).abs() < 2e-3;
    assert!(close(field.sample(0.0, 0.0, 0.0), u(0.0, 1.0)));
    assert!(close(field.sample(0.5, 10.0, 10.0), u(0.5, 2.0)));
    assert!(close(field.sample(0.5, -10.0, -5.0), u(0.5, 0.5)));
    assert!(close(field.sample(0.525, 3.0, -10.0), u(0.525, 0.0)));
    // Past the grid's top and the record's end: held.
    assert!(close(field.sample(0.5, 0.0, 50.0), u(0.5, 2.0)));
    assert!(close(field.sample(100.0, 0.0, 0.0), u(0.95, 1.0)));
    // The hub point series and the field agree.
    for t in [0.0, 0.4, 0.9] {
        assert!(close(timed.at(t), field.sample(t, 0.0, 0.0)), "{t}");
    }
}

#[test]
fn turbsim_errors_name_the_byte_offset() {
    let path = tmp("short.bts");
    write_bts(&path, 20, 7);
    let err = read_turbsim_bts(&path, FieldReduction::HubPoint, false).unwrap_err();
    assert!(
        matches!(err, PlantError::WindFile { unit: "byte", .. }),
        "{err}"
    );
    assert!(err.to_string().contains("file ends early"), "{err}");
    std::fs::write(&path, [1u8, 0, 3]).unwrap();
    let err = read_turbsim_bts(&path, FieldReduction::HubPoint, false)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("byte 0") && err.contains("not a TurbSim"),
        "{err}"
    );
}

#[test]
fn uniform_wind_and_csv() {
    let hh = tmp("wind.hh");
    std::fs::write(&hh, "! InflowWind uniform wind\n! Time Wind Dir Vert Hshr Vshr LinV Gust\n0.0 8.0 0 0 0 0.14 0 0\n10.0 12.0 0 0 0 0.14 0 0\n").unwrap();
    let w = WindSeries::read_uniform_wind(&hh).unwrap();
    assert!((w.at(5.0) - 10.0).abs() < 1e-12);
    let csv = tmp("wind.csv");
    std::fs::write(&csv, "time_s,wind_speed_m_s\n0,9\n1,11\n").unwrap();
    assert!((WindSeries::read_csv(&csv).unwrap().at(0.5) - 10.0).abs() < 1e-12);
    std::fs::write(&csv, "time_s,wind_speed_m_s\n0,9\n1,abc\n").unwrap();
    let err = WindSeries::read_csv(&csv).unwrap_err().to_string();
    assert!(err.contains("line 3"), "{err}");
    // A header must name the columns it heads (issue 27: `t,u` was read as time and wind).
    std::fs::write(&csv, "t,u\n0,9\n1,11\n").unwrap();
    let err = WindSeries::read_csv(&csv).unwrap_err().to_string();
    assert!(
        err.contains("line 1") && err.contains("`t, u`") && err.contains("time_s"),
        "{err}"
    );
    std::fs::write(&csv, "TIME_S,Wind_Speed_M_S,dir\n0,9,0\n1,11,0\n").unwrap();
    assert!(WindSeries::read_csv(&csv).is_ok());
    std::fs::write(&hh, "0.0 8.0\n0.0 9.0\n").unwrap();
    let err = WindSeries::read_uniform_wind(&hh).unwrap_err().to_string();
    assert!(
        err.contains("line 2") && err.contains("does not increase"),
        "{err}"
    );
}

/// A hub point below zero (reverse flow for a moment) is floored in the record; the field keeps
/// its value.
#[test]
fn turbsim_record_is_floored_where_the_hub_point_reverses() {
    let path = tmp("reversed.bts");
    // u = 10 + 0.1 step - 11 z_index: the hub row (z index 1) is -1 m/s at the start.
    write_sheared_bts(&path, 20, 0, -11.0);
    let hub = read_turbsim_bts(&path, FieldReduction::HubPoint, false).unwrap();
    assert_eq!(hub.speeds()[0], MIN_RECORD_SPEED_M_S);
    assert!((hub.speeds()[19] - (10.0 + 1.9 - 11.0)).abs() < 2e-3);
    let field = hub.field().unwrap();
    assert!((field.sample(0.0, 0.0, 0.0) + 1.0).abs() < 2e-3);
}
