//! Image-space fidelity: how different a level *looks* from its original on screen.
//!
//! Both meshes are rendered from the same fixed views — the 6 axis directions and the 8
//! diagonals of the original's bounding box — by an orthographic camera that frames the
//! original's bounding sphere, at a given resolution, with the same shading: a light from
//! over the viewer's shoulder, Lambertian (two-sided, on the mesh's own normals where it has
//! them and on area-weighted position normals where it has none) plus ambient, grey on a
//! black background. Each view is sampled 2 × 2 per pixel. The renders are compared by
//!
//! * **silhouette mismatch**: the samples that only one of the two covers, in pixels and as
//!   a share of the original's covered samples;
//! * **depth error**: the distance along the view axis between the two visible surfaces,
//!   over the samples both cover, mean and max, relative to the original's bounding-box
//!   diagonal;
//! * **FLIP** (Andersson et al., "FLIP: A Difference Evaluator for Alternating Images",
//!   HPG 2020, through the `nv-flip` crate): the perceptual difference per pixel in [0, 1]
//!   that a viewer sees flipping between the two images at a given number of pixels per
//!   degree of visual angle. Mean per view.
//!
//! FLIP rather than SSIM: FLIP was made for exactly this (rendered images shown one after the
//! other, the way a level replaces its original at a switch), it models the viewing distance
//! (pixels per degree), so that "indistinguishable at the level's switching size" is a
//! question it answers, and it works on colour, with an error map to look at. SSIM is a
//! structural index of grey images over fixed windows, with no viewing distance; the `image-
//! compare` crate that has it would serve, but measures something less close to the question.
//!
//! Deterministic at any thread count: views render in parallel, each on its own, and every
//! sum runs in pixel order.

use curvlod_mesh::Mesh;
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use serde::Serialize;

use crate::MetricsError;

/// Views per comparison: the 6 axes and the 8 diagonals.
pub const VIEW_COUNT: usize = 14;

/// FLIP's default viewing condition: 67 pixels per degree, a 0.7 m wide 4K monitor seen
/// from 0.7 m.
pub const DEFAULT_PIXELS_PER_DEGREE: f32 = nv_flip::DEFAULT_PIXELS_PER_DEGREE;

/// Samples per pixel along each axis.
const SUPERSAMPLING: u32 = 2;

/// Light that reaches every face whatever its orientation; the rest is Lambertian.
const AMBIENT: f64 = 0.2;

/// The light in view coordinates (right, up, towards the viewer): over the left shoulder.
const LIGHT_FROM: DVec3 = DVec3::new(-0.4, 0.6, 1.0);

/// The surface's grey (linear, 0 to 1, before shading).
const SURFACE: f64 = 0.85;

/// The share of the image left empty around the bounding sphere on each side.
const MARGIN: f64 = 0.02;

/// The directions the views look *from* (from the model towards the eye), unnormalized: the
/// 6 axes, then the 8 diagonals.
pub fn view_directions() -> [DVec3; VIEW_COUNT] {
    let mut out = [DVec3::ZERO; VIEW_COUNT];
    let axes = [
        DVec3::X,
        DVec3::NEG_X,
        DVec3::Y,
        DVec3::NEG_Y,
        DVec3::Z,
        DVec3::NEG_Z,
    ];
    out[..6].copy_from_slice(&axes);
    for (i, d) in out[6..].iter_mut().enumerate() {
        let s = |bit: usize| if i & bit == 0 { 1.0 } else { -1.0 };
        *d = DVec3::new(s(1), s(2), s(4));
    }
    out
}

/// An RGBA image, 8 bits per channel, rows from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct RgbaImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width · height · 4` bytes, row by row.
    pub pixels: Vec<u8>,
}

/// How to render and compare.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct ScreenOptions {
    /// The side of each view in pixels. Default 256.
    pub resolution: u32,
    /// FLIP's viewing condition. Default [`DEFAULT_PIXELS_PER_DEGREE`].
    pub pixels_per_degree: f32,
}

impl ScreenOptions {
    /// This value with [`ScreenOptions::resolution`] set to `resolution`.
    pub fn with_resolution(mut self, resolution: u32) -> Self {
        self.resolution = resolution;
        self
    }

    /// This value with [`ScreenOptions::pixels_per_degree`] set to `pixels_per_degree`.
    pub fn with_pixels_per_degree(mut self, pixels_per_degree: f32) -> Self {
        self.pixels_per_degree = pixels_per_degree;
        self
    }
}

impl Default for ScreenOptions {
    fn default() -> ScreenOptions {
        ScreenOptions {
            resolution: 256,
            pixels_per_degree: DEFAULT_PIXELS_PER_DEGREE,
        }
    }
}

/// One view's comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ViewFidelity {
    /// Where the view looks from (a unit vector from the model towards the eye).
    pub direction: [f64; 3],
    /// Pixels the original covers (samples / 4).
    pub original_pixels: f64,
    /// Pixels the level covers.
    pub level_pixels: f64,
    /// Pixels only one of the two covers.
    pub silhouette_pixels: f64,
    /// `silhouette_pixels / original_pixels` (0 when the original covers nothing and
    /// neither does the level, 1 when only the level covers something).
    pub silhouette_mismatch: f64,
    /// Mean distance along the view axis between the two visible surfaces, over the samples
    /// both cover, relative to the original's bounding-box diagonal.
    pub depth_mean: f64,
    /// The largest such distance.
    pub depth_max: f64,
    /// Mean FLIP error over the view's pixels, in [0, 1].
    pub flip_mean: f64,
}

/// All views' comparison and the summaries.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScreenFidelity {
    /// The side of each view in pixels.
    pub resolution: u32,
    /// FLIP's pixels per degree.
    pub pixels_per_degree: f32,
    /// One entry per view, in [`view_directions`] order.
    pub views: Vec<ViewFidelity>,
    /// Mean silhouette mismatch over the views.
    pub silhouette_mean: f64,
    /// Largest silhouette mismatch.
    pub silhouette_max: f64,
    /// Mean of the views' mean depth errors.
    pub depth_mean: f64,
    /// Largest depth error in any view.
    pub depth_max: f64,
    /// Mean of the views' mean FLIP.
    pub flip_mean: f64,
    /// Largest mean FLIP of a view.
    pub flip_max: f64,
    /// The view with the largest mean FLIP (the first such).
    pub worst_view: usize,
}

/// [`ScreenFidelity`] without the per-view entries.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ScreenSummary {
    /// The side of each view in pixels.
    pub resolution: u32,
    /// Mean silhouette mismatch over the views.
    pub silhouette_mean: f64,
    /// Largest silhouette mismatch.
    pub silhouette_max: f64,
    /// Mean of the views' mean depth errors (relative to the diagonal).
    pub depth_mean: f64,
    /// Largest depth error in any view.
    pub depth_max: f64,
    /// Mean of the views' mean FLIP.
    pub flip_mean: f64,
    /// Largest mean FLIP of a view.
    pub flip_max: f64,
    /// The view with the largest mean FLIP, in [`view_directions`] order.
    pub worst_view: usize,
}

impl ScreenFidelity {
    /// The summaries alone.
    pub fn summary(&self) -> ScreenSummary {
        ScreenSummary {
            resolution: self.resolution,
            silhouette_mean: self.silhouette_mean,
            silhouette_max: self.silhouette_max,
            depth_mean: self.depth_mean,
            depth_max: self.depth_max,
            flip_mean: self.flip_mean,
            flip_max: self.flip_max,
            worst_view: self.worst_view,
        }
    }
}

/// The view side at which the original's bounding sphere spans `pixels` pixels across, as
/// [`screen_fidelity`] frames it (at least 1).
pub fn resolution_for_diameter(pixels: f64) -> u32 {
    (pixels / (1.0 - 2.0 * MARGIN)).round().clamp(1.0, 8192.0) as u32
}

/// An orthographic view that frames a sphere.
#[derive(Clone, Copy, Debug)]
struct View {
    center: DVec3,
    right: DVec3,
    up: DVec3,
    toward_eye: DVec3,
    /// Samples per model unit.
    scale: f64,
    /// Samples per side.
    side: u32,
}

impl View {
    fn new(direction: DVec3, center: DVec3, radius: f64, resolution: u32) -> View {
        let toward_eye = direction.normalize();
        let up_hint = if toward_eye.y.abs() > 0.9 {
            DVec3::NEG_Z * toward_eye.y.signum()
        } else {
            DVec3::Y
        };
        let right = up_hint.cross(toward_eye).normalize();
        let up = toward_eye.cross(right);
        let side = resolution * SUPERSAMPLING;
        let radius = if radius > 0.0 { radius } else { 1.0 };
        View {
            center,
            right,
            up,
            toward_eye,
            scale: (1.0 - 2.0 * MARGIN) * side as f64 / (2.0 * radius),
            side,
        }
    }

    /// Sample coordinates (x right, y down, centres at half-integers) and depth towards the eye.
    fn project(&self, p: DVec3) -> (DVec2, f64) {
        let d = p - self.center;
        let half = self.side as f64 / 2.0;
        (
            DVec2::new(
                half + d.dot(self.right) * self.scale,
                half - d.dot(self.up) * self.scale,
            ),
            d.dot(self.toward_eye),
        )
    }

    /// The light direction in model space.
    fn light(&self) -> DVec3 {
        (self.right * LIGHT_FROM.x + self.up * LIGHT_FROM.y + self.toward_eye * LIGHT_FROM.z)
            .normalize()
    }
}

/// One mesh seen from one view, per sample: depth towards the eye (−∞ where empty) and grey,
/// in f32 to halve the memory of a kept reference (the depth relative to the view centre
/// keeps 7 digits).
struct Frame {
    side: u32,
    depth: Vec<f32>,
    grey: Vec<f32>,
}

impl Frame {
    fn covered(&self, i: usize) -> bool {
        self.depth[i] > f32::NEG_INFINITY
    }

    /// The frame box-filtered to pixels, as 8-bit sRGB grey.
    fn to_srgb8(&self) -> Vec<u8> {
        let out_side = self.side / SUPERSAMPLING;
        let n = (SUPERSAMPLING * SUPERSAMPLING) as f64;
        let mut rgb = Vec::with_capacity((out_side * out_side * 3) as usize);
        for y in 0..out_side {
            for x in 0..out_side {
                let mut sum = 0.0;
                for sy in 0..SUPERSAMPLING {
                    for sx in 0..SUPERSAMPLING {
                        let at = (y * SUPERSAMPLING + sy) * self.side + x * SUPERSAMPLING + sx;
                        sum += self.grey[at as usize] as f64;
                    }
                }
                let v = (srgb(sum / n) * 255.0).round().clamp(0.0, 255.0) as u8;
                rgb.extend([v, v, v]);
            }
        }
        rgb
    }
}

/// Linear to sRGB.
fn srgb(c: f64) -> f64 {
    if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// One unit normal per corner of every triangle: the mesh's normals where it has them, else
/// area-weighted normals per position.
fn corner_normals(mesh: &Mesh) -> Vec<[DVec3; 3]> {
    if let Some(normals) = &mesh.attributes().normals {
        return mesh
            .corners()
            .iter()
            .map(|c| c.map(|w| normals[w as usize].as_dvec3().normalize_or_zero()))
            .collect();
    }
    let mut sum = vec![DVec3::ZERO; mesh.vertex_count()];
    for (t, tri) in mesh.triangles().iter().enumerate() {
        let n = mesh.face_cross(t);
        for &i in tri {
            sum[i as usize] += n;
        }
    }
    let unit: Vec<DVec3> = sum.iter().map(|n| n.normalize_or_zero()).collect();
    mesh.triangles()
        .iter()
        .map(|t| t.map(|i| unit[i as usize]))
        .collect()
}

/// Rasterizes `mesh` from `view`: a z-buffer over sample centres, two-sided Lambert.
fn rasterize(mesh: &Mesh, normals: &[[DVec3; 3]], view: &View) -> Frame {
    let side = view.side;
    let mut depth = vec![f64::NEG_INFINITY; (side * side) as usize];
    let mut grey = vec![0.0f32; (side * side) as usize];
    let light = view.light();
    let positions = mesh.positions();
    for (t, tri) in mesh.triangles().iter().enumerate() {
        let face = mesh.face_cross(t).normalize_or_zero();
        if face == DVec3::ZERO {
            continue;
        }
        let [(a, za), (b, zb), (c, zc)] =
            tri.map(|i| view.project(positions[i as usize].as_dvec3()));
        let area2 = (b - a).perp_dot(c - a);
        if area2 == 0.0 {
            continue;
        }
        let lo = a.min(b).min(c).max(DVec2::ZERO);
        let hi = a.max(b).max(c).min(DVec2::splat(side as f64));
        if lo.x >= hi.x || lo.y >= hi.y {
            continue;
        }
        let n = normals[t];
        // Sample centres at half-integers: pixel k is covered when k + 0.5 is inside.
        let (x0, x1) = (
            (lo.x - 0.5).ceil().max(0.0) as u32,
            (hi.x - 0.5).floor() as u32,
        );
        let (y0, y1) = (
            (lo.y - 0.5).ceil().max(0.0) as u32,
            (hi.y - 0.5).floor() as u32,
        );
        for y in y0..=y1.min(side - 1) {
            for x in x0..=x1.min(side - 1) {
                let p = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let l = [
                    (c - b).perp_dot(p - b) / area2,
                    (a - c).perp_dot(p - c) / area2,
                    (b - a).perp_dot(p - a) / area2,
                ];
                if l.iter().any(|&l| l < 0.0) {
                    continue;
                }
                let z = l[0] * za + l[1] * zb + l[2] * zc;
                let at = (y * side + x) as usize;
                if z <= depth[at] {
                    continue;
                }
                depth[at] = z;
                let normal = (n[0] * l[0] + n[1] * l[1] + n[2] * l[2]).normalize_or(face);
                grey[at] = (SURFACE * (AMBIENT + (1.0 - AMBIENT) * normal.dot(light).abs())) as f32;
            }
        }
    }
    Frame {
        side,
        depth: depth.into_iter().map(|d| d as f32).collect(),
        grey,
    }
}

/// The framing every view of one comparison shares: the original's bounding sphere (the
/// sphere around its bounding box) and its bounding-box diagonal.
fn framing(original: &Mesh) -> Result<(DVec3, f64, f64), MetricsError> {
    let bbox = original.bounding_box().ok_or(MetricsError::NoSurface {
        mesh: "the original",
    })?;
    let diagonal = (bbox.max - bbox.min).as_dvec3().length();
    Ok((bbox.center().as_dvec3(), diagonal / 2.0, diagonal))
}

/// What one view compares, before FLIP.
struct Pair<'a> {
    original: &'a Frame,
    level: Frame,
}

impl Pair<'_> {
    fn flip(&self, pixels_per_degree: f32) -> nv_flip::FlipImageFloat {
        let side = self.original.side / SUPERSAMPLING;
        let reference = nv_flip::FlipImageRgb8::with_data(side, side, &self.original.to_srgb8());
        let test = nv_flip::FlipImageRgb8::with_data(side, side, &self.level.to_srgb8());
        nv_flip::flip(reference, test, pixels_per_degree)
    }

    fn fidelity(&self, direction: DVec3, diagonal: f64, pixels_per_degree: f32) -> ViewFidelity {
        let per_pixel = 1.0 / (SUPERSAMPLING * SUPERSAMPLING) as f64;
        let (mut ours, mut theirs, mut only, mut both) = (0usize, 0usize, 0usize, 0usize);
        let (mut depth_sum, mut depth_max) = (0.0f64, 0.0f64);
        for i in 0..self.original.depth.len() {
            let (a, b) = (self.original.covered(i), self.level.covered(i));
            ours += a as usize;
            theirs += b as usize;
            if a != b {
                only += 1;
            } else if a {
                both += 1;
                let d =
                    (self.original.depth[i] as f64 - self.level.depth[i] as f64).abs() / diagonal;
                depth_sum += d;
                depth_max = depth_max.max(d);
            }
        }
        let flip = self.flip(pixels_per_degree).to_vec();
        let flip_mean = flip.iter().map(|&e| e as f64).sum::<f64>() / flip.len().max(1) as f64;
        ViewFidelity {
            direction: direction.normalize().to_array(),
            original_pixels: ours as f64 * per_pixel,
            level_pixels: theirs as f64 * per_pixel,
            silhouette_pixels: only as f64 * per_pixel,
            silhouette_mismatch: match (ours, only) {
                (_, 0) => 0.0,
                (0, _) => 1.0,
                _ => only as f64 / ours as f64,
            },
            depth_mean: if both > 0 {
                depth_sum / both as f64
            } else {
                0.0
            },
            depth_max,
            flip_mean,
        }
    }
}

/// The original's 14 renders, made once and compared with any number of levels.
pub struct ScreenReference {
    options: ScreenOptions,
    center: DVec3,
    radius: f64,
    diagonal: f64,
    frames: Vec<Frame>,
}

impl ScreenReference {
    /// Renders `original` from the 14 views.
    pub fn new(original: &Mesh, options: &ScreenOptions) -> Result<ScreenReference, MetricsError> {
        check(options)?;
        let (center, radius, diagonal) = framing(original)?;
        let normals = corner_normals(original);
        let frames = view_directions()
            .par_iter()
            .map(|&d| {
                let view = View::new(d, center, radius, options.resolution);
                rasterize(original, &normals, &view)
            })
            .collect();
        Ok(ScreenReference {
            options: *options,
            center,
            radius,
            diagonal,
            frames,
        })
    }

    fn pair(&self, level: &Mesh, normals: &[[DVec3; 3]], k: usize) -> Pair<'_> {
        let d = view_directions()[k];
        let view = View::new(d, self.center, self.radius, self.options.resolution);
        Pair {
            original: &self.frames[k],
            level: rasterize(level, normals, &view),
        }
    }

    /// `level` rendered from the same views and compared with the original.
    pub fn compare(&self, level: &Mesh) -> ScreenFidelity {
        let normals = corner_normals(level);
        let directions = view_directions();
        let views: Vec<ViewFidelity> = (0..VIEW_COUNT)
            .into_par_iter()
            .map(|k| {
                self.pair(level, &normals, k).fidelity(
                    directions[k],
                    self.diagonal,
                    self.options.pixels_per_degree,
                )
            })
            .collect();
        let n = views.len() as f64;
        let max = |f: fn(&ViewFidelity) -> f64| views.iter().map(f).fold(0.0f64, f64::max);
        let mean = |f: fn(&ViewFidelity) -> f64| views.iter().map(f).sum::<f64>() / n;
        let flip_max = max(|v| v.flip_mean);
        ScreenFidelity {
            resolution: self.options.resolution,
            pixels_per_degree: self.options.pixels_per_degree,
            silhouette_mean: mean(|v| v.silhouette_mismatch),
            silhouette_max: max(|v| v.silhouette_mismatch),
            depth_mean: mean(|v| v.depth_mean),
            depth_max: max(|v| v.depth_max),
            flip_mean: mean(|v| v.flip_mean),
            flip_max,
            worst_view: views
                .iter()
                .position(|v| v.flip_mean == flip_max)
                .unwrap_or(0),
            views,
        }
    }

    /// View `view` (modulo 14) side by side: the original, `level`, and FLIP's error map
    /// (magma: black is no difference, yellow the largest), each `resolution` pixels square.
    pub fn difference_image(&self, level: &Mesh, view: usize) -> RgbaImage {
        let pair = self.pair(level, &corner_normals(level), view % VIEW_COUNT);
        let error = pair
            .flip(self.options.pixels_per_degree)
            .apply_color_lut(&nv_flip::magma_lut())
            .to_vec();
        let panels = [pair.original.to_srgb8(), pair.level.to_srgb8(), error];
        let side = self.options.resolution as usize;
        let width = 3 * side;
        let mut pixels = Vec::with_capacity(width * side * 4);
        for y in 0..side {
            for panel in &panels {
                for x in 0..side {
                    let at = (y * side + x) * 3;
                    pixels.extend_from_slice(&panel[at..at + 3]);
                    pixels.push(255);
                }
            }
        }
        RgbaImage {
            width: width as u32,
            height: side as u32,
            pixels,
        }
    }
}

/// Renders `original` and `level` from the 14 views and compares them (to compare several
/// levels with one original, make one [`ScreenReference`]).
pub fn screen_fidelity(
    original: &Mesh,
    level: &Mesh,
    options: &ScreenOptions,
) -> Result<ScreenFidelity, MetricsError> {
    Ok(ScreenReference::new(original, options)?.compare(level))
}

fn check(options: &ScreenOptions) -> Result<(), MetricsError> {
    if options.resolution == 0 || options.resolution > 8192 {
        return Err(MetricsError::BadResolution(options.resolution));
    }
    if !(options.pixels_per_degree.is_finite() && options.pixels_per_degree > 0.0) {
        return Err(MetricsError::BadPixelsPerDegree(options.pixels_per_degree));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use curvlod_mesh::{shapes, Vec3};

    #[test]
    fn the_views_are_six_axes_and_eight_distinct_diagonals() {
        let d = view_directions();
        assert!(d[..6].iter().all(|v| v.length() == 1.0));
        for (i, a) in d[6..].iter().enumerate() {
            assert!(a.abs() == DVec3::ONE);
            assert!(d[6..][i + 1..].iter().all(|b| b != a));
        }
        // Every view gets an orthonormal frame, the poles included.
        for &dir in &d {
            let v = View::new(dir, DVec3::ZERO, 1.0, 8);
            assert!((v.right.dot(v.up)).abs() < 1e-12 && (v.up.length() - 1.0).abs() < 1e-12);
            assert!((v.right.cross(v.up) - v.toward_eye).length() < 1e-12);
        }
    }

    #[test]
    fn identical_meshes_look_identical() {
        let mesh = shapes::bumpy_blob(2);
        let f = screen_fidelity(&mesh, &mesh, &ScreenOptions::default()).unwrap();
        assert_eq!(f.views.len(), VIEW_COUNT);
        for v in &f.views {
            assert!(v.original_pixels > 1000.0);
            assert_eq!(v.silhouette_pixels, 0.0);
            assert_eq!((v.depth_mean, v.depth_max, v.flip_mean), (0.0, 0.0, 0.0));
        }
    }

    #[test]
    fn a_grown_sphere_gains_its_annulus_in_every_view() {
        // The original's bounding sphere has radius r·√3 (its box's half diagonal), so a
        // sphere of radius r spans r / (r√3) of the half image, less the margin.
        let r = 0.5;
        let grow = 1.04f32;
        let original = shapes::icosphere(r as f32, 5);
        let mut level = original.clone();
        level.transform(|p| p * grow, |n| n);
        let resolution = 200;
        let f = screen_fidelity(
            &original,
            &level,
            &ScreenOptions::default().with_resolution(resolution),
        )
        .unwrap();
        let pixels_per_unit = (1.0 - 2.0 * MARGIN) * resolution as f64 / (2.0 * r * 3f64.sqrt());
        let disc = |radius: f64| std::f64::consts::PI * (radius * pixels_per_unit).powi(2);
        let expected = disc(r * grow as f64) - disc(r);
        for v in &f.views {
            let rel = v.silhouette_pixels / expected;
            assert!((0.93..1.07).contains(&rel), "{v:?}: {rel} of {expected}");
            assert!(v.level_pixels > v.original_pixels);
            // Over the original's disc the grown front is nearer by √(R² − ρ²) − √(r² − ρ²),
            // whose mean is 2/(3r²) · (R³ − (R² − r²)^(3/2) − r³) = 0.0677 r at R = 1.04 r.
            let big = r * grow as f64;
            let want =
                2.0 / (3.0 * r * r) * (big.powi(3) - (big * big - r * r).powf(1.5) - r.powi(3));
            let diag = 2.0 * r * 3f64.sqrt();
            let rel = v.depth_mean * diag / want;
            assert!((0.95..1.05).contains(&rel), "{v:?}: depth {rel} of {want}");
            assert!(v.flip_mean > 0.0);
        }
    }

    #[test]
    fn a_plane_moved_along_its_normal_shows_the_move_as_depth() {
        let original = shapes::grid(8, 8);
        let mut level = original.clone();
        let shift = 0.01f32;
        level.transform(|p| p + Vec3::Z * shift, |n| n);
        let f = screen_fidelity(&original, &level, &ScreenOptions::default()).unwrap();
        let bbox = original.bounding_box().unwrap();
        let diag = (bbox.max - bbox.min).as_dvec3().length();
        for k in [4, 5] {
            let v = &f.views[k];
            assert_eq!(v.silhouette_pixels, 0.0, "{v:?}");
            let want = shift as f64 / diag;
            assert!((v.depth_mean - want).abs() < 1e-6 * want.max(1.0), "{v:?}");
            assert!((v.depth_max - want).abs() < 1e-6, "{v:?}");
            assert_eq!(v.flip_mean, 0.0, "the same plane, lit the same: {v:?}");
        }
    }

    #[test]
    fn the_same_numbers_on_one_and_three_threads() {
        let original = shapes::bumpy_blob(3);
        let level = shapes::bumpy_blob(1);
        let on = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| screen_fidelity(&original, &level, &ScreenOptions::default()))
                .unwrap()
        };
        let (a, b) = (on(1), on(3));
        assert_eq!(a, b);
        assert!(a.flip_mean > 0.0 && a.silhouette_mean > 0.0);
        let worst = &a.views[a.worst_view];
        assert_eq!(worst.flip_mean, a.flip_max);
        let reference = ScreenReference::new(&original, &ScreenOptions::default()).unwrap();
        assert_eq!(reference.compare(&level), a);
        let image = reference.difference_image(&level, a.worst_view);
        assert_eq!((image.width, image.height), (3 * 256, 256));
    }

    #[test]
    fn bad_options_are_errors() {
        let mesh = shapes::bumpy_blob(1);
        let zero = ScreenOptions::default().with_resolution(0);
        assert_eq!(
            screen_fidelity(&mesh, &mesh, &zero),
            Err(MetricsError::BadResolution(0))
        );
        let ppd = ScreenOptions::default().with_pixels_per_degree(f32::NAN);
        assert!(screen_fidelity(&mesh, &mesh, &ppd).is_err());
    }
}
