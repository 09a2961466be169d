//! The Platform FMU: the planar robot on three legs, eqs (3)-(5) as docs/paper-reading.md section 3 reads
//! them, driven by the force outputs of the two VibrationMotor FMUs.

use crate::InputDerivatives;
use fmi_export::{
    fmu_variables, ContinuousState, DefaultExperiment, EventUpdate, FmuModel, InstanceContext, Messages, ModelInfo,
};
use microrobot_models::motor::MotorForces;
use microrobot_models::platform::{ActuatorLoads, Platform, PlatformOutputs, PlatformParams};
use serde::{Deserialize, Serialize};

/// The description and documentation, in `doc/Platform.html`.
const DOC: crate::Doc = crate::Doc::new(include_str!("../doc/Platform.html"));

const DEFAULTS: PlatformParams = PlatformParams::DEFAULT;

fmu_variables! {
    /// The Platform's variables: the single place they are declared.
    pub struct PlatformVariables {
        #[parameters] p: PlatformParams;
        input f_x_d: f64 = 0.0, "N", "Force of motor D along body x (eq 2)";
        input f_z_d: f64 = -DEFAULTS.eccentric_mass_d * DEFAULTS.gravity, "N", "Force of motor D along body z (eq 2)";
        input n_y_d: f64 = 0.0, "N.m", "Moment of motor D about body y (eq 2)";
        input f_x_e: f64 = 0.0, "N", "Force of motor E along body x (eq 2)";
        input f_z_e: f64 = -DEFAULTS.eccentric_mass_e * DEFAULTS.gravity, "N", "Force of motor E along body z (eq 2)";
        input n_y_e: f64 = 0.0, "N.m", "Moment of motor E about body y (eq 2)";
        output x: f64 = 0.0, "m" in "um", "x of the body origin (mean of the three legs), inertial frame", depends();
        output y: f64 = 0.0, "m" in "um", "y of the body origin (mean of the three legs), inertial frame", depends();
        output theta: f64 = 0.0, "rad" in "urad", "Rotation about z: best-fit rotation of the leg triangle", depends();
        output v_x: f64 = 0.0, "m/s" in "mm/s", "Velocity of the body origin along inertial x", depends();
        output v_y: f64 = 0.0, "m/s" in "mm/s", "Velocity of the body origin along inertial y", depends();
        output omega_z: f64 = 0.0, "rad/s" in "urad/s", "Rotation rate about z", depends();
        output N_1: f64 = 0.0, "N", "Normal force at leg 1 (-H/3, -l/2)", depends();
        output N_2: f64 = 0.0, "N", "Normal force at leg 2 (2H/3, 0)", depends();
        output N_3: f64 = 0.0, "N", "Normal force at leg 3 (-H/3, +l/2)", depends();
        output F_1x: f64 = 0.0, "N", "Friction force at leg 1, inertial x", depends();
        output F_1y: f64 = 0.0, "N", "Friction force at leg 1, inertial y", depends();
        output F_2x: f64 = 0.0, "N", "Friction force at leg 2, inertial x", depends();
        output F_2y: f64 = 0.0, "N", "Friction force at leg 2, inertial y", depends();
        output F_3x: f64 = 0.0, "N", "Friction force at leg 3, inertial x", depends();
        output F_3y: f64 = 0.0, "N", "Friction force at leg 3, inertial y", depends();
        output stuck_1: bool = true, "", "Leg 1 is held by static friction", depends();
        output stuck_2: bool = true, "", "Leg 2 is held by static friction", depends();
        output stuck_3: bool = true, "", "Leg 3 is held by static friction", depends();
        output lifted_1: bool = false, "", "Leg 1 would need a negative normal force: it has lifted off", depends();
        output lifted_2: bool = false, "", "Leg 2 would need a negative normal force: it has lifted off", depends();
        output lifted_3: bool = false, "", "Leg 3 would need a negative normal force: it has lifted off", depends();
        output hopping: bool = false, "", "At least one leg lifted off during the last step", depends();
        local q_x_1: f64 = 0.0, "m" in "um", "Leg 1's lumped mass: x displacement from its start position, inertial (a continuous state)";
        local q_y_1: f64 = 0.0, "m" in "um", "Leg 1's lumped mass: y displacement from its start position, inertial (a continuous state)";
        local u_x_1: f64 = 0.0, "m/s" in "mm/s", "Leg 1's lumped mass: velocity along inertial x (a continuous state)";
        local u_y_1: f64 = 0.0, "m/s" in "mm/s", "Leg 1's lumped mass: velocity along inertial y (a continuous state)";
        local q_x_2: f64 = 0.0, "m" in "um", "Leg 2's lumped mass: x displacement from its start position, inertial (a continuous state)";
        local q_y_2: f64 = 0.0, "m" in "um", "Leg 2's lumped mass: y displacement from its start position, inertial (a continuous state)";
        local u_x_2: f64 = 0.0, "m/s" in "mm/s", "Leg 2's lumped mass: velocity along inertial x (a continuous state)";
        local u_y_2: f64 = 0.0, "m/s" in "mm/s", "Leg 2's lumped mass: velocity along inertial y (a continuous state)";
        local q_x_3: f64 = 0.0, "m" in "um", "Leg 3's lumped mass: x displacement from its start position, inertial (a continuous state)";
        local q_y_3: f64 = 0.0, "m" in "um", "Leg 3's lumped mass: y displacement from its start position, inertial (a continuous state)";
        local u_x_3: f64 = 0.0, "m/s" in "mm/s", "Leg 3's lumped mass: velocity along inertial x (a continuous state)";
        local u_y_3: f64 = 0.0, "m/s" in "mm/s", "Leg 3's lumped mass: velocity along inertial y (a continuous state)";
        local der_q_x_1: f64 = 0.0, "m/s", "Model Exchange: d q_x_1/dt (0 while leg 1 sticks)";
        local der_q_y_1: f64 = 0.0, "m/s", "Model Exchange: d q_y_1/dt (0 while leg 1 sticks)";
        local der_u_x_1: f64 = 0.0, "m/s2", "Model Exchange: d u_x_1/dt, eq (5) in leg 1's mode";
        local der_u_y_1: f64 = 0.0, "m/s2", "Model Exchange: d u_y_1/dt, eq (5) in leg 1's mode";
        local der_q_x_2: f64 = 0.0, "m/s", "Model Exchange: d q_x_2/dt (0 while leg 2 sticks)";
        local der_q_y_2: f64 = 0.0, "m/s", "Model Exchange: d q_y_2/dt (0 while leg 2 sticks)";
        local der_u_x_2: f64 = 0.0, "m/s2", "Model Exchange: d u_x_2/dt, eq (5) in leg 2's mode";
        local der_u_y_2: f64 = 0.0, "m/s2", "Model Exchange: d u_y_2/dt, eq (5) in leg 2's mode";
        local der_q_x_3: f64 = 0.0, "m/s", "Model Exchange: d q_x_3/dt (0 while leg 3 sticks)";
        local der_q_y_3: f64 = 0.0, "m/s", "Model Exchange: d q_y_3/dt (0 while leg 3 sticks)";
        local der_u_x_3: f64 = 0.0, "m/s2", "Model Exchange: d u_x_3/dt, eq (5) in leg 3's mode";
        local der_u_y_3: f64 = 0.0, "m/s2", "Model Exchange: d u_y_3/dt, eq (5) in leg 3's mode";
        local friction_indicator_1: f64 = 0.0, "1", "Model Exchange event indicator, leg 1: stuck, mu_s N_1 - |holding force| (N); sliding, velocity along its direction at the last event + 1e-9 m/s (m/s); lifted, 1";
        local contact_indicator_1: f64 = 0.0, "N", "Model Exchange event indicator, leg 1: the quasi-static normal force N_1 (lift-off below 0)";
        local friction_indicator_2: f64 = 0.0, "1", "Model Exchange event indicator, leg 2: stuck, mu_s N_2 - |holding force| (N); sliding, velocity along its direction at the last event + 1e-9 m/s (m/s); lifted, 1";
        local contact_indicator_2: f64 = 0.0, "N", "Model Exchange event indicator, leg 2: the quasi-static normal force N_2 (lift-off below 0)";
        local friction_indicator_3: f64 = 0.0, "1", "Model Exchange event indicator, leg 3: stuck, mu_s N_3 - |holding force| (N); sliding, velocity along its direction at the last event + 1e-9 m/s (m/s); lifted, 1";
        local contact_indicator_3: f64 = 0.0, "N", "Model Exchange event indicator, leg 3: the quasi-static normal force N_3 (lift-off below 0)";
    }
}

/// One leg's four continuous states, in the hybrid model's order (q_x, q_y, v_x, v_y).
macro_rules! leg_states {
    ($q_x:literal, $q_y:literal, $u_x:literal, $u_y:literal) => {
        [
            ContinuousState { state: $q_x, derivative: concat!("der_", $q_x), nominal: POSITION_NOMINAL },
            ContinuousState { state: $q_y, derivative: concat!("der_", $q_y), nominal: POSITION_NOMINAL },
            ContinuousState { state: $u_x, derivative: concat!("der_", $u_x), nominal: VELOCITY_NOMINAL },
            ContinuousState { state: $u_y, derivative: concat!("der_", $u_y), nominal: VELOCITY_NOMINAL },
        ]
    };
}

/// The importer's absolute tolerances are rtol times these: displacements of the vibration (um)
/// and creep (up to ~0.2 mm in 0.4 s), velocities of the vibration (~1 mm/s).
const POSITION_NOMINAL: f64 = 1e-4;
const VELOCITY_NOMINAL: f64 = 1e-3;

const LEG_STATES: [[ContinuousState; 4]; 3] = [
    leg_states!("q_x_1", "q_y_1", "u_x_1", "u_y_1"),
    leg_states!("q_x_2", "q_y_2", "u_x_2", "u_y_2"),
    leg_states!("q_x_3", "q_y_3", "u_x_3", "u_y_3"),
];

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PlatformFmu {
    pub vars: PlatformVariables,
    pub platform: Option<Platform>,
    /// Whether this run already warned about hopping (warned once, then logged as events).
    pub warned_hopping: bool,
    pub hopping: bool,
    /// The loads' derivatives for the next step (fmi2SetRealInputDerivatives).
    pub input_derivatives: InputDerivatives,
    /// A Model Exchange instance: the legs' modes change only in `update_discrete_states`.
    #[serde(default)]
    pub model_exchange: bool,
}

impl PlatformFmu {
    fn loads(&self) -> ActuatorLoads {
        let v = &self.vars;
        ActuatorLoads {
            d: MotorForces { f_x: v.f_x_d, f_z: v.f_z_d, n_y: v.n_y_d },
            e: MotorForces { f_x: v.f_x_e, f_z: v.f_z_e, n_y: v.n_y_e },
        }
    }

    /// The loads `s` seconds into the step, each input u + u' s + u'' s^2/2.
    fn loads_at(&self, s: f64) -> ActuatorLoads {
        let v = &self.vars;
        let u = |i: usize, value: f64| self.input_derivatives.jet(i, value).at(s);
        ActuatorLoads {
            d: MotorForces { f_x: u(0, v.f_x_d), f_z: u(1, v.f_z_d), n_y: u(2, v.n_y_d) },
            e: MotorForces { f_x: u(3, v.f_x_e), f_z: u(4, v.f_z_e), n_y: u(5, v.n_y_e) },
        }
    }
}

impl PlatformFmu {
    /// The first lift-off of a run is a warning, later ones are events.
    fn report_lift_off(&mut self, time: f64, lifted: [bool; 3], messages: &mut Messages) {
        let legs: Vec<String> = (1..=3).filter(|i| lifted[i - 1]).map(|i| i.to_string()).collect();
        let text =
            format!("t = {time:.6} s: leg(s) {} lifted off (the robot hops); no friction there", legs.join(", "));
        if !self.warned_hopping {
            self.warned_hopping = true;
            messages.warning(format!("{text}. Further lift-offs are logged under logEvents only."));
        } else {
            messages.event(text);
        }
    }

    /// Model Exchange's variables: the 12 states, their derivatives (eqs 4-5 in the current
    /// modes) and the 6 event indicators, and the outputs from the state.
    fn model_exchange_outputs(&mut self) {
        let Some(platform) = &self.platform else { return };
        let loads = self.loads();
        let (mut x, mut dx, mut z) = ([0.0; 12], [0.0; 12], [0.0; 6]);
        platform.continuous_states(&mut x);
        platform.state_derivatives(&loads, &mut dx);
        platform.event_indicators(&loads, &mut z);
        let o = platform.outputs_from_state(&loads);
        let v = &mut self.vars;
        [v.q_x_1, v.q_y_1, v.u_x_1, v.u_y_1, v.q_x_2, v.q_y_2, v.u_x_2, v.u_y_2, v.q_x_3, v.q_y_3, v.u_x_3, v.u_y_3] =
            x;
        [
            v.der_q_x_1,
            v.der_q_y_1,
            v.der_u_x_1,
            v.der_u_y_1,
            v.der_q_x_2,
            v.der_q_y_2,
            v.der_u_x_2,
            v.der_u_y_2,
            v.der_q_x_3,
            v.der_q_y_3,
            v.der_u_x_3,
            v.der_u_y_3,
        ] = dx;
        [
            v.friction_indicator_1,
            v.contact_indicator_1,
            v.friction_indicator_2,
            v.contact_indicator_2,
            v.friction_indicator_3,
            v.contact_indicator_3,
        ] = z;
        self.write_outputs(&o);
        self.vars.hopping = o.lifted.contains(&true);
    }

    /// The declared outputs from the model's.
    fn write_outputs(&mut self, o: &PlatformOutputs) {
        let v = &mut self.vars;
        (v.x, v.y, v.theta, v.v_x, v.v_y, v.omega_z) = (o.x, o.y, o.theta, o.vx, o.vy, o.omega_z);
        [v.N_1, v.N_2, v.N_3] = o.normal;
        [[v.F_1x, v.F_1y], [v.F_2x, v.F_2y], [v.F_3x, v.F_3y]] = o.friction;
        [v.stuck_1, v.stuck_2, v.stuck_3] = o.stuck;
        [v.lifted_1, v.lifted_2, v.lifted_3] = o.lifted;
    }

    /// The most each load moves within `h` under its polynomial (`InputDerivatives::deviation`).
    fn deviation(&self, h: f64) -> ActuatorLoads {
        let u = |i: usize| self.input_derivatives.deviation(i, h);
        ActuatorLoads {
            d: MotorForces { f_x: u(0), f_z: u(1), n_y: u(2) },
            e: MotorForces { f_x: u(3), f_z: u(4), n_y: u(5) },
        }
    }
}

impl FmuModel for PlatformFmu {
    fn info() -> ModelInfo {
        DOC.info("Platform", DefaultExperiment { start_time: 0.0, stop_time: 0.5, step_size: 1e-5 })
    }

    fn new(_context: &InstanceContext) -> Self {
        Self {
            vars: PlatformVariables::default(),
            platform: None,
            warned_hopping: false,
            hopping: false,
            input_derivatives: InputDerivatives::default(),
            model_exchange: false,
        }
    }

    fmi_export::vars_in_field!(vars: PlatformVariables);

    fn initialize(&mut self, _start_time: f64, _messages: &mut Messages) -> Result<(), String> {
        self.platform = Some(Platform::new(self.vars.p.clone())?);
        self.warned_hopping = false;
        self.hopping = false;
        Ok(())
    }

    fn calculate_outputs(&mut self) {
        if self.model_exchange {
            return self.model_exchange_outputs();
        }
        let Some(platform) = &self.platform else { return };
        let o = platform.outputs();
        let mut x = [0.0; 12];
        platform.continuous_states(&mut x);
        self.write_outputs(&o);
        let v = &mut self.vars;
        [v.q_x_1, v.q_y_1, v.u_x_1, v.u_y_1, v.q_x_2, v.q_y_2, v.u_x_2, v.u_y_2, v.q_x_3, v.q_y_3, v.u_x_3, v.u_y_3] =
            x;
        v.hopping = self.hopping;
    }

    fn check_step(&self, h: f64) -> Result<(), String> {
        // The platform's own copy too: a state from fmi2DeSerializeFMUstate may set it apart.
        let p = &self.vars.p;
        crate::check_substeps(h, if p.event_step > 0.0 { p.event_step } else { p.solver_step })?;
        self.platform.as_ref().map_or(Ok(()), |p| crate::check_substeps(h, p.internal_step()))
    }

    fn do_step(&mut self, time: f64, h: f64, messages: &mut Messages) -> Result<(), String> {
        let report = if self.input_derivatives.any() {
            // Each sub-step's kick takes the loads' polynomials at its own time.
            let mut platform = self.platform.take().ok_or("the platform was not initialized")?;
            let report = platform.advance_bounded(|s| self.loads_at(s), &self.deviation(h), h);
            self.platform = Some(platform);
            self.input_derivatives.clear();
            report
        } else {
            let loads = self.loads();
            self.platform.as_mut().ok_or("the platform was not initialized")?.advance(&loads, h)
        };
        let platform = self.platform.as_ref().ok_or("the platform was not initialized")?;
        self.hopping = report.lifted_any;
        if report.new_lift_off {
            let lifted = platform.outputs().lifted;
            self.report_lift_off(time, lifted, messages);
        }
        self.calculate_outputs();
        Ok(())
    }

    const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 2;

    /// The pose for the step that starts, with the loads as set (`Platform::pose_jets`): x, y,
    /// theta to order 2, and v_x, v_y, omega_z (their first derivatives) to order 1. The normal
    /// and friction forces follow the loads directly and jump at stick-slip: none.
    fn output_derivatives(&self, vrs: &[u32], orders: &[u32], out: &mut [Option<f64>]) {
        let Some(platform) = self.platform.as_ref() else { return out.fill(None) };
        let pose = platform.pose_jets(&self.loads());
        crate::answer_from_jets(vrs, orders, out, |vr| match vr {
            PlatformVariables::x => Some((pose.x, 0)),
            PlatformVariables::y => Some((pose.y, 0)),
            PlatformVariables::theta => Some((pose.theta, 0)),
            PlatformVariables::v_x => Some((pose.x, 1)),
            PlatformVariables::v_y => Some((pose.y, 1)),
            PlatformVariables::omega_z => Some((pose.theta, 1)),
            _ => None,
        });
    }

    const MAX_INPUT_DERIVATIVE_ORDER: u32 = 2;

    fn set_input_derivative(&mut self, vr: u32, order: u32, value: f64) {
        self.input_derivatives.set(vr - PlatformVariables::f_x_d, order, value);
    }

    const MODEL_EXCHANGE: bool = true;

    /// Per leg its lumped mass's position and velocity (the hybrid model's order).
    const CONTINUOUS_STATES: &'static [ContinuousState] = LEG_STATES.as_flattened();

    /// Per leg its friction indicator (stick-to-slip, slip-to-stick) and its normal force
    /// (lift-off, touch-down): `Platform::event_indicators`.
    const EVENT_INDICATORS: &'static [&'static str] = &[
        "friction_indicator_1",
        "contact_indicator_1",
        "friction_indicator_2",
        "contact_indicator_2",
        "friction_indicator_3",
        "contact_indicator_3",
    ];

    fn start_model_exchange(&mut self) {
        self.model_exchange = true;
        let loads = self.loads();
        if let Some(platform) = self.platform.as_mut() {
            platform.start_model_exchange(&loads);
        }
    }

    fn set_continuous_states(&mut self, x: &[f64]) {
        if let Some(platform) = self.platform.as_mut() {
            platform.set_continuous_states(x);
        }
    }

    /// Each leg's mode re-decided (`Platform::update_modes`); a stopping leg's residual
    /// velocity is set to 0, a jump of the continuous states. Each mode change is logged.
    fn update_discrete_states(&mut self, time: f64, messages: &mut Messages) -> Result<EventUpdate, String> {
        let loads = self.loads();
        let platform = self.platform.as_mut().ok_or("the platform was not initialized")?;
        let before = platform.modes();
        let change = platform.update_modes(&loads);
        let after = platform.modes();
        for (i, (b, a)) in before.iter().zip(&after).enumerate() {
            if b != a {
                messages.event(format!("t = {time:.9} s: leg {} {b:?} -> {a:?}", i + 1));
            }
        }
        if change.lift_off.contains(&true) {
            self.report_lift_off(time, change.lift_off, messages);
        }
        Ok(EventUpdate { values_of_continuous_states_changed: change.state_changed, ..EventUpdate::default() })
    }
}
