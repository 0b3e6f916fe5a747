//! Executing a GPU orbit run: chunked dispatches, the pilot range, the subtraction of
//! stopped instances and the readback into an `OrbitResult`.

use super::plan::{Run, EXTENT, POINTS, STATE, TAIL, TRACK};
use super::{ADVANCE, BIN_PILOT};
use crate::error::Result;
use crate::gpu::kernel::{decode, Batch, Shape};
use crate::gpu::layout::{Header, Track, MODE_SUBTRACT, STATUS_RUNNING, STATUS_SKIP};
use crate::sweep::{auto_range, OrbitResult, Progress, Status};

impl Run<'_> {
    /// One dispatch of `pipeline` (a kernel of `shape`) with `header` over every
    /// batch for global steps [begin, end).
    fn dispatch(
        &self,
        pipeline: &wgpu::ComputePipeline,
        shape: Shape,
        header: Header,
        begin: u32,
        end: u32,
    ) -> Result<()> {
        self.batches.dispatch(self.ctx, pipeline, shape, |b| {
            with_batch(header, b, begin, end)
        })
    }

    fn read_per_instance(&self, k: usize) -> Result<Vec<u8>> {
        self.batches.read(self.ctx, k)
    }

    fn tracks(&self) -> Result<Vec<Track>> {
        Ok(bytemuck::pod_collect_to_vec(
            &self.read_per_instance(TRACK)?,
        ))
    }

    /// Runs the sweep; with `points` also returns every recorded stroboscopic state.
    pub(super) fn execute(self, progress: &Progress) -> Result<(OrbitResult, Vec<Vec<f64>>)> {
        let s = self.measure.strobe;
        let n = s.steps_per_period;
        let pilot = self.measure.pilot();
        let boundary = (s.transient_periods + pilot) * n;
        let end = (s.transient_periods + s.samples) * n;
        self.upload(self.measure.y_range.unwrap_or((-1.0, 1.0)));
        let n_inst = self.sweep.instances() as u64;
        let bar = progress.bar(n_inst * end as u64, "gpu");
        let mut range = self.measure.y_range.unwrap_or((-1.0, 1.0));
        let segments: &[(u32, u32)] = if pilot > 0 {
            &[(0, boundary), (boundary, end)]
        } else {
            &[(0, end)]
        };
        for (i, &(a, b)) in segments.iter().enumerate() {
            if i == 1 {
                range = self.pilot_range()?;
                self.write_range(range);
                let one = Shape {
                    lanes: 1,
                    ..self.shape
                };
                self.dispatch(&self.pipes.entries[BIN_PILOT], one, self.header, 0, 0)?;
            }
            self.advance(self.header, a, b, progress, Some(&bar))?;
        }
        bar.finish_and_clear();
        let tracks = self.tracks()?;
        let points = match self.points {
            true => self.recorded_points(&tracks)?,
            false => Vec::new(),
        };
        self.subtract_stopped(&tracks, progress)?;
        Ok((self.collect(range, tracks)?, points))
    }

    /// The states of the samples every instance took (`tracks` before `subtract_stopped`),
    /// oldest first, `n_states` values each: exactly those its histogram counted, when it
    /// completed.
    fn recorded_points(&self, tracks: &[Track]) -> Result<Vec<Vec<f64>>> {
        let values = decode(self.precision, &self.read_per_instance(POINTS)?);
        let ns = self.sweep.model.n_states();
        let stride = ns * self.measure.strobe.samples as usize;
        Ok(tracks
            .iter()
            .zip(values.chunks_exact(stride))
            .map(|(t, v)| v[..ns * t.taken as usize].to_vec())
            .collect())
    }

    /// Dispatches `advance` with `header` over global steps [a, b) in chunks.
    fn advance(
        &self,
        header: Header,
        a: u32,
        b: u32,
        progress: &Progress,
        bar: Option<&indicatif::ProgressBar>,
    ) -> Result<()> {
        self.batches.advance(
            self.ctx,
            &self.pipes.entries[ADVANCE],
            self.shape,
            (a, b),
            self.chunk,
            progress,
            bar,
            |batch, begin, end| with_batch(header, batch, begin, end),
        )
    }

    /// Samples of instances that stop are never drawn. Those that stopped before the pilot
    /// samples were binned never reached the histogram; the others are run again from their
    /// initial state (the same operations, so the same samples) in `MODE_SUBTRACT`, which
    /// takes each of their samples back out. Every other instance is skipped.
    fn subtract_stopped(&self, tracks: &[Track], progress: &Progress) -> Result<()> {
        let s = self.measure.strobe;
        let binned_from = s.transient_periods + self.measure.pilot();
        let again =
            |t: &Track| t.status != STATUS_RUNNING && t.taken > 0 && t.period >= binned_from;
        if !tracks.iter().any(again) {
            return Ok(());
        }
        let reset: Vec<Track> = tracks
            .iter()
            .map(|t| match again(t) {
                true => Track::default(),
                false => Track {
                    status: STATUS_SKIP,
                    ..*t
                },
            })
            .collect();
        let q = &self.ctx.queue;
        let bufs = &self.batches.buffers;
        q.write_buffer(&bufs[TRACK].buffer, 0, bytemuck::cast_slice(&reset));
        q.write_buffer(&bufs[STATE].buffer, 0, &self.initial_states());
        let header = Header {
            mode: MODE_SUBTRACT,
            ..self.header
        };
        self.advance(
            header,
            0,
            (s.transient_periods + s.samples) * s.steps_per_period,
            progress,
            None,
        )
    }

    /// The automatic range from the pilot samples (the only samples taken so far) of the
    /// instances still running.
    fn pilot_range(&self) -> Result<(f64, f64)> {
        let tracks = self.tracks()?;
        let ext = decode(self.precision, &self.read_per_instance(EXTENT)?);
        Ok(auto_range(
            tracks
                .iter()
                .enumerate()
                .filter(|(_, t)| t.taken > 0 && t.status == STATUS_RUNNING)
                .map(|(i, _)| (ext[2 * i], ext[2 * i + 1])),
        ))
    }

    /// The result, from `tracks` as they were before `subtract_stopped`.
    fn collect(&self, y_range: (f64, f64), tracks: Vec<Track>) -> Result<OrbitResult> {
        let ext = decode(self.precision, &self.read_per_instance(EXTENT)?);
        let tails = decode(self.precision, &self.read_per_instance(TAIL)?);
        let hist_len = self.measure.bins as u64 * self.sweep.n_columns() as u64;
        let hist: Vec<u32> =
            bytemuck::pod_collect_to_vec(&self.ctx.read(&self.bufs.hist, 0, hist_len * 4)?);
        let s = self.measure.strobe;
        let n = s.steps_per_period as u64;
        let stride = self.measure.tail.max(1) as usize;
        let tail_from = s.samples - self.measure.tail;
        // The kernel writes the model's status codes (running, diverged, its events).
        let status: Vec<Status> = tracks
            .iter()
            .map(|t| Status::from_code(t.status, t.period))
            .collect();
        let full = n * (s.transient_periods + s.samples) as u64;
        Ok(OrbitResult {
            columns: self.sweep.n_columns() as u32,
            ics: self.sweep.ics(),
            bins: self.measure.bins,
            histogram: hist,
            by_direction: None,
            y_range,
            steps: tracks
                .iter()
                .zip(&status)
                .map(|(t, st)| {
                    if *st == Status::Ok {
                        full
                    } else {
                        (t.period as u64 + 1) * n
                    }
                })
                .sum(),
            status,
            samples_taken: tracks.iter().map(|t| t.taken).collect(),
            out_of_range: tracks
                .iter()
                .map(|t| match t.status {
                    STATUS_RUNNING => t.out_of_range,
                    _ => 0,
                })
                .collect(),
            extent: tracks
                .iter()
                .enumerate()
                .map(|(i, t)| (t.taken > 0).then(|| (ext[2 * i], ext[2 * i + 1])))
                .collect(),
            tail: tracks
                .iter()
                .enumerate()
                .map(|(i, t)| {
                    let valid = t.taken.saturating_sub(tail_from) as usize;
                    tails[i * stride..i * stride + valid].to_vec()
                })
                .collect(),
        })
    }
}

/// `header` for `batch` and global steps [begin, end).
fn with_batch(header: Header, batch: &Batch, begin: u32, end: u32) -> Header {
    Header {
        instances: batch.count,
        first: batch.first,
        step_begin: begin,
        step_end: end,
        ..header
    }
}
