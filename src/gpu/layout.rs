//! Records shared with the shaders, mirrored in `shaders/common.wgsl` (a test checks sizes,
//! offsets and the named constants against naga's view of the WGSL).

use crate::model::NP;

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
    /// Index of the swept parameter (order of `PARAMS`).
    pub param: u32,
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
    /// Observable code (`Observable::code`).
    pub observable: u32,
    /// 1 when the equilibrium current is given explicitly (`Params::i0`).
    pub i0_given: u32,
    /// First global step of this dispatch.
    pub step_begin: u32,
    /// One past the last global step of this dispatch.
    pub step_end: u32,
    /// `MODE_RECORD`, or `MODE_SUBTRACT` to re-run stopped instances and take their
    /// samples back out of the histogram.
    pub mode: u32,
    /// 1 to record every sample's state in the `points` buffer (`--points`), else 0.
    pub points: u32,
    /// Index in the whole axis of column 0 (`Axis::first`; 0 unless a part of an axis runs).
    pub axis_first: u32,
    /// Columns of the whole axis (`Axis::full`), the divisor of `axis_value`.
    pub axis_full: u32,
    /// Pads the record to 80 bytes.
    pub pad: u32,
}

/// Per-instance progress (`struct Track` in `shaders/common.wgsl`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Track {
    /// `STATUS_RUNNING`, `STATUS_DIVERGED` or `STATUS_CONTACT`.
    pub status: u32,
    /// Period in which the instance stopped.
    pub period: u32,
    /// Samples recorded.
    pub taken: u32,
    /// Samples outside the y range (not binned).
    pub out_of_range: u32,
}

/// Offset of the explicit equilibrium current in the consts array (after the NP parameters).
pub const R_I0: usize = NP;
/// Offset of the vacuum permeability.
pub const R_MU0: usize = NP + 1;
/// Offset of 2 pi.
pub const R_TWO_PI: usize = NP + 2;
/// Offset of the axis's first value.
pub const R_X_LO: usize = NP + 3;
/// Offset of the axis's last value.
pub const R_X_HI: usize = NP + 4;
/// Offset of the histogram's lower edge.
pub const R_Y_LO: usize = NP + 5;
/// Offset of the histogram's upper edge.
pub const R_Y_HI: usize = NP + 6;
/// Offset of bins / (hi - lo).
pub const R_Y_SCALE: usize = NP + 7;
/// Offset of 1.0, a value the compiler cannot see (for compensated sums that algebraic
/// simplification would otherwise remove, `shaders/lyapunov.wgsl`).
pub const R_ONE: usize = NP + 8;
/// Length of the consts array.
pub const R_LEN: usize = NP + 9;

/// Entries of the forcing table (uniform `table` in `shaders/orbit.wgsl`): entry k holds
/// cos(Omega tau) at the start, middle and end of step k of a period (the values of
/// `analysis::orbit::step_cosines`), so steps_per_period is at most this.
pub const TABLE_LEN: usize = 2048;

/// Header mode: record samples.
pub const MODE_RECORD: u32 = 0;
/// Header mode: re-run and subtract every sample from the histogram.
pub const MODE_SUBTRACT: u32 = 1;

/// Instance running (or finished without a stop).
pub const STATUS_RUNNING: u32 = 0;
/// Instance diverged.
pub const STATUS_DIVERGED: u32 = 1;
/// Instance touched the rail (full model).
pub const STATUS_CONTACT: u32 = 2;
/// Instance left out of a `MODE_SUBTRACT` run.
pub const STATUS_SKIP: u32 = 3;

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
    /// `STATUS_RUNNING`, `STATUS_DIVERGED` or `STATUS_CONTACT`.
    pub status: u32,
    /// Steps integrated when the instance stopped.
    pub steps: u32,
    /// Binary exponent of the product of the tangent norms over the window.
    pub exponent: i32,
    /// Padding.
    pub pad: u32,
}

/// Reals per cell in the Lyapunov kernel's `cells` buffer: the NP SI parameters, the explicit
/// equilibrium current and 1 when it is given (else 0, 0).
pub const CELL_LEN: usize = NP + 2;

/// vec4 records per instance in the Lyapunov kernel's `rec` buffer: state, tangent, lower and
/// upper corner of the window's samples, (norm product, 0, 0, 0), the compensation of the
/// state's sum (f32).
pub const REC_LEN: usize = 6;
