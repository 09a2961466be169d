//! Input interpolation (issue 13): which connections pass output derivatives to inputs, and the
//! step that passes them. See [`Node::set_interpolated_inputs`] for the scheme.

use super::*;

/// How many connections pass one derivative order, and why it is below the order asked for
/// (`None` where it is that order).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OrderUse {
    pub order: u32,
    pub connections: usize,
    pub why: Option<String>,
}

impl OrderUse {
    /// `input interpolation: 2 on 10 connections, 0 on 4 (FMI 3.0 has no input derivatives)`,
    /// or `inputs held` where every connection holds its input and none was asked to do more.
    pub fn describe(uses: &[OrderUse]) -> String {
        if uses.iter().all(|u| u.order == 0 && u.why.is_none()) {
            return "inputs held".to_string();
        }
        let parts: Vec<String> = uses
            .iter()
            .enumerate()
            .map(|(i, u)| {
                let noun = match (i, u.connections) {
                    (0, 1) => " connection",
                    (0, _) => " connections",
                    _ => "",
                };
                let why = u.why.as_ref().map(|w| format!(" ({w})")).unwrap_or_default();
                format!("{} on {}{noun}{why}", u.order, u.connections)
            })
            .collect();
        format!("input interpolation: {}", parts.join(", "))
    }
}

/// A node's part of input interpolation. Per connected input, the derivative order the master
/// passes (0: the input is held) and whether its source runs before this node in the
/// Gauss-Seidel order; the staging of fmi2SetRealInputDerivatives (orders 1..k of each
/// interpolated input, in input order); and the output derivatives the node's consumers need,
/// fetched with one fmi2GetRealOutputDerivatives after each step into `System::derivatives`
/// (`2 slot + order - 1`).
#[derive(Default)]
pub(super) struct Interpolation {
    pub(super) in_order: Vec<u8>,
    pub(super) in_upstream: Vec<bool>,
    pub(super) in_der: Derivatives,
    /// The interpolated inputs' value references, and their values and derivatives at the
    /// step's end (see `Node::set_end_of_step_inputs`).
    pub(super) end_vrs: Vec<u32>,
    pub(super) end_buf: Vec<f64>,
    pub(super) end_der_buf: Vec<f64>,
    pub(super) out_der: Derivatives,
    pub(super) out_der_dst: Vec<usize>,
}

/// The arguments of one fmi2SetRealInputDerivatives or fmi2GetRealOutputDerivatives: value
/// references, derivative orders and the values.
#[derive(Default)]
pub(super) struct Derivatives {
    pub(super) vrs: Vec<u32>,
    pub(super) orders: Vec<i32>,
    pub(super) values: Vec<f64>,
}

impl Node {
    /// The inputs of a step of size `h` with their derivatives: fmi2SetReal, then one
    /// fmi2SetRealInputDerivatives. The FMU evaluates input u over the step as
    /// u(t + s) = u + u' s + u'' s^2 / 2, all taken at the step's start t. A source that runs
    /// before this node (`shift`, Gauss-Seidel) has already stepped: its value and derivatives
    /// are those at t + h, so the polynomial through them is re-expanded about t (exact for a
    /// polynomial of the order passed): u(t) = u1 - h u1' + h^2 u1''/2, u'(t) = u1' - h u1''.
    /// Any other source is still at t and its Taylor polynomial extrapolates over the step.
    #[inline(always)]
    fn set_interpolated_inputs(&mut self, values: &[f64], ders: &[f64], h: f64, shift: bool) -> Result<(), FmuError> {
        if self.interp.in_der.vrs.is_empty() {
            return self.set_inputs(values);
        }
        let it = &mut self.interp;
        let mut d = 0;
        for j in 0..self.in_vrs.len() {
            let src = self.in_src[j];
            let (u, k) = (values[src], it.in_order[j]);
            if k == 0 {
                self.in_buf[j] = u;
                continue;
            }
            let d1 = ders[2 * src];
            let d2 = if k >= 2 { ders[2 * src + 1] } else { 0.0 };
            let (u0, d1_0) =
                if shift && it.in_upstream[j] { (u - h * (d1 - 0.5 * h * d2), d1 - h * d2) } else { (u, d1) };
            self.in_buf[j] = u0;
            it.in_der.values[d] = d1_0;
            d += 1;
            if k >= 2 {
                it.in_der.values[d] = d2;
                d += 1;
            }
        }
        self.instance.set_real(&self.in_vrs, &self.in_buf)?;
        self.instance.set_input_derivatives(&it.in_der.vrs, &it.in_der.orders, &it.in_der.values)
    }

    /// After the step, the interpolated inputs are set again to their polynomial's value and
    /// derivatives at its end, u(t + h) = u + u' h + u'' h^2/2, u'(t + h) = u' + u'' h: an FMU
    /// computes its outputs after fmi2DoStep from the inputs it holds, so without this a
    /// direct-feedthrough output (a controller's) would be that of the inputs at the step's start,
    /// and output derivatives would miss the inputs' rates. For a source that ran before (Gauss-
    /// Seidel) this is its own value at t + h; for any other, the extrapolation, replaced by the
    /// source's value at the next step.
    #[inline(always)]
    fn set_end_of_step_inputs(&mut self, h: f64) -> Result<(), FmuError> {
        let it = &mut self.interp;
        if it.end_vrs.is_empty() {
            return Ok(());
        }
        let (mut d, mut p) = (0, 0);
        for (j, &k) in it.in_order.iter().enumerate() {
            if k == 0 {
                continue;
            }
            let d1 = it.in_der.values[d];
            let d2 = if k >= 2 { it.in_der.values[d + 1] } else { 0.0 };
            it.end_buf[p] = self.in_buf[j] + h * (d1 + 0.5 * h * d2);
            it.end_der_buf[d] = d1 + h * d2;
            if k >= 2 {
                it.end_der_buf[d + 1] = d2;
            }
            p += 1;
            d += k as usize;
        }
        self.instance.set_real(&it.end_vrs, &it.end_buf)?;
        self.instance.set_input_derivatives(&it.in_der.vrs, &it.in_der.orders, &it.end_der_buf)
    }

    /// `get_outputs`, then one fmi2GetRealOutputDerivatives with the derivatives its consumers
    /// interpolate.
    #[inline(always)]
    pub(super) fn get_outputs_and_derivatives(&mut self, values: &mut [f64], ders: &mut [f64]) -> Result<(), FmuError> {
        self.get_outputs(values)?;
        let it = &mut self.interp;
        if it.out_der.vrs.is_empty() {
            return Ok(());
        }
        self.instance.get_output_derivatives(&it.out_der.vrs, &it.out_der.orders, &mut it.out_der.values)?;
        for (&dst, &v) in it.out_der_dst.iter().zip(&it.out_der.values) {
            ders[dst] = v;
        }
        Ok(())
    }
}

impl System {
    /// `step` with input interpolation: as `step`, plus each interpolated input's derivatives
    /// (see `Node::set_interpolated_inputs`) and the output derivatives after each fmi2DoStep.
    pub(super) fn step_interpolated(&mut self, h: f64) -> Result<(), FmuError> {
        let t = self.time;
        let (values, ders) = (&mut self.values, &mut self.derivatives);
        match self.method {
            Method::GaussSeidel | Method::ModelExchange => {
                for &i in &self.order {
                    let node = &mut self.nodes[i];
                    node.set_interpolated_inputs(values, ders, h, true)?;
                    node.instance.do_step(t, h)?;
                    node.set_end_of_step_inputs(h)?;
                    node.get_outputs_and_derivatives(values, ders)?;
                }
            }
            Method::Jacobi => {
                for &i in &self.order {
                    self.nodes[i].set_interpolated_inputs(values, ders, h, false)?;
                }
                for &i in &self.order {
                    self.nodes[i].instance.do_step(t, h)?;
                }
                for &i in &self.order {
                    self.nodes[i].set_end_of_step_inputs(h)?;
                    self.nodes[i].get_outputs_and_derivatives(values, ders)?;
                }
            }
        }
        self.steps += 1;
        self.time = t + h;
        Ok(())
    }

    /// The derivative order the master passes from connected outputs to inputs.
    pub fn interpolation(&self) -> u32 {
        self.interpolation
    }

    /// Input interpolation of order `order` (0: every input held, as without it; at most
    /// [`MAX_INTERPOLATION`]). Per connection, the order passed is the smallest of `order` and
    /// the source FMU's maxOutputDerivativeOrder, and 0 where the target FMU cannot interpolate
    /// inputs (canInterpolateInputs = false). Only before [`initialize`](Self::initialize).
    pub fn set_interpolation(&mut self, order: u32) -> Result<(), Error> {
        if self.initialized {
            return config("input interpolation must be chosen before initialization");
        }
        if order > MAX_INTERPOLATION {
            return config(format!("interpolation order {order}: the master passes orders 0 to {MAX_INTERPOLATION}"));
        }
        let position: Vec<usize> = {
            let mut p = vec![0; self.nodes.len()];
            self.order.iter().enumerate().for_each(|(k, &i)| p[i] = k);
            p
        };
        let max_out: Vec<u32> = self.nodes.iter().map(|n| n.instance.library.max_output_derivative_order()).collect();
        // Per connected output slot, the highest order any consumer wants.
        let mut wanted = vec![0u8; self.values.len()];
        for (i, node) in self.nodes.iter_mut().enumerate() {
            let interpolates = node.instance.library.can_interpolate_inputs();
            let mut it = Interpolation::default();
            for (&src, &from) in node.in_src.iter().zip(&node.in_src_node) {
                let k = if interpolates { order.min(max_out[from]).min(MAX_INTERPOLATION) as u8 } else { 0 };
                it.in_order.push(k);
                it.in_upstream.push(position[from] < position[i]);
                let vr = node.in_vrs[it.in_order.len() - 1];
                for o in 1..=k {
                    it.in_der.vrs.push(vr);
                    it.in_der.orders.push(o as i32);
                }
                if k > 0 {
                    it.end_vrs.push(vr);
                }
                wanted[src] = wanted[src].max(k);
            }
            it.in_der.values = vec![0.0; it.in_der.vrs.len()];
            it.end_der_buf = vec![0.0; it.in_der.vrs.len()];
            it.end_buf = vec![0.0; it.end_vrs.len()];
            node.interp = it;
        }
        for node in &mut self.nodes {
            let it = &mut node.interp;
            for (k, &vr) in node.out_vrs.iter().enumerate() {
                let slot = node.out_start + k;
                for o in 1..=wanted[slot] {
                    it.out_der.vrs.push(vr);
                    it.out_der.orders.push(o as i32);
                    it.out_der_dst.push(2 * slot + o as usize - 1);
                }
            }
            it.out_der.values = vec![0.0; it.out_der.vrs.len()];
        }
        self.interpolation = order;
        Ok(())
    }

    /// The derivative order each connection actually passes, grouped: per (order, reason) the
    /// number of connections, lowest order first. The reason says why an order is below the
    /// one asked for ([`interpolation`](Self::interpolation)): the input's FMU cannot take
    /// derivatives (FMI 3.0 co-simulation has none; an FMI 2.0 FMU may lack
    /// canInterpolateInputs), or the output's FMU gives fewer (maxOutputDerivativeOrder).
    pub fn interpolation_use(&self) -> Vec<OrderUse> {
        let mut groups: Vec<OrderUse> = Vec::new();
        for node in &self.nodes {
            let library = &node.instance.library;
            for (j, &from) in node.in_src_node.iter().enumerate() {
                let order = node.interp.in_order.get(j).map_or(0, |&k| k as u32);
                let why = (order < self.interpolation).then(|| {
                    if library.package.version == FmiVersion::V3 {
                        "FMI 3.0 has no input derivatives".to_string()
                    } else if !library.can_interpolate_inputs() {
                        "the input's FMU cannot interpolate inputs".to_string()
                    } else {
                        let source = &self.nodes[from].instance.library;
                        match source.package.version {
                            FmiVersion::V3 => "the master reads no output derivatives from FMI 3.0".to_string(),
                            FmiVersion::V2 => format!(
                                "the output's FMU gives derivatives up to order {}",
                                source.max_output_derivative_order()
                            ),
                        }
                    }
                });
                match groups.iter_mut().find(|g| g.order == order && g.why == why) {
                    Some(g) => g.connections += 1,
                    None => groups.push(OrderUse { order, connections: 1, why }),
                }
            }
        }
        groups.sort_by(|a, b| (a.order, &a.why).cmp(&(b.order, &b.why)));
        groups
    }

    /// The connections that pass derivatives, as `Source.output -> Target.input (order k)`.
    pub fn interpolated_connections(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (i, node) in self.nodes.iter().enumerate() {
            for (j, &k) in node.interp.in_order.iter().enumerate() {
                if k == 0 {
                    continue;
                }
                let (src, from) = (node.in_src[j], node.in_src_node[j]);
                let out_name = self
                    .signals
                    .iter()
                    .find(|(_, s)| s.slot == Some(src))
                    .map(|(n, _)| n.clone())
                    .unwrap_or_else(|| format!("{}.?", self.names[from]));
                let vr = node.in_vrs[j];
                let package = &node.instance.library.package;
                let input = package
                    .description
                    .model_variables
                    .variables
                    .iter()
                    .find(|v| v.value_reference == vr && v.causality() == fmi_model_description::Causality::Input);
                let input = input.map(|v| v.name.as_str()).unwrap_or("?");
                out.push(format!("{out_name} -> {}.{input} (order {k})", self.names[i]));
            }
        }
        out.sort();
        out
    }
}
