//! Map chunks: the [`CellResult`]s of a range of cells, as bytes.

use super::store::{Reader, Writer};
use crate::analysis::lyapunov::Class;
use crate::engine::CellResult;

/// The payload of `cells`: per cell the exponent (1/tau, 1/s), class, attractors, escapes.
pub fn encode(cells: &[CellResult]) -> Vec<u8> {
    let mut w = Writer::default();
    w.u64(cells.len() as u64);
    for c in cells {
        w.f64(c.lle);
        w.f64(c.lle_per_s);
        let (code, k) = match c.class {
            Class::Period(k) => (0, k as u32),
            Class::Chaotic => (1, 0),
            Class::QuasiPeriodic => (2, 0),
            Class::LongPeriod => (3, 0),
            Class::Diverged => (4, 0),
            Class::Contact => (5, 0),
        };
        w.u32(code);
        w.u32(k);
        w.u64(c.attractors as u64);
        w.u64(c.escaped as u64);
    }
    w.0
}

/// Reads what [`encode`] wrote.
pub fn decode(bytes: &[u8]) -> Result<Vec<CellResult>, String> {
    let mut r = Reader(bytes);
    let n = r.u64()? as usize;
    if n > bytes.len() / 40 {
        return Err("more cells than the payload holds".into());
    }
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let (lle, lle_per_s) = (r.f64()?, r.f64()?);
        let (code, k) = (r.u32()?, r.u32()?);
        let class = match code {
            0 => Class::Period(k as usize),
            1 => Class::Chaotic,
            2 => Class::QuasiPeriodic,
            3 => Class::LongPeriod,
            4 => Class::Diverged,
            5 => Class::Contact,
            c => return Err(format!("unknown class code {c}")),
        };
        out.push(CellResult {
            lle,
            lle_per_s,
            class,
            attractors: r.u64()? as usize,
            escaped: r.u64()? as usize,
        });
    }
    match r.done() {
        true => Ok(out),
        false => Err("payload longer than its contents".into()),
    }
}
