//! Platform position controller: eq (11) read as a P (optionally PI) law on the two motors'
//! speed references plus a feed-forward speed from the plant's open-loop velocity map
//! (NOTES.md section 4).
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

use model_params::{model_params, Params};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The header a feed-forward CSV must have.
pub const FEEDFORWARD_HEADER: &str = "omega_rad_per_s,velocity_m_per_s";

/// The map shipped in `data/feedforward.csv` (a placeholder until the characterisation
/// regenerates it).
pub const BUNDLED_FEEDFORWARD_CSV: &str = include_str!("../data/feedforward.csv");

/// The plant's open-loop map from spin-speed magnitude to creep speed, inverted by linear
/// interpolation to give the feed-forward speed w_ff(v).
///
/// The velocity column may be signed (the direction depends on the spin signs), but all rows
/// must share one sign (zeros allowed) and |v| must not decrease with omega. Only |v| is used.
///
/// Serialized as the two columns only (the same form as before the index existed);
/// deserialization goes through `FeedforwardColumns`, which rebuilds the index.
#[derive(Clone, Serialize, Deserialize)]
#[serde(from = "FeedforwardColumns")]
pub struct FeedforwardTable {
    /// Spin-speed magnitudes, rad/s, strictly increasing, >= 0.
    omega: Vec<f64>,
    /// |v| at each omega, m/s, non-decreasing.
    speed: Vec<f64>,
    /// Derived from `speed`, never state: rebuilt on deserialization, so not serialized.
    #[serde(skip)]
    index: SpeedIndex,
}

/// The serialized form of `FeedforwardTable` (same name and fields), for deserialization.
#[derive(Deserialize)]
#[serde(rename = "FeedforwardTable")]
struct FeedforwardColumns {
    omega: Vec<f64>,
    speed: Vec<f64>,
}

impl From<FeedforwardColumns> for FeedforwardTable {
    /// A deserialized table is not re-validated (a saved state is taken as it was); the index
    /// declines anything unsorted and the lookup then falls back to the binary search.
    fn from(c: FeedforwardColumns) -> Self {
        Self::from_columns(c.omega, c.speed)
    }
}

/// Equal columns; the index only holds values derived from them.
impl PartialEq for FeedforwardTable {
    fn eq(&self, other: &Self) -> bool {
        self.omega == other.omega && self.speed == other.speed
    }
}

/// The columns only, as the derived `Debug` printed before the index existed.
impl std::fmt::Debug for FeedforwardTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FeedforwardTable").field("omega", &self.omega).field("speed", &self.speed).finish()
    }
}

/// Buckets up to this many rows wide are scanned linearly, wider ones binary-searched.
const LINEAR_SCAN_MAX: usize = 8;

/// A uniform bucket grid over [s_min, s_max] of a sorted speed column, so that
/// `omega_for_velocity` finds its segment in O(1) instead of by binary search.
///
/// With bucket(s) = floor((s - s_min) * scale) clamped to the last bucket, which is
/// non-decreasing in s (floating-point subtraction, multiplication by a positive constant and
/// the saturating cast all preserve order), a row i with bucket(speed[i]) < bucket(s) has
/// speed[i] < s, and a row with bucket(speed[i]) > bucket(s) has speed[i] > s. So the first
/// row with speed >= s lies in `rows[bucket(s)]`, whatever rounding does near bucket edges: the
/// search stays exact without reasoning about the edges.
#[derive(Clone, Default)]
struct SpeedIndex {
    /// Per bucket b, [lo, hi]: lo = max(1, number of rows whose bucket is below b), hi = number
    /// of rows whose bucket is at most b. Empty = no index (unsorted or degenerate columns):
    /// use the binary search.
    rows: Vec<[usize; 2]>,
    /// speed[0] and speed[n - 1].
    s_min: f64,
    s_max: f64,
    /// buckets / (s_max - s_min).
    scale: f64,
    /// The lookup's answers at and beyond the ends, which the binary search recomputed on every
    /// call.
    omega_low: f64,
    omega_high: f64,
}

impl SpeedIndex {
    fn build(omega: &[f64], speed: &[f64]) -> Self {
        let n = speed.len();
        // Anything parse() rejects but a deserialized state could hold (NaN, unsorted, too
        // short, mismatched columns) keeps the binary search, whose behaviour it then keeps.
        let usable = n >= 2
            && omega.len() == n
            && speed.iter().all(|s| s.is_finite())
            && speed.windows(2).all(|w| w[0] <= w[1]);
        if !usable {
            return Self::default();
        }
        let (s_min, s_max) = (speed[0], speed[n - 1]);
        // About 4 buckets per row: on the bundled map almost every bucket holds at most one row.
        let buckets = (4 * n).clamp(8, 1 << 16);
        let scale = buckets as f64 / (s_max - s_min);
        if !(scale.is_finite() && scale > 0.0) {
            return Self::default(); // s_min == s_max, or a span that overflows
        }
        let mut index = Self {
            rows: Vec::with_capacity(buckets),
            s_min,
            s_max,
            scale,
            // The same expressions as the binary search's end branches.
            omega_low: omega[speed.partition_point(|x| *x <= s_min).saturating_sub(1)],
            omega_high: omega[speed.partition_point(|x| *x < s_max).min(n - 1)],
        };
        // The rows' buckets are non-decreasing down the column. Lookups inside the table have
        // s > speed[0], so the answer is never row 0: lo starts at 1.
        let (mut lo, mut hi) = (0, 0);
        for b in 0..buckets {
            while lo < n && index.bucket(speed[lo], buckets - 1) < b {
                lo += 1;
            }
            while hi < n && index.bucket(speed[hi], buckets - 1) <= b {
                hi += 1;
            }
            index.rows.push([lo.max(1), hi]);
        }
        index
    }

    /// The bucket of speed s >= s_min; the same function for the rows (at build) and the
    /// lookups. The u32 cast saturates (monotone) and is cheaper than one to usize; the clamp
    /// keeps it within `last` = buckets - 1.
    fn bucket(&self, s: f64, last: usize) -> usize {
        (((s - self.s_min) * self.scale) as u32 as usize).min(last)
    }
}

impl FeedforwardTable {
    /// Parses `omega_rad_per_s,velocity_m_per_s` CSV. `#` starts a comment (whole line or the
    /// rest of a line); blank lines are skipped; the first other line must be the header.
    /// Errors name the 1-based line and what is wrong.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut header_seen = false;
        let mut omega: Vec<f64> = Vec::new();
        let mut speed: Vec<f64> = Vec::new();
        let mut lines_of_rows: Vec<usize> = Vec::new();
        let mut sign = 0.0; // sign of the first nonzero velocity
        let mut last_line = 0;
        for (index, raw) in text.lines().enumerate() {
            let line_no = index + 1;
            last_line = line_no;
            let content = raw.split('#').next().unwrap_or("").trim();
            if content.is_empty() {
                continue;
            }
            let fields: Vec<&str> = content.split(',').map(str::trim).collect();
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
                let value: f64 = field
                    .parse()
                    .map_err(|_| format!("line {line_no}: {name} value '{field}' is not a number"))?;
                if !value.is_finite() {
                    return Err(format!("line {line_no}: {name} value '{field}' is not finite"));
                }
                values[k] = value;
            }
            let [w, v] = values;
            if w < 0.0 {
                return Err(format!(
                    "line {line_no}: omega_rad_per_s = {w} must be >= 0 (a speed magnitude)"
                ));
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
        let end = last_line + 1;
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
        Ok(Self::from_columns(omega, speed))
    }

    /// The table with its lookup index.
    fn from_columns(omega: Vec<f64>, speed: Vec<f64>) -> Self {
        let index = SpeedIndex::build(&omega, &speed);
        Self { omega, speed, index }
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
    /// Bit-identical to the binary search (`omega_for_velocity_by_search`): the index only finds
    /// the same row faster.
    pub fn omega_for_velocity(&self, v: f64) -> f64 {
        let ix = &self.index;
        if ix.rows.is_empty() {
            return self.omega_for_velocity_by_search(v);
        }
        if v.is_nan() {
            return f64::NAN; // no speed gives it; the caller's finiteness checks report it
        }
        let s = v.abs();
        if s <= ix.s_min {
            return ix.omega_low;
        }
        if s >= ix.s_max {
            return ix.omega_high;
        }
        // First row with speed >= s, which lies in [lo, hi] (see `SpeedIndex`); it is >= 1
        // and <= n - 1 as speed[0] = s_min < s < s_max = speed[n - 1].
        let [lo, hi] = ix.rows[ix.bucket(s, ix.rows.len() - 1)];
        let j = if hi - lo <= LINEAR_SCAN_MAX {
            let mut j = lo;
            while self.speed[j] < s {
                j += 1;
            }
            j
        } else {
            lo + self.speed[lo..hi].partition_point(|x| *x < s)
        };
        // The binary search's interpolation, operation for operation.
        let (w0, w1, s0, s1) = (self.omega[j - 1], self.omega[j], self.speed[j - 1], self.speed[j]);
        w0 + (s - s0) / (s1 - s0) * (w1 - w0)
    }

    /// `omega_for_velocity` by binary searches, as it was before the index: the fallback when
    /// there is no index, and the reference the tests compare the index against.
    fn omega_for_velocity_by_search(&self, v: f64) -> f64 {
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

    /// The forward map |v|(omega), m/s, by linear interpolation, clamped at the ends.
    pub fn velocity_for_omega(&self, omega: f64) -> f64 {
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
        offset as "offset": "rad/s" = 230.0, finite, "Constant speed offset |omega_d| - |omega_e| that keeps the asynchronous (beat) regime";
        omega_min as "omega_min": "rad/s" = 0.0, non_negative, "Lower limit of each speed magnitude";
        /// Below the whole-robot lift-off speed (~1261 rad/s); scenario (c) peaks near 1190.
        omega_max as "omega_max": "rad/s" = 1250.0, finite, "Upper limit of each speed magnitude";
        /// docs/paper-reading.md section 2: under eq (2)'s signs the paper's
        /// (w_d, w_e) = (+1200, -1050) moves in -x, so +x (the default task) needs w_d < 0 < w_e.
        spin_sign_d as "spin_sign_d": "1" = -1.0, finite, "Spin sign of motor D (+1 or -1)";
        spin_sign_e as "spin_sign_e": "1" = 1.0, finite, "Spin sign of motor E (+1 or -1)";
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
            return Err(format!(
                "parameter omega_max = {} must be > omega_min = {}",
                self.omega_max, self.omega_min
            ));
        }
        for (name, value) in [("spin_sign_d", self.spin_sign_d), ("spin_sign_e", self.spin_sign_e)] {
            if value != 1.0 && value != -1.0 {
                return Err(format!("parameter {name} = {value} must be +1 or -1"));
            }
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

/// The controller's internal state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PositionControllerState {
    /// int(e_x) dt, m s.
    pub integral_e_x: f64,
}

/// Eq (11) as P/PI on the speed references, with feed-forward and speed limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PositionController {
    pub params: PositionControllerParams,
    pub table: FeedforwardTable,
    pub state: PositionControllerState,
}

/// Unclamped magnitudes and errors, shared by `output` and `advance`.
struct Law {
    e_x: f64,
    e_theta: f64,
    omega_ff: f64,
    mag_d: f64,
    mag_e: f64,
}

impl PositionController {
    /// Validates `params`; the integral starts at 0.
    pub fn new(params: PositionControllerParams, table: FeedforwardTable) -> Result<Self, String> {
        params.validate()?;
        Ok(Self { params, table, state: PositionControllerState::default() })
    }

    fn law(&self, i: &PositionControllerInputs) -> Law {
        let p = &self.params;
        let (sin_theta, cos_theta) = i.theta.sin_cos();
        let e_x = i.x_des - (i.x * cos_theta + i.y * sin_theta);
        let e_theta = i.theta_des - i.theta;
        let (k_d, k_e) = if e_theta >= 0.0 {
            (p.k_theta_d_pos, p.k_theta_e_pos)
        } else {
            (p.k_theta_d_neg, p.k_theta_e_neg)
        };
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

    /// Speed references from the held inputs and the current integral. No state change.
    pub fn output(&self, inputs: &PositionControllerInputs) -> PositionControllerOutputs {
        let p = &self.params;
        let l = self.law(inputs);
        PositionControllerOutputs {
            omega_ref_d: p.spin_sign_d * l.mag_d.clamp(p.omega_min, p.omega_max),
            omega_ref_e: p.spin_sign_e * l.mag_e.clamp(p.omega_min, p.omega_max),
            e_x: l.e_x,
            e_theta: l.e_theta,
            omega_ff: l.omega_ff,
        }
    }

    /// Integrates e_x over [t, t+h] with the inputs held (exactly e_x h), unless a speed limit
    /// is active in the direction the integral would push (conditional integration). Does
    /// nothing when k_ix = 0.
    pub fn advance(&mut self, inputs: &PositionControllerInputs, h: f64) {
        let p = &self.params;
        if p.k_ix == 0.0 {
            return;
        }
        let l = self.law(inputs);
        let above = l.mag_d > p.omega_max || l.mag_e > p.omega_max;
        let below = l.mag_d < p.omega_min || l.mag_e < p.omega_min;
        let winding_up = (l.e_x > 0.0 && above) || (l.e_x < 0.0 && below);
        if !winding_up {
            self.state.integral_e_x += l.e_x * h;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIMPLE: &str =
        "# test map\nomega_rad_per_s,velocity_m_per_s\n0,0\n700,0\n800,1e-4\n1000,5e-4\n1200,1.3e-3\n";

    fn table() -> FeedforwardTable {
        FeedforwardTable::parse(SIMPLE).unwrap()
    }

    fn controller(params: PositionControllerParams) -> PositionController {
        PositionController::new(params, table()).unwrap()
    }

    /// Paper-like signs (s_d = +1, s_e = -1), no offset, symmetric theta gains, P law.
    fn plain() -> PositionControllerParams {
        PositionControllerParams { offset: 0.0, k_ix: 0.0, spin_sign_d: 1.0, spin_sign_e: -1.0, ..Default::default() }
    }

    fn at(x_des: f64, v_des: f64, theta: f64) -> PositionControllerInputs {
        PositionControllerInputs { x: 0.0, y: 0.0, theta, x_des, v_des, theta_des: 0.0 }
    }

    #[test]
    fn feedforward_interpolation_and_clamping() {
        let t = table();
        assert_eq!(t.omega_for_velocity(1e-4), 800.0);
        assert!((t.omega_for_velocity(3e-4) - 900.0).abs() < 1e-9);
        assert!((t.omega_for_velocity(0.5e-4) - 750.0).abs() < 1e-9);
        // Only |v| counts.
        assert_eq!(t.omega_for_velocity(-3e-4), t.omega_for_velocity(3e-4));
        // v = 0 gives the edge of the dead zone, not 0.
        assert_eq!(t.omega_for_velocity(0.0), 700.0);
        // Above the table: clamped to the top row.
        assert_eq!(t.omega_for_velocity(1.0), 1200.0);
        assert!((t.velocity_for_omega(900.0) - 3e-4).abs() < 1e-18);
        assert_eq!(t.velocity_for_omega(5000.0), 1.3e-3);
        // Round trip over the moving part.
        for w in [720.0, 810.0, 999.0, 1150.0] {
            assert!((t.omega_for_velocity(t.velocity_for_omega(w)) - w).abs() < 1e-9);
        }
    }

    #[test]
    fn signed_velocity_column_is_accepted() {
        let t = FeedforwardTable::parse("omega_rad_per_s,velocity_m_per_s\n700,0\n800,-1e-4\n1000,-5e-4\n")
            .unwrap();
        assert!((t.omega_for_velocity(3e-4) - 900.0).abs() < 1e-9);
    }

    #[test]
    fn bundled_map_parses_and_is_plausible() {
        // data/feedforward.csv is regenerated from the plant (closed_loop::feedforward_csv) for
        // the default offset 230 rad/s and the scenario (c) CM (2, 2) mm.
        let t = FeedforwardTable::bundled().unwrap();
        assert!(t.velocity_for_omega(650.0) == 0.0);
        let v1100 = t.velocity_for_omega(1100.0);
        let v1250 = t.velocity_for_omega(1250.0);
        assert!((0.2e-3..0.4e-3).contains(&v1100) && (0.8e-3..1.2e-3).contains(&v1250), "{v1100} {v1250}");
        let w = t.omega_for_velocity(1.5e-4);
        assert!((1040.0..1080.0).contains(&w), "{w}");
        assert_eq!(t.omega_for_velocity(0.0), 660.0);
        let from_file =
            FeedforwardTable::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/data/feedforward.csv"))
                .unwrap();
        assert_eq!(from_file, t);
    }

    #[test]
    fn parse_errors_name_line_and_problem() {
        let h = "omega_rad_per_s,velocity_m_per_s\n";
        let cases: [(String, &str); 10] = [
            (format!("{h}0,0\n800,abc\n"), "line 3: velocity_m_per_s value 'abc' is not a number"),
            (format!("{h}0,0\n800\n"), "line 3: missing value for velocity_m_per_s"),
            (format!("{h}0,0\n,1e-4\n"), "line 3: missing value for omega_rad_per_s"),
            (format!("{h}0,0\n800,1,2\n"), "line 3: expected 2"),
            (format!("{h}# c\n0,0\n900,1e-4\n800,2e-4\n"), "line 5: unsorted"),
            (format!("{h}0,0\n900,2e-4\n\n1000,1e-4\n"), "line 5: non-monotone"),
            (format!("{h}0,1e-4\n900,-2e-4\n"), "line 3: velocity_m_per_s = -0.0002 has the opposite sign"),
            (format!("{h}0,0\n"), "at least 2"),
            (format!("{h}0,0\n800,0\n"), "cannot be inverted"),
            ("omega,v\n0,0\n".to_string(), "line 1: expected the header"),
        ];
        for (text, expected) in cases {
            let err = FeedforwardTable::parse(&text).unwrap_err();
            assert!(err.contains(expected), "{text:?}: got '{err}', wanted '{expected}'");
        }
        let err = FeedforwardTable::parse("").unwrap_err();
        assert!(err.contains("missing header"), "{err}");
        let err = FeedforwardTable::parse("# only comments\n\n").unwrap_err();
        assert!(err.contains("line 3 (end of input): missing header"), "{err}");
        let err = FeedforwardTable::parse(h).unwrap_err();
        assert!(err.contains("0 data row(s)"), "{err}");
        // NaN and negative speeds.
        assert!(FeedforwardTable::parse(&format!("{h}0,0\nNaN,1\n"))
            .unwrap_err()
            .contains("line 3: omega_rad_per_s value 'NaN' is not finite"));
        assert!(FeedforwardTable::parse(&format!("{h}-5,0\n1,1\n"))
            .unwrap_err()
            .contains("line 2: omega_rad_per_s = -5 must be >= 0"));
        // Inline comments and spaces are fine.
        assert!(FeedforwardTable::parse(" omega_rad_per_s , velocity_m_per_s # hdr\n 0 , 0 \n10,1 # row\n")
            .is_ok());
    }

    #[test]
    fn from_file_errors_include_the_path() {
        let err = FeedforwardTable::from_file("/nonexistent/ff.csv").unwrap_err();
        assert!(err.contains("/nonexistent/ff.csv"), "{err}");
        let dir = std::env::temp_dir().join(format!("ff-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.csv");
        std::fs::write(&path, "omega_rad_per_s,velocity_m_per_s\n0,0\nx,1\n").unwrap();
        let err = FeedforwardTable::from_file(&path).unwrap_err();
        assert!(err.contains(&path.display().to_string()) && err.contains("line 3"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Speeds worth probing on `t`: dense sweeps over and beyond the column, every knot and
    /// its neighbours, bucket edges and their neighbours, special values, random bit patterns;
    /// each with both signs.
    fn probe_speeds(t: &FeedforwardTable) -> Vec<f64> {
        let (s_min, s_max) = (t.speed[0], *t.speed.last().unwrap());
        let span = s_max - s_min;
        let mut v = vec![
            0.0,
            f64::MIN_POSITIVE,
            f64::from_bits(1), // the smallest subnormal
            f64::MAX,
            f64::INFINITY,
            f64::NAN,
            1.0,
            1e-300,
            1e300,
        ];
        for k in -2000..=22000 {
            v.push(s_min + span * (k as f64 / 20000.0));
        }
        // A sweep fine enough to land several points in every segment of the bundled map's
        // near-zero cluster.
        for k in 0..=20000 {
            v.push(s_min + span * 1e-3 * (k as f64 / 20000.0));
        }
        let near = |x: f64, v: &mut Vec<f64>| {
            let (mut up, mut down) = (x, x);
            v.push(x);
            for _ in 0..3 {
                up = up.next_up();
                down = down.next_down();
                v.extend([up, down]);
            }
        };
        for &s in &t.speed {
            near(s, &mut v);
        }
        let ix = &t.index;
        for b in 0..=ix.rows.len() {
            near(ix.s_min + b as f64 / ix.scale, &mut v);
        }
        // splitmix64: arbitrary bit patterns, and uniform points over the column.
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        let mut next = || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        for _ in 0..5000 {
            v.push(f64::from_bits(next()));
            v.push(s_min + span * ((next() >> 11) as f64 / (1u64 << 53) as f64));
        }
        let negated: Vec<f64> = v.iter().map(|x| -x).collect();
        v.extend(negated);
        v
    }

    /// The indexed lookup against the binary search, bit for bit, on `probe_speeds`.
    fn assert_index_matches_search(t: &FeedforwardTable, what: &str) {
        assert!(!t.index.rows.is_empty(), "{what}: no index was built, so nothing is compared");
        for v in probe_speeds(t) {
            let (fast, reference) = (t.omega_for_velocity(v), t.omega_for_velocity_by_search(v));
            assert_eq!(fast.to_bits(), reference.to_bits(), "{what}: v = {v:e} ({:#x}): {fast} vs {reference}", v.to_bits());
        }
    }

    fn synthetic_tables() -> Vec<(&'static str, FeedforwardTable)> {
        let h = "omega_rad_per_s,velocity_m_per_s\n";
        let mut tables: Vec<(&'static str, String)> = vec![
            ("two rows", format!("{h}0,0\n1,1\n")),
            ("two rows, nonzero low end", format!("{h}5,1e-4\n10,3e-4\n")),
            ("test map", SIMPLE.to_string()),
            ("signed column", format!("{h}700,0\n800,-1e-4\n1000,-5e-4\n1100,-5e-4\n")),
            (
                "plateaus at both ends and inside",
                format!("{h}0,0\n1,0\n2,0\n3,1\n4,1\n5,1\n6,2\n7,2.5\n8,2.5\n9,3\n10,3\n11,3\n"),
            ),
            // Speeds over 12 decades: nearly every row in the first bucket (binary-search path).
            (
                "geometric",
                format!(
                    "{h}{}",
                    (0..40).map(|k| format!("{},{:e}\n", 10 * k, 10f64.powf(k as f64 * 0.3 - 12.0))).collect::<String>()
                ),
            ),
            ("one outlier at the top", format!("{h}0,0\n1,1e-9\n2,2e-9\n3,3e-9\n4,1\n")),
            ("tiny span", format!("{h}0,1\n1,1.0000000000000002\n2,1.0000000000000004\n")),
        ];
        // Uneven steps with repeats, many rows.
        let mut rows = String::from(h);
        let mut s = 0.0;
        for k in 0..3000 {
            s += [0.0, 1e-7, 3e-6, 0.0, 2.5e-5][k % 5] * ((k % 7) as f64 + 0.5);
            rows += &format!("{},{s:e}\n", k);
        }
        tables.push(("3000 uneven rows", rows));
        // Rows on and one ulp either side of bucket edges, where rounding decides the bucket:
        // 60 rows give 240 buckets over [0.1, 0.7].
        let scale = 240.0 / (0.7 - 0.1);
        let mut speeds = vec![0.1, 0.1];
        for b in (0..19).map(|k| 7 + 12 * k) {
            let edge: f64 = 0.1 + b as f64 / scale;
            speeds.extend([edge.next_down(), edge, edge.next_up()]);
        }
        speeds.push(0.7);
        assert_eq!(speeds.len(), 60);
        let rows: String = speeds.iter().enumerate().map(|(k, s)| format!("{k},{s:e}\n")).collect();
        tables.push(("rows at bucket edges", format!("{h}{rows}")));
        tables.into_iter().map(|(what, text)| (what, FeedforwardTable::parse(&text).unwrap())).collect()
    }

    #[test]
    fn indexed_lookup_is_bit_identical_to_the_binary_search() {
        assert_index_matches_search(&FeedforwardTable::bundled().unwrap(), "bundled map");
        for (what, t) in synthetic_tables() {
            assert_index_matches_search(&t, what);
        }
    }

    /// Two columns in `FeedforwardTable`'s serialized form, as postcard bytes (the FMU state's
    /// format): a deserialized state may hold columns parse() would refuse.
    fn columns(omega: &[f64], speed: &[f64]) -> Vec<u8> {
        #[derive(Serialize)]
        struct Columns<'a> {
            omega: &'a [f64],
            speed: &'a [f64],
        }
        postcard::to_allocvec(&Columns { omega, speed }).unwrap()
    }

    #[test]
    fn deserialized_controller_rebuilds_the_index() {
        let p = PositionControllerParams::default();
        let mut c = PositionController::new(p.clone(), FeedforwardTable::bundled().unwrap()).unwrap();
        c.state.integral_e_x = 3.25e-9;
        let d: PositionController = postcard::from_bytes(&postcard::to_allocvec(&c).unwrap()).unwrap();
        assert_eq!(d, c);
        assert_eq!(d.table.index.rows, c.table.index.rows);
        assert_index_matches_search(&d.table, "deserialized bundled map");
        for v in probe_speeds(&c.table) {
            let i = at(1e-6, v, 2e-4);
            let (a, b) = (c.output(&i), d.output(&i));
            for (x, y) in [(a.omega_ref_d, b.omega_ref_d), (a.omega_ref_e, b.omega_ref_e), (a.omega_ff, b.omega_ff)] {
                assert_eq!(x.to_bits(), y.to_bits(), "v_des = {v:e}");
            }
        }
    }

    #[test]
    fn tables_parse_rejects_fall_back_to_the_binary_search() {
        // parse() never builds these, but a deserialized state can hold anything.
        let cases: [(&str, Vec<f64>, Vec<f64>); 5] = [
            ("non-monotone", vec![0.0, 1.0, 2.0, 3.0, 4.0], vec![0.0, 3e-4, 1e-4, 2e-4, 5e-4]),
            ("flat", vec![0.0, 1.0, 2.0], vec![1e-4, 1e-4, 1e-4]),
            ("NaN speed", vec![0.0, 1.0, 2.0], vec![0.0, f64::NAN, 1e-4]),
            ("infinite speed", vec![0.0, 1.0, 2.0], vec![0.0, 1e-4, f64::INFINITY]),
            ("one row", vec![5.0], vec![1e-4]),
        ];
        for (what, omega, speed) in cases {
            let t: FeedforwardTable = postcard::from_bytes(&columns(&omega, &speed)).unwrap();
            assert!(t.index.rows.is_empty(), "{what}: an index was built");
            for v in [0.0, 5e-5, 1e-4, 1.5e-4, 2.5e-4, 1e-3, -2.5e-4, f64::INFINITY, f64::NAN] {
                let (a, b) = (t.omega_for_velocity(v), t.omega_for_velocity_by_search(v));
                assert_eq!(a.to_bits(), b.to_bits(), "{what}: v = {v}");
            }
        }
        // A sorted column deserialized without parse() gets its index.
        let good: FeedforwardTable = postcard::from_bytes(&columns(&[0.0, 1.0, 2.0], &[0.0, 1e-4, 3e-4])).unwrap();
        assert_index_matches_search(&good, "deserialized sorted columns");
    }

    #[test]
    fn feedforward_and_offset_at_zero_error() {
        let c = controller(PositionControllerParams { offset: 150.0, ..plain() });
        let o = c.output(&at(0.0, 1e-4, 0.0));
        assert_eq!(o.omega_ff, 800.0);
        assert_eq!(o.omega_ref_d, 875.0);
        assert_eq!(o.omega_ref_e, -725.0);
        assert_eq!((o.e_x, o.e_theta), (0.0, 0.0));
    }

    #[test]
    fn positive_e_x_raises_both_magnitudes() {
        let c = controller(plain());
        let base = c.output(&at(0.0, 3e-4, 0.0));
        let o = c.output(&at(10e-6, 3e-4, 0.0));
        assert_eq!(o.e_x, 10e-6);
        // k_x = 1.5e7: 10 um -> +150 rad/s on both.
        assert!((o.omega_ref_d.abs() - base.omega_ref_d.abs() - 150.0).abs() < 1e-9);
        assert!((o.omega_ref_e.abs() - base.omega_ref_e.abs() - 150.0).abs() < 1e-9);
        assert!(o.omega_ref_d > 0.0 && o.omega_ref_e < 0.0);
    }

    #[test]
    fn e_x_uses_the_body_x_projection() {
        let c = controller(plain());
        let theta = 0.3;
        let i =
            PositionControllerInputs { x: 2e-6, y: 5e-6, theta, x_des: 10e-6, v_des: 0.0, theta_des: 0.0 };
        let o = c.output(&i);
        assert!((o.e_x - (10e-6 - (2e-6 * theta.cos() + 5e-6 * theta.sin()))).abs() < 1e-20);
        assert_eq!(o.e_theta, -0.3);
    }

    #[test]
    fn positive_e_theta_lowers_d_and_raises_e() {
        let c = controller(plain());
        let base = c.output(&at(0.0, 3e-4, 0.0));
        // theta = -1e-3 with theta_des = 0: e_theta = +1e-3, gains 2e5 -> 200 rad/s.
        let o = c.output(&at(0.0, 3e-4, -1e-3));
        assert!((o.e_theta - 1e-3).abs() < 1e-18);
        assert!((o.omega_ref_d.abs() - (base.omega_ref_d.abs() - 200.0)).abs() < 1e-9);
        assert!((o.omega_ref_e.abs() - (base.omega_ref_e.abs() + 200.0)).abs() < 1e-9);
    }

    #[test]
    fn spin_signs_flip_the_references() {
        let i = at(5e-6, 3e-4, 1e-4);
        let a = controller(plain()).output(&i);
        let b = controller(PositionControllerParams { spin_sign_d: -1.0, spin_sign_e: 1.0, ..plain() })
            .output(&i);
        assert_eq!(a.omega_ref_d, -b.omega_ref_d);
        assert_eq!(a.omega_ref_e, -b.omega_ref_e);
        // The default: D negative, E positive.
        let d = controller(PositionControllerParams::default()).output(&i);
        assert!(d.omega_ref_d < 0.0 && d.omega_ref_e > 0.0);
    }

    #[test]
    fn theta_gains_selected_by_sign_of_e_theta() {
        let p = PositionControllerParams {
            k_theta_d_pos: 1e5,
            k_theta_d_neg: 2e5,
            k_theta_e_pos: 3e5,
            k_theta_e_neg: -4e5,
            ..plain()
        };
        let c = controller(p);
        let ff = 900.0;
        // e_theta = +1e-4: d uses 1e5, e uses 3e5.
        let o = c.output(&at(0.0, 3e-4, -1e-4));
        assert!((o.omega_ref_d - (ff - 10.0)).abs() < 1e-9, "{o:?}");
        assert!((o.omega_ref_e + (ff + 30.0)).abs() < 1e-9, "{o:?}");
        // e_theta = -1e-4: d uses 2e5, e uses -4e5 (negative gains allowed).
        let o = c.output(&at(0.0, 3e-4, 1e-4));
        assert!((o.omega_ref_d - (ff + 20.0)).abs() < 1e-9, "{o:?}");
        assert!((o.omega_ref_e + (ff + 40.0)).abs() < 1e-9, "{o:?}");
    }

    #[test]
    fn limits_clamp_the_magnitudes() {
        let c = controller(PositionControllerParams { omega_min: 0.0, omega_max: 1300.0, ..plain() });
        let o = c.output(&at(100e-6, 1.0, 0.0)); // 1200 + 1000
        assert_eq!((o.omega_ref_d, o.omega_ref_e), (1300.0, -1300.0));
        let o = c.output(&at(-200e-6, 0.0, 0.0)); // 700 - 2000
        assert_eq!((o.omega_ref_d, o.omega_ref_e), (0.0, 0.0));
        // A nonzero floor holds the magnitude, the sign still comes from s.
        let c = controller(PositionControllerParams { omega_min: 500.0, ..plain() });
        let o = c.output(&at(-200e-6, 0.0, 0.0));
        assert_eq!((o.omega_ref_d, o.omega_ref_e), (500.0, -500.0));
    }

    #[test]
    fn p_law_keeps_no_state_and_output_is_pure() {
        let mut c = controller(plain());
        let i = at(3e-6, 1e-4, 0.0);
        let a = c.output(&i);
        assert_eq!(a, c.output(&i));
        c.advance(&i, 0.1);
        assert_eq!(c.state.integral_e_x, 0.0);
        assert_eq!(a, c.output(&i));
    }

    #[test]
    fn pi_integral_with_anti_windup() {
        let mut c = controller(PositionControllerParams { k_ix: 1e8, ..plain() });
        // Unsaturated: integral gains e_x h exactly, and feeds both magnitudes.
        let i = at(2e-6, 3e-4, 0.0);
        let before = c.output(&i);
        c.advance(&i, 0.01);
        assert!((c.state.integral_e_x - 2e-8).abs() < 1e-22);
        let after = c.output(&i);
        assert!((after.omega_ref_d - before.omega_ref_d - 2.0).abs() < 1e-9);
        assert!((after.omega_ref_e - before.omega_ref_e + 2.0).abs() < 1e-9);
        // At the upper limit with positive error: frozen, however long.
        let high = at(60e-6, 1.0, 0.0); // 1200 + 900 > 1250
        let frozen = c.state.integral_e_x;
        for _ in 0..1000 {
            c.advance(&high, 0.01);
        }
        assert_eq!(c.state.integral_e_x, frozen);
        // But an error that unwinds is integrated even while limited.
        // e_x = -1 um, e_theta = +1e-3: |w_e| = 1200 - 15 + 2 + 200 > 1250, |w_d| = 987.
        let high_neg = PositionControllerInputs { x: 61e-6, ..at(60e-6, 1.0, -1e-3) };
        let o = c.output(&high_neg);
        assert!(o.e_x < 0.0 && o.omega_ref_e == -1250.0);
        c.advance(&high_neg, 0.01);
        assert!(c.state.integral_e_x < frozen);
        // At the lower limit with negative error: frozen.
        let low = at(-100e-6, 0.0, 0.0); // 700 - 1500 < 0
        let frozen = c.state.integral_e_x;
        c.advance(&low, 1.0);
        assert_eq!(c.state.integral_e_x, frozen);
        // One motor limited is enough to freeze (the offset puts E at the floor first).
        let mut c = controller(PositionControllerParams { k_ix: 1e8, offset: 1000.0, ..plain() });
        // |w_d| = 900 + 500 - 15 above omega_max but e_x < 0 unwinds; |w_e| = 385 is free.
        let i = at(-1e-6, 3e-4, 0.0);
        c.advance(&i, 0.01);
        assert!(c.state.integral_e_x < 0.0);
        // |w_e| = 900 - 500 - 750 - 1 < 0 = omega_min with e_x < 0; |w_d| = 649 is free.
        let i = at(-50e-6, 3e-4, 0.0);
        let frozen = c.state.integral_e_x;
        c.advance(&i, 0.01);
        assert_eq!(c.state.integral_e_x, frozen);
    }

    #[test]
    fn validate_names_the_bad_parameter() {
        let d = PositionControllerParams::default;
        assert!(d().validate().is_ok());
        assert!(PositionControllerParams { spin_sign_d: 0.5, ..d() }.validate().unwrap_err().contains("spin_sign_d"));
        assert!(PositionControllerParams { spin_sign_e: 0.0, ..d() }.validate().unwrap_err().contains("spin_sign_e"));
        assert!(PositionControllerParams { omega_max: -1.0, ..d() }
            .validate()
            .unwrap_err()
            .contains("omega_max"));
        assert!(PositionControllerParams { k_x: -1.0, ..d() }.validate().unwrap_err().contains("k_x"));
        assert!(PositionControllerParams { k_theta_e_neg: f64::NAN, ..d() }
            .validate()
            .unwrap_err()
            .contains("k_theta_e_neg"));
        assert!(PositionControllerParams { k_theta_d_neg: -3e5, ..d() }.validate().is_ok());
        assert!(
            PositionController::new(PositionControllerParams { omega_min: -1.0, ..d() }, table()).is_err()
        );
    }
}
