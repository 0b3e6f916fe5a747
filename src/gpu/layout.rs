//! Records shared with the shaders, mirrored in `shaders/common.wgsl` (a test checks sizes,
//! offsets and the named constants against naga's view of the WGSL).

use crate::model::Model;

/// Per-batch uniform record of the orbit kernel (`struct Header` in `shaders/common.wgsl`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Header {
    /// Columns of the sweep axis.
    pub columns: u32,
    /// Initial states per column.
    pub ics: u32,
    /// Instances in this batch.
    pub instances: u32,
    /// Global index of the batch's first instance.
    pub first: u32,
    /// RK4 steps per forcing period N.
    pub steps_per_period: u32,
    /// Periods discarded before sampling.
    pub transient_periods: u32,
    /// Samples per instance.
    pub samples: u32,
    /// Leading samples kept for the automatic y range and binned afterwards (0 = none).
    pub pilot: u32,
    /// Trailing samples kept per instance.
    pub tail: u32,
    /// Histogram rows.
    pub bins: u32,
    /// Index of the sampled observable among the model's observables.
    pub observable: u32,
    /// First global step of this dispatch.
    pub step_begin: u32,
    /// One past the last global step of this dispatch.
    pub step_end: u32,
    /// `MODE_RECORD`, or `MODE_SUBTRACT` to re-run stopped instances and take their
    /// samples back out of the histogram.
    pub mode: u32,
    /// 1 to record every sample's state in the `points` buffer (`--points`), else 0.
    pub points: u32,
    /// Padding to 64 bytes.
    pub pad: u32,
}

/// Per-instance progress (`struct Track` in `shaders/common.wgsl`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Track {
    /// `STATUS_RUNNING`, `STATUS_DIVERGED` or an event's code (`STATUS_EVENT` + k).
    pub status: u32,
    /// Period in which the instance stopped.
    pub period: u32,
    /// Samples recorded.
    pub taken: u32,
    /// Samples outside the y range (not binned).
    pub out_of_range: u32,
}

/// Offset of the histogram's lower edge in the consts array.
pub const R_Y_LO: usize = 0;
/// Offset of the histogram's upper edge.
pub const R_Y_HI: usize = 1;
/// Offset of bins / (hi - lo).
pub const R_Y_SCALE: usize = 2;
/// Offset of 1.0, a value the compiler cannot see (for compensated sums that algebraic
/// simplification would otherwise remove, `shaders/lyapunov.wgsl`).
pub const R_ONE: usize = 3;
/// Length of the consts array.
pub const R_LEN: usize = 4;

/// Reals per column (orbit kernel) or cell (Lyapunov kernel) of `model` in the `columns`
/// array (`COLUMN_LEN` in `shaders/common.wgsl`): the RK4 step, then the model's instance
/// values ([`crate::model::instance_values`]).
pub fn column_len(model: &Model) -> usize {
    model.tape().instance_registers().len().max(1) + 1
}

/// Entries of each forcing table (uniforms `cos_table`, `sin_table` in the kernels): entry
/// k holds the cosine (sine) of the forcing phase at the start, middle and end of step k of
/// a period, so steps_per_period is at most this.
pub const TABLE_LEN: usize = 2048;

/// Header mode: record samples.
pub const MODE_RECORD: u32 = 0;
/// Header mode: re-run and subtract every sample from the histogram.
pub const MODE_SUBTRACT: u32 = 1;

/// Instance running (or finished without a stop).
pub const STATUS_RUNNING: u32 = 0;
/// Instance diverged.
pub const STATUS_DIVERGED: u32 = 1;
/// First status code of a model's events (the maglev models' rail contact).
pub const STATUS_EVENT: u32 = 2;
/// Instance left out of a `MODE_SUBTRACT` run (above every model's codes).
pub const STATUS_SKIP: u32 = u32::MAX;

/// Per-batch uniform record of the Lyapunov kernel (`struct LyapHeader` in
/// `shaders/lyapunov.wgsl`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LyapHeader {
    /// Initial states per cell.
    pub ics: u32,
    /// Instances in this batch.
    pub instances: u32,
    /// Global index of the batch's first instance.
    pub first: u32,
    /// RK4 steps per forcing period N.
    pub steps_per_period: u32,
    /// Periods before the averaging window.
    pub transient_periods: u32,
    /// Periods of the averaging window (stroboscopic samples).
    pub samples: u32,
    /// Periods compared for period detection: min(max_period, samples / 2).
    pub ring: u32,
    /// First global step of this dispatch.
    pub step_begin: u32,
    /// One past the last global step of this dispatch.
    pub step_end: u32,
    /// Padding to a multiple of 16 bytes.
    pub pad: [u32; 3],
}

/// Per-instance progress of the Lyapunov kernel (`struct TangentTrack`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TangentTrack {
    /// `STATUS_RUNNING`, `STATUS_DIVERGED` or an event's code (`STATUS_EVENT` + k).
    pub status: u32,
    /// Steps integrated when the instance stopped.
    pub steps: u32,
    /// Binary exponent of the product of the tangent norms over the window.
    pub exponent: i32,
    /// Padding.
    pub pad: u32,
}

/// Reals per instance in the Lyapunov kernel's `rec` buffer (`REC_LEN`): state, tangent,
/// lower and upper corner of the window's samples, the compensation of the state's sum
/// (f32), `n_states` each, then the norm product.
pub fn rec_len(n_states: usize) -> usize {
    5 * n_states + 1
}
