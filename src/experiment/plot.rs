//! What the experiments' figures share: every figure is drawn twice, as SVG
//! (for the book) and as PNG (for anything else), by [`figure!`], with the
//! same colours and legend style.
//!
//! The PNG text is drawn with DejaVu Sans, compiled in
//! (`assets/fonts/`), so that no system font is needed; the SVG text names
//! the family `sans-serif` and measures its layout with the same font.

use std::error::Error;
use std::ops::Range;
use std::path::PathBuf;
use std::sync::Once;

use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;

use super::ExperimentError;
use crate::sim::Playback;

/// DejaVu Sans 2.37 (Bitstream Vera licence, `assets/fonts/LICENSE-DejaVu.txt`).
static SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the bundled font as `sans-serif` (once per process). Any
/// plotters drawing needs it, SVG included (text is measured with it):
/// call it before drawing a figure of your own.
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font: a failure here is a build defect.
        plotters::style::register_font("sans-serif", FontStyle::Normal, SANS)
            .unwrap_or_else(|_| panic!("the bundled DejaVu Sans does not parse"));
    });
}

/// The result of drawing one figure.
pub(super) type Drawn = Result<(), Box<dyn Error>>;

/// Draws a figure as `DIR/STEM.svg` and `DIR/STEM.png` (`size` pixels) and
/// records both in `files`:
/// `figure!(dir, "stem", (w, h), files, |root| draw(&root, …))`, where the
/// body fills the drawing area `root` (any backend) and returns [`Drawn`].
macro_rules! figure {
    ($dir:expr, $stem:expr, $size:expr, $files:expr, |$root:ident| $body:expr) => {{
        $crate::experiment::plot::register_font();
        let svg = $dir.join(format!("{}.svg", $stem));
        let drawn: $crate::experiment::plot::Drawn = (|| {
            let $root = plotters::prelude::SVGBackend::new(&svg, $size).into_drawing_area();
            $body?;
            $root.present()?;
            Ok(())
        })();
        $crate::experiment::plot::written(svg, drawn, $files)?;
        let png = $dir.join(format!("{}.png", $stem));
        let drawn: $crate::experiment::plot::Drawn = (|| {
            let $root = plotters::prelude::BitMapBackend::new(&png, $size).into_drawing_area();
            $body?;
            $root.present()?;
            Ok(())
        })();
        $crate::experiment::plot::written(png, drawn, $files)?;
    }};
}
pub(super) use figure;

/// Records `path` in `files` if it was drawn, else the write error.
pub(super) fn written(path: PathBuf, drawn: Drawn, files: &mut Vec<PathBuf>) -> Result<(), ExperimentError> {
    drawn.map_err(|e| ExperimentError::Write {
        path: path.clone(),
        message: e.to_string(),
    })?;
    files.push(path);
    Ok(())
}

/// The runs' colours, in order (DDP first, in black).
pub(super) const COLOURS: [RGBColor; 9] = [
    BLACK,
    BLUE,
    RED,
    GREEN,
    MAGENTA,
    CYAN,
    RGBColor(200, 120, 0),
    RGBColor(120, 0, 200),
    RGBColor(0, 120, 120),
];

/// The colour of run `i`.
pub(super) fn colour(i: usize) -> RGBColor {
    COLOURS[i % COLOURS.len()]
}

/// A legend key: a short line in `colour`.
pub(super) fn key(colour: RGBColor) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], colour)
}

/// Draws the legend of the labelled series of `chart` at `position`, in the
/// experiments' style (translucent white box, black border, 11 px text).
pub(super) fn legend<'a, DB, CT>(chart: &mut ChartContext<'a, DB, CT>, position: SeriesLabelPosition) -> Drawn
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 11))
        .draw()?;
    Ok(())
}

/// `(t, v_k)` with `t` the start of knot `k` (`knot_times` are the knots'
/// end times): a value that holds over each knot, such as a gain.
pub(super) fn at_knot_starts(knot_times: &[f64], values: impl Iterator<Item = f64>) -> Vec<(f64, f64)> {
    values
        .enumerate()
        .map(|(k, v)| (if k == 0 { 0.0 } else { knot_times[k - 1] }, v))
        .collect()
}

/// `(end of knot k, |e_k[part]|)` over the knots played: the norm of a
/// part of the tracking error `x ⊖ x̄` (`0..nv`: `δq`, `nv..2nv`: `δv`).
pub(super) fn error_norms(log: &Playback, knot_times: &[f64], part: Range<usize>) -> Vec<(f64, f64)> {
    (0..log.knots_played())
        .map(|k| {
            let e = &log.error(k)[part.clone()];
            (knot_times[k], e.iter().map(|x| x * x).sum::<f64>().sqrt())
        })
        .collect()
}

/// One panel of lines against time: run `i`'s series in [`colour`]`(i)`.
pub(super) struct Lines<'a> {
    pub caption: &'a str,
    pub caption_size: u32,
    /// The x range (s).
    pub x: (f64, f64),
    /// The y label (the x label is `t (s)`).
    pub y_desc: &'a str,
    /// `(name, points)` per run.
    pub series: &'a [(String, Vec<(f64, f64)>)],
    /// An interval of time shaded behind the lines (a gap, a flight).
    pub shade: Option<(f64, f64)>,
    /// A dashed horizontal level `(from t, at y, label)` (a plate's top).
    pub level: Option<(f64, f64, &'a str)>,
    /// Where the legend goes; `None`: no legend.
    pub legend: Option<SeriesLabelPosition>,
}

impl<'a> Lines<'a> {
    /// A panel with a caption of 15 px, no shading, level or legend.
    pub fn new(caption: &'a str, x: (f64, f64), series: &'a [(String, Vec<(f64, f64)>)]) -> Self {
        Self {
            caption,
            caption_size: 15,
            x,
            y_desc: "",
            series,
            shade: None,
            level: None,
            legend: None,
        }
    }

    /// Draws the panel on `area`. The y range is `0` (or the lowest point,
    /// if negative) to 5 % above the highest finite point or level.
    pub fn draw<DB: DrawingBackend>(self, area: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let finite = || {
            self.series
                .iter()
                .flat_map(|s| s.1.iter().map(|p| p.1))
                .filter(|v| v.is_finite())
        };
        let level = self.level.map_or(f64::NEG_INFINITY, |l| l.1);
        let hi = finite().fold(level.max(1e-12), f64::max);
        let lo = finite().fold(0.0, f64::min);
        let top = hi + 0.05 * (hi - lo);
        let mut chart = ChartBuilder::on(area)
            .caption(self.caption, ("sans-serif", self.caption_size))
            .margin(8)
            .x_label_area_size(34)
            .y_label_area_size(60)
            .build_cartesian_2d(self.x.0..self.x.1, lo..top)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc(self.y_desc)
            .light_line_style(WHITE)
            .draw()?;
        if let Some((a, b)) = self.shade {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(a, lo), (b, top)],
                RGBColor(255, 200, 120).mix(0.35).filled(),
            )))?;
        }
        if let Some((from, y, label)) = self.level {
            let c = RGBColor(200, 120, 0);
            chart
                .draw_series(DashedLineSeries::new(
                    [(from, y), (self.x.1, y)],
                    6,
                    4,
                    c.stroke_width(1),
                ))?
                .label(label)
                .legend(key(c));
        }
        for (i, (name, points)) in self.series.iter().enumerate() {
            let s = chart.draw_series(LineSeries::new(points.iter().copied(), colour(i)))?;
            if self.legend.is_some() {
                s.label(name.clone()).legend(key(colour(i)));
            }
        }
        if let Some(position) = self.legend {
            legend(&mut chart, position)?;
        }
        Ok(())
    }
}
