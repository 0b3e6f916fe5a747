//! Rendering: a [`Figure`] (what to draw, in data coordinates) becomes a [`Canvas`] of
//! RGBA pixels, with embedded fonts and colour maps only (no system dependencies).

mod axes;
mod canvas;
mod colorbar;
pub mod colormap;
mod figure;
pub mod font;
mod layers;
mod layout;
mod legend;
mod range;
pub mod ticks;

pub use canvas::{Canvas, Mask, PixelRect};
pub use figure::*;

use font::{HAlign, VAlign};
use layout::Side;
use legend::Legend;

/// Background of every image.
pub const BACKGROUND: Rgb = Rgb(255, 255, 255);

/// Draws `fig` on a white `width` x `height` canvas (a zero size is raised to 1): the title
/// across the top, then the panels on a grid of `fig.columns` columns, each with its frame,
/// ticks, labels, layers, legend and colour bar or category list. Text, line widths and dot
/// sizes scale with the image (series sizes are pixels at about 1000 x 700). Never fails:
/// empty or non-finite data leave the plot empty, degenerate ranges are widened.
pub fn draw(fig: &Figure, width: u32, height: u32) -> Canvas {
    let mut canvas = Canvas::new(width, height, BACKGROUND);
    let plan = layout::plan(fig, canvas.width(), canvas.height());
    let style = &plan.style;
    if let Some((x, y)) = plan.title_at {
        let text = layout::fit(
            &style.title,
            &fig.title,
            canvas.width() as f64 - 2.0 * style.em,
        );
        let anchor = (HAlign::Center, VAlign::Middle);
        style
            .title
            .draw(&mut canvas, &text, x as f32, y as f32, anchor, style.ink);
    }
    for p in &plan.panels {
        layers::draw_layers(&mut canvas, style, p);
        axes::draw_axes(&mut canvas, style, p);
        if let Some(legend) = Legend::new(p.panel, style) {
            legend.draw(&mut canvas, style, &p.plot, p.panel, (&p.tx, &p.ty));
        }
        match &p.side {
            Side::Bar(bar) => bar.draw(&mut canvas, style, &p.plot),
            Side::Keys(keys) => keys.draw(&mut canvas, style, &p.plot),
            Side::None => {}
        }
    }
    canvas
}
