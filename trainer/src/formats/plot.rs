//! Line charts as SVG text, written by hand so plots need no dependency: learning curves
//! (a mean line in a shaded spread band, a dashed "expert" level), multi-panel figures and
//! several labelled series per panel.
//!
//! Output is deterministic: the same figure always gives the same bytes (fixed number
//! formatting, no timestamps, no random ids).

use std::fmt::Write as _;
use std::path::Path;

/// Okabe-Ito colours (safe for colour-blind readers), yellow last: it is faint on white.
pub(super) const PALETTE: [&str; 7] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442",
];
/// Reference lines: black, then grey.
const HLINE_COLOURS: [&str; 2] = ["#000000", "#777777"];

const PANEL_W: f64 = 440.0;
const PANEL_H: f64 = 310.0;
const MARGIN_L: f64 = 66.0;
const MARGIN_R: f64 = 18.0;
const MARGIN_T: f64 = 34.0;
const MARGIN_B: f64 = 50.0;
const FIG_TITLE_H: f64 = 36.0;
const TITLE_FONT: f64 = 16.0;
const TITLE_LINE_H: f64 = 21.0;
/// Space kept free on each side of the figure's title.
const TITLE_PAD: f64 = 16.0;
/// Bold glyphs are wider than `CHAR_W` by about this factor.
const BOLD_W: f64 = 1.1;
const LEGEND_ROW_H: f64 = 18.0;
const LEGEND_SAMPLE_W: f64 = 24.0;
const TICK_FONT: f64 = 11.0;
/// Rough width of one character relative to the font size (no font metrics here).
const CHAR_W: f64 = 0.6;
/// Data closer to an automatic axis end than this share of its range gets headroom of
/// `HEADROOM` of the range beyond that end.
const HEADROOM_NEAR: f64 = 0.02;
const HEADROOM: f64 = 0.05;
/// Values this large are treated like infinities: mapping them to pixels would overflow.
const MAX_VALUE: f64 = 1e300;

/// One line on a panel.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Name shown in the legend.
    pub name: String,
    /// X values.
    pub x: Vec<f64>,
    /// Y values; a point whose x or y is not finite is skipped, leaving a gap in the line.
    /// If `x` and `y` differ in length, the extra values are ignored.
    pub y: Vec<f64>,
    /// Optional shaded band (lower, upper) drawn behind the line, e.g. min/max over seeds.
    pub band: Option<(Vec<f64>, Vec<f64>)>,
    /// Draw the line dashed.
    pub dashed: bool,
}

impl Series {
    /// A solid line without band.
    pub fn new(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            name: name.into(),
            x,
            y,
            band: None,
            dashed: false,
        }
    }

    /// The same series with a shaded band from `lo` to `hi`.
    pub fn with_band(mut self, lo: Vec<f64>, hi: Vec<f64>) -> Self {
        self.band = Some((lo, hi));
        self
    }

    /// The same series drawn dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// One chart: axes, its series and horizontal reference lines.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// Lines, coloured in order from the palette (so the same order gives the same colours
    /// in every panel).
    pub series: Vec<Series>,
    /// Dashed horizontal reference lines (legend name, y), e.g. ("expert", 475.0).
    pub hlines: Vec<(String, f64)>,
    /// Fixed y range (bottom, top); `None` fits the data. Ignored unless finite and increasing.
    pub y_range: Option<(f64, f64)>,
}

/// Panels laid out in a grid under a title.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Figure {
    /// Title above all panels; empty for none.
    pub title: String,
    /// The panels, left to right then top to bottom.
    pub panels: Vec<Panel>,
    /// Panels per row; 0 puts all panels in one row.
    pub columns: usize,
}

impl Figure {
    /// Gives every panel the same y range: the union of their data (and fixed) ranges, so
    /// panels can be compared by eye.
    pub fn with_shared_y(mut self) -> Self {
        let ranges: Vec<(f64, f64)> = self
            .panels
            .iter()
            .filter_map(|p| {
                p.y_range
                    .filter(|&(lo, hi)| usable(lo) && usable(hi) && lo < hi)
                    .or_else(|| p.y_data_range())
            })
            .collect();
        if let Some(lo) = ranges.iter().map(|r| r.0).reduce(f64::min) {
            let hi = ranges.iter().map(|r| r.1).fold(lo, f64::max);
            let axis = Axis::fit(lo, hi, None);
            for p in &mut self.panels {
                p.y_range = Some((axis.lo, axis.hi));
            }
        }
        self
    }

    /// The figure as a standalone SVG document.
    pub fn to_svg(&self) -> String {
        let n = self.panels.len();
        let columns = if self.columns == 0 {
            n.max(1)
        } else {
            self.columns.min(n.max(1))
        };
        let rows = n.div_ceil(columns).max(1);
        let width = columns as f64 * PANEL_W;
        let title = wrap(&self.title, width - 2.0 * TITLE_PAD, TITLE_FONT * BOLD_W);
        let title_h = if title.is_empty() {
            0.0
        } else {
            FIG_TITLE_H + (title.len() - 1) as f64 * TITLE_LINE_H
        };
        // Panels whose legends are all the same share one, under the grid; otherwise every
        // panel gets room for the longest legend, so the grid stays regular.
        let shared = self.shared_legend();
        let legend_h = |rows: usize| {
            if rows > 0 {
                rows as f64 * LEGEND_ROW_H + 6.0
            } else {
                0.0
            }
        };
        let (panel_legend_h, figure_legend) = match &shared {
            Some(entries) => {
                let layout = legend_layout(entries, width - MARGIN_L - MARGIN_R);
                (0.0, Some((entries, layout)))
            }
            None => {
                let most = self
                    .panels
                    .iter()
                    .map(|p| legend_layout(&legend_entries(p), PANEL_W - MARGIN_L - MARGIN_R).1)
                    .max()
                    .unwrap_or(0);
                (legend_h(most), None)
            }
        };
        let cell_h = PANEL_H + panel_legend_h;
        let grid_h = title_h + rows as f64 * cell_h;
        let height = grid_h + figure_legend.as_ref().map_or(0.0, |(_, l)| legend_h(l.1));

        let mut svg = svg_start(width, height);
        for (k, line) in title.iter().enumerate() {
            let _ = writeln!(
                svg,
                r#"<text x="{}" y="{}" font-size="{TITLE_FONT}" font-weight="bold" text-anchor="middle">{}</text>"#,
                num(width / 2.0),
                num(24.0 + k as f64 * TITLE_LINE_H),
                escape(line)
            );
        }
        for (i, panel) in self.panels.iter().enumerate() {
            let x0 = (i % columns) as f64 * PANEL_W;
            let y0 = title_h + (i / columns) as f64 * cell_h;
            draw_panel(&mut svg, panel, i, x0, y0, shared.is_none());
        }
        if let Some((entries, (places, _))) = &figure_legend {
            draw_legend(&mut svg, entries, places, MARGIN_L, grid_h);
        }
        svg.push_str("</svg>\n");
        svg
    }

    /// The legend every panel would draw, if there are several panels and it is the same
    /// for all of them.
    fn shared_legend(&self) -> Option<Vec<LegendEntry<'_>>> {
        let (first, rest) = self.panels.split_first()?;
        let entries = legend_entries(first);
        let same = !rest.is_empty() && rest.iter().all(|p| legend_entries(p) == entries);
        same.then_some(entries)
    }
}

/// Writes `fig` as SVG to `path`, atomically (temporary file, then rename).
pub fn write_svg(path: &Path, fig: &Figure) -> anyhow::Result<()> {
    crate::formats::fsio::write_atomic(path, fig.to_svg().as_bytes())
}

impl Panel {
    /// The range of the data's x values, if there are any.
    fn x_data_range(&self) -> Option<(f64, f64)> {
        let xs = self
            .series
            .iter()
            .flat_map(|s| points(&s.x, &s.y).map(|(x, _)| x));
        min_max(xs)
    }

    /// The range of the y values, bands and reference lines, if there are any.
    fn y_data_range(&self) -> Option<(f64, f64)> {
        let lines = self
            .series
            .iter()
            .flat_map(|s| points(&s.x, &s.y).map(|(_, y)| y));
        let bands = self.series.iter().flat_map(|s| {
            s.band
                .iter()
                .flat_map(move |(lo, hi)| band_points(&s.x, lo, hi).flat_map(|(_, l, h)| [l, h]))
        });
        let refs = self.hlines.iter().map(|h| h.1).filter(|&v| usable(v));
        min_max(lines.chain(bands).chain(refs))
    }
}

/// Where a panel's plot area is and how data maps onto it.
struct Frame {
    /// Left and top edges of the plot area.
    px: f64,
    py: f64,
    /// Width and height of the plot area.
    pw: f64,
    ph: f64,
    xa: Axis,
    ya: Axis,
}

impl Frame {
    /// The plot area of the panel at (`x0`, `y0`), with axes fitted to its data.
    fn of(panel: &Panel, x0: f64, y0: f64) -> Frame {
        let (x_lo, x_hi) = panel.x_data_range().unwrap_or((0.0, 1.0));
        let (y_lo, y_hi) = panel.y_data_range().unwrap_or((0.0, 1.0));
        Frame {
            px: x0 + MARGIN_L,
            py: y0 + MARGIN_T,
            pw: PANEL_W - MARGIN_L - MARGIN_R,
            ph: PANEL_H - MARGIN_T - MARGIN_B,
            xa: Axis::fit(x_lo, x_hi, None),
            ya: Axis::fit(y_lo, y_hi, panel.y_range),
        }
    }

    fn to_px(&self, x: f64) -> f64 {
        self.px + (x - self.xa.lo) / (self.xa.hi - self.xa.lo) * self.pw
    }

    fn to_py(&self, y: f64) -> f64 {
        self.py + self.ph - (y - self.ya.lo) / (self.ya.hi - self.ya.lo) * self.ph
    }
}

fn draw_panel(svg: &mut String, panel: &Panel, index: usize, x0: f64, y0: f64, legend: bool) {
    let f = Frame::of(panel, x0, y0);
    let _ = writeln!(svg, "<g>");
    if !panel.title.is_empty() {
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="{}" font-size="13" font-weight="bold" text-anchor="middle">{}</text>"#,
            num(f.px + f.pw / 2.0),
            num(y0 + 22.0),
            escape(&panel.title)
        );
    }
    draw_grid(svg, &f);
    draw_axis_labels(svg, panel, &f, x0);
    // Data, clipped to the plot area (a fixed y range may cut it).
    let clip = format!("clip{index}");
    let _ = writeln!(
        svg,
        r#"<clipPath id="{clip}"><rect x="{}" y="{}" width="{}" height="{}"/></clipPath>"#,
        num(f.px),
        num(f.py),
        num(f.pw),
        num(f.ph)
    );
    let _ = writeln!(svg, r#"<g clip-path="url(#{clip})">"#);
    draw_bands(svg, panel, &f);
    draw_hlines(svg, panel, &f);
    draw_lines(svg, panel, &f);
    let _ = writeln!(svg, "</g>");
    if panel.x_data_range().is_none() {
        let _ = writeln!(
            svg,
            r##"<text x="{}" y="{}" font-size="12" fill="#777777" text-anchor="middle">no data</text>"##,
            num(f.px + f.pw / 2.0),
            num(f.py + f.ph / 2.0)
        );
    }
    let _ = writeln!(
        svg,
        r##"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="#333333" stroke-width="1"/>"##,
        num(f.px),
        num(f.py),
        num(f.pw),
        num(f.ph)
    );
    if legend {
        let entries = legend_entries(panel);
        let (places, _) = legend_layout(&entries, f.pw);
        draw_legend(svg, &entries, &places, f.px, y0 + PANEL_H);
    }
    let _ = writeln!(svg, "</g>");
}

/// Grid lines and tick labels of both axes.
fn draw_grid(svg: &mut String, f: &Frame) {
    for &t in &f.xa.ticks {
        let x = num(f.to_px(t));
        let _ = writeln!(
            svg,
            r##"<line x1="{x}" y1="{}" x2="{x}" y2="{}" stroke="#e3e3e3" stroke-width="1"/>"##,
            num(f.py),
            num(f.py + f.ph)
        );
        let _ = writeln!(
            svg,
            r#"<text x="{x}" y="{}" font-size="{TICK_FONT}" text-anchor="middle">{}</text>"#,
            num(f.py + f.ph + 16.0),
            escape(&f.xa.label(t))
        );
    }
    for &t in &f.ya.ticks {
        let y = num(f.to_py(t));
        let _ = writeln!(
            svg,
            r##"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="#e3e3e3" stroke-width="1"/>"##,
            num(f.px),
            num(f.px + f.pw)
        );
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="{}" font-size="{TICK_FONT}" text-anchor="end">{}</text>"#,
            num(f.px - 6.0),
            num(f.to_py(t) + 4.0),
            escape(&f.ya.label(t))
        );
    }
}

/// The axis labels: under the plot area, and turned along its left side.
fn draw_axis_labels(svg: &mut String, panel: &Panel, f: &Frame, x0: f64) {
    if !panel.x_label.is_empty() {
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="{}" font-size="12" text-anchor="middle">{}</text>"#,
            num(f.px + f.pw / 2.0),
            num(f.py + f.ph + 36.0),
            escape(&panel.x_label)
        );
    }
    if !panel.y_label.is_empty() {
        let (lx, ly) = (num(x0 + 16.0), num(f.py + f.ph / 2.0));
        let _ = writeln!(
            svg,
            r#"<text x="{lx}" y="{ly}" font-size="12" text-anchor="middle" transform="rotate(-90 {lx} {ly})">{}</text>"#,
            escape(&panel.y_label)
        );
    }
}

/// The shaded bands, behind everything else.
fn draw_bands(svg: &mut String, panel: &Panel, f: &Frame) {
    for (k, s) in panel.series.iter().enumerate() {
        let Some((lo, hi)) = &s.band else { continue };
        for run in runs(gapped_band(&s.x, lo, hi)) {
            let upper = run.iter().map(|&(x, _, h)| (f.to_px(x), f.to_py(h)));
            let lower = run.iter().rev().map(|&(x, l, _)| (f.to_px(x), f.to_py(l)));
            let _ = writeln!(
                svg,
                r#"<polygon points="{}" fill="{}" fill-opacity="0.2" stroke="none"/>"#,
                point_list(upper.chain(lower)),
                series_colour(k)
            );
        }
    }
}

/// The dashed reference lines, across the whole plot area.
fn draw_hlines(svg: &mut String, panel: &Panel, f: &Frame) {
    for (k, (name, y)) in panel.hlines.iter().enumerate() {
        if usable(*y) {
            let yy = num(f.to_py(*y));
            let _ = writeln!(
                svg,
                r#"<line x1="{}" y1="{yy}" x2="{}" y2="{yy}" stroke="{}" stroke-width="1.5" stroke-dasharray="7 4"><title>{}</title></line>"#,
                num(f.px),
                num(f.px + f.pw),
                hline_colour(k),
                escape(name)
            );
        }
    }
}

/// The series' lines, on top; a lone point between gaps is drawn as a dot.
fn draw_lines(svg: &mut String, panel: &Panel, f: &Frame) {
    for (k, s) in panel.series.iter().enumerate() {
        let colour = series_colour(k);
        let dash = if s.dashed {
            r#" stroke-dasharray="6 4""#
        } else {
            ""
        };
        let mut d = String::new();
        for run in runs(gapped_points(&s.x, &s.y)) {
            if let [(x, y)] = run.as_slice() {
                let _ = writeln!(
                    svg,
                    r#"<circle cx="{}" cy="{}" r="2" fill="{colour}"/>"#,
                    num(f.to_px(*x)),
                    num(f.to_py(*y))
                );
                continue;
            }
            for (j, &(x, y)) in run.iter().enumerate() {
                let (cmd, px, py) = (if j == 0 { "M" } else { "L" }, f.to_px(x), f.to_py(y));
                let _ = write!(d, "{cmd}{},{} ", num(px), num(py));
            }
        }
        if !d.is_empty() {
            let _ = writeln!(
                svg,
                r#"<path d="{}" fill="none" stroke="{colour}" stroke-width="1.8" stroke-linejoin="round"{dash}><title>{}</title></path>"#,
                d.trim_end(),
                escape(&s.name)
            );
        }
    }
}

/// One legend entry: name, colour, dashed, with band sample.
#[derive(Debug, PartialEq)]
struct LegendEntry<'a> {
    name: &'a str,
    colour: &'static str,
    dash: Option<&'static str>,
    band: bool,
}

fn legend_entries(panel: &Panel) -> Vec<LegendEntry<'_>> {
    if panel.series.len() < 2 && panel.hlines.is_empty() {
        return Vec::new();
    }
    let lines = panel.series.iter().enumerate().map(|(k, s)| LegendEntry {
        name: &s.name,
        colour: series_colour(k),
        dash: s.dashed.then_some("6 4"),
        band: s.band.is_some(),
    });
    let refs = panel
        .hlines
        .iter()
        .enumerate()
        .map(|(k, (name, _))| LegendEntry {
            name,
            colour: hline_colour(k),
            dash: Some("7 4"),
            band: false,
        });
    lines.chain(refs).collect()
}

/// Where each legend entry goes (x offset, row) and how many rows there are: entries flow
/// left to right and wrap at `max_w`.
fn legend_layout(entries: &[LegendEntry<'_>], max_w: f64) -> (Vec<(f64, usize)>, usize) {
    let (mut x, mut row) = (0.0, 0);
    let mut places = Vec::new();
    for e in entries {
        let w = LEGEND_SAMPLE_W + 6.0 + text_width(e.name, TICK_FONT) + 16.0;
        if x > 0.0 && x + w > max_w {
            x = 0.0;
            row += 1;
        }
        places.push((x, row));
        x += w;
    }
    let rows = if places.is_empty() { 0 } else { row + 1 };
    (places, rows)
}

fn draw_legend(
    svg: &mut String,
    entries: &[LegendEntry<'_>],
    places: &[(f64, usize)],
    x0: f64,
    y0: f64,
) {
    for (e, &(dx, row)) in entries.iter().zip(places) {
        let x = x0 + dx;
        let y = y0 + row as f64 * LEGEND_ROW_H + 8.0;
        if e.band {
            let _ = writeln!(
                svg,
                r#"<rect x="{}" y="{}" width="{LEGEND_SAMPLE_W}" height="10" fill="{}" fill-opacity="0.2"/>"#,
                num(x),
                num(y - 5.0),
                e.colour
            );
        }
        let dash = e
            .dash
            .map(|d| format!(r#" stroke-dasharray="{d}""#))
            .unwrap_or_default();
        let _ = writeln!(
            svg,
            r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="1.8"{dash}/>"#,
            num(x),
            num(y),
            num(x + LEGEND_SAMPLE_W),
            num(y),
            e.colour
        );
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="{}" font-size="{TICK_FONT}">{}</text>"#,
            num(x + LEGEND_SAMPLE_W + 6.0),
            num(y + 4.0),
            escape(e.name)
        );
    }
}

/// `text` broken at spaces into lines of at most `max_w` pixels at `font_size` (a word
/// longer than a line stays whole); no lines for empty text.
pub(super) fn wrap(text: &str, max_w: f64, font_size: f64) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split_whitespace() {
        match lines.last_mut() {
            Some(line) if text_width(&format!("{line} {word}"), font_size) <= max_w => {
                line.push(' ');
                line.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// An axis: its limits and tick values at a "nice" step (1, 2 or 5 times a power of ten).
#[derive(Debug, Clone, PartialEq)]
struct Axis {
    lo: f64,
    hi: f64,
    step: f64,
    ticks: Vec<f64>,
}

impl Axis {
    /// An axis covering `min..=max` (widened to whole steps, with headroom where the data
    /// reaches an end), or exactly `fixed` if that is a finite, increasing range.
    fn fit(min: f64, max: f64, fixed: Option<(f64, f64)>) -> Axis {
        if let Some((lo, hi)) = fixed.filter(|&(lo, hi)| usable(lo) && usable(hi) && lo < hi) {
            // Up to 9 intervals, so a range from an automatic fit (up to 7 intervals plus
            // the rounded ends) usually keeps its step.
            let step = nice_step((hi - lo) / 9.0);
            return Axis {
                lo,
                hi,
                step,
                ticks: ticks_within(lo, hi, step),
            };
        }
        let (min, max) = if usable(min) && usable(max) && min <= max {
            (min, max)
        } else {
            (0.0, 1.0)
        };
        // Constant data: pad so the line sits mid-panel instead of dividing by zero.
        let (min, max) = if max - min > f64::EPSILON * max.abs().max(min.abs()) {
            (min, max)
        } else {
            let pad = if min == 0.0 { 1.0 } else { min.abs() * 0.1 };
            (min - pad, max + pad)
        };
        // At most 7 intervals over the data, plus the partial ones at the rounded ends.
        let step = nice_step((max - min) / 7.0);
        let lo = (min / step).floor() * step;
        let hi = (max / step).ceil() * step;
        let (frame_lo, frame_hi) = headroom(lo, hi, min, max);
        Axis {
            lo: frame_lo,
            hi: frame_hi,
            step,
            ticks: ticks_within(frame_lo, frame_hi, step),
        }
    }

    /// A tick's label, with as many decimals as the step needs.
    fn label(&self, v: f64) -> String {
        let big = self.lo.abs().max(self.hi.abs());
        if v == 0.0 {
            return "0".to_string();
        }
        if !(1e-4..1e6).contains(&big) {
            // Scientific, without zeros that carry nothing: "2.50e6" reads "2.5e6".
            let text = format!("{v:.2e}");
            let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
            let mantissa = if mantissa.contains('.') {
                mantissa.trim_end_matches('0').trim_end_matches('.')
            } else {
                mantissa
            };
            return format!("{mantissa}e{exponent}");
        }
        let decimals = (-self.step.log10().floor()).max(0.0) as usize;
        let text = format!("{v:.decimals$}");
        // "-0" reads as a bug.
        if text
            .trim_start_matches('-')
            .chars()
            .all(|c| c == '0' || c == '.')
        {
            "0".to_string()
        } else {
            text
        }
    }
}

/// The frame of an axis from `lo` to `hi` showing data `min..=max`: data on the frame
/// (CartPole's 200 at a tick) hides under it, so an end the data comes that close to moves
/// out by `HEADROOM` of the range; the ticks stay where they were.
fn headroom(lo: f64, hi: f64, min: f64, max: f64) -> (f64, f64) {
    let near = HEADROOM_NEAR * (hi - lo);
    let pad = HEADROOM * (hi - lo);
    let frame_lo = if min - lo < near { lo - pad } else { lo };
    let frame_hi = if hi - max < near { hi + pad } else { hi };
    (frame_lo, frame_hi)
}

/// The nice step (1, 2 or 5 times a power of ten) nearest above `raw`.
fn nice_step(raw: f64) -> f64 {
    if !raw.is_finite() || raw <= 0.0 {
        return 1.0;
    }
    let magnitude = libm::pow(10.0, raw.log10().floor());
    let fraction = raw / magnitude;
    let nice = if fraction <= 1.0 {
        1.0
    } else if fraction <= 2.0 {
        2.0
    } else if fraction <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * magnitude
}

/// The multiples of `step` within `lo..=hi` (with a little tolerance for rounding).
fn ticks_within(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    // Computed from the index, not accumulated, so rounding errors do not build up.
    (first..=last.min(first + 50))
        .map(|i| i as f64 * step)
        .collect()
}

fn usable(v: f64) -> bool {
    v.is_finite() && v.abs() < MAX_VALUE
}

fn min_max(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// The usable points of a line.
fn points<'a>(x: &'a [f64], y: &'a [f64]) -> impl Iterator<Item = (f64, f64)> + 'a {
    gapped_points(x, y).flatten()
}

/// The points of a line, `None` where a value is unusable (a gap).
fn gapped_points<'a>(x: &'a [f64], y: &'a [f64]) -> impl Iterator<Item = Option<(f64, f64)>> + 'a {
    x.iter()
        .zip(y)
        .map(|(&x, &y)| (usable(x) && usable(y)).then_some((x, y)))
}

/// The points of a band, skipping unusable ones.
fn band_points<'a>(
    x: &'a [f64],
    lo: &'a [f64],
    hi: &'a [f64],
) -> impl Iterator<Item = (f64, f64, f64)> + 'a {
    gapped_band(x, lo, hi).flatten()
}

/// The points of a band, `None` where a value is unusable (a gap).
fn gapped_band<'a>(
    x: &'a [f64],
    lo: &'a [f64],
    hi: &'a [f64],
) -> impl Iterator<Item = Option<(f64, f64, f64)>> + 'a {
    x.iter()
        .zip(lo)
        .zip(hi)
        .map(|((&x, &l), &h)| (usable(x) && usable(l) && usable(h)).then_some((x, l, h)))
}

/// Runs of consecutive points between gaps (`None`s).
fn runs<T>(items: impl Iterator<Item = Option<T>>) -> Vec<Vec<T>> {
    let mut out = Vec::new();
    let mut current = Vec::new();
    for item in items {
        match item {
            Some(p) => current.push(p),
            None if !current.is_empty() => out.push(std::mem::take(&mut current)),
            None => {}
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

/// SVG `points` text for a polygon.
fn point_list(points: impl Iterator<Item = (f64, f64)>) -> String {
    points
        .map(|(x, y)| format!("{},{}", num(x), num(y)))
        .collect::<Vec<_>>()
        .join(" ")
}

fn series_colour(k: usize) -> &'static str {
    PALETTE[k % PALETTE.len()]
}

fn hline_colour(k: usize) -> &'static str {
    HLINE_COLOURS[k % HLINE_COLOURS.len()]
}

fn text_width(text: &str, font_size: f64) -> f64 {
    text.chars().count() as f64 * font_size * CHAR_W
}

/// A coordinate with at most two decimals and no trailing zeros: fixed, so output is
/// byte-for-byte reproducible.
pub(super) fn num(v: f64) -> String {
    let text = format!("{v:.2}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".to_string()
    } else {
        text.to_string()
    }
}

/// An SVG document of `width` x `height` pixels, opened with its white background.
pub(super) fn svg_start(width: f64, height: f64) -> String {
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="DejaVu Sans, Arial, Helvetica, sans-serif">"#,
        w = num(width),
        h = num(height)
    );
    let _ = writeln!(
        svg,
        r##"<rect x="0" y="0" width="{}" height="{}" fill="#ffffff"/>"##,
        num(width),
        num(height)
    );
    svg
}

/// Escapes text for XML content and attribute values.
pub(super) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Control characters are not allowed in XML 1.0 at all.
            c if c.is_control() && !matches!(c, '\n' | '\r' | '\t') => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Checks that tags nest and close, and that `&` only starts an entity: enough to
    /// catch broken SVG without an XML parser.
    fn assert_well_formed(svg: &str) {
        let mut stack: Vec<String> = Vec::new();
        let mut rest = svg;
        let mut roots = 0;
        while let Some(start) = rest.find('<') {
            check_text(&rest[..start]);
            let end = rest[start..].find('>').expect("unclosed tag") + start;
            let tag = &rest[start + 1..end];
            assert!(!tag.contains('<'), "'<' inside tag: {tag}");
            let name = |t: &str| {
                t.split_whitespace()
                    .next()
                    .unwrap_or("")
                    .trim_end_matches('/')
                    .to_string()
            };
            if let Some(closing) = tag.strip_prefix('/') {
                assert_eq!(
                    stack.pop().as_deref(),
                    Some(closing.trim()),
                    "mismatched </{closing}>"
                );
            } else if tag.ends_with('/') {
                assert!(!stack.is_empty(), "element outside the root: {tag}");
            } else {
                if stack.is_empty() {
                    roots += 1;
                }
                stack.push(name(tag));
            }
            check_attribute_text(tag);
            rest = &rest[end + 1..];
        }
        check_text(rest);
        assert!(stack.is_empty(), "unclosed: {stack:?}");
        assert_eq!(roots, 1);
        assert!(svg.starts_with("<svg "));
    }

    fn check_text(text: &str) {
        assert!(!text.contains('>'), "raw '>' in text: {text}");
        check_entities(text);
    }

    fn check_attribute_text(tag: &str) {
        // Attribute values are double-quoted: an even number of quotes.
        assert_eq!(tag.matches('"').count() % 2, 0, "unbalanced quotes: {tag}");
        check_entities(tag);
    }

    fn check_entities(text: &str) {
        for (i, _) in text.match_indices('&') {
            let entity = &text[i..];
            assert!(
                ["&amp;", "&lt;", "&gt;", "&quot;", "&apos;"]
                    .iter()
                    .any(|e| entity.starts_with(e)),
                "bare '&' in: {text}"
            );
        }
    }

    /// Learning curves over four panels, like the paper's Figures 2-4.
    fn example_figure() -> Figure {
        let panels = [1, 2, 4, 8]
            .iter()
            .map(|&n| {
                let x: Vec<f64> = (0..200).map(f64::from).collect();
                let curve = |scale: f64| -> Vec<f64> {
                    x.iter()
                        .map(|&i| 500.0 * scale * (1.0 - libm::exp(-i / (20.0 * f64::from(n)))))
                        .collect()
                };
                let mean = curve(0.9);
                let spread: Vec<f64> = x
                    .iter()
                    .map(|&i| 30.0 + 40.0 * libm::sin(i / 15.0).abs())
                    .collect();
                let lo = mean.iter().zip(&spread).map(|(m, s)| m - s).collect();
                let hi = mean.iter().zip(&spread).map(|(m, s)| m + s).collect();
                let mut bc = curve(0.6);
                bc[120] = f64::NAN;
                Panel {
                    title: format!("n = {n} options"),
                    x_label: "iteration".into(),
                    y_label: "true return".into(),
                    series: vec![
                        Series::new("GAIRL", x.clone(), mean).with_band(lo, hi),
                        Series::new("behavioural cloning", x.clone(), bc).dashed(),
                    ],
                    hlines: vec![("expert".into(), 475.0)],
                    y_range: None,
                }
            })
            .collect();
        Figure {
            title: "CartPole: true return <mean ± spread over 5 seeds>".into(),
            panels,
            columns: 4,
        }
        .with_shared_y()
    }

    #[test]
    fn example_is_well_formed_and_deterministic() {
        let fig = example_figure();
        let svg = fig.to_svg();
        assert_well_formed(&svg);
        assert_eq!(svg, example_figure().to_svg());
        assert_eq!(svg.matches("<polygon").count(), 4);
        assert!(svg.contains("&lt;mean ± spread over 5 seeds&gt;"));
        assert!(svg.contains(">expert</text>"));
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }

    /// Writes the example for a person to look at: `cargo test -p gairl-trainer
    /// render_example -- --ignored`, then open /tmp/plot_example.svg.
    #[test]
    #[ignore]
    fn render_example() {
        write_svg(Path::new("/tmp/plot_example.svg"), &example_figure()).unwrap();
        let activations = Figure {
            title: "Option activations".into(),
            panels: vec![Panel {
                title: "n = 4".into(),
                x_label: "time step".into(),
                y_label: "P(option)".into(),
                series: (0..4)
                    .map(|k| {
                        let x: Vec<f64> = (0..100).map(f64::from).collect();
                        let y = x
                            .iter()
                            .map(|&t| 0.25 + 0.2 * libm::sin(t / 10.0 + f64::from(k)))
                            .collect();
                        Series::new(format!("option {k}"), x, y)
                    })
                    .collect(),
                hlines: vec![],
                y_range: Some((0.0, 1.0)),
            }],
            columns: 1,
        };
        write_svg(Path::new("/tmp/plot_activations.svg"), &activations).unwrap();
    }

    #[test]
    fn text_is_escaped() {
        let fig = Figure {
            title: r#"a<b & "c" 'd'>"#.into(),
            panels: vec![Panel {
                title: "<script>".into(),
                x_label: "x & y".into(),
                y_label: "\"q\"".into(),
                series: vec![
                    Series::new("s<1>", vec![0.0, 1.0], vec![0.0, 1.0]),
                    Series::new("t&u", vec![0.0], vec![1.0]),
                ],
                hlines: vec![("ref\u{1}<".into(), 0.5)],
                y_range: None,
            }],
            columns: 1,
        };
        let svg = fig.to_svg();
        assert_well_formed(&svg);
        assert!(svg.contains("a&lt;b &amp; &quot;c&quot; &apos;d&apos;&gt;"));
        assert!(svg.contains("&lt;script&gt;") && !svg.contains("<script>"));
        assert!(svg.contains(">s&lt;1&gt;</text>") && svg.contains(">t&amp;u</text>"));
        assert!(svg.contains(">ref &lt;</text>"));
    }

    #[test]
    fn non_finite_points_leave_gaps() {
        let x = vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, f64::NAN];
        let y = vec![1.0, 2.0, f64::NAN, 3.0, f64::INFINITY, 4.0, 5.0, 6.0];
        let panel = Panel {
            series: vec![Series::new("s", x, y)],
            ..Panel::default()
        };
        let svg = Figure {
            panels: vec![panel],
            ..Figure::default()
        }
        .to_svg();
        assert_well_formed(&svg);
        let path = svg.lines().find(|l| l.starts_with("<path")).unwrap();
        // Runs: [0,1], [3] (a lone point, drawn as a dot), [5,6].
        assert_eq!(path.matches('M').count(), 2, "{path}");
        assert_eq!(svg.matches("<circle").count(), 1);
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }

    #[test]
    fn empty_constant_and_odd_input_do_not_break() {
        let constant = Panel {
            series: vec![Series::new("c", vec![3.0, 3.0], vec![7.0, 7.0])],
            ..Panel::default()
        };
        let empty = Panel {
            series: vec![
                Series::new("e", vec![], vec![]),
                Series::new("nan", vec![f64::NAN], vec![1.0]),
            ],
            ..Panel::default()
        };
        let mismatched = Panel {
            series: vec![
                Series::new("m", vec![0.0, 1.0, 2.0], vec![5.0])
                    .with_band(vec![4.0, 3.0], vec![6.0]),
            ],
            y_range: Some((f64::NAN, 1.0)),
            ..Panel::default()
        };
        let huge = Panel {
            series: vec![Series::new("h", vec![0.0, 1.0], vec![-1e308, 1e308])],
            y_range: Some((5.0, 1.0)),
            ..Panel::default()
        };
        for columns in [0, 1, 3, 10] {
            let fig = Figure {
                title: String::new(),
                panels: vec![
                    constant.clone(),
                    empty.clone(),
                    mismatched.clone(),
                    huge.clone(),
                ],
                columns,
            };
            let svg = fig.to_svg();
            assert_well_formed(&svg);
            assert!(!svg.contains("NaN") && !svg.contains("inf"), "{svg}");
            assert_eq!(svg.matches("no data").count(), 2);
        }
        assert_well_formed(&Figure::default().to_svg());
    }

    #[test]
    fn nice_ticks() {
        let ticks = |lo, hi| Axis::fit(lo, hi, None).ticks;
        assert_eq!(ticks(0.0, 200.0), [0.0, 50.0, 100.0, 150.0, 200.0]);
        assert_eq!(ticks(0.0, 199.0), [0.0, 50.0, 100.0, 150.0, 200.0]);
        assert_eq!(ticks(-3.7, 12.2), [-5.0, 0.0, 5.0, 10.0, 15.0]);
        assert_eq!(ticks(0.0, 0.0), [-1.0, -0.5, 0.0, 0.5, 1.0]);
        assert_eq!(ticks(1e-3, 9e-3), [0.0, 0.002, 0.004, 0.006, 0.008, 0.01]);
        let unit = Axis::fit(0.0, 1.0, None);
        let labels: Vec<String> = unit.ticks.iter().map(|&t| unit.label(t)).collect();
        assert_eq!(labels, ["0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        let fixed = Axis::fit(30.0, 400.0, Some((0.0, 500.0)));
        assert_eq!((fixed.lo, fixed.hi), (0.0, 500.0));
        assert_eq!(fixed.ticks, [0.0, 100.0, 200.0, 300.0, 400.0, 500.0]);
        // A fixed range with room around 0..1 keeps the ticks of 0..1.
        let padded = Axis::fit(0.0, 1.0, Some((-0.05, 1.05)));
        let labels: Vec<String> = padded.ticks.iter().map(|&t| padded.label(t)).collect();
        assert_eq!(labels, ["0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        let constant = Axis::fit(5.0, 5.0, None);
        assert!(constant.lo < 5.0 && constant.hi > 5.0);
        let big = Axis::fit(0.0, 3e6, None);
        assert_eq!(big.label(2e6), "2e6");
        assert_eq!(big.label(2.5e6), "2.5e6");
        assert_eq!(big.label(0.0), "0");
        assert_eq!(Axis::fit(0.0, 3e-5, None).label(1e-5), "1e-5");
        assert_eq!(Axis::fit(-10.0, 10.0, None).label(-0.0), "0");
    }

    #[test]
    fn numbers_are_fixed_format() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(12.345), "12.35");
        assert_eq!(num(-0.001), "0");
        assert_eq!(num(2.50), "2.5");
    }

    #[test]
    fn legend_only_when_needed() {
        let one = Panel {
            series: vec![Series::new("only", vec![0.0, 1.0], vec![0.0, 1.0])],
            ..Panel::default()
        };
        assert!(legend_entries(&one).is_empty());
        let with_ref = Panel {
            hlines: vec![("expert".into(), 1.0)],
            ..one.clone()
        };
        assert_eq!(legend_entries(&with_ref).len(), 2);
        // Many long names wrap onto several rows.
        let many = Panel {
            series: (0..8)
                .map(|k| Series::new(format!("a long series name {k}"), vec![0.0], vec![0.0]))
                .collect(),
            ..Panel::default()
        };
        assert!(legend_layout(&legend_entries(&many), 356.0).1 > 2);
    }

    #[test]
    fn shared_y_is_the_union() {
        let panel = |lo: f64, hi: f64| Panel {
            series: vec![Series::new("s", vec![0.0, 1.0], vec![lo, hi])],
            ..Panel::default()
        };
        let fig = Figure {
            panels: vec![panel(0.0, 10.0), panel(-5.0, 3.0), Panel::default()],
            ..Figure::default()
        }
        .with_shared_y();
        // The union -5..10, with headroom at both ends since the data sits on ticks.
        let (lo, hi) = fig.panels[0].y_range.unwrap();
        assert!(
            lo < -5.0 && lo > -6.0 && hi > 10.0 && hi < 11.0,
            "{lo} {hi}"
        );
        for p in &fig.panels {
            assert_eq!(p.y_range, Some((lo, hi)));
        }
    }

    #[test]
    fn data_on_a_tick_gets_headroom_and_keeps_its_ticks() {
        // CartPole's returns: 20 up to exactly 200.
        let a = Axis::fit(20.0, 200.0, None);
        assert!(a.hi > 200.0 && a.hi <= 212.0, "{}", a.hi);
        assert_eq!(a.lo, 0.0);
        assert_eq!(a.ticks, [0.0, 50.0, 100.0, 150.0, 200.0]);
        // Data clear of the ends keeps the rounded ends.
        let b = Axis::fit(5.0, 187.0, None);
        assert_eq!((b.lo, b.hi), (0.0, 200.0));
    }

    #[test]
    fn long_titles_wrap_inside_the_figure() {
        let title = "Schedules on CartPole-v0: fixed (3 epochs every 6 iterations) vs adaptive, without and with the MI penalty (5 seeds)";
        let lines = wrap(title, 880.0 - 2.0 * TITLE_PAD, TITLE_FONT * BOLD_W);
        assert!(lines.len() == 2, "{lines:?}");
        assert_eq!(lines.join(" "), title);
        for l in &lines {
            assert!(text_width(l, TITLE_FONT * BOLD_W) <= 880.0 - 2.0 * TITLE_PAD);
        }
        assert!(wrap("", 100.0, 16.0).is_empty());
        assert_eq!(wrap("unbreakable", 1.0, 16.0), ["unbreakable"]);
    }

    #[test]
    fn panels_with_the_same_legend_share_one() {
        let panel = |title: &str| Panel {
            title: title.into(),
            series: vec![
                Series::new("GAIRL", vec![0.0, 1.0], vec![0.0, 1.0]),
                Series::new("MixGan", vec![0.0, 1.0], vec![1.0, 0.0]),
            ],
            hlines: vec![("expert".into(), 0.5)],
            ..Panel::default()
        };
        let legend_texts = |svg: &str| svg.matches(">MixGan</text>").count();
        let same = Figure {
            panels: vec![panel("a"), panel("b"), panel("c")],
            columns: 2,
            ..Figure::default()
        };
        assert_eq!(legend_texts(&same.to_svg()), 1);
        assert_well_formed(&same.to_svg());
        let mut different = same.clone();
        different.panels[2].hlines.clear();
        assert_eq!(legend_texts(&different.to_svg()), 3);
    }

    #[test]
    fn write_svg_writes_the_document() {
        let dir = std::env::temp_dir().join(format!("gairl-plot-{}", std::process::id()));
        let path = dir.join("fig.svg");
        let fig = example_figure();
        write_svg(&path, &fig).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), fig.to_svg());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
