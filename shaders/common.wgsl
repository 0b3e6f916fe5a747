// requires: real (precision prelude); provides: Header, Track, the consts-buffer
// offsets R_*, status and observable codes, Coeffs, coeffs_from_params, axis_value,
// step_size, WORKGROUP, batch_index;
// twin of src/gpu/layout.rs (Header, Track, R_*, codes) and src/model/derived.rs
// (coeffs_from_params = Derived::new + Coeffs::from_derived, same operation order).
//
// WGSL pitfalls kept here: arrays indexed at run time must be a `var` (or storage);
// f32 arrays live in storage buffers (uniform arrays need a 16-byte stride); never call a
// transcendental on f64 (lavapipe returns garbage): only + - * / sqrt appear below.

// Per-batch uniform record; must match `Header` in src/gpu/layout.rs (checked by a test).
struct Header {
    columns: u32,
    ics: u32,
    instances: u32,
    first: u32,
    param: u32,
    steps_per_period: u32,
    transient_periods: u32,
    samples: u32,
    pilot: u32,
    tail: u32,
    bins: u32,
    observable: u32,
    i0_given: u32,
    step_begin: u32,
    step_end: u32,
    mode: u32,
    points: u32,
    axis_first: u32,
    axis_full: u32,
    pad: u32,
}

// Per-instance progress; must match `Track` in src/gpu/layout.rs.
struct Track {
    status: u32,
    period: u32,
    taken: u32,
    out_of_range: u32,
}

// Offsets into the `consts` storage array (SI parameters, constants, axis and y range, 1).
const NP: u32 = 21u;
const R_I0: u32 = 21u;
const R_MU0: u32 = 22u;
const R_TWO_PI: u32 = 23u;
const R_X_LO: u32 = 24u;
const R_X_HI: u32 = 25u;
const R_Y_LO: u32 = 26u;
const R_Y_HI: u32 = 27u;
const R_Y_SCALE: u32 = 28u;
const R_ONE: u32 = 29u;
const R_LEN: u32 = 30u;

// Entries of the uniform forcing table (one vec4 per step of a period).
const TABLE_LEN: u32 = 2048u;

const MODE_RECORD: u32 = 0u;
const MODE_SUBTRACT: u32 = 1u;

const STATUS_RUNNING: u32 = 0u;
const STATUS_DIVERGED: u32 = 1u;
const STATUS_CONTACT: u32 = 2u;
const STATUS_SKIP: u32 = 3u;

const OBS_U: u32 = 0u;
const OBS_DU: u32 = 1u;
const OBS_V: u32 = 2u;
const OBS_DV: u32 = 3u;
const OBS_X: u32 = 4u;
const OBS_GAP: u32 = 5u;
const OBS_Z2: u32 = 6u;

// Indices into the SI parameter array (order of PARAMS in src/model/params.rs).
const P_M1: u32 = 0u;
const P_M2: u32 = 1u;
const P_K1: u32 = 2u;
const P_K3: u32 = 3u;
const P_C: u32 = 4u;
const P_N: u32 = 5u;
const P_S: u32 = 6u;
const P_C0: u32 = 7u;
const P_G: u32 = 8u;
const P_KP: u32 = 9u;
const P_KD: u32 = 10u;
const P_KA: u32 = 11u;
const P_F0: u32 = 12u;
const P_OMEGA: u32 = 13u;
const P_CONTACT_MARGIN: u32 = 20u;

// The normalised coefficients the sweep kernel uses: the subset of `Coeffs` in
// src/model/derived.rs that the sinusoidal-force kernel needs, plus c0 (for observables) and
// 1/gam, 1/mu (for the f32 build's `quotient`).
struct Coeffs {
    gam: real,
    mu: real,
    dl: real,
    ze: real,
    kap: real,
    al: real,
    f: real,
    omega: real,
    wn: real,
    wm: real,
    gp: real,
    gd: real,
    ga: real,
    margin: real,
    c0: real,
    inv_gam: real,
    inv_mu: real,
}

// Value of column `c` of an axis: lo + (hi - lo) * c / (steps - 1); one column -> lo.
// Twin of `Axis::value` in src/sweep/mod.rs.
fn axis_value(lo: real, hi: real, c: u32, steps: u32) -> real {
    if (steps <= 1u) {
        return lo;
    }
    return lo + (hi - lo) * real(c) / real(steps - 1u);
}

// Derived quantities (MODEL.md 2.2, 2.5) and normalised coefficients (MODEL.md 3) of the SI
// values `v`; `i0_given` selects the explicit equilibrium current `i0` over the weight balance.
fn coeffs_from_params(v: array<real, NP>, i0_given: bool, i0_value: real, mu0: real) -> Coeffs {
    // Derived::new
    let w = (v[P_M1] + v[P_M2]) * v[P_G];
    let mu_n2_s = mu0 * v[P_N] * v[P_N] * v[P_S];
    let km = mu_n2_s / 4.0;
    let c0 = v[P_C0];
    var i0 = i0_value;
    if (!i0_given) {
        i0 = 2.0 * c0 * sqrt(w / mu_n2_s);
    }
    let ki = 2.0 * km * i0 / (c0 * c0);
    let kc = 2.0 * km * i0 * i0 / (c0 * c0 * c0);
    let me = v[P_M1] + ki * v[P_KA];
    let de = ki * v[P_KD];
    let ke = ki * v[P_KP] - kc;
    let w0 = sqrt(v[P_K1] / v[P_M1]);
    // Coeffs::from_derived
    let m1 = v[P_M1];
    let k1 = v[P_K1];
    let k1c0 = k1 * c0;
    var c: Coeffs;
    c.gam = me / m1;
    c.mu = v[P_M2] / m1;
    c.dl = de / (m1 * w0);
    c.ze = v[P_C] / (m1 * w0);
    c.kap = ke / k1;
    c.al = v[P_K3] * c0 * c0 / k1;
    c.f = v[P_F0] / k1c0;
    c.omega = v[P_OMEGA];
    c.wn = w / k1c0;
    c.wm = km * i0 * i0 / (c0 * c0) / k1c0;
    c.gp = v[P_KP] * c0 / i0;
    c.gd = v[P_KD] * c0 * w0 / i0;
    c.ga = v[P_KA] * c0 * w0 * w0 / i0;
    c.margin = v[P_CONTACT_MARGIN] / c0;
    c.c0 = c0;
    c.inv_gam = 1.0 / c.gam;
    c.inv_mu = 1.0 / c.mu;
    return c;
}

// The RK4 step T / N of a period of the forcing: 2 pi / Omega / N (Coeffs::period() / N in
// src/analysis/orbit.rs, same operations).
fn step_size(c: Coeffs, two_pi: real, n: u32) -> real {
    return two_pi / c.omega / real(n);
}

// Invocations per workgroup (WORKGROUP in src/gpu/kernel.rs).
const WORKGROUP: u32 = 64u;

// Index of this invocation within the batch; dispatches above 65 535 workgroups fold into y.
fn batch_index(wid: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return (wid.y * nwg.x + wid.x) * WORKGROUP + lid;
}
