// requires: real, the model library (ModelInstance, ModelState, model_rhs), the ModelState
// helpers (src/gpu/shader.rs); provides: rk4_increment; twin of `rk4_step_flow` in
// src/integrate/rk4.rs (same operations in the same order).

// The increment (k1 + 2 k2 + 2 k3 + k4) h/6 of one RK4 step of size h from (t, s); `c`
// and `sn` hold cos and sin of the forcing phase at the start (x), the middle (y) and the
// end (z) of the step.
fn rk4_increment(q: ModelInstance, s: ModelState, t: real, h: real, c: vec4<real>, sn: vec4<real>) -> ModelState {
    let half = 0.5 * h;
    let k1 = model_rhs(q, s, t, c.x, sn.x);
    let k2 = model_rhs(q, state_axpy(s, k1, half), t + half, c.y, sn.y);
    let k3 = model_rhs(q, state_axpy(s, k2, half), t + half, c.y, sn.y);
    let k4 = model_rhs(q, state_axpy(s, k3, h), t + h, c.z, sn.z);
    return state_rk4(k1, k2, k3, k4, h / 6.0);
}
