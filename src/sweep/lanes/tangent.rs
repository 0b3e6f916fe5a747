//! The tangent method on lanes: [`LaneGroup::run_tangent`] runs `analysis::tangent::run`'s
//! protocol with one tangent vector on every lane of a group at once (the largest exponent
//! of a chaos map's instances). The state x and the tangent y advance together as one
//! vector z = (x, y) by [`rk4_stages`], the right-hand side and the exact Jacobian taken
//! at the same stage states (tape group `G_RHS_JACOBIAN`, as a kernel compiled at build
//! time where there is one ([`compiled`]), else on the tape), row i of J y summed over j
//! in order; the tangent is renormalised on the same schedule and the log-growths summed
//! in the same order. So each lane's result equals `analysis::tangent::run` on one
//! instance bit for bit (the same f64 operations in the same order; no contraction).

pub mod compiled;

use super::compiled::{Kernel, Visitor};
use super::CompiledRhs;
use super::{LaneGroup, Rhs};
use crate::analysis::orbit::{step_trig, STAGE_TRIG};
use crate::analysis::tangent::{Growth, Lost};
use crate::expr::{Specialised, Value};
use crate::integrate::rk4_stages;
use crate::model::compile::G_RHS_JACOBIAN;
use crate::model::Model;

impl<'m, const W: usize> LaneGroup<'m, W> {
    /// Every lane's orbit from its initial state at time 0 with one tangent vector started
    /// along the first state, `table.len() / 2` steps per sample (`table`: the forcing at
    /// every half step of one sample), `transient` samples discarded and `samples` summed,
    /// the tangent renormalised every `renorm` steps and at the ends of the transient and
    /// of the window: `analysis::tangent::run` with `c = 1` on each lane, each with its own
    /// step `h`. Returns each lane's outcome (`Growth::samples`: the state at the end of
    /// every sample of the window when `keep_samples`), `None` for a frozen lane.
    ///
    /// On x86-64 the loop is compiled also for AVX-512F and for AVX2 and the widest the CPU
    /// has is chosen at run time, as for [`LaneGroup::run`]; all give the same bits.
    pub fn run_tangent(
        &mut self,
        table: &[[f64; 2]],
        (transient, samples): (u64, u64),
        renorm: u64,
        keep_samples: bool,
    ) -> [Option<Result<Growth, Lost>>; W] {
        let tape = self.model.tape();
        let body = tape.specialise(G_RHS_JACOBIAN, &mut self.regs);
        let general = &tape.groups[G_RHS_JACOBIAN];
        let plan = Plan {
            table,
            transient,
            samples,
            renorm,
            keep_samples,
        };
        match compiled::find(&body, general, self.model.n_states(), &self.regs) {
            Some(k) => compiled::visit(k, RunCompiled { group: self, plan }),
            None => self.tangent_with(&Interpreted(body), &plan),
        }
    }

    /// [`Self::run_tangent`] with right-hand side `rhs`, in the widest build the CPU has.
    fn tangent_with<R: Rhs>(&mut self, rhs: &R, plan: &Plan) -> [Option<Result<Growth, Lost>>; W] {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has AVX-512F, checked just above.
                return unsafe { self.tangent_avx512(rhs, plan) };
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2, checked just above.
                return unsafe { self.tangent_avx2(rhs, plan) };
            }
        }
        self.tangent_lanes(rhs, plan)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn tangent_avx512<R: Rhs>(
        &mut self,
        rhs: &R,
        plan: &Plan,
    ) -> [Option<Result<Growth, Lost>>; W] {
        self.tangent_lanes(rhs, plan)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn tangent_avx2<R: Rhs>(&mut self, rhs: &R, plan: &Plan) -> [Option<Result<Growth, Lost>>; W] {
        self.tangent_lanes(rhs, plan)
    }

    #[inline(always)]
    fn tangent_lanes<R: Rhs>(&mut self, rhs: &R, plan: &Plan) -> [Option<Result<Growth, Lost>>; W] {
        let model = self.model;
        let n = model.n_states();
        let table = plan.table;
        let per = (table.len() / 2) as u64;
        let (first, total) = (plan.transient * per, (plan.transient + plan.samples) * per);
        // z = (x, y), y started as the first unit vector (`Tangent::new` with c = 1).
        let mut z = vec![[0.0; W]; 2 * n];
        z[..n].copy_from_slice(&self.x);
        z[n] = [1.0; W];
        let mut next = z.clone();
        let mut work = vec![[0.0; W]; 10 * n];
        let mut sums = [0.0; W];
        let mut lost: [Option<Lost>; W] = [None; W];
        let mut done = self.frozen;
        let mut kept: [Vec<f64>; W] = std::array::from_fn(|_| match plan.keep_samples {
            true => Vec::with_capacity(n * plan.samples as usize),
            false => Vec::new(),
        });
        let h = self.h;
        for g in 0..total {
            if done.iter().all(|&d| d) {
                break;
            }
            let trig = step_trig(table, (g % per) as usize);
            // `Value::map`, not `array::map`, so that it is inlined into the vector build.
            let t = Value::map(h, |h| g as f64 * h);
            let end = g + 1;
            let regs = &mut self.regs;
            rk4_stages(
                t,
                &z,
                h,
                &mut next,
                &mut work,
                // Inlined so that it is compiled with the caller's target features.
                #[inline(always)]
                |stage, ts, y, dy| rhs.eval(model, regs, ts, y, trig[STAGE_TRIG[stage]], dy),
            );
            self.next.copy_from_slice(&next[..n]);
            let stops = self.stop_codes(t.zip(h, |t, h| t + h), trig[2]);
            if let Some(codes) = stops {
                for l in 0..W {
                    if !done[l] && codes[l] != crate::model::STATUS_RUNNING {
                        let t = end as f64 * h[l];
                        lost[l] = Some(Lost::Stopped { code: codes[l], t });
                        done[l] = true;
                    }
                }
            }
            if done.iter().all(|&d| !d) {
                std::mem::swap(&mut z, &mut next);
            } else {
                for (zj, nj) in z.iter_mut().zip(&next) {
                    for l in 0..W {
                        if !done[l] {
                            zj[l] = nj[l];
                        }
                    }
                }
            }
            if end % plan.renorm == 0 || end == first || end == total {
                // `Tangent::orthonormalise` with one tangent: the norm summed in order.
                let mut sq = [0.0; W];
                for y in &z[n..] {
                    for l in 0..W {
                        sq[l] += y[l] * y[l];
                    }
                }
                let norm = Value::map(sq, f64::sqrt);
                for y in &mut z[n..] {
                    for l in 0..W {
                        y[l] /= norm[l];
                    }
                }
                for l in 0..W {
                    if done[l] {
                        continue;
                    }
                    let log = norm[l].ln();
                    if !log.is_finite() {
                        lost[l] = Some(Lost::Tangent {
                            t: end as f64 * h[l],
                        });
                        done[l] = true;
                    } else if end > first {
                        sums[l] += log;
                    }
                }
            }
            if plan.keep_samples && end > first && end % per == 0 {
                for (l, k) in kept.iter_mut().enumerate() {
                    if !done[l] {
                        k.extend(z[..n].iter().map(|x| x[l]));
                    }
                }
            }
        }
        std::array::from_fn(|l| {
            if self.frozen[l] {
                return None;
            }
            Some(match lost[l] {
                Some(why) => Err(why),
                None => Ok(Growth {
                    logs: vec![sums[l]],
                    samples: std::mem::take(&mut kept[l]),
                }),
            })
        })
    }
}

/// How a tangent run is cut ([`LaneGroup::run_tangent`]'s arguments).
struct Plan<'t> {
    table: &'t [[f64; 2]],
    transient: u64,
    samples: u64,
    renorm: u64,
    keep_samples: bool,
}

/// The specialised body of `G_RHS_JACOBIAN` on the tape.
struct Interpreted(Specialised);

impl Rhs for Interpreted {
    #[inline(always)]
    fn eval<const W: usize>(
        &self,
        model: &Model,
        regs: &mut [[f64; W]],
        ts: [f64; W],
        z: &[[f64; W]],
        trig: [f64; 2],
        dz: &mut [[f64; W]],
    ) {
        let n = model.n_states();
        let (x, y) = z.split_at(n);
        LaneGroup::<W>::load(regs, model, ts, x, trig);
        self.0.run(regs);
        let (dx, dy) = dz.split_at_mut(n);
        let (f, jac) = self.0.outputs.split_at(n);
        for (d, &r) in dx.iter_mut().zip(f) {
            *d = regs[r as usize];
        }
        for (o, row) in dy.iter_mut().zip(jac.chunks_exact(n)) {
            let mut acc = [0.0; W];
            for (&r, yj) in row.iter().zip(y) {
                let a = &regs[r as usize];
                for l in 0..W {
                    acc[l] += a[l] * yj[l];
                }
            }
            *o = acc;
        }
    }
}

/// [`LaneGroup::run_tangent`] with the kernel type that [`compiled::visit`] picks.
struct RunCompiled<'g, 'm, 't, const W: usize> {
    group: &'g mut LaneGroup<'m, W>,
    plan: Plan<'t>,
}

impl<const W: usize> Visitor for RunCompiled<'_, '_, '_, W> {
    type Output = [Option<Result<Growth, Lost>>; W];
    fn visit<K: Kernel>(self) -> Self::Output {
        let rhs = CompiledRhs::<K>(std::marker::PhantomData);
        self.group.tangent_with(&rhs, &self.plan)
    }
}
