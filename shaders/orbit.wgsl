// requires: common.wgsl, rk4.wgsl, the model library (model_stop, model_observables,
// STATUS_*), the ModelState helpers with load_state/store_state, LANES (prelude); provides
// the entry points `advance` and `bin_pilot`; twin of the CPU sweep (`model_steps` in
// src/analysis/orbit.rs: dt = T / N, one sample per period at forcing phase 0) and of the
// binning in src/sweep/ (`bin_index`).
//
// Instance i of the run is column i / ics, initial state i % ics. Each dispatch advances
// global steps [step_begin, step_end): step g is step k = g % N of period p = g / N, from
// model time g h. After the last step of period p the state is sample j = p -
// transient_periods when p >= transient_periods. Samples j < pilot go to the pilot buffer
// (binned by `bin_pilot` once the y range is known); the others are binned at once. A
// stopped instance keeps its last good state and its status, and is skipped afterwards.
// Samples of stopped instances are never drawn: `bin_pilot` skips them, and the host runs
// those that stopped later again in MODE_SUBTRACT, which takes their samples back out.
// With `hd.points` set (`--points`) every sample's state is also stored in `points`
// (instance-major, `samples` states per instance); unset, the buffer is a placeholder and
// the only cost is one uniform test per sample.
//
// Loop cap: lavapipe silently ends every loop after 65 535 iterations per invocation, all
// loops counted. Per dispatch an invocation runs at most MAX_STEPS_PER_DISPATCH (24 000)
// inner iterations and one outer iteration per period touched (<= 24 000 / 4 + 1): about
// 30 001 in all. The model's code and the generated helpers hold no loops.

@group(0) @binding(0) var<uniform> hd: Header;
@group(0) @binding(1) var<storage, read> consts: array<real>;
// Per column: the RK4 step and the model's instance values (`Column`).
@group(0) @binding(2) var<storage, read> columns: array<real>;
// MODEL_STATES reals per instance.
@group(0) @binding(3) var<storage, read_write> state: array<real>;
@group(0) @binding(4) var<storage, read_write> track: array<Track>;
@group(0) @binding(5) var<storage, read_write> extent: array<vec2<real>>;
@group(0) @binding(6) var<storage, read_write> pilot: array<real>;
@group(0) @binding(7) var<storage, read_write> tail: array<real>;
@group(0) @binding(8) var<storage, read_write> hist: array<atomic<u32>>;
// Entry k: cos (sin) of the forcing phase at the start, middle and end of step k of a
// period (uniform: all invocations read the same entry; ~20 % faster than a storage array
// on lavapipe; a model that reads no sine loads nothing from sin_table).
@group(0) @binding(9) var<uniform> cos_table: array<vec4<real>, TABLE_LEN>;
@group(0) @binding(10) var<uniform> sin_table: array<vec4<real>, TABLE_LEN>;
// With `hd.points`: MODEL_STATES reals per sample, `samples` samples per instance.
@group(0) @binding(11) var<storage, read_write> points: array<real>;

// The observed quantity of a sample at time t, forcing phase 0 (`OrbitMeasure`'s
// observable, an index into the model's observables).
fn observe(c: Column, s: ModelState, t: real) -> real {
    var o = model_observables(c.q, s, t, 1.0, 0.0);
    return o[hd.observable];
}

// Adds y to the density histogram of column `col` (takes it back out in MODE_SUBTRACT);
// returns 1 when y lies outside the y range (not binned), else 0.
fn bin_sample(col: u32, y: real) -> u32 {
    let lo = consts[R_Y_LO];
    let hi = consts[R_Y_HI];
    if (!(y >= lo && y <= hi)) {
        return 1u;
    }
    let b = min(u32((y - lo) * consts[R_Y_SCALE]), hd.bins - 1u);
    if (hd.mode == MODE_SUBTRACT) {
        atomicSub(&hist[b * hd.columns + col], 1u);
    } else {
        atomicAdd(&hist[b * hd.columns + col], 1u);
    }
    return 0u;
}

// The changing part of one instance that `advance` carries (its constants, the Column,
// stay in `let`s).
struct Lane {
    li: u32,
    loaded: bool,
    live: bool,
    s: ModelState,
    t: Track,
    ext: vec2<real>,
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
        l.s = load_state(li * MODEL_STATES);
        l.ext = extent[li];
    }
    return l;
}

// One RK4 step of a lane from time t with the step's forcing values c (cosines) and sn
// (sines) at its start, middle and end. Branch-free (a stopped lane is computed but not updated) so that the
// lanes' dependency chains overlap in the inner loop; a stop freezes the lane at its last
// good state and records the stop code.
fn step_lane(col: Column, l: Lane, t: real, c: vec4<real>, sn: vec4<real>) -> Lane {
    var r = l;
    let next = state_add(l.s, rk4_increment(col.q, l.s, t, col.h, c, sn));
    let code = model_stop(col.q, next, t + col.h, c.z, sn.z);
    r.t.status = select(l.t.status, code, l.live && code != STATUS_RUNNING);
    r.live = l.live && code == STATUS_RUNNING;
    r.s = state_select(l.s, next, r.live);
    return r;
}

// After a period segment: a lane live before it (`was_live`) and stopped now stopped in p.
fn mark_stop(l: Lane, was_live: bool, p: u32) -> Lane {
    var r = l;
    if (was_live && !l.live) {
        r.t.period = p;
    }
    return r;
}

// Records sample j of a live lane: extremes, pilot or histogram, tail, and with `hd.points`
// its state. In MODE_SUBTRACT every sample (the pilot's too: the range is known by then)
// leaves the histogram again.
fn sample_lane(c: Column, l: Lane, j: u32, t: real) -> Lane {
    if (!l.live) {
        return l;
    }
    var r = l;
    let y = observe(c, l.s, t);
    r.ext = vec2<real>(min(l.ext.x, y), max(l.ext.y, y));
    r.t.taken = j + 1u;
    if (j < hd.pilot && hd.mode == MODE_RECORD) {
        pilot[l.li * max(hd.pilot, 1u) + j] = y;
    } else {
        r.t.out_of_range += bin_sample(lane_column(l.li), y);
    }
    let tail_from = hd.samples - hd.tail;
    if (j >= tail_from) {
        tail[l.li * max(hd.tail, 1u) + (j - tail_from)] = y;
    }
    if (hd.points != 0u && hd.mode == MODE_RECORD) {
        store_points((l.li * hd.samples + j) * MODEL_STATES, l.s);
    }
    return r;
}

fn store_lane(l: Lane) {
    if (l.loaded) {
        store_state(l.li * MODEL_STATES, l.s);
        extent[l.li] = l.ext;
        track[l.li] = l.t;
    }
}

// Advances LANES (1, 2 or 4) consecutive instances per invocation side by side: the lanes
// are independent dependency chains, which a latency-bound CPU adapter such as lavapipe
// overlaps (GPUs hide latency with threads and use one lane). The inner loop holds the RK4
// steps of one period segment and nothing else; sampling happens between segments (this
// structure was ~2x faster on lavapipe than sampling inside the step loop).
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
        let was = vec4<bool>(l0.live, l1.live, l2.live, l3.live);
        for (var k = g - p * n; k < k_end; k++) {
            let c = cos_table[k];
            let sn = sin_table[k];
            let step = real(p * n + k);
            l0 = step_lane(cols.c0, l0, step * cols.c0.h, c, sn);
            if (LANES > 1u) {
                l1 = step_lane(cols.c1, l1, step * cols.c1.h, c, sn);
            }
            if (LANES > 2u) {
                l2 = step_lane(cols.c2, l2, step * cols.c2.h, c, sn);
                l3 = step_lane(cols.c3, l3, step * cols.c3.h, c, sn);
            }
        }
        g = p * n + k_end;
        l0 = mark_stop(l0, was.x, p);
        l1 = mark_stop(l1, was.y, p);
        l2 = mark_stop(l2, was.z, p);
        l3 = mark_stop(l3, was.w, p);
        if (k_end == n && p >= hd.transient_periods) {
            let j = p - hd.transient_periods;
            let end = real((p + 1u) * n);
            l0 = sample_lane(cols.c0, l0, j, end * cols.c0.h);
            if (LANES > 1u) {
                l1 = sample_lane(cols.c1, l1, j, end * cols.c1.h);
            }
            if (LANES > 2u) {
                l2 = sample_lane(cols.c2, l2, j, end * cols.c2.h);
                l3 = sample_lane(cols.c3, l3, j, end * cols.c3.h);
            }
        }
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

// Bins the pilot samples of every instance still running once the y range is known.
@compute @workgroup_size(WORKGROUP)
fn bin_pilot(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let li = batch_index(wid, nwg, lid);
    if (li >= hd.instances) {
        return;
    }
    var t = track[li];
    if (t.status != STATUS_RUNNING) {
        return;
    }
    let col = (hd.first + li) / hd.ics;
    let stride = max(hd.pilot, 1u);
    let count = min(t.taken, hd.pilot);
    for (var j = 0u; j < count; j++) {
        t.out_of_range += bin_sample(col, pilot[li * stride + j]);
    }
    track[li] = t;
}
