//! Platform position controller: eq (11) read as a P (optionally PI) law on the two motors'
//! speed references plus a feed-forward speed from the plant's open-loop velocity map
//! (docs/paper-reading.md section 4).
//!
//! Errors: e_x = x_des - (x cos(theta) + y sin(theta)) (desired body-x position minus the
//! displacement projected on the body x axis), e_theta = theta_des - theta.
//!
//! Eq (11) with the paper's spins w_d > 0, w_e < 0 is w_d' = k_x e_x - k_theta_d e_theta,
//! w_e' = -k_x e_x - k_theta_e e_theta. Here it acts on the speeds directly, in magnitude form:
//!
//! |w_d| = w_ff(v_des) + offset/2 + k_x e_x + k_ix int(e_x) - k_theta_d(sign e_theta) e_theta
//! |w_e| = w_ff(v_des) - offset/2 + k_x e_x + k_ix int(e_x) + k_theta_e(sign e_theta) e_theta
//!
//! each clamped to [omega_min, omega_max], then w_ref_d = s_d |w_d|, w_ref_e = s_e |w_e|.
//! The theta gains are chosen by the sign of e_theta (e_theta >= 0 uses the `_pos` gains) and
//! may be negative: which sign turns the robot the right way is a property of the plant.
//!
//! Anti-windup of the optional integral: conditional integration. Over a step the inputs are
//! held, so the integral gains exactly e_x h, unless e_x > 0 while either unclamped magnitude
//! is above omega_max, or e_x < 0 while either is below omega_min (the integral moves both
//! magnitudes together; once one motor is limited, more integral would only unbalance the
//! pair and disturb the angle). With k_ix = 0 (the paper's P law, default) it stays 0.

use crate::taylor::Jet;
use model_params::{model_params, Params};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The header a feed-forward CSV must have.
pub const FEEDFORWARD_HEADER: &str = "omega_rad_per_s,velocity_m_per_s";

/// The map shipped in `data/feedforward.csv` (a placeholder until the characterisation
/// regenerates it).
pub const BUNDLED_FEEDFORWARD_CSV: &str = include_str!("../data/feedforward.csv");

/// `PositionControllerParams::law`: the paper's eq (11) (default).
pub const LAW_EQ11: f64 = 0.0;
/// `PositionControllerParams::law`: the phase-locked law of this module (beyond the paper).
pub const LAW_PHASE: f64 = 1.0;

/// The plant's open-loop map from spin-speed magnitude to creep speed, inverted by linear
/// interpolation to give the feed-forward speed w_ff(v).
///
/// The velocity column may be signed (the direction depends on the spin signs), but all rows
/// must share one sign (zeros allowed) and |v| must not decrease with omega. Only |v| is used.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FeedforwardTable {
    /// Spin-speed magnitudes, rad/s, strictly increasing, >= 0.
    omega: Vec<f64>,
    /// |v| at each omega, m/s, non-decreasing.
    speed: Vec<f64>,
}

impl FeedforwardTable {
    /// Parses `omega_rad_per_s,velocity_m_per_s` CSV (with the `csv` crate). `#` starts a
    /// comment (whole line or the rest of a line); blank lines are skipped; the first other
    /// line must be the header. Errors name the 1-based line and what is wrong.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let mut header_seen = false;
        let mut omega: Vec<f64> = Vec::new();
        let mut speed: Vec<f64> = Vec::new();
        let mut lines_of_rows: Vec<usize> = Vec::new();
        let mut sign = 0.0; // sign of the first nonzero velocity
        for record in reader.records() {
            let record = record.map_err(|e| format!("{e}"))?;
            // The 1-based line the record starts on (from its byte offset: the reader's own line
            // count leaves out blank lines).
            let mut start = record.position().map_or(0, |p| p.byte() as usize).min(text.len());
            // The reported start may lie before blank or comment lines the reader skipped.
            while let Some(line) = text[start..].split_inclusive('\n').next() {
                let content = line.trim();
                if !(content.is_empty() || content.starts_with('#')) {
                    break;
                }
                start += line.len();
            }
            let line_no = 1 + text.as_bytes()[..start].iter().filter(|&&b| b == b'\n').count();
            // A comment after the values: the fields up to the first '#', that one cut there.
            let mut fields: Vec<&str> = Vec::with_capacity(2);
            for field in record.iter() {
                match field.split_once('#') {
                    Some((before, _)) => {
                        fields.push(before.trim());
                        break;
                    }
                    None => fields.push(field),
                }
            }
            while fields.last() == Some(&"") && fields.len() == 1 {
                fields.pop();
            }
            if fields.is_empty() {
                continue;
            }
            let content = fields.join(",");
            if !header_seen {
                let expected: Vec<&str> = FEEDFORWARD_HEADER.split(',').collect();
                if fields != expected {
                    return Err(format!(
                        "line {line_no}: expected the header '{FEEDFORWARD_HEADER}', found '{content}'"
                    ));
                }
                header_seen = true;
                continue;
            }
            if fields.len() > 2 {
                return Err(format!(
                    "line {line_no}: expected 2 comma-separated values (omega_rad_per_s, velocity_m_per_s), found {}",
                    fields.len()
                ));
            }
            let names = ["omega_rad_per_s", "velocity_m_per_s"];
            let mut values = [0.0; 2];
            for (k, name) in names.iter().enumerate() {
                let field = fields.get(k).copied().unwrap_or("");
                if field.is_empty() {
                    return Err(format!("line {line_no}: missing value for {name}"));
                }
                let value: f64 =
                    field.parse().map_err(|_| format!("line {line_no}: {name} value '{field}' is not a number"))?;
                if !value.is_finite() {
                    return Err(format!("line {line_no}: {name} value '{field}' is not finite"));
                }
                values[k] = value;
            }
            let [w, v] = values;
            if w < 0.0 {
                return Err(format!("line {line_no}: omega_rad_per_s = {w} must be >= 0 (a speed magnitude)"));
            }
            if let (Some(&prev), Some(&prev_line)) = (omega.last(), lines_of_rows.last()) {
                if w <= prev {
                    return Err(format!(
                        "line {line_no}: unsorted: omega_rad_per_s = {w} is not greater than {prev} on line {prev_line} \
                         (rows must be sorted by strictly increasing omega)"
                    ));
                }
            }
            if v != 0.0 {
                if sign == 0.0 {
                    sign = v.signum();
                } else if v.signum() != sign {
                    return Err(format!(
                        "line {line_no}: velocity_m_per_s = {v} has the opposite sign to the earlier rows \
                         (the map must be monotone in one direction)"
                    ));
                }
            }
            if let (Some(&prev), Some(&prev_line)) = (speed.last(), lines_of_rows.last()) {
                if v.abs() < prev {
                    return Err(format!(
                        "line {line_no}: non-monotone: |velocity_m_per_s| falls from {prev} (line {prev_line}) to {} \
                         (the map must be monotone to be inverted)",
                        v.abs()
                    ));
                }
            }
            omega.push(w);
            speed.push(v.abs());
            lines_of_rows.push(line_no);
        }
        let end = text.lines().count() + 1;
        if !header_seen {
            return Err(format!("line {end} (end of input): missing header '{FEEDFORWARD_HEADER}'"));
        }
        if omega.len() < 2 {
            return Err(format!(
                "line {end} (end of input): the table has {} data row(s), at least 2 are needed",
                omega.len()
            ));
        }
        if speed.first() == speed.last() {
            return Err(format!(
                "line {end} (end of input): the velocity is the same on every row, the map cannot be inverted"
            ));
        }
        Ok(Self { omega, speed })
    }

    /// Reads and parses a CSV file; errors include the path.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, String> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read feed-forward table {}: {e}", path.display()))?;
        Self::parse(&text).map_err(|e| format!("feed-forward table {}: {e}", path.display()))
    }

    /// The map compiled in from `data/feedforward.csv`.
    pub fn bundled() -> Result<Self, String> {
        Self::parse(BUNDLED_FEEDFORWARD_CSV).map_err(|e| format!("bundled data/feedforward.csv: {e}"))
    }

    /// Spin-speed magnitudes, rad/s.
    pub fn omegas(&self) -> &[f64] {
        &self.omega
    }

    /// |velocity| per row, m/s.
    pub fn speeds(&self) -> &[f64] {
        &self.speed
    }

    /// Feed-forward speed w_ff(v), rad/s: the spin magnitude that gives creep speed |v|, by
    /// linear interpolation of the inverted map. Clamped at the ends: |v| at or below the
    /// table's lowest velocity (normally 0) gives the highest omega that still has that
    /// velocity, i.e. the edge of the dead zone (660 rad/s on the bundled map), so any positive
    /// error term moves the robot at once; |v| at or above the highest velocity gives the lowest
    /// omega reaching it. Inside a flat stretch the inverse jumps from its lowest to its highest omega.
    ///
    pub fn omega_for_velocity(&self, v: f64) -> f64 {
        if v.is_nan() {
            return f64::NAN; // no speed gives it; the caller's finiteness checks report it
        }
        let s = v.abs();
        let n = self.speed.len();
        let (s_min, s_max) = (self.speed[0], self.speed[n - 1]);
        // The speed column is sorted: binary searches find the last row at s_min and the first
        // at s_max.
        if s <= s_min {
            let last = self.speed.partition_point(|x| *x <= s_min).saturating_sub(1);
            return self.omega[last];
        }
        if s >= s_max {
            let first = self.speed.partition_point(|x| *x < s_max).min(n - 1);
            return self.omega[first];
        }
        // First row with speed >= s; the row before has speed < s (so no division by zero).
        let j = self.speed.partition_point(|x| *x < s).max(1);
        let (w0, w1, s0, s1) = (self.omega[j - 1], self.omega[j], self.speed[j - 1], self.speed[j]);
        w0 + (s - s0) / (s1 - s0) * (w1 - w0)
    }

    /// d w_ff / d|v| just above |v|: the slope of the inverse map's segment there (a right
    /// derivative at a row; 0 beyond the ends, where w_ff is clamped).
    pub fn omega_slope_for_velocity(&self, v: f64) -> f64 {
        let s = v.abs();
        let j = self.speed.partition_point(|x| *x <= s);
        if j == 0 || j >= self.speed.len() {
            return 0.0;
        }
        (self.omega[j] - self.omega[j - 1]) / (self.speed[j] - self.speed[j - 1])
    }

    /// The forward map |v|(omega), m/s, by linear interpolation, clamped at the ends.
    pub fn velocity_for_omega(&self, omega: f64) -> f64 {
        if omega.is_nan() {
            return f64::NAN; // unordered: the search below would find no row (fuzzing finding)
        }
        let n = self.omega.len();
        if omega <= self.omega[0] {
            return self.speed[0];
        }
        if omega >= self.omega[n - 1] {
            return self.speed[n - 1];
        }
        let j = self.omega.partition_point(|x| *x < omega);
        let (w0, w1, s0, s1) = (self.omega[j - 1], self.omega[j], self.speed[j - 1], self.speed[j]);
        s0 + (omega - w0) / (w1 - w0) * (s1 - s0)
    }
}

model_params! {
    /// Gains, limits and spin signs, declared once (the PositionController FMU's parameters
    /// are these, then its feed-forward table). Tuned in closed loop on scenario (c)
    /// (`closed_loop::ClosedLoopConfig::default()`: LSPB of 100 um in 0.9 s, theta_des = 0, CM
    /// at (2, 2) mm, start from asynchronous speeds, the bundled feed-forward map made for
    /// exactly these defaults). Signs verified on the plant (tests in `closed_loop`):
    /// - s_d = -1, s_e = +1 moves +x (eq (2)'s signs: (+w, -w) moves -x).
    /// - Making D faster than E (|w_d| - |w_e| up) turns the robot clockwise (theta down) at the
    ///   operating speeds, so positive theta gains are right: e_theta > 0 lowers |w_d| and
    ///   raises |w_e|, and theta grows. Negated gains run away (theta ~5e-3 rad, e_x ~40 um).
    /// - offset = 230 rad/s is about the speed difference at which the (2, 2) mm CM robot does
    ///   not turn on average (with the CM at the origin the rotation is odd in the difference
    ///   and any offset turns it); it also makes the beat 27 ms, so the staircase steps are
    ///   about 4 um at the cruise speed.
    pub struct PositionControllerParams {
        /// 10 um of error adds 150 rad/s. A positive e_x must speed the robot up; the
        /// direction is set by s_d, s_e (hence >= 0).
        k_x as "k_x": "rad/(s.m)" = 1.5e7, non_negative, "Gain k_x of e_x on both speed magnitudes (eq 11)";
        /// The integral removes the map's residual error.
        k_ix as "k_ix": "rad/(s2.m)" = 1.0e8, non_negative, "Integral gain on e_x (0 = the paper's P law)";
        /// Eq (11)'s k_theta_d, may be negative.
        k_theta_d_pos as "k_theta_d_pos": "rad/s" = 2.0e5, finite, "Gain k_theta_d of e_theta on |omega_d| when e_theta >= 0 (eq 11), per rad";
        k_theta_d_neg as "k_theta_d_neg": "rad/s" = 2.0e5, finite, "Gain k_theta_d of e_theta on |omega_d| when e_theta < 0 (eq 11), per rad";
        k_theta_e_pos as "k_theta_e_pos": "rad/s" = 2.0e5, finite, "Gain k_theta_e of e_theta on |omega_e| when e_theta >= 0 (eq 11), per rad";
        k_theta_e_neg as "k_theta_e_neg": "rad/s" = 2.0e5, finite, "Gain k_theta_e of e_theta on |omega_e| when e_theta < 0 (eq 11), per rad";
        offset as "offset": "rad/s" in "rpm" = 230.0, finite, "Constant speed offset |omega_d| - |omega_e| that keeps the asynchronous (beat) regime";
        omega_min as "omega_min": "rad/s" in "rpm" = 0.0, non_negative, "Lower limit of each speed magnitude";
        /// Below the whole-robot lift-off speed (~1261 rad/s); scenario (c) peaks near 1190.
        omega_max as "omega_max": "rad/s" in "rpm" = 1250.0, finite, "Upper limit of each speed magnitude";
        /// docs/paper-reading.md section 2: under eq (2)'s signs the paper's
        /// (w_d, w_e) = (+1200, -1050) moves in -x, so +x (the default task) needs w_d < 0 < w_e.
        spin_sign_d as "spin_sign_d": "1" = -1.0, finite, "Spin sign of motor D (+1 or -1)";
        spin_sign_e as "spin_sign_e": "1" = 1.0, finite, "Spin sign of motor E (+1 or -1)";
        /// `LAW_EQ11` or `LAW_PHASE`; a Real like the spin signs (two values, not a range).
        law as "law": "1" = LAW_EQ11, finite, "Position law: 0 = eq (11) (default), 1 = phase-locked law (beyond the paper; needs theta_d, theta_e)";
        // The phase law's gains (beyond the paper; phase_control.rs), tuned on scenario (c) with
        // the in-process closed loop (docs/angle-bound.md). Its speed limits and spin signs are the ones above.
        /// The phase loop's bandwidth.
        k_psi as "k_psi": "1/s" = 60.0, non_negative, "Phase law: speed difference per rad of relative-phase error (beyond the paper)";
        psi_max as "psi_max": "rad" in "deg" = 0.5, non_negative, "Phase law: limit of the phase offset (beyond the paper)";
        delta_max as "delta_max": "rad/s" in "rpm" = 150.0, non_negative, "Phase law: limit of the speed difference (beyond the paper)";
        phase_k_x as "phase_k_x": "rad/(s.m)" = 5e6, non_negative, "Phase law: gain of e_x on the common speed (beyond the paper)";
        phase_k_ix as "phase_k_ix": "rad/(s2.m)" = 3e7, non_negative, "Phase law: integral gain on e_x (beyond the paper)";
        omega_hold as "omega_hold": "rad/s" in "rpm" = 850.0, non_negative, "Phase law: cap of the common speed until the phase has locked (beyond the paper)";
        lock_tol as "lock_tol": "rad" in "deg" = 0.1, non_negative, "Phase law: phase error within which the phase counts as locked (beyond the paper)";
        filter_tau as "filter_tau": "s" = 0.0, non_negative, "Phase law: time constant of the low-pass on e_x and e_theta in its proportional terms, 0 = none (beyond the paper)";
        psi_0 as "psi_0": "rad" in "deg" = 0.55, finite, "Phase law: nominal relative phase theta_d + theta_e (beyond the paper)";
        /// Negative for this robot: a larger psi turns it clockwise.
        k_theta_psi as "k_theta_psi": "1" = -3000.0, finite, "Phase law: phase offset per rad of e_theta (beyond the paper)";
        k_itheta_psi as "k_itheta_psi": "1/s" = -30000.0, finite, "Phase law: phase offset per rad s of int(e_theta) (beyond the paper)";
        /// The no-turn phase grows with speed.
        psi_slope as "psi_slope": "s" = 0.002, finite, "Phase law (rad per rad/s): psi_0 scheduled as psi_0 + psi_slope (w_c - omega_psi_0), within +-0.1 rad (beyond the paper)";
        omega_psi_0 as "omega_psi_0": "rad/s" in "rpm" = 980.0, finite, "Phase law: speed at which the scheduled phase is psi_0 (beyond the paper)";
    }
}

impl PositionControllerParams {
    /// Rejects parameters the law cannot use; the message names the parameter and why.
    /// Each parameter's own range is declared above; the checks here are the model's:
    /// omega_max above omega_min (two parameters) and spin signs of exactly +1 or -1 (a set of
    /// two values, not a range).
    pub fn validate(&self) -> Result<(), String> {
        self.check_ranges()?;
        if self.omega_max <= self.omega_min {
            return Err(format!("parameter omega_max = {} must be > omega_min = {}", self.omega_max, self.omega_min));
        }
        for (name, value) in [("spin_sign_d", self.spin_sign_d), ("spin_sign_e", self.spin_sign_e)] {
            if value != 1.0 && value != -1.0 {
                return Err(format!("parameter {name} = {value} must be +1 or -1"));
            }
        }
        if self.law != LAW_EQ11 && self.law != LAW_PHASE {
            return Err(format!("parameter law = {} must be 0 (eq 11) or 1 (phase law)", self.law));
        }
        Ok(())
    }
}

/// Inputs, sampled at a communication point and held over the step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PositionControllerInputs {
    /// x, m: platform position, inertial.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// theta, rad: platform heading, inertial.
    pub theta: f64,
    /// x_des, m: desired body-x position.
    pub x_des: f64,
    /// v_des, m/s: desired velocity (feed-forward; only |v_des| is used).
    pub v_des: f64,
    /// theta_des, rad.
    pub theta_des: f64,
}

/// Outputs; all have direct feedthrough from the inputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PositionControllerOutputs {
    /// w_ref_d = s_d |w_d|, rad/s.
    pub omega_ref_d: f64,
    /// w_ref_e = s_e |w_e|, rad/s.
    pub omega_ref_e: f64,
    /// e_x, m.
    pub e_x: f64,
    /// e_theta, rad.
    pub e_theta: f64,
    /// w_ff(v_des), rad/s (diagnostic).
    pub omega_ff: f64,
}

/// The phase law's state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PhaseLawState {
    /// int(e_theta) dt, rad s.
    pub integral_e_theta: f64,
    /// Low-passed e_x (m) and e_theta (rad), when filter_tau > 0.
    pub e_x_filtered: f64,
    pub e_theta_filtered: f64,
}

/// The eccentrics' angles (the motors' outputs theta), rad: the phase law's extra inputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MotorAngles {
    pub theta_d: f64,
    pub theta_e: f64,
}

/// The controller's internal state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PositionControllerState {
    /// int(e_x) dt, m s.
    pub integral_e_x: f64,
    /// The phase law's state (stays at its default under eq 11).
    pub phase: PhaseLawState,
}

/// Eq (11) as P/PI on the speed references, with feed-forward and speed limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PositionController {
    pub params: PositionControllerParams,
    pub table: FeedforwardTable,
    pub state: PositionControllerState,
}

/// Unclamped magnitudes and errors, shared by `output`, `advance` and Model Exchange (and
/// held in the phase law's `Phase`).
pub(crate) struct Law {
    pub(crate) e_x: f64,
    pub(crate) e_theta: f64,
    pub(crate) omega_ff: f64,
    pub(crate) mag_d: f64,
    pub(crate) mag_e: f64,
}

impl PositionController {
    /// Validates `params`; the integral starts at 0.
    pub fn new(params: PositionControllerParams, table: FeedforwardTable) -> Result<Self, String> {
        params.validate()?;
        Ok(Self { params, table, state: PositionControllerState::default() })
    }

    /// Eq (11) before the limits. The theta gains are those of e_theta's sign (e_theta >= 0 uses
    /// the `_pos` gains), or of the branch Model Exchange holds between events (`modes`).
    pub(crate) fn law(&self, i: &PositionControllerInputs, modes: Option<&PositionControllerModes>) -> Law {
        let p = &self.params;
        let (sin_theta, cos_theta) = i.theta.sin_cos();
        let e_x = i.x_des - (i.x * cos_theta + i.y * sin_theta);
        let e_theta = i.theta_des - i.theta;
        let positive = modes.map_or(e_theta >= 0.0, |m| m.theta_positive);
        let (k_d, k_e) = if positive { (p.k_theta_d_pos, p.k_theta_e_pos) } else { (p.k_theta_d_neg, p.k_theta_e_neg) };
        let omega_ff = self.table.omega_for_velocity(i.v_des);
        let common = omega_ff + p.k_x * e_x + p.k_ix * self.state.integral_e_x;
        Law {
            e_x,
            e_theta,
            omega_ff,
            mag_d: common + 0.5 * p.offset - k_d * e_theta,
            mag_e: common - 0.5 * p.offset + k_e * e_theta,
        }
    }

    /// Eq (11)'s speed references from the held inputs and the current integral, in the modes
    /// Model Exchange holds (None: decided from the inputs, as Co-Simulation does). No state
    /// change. (`output` picks the law.)
    pub fn eq11_output(
        &self,
        inputs: &PositionControllerInputs,
        modes: Option<&PositionControllerModes>,
    ) -> PositionControllerOutputs {
        let p = &self.params;
        let l = self.law(inputs, modes);
        // omega_min <= omega_max is validated, but not in a state from fmi2DeSerializeFMUstate,
        // and clamp panics on min > max or NaN: such limits make the references NaN, which the
        // export layer refuses (fuzzing finding).
        let limit = |m: f64| if p.omega_min <= p.omega_max { m.clamp(p.omega_min, p.omega_max) } else { f64::NAN };
        PositionControllerOutputs {
            omega_ref_d: p.spin_sign_d * limit(l.mag_d),
            omega_ref_e: p.spin_sign_e * limit(l.mag_e),
            e_x: l.e_x,
            e_theta: l.e_theta,
            omega_ff: l.omega_ff,
        }
    }

    /// Eq (11) along one direction (time, or one input for a partial derivative), from the
    /// inputs' jets and the e_x integral's: [omega_ref_d, omega_ref_e] (`None` under the phase
    /// law, beyond the paper) and e_x, e_theta, omega_ff. The theta gains are those of the sign
    /// e_theta has just after the point, a clamped magnitude is constant at its limit, and
    /// omega_ff follows the map's segment just above |v_des| (right derivatives).
    pub fn output_jets(&self, i: &PositionControllerJets, integral: Jet) -> (Option<[Jet; 2]>, [Jet; 3]) {
        let p = &self.params;
        let (e_x, e_theta) = i.errors();
        let speed = if i.v_des.lead(0.0) >= 0.0 { i.v_des } else { -i.v_des };
        let slope = self.table.omega_slope_for_velocity(i.v_des.value);
        let omega_ff = Jet::new(self.table.omega_for_velocity(i.v_des.value), slope * speed.d1, slope * speed.d2);
        let errors = [e_x, e_theta, omega_ff];
        if p.law == LAW_PHASE {
            return (None, errors);
        }
        let (k_d, k_e) = if e_theta.lead(0.0) >= 0.0 {
            (p.k_theta_d_pos, p.k_theta_e_pos)
        } else {
            (p.k_theta_d_neg, p.k_theta_e_neg)
        };
        let common = omega_ff + e_x.scale(p.k_x) + integral.scale(p.k_ix);
        let mag_d = common + 0.5 * p.offset - e_theta.scale(k_d);
        let mag_e = common + -0.5 * p.offset + e_theta.scale(k_e);
        let limit = |m: Jet, sign: f64| m.clamp(p.omega_min, p.omega_max).scale(sign);
        (Some([limit(mag_d, p.spin_sign_d), limit(mag_e, p.spin_sign_e)]), errors)
    }

    /// The e_x integral's time jet under eq (11): rate e_x (and e_x's rate), zero while
    /// conditional integration freezes it or k_ix = 0.
    pub fn integral_jet(&self, i: &PositionControllerJets) -> Jet {
        let integral = self.state.integral_e_x;
        let p = &self.params;
        if p.law == LAW_PHASE || p.k_ix == 0.0 || self.winding_up(&self.law(&i.values(), None)) {
            return Jet::constant(integral);
        }
        let (e_x, _) = i.errors();
        Jet::new(integral, e_x.value, e_x.d1)
    }

    /// Eq (11)'s conditional integration: a speed limit is active in the direction e_x pushes.
    pub(crate) fn winding_up(&self, l: &Law) -> bool {
        let p = &self.params;
        let above = l.mag_d > p.omega_max || l.mag_e > p.omega_max;
        let below = l.mag_d < p.omega_min || l.mag_e < p.omega_min;
        (l.e_x > 0.0 && above) || (l.e_x < 0.0 && below)
    }

    /// `eq11_advance` with the inputs polynomials in time over the step (their jets at its
    /// start): the integral gains the exact integral of the error polynomial (conditional
    /// integration decided at the start, as for held inputs).
    pub fn eq11_advance_polynomial(&mut self, inputs: &PositionControllerJets, h: f64) {
        if self.params.k_ix != 0.0 && !self.winding_up(&self.law(&inputs.values(), None)) {
            self.state.integral_e_x += inputs.errors().0.integral(h);
        }
    }

    /// Eq (11): integrates e_x over [t, t+h] with the inputs held (exactly e_x h), unless a
    /// speed limit is active in the direction the integral would push (conditional
    /// integration). Does nothing when k_ix = 0.
    pub fn eq11_advance(&mut self, inputs: &PositionControllerInputs, h: f64) {
        let p = &self.params;
        if p.k_ix == 0.0 {
            return;
        }
        let l = self.law(inputs, None);
        if !self.winding_up(&l) {
            self.state.integral_e_x += l.e_x * h;
        }
    }
}

/// The inputs as jets along one direction (see `PositionController::output_jets`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PositionControllerJets {
    pub x: Jet,
    pub y: Jet,
    pub theta: Jet,
    pub x_des: Jet,
    pub v_des: Jet,
    pub theta_des: Jet,
}

impl PositionControllerJets {
    /// The inputs themselves.
    pub fn values(&self) -> PositionControllerInputs {
        PositionControllerInputs {
            x: self.x.value,
            y: self.y.value,
            theta: self.theta.value,
            x_des: self.x_des.value,
            v_des: self.v_des.value,
            theta_des: self.theta_des.value,
        }
    }

    /// e_x = x_des - (x cos(theta) + y sin(theta)) and e_theta = theta_des - theta as jets.
    pub fn errors(&self) -> (Jet, Jet) {
        let (sin_theta, cos_theta) = self.theta.sin_cos();
        (self.x_des - (self.x * cos_theta + self.y * sin_theta), self.theta_des - self.theta)
    }
}

mod model_exchange;
pub use model_exchange::{PositionControllerModes, POSITION_INDICATORS};

#[cfg(test)]
mod tests;
