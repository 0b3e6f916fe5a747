//! A compiled model as a value: names, units, ranges and defaults of its parameters and
//! states, and an [`Evaluator`] per parameter point that computes the derived quantities,
//! the right-hand side, the exact Jacobian, the observables and the stop status from one
//! register tape (no allocation per evaluation). The generated WGSL is cached per precision.

use super::check_range;
use super::compile::{
    Slots, G_DERIVED, G_EVENTS, G_INSTANCE, G_JACOBIAN, G_OBSERVABLES, G_RHS, G_RHS_JACOBIAN,
};
use super::definition::{Definition, EventDef, ExprDef, ParamDef, StateDef};
use crate::error::{Error, Result};
use crate::expr::wgsl::Float;
use crate::expr::{Specialised, Tape};
use std::sync::OnceLock;

/// Status code of a running integration.
pub const STATUS_RUNNING: u32 = 0;
/// Status code of a diverged one (non-finite state or a bounded state beyond the bound).
pub const STATUS_DIVERGED: u32 = 1;

/// A compiled model.
#[derive(Debug)]
pub struct Model {
    file: String,
    def: Definition,
    slots: Slots,
    tape: Tape,
    bounded: Vec<bool>,
    wgsl: [OnceLock<std::result::Result<String, String>>; 2],
}

impl Model {
    pub(super) fn new(
        file: &str,
        def: Definition,
        slots: Slots,
        tape: Tape,
        bounded: Vec<bool>,
    ) -> Model {
        Model {
            file: file.to_string(),
            def,
            slots,
            tape,
            bounded,
            wgsl: [OnceLock::new(), OnceLock::new()],
        }
    }

    /// The model's short name.
    pub fn name(&self) -> &str {
        &self.def.name
    }

    /// The file it was read from (`<bundled>/NAME.toml` for bundled models).
    pub fn file(&self) -> &str {
        &self.file
    }

    /// Everything the file declares, in file order.
    pub fn definition(&self) -> &Definition {
        &self.def
    }

    /// The compiled tape (groups `compile::G_*`).
    pub fn tape(&self) -> &Tape {
        &self.tape
    }

    /// The input slot layout of the tape.
    pub fn slots(&self) -> Slots {
        self.slots
    }

    /// Number of state variables.
    pub fn n_states(&self) -> usize {
        self.def.states.len()
    }

    /// Number of parameters.
    pub fn n_params(&self) -> usize {
        self.def.params.len()
    }

    /// The state variables.
    pub fn states(&self) -> &[StateDef] {
        &self.def.states
    }

    /// The parameters.
    pub fn params(&self) -> &[ParamDef] {
        &self.def.params
    }

    /// The derived quantities.
    pub fn derived(&self) -> &[ExprDef] {
        &self.def.derived
    }

    /// The observables.
    pub fn observables(&self) -> &[ExprDef] {
        &self.def.observables
    }

    /// The events (status codes 2, 3, ... in this order).
    pub fn events(&self) -> &[EventDef] {
        &self.def.events
    }

    /// Whether the model has a periodic forcing.
    pub fn is_forced(&self) -> bool {
        self.def.forcing.is_some()
    }

    /// Which states the divergence bound applies to.
    pub fn bounded(&self) -> &[bool] {
        &self.bounded
    }

    /// The divergence bound.
    pub fn divergence_bound(&self) -> f64 {
        self.def.divergence.bound
    }

    /// Whether value `v` of state `j` ends an integration as [`STATUS_DIVERGED`]: it is not
    /// finite, or the state is bounded and |v| exceeds the bound.
    #[inline]
    pub fn diverges(&self, j: usize, v: f64) -> bool {
        !v.is_finite() || (self.bounded[j] && v.abs() > self.def.divergence.bound)
    }

    /// The status name of `code` (`running`, `diverged`, or an event's name).
    pub fn status_name(&self, code: u32) -> &str {
        match code {
            STATUS_RUNNING => "running",
            STATUS_DIVERGED => "diverged",
            k => self
                .def
                .events
                .get(k as usize - 2)
                .map_or("unknown", |e| e.status.name.as_str()),
        }
    }

    /// Words for "the trajectory ..." sentences about status `code`: "diverged", or the
    /// event's `says` (e.g. "touched the rail").
    pub fn status_says(&self, code: u32) -> &str {
        match code {
            STATUS_DIVERGED => "diverged",
            k => self
                .def
                .events
                .get((k as usize).wrapping_sub(2))
                .map_or("stopped", |e| e.says.as_str()),
        }
    }

    /// The parameter whose Hopf point the stability analysis reports by default (the
    /// file's `[stability] hopf`), if any.
    pub fn hopf_param(&self) -> Option<&str> {
        self.def.hopf.as_ref().map(|h| h.name.as_str())
    }

    /// Index of the parameter `name`, or an error listing the valid names.
    pub fn param_index(&self, name: &str) -> Result<usize> {
        self.def
            .params
            .iter()
            .position(|p| p.name.name == name)
            .ok_or_else(|| Error::UnknownParam {
                name: name.to_string(),
                known: self
                    .def
                    .params
                    .iter()
                    .map(|p| p.name.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// Index of the observable `name`, or an error listing them.
    pub fn observable_index(&self, name: &str) -> Result<usize> {
        self.def
            .observables
            .iter()
            .position(|o| o.name.name == name)
            .ok_or_else(|| {
                let known: Vec<&str> = self
                    .def
                    .observables
                    .iter()
                    .map(|o| o.name.name.as_str())
                    .collect();
                Error::invalid(
                    "observable",
                    format!("unknown observable '{name}'; known: {}", known.join(", ")),
                )
            })
    }

    /// The default parameter values, in declaration order.
    pub fn defaults(&self) -> Vec<f64> {
        self.def.params.iter().map(|p| p.default).collect()
    }

    /// Checks that `values` has one value per parameter, each inside its range; errors name
    /// `params.NAME`.
    pub fn check(&self, values: &[f64]) -> Result<()> {
        if values.len() != self.n_params() {
            return Err(Error::invalid(
                "params",
                format!(
                    "model {} has {} parameters, got {} values",
                    self.name(),
                    self.n_params(),
                    values.len()
                ),
            ));
        }
        for (p, &v) in self.def.params.iter().zip(values) {
            check_range(&format!("params.{}", p.name.name), v, p.min, p.max)?;
        }
        Ok(())
    }

    /// Checks a state `x` of this model given in `field` (an initial state): one value per
    /// state, each within [-bound, bound]. The one check of every kind's and sweep's initial
    /// states; errors name `field` (the count: "N values, one per state of model M (its
    /// states)") or `field[k]` (the allowed range).
    pub fn check_state(&self, field: &str, x: &[f64], bound: f64) -> Result<()> {
        self.check_state_count(field, x.len())?;
        for (k, v) in x.iter().enumerate() {
            check_range(&format!("{field}[{k}]"), *v, -bound, bound)?;
        }
        Ok(())
    }

    /// Checks that `field` holds `len` values, one per state; the error of
    /// [`Model::check_state`].
    pub fn check_state_count(&self, field: &str, len: usize) -> Result<()> {
        if len == self.n_states() {
            return Ok(());
        }
        let names: Vec<&str> = self.states().iter().map(|s| s.name.name.as_str()).collect();
        Err(Error::OutOfRange {
            field: field.to_string(),
            value: format!("{len} values"),
            allowed: format!(
                "{} values, one per state of model {} ({})",
                self.n_states(),
                self.name(),
                names.join(", ")
            ),
        })
    }

    /// Checks that the initial state `field` of an analysis holds one value per state
    /// ([`Error::Invalid`] naming both counts; scene fields use [`Model::check_state_count`]).
    pub fn check_initial_len(&self, field: &str, x0: &[f64]) -> Result<()> {
        if x0.len() == self.n_states() {
            return Ok(());
        }
        Err(Error::invalid(
            field,
            format!(
                "model {} has {} states, got {} values",
                self.name(),
                self.n_states(),
                x0.len()
            ),
        ))
    }

    /// An evaluator at parameter point `values` (one per parameter; not range-checked:
    /// see [`Model::check`]). Runs the per-instance prelude once.
    ///
    /// # Panics
    /// If `values` does not have one value per parameter.
    pub fn evaluator(&self, values: &[f64]) -> Evaluator<'_> {
        assert_eq!(values.len(), self.n_params(), "one value per parameter");
        let mut regs = self.tape.register_file::<f64>();
        regs[..values.len()].copy_from_slice(values);
        self.tape.run_prelude(&mut regs);
        let extra = &self.tape.groups[G_INSTANCE].outputs;
        let frequency = regs[extra[0] as usize];
        Evaluator {
            model: self,
            regs,
            frequency,
            rhs_jacobian: None,
        }
    }

    /// The generated WGSL library of this model in `float` (built once, then cached).
    ///
    /// # Errors
    /// [`Error::Model`] when a constant does not fit the precision.
    pub fn wgsl(&self, float: Float) -> Result<&str> {
        let k = match float {
            Float::F32 => 0,
            Float::F64 => 1,
        };
        self.wgsl[k]
            .get_or_init(|| super::wgsl::library(self, float))
            .as_deref()
            .map_err(|m| Error::Model {
                location: self.file.clone(),
                message: format!("cannot generate {} WGSL: {m}", float.ty()),
            })
    }
}

/// The model at one parameter point, with its registers (allocated once).
#[derive(Debug, Clone)]
pub struct Evaluator<'m> {
    model: &'m Model,
    regs: Vec<f64>,
    frequency: f64,
    /// The right-hand side with its Jacobian specialised to this point (built on first use:
    /// the tangent method's inner loop skips the work of terms switched off here).
    rhs_jacobian: Option<Specialised>,
}

impl<'m> Evaluator<'m> {
    /// The model it evaluates.
    pub fn model(&self) -> &'m Model {
        self.model
    }

    fn out(&self, group: usize, k: usize) -> f64 {
        self.regs[self.model.tape.groups[group].outputs[k] as usize]
    }

    /// Writes time, state and the forcing's cos(w t), sin(w t).
    #[inline]
    fn load(&mut self, t: f64, x: &[f64], trig: [f64; 2]) {
        let s = self.model.slots;
        debug_assert_eq!(x.len(), s.states as usize);
        let p = s.params as usize;
        self.regs[p..p + x.len()].copy_from_slice(x);
        self.regs[s.time() as usize] = t;
        self.regs[s.cos() as usize] = trig[0];
        self.regs[s.sin() as usize] = trig[1];
    }

    /// cos(w t), sin(w t) of the forcing frequency w (1, 0 when unforced).
    #[inline]
    fn trig(&self, t: f64) -> [f64; 2] {
        let ph = self.frequency * t;
        [ph.cos(), ph.sin()]
    }

    fn run(&mut self, group: usize, out: &mut [f64]) {
        self.model.tape.run(group, &mut self.regs);
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.out(group, k);
        }
    }

    /// The derived quantities, in declaration order.
    pub fn derived(&self) -> Vec<f64> {
        (0..self.model.def.derived.len())
            .map(|k| self.out(G_DERIVED, k))
            .collect()
    }

    /// The derived quantity `name` (`None` when the model declares none of that name).
    pub fn derived_value(&self, name: &str) -> Option<f64> {
        let k = self
            .model
            .def
            .derived
            .iter()
            .position(|d| d.name.name == name)?;
        Some(self.out(G_DERIVED, k))
    }

    /// The forcing's angular frequency in model time (0 when unforced).
    pub fn frequency(&self) -> f64 {
        self.frequency
    }

    /// Model time units per second (1 when the model does not say).
    pub fn time_scale(&self) -> f64 {
        self.out(G_INSTANCE, 1)
    }

    /// The equilibrium guess (0 for states without one).
    pub fn equilibrium_guess(&self) -> Vec<f64> {
        (0..self.model.n_states())
            .map(|i| self.out(G_INSTANCE, 2 + i))
            .collect()
    }

    /// dx/dt at time `t` (forcing phase w t) into `out`.
    #[inline]
    pub fn deriv(&mut self, t: f64, x: &[f64], out: &mut [f64]) {
        let trig = self.trig(t);
        self.deriv_table(t, x, trig, out);
    }

    /// dx/dt with the forcing's cos(w t), sin(w t) given (from a table).
    #[inline]
    pub fn deriv_table(&mut self, t: f64, x: &[f64], trig: [f64; 2], out: &mut [f64]) {
        self.load(t, x, trig);
        self.run(G_RHS, out);
    }

    /// The exact Jacobian d(dx/dt)/dx at (t, x), row-major (`out[i * n + j]` is
    /// d rhs_i / d x_j).
    pub fn jacobian(&mut self, t: f64, x: &[f64], out: &mut [f64]) {
        let trig = self.trig(t);
        self.jacobian_table(t, x, trig, out);
    }

    /// [`Evaluator::jacobian`] with the forcing's cos(w t), sin(w t) given.
    pub fn jacobian_table(&mut self, t: f64, x: &[f64], trig: [f64; 2], out: &mut [f64]) {
        self.load(t, x, trig);
        self.run(G_JACOBIAN, out);
    }

    /// dx/dt into `dx` and the exact Jacobian (row-major, as [`Evaluator::jacobian`]) into
    /// `jac` from one run of their shared code, with the forcing's cos(w t), sin(w t) given.
    #[inline]
    pub fn deriv_jacobian_table(
        &mut self,
        t: f64,
        x: &[f64],
        trig: [f64; 2],
        dx: &mut [f64],
        jac: &mut [f64],
    ) {
        self.load(t, x, trig);
        let tape = &self.model.tape;
        let regs = &mut self.regs;
        let body = self
            .rhs_jacobian
            .get_or_insert_with(|| tape.specialise(G_RHS_JACOBIAN, regs));
        body.run(regs);
        for (o, &r) in dx.iter_mut().chain(jac.iter_mut()).zip(&body.outputs) {
            *o = self.regs[r as usize];
        }
    }

    /// Tape group `group` specialised to this parameter point ([`Tape::specialise`]): the
    /// instructions that instances here execute.
    pub fn specialise(&mut self, group: usize) -> Specialised {
        self.model.tape.specialise(group, &mut self.regs)
    }

    /// Every observable at (t, x), in declaration order.
    pub fn observe(&mut self, t: f64, x: &[f64], out: &mut [f64]) {
        let trig = self.trig(t);
        self.observe_table(t, x, trig, out);
    }

    /// Every observable with the forcing's cos(w t), sin(w t) given (from a table).
    pub fn observe_table(&mut self, t: f64, x: &[f64], trig: [f64; 2], out: &mut [f64]) {
        self.load(t, x, trig);
        self.run(G_OBSERVABLES, out);
    }

    /// Whether the state ends an integration: [`STATUS_DIVERGED`] for a non-finite state or
    /// a bounded state beyond the bound, else 2 + k for the first event k whose condition
    /// holds, else `None`.
    pub fn stop(&mut self, t: f64, x: &[f64]) -> Option<u32> {
        let trig = self.trig(t);
        self.stop_table(t, x, trig)
    }

    /// [`Evaluator::stop`] with the forcing's cos(w t), sin(w t) given (from a table).
    pub fn stop_table(&mut self, t: f64, x: &[f64], trig: [f64; 2]) -> Option<u32> {
        let m = self.model;
        if x.iter().enumerate().any(|(j, &v)| m.diverges(j, v)) {
            return Some(STATUS_DIVERGED);
        }
        if m.def.events.is_empty() {
            return None;
        }
        self.load(t, x, trig);
        m.tape.run(G_EVENTS, &mut self.regs);
        (0..m.def.events.len())
            .find(|&k| self.out(G_EVENTS, k) != 0.0)
            .map(|k| k as u32 + 2)
    }
}
