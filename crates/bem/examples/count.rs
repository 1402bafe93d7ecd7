//! Runs many solves of one operating point (for profilers).
use turbo_bem::{nrel5mw, NodeState, OperatingPoint, PolarFit, Rotor};
fn main() {
    let rotor = Rotor::nrel5mw(nrel5mw::default_options(), PolarFit::CCBLADE).unwrap();
    let op = OperatingPoint {
        wind_speed_m_s: 10.5,
        rotor_speed_rad_s: 7.55 * 10.5 / 63.0,
        pitch_rad: 0.0,
    };
    let mut nodes = vec![NodeState::default(); 17];
    let mut acc = 0.0;
    for _ in 0..20000 {
        acc += rotor
            .totals_with(std::hint::black_box(&op), &mut nodes)
            .unwrap()
            .cp;
    }
    println!("{acc}");
}
