//! A panel's frame, outward ticks with labels, axis labels and title.

use super::font::{HAlign, VAlign};
use super::layout::PanelPlan;
use super::style::{fit, Style};
use super::svg::Svg;

/// Draws the frame around the plot, the ticks and labels of both axes, and the panel title.
pub fn draw_axes(doc: &mut Svg, style: &Style, plan: &PanelPlan) {
    let (p, lw, a, em) = (&plan.plot, style.line, style.axis, style.em);
    doc.fill_rect(p.x0 - lw, p.y0 - lw, p.x1 + lw, p.y0, a, 1.0);
    doc.fill_rect(p.x0 - lw, p.y1, p.x1 + lw, p.y1 + lw, a, 1.0);
    doc.fill_rect(p.x0 - lw, p.y0, p.x0, p.y1, a, 1.0);
    doc.fill_rect(p.x1, p.y0, p.x1 + lw, p.y1, a, 1.0);

    let label_top = p.y1 + lw + style.tick + 0.2 * em;
    for (v, label) in &plan.x_ticks {
        let x = plan.tx.apply(*v);
        let x0 = (x - lw / 2.0).round();
        doc.fill_rect(x0, p.y1 + lw, x0 + lw, p.y1 + lw + style.tick, a, 1.0);
        doc.text(
            &style.text,
            label,
            x,
            label_top,
            (HAlign::Center, VAlign::Top),
            style.ink,
        );
    }
    let mut widest: f64 = 0.0;
    let label_right = p.x0 - lw - style.tick - 0.3 * em;
    for (v, label) in &plan.y_ticks {
        let y = plan.ty.apply(*v);
        let y0 = (y - lw / 2.0).round();
        doc.fill_rect(p.x0 - lw - style.tick, y0, p.x0 - lw, y0 + lw, a, 1.0);
        doc.text(
            &style.text,
            label,
            label_right,
            y,
            (HAlign::Right, VAlign::Middle),
            style.ink,
        );
        widest = widest.max(style.text.text_width(label));
    }

    let panel = plan.panel;
    if !panel.x.label.trim().is_empty() {
        let text = fit(&style.label, &panel.x.label, plan.cell.w());
        let y = label_top + em + 0.2 * em;
        let cx = (p.x0 + p.x1) / 2.0;
        doc.text(
            &style.label,
            &text,
            cx,
            y,
            (HAlign::Center, VAlign::Top),
            style.ink,
        );
    }
    if !panel.y.label.trim().is_empty() {
        let lh = style.label.line_height();
        let text = fit(&style.label, &panel.y.label, p.h());
        let x = (label_right - widest - 0.5 * em - lh / 2.0).max(plan.cell.x0 + lh / 2.0);
        doc.text_vertical(&style.label, &text, x, (p.y0 + p.y1) / 2.0, style.ink);
    }
    if let Some(title) = panel.title.as_ref().filter(|t| !t.trim().is_empty()) {
        let text = fit(&style.panel_title, title, plan.cell.w());
        let cx = (p.x0 + p.x1) / 2.0;
        let y = p.y0 - lw - 0.5 * em;
        doc.text(
            &style.panel_title,
            &text,
            cx,
            y,
            (HAlign::Center, VAlign::Bottom),
            style.ink,
        );
    }
}
