//! The lanes path of the CPU orbit sweeps: [`LANES`] instances of a compiled model side by
//! side, each tape register holding one value per instance (`[f64; LANES]`, structure of
//! arrays), so that every tape instruction is one short loop over the lanes that LLVM turns
//! into packed vector arithmetic. The protocol, the RK4 formula ([`rk4_stages`]) and the
//! tape are those of the scalar reference [`model_strobe`], so each lane's results equal the
//! reference bit for bit (the same f64 operations in the same order; no contraction).

use crate::analysis::orbit::{step_trig, ModelOrbit, STAGE_TRIG};
use crate::expr::{Specialised, Value};
use crate::integrate::rk4_stages;
use crate::model::compile::{G_EVENTS, G_OBSERVABLES, G_RHS};
use crate::model::{Model, STATUS_RUNNING};

#[cfg(doc)]
use crate::analysis::orbit::model_strobe;

/// Instances advanced side by side.
pub const LANES: usize = 16;

type V = [f64; LANES];

/// LANES instances of one model: their registers (parameters and prelude per lane), states,
/// steps and stop records.
pub struct LaneGroup<'m> {
    model: &'m Model,
    regs: Vec<V>,
    x: Vec<V>,
    next: Vec<V>,
    work: Vec<V>,
    h: V,
    stop: [Option<(u32, u32)>; LANES],
    frozen: [bool; LANES],
    /// The right-hand side, events and observables specialised to these instances.
    rhs: Specialised,
    events: Specialised,
    observables: Specialised,
}

impl<'m> LaneGroup<'m> {
    /// Lane l at parameter values `values[l]` with RK4 step `h[l]`, from state `x0[l]`.
    ///
    /// # Panics
    /// If a slice has not one value per parameter or per state.
    pub fn new(model: &'m Model, values: [&[f64]; LANES], h: V, x0: [&[f64]; LANES]) -> Self {
        let (np, ns) = (model.n_params(), model.n_states());
        let tape = model.tape();
        let mut regs = tape.register_file::<V>();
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
        let mut x = vec![[0.0; LANES]; ns];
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
            work: vec![[0.0; LANES]; 5 * ns],
            h,
            stop: [None; LANES],
            frozen: [false; LANES],
            rhs,
            events,
            observables,
        }
    }

    /// Writes time, state and forcing into the input registers.
    #[inline(always)]
    fn load(regs: &mut [V], model: &Model, t: V, y: &[V], trig: [f64; 2]) {
        let s = model.slots();
        let p = s.params as usize;
        regs[p..p + y.len()].copy_from_slice(y);
        regs[s.time() as usize] = t;
        regs[s.cos() as usize] = V::splat(trig[0]);
        regs[s.sin() as usize] = V::splat(trig[1]);
    }

    /// The stop code of each lane's state `y` at time `t` (forcing `trig`), or
    /// `STATUS_RUNNING`: divergence first, then the first event that holds.
    #[inline(always)]
    fn stop_codes(&mut self, t: V, trig: [f64; 2]) -> [u32; LANES] {
        let m = self.model;
        let mut codes = [STATUS_RUNNING; LANES];
        for (j, xj) in self.next.iter().enumerate() {
            for l in 0..LANES {
                if codes[l] == STATUS_RUNNING && m.diverges(j, xj[l]) {
                    codes[l] = crate::model::STATUS_DIVERGED;
                }
            }
        }
        if m.events().is_empty() {
            return codes;
        }
        Self::load(&mut self.regs, m, t, &self.next, trig);
        self.events.run(&mut self.regs);
        for (k, &r) in self.events.outputs.iter().enumerate() {
            let e = self.regs[r as usize];
            for l in 0..LANES {
                if codes[l] == STATUS_RUNNING && e[l] != 0.0 {
                    codes[l] = k as u32 + 2;
                }
            }
        }
        codes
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
    ) -> [ModelOrbit; LANES] {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has AVX-512F, checked just above.
                return unsafe { self.run_avx512(table, periods, obs) };
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2, checked just above.
                return unsafe { self.run_avx2(table, periods, obs) };
            }
        }
        self.run_lanes(table, periods, obs)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn run_avx512(
        &mut self,
        table: &[[f64; 2]],
        periods: (u32, u32, u32),
        obs: usize,
    ) -> [ModelOrbit; LANES] {
        self.run_lanes(table, periods, obs)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn run_avx2(
        &mut self,
        table: &[[f64; 2]],
        periods: (u32, u32, u32),
        obs: usize,
    ) -> [ModelOrbit; LANES] {
        self.run_lanes(table, periods, obs)
    }

    #[inline(always)]
    fn run_lanes(
        &mut self,
        table: &[[f64; 2]],
        (first, transient, samples): (u32, u32, u32),
        obs: usize,
    ) -> [ModelOrbit; LANES] {
        let model = self.model;
        let n = table.len() / 2;
        let mut out: [ModelOrbit; LANES] = std::array::from_fn(|_| ModelOrbit {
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
                let t = h.map(|h| g * h);
                let trig = step_trig(table, k);
                let (regs, rhs) = (&mut self.regs, &self.rhs);
                rk4_stages(
                    t,
                    &self.x,
                    h,
                    &mut self.next,
                    &mut self.work,
                    |stage, ts, y, dy| {
                        Self::load(regs, model, ts, y, trig[STAGE_TRIG[stage]]);
                        rhs.run(regs);
                        for (d, &r) in dy.iter_mut().zip(&rhs.outputs) {
                            *d = regs[r as usize];
                        }
                    },
                );
                let codes = self.stop_codes(t.zip(h, |t, h| t + h), trig[2]);
                for (stop, &code) in self.stop.iter_mut().zip(&codes) {
                    if stop.is_none() && code != STATUS_RUNNING {
                        *stop = Some((code, p));
                    }
                }
                for (xj, nj) in self.x.iter_mut().zip(&self.next) {
                    for l in 0..LANES {
                        if self.stop[l].is_none() {
                            xj[l] = nj[l];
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
