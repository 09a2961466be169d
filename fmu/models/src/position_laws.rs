//! The position controller's entry points: each runs the law that `params.law` selects, the
//! paper's eq (11) (`position_controller`, which also holds the controller's types) or the
//! phase-locked law beyond the paper (`phase_control`). Both laws sit below this module, so
//! neither needs the other.

use crate::phase_control;
use crate::position_controller::{
    MotorAngles, PositionController, PositionControllerInputs, PositionControllerJets, PositionControllerModes,
    PositionControllerOutputs, LAW_PHASE,
};

impl PositionController {
    /// Speed references from the held inputs and the current integral. No state change.
    pub fn output(&self, inputs: &PositionControllerInputs) -> PositionControllerOutputs {
        self.output_with_angles(inputs, &Default::default())
    }

    /// `output` with the eccentrics' angles, which only the phase law uses.
    pub fn output_with_angles(
        &self,
        inputs: &PositionControllerInputs,
        angles: &MotorAngles,
    ) -> PositionControllerOutputs {
        self.output_in_modes(inputs, angles, None)
    }

    /// `output_with_angles` in the modes Model Exchange holds between events (None: decided
    /// from the inputs, as Co-Simulation does).
    pub fn output_in_modes(
        &self,
        inputs: &PositionControllerInputs,
        angles: &MotorAngles,
        modes: Option<&PositionControllerModes>,
    ) -> PositionControllerOutputs {
        if self.params.law == LAW_PHASE {
            phase_control::output(self, inputs, angles, modes)
        } else {
            self.eq11_output(inputs, modes)
        }
    }

    /// Advances the integrals over [t, t+h] with the inputs held (see each law's conditional
    /// integration). Under eq (11) with k_ix = 0 it does nothing.
    pub fn advance(&mut self, inputs: &PositionControllerInputs, h: f64) {
        self.advance_with_angles(inputs, &Default::default(), h)
    }

    /// `advance` with the eccentrics' angles, which only the phase law uses.
    pub fn advance_with_angles(&mut self, inputs: &PositionControllerInputs, angles: &MotorAngles, h: f64) {
        if self.params.law == LAW_PHASE {
            phase_control::advance(self, inputs, angles, h)
        } else {
            self.eq11_advance(inputs, h)
        }
    }

    /// `advance_with_angles` with the inputs polynomials in time over the step (their jets at
    /// its start): the integrals gain the exact integrals of the error polynomials.
    pub fn advance_polynomial(&mut self, inputs: &PositionControllerJets, angles: &MotorAngles, h: f64) {
        if self.params.law == LAW_PHASE {
            phase_control::advance_polynomial(self, inputs, angles, h)
        } else {
            self.eq11_advance_polynomial(inputs, h)
        }
    }
}
