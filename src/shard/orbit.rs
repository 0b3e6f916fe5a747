//! Diagram chunks: the [`OrbitResult`] of a range of columns, as bytes and joined back into
//! the result of the whole axis.

use super::store::{Reader, Writer};
use crate::sweep::{OrbitResult, Status};

/// A diagram's result over some columns and, with `--points`, every instance's
/// stroboscopic states (oldest first, the model's states one after another).
pub type Columns = (OrbitResult, Option<Vec<Vec<f64>>>);

/// The payload of `r` (a run of some columns): the histogram, then per instance its status,
/// counters, extent and tail, then the instance-steps, then whether points follow and, if
/// so, per instance their count and values.
pub fn encode((r, points): &Columns) -> Vec<u8> {
    let mut w = Writer::default();
    w.u32(r.columns);
    w.u32(r.ics as u32);
    w.u32(r.bins);
    r.histogram.iter().for_each(|&c| w.u32(c));
    for i in 0..r.status.len() {
        // The model's status code (0 ok, 1 diverged, 2.. its events: 2 is the maglev rail
        // contact that shards of older versions wrote as 2, too).
        let st = r.status[i];
        w.u32(st.code());
        w.u32(st.stopped_in().unwrap_or(0));
        w.u32(r.samples_taken[i]);
        w.u32(r.out_of_range[i]);
        let (has, (lo, hi)) = (r.extent[i].is_some(), r.extent[i].unwrap_or((0.0, 0.0)));
        w.u32(has as u32);
        w.f64(lo);
        w.f64(hi);
        w.u32(r.tail[i].len() as u32);
        r.tail[i].iter().for_each(|&y| w.f64(y));
    }
    w.u64(r.steps);
    w.u32(points.is_some() as u32);
    for states in points.iter().flatten() {
        w.u64(states.len() as u64);
        states.iter().for_each(|&v| w.f64(v));
    }
    w.0
}

/// Reads what [`encode`] wrote, with the diagram's `y_range`.
pub fn decode(bytes: &[u8], y_range: (f64, f64)) -> Result<Columns, String> {
    let mut r = Reader(bytes);
    let (columns, ics, bins) = (r.u32()?, r.u32()? as usize, r.u32()?);
    let cells = bins as usize * columns as usize;
    // Every histogram cell takes 4 bytes and every instance at least 40.
    if cells > bytes.len() / 4 || columns as usize * ics > bytes.len() / 40 {
        return Err("sizes larger than the payload".into());
    }
    let histogram = (0..cells).map(|_| r.u32()).collect::<Result<Vec<_>, _>>()?;
    let n = columns as usize * ics;
    let mut out = no_instances(columns, ics, bins, histogram, y_range, n);
    for _ in 0..n {
        let (code, period) = (r.u32()?, r.u32()?);
        out.status.push(Status::from_code(code, period));
        out.samples_taken.push(r.u32()?);
        out.out_of_range.push(r.u32()?);
        let (has, lo, hi) = (r.u32()?, r.f64()?, r.f64()?);
        out.extent.push((has != 0).then_some((lo, hi)));
        let len = r.u32()? as usize;
        out.tail
            .push((0..len).map(|_| r.f64()).collect::<Result<Vec<_>, _>>()?);
    }
    out.steps = r.u64()?;
    let points = match r.u32()? {
        0 => None,
        _ => {
            let mut all = Vec::with_capacity(n);
            for _ in 0..n {
                let len = r.u64()? as usize;
                if len > bytes.len() / 8 {
                    return Err("more points than the payload holds".into());
                }
                all.push((0..len).map(|_| r.f64()).collect::<Result<Vec<_>, _>>()?);
            }
            Some(all)
        }
    };
    match r.done() {
        true => Ok((out, points)),
        false => Err("payload longer than its contents".into()),
    }
}

/// The result (and points) of the whole axis from those of consecutive column ranges, in
/// order (the same y range, bins and initial states in each; points in all or none).
pub fn join_columns(parts: Vec<Columns>) -> Columns {
    let mut results = Vec::with_capacity(parts.len());
    let mut points = Some(Vec::new());
    for (r, p) in parts {
        results.push(r);
        points = points.zip(p).map(|(mut all, p)| {
            all.extend(p);
            all
        });
    }
    (join(results), points)
}

/// The result of the whole axis from the results of consecutive column ranges, in order
/// (the same y range, bins and initial states in each).
pub fn join(parts: Vec<OrbitResult>) -> OrbitResult {
    let columns: u32 = parts.iter().map(|p| p.columns).sum();
    let first = &parts[0];
    let (bins, ics, y_range) = (first.bins, first.ics, first.y_range);
    let mut histogram = Vec::with_capacity(bins as usize * columns as usize);
    for row in 0..bins as usize {
        for p in &parts {
            let w = p.columns as usize;
            histogram.extend_from_slice(&p.histogram[row * w..(row + 1) * w]);
        }
    }
    let n = parts.iter().map(|p| p.status.len()).sum();
    let mut out = no_instances(columns, ics, bins, histogram, y_range, n);
    for p in parts {
        out.status.extend(p.status);
        out.samples_taken.extend(p.samples_taken);
        out.out_of_range.extend(p.out_of_range);
        out.extent.extend(p.extent);
        out.tail.extend(p.tail);
        out.steps += p.steps;
    }
    out
}

/// A result with `histogram` and no per-instance records yet, with room for `n`.
fn no_instances(
    columns: u32,
    ics: usize,
    bins: u32,
    histogram: Vec<u32>,
    y_range: (f64, f64),
    n: usize,
) -> OrbitResult {
    OrbitResult {
        columns,
        ics,
        bins,
        histogram,
        by_direction: None,
        y_range,
        status: Vec::with_capacity(n),
        samples_taken: Vec::with_capacity(n),
        out_of_range: Vec::with_capacity(n),
        extent: Vec::with_capacity(n),
        tail: Vec::with_capacity(n),
        steps: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the model status codes (0 ok, 1 diverged, 2.. events in file order), which
    /// older shards wrote too (2 was the maglev rail contact, the full model's first event).
    #[test]
    fn statuses_round_trip_as_the_models_codes() {
        let status = vec![
            Status::Ok,
            Status::Diverged { period: 4 },
            Status::Event { code: 2, period: 1 },
            Status::Event { code: 3, period: 5 },
        ];
        let r = OrbitResult {
            columns: 2,
            ics: 2,
            bins: 1,
            histogram: vec![3, 0],
            by_direction: None,
            y_range: (0.0, 1.0),
            status: status.clone(),
            samples_taken: vec![6, 4, 1, 5],
            out_of_range: vec![0; 4],
            extent: vec![None; 4],
            tail: vec![vec![]; 4],
            steps: 9,
        };
        let bytes = encode(&(r.clone(), None));
        // The third instance's status (after the 3 header words, 2 histogram cells and two
        // instances of 10 words each: 6 u32, 2 f64, no tail) is code 2, period 1.
        let word = |k: usize| u32::from_le_bytes(bytes[4 * k..4 * k + 4].try_into().unwrap());
        let third = 3 + 2 + 2 * 10;
        assert_eq!((word(third), word(third + 1)), (2, 1));
        let (back, points) = decode(&bytes, (0.0, 1.0)).unwrap();
        assert_eq!((back, points), (r, None));
    }
}
