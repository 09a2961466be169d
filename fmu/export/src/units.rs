//! The SI units our variables use, with their base-unit exponents for `<UnitDefinitions>`.

use fmi_model_description::{BaseUnit, DisplayUnit};

/// (name, kg, m, s, A, rad). Every Real variable's unit must be listed here.
const UNITS: &[(&str, i32, i32, i32, i32, i32)] = &[
    ("1", 0, 0, 0, 0, 0),
    ("s", 0, 0, 1, 0, 0),
    ("m", 0, 1, 0, 0, 0),
    ("m/s", 0, 1, -1, 0, 0),
    ("m.s", 0, 1, 1, 0, 0),
    ("m/s2", 0, 1, -2, 0, 0),
    ("kg", 1, 0, 0, 0, 0),
    ("kg.m2", 1, 2, 0, 0, 0),
    ("rad", 0, 0, 0, 0, 1),
    ("rad/s", 0, 0, -1, 0, 1),
    ("rad.s", 0, 0, 1, 0, 1),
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

/// Degrees per radian and revolutions per minute per rad/s.
const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;
const RPM_PER_RAD_S: f64 = 60.0 / (2.0 * std::f64::consts::PI);

/// (display unit, unit, factor, offset): the units a person reads the values in, with
/// display value = factor * value + offset (FMI 2.0 `<DisplayUnit>`, the same in FMI 3.0).
/// A variable chooses one in its declaration (`"m" in "um"`).
const DISPLAY_UNITS: &[(&str, &str, f64, f64)] = &[
    ("um", "m", 1e6, 0.0),
    ("mm", "m", 1e3, 0.0),
    ("mm/s", "m/s", 1e3, 0.0),
    ("mm/s2", "m/s2", 1e3, 0.0),
    ("urad", "rad", 1e6, 0.0),
    ("deg", "rad", DEG_PER_RAD, 0.0),
    ("urad/s", "rad/s", 1e6, 0.0),
    ("rpm", "rad/s", RPM_PER_RAD_S, 0.0),
];

/// The display units defined for `unit`, in the order of the table.
pub fn display_units(unit: &str) -> Vec<DisplayUnit> {
    DISPLAY_UNITS
        .iter()
        .filter(|d| d.1 == unit)
        .map(|&(name, _, factor, offset)| DisplayUnit {
            name: name.to_string(),
            factor: Some(factor),
            offset: (offset != 0.0).then_some(offset),
        })
        .collect()
}

/// `value` (in `unit`) converted to `display_unit`, or `None` if that is not one of `unit`'s.
pub fn to_display(value: f64, unit: &str, display_unit: &str) -> Option<f64> {
    DISPLAY_UNITS
        .iter()
        .find(|d| d.0 == display_unit && d.1 == unit)
        .map(|&(_, _, factor, offset)| factor * value + offset)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_units_convert_as_the_standard_says() {
        assert_eq!(to_display(2e-6, "m", "um"), Some(2.0));
        assert_eq!(to_display(std::f64::consts::FRAC_PI_2, "rad", "deg"), Some(90.0));
        assert!((to_display(2.0 * std::f64::consts::PI, "rad/s", "rpm").unwrap() - 60.0).abs() < 1e-12);
        assert_eq!(to_display(1.0, "rad", "um"), None, "um is not a display unit of rad");
        assert_eq!(display_units("m").iter().map(|d| d.name.as_str()).collect::<Vec<_>>(), ["um", "mm"]);
        for (_, unit, _, _) in DISPLAY_UNITS {
            assert!(base_unit(unit).is_some(), "{unit} has display units but is not defined");
        }
    }
}
