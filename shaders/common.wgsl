// requires: real, LANES (precision prelude), the model library (ModelInstance,
// MODEL_INSTANCE, STATUS_RUNNING), load_column (generated helpers) and the kernel's `hd`
// header (first, instances, ics, steps_per_period, step_end); provides: Header, Track,
// Column, the consts-buffer offsets R_*, TABLE_LEN, MODE_*, STATUS_SKIP, WORKGROUP,
// batch_index, lane_column, LaneColumns, load_lane_columns and segment_end;
// twin of src/gpu/layout.rs (Header, Track, R_*, COLUMN_LEN, codes).
//
// WGSL pitfalls kept here: arrays indexed at run time must be a `var` (or storage);
// f32 arrays live in storage buffers (uniform arrays need a 16-byte stride); never call a
// transcendental on f64 (lavapipe returns garbage).

// Per-batch uniform record; must match `Header` in src/gpu/layout.rs (checked by a test).
struct Header {
    columns: u32,
    ics: u32,
    instances: u32,
    first: u32,
    steps_per_period: u32,
    transient_periods: u32,
    samples: u32,
    pilot: u32,
    tail: u32,
    bins: u32,
    observable: u32,
    step_begin: u32,
    step_end: u32,
    mode: u32,
    points: u32,
    pad0: u32,
}

// Per-instance progress; must match `Track` in src/gpu/layout.rs.
struct Track {
    status: u32,
    period: u32,
    taken: u32,
    out_of_range: u32,
}

// Offsets into the `consts` storage array: the histogram's y range, bins / (hi - lo), 1.
const R_Y_LO: u32 = 0u;
const R_Y_HI: u32 = 1u;
const R_Y_SCALE: u32 = 2u;
const R_ONE: u32 = 3u;
const R_LEN: u32 = 4u;

// Entries of the uniform forcing table (one vec4 per step of a period).
const TABLE_LEN: u32 = 2048u;

const MODE_RECORD: u32 = 0u;
const MODE_SUBTRACT: u32 = 1u;

// Status of an instance left out of a MODE_SUBTRACT run (above every model's codes).
const STATUS_SKIP: u32 = 0xffffffffu;

// Reals per column (or cell) in the `columns` array: the RK4 step, then the model's
// per-instance values (computed on the host by `model::instance_values`).
const COLUMN_LEN: u32 = MODEL_INSTANCE + 1u;

// One column's constants: its RK4 step h = T / N and its instance values q.
struct Column {
    h: real,
    q: ModelInstance,
}

// Index of this invocation within the batch (WORKGROUP, invocations per workgroup, comes
// from the generated prelude); dispatches above 65 535 workgroups fold into y.
fn batch_index(wid: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return (wid.y * nwg.x + wid.x) * WORKGROUP + lid;
}

// Column (orbit kernel) or cell (Lyapunov kernel) of instance li of the batch, clamped to
// the batch for lanes past its end.
fn lane_column(li: u32) -> u32 {
    return (hd.first + min(li, hd.instances - 1u)) / hd.ics;
}

// The constants of the LANES lanes of an invocation, whose first instance is `first`;
// lanes beyond LANES repeat the first lane's.
struct LaneColumns {
    c0: Column,
    c1: Column,
    c2: Column,
    c3: Column,
}

fn load_lane_columns(first: u32) -> LaneColumns {
    let c0 = load_column(lane_column(first));
    var r = LaneColumns(c0, c0, c0, c0);
    if (LANES > 1u) {
        r.c1 = load_column(lane_column(first + 1u));
    }
    if (LANES > 2u) {
        r.c2 = load_column(lane_column(first + 2u));
        r.c3 = load_column(lane_column(first + 3u));
    }
    return r;
}

// Where this dispatch stops in period p, as a step index within the period: the period's
// end (N) or the dispatch's, whichever comes first.
fn segment_end(p: u32) -> u32 {
    let n = hd.steps_per_period;
    return min(hd.step_end, (p + 1u) * n) - p * n;
}
