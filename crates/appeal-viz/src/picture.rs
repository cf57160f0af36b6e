//! A picture of a map that later commands draw on in world coordinates.
//!
//! Every picture appeal makes — the segmentation, a robot's trajectory, projected alternatives,
//! goal points — is a map layer with marks on top, placed in metres in the map frame. `MapPicture`
//! owns the pixels and the world→pixel transform, so callers never think in pixels:
//!
//! - the transform inverts the grid origin (yaw included) and flips rows, so the picture looks
//!   like the map_server image;
//! - small maps are enlarged by an integer factor (crisp cells) until the long side reaches
//!   [`Scale::min_long_side_px`]; large maps stay at one cell per pixel, and beyond
//!   [`Scale::max_long_side_px`] are shrunk (box-filtered);
//! - marks are drawn with plotters into the picture's own buffer (no second image codec), and
//!   text uses the font shipped with the crate ([`crate::font`]).

use crate::colour::Colour;
use crate::error::VizError;
use crate::font;
use appeal_core::{Pose2, Vec2};
use appeal_map::GridGeometry;
use image::RgbImage;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// How a layer is scaled into a picture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scale {
    /// Maps whose long side has fewer cells are enlarged by an integer factor up to this many
    /// pixels. Default 800.
    pub min_long_side_px: u32,
    /// Maps whose long side has more cells are shrunk to this many pixels. Default 4000.
    pub max_long_side_px: u32,
}

impl Default for Scale {
    fn default() -> Self {
        Scale {
            min_long_side_px: 800,
            max_long_side_px: 4000,
        }
    }
}

impl Scale {
    /// Exactly one pixel per cell (still capped by `max_long_side_px`).
    pub const ONE_TO_ONE: Scale = Scale {
        min_long_side_px: 0,
        max_long_side_px: 16_384,
    };
}

/// A line style: colour and width in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stroke {
    pub colour: Colour,
    pub width_px: u32,
}

impl Stroke {
    pub fn new(colour: Colour, width_px: u32) -> Stroke {
        Stroke { colour, width_px }
    }

    fn style(&self) -> ShapeStyle {
        ShapeStyle::from(&self.colour.plotters()).stroke_width(self.width_px.max(1))
    }
}

/// A text style: size in pixels, colour, and an optional box behind the text.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextStyle {
    pub size_px: u32,
    pub colour: Colour,
    pub background: Option<Colour>,
}

/// One line of a legend: a swatch and its label.
#[derive(Clone, Debug, PartialEq)]
pub struct LegendEntry {
    pub label: String,
    pub colour: Colour,
    pub mark: LegendMark,
}

/// The swatch shape of a legend entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LegendMark {
    /// A filled square (areas, classes).
    Patch,
    /// A short thick line (paths).
    Line,
    /// A filled disc (points).
    Dot,
}

impl LegendEntry {
    pub fn patch(label: impl Into<String>, colour: Colour) -> LegendEntry {
        LegendEntry {
            label: label.into(),
            colour,
            mark: LegendMark::Patch,
        }
    }
    pub fn line(label: impl Into<String>, colour: Colour) -> LegendEntry {
        LegendEntry {
            label: label.into(),
            colour,
            mark: LegendMark::Line,
        }
    }
    pub fn dot(label: impl Into<String>, colour: Colour) -> LegendEntry {
        LegendEntry {
            label: label.into(),
            colour,
            mark: LegendMark::Dot,
        }
    }
}

/// Where a legend box goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Corner {
    TopLeft,
    TopRight,
    BottomLeft,
    BottomRight,
}

/// A map layer, scaled, with marks drawn on it in world coordinates.
#[derive(Clone, Debug)]
pub struct MapPicture {
    img: RgbImage,
    geometry: GridGeometry,
    /// Pixels per cell, horizontally and vertically.
    sx: f64,
    sy: f64,
    /// Height of the title band above the map, pixels (0 until [`MapPicture::title`]).
    header: u32,
}

impl MapPicture {
    /// A picture of a layer made for `geometry` (one pixel per cell, row 0 at the top, as the
    /// functions of [`crate::layers`] make them), scaled by `scale`.
    pub fn new(layer: &RgbImage, geometry: &GridGeometry, scale: &Scale) -> Result<Self, VizError> {
        let (w, h) = (geometry.width, geometry.height);
        if w == 0 || h == 0 {
            return Err(VizError::EmptyMap {
                width: w,
                height: h,
            });
        }
        if layer.width() as usize != w || layer.height() as usize != h {
            return Err(VizError::LayerSize {
                got_width: layer.width(),
                got_height: layer.height(),
                width: w,
                height: h,
            });
        }
        let long = w.max(h) as u64;
        let img = if long < scale.min_long_side_px as u64 {
            let f = (scale.min_long_side_px as u64).div_ceil(long);
            let (pw, ph) = (w as u64 * f, h as u64 * f);
            let limit = scale.max_long_side_px.max(1);
            let f = if pw.max(ph) > limit as u64 {
                (limit as u64 / long).max(1)
            } else {
                f
            };
            image::imageops::resize(
                layer,
                (w as u64 * f) as u32,
                (h as u64 * f) as u32,
                image::imageops::FilterType::Nearest,
            )
        } else if long > scale.max_long_side_px.max(1) as u64 {
            let f = scale.max_long_side_px.max(1) as f64 / long as f64;
            let pw = ((w as f64 * f).round() as u32).max(1);
            let ph = ((h as f64 * f).round() as u32).max(1);
            image::imageops::resize(layer, pw, ph, image::imageops::FilterType::Triangle)
        } else {
            layer.clone()
        };
        let sx = img.width() as f64 / w as f64;
        let sy = img.height() as f64 / h as f64;
        Ok(MapPicture {
            img,
            geometry: *geometry,
            sx,
            sy,
            header: 0,
        })
    }

    /// The occupancy layer of a grid, scaled by the default [`Scale`].
    pub fn occupancy(grid: &appeal_map::OccupancyGrid) -> Result<Self, VizError> {
        Self::new(
            &crate::layers::occupancy_layer(grid),
            grid.geometry(),
            &Scale::default(),
        )
    }

    /// The segmentation layer (Figure 3) with its legend, scaled by the default [`Scale`].
    pub fn segmentation(
        grid: &appeal_map::OccupancyGrid,
        seg: &appeal_map::Segmentation,
    ) -> Result<Self, VizError> {
        let mut p = Self::new(
            &crate::layers::segmentation_layer(grid, seg),
            grid.geometry(),
            &Scale::default(),
        )?;
        p.legend_in_emptiest_corner(
            &segmentation_legend(seg),
            &[
                crate::colour::palette::SEG_UNKNOWN,
                crate::colour::palette::WALL,
            ],
        )?;
        Ok(p)
    }

    pub fn width(&self) -> u32 {
        self.img.width()
    }

    pub fn height(&self) -> u32 {
        self.img.height()
    }

    /// Height of the title band above the map, pixels (0 without a title).
    pub fn header_px(&self) -> u32 {
        self.header
    }

    pub fn image(&self) -> &RgbImage {
        &self.img
    }

    pub fn into_image(self) -> RgbImage {
        self.img
    }

    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Pixels per metre (the mean of both directions; they differ only after rounding).
    pub fn pixels_per_metre(&self) -> f64 {
        0.5 * (self.sx + self.sy) / self.geometry.resolution
    }

    /// The pixel position (x right, y down; may lie outside the picture) of a world point.
    pub fn to_pixel(&self, world: Vec2) -> (f64, f64) {
        let g = self.geometry.world_to_grid(world);
        let cx = g.x / self.geometry.resolution;
        let cy = g.y / self.geometry.resolution;
        (
            cx * self.sx,
            (self.geometry.height as f64 - cy) * self.sy + self.header as f64,
        )
    }

    /// The world point at a pixel position.
    pub fn to_world(&self, px: f64, py: f64) -> Vec2 {
        let cx = px / self.sx;
        let cy = self.geometry.height as f64 - (py - self.header as f64) / self.sy;
        self.geometry.grid_to_world(Vec2::new(
            cx * self.geometry.resolution,
            cy * self.geometry.resolution,
        ))
    }

    fn px(&self, world: Vec2) -> (i32, i32) {
        let (x, y) = self.to_pixel(world);
        (clamp_i32(x), clamp_i32(y))
    }

    /// A text size that reads well at this picture's size.
    pub fn default_text_px(&self) -> u32 {
        (self.img.width().max(self.img.height()) / 60).clamp(14, 48)
    }

    /// A text style of the default size.
    pub fn text_style(&self, colour: Colour) -> TextStyle {
        TextStyle {
            size_px: self.default_text_px(),
            colour,
            background: None,
        }
    }

    fn with_area<T>(
        &mut self,
        what: &'static str,
        draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<T, String>,
    ) -> Result<T, VizError> {
        font::ensure_registered();
        let (w, h) = self.img.dimensions();
        let backend = BitMapBackend::with_buffer(&mut self.img, (w, h));
        let area = backend.into_drawing_area();
        let out = draw(&area).map_err(|m| VizError::draw(what, m))?;
        area.present().map_err(|e| VizError::draw(what, e))?;
        Ok(out)
    }

    /// A polyline through world points.
    pub fn polyline(&mut self, points: &[Vec2], stroke: Stroke) -> Result<(), VizError> {
        if points.len() < 2 {
            return Ok(());
        }
        let pts: Vec<(i32, i32)> = points.iter().map(|&p| self.px(p)).collect();
        self.with_area("a polyline", |a| {
            a.draw(&PathElement::new(pts, stroke.style()))
                .map_err(|e| e.to_string())
        })
    }

    /// A filled disc of `radius_m` metres (at least 2 pixels, so it stays visible).
    pub fn disc(&mut self, centre: Vec2, radius_m: f64, colour: Colour) -> Result<(), VizError> {
        let c = self.px(centre);
        let r = self.radius_px(radius_m, 2);
        self.with_area("a disc", |a| {
            a.draw(&Circle::new(c, r, colour.plotters().filled()))
                .map_err(|e| e.to_string())
        })
    }

    /// A circle outline of `radius_m` metres.
    pub fn circle(&mut self, centre: Vec2, radius_m: f64, stroke: Stroke) -> Result<(), VizError> {
        let c = self.px(centre);
        let r = self.radius_px(radius_m, 1);
        self.with_area("a circle", |a| {
            a.draw(&Circle::new(c, r, stroke.style()))
                .map_err(|e| e.to_string())
        })
    }

    fn radius_px(&self, radius_m: f64, min: u32) -> u32 {
        let r = radius_m.max(0.0) * self.pixels_per_metre();
        if r.is_finite() {
            (r.round() as u32).clamp(min, 1 << 16)
        } else {
            min
        }
    }

    /// An arrow from `from` to `to` (world points) with a filled head.
    pub fn arrow(&mut self, from: Vec2, to: Vec2, stroke: Stroke) -> Result<(), VizError> {
        let (x0, y0) = self.to_pixel(from);
        let (x1, y1) = self.to_pixel(to);
        let (dx, dy) = (x1 - x0, y1 - y0);
        let len = dx.hypot(dy);
        if !(len.is_finite() && len > 0.0) {
            return Ok(());
        }
        let head = (4.0 * stroke.width_px.max(1) as f64 + 4.0).min(0.6 * len);
        let (ux, uy) = (dx / len, dy / len);
        let base = (x1 - ux * head, y1 - uy * head);
        let half = 0.5 * head;
        let left = (base.0 - uy * half, base.1 + ux * half);
        let right = (base.0 + uy * half, base.1 - ux * half);
        let shaft = vec![
            (clamp_i32(x0), clamp_i32(y0)),
            (clamp_i32(base.0), clamp_i32(base.1)),
        ];
        let tri = vec![
            (clamp_i32(x1), clamp_i32(y1)),
            (clamp_i32(left.0), clamp_i32(left.1)),
            (clamp_i32(right.0), clamp_i32(right.1)),
        ];
        self.with_area("an arrow", |a| {
            a.draw(&PathElement::new(shaft, stroke.style()))
                .map_err(|e| e.to_string())?;
            a.draw(&Polygon::new(tri, stroke.colour.plotters().filled()))
                .map_err(|e| e.to_string())
        })
    }

    /// A robot pose: a disc at the position and an arrow `length_m` long along the heading.
    pub fn pose(&mut self, pose: Pose2, length_m: f64, colour: Colour) -> Result<(), VizError> {
        let p = pose.position();
        self.disc(p, 0.15 * length_m, colour)?;
        let width = (self.default_text_px() / 8).max(2);
        self.arrow(p, p + pose.heading() * length_m, Stroke::new(colour, width))
    }

    /// Text whose top-left corner is at the world point `at`, shifted by `offset_px` pixels.
    pub fn label(
        &mut self,
        at: Vec2,
        text: &str,
        style: &TextStyle,
        offset_px: (i32, i32),
    ) -> Result<(), VizError> {
        let (x, y) = self.px(at);
        self.text_px(
            (x.saturating_add(offset_px.0), y.saturating_add(offset_px.1)),
            text,
            style,
        )
    }

    /// Text at a pixel position (top-left corner), for titles and notes outside the map frame.
    pub fn text_px(
        &mut self,
        at: (i32, i32),
        text: &str,
        style: &TextStyle,
    ) -> Result<(), VizError> {
        let st = *style;
        self.with_area("a text label", |a| {
            let font = font_style(&st);
            let (tw, th) = a
                .estimate_text_size(text, &font)
                .map_err(|e| e.to_string())?;
            if let Some(bg) = st.background {
                let pad = (st.size_px / 5).max(2) as i32;
                a.draw(&Rectangle::new(
                    [
                        (at.0 - pad, at.1 - pad),
                        (at.0 + tw as i32 + pad, at.1 + th as i32 + pad),
                    ],
                    bg.plotters().mix(0.85).filled(),
                ))
                .map_err(|e| e.to_string())?;
            }
            a.draw(&Text::new(text.to_string(), at, font))
                .map_err(|e| e.to_string())
        })
    }

    /// A title in a white band added above the map (the map and every mark move down with it;
    /// a second call replaces the text). The text shrinks to fit the picture's width.
    pub fn title(&mut self, text: &str) -> Result<(), VizError> {
        font::ensure_registered();
        let want = self.default_text_px() + 4;
        let (w, h) = self.img.dimensions();
        let margin = (want / 2).max(4);
        // Measure at the wanted size, then scale down to the width available.
        let probe = TextStyle {
            size_px: want,
            colour: Colour::BLACK,
            background: None,
        };
        let (tw, _) = {
            let mut scratch = RgbImage::new(1, 1);
            let backend = BitMapBackend::with_buffer(&mut scratch, (1, 1));
            let area = backend.into_drawing_area();
            area.estimate_text_size(text, &font_style(&probe))
                .map_err(|e| VizError::draw("a title", e))?
        };
        let room = w.saturating_sub(2 * margin).max(1);
        let size = if tw > room {
            ((want as u64 * room as u64 / tw as u64) as u32).max(8)
        } else {
            want
        };
        let band = size + 2 * margin;
        if self.header != band {
            let map_h = h - self.header;
            let mut img = RgbImage::from_pixel(w, map_h + band, image::Rgb([255, 255, 255]));
            image::imageops::replace(
                &mut img,
                &image::imageops::crop_imm(&self.img, 0, self.header, w, map_h).to_image(),
                0,
                band as i64,
            );
            self.img = img;
            self.header = band;
        } else {
            for y in 0..band {
                for x in 0..w {
                    self.img.put_pixel(x, y, image::Rgb([255, 255, 255]));
                }
            }
        }
        let style = TextStyle {
            size_px: size,
            colour: Colour::BLACK,
            background: None,
        };
        self.text_px((margin as i32, margin as i32), text, &style)
    }

    /// Where the legend of `entries` goes in `corner`: (left, top, width, height) in pixels.
    fn legend_box(
        &self,
        entries: &[LegendEntry],
        corner: Corner,
    ) -> Result<(i32, i32, i32, i32), VizError> {
        font::ensure_registered();
        let size = self.default_text_px();
        let font = font_style(&TextStyle {
            size_px: size,
            colour: Colour::BLACK,
            background: None,
        });
        let mut scratch = RgbImage::new(1, 1);
        let area = BitMapBackend::with_buffer(&mut scratch, (1, 1)).into_drawing_area();
        let mut text_w = 0i32;
        for e in entries {
            let (tw, _) = area
                .estimate_text_size(&e.label, &font)
                .map_err(|e| VizError::draw("a legend", e))?;
            text_w = text_w.max(tw as i32);
        }
        let s = size as i32;
        let (pad, line_h) = (s / 2, s + s / 3);
        let box_w = pad + s + pad + text_w + pad;
        let box_h = pad + line_h * entries.len() as i32 + pad - (line_h - s);
        let (w, h) = (self.img.width() as i32, self.img.height() as i32);
        let margin = s / 2;
        let x0 = match corner {
            Corner::TopLeft | Corner::BottomLeft => margin,
            Corner::TopRight | Corner::BottomRight => w - margin - box_w,
        };
        let y0 = match corner {
            Corner::TopLeft | Corner::TopRight => self.header as i32 + margin,
            Corner::BottomLeft | Corner::BottomRight => h - margin - box_h,
        };
        Ok((x0, y0, box_w, box_h))
    }

    /// A legend in the corner where it hides the fewest pixels that are not `background`
    /// (e.g. the unknown grey around a SLAM map); ties go to top right, top left, bottom right,
    /// bottom left, in that order. Returns the corner used.
    pub fn legend_in_emptiest_corner(
        &mut self,
        entries: &[LegendEntry],
        background: &[Colour],
    ) -> Result<Corner, VizError> {
        let bg: Vec<image::Rgb<u8>> = background.iter().map(|c| c.rgb()).collect();
        let mut best = (Corner::TopRight, u64::MAX);
        for corner in [
            Corner::TopRight,
            Corner::TopLeft,
            Corner::BottomRight,
            Corner::BottomLeft,
        ] {
            let (x0, y0, bw, bh) = self.legend_box(entries, corner)?;
            let mut hidden = 0u64;
            for y in y0.max(0)..(y0 + bh).min(self.img.height() as i32) {
                for x in x0.max(0)..(x0 + bw).min(self.img.width() as i32) {
                    if !bg.contains(self.img.get_pixel(x as u32, y as u32)) {
                        hidden += 1;
                    }
                }
            }
            if hidden < best.1 {
                best = (corner, hidden);
            }
        }
        self.legend(entries, best.0)?;
        Ok(best.0)
    }

    /// A legend box in a corner: one swatch and label per entry.
    pub fn legend(&mut self, entries: &[LegendEntry], corner: Corner) -> Result<(), VizError> {
        if entries.is_empty() {
            return Ok(());
        }
        let size = self.default_text_px();
        let (x0, y0, box_w, box_h) = self.legend_box(entries, corner)?;
        self.with_area("a legend", |a| {
            let font = font_style(&TextStyle {
                size_px: size,
                colour: Colour::BLACK,
                background: None,
            });
            let s = size as i32;
            let (pad, line_h, swatch) = (s / 2, s + s / 3, s);
            let err = |e: DrawingAreaErrorKind<_>| e.to_string();
            a.draw(&Rectangle::new(
                [(x0, y0), (x0 + box_w, y0 + box_h)],
                WHITE.mix(0.9).filled(),
            ))
            .map_err(err)?;
            a.draw(&Rectangle::new(
                [(x0, y0), (x0 + box_w, y0 + box_h)],
                ShapeStyle::from(&BLACK).stroke_width(1),
            ))
            .map_err(err)?;
            for (k, e) in entries.iter().enumerate() {
                let ty = y0 + pad + k as i32 * line_h;
                let sx0 = x0 + pad;
                let c = e.colour.plotters();
                match e.mark {
                    LegendMark::Patch => {
                        a.draw(&Rectangle::new(
                            [(sx0, ty), (sx0 + swatch, ty + s)],
                            c.filled(),
                        ))
                        .map_err(err)?;
                        a.draw(&Rectangle::new(
                            [(sx0, ty), (sx0 + swatch, ty + s)],
                            ShapeStyle::from(&BLACK).stroke_width(1),
                        ))
                        .map_err(err)?;
                    }
                    LegendMark::Line => {
                        a.draw(&PathElement::new(
                            vec![(sx0, ty + s / 2), (sx0 + swatch, ty + s / 2)],
                            ShapeStyle::from(&c).stroke_width((size / 6).max(2)),
                        ))
                        .map_err(err)?;
                    }
                    LegendMark::Dot => {
                        a.draw(&Circle::new(
                            (sx0 + swatch / 2, ty + s / 2),
                            (s / 3).max(2) as u32,
                            c.filled(),
                        ))
                        .map_err(err)?;
                    }
                }
                a.draw(&Text::new(
                    e.label.clone(),
                    (sx0 + swatch + pad, ty),
                    font.clone(),
                ))
                .map_err(err)?;
            }
            Ok(())
        })
    }

    /// Saves the picture as PNG.
    pub fn save_png(&self, path: &Path) -> Result<(), VizError> {
        save_png(&self.img, path)
    }

    /// The picture as PNG bytes (for writers that put the file in place themselves, atomically).
    pub fn png_bytes(&self) -> Result<Vec<u8>, VizError> {
        png_bytes(&self.img)
    }
}

/// The legend of a segmentation picture: the three classes with their share of the free area.
pub fn segmentation_legend(seg: &appeal_map::Segmentation) -> Vec<LegendEntry> {
    let counts = seg.counts();
    let total = counts.total().max(1) as f64;
    let mut entries: Vec<LegendEntry> = appeal_map::PassageClass::ALL
        .iter()
        .map(|&c| {
            LegendEntry::patch(
                format!(
                    "{} ({:.0}%)",
                    c.name(),
                    100.0 * counts.get(c) as f64 / total
                ),
                crate::layers::class_colour(c),
            )
        })
        .collect();
    entries.push(LegendEntry::patch("wall", crate::colour::palette::WALL));
    entries.push(LegendEntry::patch(
        "unknown",
        crate::colour::palette::SEG_UNKNOWN,
    ));
    entries
}

/// Saves an RGB image as PNG; the error names the path.
pub fn save_png(img: &RgbImage, path: &Path) -> Result<(), VizError> {
    img.save_with_format(path, image::ImageFormat::Png)
        .map_err(|source| VizError::Save {
            path: path.to_path_buf(),
            source,
        })
}

/// An image as PNG bytes.
pub fn png_bytes(img: &RgbImage) -> Result<Vec<u8>, VizError> {
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .map_err(|source| VizError::Save {
            path: "(in memory)".into(),
            source,
        })?;
    Ok(out.into_inner())
}

pub(crate) fn font_style(st: &TextStyle) -> plotters::style::TextStyle<'static> {
    (font::FAMILY, st.size_px.max(1) as f64)
        .into_font()
        .color(&st.colour.plotters())
        .pos(Pos::new(HPos::Left, VPos::Top))
}

fn clamp_i32(v: f64) -> i32 {
    if v.is_nan() {
        i32::MIN / 2
    } else {
        v.clamp(i32::MIN as f64 / 2.0, i32::MAX as f64 / 2.0) as i32
    }
}
