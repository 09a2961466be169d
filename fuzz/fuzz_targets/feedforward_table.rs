//! The PositionController's feed-forward table reader, then both lookups on every table it
//! accepts (including non-finite and extreme arguments).
#![no_main]
use libfuzzer_sys::fuzz_target;
use microrobot_models::position_controller::FeedforwardTable;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(t) = FeedforwardTable::parse(text) {
        for x in [0.0, -0.0, 1e-9, 0.01, 1.0, 1e3, 1e300, -1.0, f64::INFINITY, f64::NAN, f64::MIN_POSITIVE] {
            let _ = t.omega_for_velocity(x);
            let _ = t.velocity_for_omega(x);
        }
        for &w in t.omegas() {
            let _ = t.velocity_for_omega(w);
        }
        for &v in t.speeds() {
            let _ = t.omega_for_velocity(v);
        }
    }
});
