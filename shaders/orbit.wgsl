// requires: common.wgsl, maglev.wgsl, rk4.wgsl; provides: the entry points `advance` and
// `bin_pilot`; twin of src/analysis/orbit.rs (stroboscopic sampling: dt = T / N, one sample
// per period at forcing phase 0) and of the binning in src/sweep/mod.rs (`bin_index`).
//
// One invocation per instance (column, initial state); instance i of the run is column
// i / ics. Each dispatch advances global steps [step_begin, step_end) (at most
// MAX_STEPS_PER_DISPATCH, so no invocation reaches lavapipe's silent 65 535-iteration loop
// cap). Step g is step k = g % N of period p = g / N; after the last step of period p the
// state is sample j = p - transient_periods when p >= transient_periods. Samples j < pilot go
// to the pilot buffer (binned later by `bin_pilot` once the y range is known); the others are
// binned at once. A stopped instance keeps its last good state and is skipped afterwards.

@group(0) @binding(0) var<uniform> hd: Header;
@group(0) @binding(1) var<storage, read> consts: array<real>;
@group(0) @binding(2) var<storage, read_write> state: array<vec4<real>>;
@group(0) @binding(3) var<storage, read_write> track: array<Track>;
@group(0) @binding(4) var<storage, read_write> extent: array<vec2<real>>;
@group(0) @binding(5) var<storage, read_write> pilot: array<real>;
@group(0) @binding(6) var<storage, read_write> tail: array<real>;
@group(0) @binding(7) var<storage, read_write> hist: array<atomic<u32>>;

const WORKGROUP: u32 = 64u;

// Index of this invocation within the batch; dispatches above 65 535 workgroups fold into y.
fn batch_index(wid: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return (wid.y * nwg.x + wid.x) * WORKGROUP + lid;
}

// Coefficients of a column: the SI parameters with the swept one replaced.
fn column_coeffs(col: u32) -> Coeffs {
    var v: array<real, NP>;
    for (var i = 0u; i < NP; i++) {
        v[i] = consts[i];
    }
    v[hd.param] = axis_value(consts[R_X_LO], consts[R_X_HI], col, hd.columns);
    return coeffs_from_params(v, hd.i0_given != 0u, consts[R_I0], consts[R_MU0]);
}

// The observed quantity of a sample (Observable::value in src/sweep/mod.rs).
fn observe(c: Coeffs, s: vec4<real>) -> real {
    switch hd.observable {
        case OBS_U: { return s.x; }
        case OBS_DU: { return s.y; }
        case OBS_V: { return s.z; }
        case OBS_DV: { return s.w; }
        case OBS_X: { return c.c0 * s.x; }
        case OBS_GAP: { return c.c0 * (1.0 - s.x); }
        default: { return c.c0 * (s.x + s.z); }
    }
}

// Adds y to the density histogram of column `col`, or counts it as outside the y range.
fn bin_sample(col: u32, y: real, t: ptr<function, Track>) {
    let lo = consts[R_Y_LO];
    let hi = consts[R_Y_HI];
    if (!(y >= lo && y <= hi)) {
        (*t).out_of_range += 1u;
        return;
    }
    let b = min(u32((y - lo) * consts[R_Y_SCALE]), hd.bins - 1u);
    atomicAdd(&hist[b * hd.columns + col], 1u);
}

@compute @workgroup_size(64)
fn advance(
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
    let c = column_coeffs(col);
    let n = hd.steps_per_period;
    let dt = consts[R_TWO_PI] / c.omega / real(n);
    let pilot_stride = max(hd.pilot, 1u);
    let tail_stride = max(hd.tail, 1u);
    let tail_from = hd.samples - hd.tail;
    var s = state[li];
    var ext = extent[li];
    var k = hd.step_begin % n;
    var p = hd.step_begin / n;
    for (var g = hd.step_begin; g < hd.step_end; g++) {
        let m = R_TABLE + 2u * k;
        let next = rk4_step_table(c, s, dt, consts[m], consts[m + 1u], consts[m + 2u]);
        let code = stop_code(c, next, 0.0);
        if (code != STATUS_RUNNING) {
            t.status = code;
            t.period = p;
            break;
        }
        s = next;
        k += 1u;
        if (k == n) {
            k = 0u;
            if (p >= hd.transient_periods) {
                let j = p - hd.transient_periods;
                let y = observe(c, s);
                ext = vec2<real>(min(ext.x, y), max(ext.y, y));
                t.taken = j + 1u;
                if (j < hd.pilot) {
                    pilot[li * pilot_stride + j] = y;
                } else {
                    bin_sample(col, y, &t);
                }
                if (j >= tail_from) {
                    tail[li * tail_stride + (j - tail_from)] = y;
                }
            }
            p += 1u;
        }
    }
    state[li] = s;
    extent[li] = ext;
    track[li] = t;
}

// Bins the pilot samples of every instance once the y range is known.
@compute @workgroup_size(64)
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
    let col = (hd.first + li) / hd.ics;
    let stride = max(hd.pilot, 1u);
    let count = min(t.taken, hd.pilot);
    for (var j = 0u; j < count; j++) {
        bin_sample(col, pilot[li * stride + j], &t);
    }
    track[li] = t;
}
