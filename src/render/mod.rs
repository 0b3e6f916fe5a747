//! Figures to pixels. PLACEHOLDER until the render branch lands: draws nothing but the
//! background.

mod figure;
pub use figure::*;

/// RGBA8 pixels.
pub struct Canvas {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// RGBA bytes, row-major.
    pub pixels: Vec<u8>,
}

/// Draws `fig` (placeholder: white).
pub fn draw(_fig: &Figure, width: u32, height: u32) -> Canvas {
    Canvas {
        width,
        height,
        pixels: vec![255; (width * height * 4) as usize],
    }
}
