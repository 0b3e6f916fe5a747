//! Shared helpers of the integration tests: one GPU context for the whole binary, parameter
//! sets, the hand-written maglev model ([`maglev_oracle`], the independent check of the
//! bundled model files), the linear model written out from MODEL.md, a user model written
//! from docs/models.md ([`PENDULUM`]) and the scene and binary set-up of [`scenes`].

pub mod maglev_oracle;
pub mod scenes;

use maglev_bif::analysis::lyapunov::{Class, Lyapunov, LyapunovSpec};
use maglev_bif::analysis::orbit::Strobe;
use maglev_bif::gpu::Context;
use maglev_bif::integrate::{Dopri5, Outcome, Tolerances};
use maglev_bif::model::{Model, Params, Variant};
use maglev_bif::sweep::{Axis, Sweep, X0};
use maglev_oracle::{Coeffs, Maglev, State};
use nalgebra::{Matrix4, Vector4};
use std::sync::OnceLock;

/// The process-wide GPU context (lavapipe on machines without a GPU). Sets
/// `XDG_RUNTIME_DIR` to a private temporary folder first so Mesa stays quiet.
pub fn gpu() -> &'static Context {
    static CTX: OnceLock<Context> = OnceLock::new();
    CTX.get_or_init(|| {
        if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
            use std::os::unix::fs::DirBuilderExt;
            let dir = std::env::temp_dir().join(format!("maglev-bif-xdg-{}", std::process::id()));
            let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
        Context::open(None).unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"))
    })
}

/// A sweep of the bundled maglev model of `variant` over `x` from `x0`, with the other
/// parameters from `base`.
pub fn maglev_sweep(variant: Variant, base: &Params, x: Axis, x0: X0) -> Sweep {
    let model = variant.shared();
    Sweep {
        base: base.values_for(&model),
        x,
        x0,
        sample_interval: 0.0,
        model,
    }
}

/// Index of the maglev models' observable `name` (u, du, v, dv, x, gap, z2, current).
pub fn observable(name: &str) -> usize {
    Variant::Linearized.model().observable_index(name).unwrap()
}

/// The default parameter set (MODEL.md §6) with `(name, value)` overrides.
pub fn params(set: &[(&str, f64)]) -> Params {
    let mut p = Params::default();
    for &(name, value) in set {
        p.set(name, value, name).unwrap();
    }
    p
}

/// The linear model x' = A x + b cos(Omega tau) (MODEL.md §3 with al = 0), from the
/// hand-written oracle's normalised coefficients ([`maglev_oracle::Coeffs`]).
pub fn linear_system(p: &Params) -> (Matrix4<f64>, Vector4<f64>, f64) {
    let c = Coeffs::new(p);
    let (gam, mu, dl, ze, kap) = (c.gam, c.mu, c.dl, c.ze, c.kap);
    // (3a) solved for u'', (3b) for v'' = -u'' - (ze v' + v)/mu, with al = 0.
    #[rustfmt::skip]
    let a = Matrix4::new(
        0.0, 1.0, 0.0, 0.0,
        -kap / gam, -dl / gam, 1.0 / gam, ze / gam,
        0.0, 0.0, 0.0, 1.0,
        kap / gam, dl / gam, -1.0 / gam - 1.0 / mu, -ze / gam - ze / mu,
    );
    (a, Vector4::new(0.0, c.f / gam, 0.0, -c.f / gam), c.omega)
}

/// The exact one-period map of RK4 on the linear system y' = A y: with `n` steps of h per
/// period, one RK4 step multiplies by the degree-4 Taylor polynomial of e^{hA}, so the
/// period map is its n-th power (no integrator code involved).
pub fn rk4_period_map(a: &Matrix4<f64>, h: f64, n: u32) -> Matrix4<f64> {
    let ha = a * h;
    let mut term = Matrix4::identity();
    let mut step = Matrix4::identity();
    for k in 1..=4 {
        term = term * ha / k as f64;
        step += term;
    }
    step.pow(n)
}

/// A user model written from docs/models.md alone (sections, forcing phase, observables,
/// divergence bound): the forced damped pendulum theta'' + c theta' + sin(theta) = F cos(Omega
/// t), parameters (c, F, Omega) = (0.5, 0.01, 0.8) by default, states (theta, dtheta).
pub const PENDULUM: &str = r#"
[model]
name = "driven_pendulum"
title = "Forced damped pendulum, theta'' + c theta' + sin(theta) = F cos(Omega t)"
source = "written for the tests from docs/models.md"

[states]
theta = { unit = "rad", doc = "angle from the downward vertical" }
dtheta = { unit = "rad/s", doc = "angular rate" }

[parameters]
c = { default = 0.5, min = 0.0, max = 10.0, unit = "-", doc = "damping" }
F = { default = 0.01, min = 0.0, max = 10.0, unit = "-", doc = "forcing amplitude" }
Omega = { default = 0.8, min = 0.01, max = 10.0, unit = "-", doc = "forcing frequency" }

[forcing]
phase = "phi"
frequency = "Omega"

[rhs]
theta = "dtheta"
dtheta = "F * cos(phi) - c * dtheta - sin(theta)"

[observables]
theta = { value = "theta", unit = "rad", label = "angle" }
dtheta = { value = "dtheta", unit = "rad/s", label = "angular rate" }

[divergence]
bound = 1e6
states = ["dtheta"]
"#;

/// The Lyapunov settings the tests use: `steps_per_period`, `transient_periods` and
/// `samples` as given, up to 32 periods compared at 1e-5, a dead band of 1e-3.
pub fn lyapunov_spec(steps_per_period: u32, transient_periods: u32, samples: u32) -> LyapunovSpec {
    LyapunovSpec {
        strobe: Strobe {
            steps_per_period,
            transient_periods,
            samples,
        },
        max_period: 32,
        period_tol: 1e-5,
        dead_band: 1e-3,
    }
}

/// Exponent per tau, per second and class of a bounded orbit (panics on any other outcome).
pub fn bounded(l: &Lyapunov) -> (f64, f64, Class) {
    match l {
        Lyapunov::Bounded(r) => (r.lle, r.lle_per_s, r.class),
        other => panic!("expected a bounded orbit, got {other:?}"),
    }
}

/// Published Hopf point kd_crit, A s/m (MODEL.md §7.1).
pub const KD_CRIT: f64 = -3.150358;

/// The largest exponent (1/tau) that a tangent started along u at rest measures over
/// `samples` periods after `transient`, n steps per period, when the orbit stays at rest
/// (F0 = 0): exactly ln(|Phi^samples w| / |w|) / (samples T) with w = Phi^transient e_u and
/// Phi the RK4 period map of the equilibrium Jacobian (`rk4_period_map`). The growth is
/// taken in one piece, with no renormalisation (|Phi^k| stays far inside f64 here).
pub fn exact_linear_exponent(p: &Params, n: u32, transient: u32, samples: u32) -> f64 {
    let (a, _, omega) = linear_system(p);
    let period = 2.0 * std::f64::consts::PI / omega;
    let phi = rk4_period_map(&a, period / n as f64, n);
    let start = phi.pow(transient) * Vector4::x();
    let end = phi.pow(samples) * start;
    (end.norm() / start.norm()).ln() / (samples as f64 * period)
}

/// States from which `windows` consecutive windows of `periods` periods start, on the
/// attractor reached from rest after `transient` periods (n steps per period), by the
/// oracle's one-period map.
pub fn window_starts(m: &Maglev, n: u32, transient: u32, periods: u32, windows: u32) -> Vec<State> {
    let mut x = State::zeros();
    let mut starts = Vec::new();
    for p in 0..transient + periods * windows {
        if p >= transient && (p - transient).is_multiple_of(periods) {
            starts.push(x);
        }
        x = m.advance_period(&x, n).unwrap();
    }
    starts
}

/// Largest exponent (1/tau) by MODEL.md §7's two-trajectory method, no tangent code: a
/// companion orbit started 1e-7 away along u, both advanced by the one-period map and the
/// separation pulled back to 1e-7 every period; the mean log-growth over `periods` periods
/// divided by T.
pub fn two_trajectory_exponent(m: &Maglev, s0: State, n: u32, periods: u32) -> f64 {
    const D: f64 = 1e-7;
    let (mut x, mut z) = (s0, s0);
    z[0] += D;
    let mut sum = 0.0;
    for _ in 0..periods {
        x = m.advance_period(&x, n).unwrap();
        z = m.advance_period(&z, n).unwrap();
        let d = z - x;
        let norm = d.norm();
        sum += (norm / D).ln();
        z = x + d * (D / norm);
    }
    sum / (periods as f64 * m.c.period())
}

/// (max - min)/2 of state `state` over one forcing period after `transient` periods from
/// `x0`, by DOPRI5 at tight tolerances read at 4000 dense-output times (the independent
/// oracle).
pub fn dopri5_amplitude(
    m: &Model,
    values: &[f64],
    x0: &[f64],
    transient: usize,
    state: usize,
) -> f64 {
    let mut ev = m.evaluator(values);
    let period = 2.0 * std::f64::consts::PI / ev.frequency();
    let t0 = transient as f64 * period;
    let times: Vec<f64> = (0..=4000)
        .map(|k| t0 + period * k as f64 / 4000.0)
        .collect();
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    let tol = Tolerances {
        rtol: 1e-11,
        atol: 1e-12,
    };
    let mut x = x0.to_vec();
    let (out, _) = Dopri5::new(tol)
        .integrate_flow(&mut ev, 0.0, &mut x, t0 + period, &times, |_, x| {
            lo = lo.min(x[state]);
            hi = hi.max(x[state]);
        })
        .unwrap();
    assert_eq!(out, Outcome::Completed);
    0.5 * (hi - lo)
}

/// Mean and standard deviation (n - 1) of `x`.
pub fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// splitmix64: a small deterministic generator for random expressions, parameter points,
/// states and times (the same sequence for the same seed everywhere).
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A whole number in 0..n.
    pub fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }

    /// A real number in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The JSON that `maglev-bif ARGS` prints (the command must succeed).
pub fn cli_json(args: &[&str]) -> serde_json::Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_maglev-bif"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The JSON that `maglev-bif lyapunov ARGS --json` prints (the command must succeed).
pub fn lyapunov_json(args: &[&str]) -> serde_json::Value {
    cli_json(&[&["lyapunov"], args, &["--json"]].concat())
}

/// Asserts that window-wise chaotic exponents agree with an independent estimate of the
/// same windows: `diff[k]` is window k's exponent minus the oracle's. The paired bias must
/// lie within 4 standard errors of the differences (plus 1e-5 of the mean), and that band
/// must be under 0.1 % of the mean exponent, so a 1 % bias cannot pass.
pub fn assert_windows_match_oracle(kp: f64, exponents: &[f64], diff: &[f64]) {
    let (mean, _) = mean_std(exponents);
    let (bias, spread) = mean_std(diff);
    let band = 4.0 * spread / (diff.len() as f64).sqrt() + 1e-5 * mean;
    assert!(mean > 3e-3, "kp {kp}: windows {exponents:?}");
    assert!(
        bias.abs() <= band,
        "kp {kp}: bias {bias}, band {band}, {diff:?}"
    );
    assert!(band < 1e-3 * mean, "kp {kp}: band {band} vs {mean}");
}
