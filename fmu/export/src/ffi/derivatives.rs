//! fmi2GetRealOutputDerivatives and fmi2SetRealInputDerivatives (FMI 2.0 section 4.2.1) over the
//! model's `output_derivative` and `set_input_derivative`, and fmi2GetDirectionalDerivative over
//! its `output_partial`. A model that declares no derivative
//! order (`FmuModel::MAX_OUTPUT_DERIVATIVE_ORDER` = 0, `MAX_INPUT_DERIVATIVE_ORDER` = 0, so
//! maxOutputDerivativeOrder = 0 and canInterpolateInputs = false in its modelDescription.xml)
//! refuses them as not supported, with the same message as before they existed.
//!
//! A refused call (a value reference that is not a Real output or input, an order outside
//! 1..=max, a NULL array, a derivative the model does not give) writes nothing and changes nothing.

use super::instance::{slice, slice_mut, with_allowed, with_instance, Instance};
use super::lifecycle::unsupported;
use super::states::{call, Api, Call};
use super::types::{fmi2Component, fmi2Integer, fmi2Real, fmi2Status, fmi2ValueReference, OK};
use crate::{Causality, FmuModel, VarType, VariableDecl, Variables};

const SET: &str = "fmi2SetRealInputDerivatives";

/// The declaration behind `vr` if it is a Real of causality `causality`, else why not.
fn real_of<M: FmuModel>(call: &str, vr: u32, causality: Causality) -> Result<&'static VariableDecl, String> {
    match M::Vars::declaration(vr) {
        Some(d) if d.var_type == VarType::Real && d.causality == causality => Ok(d),
        Some(d) => {
            let real = Api::of(call).type_name(VarType::Real);
            Err(format!("{call}: value reference {vr} ({}) is not a {real} {causality:?}", d.name))
        }
        None => Err(format!("{call}: unknown value reference {vr}")),
    }
}

/// `order` as the standard's 1..=max, else why not.
fn order_in(call: &str, d: &VariableDecl, order: fmi2Integer, max: u32, flag: &str) -> Result<u32, String> {
    match u32::try_from(order) {
        Ok(k) if (1..=max).contains(&k) => Ok(k),
        _ => Err(format!("{call}: order {order} for {}: this FMU takes orders 1 to {max} ({flag} = {max})", d.name)),
    }
}

impl<M: FmuModel> Instance<M> {
    /// Refuses derivatives at a point with a NaN or infinite input (they would be NaN; in the
    /// Error state, which a NaN input at fmi2DoStep leads to, the inputs may still be so).
    fn require_finite_inputs(&self, call: &str) -> Result<(), fmi2Status> {
        match self.live.model.vars().first_non_finite(Causality::Input) {
            Some(name) => Err(self.error(&format!("{call}: input {name} is NaN or infinite: no derivatives there"))),
            None => Ok(()),
        }
    }

    /// The derivatives asked for, in order, into `values`, or the message of the first one
    /// refused (then `values` is untouched): every request checked, then answered by one
    /// `output_derivatives` call of the model. Up to `ON_STACK` requests allocate nothing.
    fn output_derivatives(
        &self,
        call: &str,
        vrs: &[u32],
        orders: &[fmi2Integer],
        values: &mut [f64],
    ) -> Result<(), String> {
        let max = M::MAX_OUTPUT_DERIVATIVE_ORDER;
        let n = vrs.len();
        let (mut ks_stack, mut answers_stack) = ([0u32; ON_STACK], [None; ON_STACK]);
        let (mut ks_heap, mut answers_heap);
        let (ks, answers) = if n <= ON_STACK {
            (&mut ks_stack[..n], &mut answers_stack[..n])
        } else {
            (ks_heap, answers_heap) = (vec![0; n], vec![None; n]);
            (&mut ks_heap[..], &mut answers_heap[..])
        };
        for ((k, &vr), &order) in ks.iter_mut().zip(vrs).zip(orders) {
            let d = real_of::<M>(call, vr, Causality::Output)?;
            *k = order_in(call, d, order, max, "maxOutputDerivativeOrder")?;
        }
        self.live.model.output_derivatives(vrs, ks, answers);
        for ((answer, &vr), &k) in answers.iter().zip(vrs).zip(ks.iter()) {
            let name = || real_of::<M>(call, vr, Causality::Output).map_or("?", |d| d.name);
            match answer {
                Some(x) if x.is_finite() => {}
                Some(x) => return Err(format!("{call}: derivative of order {k} of {} is {x}", name())),
                None => {
                    return Err(format!(
                    "{call}: {} has no derivative of order {k} (it is not smooth in time; see the FMU's documentation)",
                    name()
                ))
                }
            }
        }
        for (v, answer) in values.iter_mut().zip(answers.iter()) {
            *v = answer.unwrap_or(f64::NAN);
        }
        Ok(())
    }
}

/// Requests per derivative call handled without a heap allocation.
const ON_STACK: usize = 32;

/// fmi2GetRealOutputDerivatives and fmi3GetOutputDerivatives.
pub unsafe fn get_output_derivatives_in<M: FmuModel>(
    call: Call,
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    let name = call.name;
    if M::MAX_OUTPUT_DERIVATIVE_ORDER == 0 {
        return unsafe { unsupported::<M>(c, name, "maxOutputDerivativeOrder=0") };
    }
    with_allowed::<M>(c, call, |inst| {
        let (Some(vrs), Some(orders), Some(values)) =
            (unsafe { slice(vr, n) }, unsafe { slice(order, n) }, unsafe { slice_mut(value, n) })
        else {
            return inst.error(&format!("{name}: vr, order or value is NULL with nvr = {n}"));
        };
        // Derivatives belong to the outputs as they are now: inputs set since the step count.
        if let Err(s) = inst.refresh_outputs(name).and_then(|_| inst.require_finite_inputs(name)) {
            return s;
        }
        match inst.output_derivatives(name, vrs, orders, values) {
            Ok(()) => OK,
            Err(e) => inst.error(&e),
        }
    })
}

pub unsafe fn set_real_input_derivatives<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    if M::MAX_INPUT_DERIVATIVE_ORDER == 0 {
        return unsafe { unsupported::<M>(c, SET, "canInterpolateInputs=false") };
    }
    with_instance::<M>(c, SET, |inst| {
        if let Err(s) = inst.require(SET, call::fmi2SetRealInputDerivatives.allowed) {
            return s;
        }
        let (Some(vrs), Some(orders), Some(values)) =
            (unsafe { slice(vr, n) }, unsafe { slice(order, n) }, unsafe { slice(value, n) })
        else {
            return inst.error(&format!("{SET}: vr, order or value is NULL with nvr = {n}"));
        };
        // Everything is checked before the model sees any of it (up to ON_STACK without allocating).
        let mut stack = [(0u32, 0u32, 0.0f64); ON_STACK];
        let mut heap;
        let checked: &mut [(u32, u32, f64)] = if n <= ON_STACK {
            &mut stack[..n]
        } else {
            heap = vec![(0, 0, 0.0); n];
            &mut heap
        };
        for (((&vr, &order), &v), slot) in vrs.iter().zip(orders).zip(values).zip(checked.iter_mut()) {
            let k = real_of::<M>(SET, vr, Causality::Input).and_then(|d| {
                let k = order_in(SET, d, order, M::MAX_INPUT_DERIVATIVE_ORDER, "the input derivative order")?;
                if v.is_finite() {
                    Ok(k)
                } else {
                    Err(format!("{SET}: derivative of order {k} of {} is {v}", d.name))
                }
            });
            match k {
                Ok(k) => *slot = (vr, k, v),
                Err(e) => return inst.error(&e),
            }
        }
        inst.live.model.set_input_derivatives(checked);
        OK
    })
}

impl<M: FmuModel> Instance<M> {
    /// Why the call's unknowns and knowns are not Real outputs and Real inputs, if they are not.
    fn check_directional(&self, call: &str, unknowns: &[u32], knowns: &[u32]) -> Result<(), String> {
        for &vr in knowns {
            real_of::<M>(call, vr, Causality::Input).map_err(|e| {
                format!("{e}: the knowns are this FMU's Real inputs (its outputs depend on no other variable)")
            })?;
        }
        for &vr in unknowns {
            real_of::<M>(call, vr, Causality::Output)?;
        }
        Ok(())
    }

    /// dz = (d unknowns / d knowns) dv (checked by `check_directional`), or the message of the
    /// first partial not given.
    fn directional_derivative(
        &self,
        call: &str,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
    ) -> Result<Vec<f64>, String> {
        let name = |vr: u32| M::Vars::declaration(vr).map_or("?", |d| d.name);
        let mut out = Vec::with_capacity(unknowns.len());
        for &z in unknowns {
            let mut sum = 0.0;
            for (&v, &dv) in knowns.iter().zip(seed) {
                match self.live.model.output_partial(z, v) {
                    Some(p) if p.is_finite() => sum += p * dv,
                    Some(p) => return Err(format!("{call}: d {}/d {} is {p}", name(z), name(v))),
                    None => {
                        return Err(format!(
                            "{call}: d {}/d {} is not defined here (see the FMU's documentation)",
                            name(z),
                            name(v)
                        ))
                    }
                }
            }
            out.push(sum);
        }
        Ok(out)
    }
}

/// fmi2GetDirectionalDerivative (FMI 2.0 section 2.1.9) and fmi3GetDirectionalDerivative (seed =
/// dvKnown, sensitivity = dvUnknown) for co-simulation: the unknowns are Real outputs, the
/// knowns Real inputs, and dz = J dv with J the model's `output_partial`s (zero where the
/// ModelStructure declares no dependency).
#[allow(clippy::too_many_arguments)] // the standard's signature and the call
pub unsafe fn get_directional_derivative_in<M: FmuModel>(
    call: Call,
    c: fmi2Component,
    unknown: *const fmi2ValueReference,
    n_unknown: usize,
    known: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    let name = call.name;
    with_allowed::<M>(c, call, |inst| {
        let (Some(z), Some(v), Some(dv), Some(dz)) = (
            unsafe { slice(unknown, n_unknown) },
            unsafe { slice(known, n_known) },
            unsafe { slice(dv_known, n_known) },
            unsafe { slice_mut(dv_unknown, n_unknown) },
        ) else {
            return inst.error(&format!("{name}: an array is NULL with nUnknown = {n_unknown}, nKnown = {n_known}"));
        };
        if let Some(x) = dv.iter().find(|x| !x.is_finite()) {
            return inst.error(&format!("{name}: the seed holds {x}"));
        }
        // Checked before the outputs are brought up to date: a refused call changes nothing.
        if let Err(e) = inst.check_directional(name, z, v) {
            return inst.error(&e);
        }
        // The partials belong to the point as it is now: inputs set since the step count.
        if let Err(s) = inst.refresh_outputs(name).and_then(|_| inst.require_finite_inputs(name)) {
            return s;
        }
        match inst.directional_derivative(name, z, v, dv) {
            Ok(d) => {
                dz.copy_from_slice(&d);
                OK
            }
            Err(e) => inst.error(&e),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::super::instance::{register, unregister, Snapshot};
    use super::super::logging::Logger;
    use super::super::states::{Interface, Machine};
    use super::super::types::ERROR;
    use super::*;
    use crate::{DefaultExperiment, InstanceContext, Messages, ModelInfo};
    use serde::{Deserialize, Serialize};
    use std::collections::HashSet;

    crate::fmu_variables! {
        /// A ramp y = u + t with input derivatives.
        pub struct RampVars {
            parameter slope: f64 = 2.0, "1", "dy/dt";
            input u: f64 = 0.0, "1", "Input";
            output y: f64 = 0.0, "1", "slope t + u", depends(u);
            output jump: f64 = 0.0, "1", "An output without derivatives", depends();
        }
    }

    #[derive(Clone, Serialize, Deserialize)]
    struct Ramp {
        vars: RampVars,
        time: f64,
        du: [f64; 2],
    }

    impl FmuModel for Ramp {
        fn info() -> ModelInfo {
            ModelInfo {
                model_identifier: "Ramp",
                description: "test",
                default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.1 },
                documentation_html: "",
            }
        }
        fn new(_: &InstanceContext) -> Self {
            Ramp { vars: RampVars::default(), time: 0.0, du: [0.0; 2] }
        }
        crate::vars_in_field!(vars: RampVars);
        fn initialize(&mut self, t: f64, _: &mut Messages) -> Result<(), String> {
            self.time = t;
            Ok(())
        }
        fn calculate_outputs(&mut self) {
            self.vars.y = self.vars.slope * self.time + self.vars.u;
        }
        fn do_step(&mut self, t: f64, h: f64, _: &mut Messages) -> Result<(), String> {
            self.time = t + h;
            self.calculate_outputs();
            Ok(())
        }
        const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 2;
        fn output_derivative(&self, vr: u32, order: u32) -> Option<f64> {
            match (vr, order) {
                (RampVars::y, 1) => Some(self.vars.slope + self.du[0]),
                (RampVars::y, 2) => Some(self.du[1]),
                _ => None,
            }
        }
        const MAX_INPUT_DERIVATIVE_ORDER: u32 = 2;
        fn set_input_derivative(&mut self, vr: u32, order: u32, value: f64) {
            assert_eq!(vr, RampVars::u);
            self.du[order as usize - 1] = value;
        }
        fn output_partial(&self, unknown: u32, known: u32) -> Option<f64> {
            // y = slope t + u; `jump` depends on nothing (the default's 0).
            match (unknown, known) {
                (RampVars::y, RampVars::u) => Some(1.0),
                _ => RampVars::declaration(unknown).filter(|d| d.depends_on.is_empty()).map(|_| 0.0),
            }
        }
    }

    /// A test instance behind its handle, freed on drop.
    struct Registered(fmi2Component);

    impl std::ops::Deref for Registered {
        type Target = Instance<Ramp>;
        fn deref(&self) -> &Instance<Ramp> {
            unsafe { super::super::instance::instance::<Ramp>(self.0) }.unwrap()
        }
    }

    impl std::ops::DerefMut for Registered {
        fn deref_mut(&mut self) -> &mut Instance<Ramp> {
            unsafe { super::super::instance::instance::<Ramp>(self.0) }.unwrap()
        }
    }

    impl Drop for Registered {
        fn drop(&mut self) {
            drop(unsafe { unregister::<Ramp>(self.0) }.expect("a live test instance"));
        }
    }

    fn instance(machine: Machine) -> Registered {
        let mut live = Snapshot::start(Ramp::new(&InstanceContext::default()));
        live.machine = machine;
        live.outputs_stale = true;
        let inst = Box::new(Instance {
            api: Api::Fmi2,
            interface: Interface::CoSimulation,
            // No callback: messages are dropped, statuses are what is checked.
            logger: Logger { name: c"t".into(), callback: None, environment: std::ptr::null_mut(), enabled: [true; 5] },
            context: InstanceContext::default(),
            live,
            strings: Vec::new(),
            states: HashSet::new(),
            feedthrough_inputs: vec![RampVars::u],
            state_refs: Vec::new(),
        });
        Registered(register(inst))
    }

    fn get(inst: &mut Registered, vrs: &[u32], orders: &[i32]) -> (fmi2Status, Vec<f64>) {
        let mut v = vec![f64::NAN; vrs.len()];
        let c = inst.0;
        let row = call::fmi2GetRealOutputDerivatives;
        let s = unsafe {
            get_output_derivatives_in::<Ramp>(row, c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), v.as_mut_ptr())
        };
        (s, v)
    }

    fn set(inst: &mut Registered, vrs: &[u32], orders: &[i32], values: &[f64]) -> fmi2Status {
        let c = inst.0;
        unsafe { set_real_input_derivatives::<Ramp>(c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), values.as_ptr()) }
    }

    #[test]
    fn output_derivatives_come_from_the_model_and_refusals_write_nothing() {
        let mut inst = instance(Machine::StepComplete);
        assert_eq!(get(&mut inst, &[RampVars::y, RampVars::y], &[1, 2]), (OK, vec![2.0, 0.0]));
        for (vrs, orders) in [
            (&[RampVars::y, RampVars::jump][..], &[1, 1][..]), // an output without derivatives
            (&[RampVars::y], &[3]),                            // above the declared order
            (&[RampVars::y], &[0]),
            (&[RampVars::y], &[-1]),
            (&[RampVars::u], &[1]), // an input
            (&[99], &[1]),
        ] {
            let (s, v) = get(&mut inst, vrs, orders);
            assert_eq!(s, ERROR, "{vrs:?} {orders:?}");
            assert!(v.iter().all(|x| x.is_nan()), "a refused call wrote {v:?}");
        }
        let c = inst.0;
        let row = call::fmi2GetRealOutputDerivatives;
        let s = unsafe {
            get_output_derivatives_in::<Ramp>(row, c, std::ptr::null(), 1, std::ptr::null(), std::ptr::null_mut())
        };
        assert_eq!(s, ERROR);
        // Not in Instantiated or Initialization Mode (the table's row).
        for m in [Machine::Instantiated, Machine::InitializationMode] {
            assert_eq!(get(&mut instance(m), &[RampVars::y], &[1]).0, ERROR, "{m:?}");
        }
    }

    #[test]
    fn input_derivatives_reach_the_model_all_or_nothing() {
        let mut inst = instance(Machine::StepComplete);
        assert_eq!(set(&mut inst, &[RampVars::u, RampVars::u], &[1, 2], &[0.5, -3.0]), OK);
        assert_eq!(inst.live.model.du, [0.5, -3.0]);
        assert_eq!(get(&mut inst, &[RampVars::y, RampVars::y], &[1, 2]), (OK, vec![2.5, -3.0]));
        // One bad entry refuses the call before the model sees any of it.
        for (vrs, orders, values) in [
            (&[RampVars::u, RampVars::y][..], &[1, 1][..], &[7.0, 7.0][..]), // an output
            (&[RampVars::u, RampVars::u], &[1, 3], &[7.0, 7.0]),             // order 3 > 2
            (&[RampVars::u, RampVars::slope], &[1, 1], &[7.0, 7.0]),         // a parameter
            (&[RampVars::u, RampVars::u], &[1, 2], &[7.0, f64::NAN]),
        ] {
            assert_eq!(set(&mut inst, vrs, orders, values), ERROR, "{vrs:?} {orders:?} {values:?}");
            assert_eq!(inst.live.model.du, [0.5, -3.0]);
        }
        // Settable where inputs are: Initialization Mode yes, Terminated no.
        assert_eq!(set(&mut instance(Machine::InitializationMode), &[RampVars::u], &[1], &[1.0]), OK);
        assert_eq!(set(&mut instance(Machine::Terminated), &[RampVars::u], &[1], &[1.0]), ERROR);
    }

    fn directional(inst: &mut Registered, z: &[u32], v: &[u32], dv: &[f64]) -> (fmi2Status, Vec<f64>) {
        let mut dz = vec![f64::NAN; z.len()];
        let c = inst.0;
        let row = call::fmi2GetDirectionalDerivative;
        let s = unsafe {
            get_directional_derivative_in::<Ramp>(
                row,
                c,
                z.as_ptr(),
                z.len(),
                v.as_ptr(),
                v.len(),
                dv.as_ptr(),
                dz.as_mut_ptr(),
            )
        };
        (s, dz)
    }

    #[test]
    fn directional_derivatives_are_the_partials_times_the_seed() {
        let mut inst = instance(Machine::StepComplete);
        let (y, jump, u) = (RampVars::y, RampVars::jump, RampVars::u);
        assert_eq!(directional(&mut inst, &[y, jump], &[u], &[2.5]), (OK, vec![2.5, 0.0]));
        assert_eq!(directional(&mut inst, &[y, y], &[u, u], &[1.0, -0.25]), (OK, vec![0.75, 0.75]));
        assert_eq!(directional(&mut inst, &[], &[u], &[1.0]), (OK, vec![]));
        // Initialization Mode and the other readable states answer; Instantiated does not.
        assert_eq!(directional(&mut instance(Machine::InitializationMode), &[y], &[u], &[1.0]).0, OK);
        assert_eq!(directional(&mut instance(Machine::Instantiated), &[y], &[u], &[1.0]).0, ERROR);
        for (z, v, dv) in [
            (&[u][..], &[u][..], &[1.0][..]),   // an input as the unknown
            (&[y], &[RampVars::slope], &[1.0]), // a parameter as the known
            (&[y], &[y], &[1.0]),               // an output as the known
            (&[y], &[u], &[f64::INFINITY]),     // a seed that is not finite
            (&[99], &[u], &[1.0]),
        ] {
            let (s, dz) = directional(&mut inst, z, v, dv);
            assert_eq!(s, ERROR, "{z:?} {v:?} {dv:?}");
            assert!(dz.iter().all(|x| x.is_nan()), "a refused call wrote {dz:?}");
        }
        let c = inst.0;
        let row = call::fmi2GetDirectionalDerivative;
        let s = unsafe {
            get_directional_derivative_in::<Ramp>(
                row,
                c,
                &y,
                1,
                std::ptr::null(),
                1,
                std::ptr::null(),
                std::ptr::null_mut(),
            )
        };
        assert_eq!(s, ERROR);
    }

    /// The ramp's variables without any of the optional methods.
    #[derive(Clone, Serialize, Deserialize)]
    struct Bare(RampVars);

    impl FmuModel for Bare {
        fn info() -> ModelInfo {
            Ramp::info()
        }
        fn new(_: &InstanceContext) -> Self {
            Bare(RampVars::default())
        }
        crate::vars_in_field!(0: RampVars);
        fn initialize(&mut self, _: f64, _: &mut Messages) -> Result<(), String> {
            Ok(())
        }
        fn calculate_outputs(&mut self) {}
        fn do_step(&mut self, _: f64, _: f64, _: &mut Messages) -> Result<(), String> {
            Ok(())
        }
    }

    #[test]
    fn the_default_partials_are_the_declared_dependencies() {
        // Zero where the ModelStructure says there is no dependency, not given where there is one.
        let bare = Bare::new(&InstanceContext::default());
        assert_eq!(bare.output_partial(RampVars::jump, RampVars::u), Some(0.0));
        assert_eq!(bare.output_partial(RampVars::y, RampVars::u), None);
        assert_eq!(bare.output_partial(99, RampVars::u), None);
    }

    #[test]
    fn the_flags_of_the_model_description_are_the_models_orders() {
        let md = crate::model_description::<Ramp>();
        let cs = md.co_simulation.unwrap();
        assert_eq!((cs.max_output_derivative_order, cs.can_interpolate_inputs), (Some(2), Some(true)));
        assert_eq!(cs.provides_directional_derivative, Some(true));
    }
}
