//! Charts for experiment reports, such as the paper's Figure 5 (right): the mean time of each
//! expansion policy with its spread.

use crate::colour::{Colour, palette};
use crate::error::VizError;
use crate::font;
use image::RgbImage;
use plotters::prelude::*;

/// One bar: a value with a symmetric error (e.g. mean ± standard deviation or a confidence
/// half-width).
#[derive(Clone, Debug, PartialEq)]
pub struct Bar {
    pub label: String,
    pub value: f64,
    /// Half-length of the error bar, ≥ 0.
    pub error: f64,
    /// The bar's colour; `None` takes the next colour of the series palette.
    pub colour: Option<Colour>,
}

impl Bar {
    pub fn new(label: impl Into<String>, value: f64, error: f64) -> Bar {
        Bar {
            label: label.into(),
            value,
            error,
            colour: None,
        }
    }
}

/// A bar chart with error bars, `size` pixels (width, height), white background.
pub fn bar_chart_with_errors(
    title: &str,
    y_label: &str,
    bars: &[Bar],
    size: (u32, u32),
) -> Result<RgbImage, VizError> {
    let bad = |reason: String| VizError::BadChart {
        chart: title.to_string(),
        reason,
    };
    if bars.is_empty() {
        return Err(bad("there are no bars to draw".into()));
    }
    for b in bars {
        if !(b.value.is_finite() && b.error.is_finite() && b.error >= 0.0) {
            return Err(bad(format!(
                "bar {:?} has value {} and error {}: both must be finite, the error ≥ 0",
                b.label, b.value, b.error
            )));
        }
    }
    let (w, h) = (size.0.clamp(200, 8000), size.1.clamp(150, 8000));
    let hi = bars
        .iter()
        .map(|b| b.value + b.error)
        .fold(0.0f64, f64::max);
    let lo = bars
        .iter()
        .map(|b| b.value - b.error)
        .fold(0.0f64, f64::min);
    let span = (hi - lo).max(1e-9);
    let (y0, y1) = (
        if lo < 0.0 { lo - 0.1 * span } else { 0.0 },
        hi + 0.12 * span,
    );

    font::ensure_registered();
    let mut img = RgbImage::from_pixel(w, h, image::Rgb([255, 255, 255]));
    {
        let text = (h / 28).clamp(12, 40);
        let root = BitMapBackend::with_buffer(&mut img, (w, h)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| VizError::draw("a bar chart", e);
        let n = bars.len();
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (font::FAMILY, text as f64 * 1.3))
            .margin(text)
            .x_label_area_size(text * 2)
            .y_label_area_size(text * 4)
            .build_cartesian_2d((0..n).into_segmented(), y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .y_desc(y_label)
            .label_style((font::FAMILY, text as f64))
            .axis_desc_style((font::FAMILY, text as f64))
            .x_labels(n)
            .x_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => {
                    bars.get(*i).map(|b| b.label.clone()).unwrap_or_default()
                }
                SegmentValue::Last => String::new(),
            })
            .draw()
            .map_err(err)?;
        for (i, b) in bars.iter().enumerate() {
            let c = b
                .colour
                .unwrap_or(palette::SERIES[i % palette::SERIES.len()])
                .plotters();
            let mut rect = Rectangle::new(
                [
                    (SegmentValue::Exact(i), 0.0),
                    (SegmentValue::Exact(i + 1), b.value),
                ],
                c.filled(),
            );
            rect.set_margin(0, 0, w / (n as u32 * 8).max(1), w / (n as u32 * 8).max(1));
            chart.draw_series(std::iter::once(rect)).map_err(err)?;
            chart
                .draw_series(std::iter::once(ErrorBar::new_vertical(
                    SegmentValue::CenterOf(i),
                    b.value - b.error,
                    b.value,
                    b.value + b.error,
                    BLACK.stroke_width(2),
                    (w / (n as u32 * 6)).clamp(6, 60),
                )))
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(img)
}

/// A reliability plot of prediction intervals: for each series (e.g. "per ApproachPoint",
/// "per task"), the empirical coverage against the nominal level, both in [0, 1], with the
/// diagonal a perfectly calibrated model would lie on. Points `(nominal, empirical)`.
pub fn reliability_chart(
    title: &str,
    series: &[(String, Vec<(f64, f64)>)],
    size: (u32, u32),
) -> Result<RgbImage, VizError> {
    let bad = |reason: String| VizError::BadChart {
        chart: title.to_string(),
        reason,
    };
    if series.iter().all(|(_, p)| p.is_empty()) {
        return Err(bad("there are no calibrated levels to draw".into()));
    }
    if let Some((name, _)) = series.iter().find(|(_, p)| {
        p.iter()
            .any(|&(x, y)| !((0.0..=1.0).contains(&x) && (0.0..=1.0).contains(&y)))
    }) {
        return Err(bad(format!(
            "series {name:?} has a coverage outside [0, 1]"
        )));
    }
    let (w, h) = (size.0.clamp(200, 8000), size.1.clamp(150, 8000));
    font::ensure_registered();
    let mut img = RgbImage::from_pixel(w, h, image::Rgb([255, 255, 255]));
    {
        let text = (h / 28).clamp(12, 40);
        let root = BitMapBackend::with_buffer(&mut img, (w, h)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| VizError::draw("a reliability plot", e);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (font::FAMILY, text as f64 * 1.3))
            .margin(text)
            .x_label_area_size(text * 3)
            .y_label_area_size(text * 4)
            .build_cartesian_2d(0.4f64..1.0, 0.0f64..1.0)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("nominal coverage of the interval")
            .y_desc("empirical coverage (held out)")
            .label_style((font::FAMILY, text as f64))
            .axis_desc_style((font::FAMILY, text as f64))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                [(0.4, 0.4), (1.0, 1.0)],
                RGBColor(150, 150, 150).stroke_width(1),
            ))
            .map_err(err)?
            .label("perfect calibration")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], RGBColor(150, 150, 150)));
        for (i, (name, points)) in series.iter().enumerate() {
            let c = palette::SERIES[i % palette::SERIES.len()].plotters();
            chart
                .draw_series(LineSeries::new(points.iter().copied(), c.stroke_width(2)))
                .map_err(err)?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
            chart
                .draw_series(
                    points
                        .iter()
                        .map(|&p| Circle::new(p, (text / 3).max(3), c.filled())),
                )
                .map_err(err)?;
        }
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight, text).map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(img)
}

/// The legend of the line charts: framed on white, in the charts' font of `text` pixels.
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    text: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((font::FAMILY, text as f64))
        .draw()
}

/// One point of a learning curve: at `x` (> 0, drawn on a log scale) the value `y` with its
/// interval `[lo, hi]`; `significant` points are drawn filled, the others hollow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvePoint {
    pub x: f64,
    pub y: f64,
    pub lo: f64,
    pub hi: f64,
    pub significant: bool,
}

/// A learning curve: for each series (e.g. "offline (RANDOM)", "online"), a value against a
/// count on a log scale (e.g. PROJ's gain over DEFAULT against the examples learned from), each
/// point with its interval, and a line at y = 0.
pub fn learning_curve_chart(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[(String, Vec<CurvePoint>)],
    size: (u32, u32),
) -> Result<RgbImage, VizError> {
    let bad = |reason: String| VizError::BadChart {
        chart: title.to_string(),
        reason,
    };
    let points: Vec<&CurvePoint> = series.iter().flat_map(|(_, p)| p).collect();
    if points.is_empty() {
        return Err(bad("there are no points to draw".into()));
    }
    if let Some(p) = points.iter().find(|p| {
        !(p.x > 0.0 && p.x.is_finite() && [p.y, p.lo, p.hi].iter().all(|v| v.is_finite()))
    }) {
        return Err(bad(format!(
            "a point at x = {} has a non-positive x or a non-finite value",
            p.x
        )));
    }
    let lx = |x: f64| x.log10();
    let (x0, x1) = points.iter().fold((f64::MAX, f64::MIN), |(a, b), p| {
        (a.min(lx(p.x)), b.max(lx(p.x)))
    });
    let (y0, y1) = points
        .iter()
        .fold((0.0f64, 0.0f64), |(a, b), p| (a.min(p.lo), b.max(p.hi)));
    let pad_x = ((x1 - x0) * 0.08).max(0.1);
    let pad_y = ((y1 - y0) * 0.1).max(1.0);
    let (w, h) = (size.0.clamp(200, 8000), size.1.clamp(150, 8000));
    font::ensure_registered();
    let mut img = RgbImage::from_pixel(w, h, image::Rgb([255, 255, 255]));
    {
        let text = (h / 28).clamp(12, 40);
        let root = BitMapBackend::with_buffer(&mut img, (w, h)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| VizError::draw("a learning curve", e);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (font::FAMILY, text as f64 * 1.3))
            .margin(text)
            .x_label_area_size(text * 3)
            .y_label_area_size(text * 4)
            .build_cartesian_2d(x0 - pad_x..x1 + pad_x, y0 - pad_y..y1 + pad_y)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .x_label_formatter(&|v| {
                // Two significant digits: 10^2.2 reads 160, not 158.
                let x = 10f64.powf(*v);
                let unit = 10f64.powf((x.log10().floor() - 1.0).max(0.0));
                format!("{:.0}", (x / unit).round() * unit)
            })
            .label_style((font::FAMILY, text as f64))
            .axis_desc_style((font::FAMILY, text as f64))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                [(x0 - pad_x, 0.0), (x1 + pad_x, 0.0)],
                RGBColor(150, 150, 150).stroke_width(1),
            ))
            .map_err(err)?;
        let r = (text / 3).max(3);
        for (i, (name, points)) in series.iter().enumerate() {
            let c = palette::SERIES[i % palette::SERIES.len()].plotters();
            chart
                .draw_series(LineSeries::new(
                    points.iter().map(|p| (lx(p.x), p.y)),
                    c.stroke_width(2),
                ))
                .map_err(err)?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
            chart
                .draw_series(points.iter().map(|p| {
                    PathElement::new([(lx(p.x), p.lo), (lx(p.x), p.hi)], c.stroke_width(1))
                }))
                .map_err(err)?;
            chart
                .draw_series(points.iter().map(|p| {
                    let style = if p.significant {
                        c.filled()
                    } else {
                        c.stroke_width(2)
                    };
                    Circle::new((lx(p.x), p.y), r, style)
                }))
                .map_err(err)?;
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, text).map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(img)
}
