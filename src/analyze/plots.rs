//! Plots of the analyses, each as PNG and SVG (plotters). Text needs a TrueType font: the first of
//! `$SABLIER_FONT` and the usual DejaVu / Liberation paths that exists; without one, no plots are
//! drawn and the report says so.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// One curve: name, points, colour, dashed, with markers, optional symmetric error bars.
pub struct Series {
    /// Legend label.
    pub name: String,
    /// (x, y) points; non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// Draw markers instead of a line.
    pub markers: bool,
    /// Error bars (same length as `points`), or empty.
    pub errors: Vec<f64>,
}

/// A colour from a small palette.
pub fn palette(k: usize) -> RGBColor {
    const P: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
        RGBColor(0, 0, 0),
        RGBColor(188, 189, 34),
    ];
    P[k % P.len()]
}

/// Register a font once; false if none was found.
pub fn font_available() -> bool {
    static OK: OnceLock<bool> = OnceLock::new();
    *OK.get_or_init(|| {
        let mut paths: Vec<PathBuf> = std::env::var_os("SABLIER_FONT").map(PathBuf::from).into_iter().collect();
        for p in [
            "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/TTF/DejaVuSans.ttf",
            "/usr/share/fonts/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
            "/usr/share/fonts/liberation/LiberationSans-Regular.ttf",
            "/Library/Fonts/Arial.ttf",
            "C:\\Windows\\Fonts\\arial.ttf",
        ] {
            paths.push(PathBuf::from(p));
        }
        for p in paths {
            if let Ok(bytes) = std::fs::read(&p) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return true;
                }
            }
        }
        false
    })
}

fn bounds(series: &[Series]) -> (f64, f64, f64, f64) {
    let mut b = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for (k, &(x, y)) in s.points.iter().enumerate() {
            if x.is_finite() && y.is_finite() {
                let e = s.errors.get(k).copied().filter(|e| e.is_finite()).unwrap_or(0.0);
                b = (b.0.min(x), b.1.max(x), b.2.min(y - e), b.3.max(y + e));
            }
        }
    }
    let pad = |lo: f64, hi: f64| {
        let d = if hi > lo { 0.05 * (hi - lo) } else { 0.5 };
        (lo - d, hi + d)
    };
    let (x0, x1) = pad(b.0, b.1);
    let (y0, y1) = pad(b.2, b.3);
    (x0, x1, y0, y1)
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (x0, x1, y0, y1) = bounds(series);
    if !(x0.is_finite() && y0.is_finite()) {
        return Err("no finite points to plot".into());
    }
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart.configure_mesh().x_desc(xlabel).y_desc(ylabel).label_style(("sans-serif", 15)).draw().map_err(e)?;
    for s in series {
        let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite()).collect();
        let color = s.color;
        let anno = if s.markers {
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled()))).map_err(e)?
        } else {
            chart.draw_series(LineSeries::new(pts.clone(), color.stroke_width(2))).map_err(e)?
        };
        anno.label(s.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
        if !s.errors.is_empty() {
            let bars: Vec<PathElement<(f64, f64)>> = s
                .points
                .iter()
                .zip(&s.errors)
                .filter(|((x, y), err)| x.is_finite() && y.is_finite() && err.is_finite())
                .map(|(&(x, y), &err)| PathElement::new(vec![(x, y - err), (x, y + err)], color))
                .collect();
            chart.draw_series(bars).map_err(e)?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Draw `series` into `stem.png` and `stem.svg`; returns the files written.
pub fn xy(stem: &Path, title: &str, xlabel: &str, ylabel: &str, series: &[Series]) -> Result<Vec<PathBuf>, String> {
    let (png, svg) = (stem.with_extension("png"), stem.with_extension("svg"));
    draw(BitMapBackend::new(&png, (900, 600)).into_drawing_area(), title, xlabel, ylabel, series)?;
    draw(SVGBackend::new(&svg, (900, 600)).into_drawing_area(), title, xlabel, ylabel, series)?;
    Ok(vec![png, svg])
}

/// A colour map for the velocity field: dark blue → cyan → yellow → red, `t` in [0, 1].
pub fn colormap(t: f64) -> RGBColor {
    let stops = [
        (0.0, (48, 18, 59)),
        (0.25, (40, 140, 230)),
        (0.5, (60, 220, 160)),
        (0.75, (250, 200, 40)),
        (1.0, (180, 20, 10)),
    ];
    let t = t.clamp(0.0, 1.0);
    for w in stops.windows(2) {
        let ((t0, c0), (t1, c1)) = (w[0], w[1]);
        if t <= t1 {
            let f = (t - t0) / (t1 - t0);
            let mix = |a: i32, b: i32| (a as f64 + f * (b - a) as f64).round() as u8;
            return RGBColor(mix(c0.0, c1.0), mix(c0.1, c1.1), mix(c0.2, c1.2));
        }
    }
    RGBColor(180, 20, 10)
}

fn draw_field<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    cells: &[(f64, f64, f64)],
    cell: f64,
    range: (f64, f64),
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (main, bar) = root.split_horizontally(root.dim_in_pixel().0 - 150);
    let rmax = cells.iter().map(|c| c.0).fold(0.0, f64::max) + cell;
    let (z0, z1) = cells.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| (a.min(c.1), b.max(c.1)));
    let mut chart = ChartBuilder::on(&main)
        .caption(title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(-rmax..rmax, (z0 - cell)..(z1 + cell))
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("r (m)")
        .y_desc("z (m)")
        .disable_mesh()
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    let (lo, hi) = range;
    let h = 0.5 * cell;
    chart
        .draw_series(cells.iter().flat_map(|&(r, z, v)| {
            let c = colormap((v - lo) / (hi - lo));
            [
                Rectangle::new([(r - h, z - h), (r + h, z + h)], c.filled()),
                Rectangle::new([(-r - h, z - h), (-r + h, z + h)], c.filled()),
            ]
        }))
        .map_err(e)?;
    let mut cb = ChartBuilder::on(&bar)
        .margin(10)
        .margin_top(40)
        .margin_right(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(e)?;
    cb.configure_mesh()
        .disable_x_axis()
        .disable_mesh()
        .y_desc("log10 |v| (m/s)")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    let n = 100;
    cb.draw_series((0..n).map(|k| {
        let (a, b) = (lo + (hi - lo) * k as f64 / n as f64, lo + (hi - lo) * (k + 1) as f64 / n as f64);
        Rectangle::new([(0.0, a), (1.0, b)], colormap((k as f64 + 0.5) / n as f64).filled())
    }))
    .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// The velocity field (cells: r, z, log10 speed), mirrored about the axis, as PNG and SVG.
pub fn field(stem: &Path, title: &str, cells: &[(f64, f64, f64)], cell: f64) -> Result<Vec<PathBuf>, String> {
    let vals: Vec<f64> = cells.iter().map(|c| c.2).filter(|v| v.is_finite()).collect();
    if vals.is_empty() {
        return Err("empty field".into());
    }
    let range =
        (vals.iter().cloned().fold(f64::INFINITY, f64::min), vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max));
    let (png, svg) = (stem.with_extension("png"), stem.with_extension("svg"));
    let (r, z) = cells
        .iter()
        .fold((0.0f64, (f64::INFINITY, f64::NEG_INFINITY)), |(r, z), c| (r.max(c.0), (z.0.min(c.1), z.1.max(c.1))));
    let aspect = (z.1 - z.0) / (2.0 * r);
    let h = (800.0 * aspect.clamp(0.4, 2.5)) as u32 + 80;
    draw_field(BitMapBackend::new(&png, (900, h)).into_drawing_area(), title, cells, cell, range)?;
    draw_field(SVGBackend::new(&svg, (900, h)).into_drawing_area(), title, cells, cell, range)?;
    Ok(vec![png, svg])
}

fn draw_lines<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    lines: &[(Vec<(f64, f64)>, f64)],
    bounds: (f64, f64, f64, f64),
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (x0, x1, z0, z1) = bounds;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(x0..x1, z0..z1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("z (m)")
        .disable_mesh()
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    for (pts, width) in lines {
        let w = width.round().clamp(1.0, 12.0) as u32;
        if pts.len() == 1 {
            chart.draw_series(std::iter::once(Circle::new(pts[0], 1, BLACK.filled()))).map_err(e)?;
        } else {
            chart.draw_series(std::iter::once(PathElement::new(pts.clone(), BLACK.stroke_width(w)))).map_err(e)?;
        }
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Polylines in the x-z plane (grain trajectories, force-network segments with a width in pixels),
/// as PNG and SVG, with equal scales on both axes.
pub fn lines(stem: &Path, title: &str, lines: &[(Vec<(f64, f64)>, f64)]) -> Result<Vec<PathBuf>, String> {
    let (mut x0, mut x1, mut z0, mut z1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for (pts, _) in lines {
        for &(x, z) in pts {
            (x0, x1, z0, z1) = (x0.min(x), x1.max(x), z0.min(z), z1.max(z));
        }
    }
    if !x0.is_finite() {
        return Err("nothing to draw".into());
    }
    let pad = 0.01;
    let b = (x0 - pad, x1 + pad, z0 - pad, z1 + pad);
    let aspect = (b.3 - b.2) / (b.1 - b.0);
    let h = (800.0 * aspect.clamp(0.3, 2.5)) as u32 + 60;
    let (png, svg) = (stem.with_extension("png"), stem.with_extension("svg"));
    draw_lines(BitMapBackend::new(&png, (860, h)).into_drawing_area(), title, lines, b)?;
    draw_lines(SVGBackend::new(&svg, (860, h)).into_drawing_area(), title, lines, b)?;
    Ok(vec![png, svg])
}
