//! The SI units our variables use, with their base-unit exponents for `<UnitDefinitions>`.

use fmi_model_description::BaseUnit;

/// (name, kg, m, s, A, rad). Every Real variable's unit must be listed here.
const UNITS: &[(&str, i32, i32, i32, i32, i32)] = &[
    ("1", 0, 0, 0, 0, 0),
    ("s", 0, 0, 1, 0, 0),
    ("m", 0, 1, 0, 0, 0),
    ("m/s", 0, 1, -1, 0, 0),
    ("m/s2", 0, 1, -2, 0, 0),
    ("kg", 1, 0, 0, 0, 0),
    ("kg.m2", 1, 2, 0, 0, 0),
    ("rad", 0, 0, 0, 0, 1),
    ("rad/s", 0, 0, -1, 0, 1),
    ("rad/s2", 0, 0, -2, 0, 1),
    ("rad/(s.m)", 0, -1, -1, 0, 1),
    ("rad/(s2.m)", 0, -1, -2, 0, 1),
    ("1/s", 0, 0, -1, 0, 0),
    ("N", 1, 1, -2, 0, 0),
    ("N.m", 1, 2, -2, 0, 0),
    ("N/m", 1, 0, -2, 0, 0),
    ("N.m/A", 1, 2, -2, -1, 0),
    ("N.m.s/rad", 1, 2, -1, 0, -1),
    ("V", 1, 2, -3, -1, 0),
    ("A", 0, 0, 0, 1, 0),
    ("Ohm", 1, 2, -3, -2, 0),
    ("V.s/rad", 1, 2, -2, -1, -1),
    ("V/rad", 1, 2, -3, -1, -1),
];

/// The base-unit exponents of `name`, or `None` for a unit this project does not define.
pub fn base_unit(name: &str) -> Option<BaseUnit> {
    UNITS.iter().find(|u| u.0 == name).map(|&(_, kg, m, s, a, rad)| BaseUnit { kg, m, s, a, rad, ..Default::default() })
}
