//! The FMU adapters: each maps one model of `microrobot-models` (the plain physics, no FFI)
//! onto its declared FMI variables. The cdylib crates under `fmu/` export them with
//! `fmi_export::export_fmu!`.

pub mod motor;
pub mod one_dof;
pub mod platform;
pub mod position_controller;
pub mod speed_controller;
pub mod trajectory;

use fmi_export::{DefaultExperiment, ModelInfo};
use microrobot_models::taylor::Jet;
use serde::{Deserialize, Serialize};

/// An FMU's text, in the HTML file `doc/<ModelIdentifier>.html` beside its adapter: the first
/// line is `<!-- description -->` (the modelDescription's `description`), the rest is the body
/// of `documentation/index.html` (equations with the paper's numbers, assumptions).
pub struct Doc {
    pub description: &'static str,
    pub body: &'static str,
}

impl Doc {
    /// Splits the file; a file without the description line fails to compile.
    pub const fn new(text: &'static str) -> Self {
        const OPEN: &[u8] = b"<!-- ";
        const CLOSE: &[u8] = b" -->\n";
        let bytes = text.as_bytes();
        let mut i = 0;
        while i < OPEN.len() {
            assert!(bytes[i] == OPEN[i], "the doc file must begin with <!-- description -->");
            i += 1;
        }
        let mut end = OPEN.len();
        loop {
            assert!(end + CLOSE.len() <= bytes.len(), "the doc file's first line must end with -->");
            let mut j = 0;
            while j < CLOSE.len() && bytes[end + j] == CLOSE[j] {
                j += 1;
            }
            if j == CLOSE.len() {
                break;
            }
            end += 1;
        }
        let (head, body) = text.split_at(end + CLOSE.len());
        let (description, _) = head.split_at(end);
        let (_, description) = description.split_at(OPEN.len());
        Self { description, body }
    }

    /// The FMU's `FmuModel::info`: its identifier and default experiment with this text.
    pub const fn info(&self, model_identifier: &'static str, default_experiment: DefaultExperiment) -> ModelInfo {
        ModelInfo { model_identifier, description: self.description, default_experiment, documentation_html: self.body }
    }
}

/// Most Real inputs an FMU with input interpolation has (the PositionController's eight).
const MAX_INPUTS: usize = 8;

/// The input derivatives fmi2SetRealInputDerivatives set for the next fmi2DoStep (FMI 2.0 section
/// 4.2.1: "Inputs and their derivatives are set with respect to the beginning of a communication
/// time step"), by input index (value reference minus the first input's). The step evaluates
/// each input as u(t0 + s) = u + u' s + u'' s^2/2, then `clear`s them: the next step holds its
/// inputs unless derivatives are set again. Part of the FMU state (serialized with it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InputDerivatives {
    /// [u', u''] per input.
    rates: [[f64; 2]; MAX_INPUTS],
    /// Any rate is set: with none, the step takes the held-input path, unchanged.
    any: bool,
}

impl InputDerivatives {
    /// Stores the `order`-th derivative (1 or 2, as the export layer checks) of input `index`.
    pub fn set(&mut self, index: u32, order: u32, value: f64) {
        if let Some(slot) = self.rates.get_mut(index as usize).and_then(|r| r.get_mut(order as usize - 1)) {
            *slot = value;
            self.any = true;
        }
    }

    /// Whether the next step has any input polynomial.
    #[inline(always)]
    pub fn any(&self) -> bool {
        self.any
    }

    /// Input `index` with value `value` as a jet in time.
    pub fn jet(&self, index: usize, value: f64) -> Jet {
        let [d1, d2] = self.rates.get(index).copied().unwrap_or_default();
        Jet::new(value, d1, d2)
    }

    /// After the step: the inputs are held again.
    #[inline(always)]
    pub fn clear(&mut self) {
        if self.any {
            *self = Self::default();
        }
    }
}

/// Answers one output-derivative call from one evaluation of the model's jets: `pick(vr)` gives
/// the output's jet and how many times it is differentiated already (1 for a rate output whose
/// jet is that of its integral), so order k is the jet's derivative k + shift (at most 2).
pub fn answer_from_jets(
    vrs: &[u32],
    orders: &[u32],
    out: &mut [Option<f64>],
    pick: impl Fn(u32) -> Option<(Jet, u32)>,
) {
    for ((o, &vr), &k) in out.iter_mut().zip(vrs).zip(orders) {
        *o = pick(vr).and_then(|(jet, shift)| match k + shift {
            1 => Some(jet.d1),
            2 => Some(jet.d2),
            _ => None,
        });
    }
}

impl InputDerivatives {
    /// The most input `index` (value `value`) moves within `h`: |u' h + u'' h^2/2| <= |u'| h + |u''| h^2/2.
    pub fn deviation(&self, index: usize, h: f64) -> f64 {
        let [d1, d2] = self.rates.get(index).copied().unwrap_or_default();
        d1.abs() * h + 0.5 * d2.abs() * h * h
    }
}

/// Most internal steps one fmi2DoStep may take: beyond it a call would hang the host for
/// minutes, so the step is refused instead (about 0.3 s of work for the Platform).
pub const MAX_SUBSTEPS: f64 = 1e7;

/// Refuses a communication step `h` that needs more than `MAX_SUBSTEPS` steps of `solver_step`.
pub fn check_substeps(h: f64, solver_step: f64) -> Result<(), String> {
    let n = h / solver_step;
    if n > MAX_SUBSTEPS {
        Err(format!(
            "communication step {h} s needs {n:.3e} internal steps of solver_step = {solver_step} s, \
             more than the {MAX_SUBSTEPS:e} one fmi2DoStep may take: use shorter communication steps"
        ))
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi_export::{check_declarations, FmuModel, InstanceContext, Messages, Variables};

    #[test]
    fn every_adapter_declares_consistent_variables() {
        check_declarations::<motor::VibrationMotorFmu>().unwrap();
        check_declarations::<speed_controller::SpeedControllerFmu>().unwrap();
        check_declarations::<position_controller::PositionControllerFmu>().unwrap();
        check_declarations::<trajectory::TrajectoryFmu>().unwrap();
        check_declarations::<platform::PlatformFmu>().unwrap();
        check_declarations::<one_dof::OneDofFmu>().unwrap();
    }

    /// Sets the Real variable `name` of a fresh instance and returns what leaving
    /// Initialization Mode says (the FFI layer calls `initialize_checked`).
    fn init_error<M: FmuModel>(name: &str, value: f64) -> Option<String> {
        let mut fmu = M::new(&InstanceContext::default());
        let d = M::Vars::declarations().iter().find(|d| d.name == name).expect("declared");
        assert!(fmu.vars_mut().set_real(d.value_reference, value));
        fmu.initialize_checked(0.0, &mut Messages::default()).err()
    }

    #[test]
    fn declared_ranges_are_checked_with_the_models_messages() {
        use motor::VibrationMotorFmu as Motor;
        use platform::PlatformFmu as Platform;
        assert_eq!(init_error::<Motor>("J", 0.0).unwrap(), "parameter J = 0 must be > 0");
        assert_eq!(init_error::<Motor>("c", -1e-6).unwrap(), "parameter c = -0.000001 must be >= 0");
        assert_eq!(
            init_error::<Motor>("theta_start", f64::NAN).unwrap(),
            "parameter theta_start = NaN is not a finite number"
        );
        assert_eq!(init_error::<Platform>("M", -1.0).unwrap(), "parameter M = -1 must be > 0");
        assert_eq!(init_error::<Platform>("zeta", -0.5).unwrap(), "parameter zeta = -0.5 must be >= 0");
        assert_eq!(
            init_error::<speed_controller::SpeedControllerFmu>("V_max", 0.0).unwrap(),
            "parameter V_max = 0 must be > 0"
        );
        assert_eq!(
            init_error::<position_controller::PositionControllerFmu>("k_x", -1.0).unwrap(),
            "parameter k_x = -1 must be >= 0"
        );
        assert_eq!(init_error::<trajectory::TrajectoryFmu>("t_f", 0.0).unwrap(), "parameter t_f = 0 must be > 0");
        assert_eq!(
            init_error::<one_dof::OneDofFmu>("solver_step", 0.0).unwrap(),
            "parameter solver_step = 0 must be > 0"
        );
        // In range: the parameter is accepted (other checks may still object, not this one).
        assert!(init_error::<Motor>("c", 0.0).is_none());
        assert!(init_error::<Platform>("v_stribeck", 0.0).is_none());
    }

    #[test]
    fn checks_across_parameters_stay_with_the_model() {
        use platform::PlatformFmu as Platform;
        let e = init_error::<Platform>("mu_k", 0.5).unwrap();
        assert_eq!(e, "parameter mu_k = 0.5 must not exceed mu_s = 0.4");
        let e = init_error::<Platform>("c_x", 0.02).unwrap();
        assert!(e.contains("outside the support triangle"), "{e}");
        let p =
            microrobot_models::position_controller::PositionControllerParams { spin_sign_d: 0.5, ..Default::default() };
        assert_eq!(p.validate().unwrap_err(), "parameter spin_sign_d = 0.5 must be +1 or -1");
    }

    #[test]
    fn every_parameter_struct_is_the_fmus_first_variables() {
        fn same<M: FmuModel, P: fmi_export::Params>() {
            let decls = M::Vars::declarations();
            for (i, p) in P::DECLS.iter().enumerate() {
                let d = &decls[i];
                assert_eq!(
                    (d.name, d.value_reference, d.unit, d.description, d.range),
                    (p.name, i as u32, p.unit, p.description, p.range)
                );
                assert_eq!(
                    M::new(&InstanceContext::default()).vars().get_real(i as u32),
                    Some(p.default),
                    "{}",
                    p.name
                );
            }
        }
        same::<motor::VibrationMotorFmu, microrobot_models::motor::MotorParams>();
        same::<platform::PlatformFmu, microrobot_models::platform::PlatformParams>();
        same::<speed_controller::SpeedControllerFmu, microrobot_models::speed_controller::SpeedControllerParams>();
        same::<
            position_controller::PositionControllerFmu,
            microrobot_models::position_controller::PositionControllerParams,
        >();
        same::<trajectory::TrajectoryFmu, microrobot_models::trajectory::TrajectoryParams>();
        same::<one_dof::OneDofFmu, microrobot_models::one_dof::OneDofParams>();
    }
}
