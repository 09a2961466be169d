//! Parameter checks shared by every model. Each message names the parameter and says why.

/// Every value is a finite number (no NaN, no infinity).
pub fn finite(params: &[(&str, f64)]) -> Result<(), String> {
    first_failing(params, |v| v.is_finite(), "is not a finite number")
}

/// Every value is > 0.
pub fn positive(params: &[(&str, f64)]) -> Result<(), String> {
    first_failing(params, |v| v > 0.0, "must be > 0")
}

/// Every value is >= 0.
pub fn non_negative(params: &[(&str, f64)]) -> Result<(), String> {
    first_failing(params, |v| v >= 0.0, "must be >= 0")
}

fn first_failing(params: &[(&str, f64)], ok: impl Fn(f64) -> bool, why: &str) -> Result<(), String> {
    match params.iter().find(|(_, v)| !ok(*v)) {
        Some((name, value)) => Err(format!("parameter {name} = {value} {why}")),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_first_bad_parameter() {
        assert_eq!(finite(&[("a", 1.0), ("b", f64::NAN)]).unwrap_err(), "parameter b = NaN is not a finite number");
        assert_eq!(positive(&[("R", 0.0)]).unwrap_err(), "parameter R = 0 must be > 0");
        assert_eq!(non_negative(&[("c", -1.0)]).unwrap_err(), "parameter c = -1 must be >= 0");
        assert!(positive(&[("J", 1e-9)]).is_ok() && non_negative(&[("b", 0.0)]).is_ok());
    }
}
