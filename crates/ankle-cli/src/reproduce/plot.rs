//! SVG line figures (plotters, SVG backend only: text is left to the viewer's fonts).

use std::path::Path;

use plotters::prelude::*;

/// One line of a panel.
pub struct Series {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub color: usize,
    pub dashed: bool,
}

impl Series {
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, color: usize) -> Self {
        Self {
            label: label.into(),
            x,
            y,
            color,
            dashed: false,
        }
    }
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// One chart of a figure.
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

impl Panel {
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: vec![],
        }
    }
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
}

const PALETTE: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 0),
    RGBColor(255, 187, 120),
];

fn bounds(p: &Panel) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for s in &p.series {
        for (x, y) in s.x.iter().zip(&s.y) {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(*x);
                x1 = x1.max(*x);
                y0 = y0.min(*y);
                y1 = y1.max(*y);
            }
        }
    }
    if !x0.is_finite() {
        return (0.0, 1.0, 0.0, 1.0);
    }
    if x1 - x0 < 1e-12 {
        x1 = x0 + 1.0;
    }
    if y1 - y0 < 1e-9 {
        y0 -= 0.5;
        y1 += 0.5;
    }
    let pad = 0.06 * (y1 - y0);
    (x0, x1, y0 - pad, y1 + pad)
}

/// Draw `panels` on a grid of `cols` columns into an SVG file.
pub fn figure(
    path: &Path,
    title: &str,
    panels: &[Panel],
    cols: usize,
    panel: (u32, u32),
) -> Result<(), String> {
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols);
    let size = (panel.0 * cols as u32, panel.1 * rows as u32 + 40);
    let e = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    // Rendered to a string and written atomically (never through a planted link).
    let mut svg = String::new();
    draw(&mut svg, size, title, panels, (rows, cols)).map_err(|x| e(&x))?;
    crate::output::write_atomic(path, &svg)
}

/// The panels of [`figure`] drawn into `svg`.
fn draw(
    svg: &mut String,
    size: (u32, u32),
    title: &str,
    panels: &[Panel],
    (rows, cols): (usize, usize),
) -> Result<(), String> {
    let root = SVGBackend::with_string(svg, size).into_drawing_area();
    let e = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(|x| e(&x))?;
    let areas = root.split_evenly((rows, cols));
    for (area, p) in areas.iter().zip(panels) {
        let (x0, x1, y0, y1) = bounds(p);
        let mut chart = ChartBuilder::on(area)
            .caption(&p.title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc(p.x_label.as_str())
            .y_desc(p.y_label.as_str())
            .label_style(("sans-serif", 12))
            .axis_desc_style(("sans-serif", 14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|x| e(&x))?;
        for s in &p.series {
            let color = PALETTE[s.color % PALETTE.len()];
            let style = color.stroke_width(2);
            let pts: Vec<(f64, f64)> =
                s.x.iter()
                    .zip(&s.y)
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                    .map(|(x, y)| (*x, *y))
                    .collect();
            let anno = if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(pts, 7, 4, style))
                    .map_err(|x| e(&x))?
            } else {
                chart
                    .draw_series(LineSeries::new(pts, style))
                    .map_err(|x| e(&x))?
            };
            if !s.label.is_empty() {
                let dashed = s.dashed;
                anno.label(s.label.as_str()).legend(move |(x, y)| {
                    // A dashed line's legend shows dashes too.
                    let g = if dashed { 3 } else { 0 };
                    let seg = |a: i32, b: i32| PathElement::new(vec![(a, 0), (b, 0)], style);
                    EmptyElement::at((x, y)) + seg(0, 8 - g) + seg(8, 16 - g) + seg(16, 24 - g)
                });
            }
        }
        if p.series.iter().any(|s| !s.label.is_empty()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .label_font(("sans-serif", 12))
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(|x| e(&x))?;
        }
    }
    root.present().map_err(|x| e(&x))?;
    Ok(())
}
