// requires: common.wgsl (Column, load_lane_columns, R_ONE, STATUS_*, batch_index), rk4.wgsl's
// conventions, the model library (model_rhs_tangent, model_stop), the ModelState helpers
// with load_/store_rec and load_/store_ring, LANES (prelude); provides: LyapHeader,
// TangentTrack and the entry point `advance`.
// Twin of src/analysis/tangent.rs (`Tangent::step`, and `run` with one tangent
// vector: renormalised at the end of every period, log-growths summed over the `samples`
// periods after the transient) and of src/analysis/period.rs (`detect_period`, streamed as
// below); host side in src/gpu/lyapunov/.
//
// Instance i of the batch is cell (first + i) / ics, initial state (first + i) % ics. Each
// dispatch advances global steps [step_begin, step_end): step g is step k = g % N of period
// p = g / N, from model time g h. At the end of period p the tangent y is renormalised;
// when p >= transient_periods the state is stroboscopic sample j = p - transient_periods.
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
// SPLIT_LEVELS in `init_powers`; the host sizes the chunk so that this stays below 30 000
// (`max_steps_per_dispatch` in src/gpu/lyapunov/mod.rs). The model's code and the
// generated helpers hold no loops.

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

// Reals per instance in `rec`: state, tangent, lo, hi, the compensation of the state's
// running sum (f32 build), MODEL_STATES each, then acc.
const REC_LEN: u32 = 5u * MODEL_STATES + 1u;
// Levels of the exact power-of-two split: 2^(2^SPLIT_LEVELS) exceeds REAL_MAX.
const SPLIT_LEVELS: u32 = select(7u, 10u, EXACT_DIV);

@group(0) @binding(0) var<uniform> hd: LyapHeader;
@group(0) @binding(1) var<storage, read> consts: array<real>;
// Per cell: the RK4 step and the model's instance values (`Column`).
@group(0) @binding(2) var<storage, read> columns: array<real>;
@group(0) @binding(3) var<storage, read_write> rec: array<real>;
@group(0) @binding(4) var<storage, read_write> track: array<TangentTrack>;
// Last R samples of each instance, slot-major within the batch: the state of slot `slot`
// of instance i at (slot * instances + i) * MODEL_STATES.
@group(0) @binding(5) var<storage, read_write> ring: array<real>;
// dev[(q - 1) * instances + i] (zero-initialised by wgpu).
@group(0) @binding(6) var<storage, read_write> dev: array<real>;
// Entry k: cos (sin) of the forcing phase at the start, middle and end of step k.
@group(0) @binding(7) var<uniform> cos_table: array<vec4<real>, TABLE_LEN>;
@group(0) @binding(8) var<uniform> sin_table: array<vec4<real>, TABLE_LEN>;

struct Pair {
    ds: ModelState,
    y: ModelState,
}

// One RK4 step of the state and the tangent with the Jacobian at the same stage states
// (`Tangent::step` in src/analysis/tangent.rs; the state part is rk4_increment): the
// state's increment and the new tangent.
fn rk4_step_tangent(q: ModelInstance, s: ModelState, y: ModelState, t: real, h: real, c: vec4<real>, sn: vec4<real>) -> Pair {
    let half = 0.5 * h;
    let f1 = model_rhs_tangent(q, s, t, c.x, sn.x, y);
    let f2 = model_rhs_tangent(q, state_axpy(s, f1[0], half), t + half, c.y, sn.y, state_axpy(y, f1[1], half));
    let f3 = model_rhs_tangent(q, state_axpy(s, f2[0], half), t + half, c.y, sn.y, state_axpy(y, f2[1], half));
    let f4 = model_rhs_tangent(q, state_axpy(s, f3[0], h), t + h, c.z, sn.z, state_axpy(y, f3[1], h));
    let w = h / 6.0;
    return Pair(state_rk4(f1[0], f2[0], f3[0], f4[0], w), state_add(y, state_rk4(f1[1], f2[1], f3[1], f4[1], w)));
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
fn tangent_norm(y: ModelState) -> real {
    if (EXACT_DIV) {
        return sqrt(state_dot(y));
    }
    let big = state_amax(y);
    let z = state_div(y, big);
    return big * sqrt(state_dot(z));
}

// The changing part of one instance that `advance` carries.
struct Lane {
    li: u32,
    loaded: bool,
    live: bool,
    s: ModelState,
    y: ModelState,
    lo: ModelState,
    hi: ModelState,
    acc: real,
    comp: ModelState,
    t: TangentTrack,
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
        l.s = load_rec(r);
        l.y = load_rec(r + MODEL_STATES);
        l.lo = load_rec(r + 2u * MODEL_STATES);
        l.hi = load_rec(r + 3u * MODEL_STATES);
        l.comp = load_rec(r + 4u * MODEL_STATES);
        l.acc = rec[r + 5u * MODEL_STATES];
    }
    return l;
}

fn store_lane(l: Lane) {
    if (l.loaded) {
        let r = l.li * REC_LEN;
        store_rec(r, l.s);
        store_rec(r + MODEL_STATES, l.y);
        store_rec(r + 2u * MODEL_STATES, l.lo);
        store_rec(r + 3u * MODEL_STATES, l.hi);
        store_rec(r + 4u * MODEL_STATES, l.comp);
        rec[r + 5u * MODEL_STATES] = l.acc;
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
fn step_lane(col: Column, l: Lane, step: u32, c: vec4<real>, sn: vec4<real>) -> Lane {
    var r = l;
    let t = real(step - 1u) * col.h;
    let next = rk4_step_tangent(col.q, l.s, l.y, t, col.h, c, sn);
    var s_new = state_add(l.s, next.ds);
    var comp = l.comp;
    if (!EXACT_DIV) {
        let inc = state_sub(next.ds, l.comp);
        s_new = state_scale(state_add(l.s, inc), consts[R_ONE]);
        comp = state_sub(state_sub(s_new, l.s), inc);
    }
    let code = model_stop(col.q, s_new, t + col.h, c.z, sn.z);
    let stops = l.live && code != STATUS_RUNNING;
    r.t.status = select(l.t.status, code, stops);
    r.t.steps = select(l.t.steps, step, stops);
    r.live = l.live && code == STATUS_RUNNING;
    r.s = state_select(l.s, s_new, r.live);
    r.comp = state_select(l.comp, comp, r.live);
    r.y = state_select(l.y, next.y, r.live);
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
    r.y = state_div(l.y, norm);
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
        r.lo = state_min(l.lo, l.s);
        r.hi = state_max(l.hi, l.s);
    }
    return r;
}

// Folds amax(X_j - X_{j-q}) of a live lane into dev[q - 1]; X_{j-q} is in ring slot `slot`.
fn compare_lane(l: Lane, slot: u32, q: u32) {
    if (!l.live) {
        return;
    }
    let a = state_amax(state_sub(l.s, load_ring((slot * hd.instances + l.li) * MODEL_STATES)));
    let k = (q - 1u) * hd.instances + l.li;
    dev[k] = max(dev[k], a);
}

fn remember_lane(l: Lane, slot: u32) {
    if (l.live) {
        store_ring((slot * hd.instances + l.li) * MODEL_STATES, l.s);
    }
}

// Advances LANES (1, 2 or 4) consecutive instances per invocation side by side, as the orbit
// kernel does (independent dependency chains for a latency-bound CPU adapter; GPUs use one).
@compute @workgroup_size(WORKGROUP)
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
    if (LANES > 1u) {
        l1 = load_lane(first + 1u);
    }
    if (LANES > 2u) {
        l2 = load_lane(first + 2u);
        l3 = load_lane(first + 3u);
    }
    let cols = load_lane_columns(first);
    let n = hd.steps_per_period;
    var g = hd.step_begin;
    while (g < hd.step_end && (l0.live || l1.live || l2.live || l3.live)) {
        let p = g / n;
        let k_end = segment_end(p);
        for (var k = g - p * n; k < k_end; k++) {
            let c = cos_table[k];
            let sn = sin_table[k];
            let step = p * n + k + 1u;
            l0 = step_lane(cols.c0, l0, step, c, sn);
            if (LANES > 1u) {
                l1 = step_lane(cols.c1, l1, step, c, sn);
            }
            if (LANES > 2u) {
                l2 = step_lane(cols.c2, l2, step, c, sn);
                l3 = step_lane(cols.c3, l3, step, c, sn);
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
