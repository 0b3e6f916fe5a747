//! The lanes path of the CPU orbit sweeps: [`LANES`] instances of a compiled model side by
//! side, each value holding one number per instance (`[f64; LANES]`, structure of arrays),
//! so that every operation is one short loop over the lanes that LLVM turns into packed
//! vector arithmetic. The right-hand side runs as a kernel compiled at build time
//! ([`compiled`]: straight-line code, values in vector registers) when the model is a
//! bundled one whose specialised body has one, else on the tape (one instruction at a time
//! through the register file). The protocol, the RK4 formula ([`rk4_stages`]) and the
//! operations are those of the scalar reference [`model_strobe`], so each lane's results
//! equal the reference bit for bit (the same f64 operations in the same order; no
//! contraction).

pub mod compiled;
pub mod tangent;

use crate::analysis::orbit::{step_trig, ModelOrbit, STAGE_TRIG};
use crate::expr::{Specialised, Value};
use crate::integrate::rk4_stages;
use crate::model::compile::{G_EVENTS, G_OBSERVABLES, G_RHS};
use crate::model::{Model, STATUS_RUNNING};
use compiled::{Kernel, Visitor};

#[cfg(doc)]
use crate::analysis::orbit::model_strobe;

/// Instances advanced side by side (the default lane count `W` of a [`LaneGroup`]): two
/// AVX-512 or four AVX2 registers per value. On an AVX2 machine 16 beat 32 (whose values
/// no longer stay near the registers) by 1.1-1.3x on orbit sweeps and 1.3x on the tangent
/// (BENCHMARKS.md); on AVX-512 16, 32 and 64 measured alike.
pub const LANES: usize = 16;

/// `W` instances of one model: their registers (parameters and prelude per lane), states,
/// steps and stop records.
pub struct LaneGroup<'m, const W: usize = LANES> {
    model: &'m Model,
    regs: Vec<[f64; W]>,
    x: Vec<[f64; W]>,
    next: Vec<[f64; W]>,
    work: Vec<[f64; W]>,
    h: [f64; W],
    stop: [Option<(u32, u32)>; W],
    frozen: [bool; W],
    /// The right-hand side, events and observables specialised to these instances.
    rhs: Specialised,
    /// The compiled kernel of `rhs`, if there is one ([`compiled::find`]).
    kernel: Option<usize>,
    events: Specialised,
    observables: Specialised,
}

impl<'m, const W: usize> LaneGroup<'m, W> {
    /// Lane l at parameter values `values[l]` with RK4 step `h[l]`, from state `x0[l]`.
    ///
    /// # Panics
    /// If a slice has not one value per parameter or per state.
    pub fn new(model: &'m Model, values: [&[f64]; W], h: [f64; W], x0: [&[f64]; W]) -> Self {
        let (np, ns) = (model.n_params(), model.n_states());
        let tape = model.tape();
        let mut regs = tape.register_file::<[f64; W]>();
        for (l, v) in values.iter().enumerate() {
            assert_eq!(v.len(), np, "one value per parameter");
            for (k, &p) in v.iter().enumerate() {
                regs[k][l] = p;
            }
        }
        tape.run_prelude(&mut regs);
        let rhs = tape.specialise(G_RHS, &mut regs);
        let events = tape.specialise(G_EVENTS, &mut regs);
        let observables = tape.specialise(G_OBSERVABLES, &mut regs);
        let kernel = compiled::find(&rhs, &tape.groups[G_RHS], ns, &regs);
        let mut x = vec![[0.0; W]; ns];
        for (l, s) in x0.iter().enumerate() {
            assert_eq!(s.len(), ns, "one value per state");
            for (j, &v) in s.iter().enumerate() {
                x[j][l] = v;
            }
        }
        LaneGroup {
            model,
            regs,
            next: x.clone(),
            x,
            work: vec![[0.0; W]; 5 * ns],
            h,
            stop: [None; W],
            frozen: [false; W],
            rhs,
            kernel,
            events,
            observables,
        }
    }

    /// Whether the right-hand side runs as a compiled kernel (else on the tape).
    pub fn is_compiled(&self) -> bool {
        self.kernel.is_some()
    }

    /// The group with its right-hand side on the tape even where a compiled kernel exists
    /// (the reference that tests hold the kernels to).
    pub fn interpreted(mut self) -> Self {
        self.kernel = None;
        self
    }

    /// Writes time, state and forcing into the input registers.
    #[inline(always)]
    fn load(regs: &mut [[f64; W]], model: &Model, t: [f64; W], y: &[[f64; W]], trig: [f64; 2]) {
        let s = model.slots();
        let p = s.params as usize;
        regs[p..p + y.len()].copy_from_slice(y);
        regs[s.time() as usize] = t;
        regs[s.cos() as usize] = [trig[0]; W];
        regs[s.sin() as usize] = [trig[1]; W];
    }

    /// The stop code of each lane's state `next` at time `t` (forcing `trig`), or
    /// `STATUS_RUNNING`: divergence first, then the first event that holds; `None` when
    /// every lane runs on (the common case, decided without a branch per lane).
    #[inline(always)]
    fn stop_codes(&mut self, t: [f64; W], trig: [f64; 2]) -> Option<[u32; W]> {
        let m = self.model;
        // A filter without a branch per lane: |x| <= limit fails exactly for a non-finite
        // value or a bounded state beyond the bound; only then is the model's rule asked.
        let mut suspect = false;
        for (j, xj) in self.next.iter().enumerate() {
            let limit = match m.bounded()[j] {
                true => m.divergence_bound(),
                false => f64::MAX,
            };
            let mut within = [true; W];
            for l in 0..W {
                within[l] = xj[l].abs() <= limit;
            }
            suspect |= within.contains(&false);
        }
        let mut diverged = [false; W];
        if suspect {
            for (j, xj) in self.next.iter().enumerate() {
                for l in 0..W {
                    diverged[l] |= m.diverges(j, xj[l]);
                }
            }
        }
        // A loop, not `array::map`, so that it is inlined into the vector build.
        let mut codes = [STATUS_RUNNING; W];
        for (c, &d) in codes.iter_mut().zip(&diverged) {
            if d {
                *c = crate::model::STATUS_DIVERGED;
            }
        }
        if m.events().is_empty() {
            return diverged.contains(&true).then_some(codes);
        }
        Self::load(&mut self.regs, m, t, &self.next, trig);
        self.events.run(&mut self.regs);
        for (k, &r) in self.events.outputs.iter().enumerate() {
            let e = self.regs[r as usize];
            for l in 0..W {
                if codes[l] == STATUS_RUNNING && e[l] != 0.0 {
                    codes[l] = k as u32 + 2;
                }
            }
        }
        codes.iter().any(|&c| c != STATUS_RUNNING).then_some(codes)
    }

    /// Takes lane `l` out of the run (a padding lane, or one that stopped before): it keeps
    /// its state, takes no samples and reports no stop.
    pub fn freeze(&mut self, l: usize) {
        self.stop[l] = Some((STATUS_RUNNING, 0));
        self.frozen[l] = true;
    }

    /// Whether every lane has stopped.
    fn all_stopped(&self) -> bool {
        self.stop.iter().all(Option::is_some)
    }

    /// Runs [`model_strobe`]'s protocol on every lane: from the start of global period
    /// `first`, `transient` periods, then `samples` sampled periods of observable `obs`.
    /// Returns each lane's samples, last good state and stop (a lane stopped earlier keeps
    /// its state and stop and takes no samples).
    ///
    /// On x86-64 the loop is compiled also for AVX-512F and for AVX2 (packed 8 or 4 f64 per
    /// instruction) and the widest the CPU has is chosen at run time; elsewhere the portable
    /// build runs. All give the same bits (the same IEEE operations, no contraction).
    pub fn run(
        &mut self,
        table: &[[f64; 2]],
        periods: (u32, u32, u32),
        obs: usize,
    ) -> [ModelOrbit; W] {
        match self.kernel {
            Some(k) => compiled::visit(
                k,
                RunCompiled {
                    group: self,
                    table,
                    periods,
                    obs,
                },
            ),
            None => {
                let rhs = Interpreted(self.rhs.clone());
                self.run_with(&rhs, table, periods, obs)
            }
        }
    }

    /// [`Self::run`] with right-hand side `rhs`, in the widest build the CPU has.
    fn run_with<R: Rhs>(
        &mut self,
        rhs: &R,
        table: &[[f64; 2]],
        periods: (u32, u32, u32),
        obs: usize,
    ) -> [ModelOrbit; W] {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has AVX-512F, checked just above.
                return unsafe { self.run_avx512(rhs, table, periods, obs) };
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2, checked just above.
                return unsafe { self.run_avx2(rhs, table, periods, obs) };
            }
        }
        self.run_lanes(rhs, table, periods, obs)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn run_avx512<R: Rhs>(
        &mut self,
        rhs: &R,
        table: &[[f64; 2]],
        periods: (u32, u32, u32),
        obs: usize,
    ) -> [ModelOrbit; W] {
        self.run_lanes(rhs, table, periods, obs)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn run_avx2<R: Rhs>(
        &mut self,
        rhs: &R,
        table: &[[f64; 2]],
        periods: (u32, u32, u32),
        obs: usize,
    ) -> [ModelOrbit; W] {
        self.run_lanes(rhs, table, periods, obs)
    }

    #[inline(always)]
    fn run_lanes<R: Rhs>(
        &mut self,
        rhs: &R,
        table: &[[f64; 2]],
        (first, transient, samples): (u32, u32, u32),
        obs: usize,
    ) -> [ModelOrbit; W] {
        let model = self.model;
        let n = table.len() / 2;
        let mut out: [ModelOrbit; W] = std::array::from_fn(|_| ModelOrbit {
            samples: Vec::with_capacity(samples as usize),
            x: Vec::new(),
            stop: None,
        });
        let obs_reg = self.observables.outputs[obs] as usize;
        let h = self.h;
        for p in first..first + transient + samples {
            if self.all_stopped() {
                break;
            }
            for k in 0..n {
                let g = (p as usize * n + k) as f64;
                // `Value::map`, not `array::map`, so that it is inlined into the vector build.
                let t = Value::map(h, |h| g * h);
                let trig = step_trig(table, k);
                let regs = &mut self.regs;
                rk4_stages(
                    t,
                    &self.x,
                    h,
                    &mut self.next,
                    &mut self.work,
                    // Inlined so that it is compiled with the caller's target features.
                    #[inline(always)]
                    |stage, ts, y, dy| rhs.eval(model, regs, ts, y, trig[STAGE_TRIG[stage]], dy),
                );
                if let Some(codes) = self.stop_codes(t.zip(h, |t, h| t + h), trig[2]) {
                    for (stop, &code) in self.stop.iter_mut().zip(&codes) {
                        if stop.is_none() && code != STATUS_RUNNING {
                            *stop = Some((code, p));
                        }
                    }
                }
                if self.stop.iter().all(Option::is_none) {
                    std::mem::swap(&mut self.x, &mut self.next);
                } else {
                    for (xj, nj) in self.x.iter_mut().zip(&self.next) {
                        for l in 0..W {
                            if self.stop[l].is_none() {
                                xj[l] = nj[l];
                            }
                        }
                    }
                }
            }
            if p >= first + transient {
                let end = ((p as usize + 1) * n) as f64;
                Self::load(
                    &mut self.regs,
                    model,
                    h.map(|h| end * h),
                    &self.x,
                    [1.0, 0.0],
                );
                self.observables.run(&mut self.regs);
                let y = self.regs[obs_reg];
                for (l, o) in out.iter_mut().enumerate() {
                    if self.stop[l].is_none() {
                        o.samples.push(y[l]);
                    }
                }
            }
        }
        for (l, o) in out.iter_mut().enumerate() {
            o.x = self.x.iter().map(|xj| xj[l]).collect();
            o.stop = if self.frozen[l] { None } else { self.stop[l] };
        }
        out
    }
}

/// A right-hand side on lanes: the derivatives `dy` of states `y` at time `ts` with forcing
/// `trig`, given the group's register file `regs` (also the extended system of the tangent
/// sweeps, `y = (x, v)` and `dy = (f(x), J(x) v)`: [`tangent`]).
trait Rhs {
    fn eval<const W: usize>(
        &self,
        model: &Model,
        regs: &mut [[f64; W]],
        ts: [f64; W],
        y: &[[f64; W]],
        trig: [f64; 2],
        dy: &mut [[f64; W]],
    );
}

/// The specialised body on the tape.
struct Interpreted(Specialised);

impl Rhs for Interpreted {
    #[inline(always)]
    fn eval<const W: usize>(
        &self,
        model: &Model,
        regs: &mut [[f64; W]],
        ts: [f64; W],
        y: &[[f64; W]],
        trig: [f64; 2],
        dy: &mut [[f64; W]],
    ) {
        LaneGroup::<W>::load(regs, model, ts, y, trig);
        self.0.run(regs);
        for (d, &r) in dy.iter_mut().zip(&self.0.outputs) {
            *d = regs[r as usize];
        }
    }
}

/// A compiled kernel (of the orbit's right-hand side, or of the tangent's extended system).
struct CompiledRhs<K>(std::marker::PhantomData<K>);

impl<K: Kernel> Rhs for CompiledRhs<K> {
    #[inline(always)]
    fn eval<const W: usize>(
        &self,
        _: &Model,
        regs: &mut [[f64; W]],
        ts: [f64; W],
        y: &[[f64; W]],
        trig: [f64; 2],
        dy: &mut [[f64; W]],
    ) {
        K::rhs(regs, ts, y, trig, dy);
    }
}

/// [`LaneGroup::run`] with the kernel type that [`compiled::visit`] picks.
struct RunCompiled<'g, 'm, 't, const W: usize> {
    group: &'g mut LaneGroup<'m, W>,
    table: &'t [[f64; 2]],
    periods: (u32, u32, u32),
    obs: usize,
}

impl<const W: usize> Visitor for RunCompiled<'_, '_, '_, W> {
    type Output = [ModelOrbit; W];
    fn visit<K: Kernel>(self) -> Self::Output {
        let rhs = CompiledRhs::<K>(std::marker::PhantomData);
        self.group
            .run_with(&rhs, self.table, self.periods, self.obs)
    }
}
