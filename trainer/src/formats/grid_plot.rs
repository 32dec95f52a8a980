//! Categorical maps over a 2-D box as SVG text (which head acts, which action it takes):
//! one coloured cell per grid point, an optional path drawn over it, a legend per panel
//! and a caption under the panels.
//!
//! Output is deterministic, as [`super::plot`]'s: the same figure gives the same bytes.

use super::plot::{PALETTE, escape, num, svg_start, wrap};
use std::fmt::Write as _;

const PANEL_W: f64 = 250.0;
const PLOT: f64 = 170.0;
const MARGIN_L: f64 = 58.0;
const MARGIN_T: f64 = 30.0;
const AXES_H: f64 = 44.0;
const LEGEND_ROW_H: f64 = 15.0;
const TITLE_H: f64 = 30.0;
const CAPTION_LINE_H: f64 = 15.0;
const CAPTION_FONT: f64 = 11.0;

/// One map: `cells[iy * nx + ix]` is the category of grid point `(ix, iy)`, `iy = 0` the
/// lowest `y`; the box is `x` by `y`.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPanel {
    /// Title above the map.
    pub title: String,
    /// Range of the horizontal axis.
    pub x: (f64, f64),
    /// Range of the vertical axis.
    pub y: (f64, f64),
    /// Grid points per row.
    pub nx: usize,
    /// Each grid point's category (an index into `categories`), rows from the lowest `y`.
    pub cells: Vec<usize>,
    /// Category names, in palette order.
    pub categories: Vec<String>,
    /// Points drawn as a line over the map (none: no line).
    pub path: Vec<(f64, f64)>,
}

/// Panels in rows of `columns`, axis labels shared, a title and a caption.
#[derive(Debug, Clone, PartialEq)]
pub struct GridFigure {
    /// Title above the panels.
    pub title: String,
    /// Horizontal axis label.
    pub x_label: String,
    /// Vertical axis label.
    pub y_label: String,
    /// Panels per row.
    pub columns: usize,
    /// The panels, left to right then top to bottom.
    pub panels: Vec<GridPanel>,
    /// Text under the panels (wrapped to the figure's width).
    pub caption: String,
}

impl GridFigure {
    /// The figure as SVG text.
    pub fn to_svg(&self) -> String {
        let n = self.panels.len();
        let columns = self.columns.clamp(1, n.max(1));
        let rows = n.div_ceil(columns).max(1);
        let legend_rows = self
            .panels
            .iter()
            .map(|p| p.categories.len())
            .max()
            .unwrap_or(0);
        let cell_h = MARGIN_T + PLOT + AXES_H + legend_rows as f64 * LEGEND_ROW_H;
        let width = columns as f64 * PANEL_W;
        let caption = wrap(&self.caption, width - 20.0, CAPTION_FONT);
        let grid_h = TITLE_H + rows as f64 * cell_h;
        let height = grid_h + caption.len() as f64 * CAPTION_LINE_H + 10.0;
        let mut svg = svg_start(width, height);
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="20" font-size="14" font-weight="bold" text-anchor="middle">{}</text>"#,
            num(width / 2.0),
            escape(&self.title)
        );
        for (i, p) in self.panels.iter().enumerate() {
            let x0 = (i % columns) as f64 * PANEL_W + MARGIN_L;
            let y0 = TITLE_H + (i / columns) as f64 * cell_h + MARGIN_T;
            self.draw_panel(&mut svg, p, x0, y0);
        }
        for (k, line) in caption.iter().enumerate() {
            let _ = writeln!(
                svg,
                r#"<text x="10" y="{}" font-size="{CAPTION_FONT}">{}</text>"#,
                num(grid_h + 12.0 + k as f64 * CAPTION_LINE_H),
                escape(line)
            );
        }
        svg.push_str("</svg>\n");
        svg
    }

    /// One panel with its plot area's top left corner at `(x0, y0)`.
    fn draw_panel(&self, svg: &mut String, p: &GridPanel, x0: f64, y0: f64) {
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="{}" font-size="12" text-anchor="middle">{}</text>"#,
            num(x0 + PLOT / 2.0),
            num(y0 - 8.0),
            escape(&p.title)
        );
        let nx = p.nx.max(1);
        let ny = p.cells.len().div_ceil(nx).max(1);
        let (cw, ch) = (PLOT / nx as f64, PLOT / ny as f64);
        for (i, &c) in p.cells.iter().enumerate() {
            let (ix, iy) = (i % nx, i / nx);
            let _ = writeln!(
                svg,
                r#"<rect x="{}" y="{}" width="{}" height="{}" fill="{}"/>"#,
                num(x0 + ix as f64 * cw),
                num(y0 + PLOT - (iy + 1) as f64 * ch),
                num(cw + 0.05),
                num(ch + 0.05),
                PALETTE[c % PALETTE.len()]
            );
        }
        let _ = writeln!(
            svg,
            r##"<rect x="{}" y="{}" width="{PLOT}" height="{PLOT}" fill="none" stroke="#000000"/>"##,
            num(x0),
            num(y0)
        );
        self.draw_path(svg, p, x0, y0);
        self.draw_axes(svg, p, x0, y0);
        for (k, name) in p.categories.iter().enumerate() {
            let y = y0 + PLOT + AXES_H + k as f64 * LEGEND_ROW_H;
            let _ = writeln!(
                svg,
                r#"<rect x="{}" y="{}" width="10" height="10" fill="{}"/><text x="{}" y="{}" font-size="11">{}</text>"#,
                num(x0),
                num(y - 9.0),
                PALETTE[k % PALETTE.len()],
                num(x0 + 14.0),
                num(y),
                escape(name)
            );
        }
    }

    /// The panel's path as a black line with a white halo, its start as a dot.
    fn draw_path(&self, svg: &mut String, p: &GridPanel, x0: f64, y0: f64) {
        let at = |(x, y): (f64, f64)| {
            let fx = (x - p.x.0) / (p.x.1 - p.x.0);
            let fy = (y - p.y.0) / (p.y.1 - p.y.0);
            (
                x0 + fx.clamp(0.0, 1.0) * PLOT,
                y0 + PLOT - fy.clamp(0.0, 1.0) * PLOT,
            )
        };
        let Some(&first) = p.path.first() else {
            return;
        };
        let points: Vec<String> = p
            .path
            .iter()
            .map(|&q| {
                let (x, y) = at(q);
                format!("{},{}", num(x), num(y))
            })
            .collect();
        for (colour, w) in [("#ffffff", 3.0), ("#000000", 1.2)] {
            let _ = writeln!(
                svg,
                r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="{w}"/>"#,
                points.join(" ")
            );
        }
        let (x, y) = at(first);
        let _ = writeln!(
            svg,
            r##"<circle cx="{}" cy="{}" r="3" fill="#000000" stroke="#ffffff"/>"##,
            num(x),
            num(y)
        );
    }

    /// Both ends of both axes, and the axis labels.
    fn draw_axes(&self, svg: &mut String, p: &GridPanel, x0: f64, y0: f64) {
        let tick = |v: f64| format!("{v:.3}").trim_end_matches('0').to_string();
        let bottom = y0 + PLOT + 14.0;
        for (x, v, anchor) in [(x0, p.x.0, "start"), (x0 + PLOT, p.x.1, "end")] {
            let _ = writeln!(
                svg,
                r#"<text x="{}" y="{}" font-size="10" text-anchor="{anchor}">{}</text>"#,
                num(x),
                num(bottom),
                tick(v)
            );
        }
        for (y, v) in [(y0 + PLOT, p.y.0), (y0 + 8.0, p.y.1)] {
            let _ = writeln!(
                svg,
                r#"<text x="{}" y="{}" font-size="10" text-anchor="end">{}</text>"#,
                num(x0 - 3.0),
                num(y),
                tick(v)
            );
        }
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="{}" font-size="11" text-anchor="middle">{}</text>"#,
            num(x0 + PLOT / 2.0),
            num(bottom + 14.0),
            escape(&self.x_label)
        );
        let (lx, ly) = (x0 - 40.0, y0 + PLOT / 2.0);
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="{}" font-size="11" text-anchor="middle" transform="rotate(-90 {} {})">{}</text>"#,
            num(lx),
            num(ly),
            num(lx),
            num(ly),
            escape(&self.y_label)
        );
    }
}

/// Writes `fig` as SVG to `path`, atomically.
pub fn write_svg(path: &std::path::Path, fig: &GridFigure) -> anyhow::Result<()> {
    super::fsio::write_atomic(path, fig.to_svg().as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_cell_is_drawn_in_its_categorys_colour_and_the_caption_is_wrapped() {
        let panel = GridPanel {
            title: "a & b".into(),
            x: (-1.0, 1.0),
            y: (0.0, 2.0),
            nx: 3,
            cells: vec![0, 1, 2, 1, 1, 0],
            categories: vec!["zero".into(), "one".into(), "two".into()],
            path: vec![(0.0, 1.0), (0.5, 1.5)],
        };
        let fig = GridFigure {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            columns: 2,
            panels: vec![panel.clone(), panel],
            caption: "word ".repeat(200),
        };
        let svg = fig.to_svg();
        assert_eq!(svg.matches(PALETTE[1]).count(), 2 * (3 + 1));
        assert_eq!(svg.matches(PALETTE[2]).count(), 2 * (1 + 1));
        assert_eq!(svg.matches("<polyline").count(), 4);
        assert!(svg.contains("a &amp; b"));
        assert!(svg.matches("font-size=\"11\">word").count() > 1);
        assert_eq!(svg, fig.to_svg());
    }
}
