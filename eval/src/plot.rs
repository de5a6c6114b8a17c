//! Learning-curve figures as in the paper's Figure 3: one line per method (mean over seeds), a
//! shaded ±1 std band, x = training iteration, y = zero-shot normalised score; written as PNG
//! and SVG.
//!
//! Text is rendered with plotters' `ab_glyph` backend and DejaVu Sans embedded by the `dejavu`
//! crate, so no system font or fontconfig is needed. The PNG is encoded in memory with `png` and
//! both files are written atomically.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use crate::io::write_atomic;
use crate::{EvalError, MeanCurve};

/// Line colours in curve order (the Tableau 10 palette, matplotlib's default cycle).
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// The font family name the embedded font is registered under.
pub(crate) const FONT: &str = "sans-serif";

/// Registers DejaVu Sans with plotters once per process; false if the font did not parse.
pub(crate) fn font_ready() -> bool {
    static READY: OnceLock<bool> = OnceLock::new();
    *READY.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    })
}

/// One line of a figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LabelledCurve {
    /// Legend text, e.g. "Task-Learned-DT".
    pub label: String,
    /// The seed-averaged curve.
    pub curve: MeanCurve,
}

/// Where a figure was written.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlotFiles {
    /// The bitmap.
    pub png: PathBuf,
    /// The vector version.
    pub svg: PathBuf,
}

/// A learning-curve figure, built then written.
#[derive(Debug, Clone, PartialEq)]
#[must_use = "Builder functions return the updated builder"]
pub struct LearningCurvePlot {
    /// Caption, e.g. "Maze2D (unseen tasks)".
    pub title: String,
    /// Lines in legend order.
    pub curves: Vec<LabelledCurve>,
    /// Pixel size (width, height). Default 800 × 500.
    pub size: (u32, u32),
    /// Y-axis label. Default "normalized score".
    pub y_label: String,
}

impl LearningCurvePlot {
    /// An empty figure with this caption.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            curves: Vec::new(),
            size: (800, 500),
            y_label: "normalized score".into(),
        }
    }

    /// Adds a line.
    pub fn curve(mut self, label: impl Into<String>, curve: MeanCurve) -> Self {
        self.curves.push(LabelledCurve {
            label: label.into(),
            curve,
        });
        self
    }

    /// Sets the pixel size.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = (width, height);
        self
    }

    /// Sets the y-axis label.
    pub fn y_label(mut self, label: impl Into<String>) -> Self {
        self.y_label = label.into();
        self
    }

    /// Axis ranges covering every line and band, with 5 % headroom; y always includes 0.
    fn ranges(&self) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
        let points = self.curves.iter().flat_map(|c| {
            let k = &c.curve;
            (0..k.iters.len()).map(move |i| (k.iters[i] as f64, k.mean[i], k.std[i]))
        });
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, 0.0f64, 0.0f64);
        for (x, m, s) in points {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(f64::from(m - s));
            y1 = y1.max(f64::from(m + s));
        }
        if x0 > x1 {
            (x0, x1) = (0.0, 1.0);
        }
        if x1 - x0 < 1.0 {
            x1 = x0 + 1.0;
        }
        let pad = 0.05 * (y1 - y0).max(1.0);
        (x0..x1, (y0 - pad)..(y1 + pad))
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        root.fill(&WHITE)?;
        let (xr, yr) = self.ranges();
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT, 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(xr, yr)?;
        chart
            .configure_mesh()
            .x_desc("training iteration")
            .y_desc(&self.y_label)
            .label_style((FONT, 14))
            .light_line_style(RGBColor(235, 235, 235))
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| format!("{y:.0}"))
            .draw()?;
        for (k, line) in self.curves.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let c = &line.curve;
            let at =
                |i: usize, sign: f32| (c.iters[i] as f64, f64::from(c.mean[i] + sign * c.std[i]));
            let band: Vec<(f64, f64)> = (0..c.iters.len())
                .map(|i| at(i, 1.0))
                .chain((0..c.iters.len()).rev().map(|i| at(i, -1.0)))
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(
                band,
                colour.mix(0.2).filled(),
            )))?;
            chart
                .draw_series(LineSeries::new(
                    (0..c.iters.len()).map(|i| at(i, 0.0)),
                    colour.stroke_width(2),
                ))?
                .label(&line.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        root.present()
    }

    /// Writes `<stem>.png` and `<stem>.svg`.
    pub fn write(&self, stem: &Path) -> Result<PlotFiles, EvalError> {
        let files = PlotFiles {
            png: stem.with_extension("png"),
            svg: stem.with_extension("svg"),
        };
        let fail = |path: &Path, message: String| EvalError::Plot {
            path: path.to_path_buf(),
            message,
        };
        if !font_ready() {
            return Err(fail(
                &files.png,
                "the embedded DejaVu Sans did not load".into(),
            ));
        }
        let (w, h) = self.size;
        let mut rgb = vec![0u8; w as usize * h as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            self.draw(&root)
                .map_err(|e| fail(&files.png, e.to_string()))?;
        }
        let mut png_bytes = Vec::new();
        let mut encoder = png::Encoder::new(&mut png_bytes, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder
            .write_header()
            .and_then(|mut writer| {
                writer.write_image_data(&rgb)?;
                writer.finish()
            })
            .map_err(|e| fail(&files.png, e.to_string()))?;
        write_atomic(&files.png, &png_bytes)?;

        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
            self.draw(&root)
                .map_err(|e| fail(&files.svg, e.to_string()))?;
        }
        write_atomic(&files.svg, svg.as_bytes())?;
        Ok(files)
    }
}
