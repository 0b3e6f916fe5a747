// requires: real, REAL_MAX, VARIANT, EXACT_DIV (precision prelude), Coeffs, STATUS_* (common.wgsl);
// provides: Excitation, spring, accel, full_accel, deriv, stop_code, DIVERGENCE_BOUND;
// twin of src/model/maglev.rs (both variants, same formulas in the same operation order).
//
// State s = (u, u', v, v') as vec4: s.x = u, s.y = u', s.z = v, s.w = v'.

const VARIANT_LINEARIZED: u32 = 0u;
const VARIANT_FULL: u32 = 1u;

// Divergence bound on |u| and |v| (DIVERGENCE_BOUND in src/model/maglev.rs).
const DIVERGENCE_BOUND: real = 1e4;

// Normalised inputs at one instant (Excitation in src/model/maglev.rs).
struct Excitation {
    force: real,
    rho: real,
    drho: real,
    ddrho: real,
}

// x / d, as in src/model/maglev.rs, when EXACT_DIV (the f64 build); x * inv with
// inv = 1 / d precomputed per column otherwise (the f32 build: one more rounding, far below
// f32's own error, and ~15 % faster on lavapipe).
fn quotient(x: real, d: real, inv: real) -> real {
    if (EXACT_DIV) {
        return x / d;
    }
    return x * inv;
}

// Spring-plus-damper force ze v' + v + al v^3 (Maglev::spring).
fn spring(c: Coeffs, s: vec4<real>) -> real {
    return c.ze * s.w + s.z + c.al * s.z * s.z * s.z;
}

// Full model (MODEL.md 2.6): (u'', current) with the implicit acceleration feedback solved
// exactly and the unipolar clamp (Maglev::full_accel).
fn full_accel(c: Coeffs, s: vec4<real>, e: Excitation, fs: real) -> vec2<real> {
    let gap = 1.0 + e.rho - s.x;
    let k = c.wm / (gap * gap);
    let q0 = c.wn - fs - e.force;
    let jb = 1.0 + c.gp * (e.rho - s.x) + c.gd * (e.drho - s.y) + c.ga * e.ddrho;
    var j: real;
    if (c.ga > 0.0) {
        let q = jb + c.ga * q0;
        if (q <= 0.0) {
            j = 0.0;
        } else {
            j = 2.0 * q / (1.0 + sqrt(1.0 + 4.0 * c.ga * k * q));
        }
    } else {
        j = max(jb, 0.0);
    }
    return vec2<real>(k * j * j - q0, j);
}

// (u'', v'', current) for state s under excitation e (Maglev::accel).
fn accel(c: Coeffs, s: vec4<real>, e: Excitation) -> vec3<real> {
    let fs = spring(c, s);
    var ud: real;
    var current: real;
    if (VARIANT == VARIANT_LINEARIZED) {
        let drive = e.force + c.kap * e.rho + c.dl * e.drho + (c.gam - 1.0) * e.ddrho;
        ud = quotient(drive - c.dl * s.y - c.kap * s.x + fs, c.gam, c.inv_gam);
        current = 1.0 + c.gp * (e.rho - s.x) + c.gd * (e.drho - s.y) + c.ga * (e.ddrho - ud);
    } else {
        let a = full_accel(c, s, e, fs);
        ud = a.x;
        current = a.y;
    }
    return vec3<real>(ud, -ud - quotient(fs, c.mu, c.inv_mu), current);
}

// Time derivative of the state (Maglev::deriv).
fn deriv(c: Coeffs, s: vec4<real>, e: Excitation) -> vec4<real> {
    let a = accel(c, s, e);
    return vec4<real>(s.y, a.x, s.w, a.y);
}

// STATUS_DIVERGED for a non-finite state or |u|, |v| above the bound, STATUS_CONTACT when the
// full model's gap 1 + rho - u is at or below the margin, else STATUS_RUNNING (Maglev::stop).
// The comparisons are written so that NaN fails them: |x| <= REAL_MAX is the finiteness test.
fn stop_code(c: Coeffs, s: vec4<real>, rho: real) -> u32 {
    let a = abs(s);
    if (!(a.x <= DIVERGENCE_BOUND && a.z <= DIVERGENCE_BOUND && a.y <= REAL_MAX && a.w <= REAL_MAX)) {
        return STATUS_DIVERGED;
    }
    if (VARIANT == VARIANT_FULL && 1.0 + rho - s.x <= c.margin) {
        return STATUS_CONTACT;
    }
    return STATUS_RUNNING;
}
