//! Issue 13 on the platform: the pose's time derivatives for the step that starts (output
//! derivatives) and a step whose loads are polynomials in time (input interpolation).

use super::{ActuatorLoads, AdvanceReport, Kick, LoadChange, Masses, Platform, StepLoads};
use crate::taylor::Jet;

/// The pose (x, y, theta) as time jets (see `Platform::pose_jets`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseJets {
    pub x: Jet,
    pub y: Jet,
    pub theta: Jet,
}

impl Platform {
    /// The step's loads for `loads`: the actuators' horizontal forces shared with barycentric
    /// weights and rotated to the inertial frame by (sin, cos) `rotation`, and the quasi-static
    /// normal forces with their lifted flags.
    fn loads_for(&self, loads: &ActuatorLoads, (s, c): (f64, f64)) -> StepLoads {
        let raw = self.normal_forces(loads);
        let f = |i: usize| self.share_d[i] * loads.d.f_x + self.share_e[i] * loads.e.f_x;
        let (ax, ay) = (std::array::from_fn(|i| c * f(i)), std::array::from_fn(|i| s * f(i)));
        self.step_loads(ax, ay, raw.map(|n| n.max(0.0)), raw.map(|n| n < 0.0))
    }

    /// (sin, cos) of the body-to-inertial rotation at the current angle.
    fn rotation(&self) -> (f64, f64) {
        if self.trig.0 == self.theta {
            (self.trig.1, self.trig.2)
        } else {
            self.theta.sin_cos()
        }
    }

    /// Each mass's acceleration under `ld` at the current state, eq (5) with the contact law of
    /// `leg`: a held mass stays held while |F| <= mu_s N (else it breaks away along F against
    /// kinetic friction), a sliding one feels mu(|v|) N against its velocity, a lifted one none.
    fn accelerations(&self, ld: &StepLoads) -> [[f64; 2]; 3] {
        let m = self.masses_now();
        let (fx, fy) = self.forces(&m, ld);
        std::array::from_fn(|i| {
            let ([vx, vy], f) = (m.v[i], [fx[i], fy[i]]);
            let friction = if ld.lifted[i] {
                [0.0, 0.0]
            } else if vx == 0.0 && vy == 0.0 {
                let f2 = f[0] * f[0] + f[1] * f[1];
                if f2 <= ld.hold2[i] {
                    [-f[0], -f[1]]
                } else {
                    let k = ld.kinetic0[i] / f2.sqrt();
                    [-k * f[0], -k * f[1]]
                }
            } else {
                let speed = (vx * vx + vy * vy).sqrt();
                let k = self.mu_kinetic(speed) * ld.normal[i] / speed;
                [-k * vx, -k * vy]
            };
            [(f[0] + friction[0]) * self.inv_masses[i], (f[1] + friction[1]) * self.inv_masses[i]]
        })
    }

    /// The pose's time derivatives for the step that starts now with `loads` held: x' and y' the
    /// centroid's (leapfrog, half-step) velocity, the `vx`/`vy` outputs; x'' and y'' the mean of
    /// the masses' accelerations (eq 5 with the contact law); theta' = omega_z and theta'' from
    /// the Procrustes angle atan2(S, C): theta'' = (C S'' - S C'')/r^2 - 2 theta' (S S' + C C')/r^2.
    /// The accelerations jump where a leg sticks, breaks away or lifts off: these are the right
    /// derivatives of the step that starts.
    pub fn pose_jets(&self, loads: &ActuatorLoads) -> PoseJets {
        let o = self.outputs();
        let acc = if self.uses_events() {
            // The hybrid model's accelerations in the modes the step will start in.
            let mut start = self.clone();
            start.update_modes(loads);
            let dx = start.derivatives_of(&start.state(), loads);
            std::array::from_fn(|i| [dx[4 * i + 2], dx[4 * i + 3]])
        } else {
            self.accelerations(&self.loads_for(loads, self.rotation()))
        };
        let mean = |k: usize| (acc[0][k] + acc[1][k] + acc[2][k]) / 3.0;
        let (c, cv) = self.centred();
        let ca: [[f64; 2]; 3] = std::array::from_fn(|i| [acc[i][0] - mean(0), acc[i][1] - mean(1)]);
        let (s, cc) = self.procrustes(&c);
        let (ds, dc) = self.procrustes(&cv);
        let (dds, ddc) = self.procrustes(&ca);
        let r2 = s * s + cc * cc;
        let omega = (cc * ds - s * dc) / r2;
        let alpha = (cc * dds - s * ddc) / r2 - 2.0 * omega * (s * ds + cc * dc) / r2;
        PoseJets {
            x: Jet::new(o.x, o.vx, mean(0)),
            y: Jet::new(o.y, o.vy, mean(1)),
            theta: Jet::new(o.theta, omega, alpha),
        }
    }

    /// `advance` with loads that change over the step, `loads_at(s)` at s seconds into it
    /// (input interpolation): each sub-step's kick takes the loads (normal forces and lift-off
    /// included) at its own time, the kick that straddles the communication point at the
    /// middles of its two halves. Unlike `advance`, it never stops early at rest (the loads may
    /// change later in the step).
    pub fn advance_polynomial(&mut self, loads_at: impl Fn(f64) -> ActuatorLoads, h: f64) -> AdvanceReport {
        if self.uses_events() {
            return self.advance_events(&loads_at, LoadChange::Unknown, h);
        }
        if h.is_nan() || h <= 0.0 {
            return self.advance(&loads_at(0.0), h);
        }
        // As `advance`: the rotation of the pose at the start, kept for the next step.
        let rotation = self.rotation();
        self.trig = (self.theta, rotation.0, rotation.1);
        let (n, dt) = self.sub_step_count(h);
        let previous = self.previous.take();
        let at = |s: f64| self.loads_for(&loads_at(s), rotation);
        let mut seen = at(0.0);
        let first_half = at(0.25 * dt);
        let (first, dt_first) = match previous {
            Some((old, dt_old)) => (self.blend(&old, dt_old, &first_half, dt), 0.5 * (dt_old + dt)),
            None => (first_half, 0.5 * dt),
        };
        let mut lifted_any = seen.lifted.iter().any(|&l| l);
        let mut new_lift_off = (0..3).any(|i| seen.lifted[i] && !self.lifted[i]);
        let was_lifted = self.lifted;
        let stribeck = self.params.stribeck_velocity > 0.0;
        let mut m = self.masses_now();
        let mut changed = self.kick_and_drift(stribeck, &mut m, &first, dt_first, dt);
        for k in 1..n {
            seen = at(k as f64 * dt);
            lifted_any |= seen.lifted.iter().any(|&l| l);
            new_lift_off |= (0..3).any(|i| seen.lifted[i] && !was_lifted[i]);
            changed |= self.kick_and_drift(stribeck, &mut m, &seen, dt, dt);
        }
        // The last half sub-step's loads, for the kick that straddles the next communication point.
        let last_half = at(h - 0.25 * dt);
        self.store_masses(m);
        self.normal = seen.normal;
        self.lifted = seen.lifted;
        self.previous = Some((last_half, dt));
        if changed {
            self.update_theta();
        }
        AdvanceReport { lifted_any, new_lift_off, ..AdvanceReport::default() }
    }

    /// `advance_polynomial` where each load component stays within `deviation` of its value at
    /// the step start: the hybrid integrator then keeps its at-rest exit where that bound shows
    /// that no stuck leg can break loose (`stays_stuck`); the leapfrog ignores the bound.
    pub fn advance_bounded(
        &mut self,
        loads_at: impl Fn(f64) -> ActuatorLoads,
        deviation: &ActuatorLoads,
        h: f64,
    ) -> AdvanceReport {
        if self.uses_events() {
            return self.advance_events(&loads_at, LoadChange::Bounded(*deviation), h);
        }
        self.advance_polynomial(loads_at, h)
    }

    /// One sub-step under `ld` (kick `dt_kick`, drift `drift`); whether the state changed.
    fn kick_and_drift(&self, stribeck: bool, m: &mut Masses, ld: &StepLoads, dt_kick: f64, drift: f64) -> bool {
        let kick = Kick::new(ld, dt_kick, drift, &self.inv_masses);
        if stribeck {
            self.sub_step::<true>(m, &kick)
        } else {
            self.sub_step::<false>(m, &kick)
        }
    }
}
