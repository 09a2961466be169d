//! Model Exchange's rule for reading a switching function at an event, shared by the
//! controllers: their modes are decided at events from the signs of their switching functions
//! and held in between.

/// sign(x) with sign(0) = 0.
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The sign a switching function has after an event: its own, unless it is within `margin` of 0
/// and had a sign after the last event (`previous`, 0 for none), in which case it counts as
/// crossed. The importer's solver locates a crossing only to within its tolerance, so at the
/// event the function may still be a hair on the old side.
pub fn sign_after_event(z: f64, previous: f64, margin: f64) -> f64 {
    if z.abs() > margin || previous == 0.0 {
        sign(z)
    } else {
        -previous
    }
}
