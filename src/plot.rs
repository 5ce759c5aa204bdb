//! Multi-panel line figures (paper Figs. 4–6) written as PNG and SVG with `plotters`.
//!
//! A [`Figure`] is a grid of [`Panel`]s, each with lines, shaded bands (a ProMP's mean ± 2σ),
//! shaded x spans (phases) and gray vertical bars (the end of an observation). The same figure
//! is drawn on plotters' bitmap backend (encoded by `png`) and on its SVG backend, so the two
//! files show the same thing.
//!
//! Text needs a TrueType font. plotters' default font stack (font-kit) links the system's
//! fontconfig and freetype; instead its `ab_glyph` renderer is fed DejaVu Sans 2.37 built into
//! the binary (the `dejavu` crate), so a figure needs nothing from the machine and looks the
//! same on every one. `$TELEASSIST_FONT` names another `.ttf`; one that cannot be read or
//! parsed is reported once on stderr and the built-in font is used, so a bad font never costs
//! a study its results.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::files::{WriteError, write_atomically};

/// The font family name figures use (registered with plotters under this name).
const FAMILY: &str = "sans-serif";

/// The environment variable that names a `.ttf` to use instead of the built-in DejaVu Sans.
pub const FONT_VARIABLE: &str = "TELEASSIST_FONT";

/// Why a figure could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("the built-in DejaVu Sans cannot be registered with plotters")]
    BuiltInFont,
    #[error("drawing {what}: {reason}")]
    Draw { what: String, reason: String },
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

/// A polyline.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    pub points: Vec<(f64, f64)>,
    pub color: Rgb,
    /// Opacity, 0–1.
    pub alpha: f64,
    /// Stroke width, px.
    pub width: u32,
}

/// A shaded region between `lower` and `upper` over `x`.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    pub x: Vec<f64>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub color: Rgb,
    pub alpha: f64,
}

/// A shaded span of x over the whole height of a panel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Span {
    pub from: f64,
    pub to: f64,
    pub color: Rgb,
    pub alpha: f64,
}

/// One chart of the grid.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub spans: Vec<Span>,
    pub bands: Vec<Band>,
    pub lines: Vec<Line>,
    /// Gray vertical bars at these x (paper: the end of the observed portion).
    pub bars: Vec<f64>,
    /// The x range, when not the data's (panels that share a time axis).
    pub x_range: Option<(f64, f64)>,
}

/// A grid of panels, row-major, with a title and a legend line under it.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub title: String,
    /// (label, colour) entries of the legend.
    pub legend: Vec<(String, Rgb)>,
    pub rows: usize,
    pub cols: usize,
    /// `rows × cols` panels, row by row.
    pub panels: Vec<Panel>,
    /// Size of one panel, px.
    pub panel_size: (u32, u32),
}

const HEADER_PX: u32 = 56;

impl Figure {
    fn size(&self) -> (u32, u32) {
        (
            self.panel_size.0 * self.cols as u32,
            self.panel_size.1 * self.rows as u32 + HEADER_PX,
        )
    }

    /// The figure as PNG bytes.
    pub fn png(&self) -> Result<Vec<u8>, PlotError> {
        ensure_font()?;
        let (w, h) = self.size();
        let mut buffer = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(|e| self.draw_error(e))?;
        }
        let mut out = Vec::new();
        let mut encoder = png::Encoder::new(&mut out, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let encoded = encoder
            .write_header()
            .and_then(|mut writer| writer.write_image_data(&buffer));
        encoded.map_err(|e| PlotError::Draw {
            what: format!("{} (PNG encoding)", self.title),
            reason: e.to_string(),
        })?;
        Ok(out)
    }

    /// The figure as SVG text.
    pub fn svg(&self) -> Result<String, PlotError> {
        ensure_font()?;
        let mut out = String::new();
        {
            let root = SVGBackend::with_string(&mut out, self.size()).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(|e| self.draw_error(e))?;
        }
        Ok(out)
    }

    /// Writes `<stem>.png` and `<stem>.svg` in `dir` (each atomically); returns both paths.
    pub fn write(&self, dir: &Path, stem: &str) -> Result<[PathBuf; 2], PlotError> {
        let png = self.png()?;
        let svg = self.svg()?;
        let paths = [
            dir.join(format!("{stem}.png")),
            dir.join(format!("{stem}.svg")),
        ];
        write_atomically(&paths[0], &png)?;
        write_atomically(&paths[1], svg.as_bytes())?;
        Ok(paths)
    }

    fn draw_error(&self, e: impl std::fmt::Display) -> PlotError {
        PlotError::Draw {
            what: self.title.clone(),
            reason: e.to_string(),
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let fail = |e: DrawingAreaErrorKind<DB::ErrorType>| self.draw_error(e);
        root.fill(&WHITE).map_err(fail)?;
        let (header, body) = root.split_vertically(HEADER_PX);
        header
            .draw(&Text::new(
                self.title.clone(),
                (10, 6),
                (FAMILY, 18).into_font().color(&BLACK),
            ))
            .map_err(fail)?;
        let mut x = 10;
        for (label, color) in &self.legend {
            let c = rgb(*color);
            header
                .draw(&PathElement::new(
                    vec![(x, 39), (x + 24, 39)],
                    c.stroke_width(3),
                ))
                .map_err(fail)?;
            let text = Text::new(label.clone(), (x + 30, 32), (FAMILY, 13).into_font());
            header.draw(&text).map_err(fail)?;
            // About 6.5 px per character at 13 px (DejaVu Sans averages 0.5 em).
            x += 42 + (13 * label.chars().count() as i32) / 2;
        }
        let cells = body.split_evenly((self.rows, self.cols));
        for (panel, cell) in self.panels.iter().zip(cells.iter()) {
            draw_panel(panel, cell).map_err(|e| PlotError::Draw {
                what: format!("{}: panel `{}`", self.title, panel.title),
                reason: e.to_string(),
            })?;
        }
        Ok(())
    }
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// The x and y ranges that hold everything drawn in `panel`, with a margin.
fn panel_ranges(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    let mut take = |px: f64, py: f64| {
        if px.is_finite() && py.is_finite() {
            x = (x.0.min(px), x.1.max(px));
            y = (y.0.min(py), y.1.max(py));
        }
    };
    for line in &panel.lines {
        for &(px, py) in &line.points {
            take(px, py);
        }
    }
    for band in &panel.bands {
        for (i, &bx) in band.x.iter().enumerate() {
            take(bx, band.lower[i]);
            take(bx, band.upper[i]);
        }
    }
    let widen = |(lo, hi): (f64, f64), margin: f64| {
        if !(lo.is_finite() && hi.is_finite()) {
            return (0.0, 1.0);
        }
        let pad = if hi > lo { margin * (hi - lo) } else { 0.5 };
        (lo - pad, hi + pad)
    };
    (panel.x_range.unwrap_or(widen(x, 0.0)), widen(y, 0.08))
}

fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let ((x0, x1), (y0, y1)) = panel_ranges(panel);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FAMILY, 13))
        .margin(6)
        .x_label_area_size(30)
        .y_label_area_size(48)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(225, 225, 225))
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_labels(5)
        .y_labels(5)
        .label_style((FAMILY, 10))
        .axis_desc_style((FAMILY, 11))
        .draw()?;
    for span in &panel.spans {
        let (a, b) = (span.from.max(x0), span.to.min(x1));
        if b > a {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(a, y0), (b, y1)],
                rgb(span.color).mix(span.alpha).filled(),
            )))?;
        }
    }
    for band in &panel.bands {
        let mut outline: Vec<(f64, f64)> = band.x.iter().copied().zip(band.upper.clone()).collect();
        outline.extend(band.x.iter().copied().zip(band.lower.clone()).rev());
        chart.draw_series(std::iter::once(Polygon::new(
            outline,
            rgb(band.color).mix(band.alpha).filled(),
        )))?;
    }
    for &bar in &panel.bars {
        let half = 0.004 * (x1 - x0);
        chart.draw_series(std::iter::once(Rectangle::new(
            [(bar - half, y0), (bar + half, y1)],
            RGBColor(128, 128, 128).mix(0.6).filled(),
        )))?;
    }
    for line in &panel.lines {
        chart.draw_series(LineSeries::new(
            line.points.iter().copied(),
            rgb(line.color).mix(line.alpha).stroke_width(line.width),
        ))?;
    }
    Ok(())
}

/// Registers the figures' font once per process (module documentation): `$TELEASSIST_FONT`
/// when it names a usable TTF, else the built-in DejaVu Sans. The first call reports an
/// unusable `$TELEASSIST_FONT` on stderr; a command that will draw calls it before long work,
/// so the report comes first.
pub fn ensure_font() -> Result<(), PlotError> {
    static FONT: OnceLock<bool> = OnceLock::new();
    let registered = FONT.get_or_init(|| {
        if let Some(path) = std::env::var_os(FONT_VARIABLE).map(PathBuf::from) {
            match user_font(&path) {
                Ok(()) => return true,
                Err(reason) => eprintln!(
                    "warning: {FONT_VARIABLE}={}: {reason}; the figures use the built-in DejaVu Sans",
                    path.display()
                ),
            }
        }
        plotters::style::register_font(FAMILY, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    if *registered {
        Ok(())
    } else {
        Err(PlotError::BuiltInFont)
    }
}

/// Registers the TTF at `path`, or says why it cannot be used.
fn user_font(path: &Path) -> Result<(), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot be read ({e})"))?;
    // plotters keeps a font for the whole process: leaked once, on purpose.
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    plotters::style::register_font(FAMILY, FontStyle::Normal, bytes)
        .map_err(|_| "not a TrueType font ab_glyph can parse".to_string())
}

/// Colours shared by the figures (a colour-blind-safe set, Okabe & Ito).
pub mod palette {
    use super::Rgb;
    pub const BLUE: Rgb = (0, 114, 178);
    pub const ORANGE: Rgb = (230, 159, 0);
    pub const GREEN: Rgb = (0, 158, 115);
    pub const VERMILION: Rgb = (213, 94, 0);
    pub const PURPLE: Rgb = (204, 121, 167);
    pub const SKY: Rgb = (86, 180, 233);
    pub const BLACK: Rgb = (0, 0, 0);
    pub const GRAY: Rgb = (110, 110, 110);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn figure() -> Figure {
        let line = Line {
            points: (0..50)
                .map(|i| (i as f64 * 0.1, (i as f64 * 0.1).sin()))
                .collect(),
            color: palette::BLUE,
            alpha: 1.0,
            width: 2,
        };
        let panel = Panel {
            title: "sin".into(),
            x_label: "t [s]".into(),
            y_label: "y".into(),
            spans: vec![Span {
                from: 1.0,
                to: 2.0,
                color: palette::ORANGE,
                alpha: 0.2,
            }],
            bands: vec![Band {
                x: vec![0.0, 5.0],
                lower: vec![-0.5, -0.5],
                upper: vec![0.5, 0.5],
                color: palette::SKY,
                alpha: 0.3,
            }],
            lines: vec![line],
            bars: vec![2.5],
            x_range: None,
        };
        Figure {
            title: "test".into(),
            legend: vec![("sin".into(), palette::BLUE)],
            rows: 1,
            cols: 2,
            panels: vec![panel.clone(), panel],
            panel_size: (200, 150),
        }
    }

    #[test]
    fn figures_are_the_same_bytes_twice() {
        let a = figure().png().expect("png");
        assert!(a.starts_with(b"\x89PNG"));
        assert_eq!(a, figure().png().expect("png"));
        let svg = figure().svg().expect("svg");
        assert!(svg.contains("<svg") && svg.contains("sin"));
        assert_eq!(svg, figure().svg().expect("svg"));
    }

    #[test]
    fn ranges_hold_lines_and_bands() {
        let ((x0, x1), (y0, y1)) = panel_ranges(&figure().panels[0]);
        assert!(x0 <= 0.0 && x1 >= 4.9);
        assert!(y0 < -0.99 && y1 > 0.99);
    }
}
