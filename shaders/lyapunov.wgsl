// requires: common.wgsl (Coeffs, coeffs_from_params, R_*, STATUS_*, step_size, batch_index),
// maglev.wgsl (Excitation, deriv, spring, quotient, stop_code), rk4.wgsl (forcing), LANES
// (prelude); provides: LyapHeader, TangentTrack and the entry point `advance`.
// Twin of src/analysis/lyapunov.rs (`rk4_step_tangent`, and `tangent_run` with one tangent
// vector: renormalised at the end of every forcing period, log-growths summed over the
// `samples` periods after the transient) and of src/analysis/period.rs (`detect_period`,
// streamed as below); host side in src/gpu/lyapunov/.
//
// Instance i of the batch is cell (first + i) / ics, initial state (first + i) % ics. Each
// dispatch advances global steps [step_begin, step_end): step g is step k = g % N of period
// p = g / N. At the end of period p the tangent y is renormalised; when p >= transient_periods
// the state is stroboscopic sample j = p - transient_periods of the window.
//
// No transcendental appears (lavapipe's f64 ones return garbage, GPU_NOTES.md): the log-growth
// is kept as a product acc * 2^exponent of the per-period norms, acc in [1, 2), split exactly
// with powers of two; the host takes the one logarithm, ln(acc) + exponent ln 2. The product
// differs from the CPU's sum of logarithms by rounding only (~1e-16 relative per period).
//
// Period detection, streamed: with R = ring = min(max_period, samples / 2), dev[q - 1] holds
// max over the window of amax(X_j - X_{j-q}) for q = 1..R and lo/hi the component-wise range
// of the samples; detect_period accepts the smallest q with that maximum below
// tol * max |X|, which the host decides from dev, lo and hi: the same comparisons as the CPU's.
//
// Loop cap: lavapipe silently ends every loop after 65 535 iterations per invocation, all
// loops counted. Per dispatch an invocation runs the steps of its chunk, per period touched
// one outer iteration, R ring comparisons and 2 * SPLIT_LEVELS + 1 per lane in `split`, and
// NP per lane in `cell_coeffs` plus SPLIT_LEVELS in `init_powers`; the host sizes the chunk
// so that this stays below 30 000 (`max_steps_per_dispatch` in src/gpu/lyapunov/mod.rs).

// Per-batch uniform record; must match `LyapHeader` in src/gpu/layout.rs (checked by a test).
struct LyapHeader {
    ics: u32,
    instances: u32,
    first: u32,
    steps_per_period: u32,
    transient_periods: u32,
    samples: u32,
    ring: u32,
    step_begin: u32,
    step_end: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

// Per-instance progress; must match `TangentTrack` in src/gpu/layout.rs.
struct TangentTrack {
    status: u32,
    // Steps integrated when the instance stopped.
    steps: u32,
    // Binary exponent of the norm product (see above).
    exponent: i32,
    pad: u32,
}

// Reals per cell in `cells`: the NP SI parameters, the explicit i0 and 1 when it is given.
const CELL_LEN: u32 = 23u;
// vec4 records per instance in `rec`: state, tangent, lo, hi, (acc, 0, 0, 0), and the
// compensation of the state's running sum (f32 build).
const REC_LEN: u32 = 6u;
// Levels of the exact power-of-two split: 2^(2^SPLIT_LEVELS) exceeds REAL_MAX.
const SPLIT_LEVELS: u32 = select(7u, 10u, EXACT_DIV);

@group(0) @binding(0) var<uniform> hd: LyapHeader;
@group(0) @binding(1) var<storage, read> consts: array<real>;
@group(0) @binding(2) var<storage, read> cells: array<real>;
@group(0) @binding(3) var<storage, read_write> rec: array<vec4<real>>;
@group(0) @binding(4) var<storage, read_write> track: array<TangentTrack>;
// Last R samples of each instance, slot-major within the batch: ring[slot * instances + i].
@group(0) @binding(5) var<storage, read_write> ring: array<vec4<real>>;
// dev[(q - 1) * instances + i] (zero-initialised by wgpu).
@group(0) @binding(6) var<storage, read_write> dev: array<real>;
// Entry k: cos(Omega tau) at the start, middle and end of step k of a period.
@group(0) @binding(7) var<uniform> table: array<vec4<real>, TABLE_LEN>;

// Coefficients of a cell from its SI parameters.
fn cell_coeffs(cell: u32) -> Coeffs {
    var v: array<real, NP>;
    let base = cell * CELL_LEN;
    for (var i = 0u; i < NP; i++) {
        v[i] = cells[base + i];
    }
    return coeffs_from_params(v, cells[base + NP + 1u] != 0.0, cells[base + NP], consts[R_MU0]);
}

// J(s, e) y for the full model (MODEL.md 2.6), analytic: the derivative of `full_accel`.
// With q = jb + ga q0 the current solves j + ga k j^2 = q, so dj (1 + 2 ga k j) =
// dq - ga j^2 dk and 1 + 2 ga k j = sqrt(1 + 4 ga k q); without acceleration feedback
// j = max(jb, 0). The CPU twin (Maglev::jacobian) takes central differences instead; the two
// agree to the differences' own error (~1e-9 relative in f64), and the analytic form keeps
// the f32 build usable. At the clamp j = 0 this takes the one-sided derivative 0 where the
// difference quotient straddles the kink.
fn full_jacobian_mul(c: Coeffs, s: vec4<real>, e: Excitation, y: vec4<real>) -> vec4<real> {
    let gap = 1.0 + e.rho - s.x;
    let k = c.wm / (gap * gap);
    let dk = 2.0 * k / gap * y.x;
    let fs = spring(c, s);
    let dfs = (1.0 + 3.0 * c.al * s.z * s.z) * y.z + c.ze * y.w;
    let q0 = c.wn - fs - e.force;
    let jb = 1.0 + c.gp * (e.rho - s.x) + c.gd * (e.drho - s.y) + c.ga * e.ddrho;
    let djb = -c.gp * y.x - c.gd * y.y;
    var j = real(0.0);
    var dj = real(0.0);
    if (c.ga > 0.0) {
        let q = jb + c.ga * q0;
        if (q > 0.0) {
            let r = sqrt(1.0 + 4.0 * c.ga * k * q);
            j = 2.0 * q / (1.0 + r);
            dj = (djb - c.ga * dfs - c.ga * j * j * dk) / r;
        }
    } else if (jb > 0.0) {
        j = jb;
        dj = djb;
    }
    let dud = dk * j * j + 2.0 * k * j * dj + dfs;
    return vec4<real>(y.y, dud, y.w, -dud - quotient(dfs, c.mu, c.inv_mu));
}

// J(s, e) y, the variational right-hand side. Linearised model: the analytic Jacobian of
// Maglev::jacobian in src/model/jacobian.rs, entry for entry, times y column by column.
fn jacobian_mul(c: Coeffs, s: vec4<real>, e: Excitation, y: vec4<real>) -> vec4<real> {
    if (VARIANT == VARIANT_FULL) {
        return full_jacobian_mul(c, s, e, y);
    }
    let fv = 1.0 + 3.0 * c.al * s.z * s.z;
    let a0 = quotient(-c.kap, c.gam, c.inv_gam);
    let a1 = quotient(-c.dl, c.gam, c.inv_gam);
    let a2 = quotient(fv, c.gam, c.inv_gam);
    let a3 = quotient(c.ze, c.gam, c.inv_gam);
    let b2 = -a2 - quotient(fv, c.mu, c.inv_mu);
    let b3 = -a3 - quotient(c.ze, c.mu, c.inv_mu);
    let r1 = a0 * y.x + a1 * y.y + a2 * y.z + a3 * y.w;
    let r3 = -a0 * y.x - a1 * y.y + b2 * y.z + b3 * y.w;
    return vec4<real>(y.y, r1, y.w, r3);
}

struct Pair {
    ds: vec4<real>,
    y: vec4<real>,
}

// One RK4 step of the state and the tangent with the Jacobian at the same stage states
// (rk4_step_tangent in src/analysis/lyapunov.rs; the state part is rk4_step_table): the
// state's increment and the new tangent.
fn rk4_step_tangent(c: Coeffs, s: vec4<real>, y: vec4<real>, h: real, cs: vec4<real>) -> Pair {
    let e0 = forcing(c, cs.x);
    let e1 = forcing(c, cs.y);
    let e2 = forcing(c, cs.z);
    let half = 0.5 * h;
    let k1 = deriv(c, s, e0);
    let l1 = jacobian_mul(c, s, e0, y);
    let s2 = s + k1 * half;
    let k2 = deriv(c, s2, e1);
    let l2 = jacobian_mul(c, s2, e1, y + l1 * half);
    let s3 = s + k2 * half;
    let k3 = deriv(c, s3, e1);
    let l3 = jacobian_mul(c, s3, e1, y + l2 * half);
    let s4 = s + k3 * h;
    let k4 = deriv(c, s4, e2);
    let l4 = jacobian_mul(c, s4, e2, y + l3 * h);
    let w = h / 6.0;
    return Pair((k1 + k2 * 2.0 + k3 * 2.0 + k4) * w, y + (l1 + l2 * 2.0 + l3 * 2.0 + l4) * w);
}

// up[i] = 2^(2^i), down[i] = 2^-(2^i), by squaring (exact).
var<private> up: array<real, 10>;
var<private> down: array<real, 10>;

fn init_powers() {
    up[0] = 2.0;
    down[0] = 0.5;
    for (var i = 1u; i < SPLIT_LEVELS; i++) {
        up[i] = up[i - 1u] * up[i - 1u];
        down[i] = down[i - 1u] * down[i - 1u];
    }
}

struct Split {
    m: real,
    e: i32,
}

// x = m 2^e with m in [1, 2), for 0 < x <= REAL_MAX, by multiplications with powers of two
// only (exact): greedy binary decomposition of the exponent, downwards, then upwards with
// the top level twice (for subnormal x).
fn split(x: real) -> Split {
    var m = x;
    var e = 0i;
    for (var i = SPLIT_LEVELS; i > 0u; i--) {
        if (m >= up[i - 1u]) {
            m = m * down[i - 1u];
            e += 1i << (i - 1u);
        }
    }
    for (var i = SPLIT_LEVELS + 1u; i > 0u; i--) {
        let l = min(i - 1u, SPLIT_LEVELS - 1u);
        if (m * up[l] < 2.0) {
            m = m * up[l];
            e -= 1i << l;
        }
    }
    return Split(m, e);
}

// Euclidean norm of the tangent: sqrt(y . y) as the CPU in the f64 build (EXACT_DIV); scaled
// by the largest component in the f32 build, whose range would otherwise overflow or
// underflow for growths or contractions beyond 1e19 in one period.
fn tangent_norm(y: vec4<real>) -> real {
    if (EXACT_DIV) {
        return sqrt(dot(y, y));
    }
    let a = abs(y);
    let big = max(max(a.x, a.y), max(a.z, a.w));
    let z = y / big;
    return big * sqrt(dot(z, z));
}

// The changing part of one instance that `advance` carries.
struct Lane {
    li: u32,
    loaded: bool,
    live: bool,
    s: vec4<real>,
    y: vec4<real>,
    lo: vec4<real>,
    hi: vec4<real>,
    acc: real,
    comp: vec4<real>,
    t: TangentTrack,
}

// Cell of instance li of the batch (clamped to the batch, for lanes past its end).
fn lane_cell(li: u32) -> u32 {
    return (hd.first + min(li, hd.instances - 1u)) / hd.ics;
}

// Lane li of the batch; not `loaded` (never stored) past the batch's end or when stopped.
fn load_lane(li: u32) -> Lane {
    var l: Lane;
    l.li = li;
    if (li >= hd.instances) {
        return l;
    }
    l.t = track[li];
    l.live = l.t.status == STATUS_RUNNING;
    l.loaded = l.live;
    if (l.live) {
        let r = li * REC_LEN;
        l.s = rec[r];
        l.y = rec[r + 1u];
        l.lo = rec[r + 2u];
        l.hi = rec[r + 3u];
        l.acc = rec[r + 4u].x;
        l.comp = rec[r + 5u];
    }
    return l;
}

fn store_lane(l: Lane) {
    if (l.loaded) {
        let r = l.li * REC_LEN;
        rec[r] = l.s;
        rec[r + 1u] = l.y;
        rec[r + 2u] = l.lo;
        rec[r + 3u] = l.hi;
        rec[r + 4u] = vec4<real>(l.acc, 0.0, 0.0, 0.0);
        rec[r + 5u] = l.comp;
        track[l.li] = l.t;
    }
}

// One RK4 step (global step number `step` counted from 1) of a lane. Branch-free like the
// orbit kernel's: a stopped lane is computed but not updated; a stop freezes the lane at its
// last good state and records the code and the step.
//
// The f64 build adds the increment as the CPU does. The f32 build adds it with Kahan
// compensation: plain f32 sums leave the stroboscopic points of weakly damped orbits jittering
// above the period tolerance 1e-5 (measured: f32 agreed with the CPU on the period in 72 % of
// the non-chaotic cells of a kp x kd map, 99 % with compensation). The factor consts[R_ONE]
// (1.0, unknown to the compiler) keeps algebraic simplification from cancelling the
// compensation to zero, which lavapipe's compiler otherwise does.
fn step_lane(c: Coeffs, dt: real, l: Lane, cs: vec4<real>, step: u32) -> Lane {
    var r = l;
    let next = rk4_step_tangent(c, l.s, l.y, dt, cs);
    var s_new = l.s + next.ds;
    var comp = l.comp;
    if (!EXACT_DIV) {
        let inc = next.ds - l.comp;
        s_new = (l.s + inc) * consts[R_ONE];
        comp = (s_new - l.s) - inc;
    }
    let code = stop_code(c, s_new, 0.0);
    let stops = l.live && code != STATUS_RUNNING;
    r.t.status = select(l.t.status, code, stops);
    r.t.steps = select(l.t.steps, step, stops);
    r.live = l.live && code == STATUS_RUNNING;
    r.s = select(l.s, s_new, r.live);
    r.comp = select(l.comp, comp, r.live);
    r.y = select(l.y, next.y, r.live);
    return r;
}

// End of period p of a live lane: the tangent renormalised (a norm that is zero or not finite
// stops the lane as diverged, as the CPU's non-finite logarithm does); in the window the norm
// joins the product and the state the sample range.
fn end_period(l: Lane, p: u32) -> Lane {
    if (!l.live) {
        return l;
    }
    var r = l;
    let norm = tangent_norm(l.y);
    if (!(norm > 0.0 && norm <= REAL_MAX)) {
        r.live = false;
        r.t.status = STATUS_DIVERGED;
        r.t.steps = (p + 1u) * hd.steps_per_period;
        return r;
    }
    r.y = l.y / norm;
    if (p >= hd.transient_periods) {
        let sp = split(norm);
        var acc = l.acc * sp.m;
        var ex = l.t.exponent + sp.e;
        if (acc >= 2.0) {
            acc = acc * 0.5;
            ex += 1i;
        }
        r.acc = acc;
        r.t.exponent = ex;
        r.lo = min(l.lo, l.s);
        r.hi = max(l.hi, l.s);
    }
    return r;
}

// Folds amax(X_j - X_{j-q}) of a live lane into dev[q - 1]; X_{j-q} is in ring slot `slot`.
fn compare_lane(l: Lane, slot: u32, q: u32) {
    if (!l.live) {
        return;
    }
    let d = abs(l.s - ring[slot * hd.instances + l.li]);
    let a = max(max(d.x, d.y), max(d.z, d.w));
    let k = (q - 1u) * hd.instances + l.li;
    dev[k] = max(dev[k], a);
}

fn remember_lane(l: Lane, slot: u32) {
    if (l.live) {
        ring[slot * hd.instances + l.li] = l.s;
    }
}

// Advances LANES (1, 2 or 4) consecutive instances per invocation side by side, as the orbit
// kernel does (independent dependency chains for a latency-bound CPU adapter; GPUs use one).
@compute @workgroup_size(64)
fn advance(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let first = batch_index(wid, nwg, lid) * LANES;
    if (first >= hd.instances) {
        return;
    }
    init_powers();
    var l0 = load_lane(first);
    var l1: Lane;
    var l2: Lane;
    var l3: Lane;
    let c0 = cell_coeffs(lane_cell(first));
    var c1 = c0;
    var c2 = c0;
    var c3 = c0;
    if (LANES > 1u) {
        l1 = load_lane(first + 1u);
        c1 = cell_coeffs(lane_cell(first + 1u));
    }
    if (LANES > 2u) {
        l2 = load_lane(first + 2u);
        l3 = load_lane(first + 3u);
        c2 = cell_coeffs(lane_cell(first + 2u));
        c3 = cell_coeffs(lane_cell(first + 3u));
    }
    let two_pi = consts[R_TWO_PI];
    let n = hd.steps_per_period;
    let dt0 = step_size(c0, two_pi, n);
    let dt1 = step_size(c1, two_pi, n);
    let dt2 = step_size(c2, two_pi, n);
    let dt3 = step_size(c3, two_pi, n);
    var g = hd.step_begin;
    while (g < hd.step_end && (l0.live || l1.live || l2.live || l3.live)) {
        let p = g / n;
        let k_end = min(hd.step_end, (p + 1u) * n) - p * n;
        for (var k = g - p * n; k < k_end; k++) {
            let cs = table[k];
            let step = p * n + k + 1u;
            l0 = step_lane(c0, dt0, l0, cs, step);
            if (LANES > 1u) {
                l1 = step_lane(c1, dt1, l1, cs, step);
            }
            if (LANES > 2u) {
                l2 = step_lane(c2, dt2, l2, cs, step);
                l3 = step_lane(c3, dt3, l3, cs, step);
            }
        }
        g = p * n + k_end;
        if (k_end != n) {
            continue;
        }
        l0 = end_period(l0, p);
        l1 = end_period(l1, p);
        l2 = end_period(l2, p);
        l3 = end_period(l3, p);
        if (p < hd.transient_periods || hd.ring == 0u) {
            continue;
        }
        // Sample j: compare with the R previous ones (slots j - 1, j - 2, ... mod R), then
        // take the slot of j - R.
        let j = p - hd.transient_periods;
        let m = hd.ring;
        let own = j % m;
        var slot = own;
        for (var q = 1u; q <= min(j, m); q++) {
            slot = select(slot - 1u, m - 1u, slot == 0u);
            compare_lane(l0, slot, q);
            compare_lane(l1, slot, q);
            compare_lane(l2, slot, q);
            compare_lane(l3, slot, q);
        }
        remember_lane(l0, own);
        remember_lane(l1, own);
        remember_lane(l2, own);
        remember_lane(l3, own);
    }
    store_lane(l0);
    if (LANES > 1u) {
        store_lane(l1);
    }
    if (LANES > 2u) {
        store_lane(l2);
        store_lane(l3);
    }
}
