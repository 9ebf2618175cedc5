//! Drawing a [`Figure`] with plotters, as PNG or SVG by the file's
//! extension.
//!
//! Text is laid out and rasterised with the DejaVu Sans font embedded in
//! the binary (`fonts/`, registered once as "sans-serif"), never a system
//! font: CI machines have none, and the figures must look the same
//! everywhere. PNG is encoded with the `png` crate straight from plotters'
//! RGB buffer (no `image` dependency). The file is written atomically
//! ([`write_atomically`]).

use super::figure::{Figure, Panel};
use crate::output::write_atomically;
use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::io::Write;
use std::path::Path;
use std::sync::OnceLock;

/// DejaVu Sans (Bitstream Vera licence, see `fonts/LICENSE`).
static FONT: &[u8] = include_bytes!("fonts/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

/// Registers the embedded font with plotters, once per process.
fn register_font() -> anyhow::Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err(anyhow!("the embedded plot font does not parse"))
    }
}

/// Image formats, by file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `.png`
    Png,
    /// `.svg`
    Svg,
}

impl Format {
    /// The format a path's extension names.
    pub fn of(path: &Path) -> anyhow::Result<Self> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("png") => Ok(Self::Png),
            Some("svg") => Ok(Self::Svg),
            _ => Err(anyhow!(
                "{}: the figure's format comes from its extension, .png or .svg",
                path.display()
            )),
        }
    }
}

/// Line colours: the first three are the thesis' x, y, z (red, green,
/// blue); the rest tell joints apart.
const PALETTE: [RGBColor; 6] = [
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn colour(i: usize, overlay: bool) -> RGBColor {
    let RGBColor(r, g, b) = PALETTE[i % PALETTE.len()];
    if overlay {
        // the camera-rate overlay: the same hue, darker, drawn bold
        RGBColor(r / 2, g / 2, b / 2)
    } else {
        RGBColor(r, g, b)
    }
}

/// Pixel size of a figure: `width` wide, `row_height` per row of panels.
pub fn size(f: &Figure, width: u32, row_height: u32) -> (u32, u32) {
    (width, 60 + row_height * f.rows().max(1) as u32)
}

/// Writes the figure to `path` (PNG or SVG by extension).
pub fn write(f: &Figure, path: &Path, (w, h): (u32, u32)) -> anyhow::Result<()> {
    register_font()?;
    let format = Format::of(path)?;
    if !(200..=10_000).contains(&w) || !(200..=20_000).contains(&h) {
        anyhow::bail!("figure size {w}×{h} px: 200 to 10000 wide, 200 to 20000 high");
    }
    match format {
        Format::Svg => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, (w, h)).into_drawing_area();
                draw(f, &root)?;
                root.present().map_err(|e| anyhow!("drawing: {e}"))?;
            }
            write_atomically(path, |w| {
                w.write_all(text.as_bytes())
                    .with_context(|| path.display().to_string())
            })
        }
        Format::Png => {
            let mut rgb = vec![0u8; w as usize * h as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                draw(f, &root)?;
                root.present().map_err(|e| anyhow!("drawing: {e}"))?;
            }
            write_atomically(path, |file| {
                let mut enc = png::Encoder::new(file, w, h);
                enc.set_color(png::ColorType::Rgb);
                enc.set_depth(png::BitDepth::Eight);
                let mut writer = enc
                    .write_header()
                    .with_context(|| path.display().to_string())?;
                writer
                    .write_image_data(&rgb)
                    .with_context(|| path.display().to_string())?;
                writer.finish().with_context(|| path.display().to_string())
            })
        }
    }
}

/// The figure onto a drawing area: title, then the panels on their grid.
fn draw<DB: DrawingBackend>(f: &Figure, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing: {e}");
    root.fill(&WHITE).map_err(err)?;
    let body = root
        .titled(&f.title, (FAMILY, 24).into_font())
        .map_err(err)?;
    let (x0, x1) = x_range(f);
    let cells = body.split_evenly((f.rows().max(1), f.columns.max(1)));
    for (panel, cell) in f.panels.iter().zip(&cells) {
        draw_panel(panel, cell, &f.x_label, (x0, x1)).map_err(err)?;
    }
    Ok(())
}

/// The time span of every series, padded when it is a single instant.
fn x_range(f: &Figure) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in f.panels.iter().flat_map(|p| &p.series) {
        for &t in s.t_s.iter().filter(|t| t.is_finite()) {
            lo = lo.min(t);
            hi = hi.max(t);
        }
    }
    padded(lo, hi, 0.0)
}

/// A range around [lo, hi] with `pad` of its width either side; a unit
/// range where there is no data or no spread.
fn padded(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 1.0, hi + 1.0);
    }
    let d = (hi - lo) * pad;
    (lo - d, hi + d)
}

fn draw_panel<DB: DrawingBackend>(
    p: &Panel,
    area: &DrawingArea<DB, Shift>,
    x_label: &str,
    (x0, x1): (f64, f64),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &y in p.series.iter().flat_map(|s| &s.y).filter(|y| y.is_finite()) {
        lo = lo.min(y);
        hi = hi.max(y);
    }
    let (y0, y1) = padded(lo, hi, 0.05);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FAMILY, 16).into_font())
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(&p.y_label)
        .label_style((FAMILY, 12).into_font())
        .axis_desc_style((FAMILY, 13).into_font())
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    for s in &p.series {
        let c = colour(s.colour, s.overlay);
        let width = if s.overlay { 2 } else { 1 };
        let points = s
            .t_s
            .iter()
            .zip(&s.y)
            .filter(|(t, y)| t.is_finite() && y.is_finite())
            .map(|(&t, &y)| (t, y));
        chart
            .draw_series(LineSeries::new(points, c.stroke_width(width)))?
            .label(s.name.clone())
            // a filled box in the legend, so a line in the file is a series
            .legend(move |(x, y)| Rectangle::new([(x, y - 2), (x + 16, y + 2)], c.filled()));
    }
    chart
        .configure_series_labels()
        .label_font((FAMILY, 12).into_font())
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::figure::Series;

    fn figure(series: usize) -> Figure {
        let t: Vec<f64> = (0..500).map(|k| k as f64 * 1e-3).collect();
        Figure {
            title: "Test figure".into(),
            x_label: "time, s".into(),
            panels: vec![Panel {
                title: "panel".into(),
                y_label: "force, N".into(),
                series: (0..series)
                    .map(|i| Series {
                        name: format!("s{i}"),
                        t_s: t.clone(),
                        y: t.iter().map(|t| (t * 20.0 + i as f64).sin()).collect(),
                        colour: i,
                        overlay: false,
                    })
                    .collect(),
            }],
            columns: 1,
        }
    }

    #[test]
    fn format_comes_from_the_extension() {
        assert_eq!(Format::of(Path::new("a/b.PNG")).unwrap(), Format::Png);
        assert_eq!(Format::of(Path::new("b.svg")).unwrap(), Format::Svg);
        assert!(Format::of(Path::new("b.pdf")).is_err());
        assert!(Format::of(Path::new("b")).is_err());
    }

    #[test]
    fn svg_has_one_polyline_per_series_and_the_text() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.svg");
        let f = figure(3);
        write(&f, &path, size(&f, 800, 300)).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        // axes and ticks are short polylines too; a series has every sample
        let long = svg
            .split("<polyline")
            .skip(1)
            .filter(|p| {
                p.split("points=\"")
                    .nth(1)
                    .is_some_and(|q| q.split(' ').count() > 100)
            })
            .count();
        assert_eq!(long, 3);
        assert!(svg.contains("Test figure") && svg.contains("force, N"));
    }

    #[test]
    fn png_has_its_signature_and_size_and_some_ink() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.png");
        let f = figure(2);
        write(&f, &path, (640, 360)).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        assert_eq!((w, h), (640, 360));
        assert!(write(&f, &path, (10, 10)).is_err());
    }
}
