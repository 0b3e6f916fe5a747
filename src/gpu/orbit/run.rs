//! Executing a GPU orbit run: chunked dispatches, the pilot range, the subtraction of
//! stopped instances and the readback into an `OrbitResult`.

use super::plan::Run;
use super::{decode, WORKGROUP};
use crate::error::Result;
use crate::gpu::layout::{
    Header, Track, MODE_SUBTRACT, STATUS_CONTACT, STATUS_DIVERGED, STATUS_RUNNING, STATUS_SKIP,
};
use crate::sweep::{auto_range, OrbitResult, Progress, Status};

impl Run<'_> {
    /// One dispatch of `pipeline` (`lanes` instances per invocation) with `header` over every
    /// batch for global steps [begin, end).
    fn dispatch(
        &self,
        pipeline: &wgpu::ComputePipeline,
        lanes: u32,
        header: Header,
        begin: u32,
        end: u32,
    ) -> Result<()> {
        let ctx = self.ctx;
        let max_dim = self.max_dim.max(1);
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        for (first, count, uniform, group) in &self.batches {
            let h = Header {
                instances: *count,
                first: *first,
                step_begin: begin,
                step_end: end,
                ..header
            };
            ctx.queue.write_buffer(uniform, 0, bytemuck::bytes_of(&h));
            let groups = count.div_ceil(lanes).div_ceil(WORKGROUP);
            let y = groups.div_ceil(max_dim);
            let x = groups.div_ceil(y);
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(x, y, 1);
        }
        ctx.queue.submit([enc.finish()]);
        ctx.wait()
    }

    fn read_per_instance(&self, k: usize) -> Result<Vec<u8>> {
        let (buf, stride) = &self.bufs.per_instance[k];
        self.ctx
            .read(buf, 0, stride * self.sweep.instances() as u64)
    }

    fn tracks(&self) -> Result<Vec<Track>> {
        Ok(bytemuck::pod_collect_to_vec(&self.read_per_instance(1)?))
    }

    pub(super) fn execute(self, progress: &Progress) -> Result<OrbitResult> {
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
                self.dispatch(&self.pipes.bin_pilot, 1, self.header, 0, 0)?;
            }
            self.advance(self.header, a, b, progress, Some(&bar))?;
        }
        bar.finish_and_clear();
        let tracks = self.tracks()?;
        self.subtract_stopped(&tracks, progress)?;
        self.collect(range, tracks)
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
        let n_inst = self.sweep.instances() as u64;
        let mut g = a;
        while g < b {
            progress.check()?;
            let stop = b.min(g.saturating_add(self.chunk));
            self.dispatch(&self.pipes.advance, self.lanes, header, g, stop)?;
            if let Some(bar) = bar {
                bar.inc(n_inst * (stop - g) as u64);
            }
            g = stop;
        }
        Ok(())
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
        q.write_buffer(
            &self.bufs.per_instance[1].0,
            0,
            bytemuck::cast_slice(&reset),
        );
        q.write_buffer(&self.bufs.per_instance[0].0, 0, &self.initial_states());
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
        let ext = decode(self.precision, &self.read_per_instance(2)?);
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
        let ext = decode(self.precision, &self.read_per_instance(2)?);
        let tails = decode(self.precision, &self.read_per_instance(4)?);
        let hist_len = self.measure.bins as u64 * self.sweep.x.steps as u64;
        let hist: Vec<u32> =
            bytemuck::pod_collect_to_vec(&self.ctx.read(&self.bufs.hist, 0, hist_len * 4)?);
        let s = self.measure.strobe;
        let n = s.steps_per_period as u64;
        let stride = self.measure.tail.max(1) as usize;
        let tail_from = s.samples - self.measure.tail;
        let status: Vec<Status> = tracks
            .iter()
            .map(|t| match t.status {
                STATUS_DIVERGED => Status::Diverged { period: t.period },
                STATUS_CONTACT => Status::Contact { period: t.period },
                _ => Status::Ok,
            })
            .collect();
        let full = n * (s.transient_periods + s.samples) as u64;
        Ok(OrbitResult {
            columns: self.sweep.x.steps,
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
