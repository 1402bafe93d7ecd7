//! The structural plant against OpenFAST v5.0's rigid-blade NREL 5-MW (`shared/refs/openfast`,
//! whose README gives every setting): the free decays' frequencies and damping
//! (`decay_frequencies.csv`, pinned below) and their time series (`tests/data/openfast`).
#![allow(clippy::unreadable_literal)] // OpenFAST's numbers, as its CSV writes them

use std::path::PathBuf;

use turbo_plant::nrel5mw::structural_properties;
use turbo_plant::structure::{
    Dofs, StructuralState, Structure, FA, GEN, N_DOF, N_INPUT, SS, TWIST,
};
use turbo_plant::TurbineParams;

const DT_S: f64 = 0.0125;

fn structure(dofs: Dofs) -> Structure {
    Structure::new(
        &structural_properties(),
        &TurbineParams::nrel5mw(),
        dofs,
        DT_S,
    )
    .unwrap()
}

fn assert_close(what: &str, got: f64, want: f64, rel: f64) {
    assert!(
        ((got - want) / want).abs() < rel,
        "{what}: {got} against OpenFAST's {want} (more than {rel} relative)"
    );
}

/// OpenFAST's free decays (`decay_frequencies.csv`: `f_fit_natural_Hz`, `zeta_fit`):
/// frequencies within 3 % and damping within 10 %, as the validation asks.
#[test]
fn modes_match_openfast_decays() {
    let locked = structure(Dofs {
        generator: false,
        ..Dofs::default()
    })
    .modes();
    assert_eq!(locked.len(), 3, "{locked:?}");
    // decay_tower and decay_drivetrain_locked: GenDOF = False.
    assert_close("SS1 frequency", locked[0].frequency_hz, 0.31503, 0.03);
    assert_close("SS1 damping", locked[0].damping_ratio, 0.0035399, 0.10);
    assert_close("FA1 frequency", locked[1].frequency_hz, 0.32705, 0.03);
    assert_close("FA1 damping", locked[1].damping_ratio, 0.003573, 0.10);
    assert_close(
        "drivetrain (locked) frequency",
        locked[2].frequency_hz,
        0.77142,
        0.03,
    );
    assert_close(
        "drivetrain (locked) damping",
        locked[2].damping_ratio,
        0.017166,
        0.10,
    );
    // decay_drivetrain_free: GenDOF = True.
    let free = structure(Dofs::default()).modes();
    assert_eq!(free.len(), 3, "{free:?}");
    assert_close(
        "drivetrain (free) frequency",
        free[2].frequency_hz,
        2.2281,
        0.03,
    );
    assert_close(
        "drivetrain (free) damping",
        free[2].damping_ratio,
        0.050144,
        0.10,
    );
}

/// The exact step's transition agrees with the state matrix: one step of `phi` equals many
/// small RK4 steps of `x' = A x + B u`.
#[test]
fn exact_step_matches_fine_rk4() {
    let s = structure(Dofs::default());
    let (a, b) = s.state_space();
    let inputs = [6.0e5, 1.0e4, -2.0e4, 3.0e6, 1.0e6, -5.0e5, 2.9e6, 1.0];
    let mut exact = StructuralState::spinning(1.2);
    exact.x[FA] = 0.3;
    exact.x[SS] = -0.05;
    let mut fine = exact;
    let u = nalgebra::SVector::<f64, N_INPUT>::from_column_slice(&inputs);
    for _ in 0..40 {
        s.advance(&mut exact, &inputs);
    }
    let h = DT_S / 50.0;
    let mut x = nalgebra::SVector::<f64, 8>::from_column_slice(&fine.x);
    let f = |x: &nalgebra::SVector<f64, 8>| a * x + b * u;
    for _ in 0..40 * 50 {
        let k1 = f(&x);
        let k2 = f(&(x + 0.5 * h * k1));
        let k3 = f(&(x + 0.5 * h * k2));
        let k4 = f(&(x + h * k3));
        x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    fine.x.copy_from_slice(x.as_slice());
    for i in [
        FA,
        SS,
        TWIST,
        N_DOF + FA,
        N_DOF + SS,
        N_DOF + GEN,
        N_DOF + TWIST,
    ] {
        let scale = fine.x[i].abs().max(1e-3);
        assert!(
            (exact.x[i] - fine.x[i]).abs() / scale < 1e-8,
            "state {i}: {} against {}",
            exact.x[i],
            fine.x[i]
        );
    }
}

/// A static state is an equilibrium: the accelerations vanish there.
#[test]
fn static_state_is_at_rest() {
    let s = structure(Dofs::default());
    let inputs = [7.0e5, 0.0, 0.0, 4.0e6, 0.0, 0.0, 4.0e6, 1.0];
    let st = s.static_state(&inputs, 1.2);
    let acc = s.accelerations(&st, &inputs);
    for (i, a) in acc.iter().enumerate() {
        assert!(a.abs() < 1e-9, "coordinate {i} accelerates at {a}");
    }
    // Thrust deflects the top downwind; the torque's reaction rolls it to the right (-y).
    assert!(st.x[FA] > 0.2 && st.x[FA] < 0.6, "{:?}", st.x);
    assert!(st.x[SS] < 0.0, "{:?}", st.x);
    assert_close("twist", st.x[TWIST], 4.0e6 / 8.67637e8, 1e-9);
}

fn reference(name: &str) -> Option<(Vec<String>, Vec<Vec<f64>>)> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/openfast")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<String> = lines.next()?.split(',').map(str::to_owned).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    Some((header, rows))
}

fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let k = header.iter().position(|h| h == name).unwrap();
    rows.iter().map(|r| r[k]).collect()
}

/// RMS of `a - b` over the standard deviation of `b`.
fn rms_over_std(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let mean = b.iter().sum::<f64>() / n;
    let var = b.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    let err = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n;
    (err / var).sqrt()
}

/// Plays `steps` plant steps of `DT_S` from `state` with `inputs` held, recording every
/// fourth (OpenFAST's 20 Hz output) through `record`.
fn play(
    s: &Structure,
    mut state: StructuralState,
    inputs: &[f64; N_INPUT],
    samples: usize,
    mut record: impl FnMut(&StructuralState, &turbo_plant::structure::StructuralLoads),
) {
    for k in 0..samples {
        if k > 0 {
            for _ in 0..4 {
                s.advance(&mut state, inputs);
            }
        }
        record(&state, &s.loads(&state, inputs));
    }
}

/// `decay_tower`: rotor locked, no aerodynamics, the top released from 0.5 m fore-aft and side
/// to side. Whole-record RMS differences under 10 % of OpenFAST's standard deviation.
#[test]
fn tower_decay_matches_openfast() {
    let Some((h, rows)) = reference("decay_tower.csv") else {
        return;
    };
    let s = structure(Dofs {
        generator: false,
        ..Dofs::default()
    });
    let mut st = StructuralState::default();
    st.x[FA] = 0.5;
    st.x[SS] = 0.5;
    let inputs = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let (mut fa, mut ss, mut my, mut mx) = (vec![], vec![], vec![], vec![]);
    play(&s, st, &inputs, rows.len(), |x, l| {
        fa.push(x.x[FA]);
        ss.push(x.x[SS]);
        my.push(l.tower_base_my_nm / 1e3);
        mx.push(l.tower_base_mx_nm / 1e3);
    });
    for (name, ours) in [
        ("TTDspFA", &fa),
        ("TTDspSS", &ss),
        ("TwrBsMyt", &my),
        ("TwrBsMxt", &mx),
    ] {
        let theirs = column(&h, &rows, name);
        let e = rms_over_std(ours, &theirs);
        println!("{name}: RMS difference {e:.4} of OpenFAST's standard deviation");
        assert!(e < 0.10, "{name}: {e}");
    }
}

/// `decay_drivetrain_free`: no aerodynamics, the generator's rated torque from t = 0 at 12.1
/// rpm: the rotor slows and the shaft rings at 2.2 Hz.
#[test]
fn drivetrain_decay_matches_openfast() {
    let Some((h, rows)) = reference("decay_drivetrain_free.csv") else {
        return;
    };
    let s = structure(Dofs::default());
    let rpm = std::f64::consts::PI / 30.0;
    let st = StructuralState::spinning(12.1 * rpm);
    let inputs = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 97.0 * 43_093.55, 1.0];
    let (mut twist, mut speed, mut shaft) = (vec![], vec![], vec![]);
    play(&s, st, &inputs, rows.len(), |x, l| {
        twist.push(x.x[TWIST]);
        speed.push(x.rotor_speed_rad_s() / rpm);
        shaft.push(l.shaft_torque_nm / 1e3);
    });
    for (name, ours) in [
        ("Q_DrTr", &twist),
        ("RotSpeed", &speed),
        ("LSShftTq", &shaft),
    ] {
        let theirs = column(&h, &rows, name);
        let e = rms_over_std(ours, &theirs);
        println!("{name}: RMS difference {e:.4} of OpenFAST's standard deviation");
        assert!(e < 0.10, "{name}: {e}");
    }
}

/// A nacelle pitching at 0.01 rad/s at the Cp optimum in 8 m/s: the BEM path, each node at its
/// own relative velocity, meets a tilt moment against the motion, and the surface path's
/// `-a dT/du omega` gives the same to 5 % (its `a` comes from that BEM there).
#[test]
fn pitching_nacelle_meets_the_same_moment_on_both_paths() {
    use turbo_bem::HubMotion;
    use turbo_plant::aero::{Aero, AeroScratch};
    let f = turbo_plant::nrel5mw::Nrel5mw::shared().unwrap();
    let surface = f.surface_aero();
    let Aero::Surface {
        moment_arm_sq_m2, ..
    } = &surface
    else {
        unreachable!()
    };
    println!("moment_arm_sq_m2 = {moment_arm_sq_m2:.1}");
    let r = f.rotor.radius_m();
    assert!(
        (0.15 * r * r..0.35 * r * r).contains(moment_arm_sq_m2),
        "{moment_arm_sq_m2}"
    );
    let (_, tsr, pitch) = f.surface.cp_max();
    let (u, w) = (8.0, tsr * 8.0 / r);
    let pitching = HubMotion {
        angular_velocity_rad_s: [0.0, 0.01, 0.0],
        ..HubMotion::default()
    };
    let axisymmetric = f
        .rotor
        .with_options(turbo_bem::BemOptions {
            tilt_rad: 0.0,
            shear_exp: 0.0,
            ..*f.rotor.options()
        })
        .unwrap();
    let bem = Aero::bem(&std::sync::Arc::new(axisymmetric));
    let moment = |aero: &Aero, motion: &HubMotion| {
        // Averaged over a third of a turn: the BEM's moment ripples with the azimuth.
        (0..12)
            .map(|k| {
                let az = f64::from(k) * std::f64::consts::TAU / 36.0;
                aero.evaluate_moving(
                    u,
                    w,
                    pitch,
                    az,
                    1.225,
                    motion,
                    None,
                    &mut AeroScratch::default(),
                )
                .unwrap()
                .rotor_moment_nm
            })
            .fold([0.0; 2], |a, m| [a[0] + m[0] / 12.0, a[1] + m[1] / 12.0])
    };
    let still = moment(&bem, &HubMotion::default());
    let [my_bem, mz_bem] = moment(&bem, &pitching);
    let [my_surface, mz_surface] = moment(&surface, &pitching);
    println!(
        "My: BEM {:.0} N m, surface {my_surface:.0} N m",
        my_bem - still[0]
    );
    assert!(my_bem - still[0] < 0.0 && my_surface < 0.0);
    assert_close("pitching moment", my_surface, my_bem - still[0], 0.05);
    assert!(mz_bem.abs() < 0.05 * my_surface.abs() && mz_surface == 0.0);
}
