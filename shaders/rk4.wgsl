// requires: real, Coeffs (common.wgsl), Excitation, deriv (maglev.wgsl);
// provides: rk4_step_table; twin of `rk4_step_table` in src/integrate/rk4.rs
// (same operations in the same order).

// Excitation of the sinusoidal force alone, f cos(Omega tau), from a tabulated cosine.
fn forcing(c: Coeffs, cosine: real) -> Excitation {
    return Excitation(c.f * cosine, 0.0, 0.0, 0.0);
}

// One RK4 step of size h with cos(Omega tau) at the start, middle and end of the step given.
fn rk4_step_table(c: Coeffs, s: vec4<real>, h: real, cos0: real, cos1: real, cos2: real) -> vec4<real> {
    let e0 = forcing(c, cos0);
    let e1 = forcing(c, cos1);
    let e2 = forcing(c, cos2);
    let half = 0.5 * h;
    let k1 = deriv(c, s, e0);
    let k2 = deriv(c, s + k1 * half, e1);
    let k3 = deriv(c, s + k2 * half, e1);
    let k4 = deriv(c, s + k3 * h, e2);
    return s + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
}
