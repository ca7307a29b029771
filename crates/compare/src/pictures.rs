//! compare's PNGs: the error against the triangle count per method (plotters), and the results
//! side by side, rendered by the rasterizer of [`crate::render`].

use std::io::Cursor;

use crate::render::{render, Camera, RenderOptions, Shading};
use anyhow::Context as _;
use curvlod_curvature::{control_sphere, ControlSphereOptions};
use curvlod_mesh::Mesh;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::ImageEncoder;
use plotters::prelude::*;

use crate::Report;

/// Height of the method names above the pictures, and width of the level names to their left.
const HEADER: u32 = 26;
const LEFT: u32 = 118;

/// A picture's edges are drawn when it has fewer triangles than its pixels over this: below
/// about 40 pixels a triangle the edges would cover most of the surface.
const PIXELS_PER_TRIANGLE_FOR_EDGES: u32 = 40;

/// One distance of a report row.
type Measure = fn(&crate::Row) -> f64;

/// The error plot: symmetric Hausdorff and RMS distance against the triangle count, one line
/// per method, both axes logarithmic, and the mean FLIP over the 14 views when it was measured.
pub fn error_plot(report: &Report) -> anyhow::Result<Vec<u8>> {
    let mut measures: Vec<(&str, Measure, &str)> = vec![
        (
            "symmetric Hausdorff distance",
            |r| r.hausdorff * 100.0,
            "% of the bounding-box diagonal",
        ),
        (
            "symmetric RMS distance",
            |r| r.rms * 100.0,
            "% of the bounding-box diagonal",
        ),
    ];
    if report.results.iter().any(|r| r.screen.is_some()) {
        measures.push((
            "image space: mean FLIP, 14 views",
            |r| r.screen.as_ref().map_or(0.0, |s| s.flip_mean),
            "FLIP (0 = identical)",
        ));
    }
    let (width, height) = (600 * measures.len() as u32, 520u32);
    let mut buffer = vec![255u8; (width * height * 3) as usize];
    let methods = methods(report);
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (width, height)).into_drawing_area();
        let panels = root.split_evenly((1, measures.len()));
        for (panel, (title, measure, unit)) in panels.iter().zip(measures) {
            // Log axes cannot show 0 (a perfect result on a flat part): such points are left
            // out of the lines rather than invented.
            let points = |method: &str| -> Vec<(f64, f64)> {
                report
                    .results
                    .iter()
                    .filter(|r| r.method == method && measure(r) > 0.0 && r.triangles > 0)
                    .map(|r| (r.triangles as f64, measure(r)))
                    .collect()
            };
            let all: Vec<(f64, f64)> = methods.iter().flat_map(|m| points(m)).collect();
            let range = |values: Vec<f64>| {
                let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = values.iter().copied().fold(0.0, f64::max);
                if lo.is_finite() && hi > 0.0 {
                    (lo / 1.3)..(hi * 1.3)
                } else {
                    1.0..10.0
                }
            };
            let xs = range(all.iter().map(|p| p.0).collect());
            let ys = range(all.iter().map(|p| p.1).collect());
            let mut chart = ChartBuilder::on(panel)
                .caption(title, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(64)
                .build_cartesian_2d(xs.log_scale(), ys.log_scale())?;
            chart
                .configure_mesh()
                .light_line_style(WHITE)
                .x_labels(8)
                .y_labels(8)
                .x_label_formatter(&|x| significant(*x))
                .y_label_formatter(&|y| significant(*y))
                .x_desc("triangles")
                .y_desc(unit)
                .draw()?;
            for (i, method) in methods.iter().enumerate() {
                let color = Palette99::pick(i).to_rgba();
                let mut line = points(method);
                line.sort_by(|a, b| a.0.total_cmp(&b.0));
                chart
                    .draw_series(LineSeries::new(line.clone(), color.stroke_width(2)))?
                    .label(method.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                chart.draw_series(line.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
        }
        root.present()?;
    }
    png(width, height, buffer)
}

/// `v` to two significant digits, as short as it prints: log axes put ticks at values such
/// as 0.30000000000000004.
fn significant(v: f64) -> String {
    if v <= 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let unit = 10f64.powi(v.log10().floor() as i32 - 1);
    format!("{}", (v / unit).round() * unit)
}

/// The colours of `--curvature-colors`: each mesh's control-sphere curvature at the first
/// radius, divided by the input's 99th percentile so that every picture shares one scale and
/// a few extreme vertices do not wash the rest out.
pub struct CurvatureColors {
    radius: f64,
    scale: f32,
}

impl CurvatureColors {
    /// The scale from the input's field.
    pub fn new(radii: &[f64], absolute: bool, input: &Mesh) -> anyhow::Result<CurvatureColors> {
        let longest = input
            .bounding_box()
            .map_or(1.0, |b| b.longest_side() as f64);
        // In model units, so that every simplified mesh, whose box is a little smaller or
        // larger, gets the same ball.
        let radius = if absolute {
            radii[0]
        } else {
            radii[0] * longest
        };
        let colors = CurvatureColors { radius, scale: 1.0 };
        let mut values: Vec<f32> = colors
            .raw(input)?
            .into_iter()
            .filter(|v| !v.is_nan())
            .collect();
        values.sort_by(f32::total_cmp);
        let p99 = values.get(values.len() * 99 / 100).copied().unwrap_or(1.0);
        Ok(CurvatureColors {
            scale: if p99 > 0.0 { 1.0 / p99 } else { 1.0 },
            ..colors
        })
    }

    fn raw(&self, mesh: &Mesh) -> anyhow::Result<Vec<f32>> {
        let options = ControlSphereOptions::default().with_absolute(true);
        let field = control_sphere(mesh, &[self.radius], &options)
            .context("cannot compute the curvature colours")?;
        Ok(field
            .scales
            .into_iter()
            .next()
            .map(|s| s.curvature)
            .unwrap_or_default())
    }

    fn values(&self, mesh: &Mesh) -> anyhow::Result<Vec<f32>> {
        Ok(self
            .raw(mesh)?
            .into_iter()
            .map(|v| v * self.scale)
            .collect())
    }
}

/// The input and every result in a grid: one column per method, one row per level, the input
/// alone at the top left; each picture captioned with its triangles and distances.
pub fn side_by_side(
    input: &Mesh,
    report: &Report,
    meshes: &[&Mesh],
    colors: Option<&CurvatureColors>,
    size: u32,
) -> anyhow::Result<Vec<u8>> {
    let methods = methods(report);
    let mut ratios: Vec<f32> = Vec::new();
    for r in &report.results {
        if !ratios.contains(&r.ratio) {
            ratios.push(r.ratio);
        }
    }
    let (columns, rows) = (methods.len() as u32 + 1, ratios.len() as u32);
    let (width, height) = (LEFT + columns * size, HEADER + rows * size);
    let mut buffer = vec![255u8; (width * height * 3) as usize];
    let bbox = input
        .bounding_box()
        .context("the input has no positions to frame")?;
    let camera = Camera::framing(&bbox, size, size);
    let mut paste = |mesh: &Mesh, column: u32, row: u32| -> anyhow::Result<()> {
        let values = colors.map(|c| c.values(mesh)).transpose()?;
        let shading = values.as_deref().map_or(Shading::Flat, Shading::Scalar);
        let options = RenderOptions {
            edges: (mesh.triangle_count() as u32) < size * size / PIXELS_PER_TRIANGLE_FOR_EDGES,
            ..RenderOptions::default()
        };
        let image = render(mesh, &camera, shading, &options);
        let (x0, y0) = (LEFT + column * size, HEADER + row * size);
        for y in 0..size {
            for x in 0..size {
                let from = ((y * size + x) * 4) as usize;
                let to = (((y0 + y) * width + x0 + x) * 3) as usize;
                buffer[to..to + 3].copy_from_slice(&image.pixels[from..from + 3]);
            }
        }
        Ok(())
    };
    paste(input, 0, 0)?;
    for (r, mesh) in report.results.iter().zip(meshes) {
        let column = 1 + methods.iter().position(|m| *m == r.method).expect("listed") as u32;
        let row = ratios.iter().position(|&x| x == r.ratio).expect("listed") as u32;
        paste(mesh, column, row)?;
    }
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (width, height)).into_drawing_area();
        // Method names must fit one picture's width (`fast-simplification-border` is 26 letters).
        let title = ("sans-serif", (size as f64 / 13.0).clamp(9.0, 15.0))
            .into_font()
            .color(&BLACK);
        let caption = ("sans-serif", 11).into_font().color(&BLACK);
        let at =
            |column: u32, row: u32| ((LEFT + column * size) as i32, (HEADER + row * size) as i32);
        let (x, y) = at(0, 0);
        root.draw(&Text::new("input", (x + 6, 6), title.clone()))?;
        root.draw(&Text::new(
            format!("{} triangles", report.triangles),
            (x + 6, y + size as i32 - 16),
            caption.clone(),
        ))?;
        for (i, method) in methods.iter().enumerate() {
            let (x, _) = at(i as u32 + 1, 0);
            root.draw(&Text::new(method.clone(), (x + 6, 6), title.clone()))?;
        }
        for (row, ratio) in ratios.iter().enumerate() {
            let (_, y) = at(0, row as u32);
            root.draw(&Text::new(
                format!("ratio {ratio}"),
                (8, y + size as i32 / 2 - 8),
                title.clone(),
            ))?;
        }
        for r in &report.results {
            let column = 1 + methods.iter().position(|m| *m == r.method).expect("listed") as u32;
            let row = ratios.iter().position(|&x| x == r.ratio).expect("listed") as u32;
            let (x, y) = at(column, row);
            // Two short lines: one long line would run into the next picture.
            for (i, line) in [
                format!("{} triangles", r.triangles),
                format!("H {:.3}%  RMS {:.4}%", r.hausdorff * 100.0, r.rms * 100.0),
            ]
            .into_iter()
            .enumerate()
            {
                root.draw(&Text::new(
                    line,
                    (x + 4, y + size as i32 - 28 + 13 * i as i32),
                    caption.clone(),
                ))?;
            }
        }
        root.present()?;
    }
    png(width, height, buffer)
}

/// The methods in the order they first appear in the report.
fn methods(report: &Report) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in &report.results {
        if !out.contains(&r.method) {
            out.push(r.method.clone());
        }
    }
    out
}

/// An RGB buffer as PNG bytes, compressed hard: the pictures are meant to be committed.
/// An RGBA image of the rasterizer as PNG bytes (opaque: the alpha is dropped).
pub fn rgba_png(image: &curvlod_metrics::screen::RgbaImage) -> anyhow::Result<Vec<u8>> {
    let rgb = image
        .pixels
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    png(image.width, image.height, rgb)
}

fn png(width: u32, height: u32, rgb: Vec<u8>) -> anyhow::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    PngEncoder::new_with_quality(
        Cursor::new(&mut bytes),
        CompressionType::Best,
        FilterType::Adaptive,
    )
    .write_image(&rgb, width, height, image::ExtendedColorType::Rgb8)
    .context("cannot encode a PNG")?;
    Ok(bytes)
}
