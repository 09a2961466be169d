//! Desired trajectory: the paper's "second order blended polynomials" time law, read as a
//! linear segment with parabolic blends (LSPB, docs/paper-reading.md section 4).
//!
//! From q_0 at t = 0 to q_f at t = t_f with cruise speed |v_c|: blend time
//! t_b = (|v_c| t_f - |q_f - q_0|) / |v_c| (the paper's (q_0 - q_f + v_c t_f)/v_c for q_f > q_0),
//! blend acceleration a = |v_c| / t_b. Feasible when |q_f - q_0|/t_f < |v_c| <= 2|q_f - q_0|/t_f
//! (equality on the right is the triangular profile t_b = t_f/2). The direction of motion is
//! sign(q_f - q_0); the sign of `v_c` is ignored.
//!
//! Segments are right-continuous, so the value at a communication point is the one held over
//! the step that starts there: a_des(0) = +a, a_des(t_f) = 0. Before 0 the output is q_0 at
//! rest, from t_f on it is q_f at rest. The trajectory has no state: `output(t)` is all.

use model_params::{model_params, Params};
use serde::{Deserialize, Serialize};

model_params! {
    /// LSPB parameters, declared once (the TrajectoryGenerator FMU's parameters are these).
    /// Defaults: the paper's task, 100 um in 0.9 s, with the cruise speed read as 1.5e-4 m/s
    /// (docs/paper-reading.md section 4: the printed 1.5e-2 m/s is a typo).
    pub struct TrajectoryParams {
        q_0 as "q_0": "m" in "um" = 0.0, finite, "Start position q_0 along body x";
        q_f as "q_f": "m" in "um" = 100e-6, finite, "Final position q_f along body x";
        t_f as "t_f": "s" = 0.9, positive, "Duration t_f of the move";
        /// Its magnitude is used.
        v_c as "v_c": "m/s" in "mm/s" = 1.5e-4, finite, "Cruise velocity v_c; feasible for |q_f - q_0|/t_f < |v_c| <= 2 |q_f - q_0|/t_f";
        /// The paper regulates it to 0.
        theta_des as "theta_target": "rad" in "urad" = 0.0, finite, "Angle the robot is regulated to";
    }
}

impl TrajectoryParams {
    /// Rejects parameters the LSPB cannot use; an infeasible cruise speed is reported with the
    /// feasible range. Each parameter's own range is declared above; the cruise speed's
    /// feasibility relates four parameters and is the model's check.
    pub fn validate(&self) -> Result<(), String> {
        self.check_ranges()?;
        let distance = (self.q_f - self.q_0).abs();
        let (low, high) = (distance / self.t_f, 2.0 * distance / self.t_f);
        let v = self.v_c.abs();
        if !(v > low && v <= high) {
            return Err(format!(
                "parameter v_c = {} m/s is infeasible for |q_f - q_0| = {distance:e} m in t_f = {} s: \
                 the LSPB needs {low:e} < |v_c| <= {high:e} m/s",
                self.v_c, self.t_f
            ));
        }
        Ok(())
    }

    /// Blend time t_b, s.
    pub fn blend_time(&self) -> f64 {
        let v = self.v_c.abs();
        (v * self.t_f - (self.q_f - self.q_0).abs()) / v
    }
}

/// The trajectory's outputs at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryOutputs {
    /// x_des, m.
    pub x_des: f64,
    /// v_des, m/s.
    pub v_des: f64,
    /// a_des, m/s^2.
    pub a_des: f64,
    /// theta_des, rad.
    pub theta_des: f64,
}

/// A validated LSPB.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    params: TrajectoryParams,
    /// t_b, s.
    blend: f64,
    /// sign(q_f - q_0) * |v_c|, m/s.
    velocity: f64,
    /// sign(q_f - q_0) * |v_c| / t_b, m/s^2.
    acceleration: f64,
}

impl Trajectory {
    pub fn new(params: TrajectoryParams) -> Result<Self, String> {
        params.validate()?;
        let blend = params.blend_time();
        let dir = (params.q_f - params.q_0).signum();
        let velocity = dir * params.v_c.abs();
        Ok(Self { blend, velocity, acceleration: velocity / blend, params })
    }

    pub fn params(&self) -> &TrajectoryParams {
        &self.params
    }

    /// t_b, s.
    pub fn blend_time(&self) -> f64 {
        self.blend
    }

    /// Desired position, velocity, acceleration and angle at time `t`.
    pub fn output(&self, t: f64) -> TrajectoryOutputs {
        let p = &self.params;
        let (t_b, v, a) = (self.blend, self.velocity, self.acceleration);
        let (x_des, v_des, a_des) = if t < 0.0 {
            (p.q_0, 0.0, 0.0)
        } else if t < t_b {
            (p.q_0 + 0.5 * a * t * t, a * t, a)
        } else if t < p.t_f - t_b {
            // Linear segment through the midpoint, x = (q_0 + q_f - v t_f)/2 + v t.
            (0.5 * (p.q_0 + p.q_f - v * p.t_f) + v * t, v, 0.0)
        } else if t < p.t_f {
            let rest = p.t_f - t;
            (p.q_f - 0.5 * a * rest * rest, a * rest, -a)
        } else {
            (p.q_f, 0.0, 0.0)
        };
        TrajectoryOutputs { x_des, v_des, a_des, theta_des: p.theta_des }
    }

    /// The first segment boundary after `t` (where a_des jumps: t = 0, t_b, t_f - t_b, t_f),
    /// or None from t_f on: Model Exchange's time events.
    pub fn next_boundary(&self, t: f64) -> Option<f64> {
        let t_f = self.params.t_f;
        [0.0, self.blend, t_f - self.blend, t_f].into_iter().find(|&b| b > t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn default_traj() -> Trajectory {
        Trajectory::new(TrajectoryParams::default()).unwrap()
    }

    #[test]
    fn blend_time_is_exact() {
        let tr = default_traj();
        // (0 - 1e-4 + 1.5e-4 * 0.9) / 1.5e-4 = 0.2333... s
        assert!((tr.blend_time() - 0.7 / 3.0).abs() < 1e-15, "{}", tr.blend_time());
        let p = TrajectoryParams::default();
        let paper = (p.q_0 - p.q_f + p.v_c * p.t_f) / p.v_c;
        assert!((tr.blend_time() - paper).abs() < 1e-15);
    }

    #[test]
    fn endpoints_exact_and_rest_outside() {
        let tr = default_traj();
        let p = TrajectoryParams::default();
        assert_eq!(tr.output(0.0).x_des, p.q_0);
        assert_eq!(tr.output(0.0).v_des, 0.0);
        assert_eq!(tr.output(p.t_f).x_des, p.q_f);
        assert_eq!(tr.output(p.t_f).v_des, 0.0);
        // Just before t_f the last blend lands on q_f.
        let near = tr.output(p.t_f - 1e-12);
        assert!((near.x_des - p.q_f).abs() < 1e-18, "{}", near.x_des - p.q_f);
        for t in [-1.0, -1e-9] {
            assert_eq!(tr.output(t), TrajectoryOutputs { x_des: p.q_0, ..Default::default() });
        }
        for t in [0.9, 1.0, 100.0] {
            assert_eq!(tr.output(t), TrajectoryOutputs { x_des: p.q_f, ..Default::default() });
        }
        // Midpoint by symmetry, cruise velocity in the linear segment.
        assert!((tr.output(0.45).x_des - 50e-6).abs() < 1e-18);
        assert_eq!(tr.output(0.45).v_des, 1.5e-4);
        assert_eq!(tr.output(0.45).a_des, 0.0);
        assert!(tr.output(0.1).a_des > 0.0 && tr.output(0.8).a_des < 0.0);
    }

    #[test]
    fn continuous_at_the_joints() {
        for params in [
            TrajectoryParams::default(),
            TrajectoryParams { q_0: 20e-6, q_f: -80e-6, v_c: -1.5e-4, ..Default::default() },
            // Triangular limit: t_b = t_f / 2.
            TrajectoryParams { v_c: 2.0 * 100e-6 / 0.9, ..Default::default() },
        ] {
            let tr = Trajectory::new(params.clone()).unwrap();
            let t_b = tr.blend_time();
            let eps = 1e-9;
            for joint in [0.0, t_b, params.t_f - t_b, params.t_f] {
                let (a, b, at) = (tr.output(joint - eps), tr.output(joint + eps), tr.output(joint));
                // Extrapolating each side to the joint with its own velocity meets the joint
                // value (the second-order remainder a eps^2/2 is ~1e-22 m).
                assert!((a.x_des + a.v_des * eps - at.x_des).abs() < 1e-18, "x at {joint}: {a:?} {at:?}");
                assert!((b.x_des - b.v_des * eps - at.x_des).abs() < 1e-18, "x at {joint}: {b:?} {at:?}");
                // Likewise the velocity with each side's acceleration.
                assert!((a.v_des + a.a_des * eps - at.v_des).abs() < 1e-17, "v at {joint}: {a:?} {at:?}");
                assert!((b.v_des - b.a_des * eps - at.v_des).abs() < 1e-17, "v at {joint}: {b:?} {at:?}");
            }
        }
    }

    #[test]
    fn reverse_direction() {
        let p = TrajectoryParams { q_0: 20e-6, q_f: -80e-6, v_c: 1.5e-4, theta_des: 0.01, ..Default::default() };
        let tr = Trajectory::new(p).unwrap();
        assert!((tr.blend_time() - 0.7 / 3.0).abs() < 1e-15);
        assert_eq!(tr.output(0.45).v_des, -1.5e-4);
        assert!((tr.output(0.45).x_des + 30e-6).abs() < 1e-18);
        assert_eq!(tr.output(0.9).x_des, -80e-6);
        assert!(tr.output(0.1).a_des < 0.0);
        assert_eq!(tr.output(0.3).theta_des, 0.01);
        // Monotone decreasing.
        let xs: Vec<f64> = (0..=900).map(|i| tr.output(i as f64 * 1e-3).x_des).collect();
        assert!(xs.windows(2).all(|w| w[1] <= w[0]));
    }

    #[test]
    fn velocity_is_the_derivative_of_position() {
        let tr = default_traj();
        for i in 1..90 {
            let t = i as f64 * 0.01 + 0.003;
            let dt = 1e-7;
            let numeric = (tr.output(t + dt).x_des - tr.output(t - dt).x_des) / (2.0 * dt);
            assert!((numeric - tr.output(t).v_des).abs() < 1e-9, "t {t}");
        }
    }

    #[test]
    fn time_events_are_the_segment_boundaries_in_order() {
        let tr = default_traj();
        let (t_b, t_f) = (tr.blend_time(), tr.params().t_f);
        assert_eq!(tr.next_boundary(-1.0), Some(0.0));
        assert_eq!(tr.next_boundary(0.0), Some(t_b));
        assert_eq!(tr.next_boundary(t_b), Some(t_f - t_b));
        assert_eq!(tr.next_boundary(t_f - t_b), Some(t_f));
        assert_eq!(tr.next_boundary(t_f), None);
        // a_des is constant between two boundaries and jumps at each.
        let a = |t: f64| tr.output(t).a_des;
        assert!(a(t_b - 1e-9) != a(t_b) && a(t_f - 1e-9) != a(t_f));
    }

    #[test]
    fn infeasible_cruise_speed_rejected_with_range() {
        // The paper's printed 1.5e-2 m/s.
        let err = Trajectory::new(TrajectoryParams { v_c: 1.5e-2, ..Default::default() }).unwrap_err();
        assert!(err.contains("v_c"), "{err}");
        assert!(err.contains("1.1111111111111112e-4") && err.contains("2.2222222222222223e-4"), "{err}");
        // Too slow to arrive in time; exactly the lower bound; zero.
        for v_c in [1.0e-4, 1e-4 / 0.9, 0.0] {
            let err = TrajectoryParams { v_c, ..Default::default() }.validate().unwrap_err();
            assert!(err.contains("< |v_c| <="), "{err}");
        }
        // A zero-length move has no feasible cruise speed.
        assert!(TrajectoryParams { q_f: 0.0, ..Default::default() }.validate().is_err());
        assert!(TrajectoryParams { t_f: 0.0, ..Default::default() }.validate().unwrap_err().contains("t_f"));
        assert!(TrajectoryParams { q_f: f64::NAN, ..Default::default() }.validate().unwrap_err().contains("q_f"));
    }
}
