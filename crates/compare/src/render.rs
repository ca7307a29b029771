//! A small software rasterizer, so that a person can look at a simplified mesh instead of
//! reading its numbers: orthographic projection from a fixed direction, a z-buffer, flat
//! shading per triangle (or a per-vertex scalar through a colour map), optional edges drawn
//! from the barycentric distance to each side, and supersampling for smooth silhouettes.
//!
//! It returns an RGBA buffer; encoding it (PNG or anything else) is the caller's business.

use curvlod_mesh::{Aabb, Mesh};
use curvlod_metrics::screen::RgbaImage;
use glam::{DVec2, DVec3};

/// Where the camera looks from: this direction points from the model towards the eye.
/// Front (+z), a little from the right (+x) and above (+y), the usual three-quarter view of
/// a scanned model, which shows both the silhouette and the front relief.
const VIEW_FROM: DVec3 = DVec3::new(0.45, 0.35, 1.0);

/// The share of the image left empty around the framed box on each side.
const MARGIN: f64 = 0.04;

/// Light that reaches every face whatever its orientation, so that faces turned away from the
/// light stay readable; the rest is Lambertian from [`LIGHT_FROM`].
const AMBIENT: f64 = 0.25;

/// The light comes from over the viewer's left shoulder (in view coordinates: right, up,
/// towards the viewer), so that facets of different orientation shade differently.
const LIGHT_FROM: DVec3 = DVec3::new(-0.4, 0.6, 1.0);

/// The flat-shaded surface colour, a light blue-grey (sRGB, 0 to 1).
const SURFACE: [f64; 3] = [0.72, 0.76, 0.82];

/// The colour of drawn edges, and their width in output pixels.
const EDGE: [f64; 3] = [0.15, 0.17, 0.22];
const EDGE_WIDTH: f64 = 0.7;

/// A fixed orthographic camera that frames a bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The box centre, which maps to the image centre.
    center: DVec3,
    /// Unit view axes in model space: image right, image up, towards the eye.
    right: DVec3,
    up: DVec3,
    toward_eye: DVec3,
    /// Pixels per model unit.
    scale: f64,
    width: u32,
    height: u32,
}

impl Camera {
    /// The camera that shows all of `bbox` in a `width` × `height` image, from the fixed
    /// three-quarter front view, with +y up. Give every mesh of one comparison the same box
    /// (the original's) so that their pictures line up.
    pub fn framing(bbox: &Aabb, width: u32, height: u32) -> Camera {
        let toward_eye = VIEW_FROM.normalize();
        let right = DVec3::Y.cross(toward_eye).normalize();
        let up = toward_eye.cross(right);
        let center = bbox.center().as_dvec3();
        let (lo, hi) = (bbox.min.as_dvec3(), bbox.max.as_dvec3());
        let (mut half_w, mut half_h) = (0.0f64, 0.0f64);
        for i in 0..8 {
            let corner = DVec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            ) - center;
            half_w = half_w.max(corner.dot(right).abs());
            half_h = half_h.max(corner.dot(up).abs());
        }
        let usable = 1.0 - 2.0 * MARGIN;
        let fit = |pixels: u32, half: f64| {
            if half > 0.0 {
                usable * pixels as f64 / (2.0 * half)
            } else {
                f64::INFINITY
            }
        };
        let scale = fit(width, half_w).min(fit(height, half_h));
        Camera {
            center,
            right,
            up,
            toward_eye,
            // A box that is a single point shows as a point at the centre.
            scale: if scale.is_finite() { scale } else { 1.0 },
            width,
            height,
        }
    }

    /// The image size in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// `p` in image coordinates (x right, y down, pixel centres at half-integers, at
    /// `supersampling` times the image size) and its depth towards the eye.
    fn project(&self, p: DVec3, supersampling: f64) -> (DVec2, f64) {
        let d = p - self.center;
        let s = self.scale * supersampling;
        let x = self.width as f64 * supersampling / 2.0 + d.dot(self.right) * s;
        let y = self.height as f64 * supersampling / 2.0 - d.dot(self.up) * s;
        (DVec2::new(x, y), d.dot(self.toward_eye))
    }
}

/// How triangles are coloured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shading<'a> {
    /// One colour, lit per triangle: every facet shows.
    Flat,
    /// One value in [0, 1] per position (values outside are clamped, NaN shows grey),
    /// interpolated across each triangle, through [`color_map`], lit per triangle.
    Scalar(&'a [f32]),
}

/// How to render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Draw every triangle's edges. Default `false`.
    pub edges: bool,
    /// Samples per pixel along each axis. Default 2: four samples per pixel smooth the
    /// silhouettes and edges enough at the few hundred pixels a side-by-side picture has.
    pub supersampling: u32,
    /// The background, RGBA. Default opaque white.
    pub background: [u8; 4],
}

impl Default for RenderOptions {
    fn default() -> RenderOptions {
        RenderOptions {
            edges: false,
            supersampling: 2,
            background: [255, 255, 255, 255],
        }
    }
}

/// Renders `mesh` as `camera` sees it. Triangles are two-sided (scans are not always
/// consistently oriented), and a `Shading::Scalar` with the wrong length shows flat.
pub fn render(
    mesh: &Mesh,
    camera: &Camera,
    shading: Shading<'_>,
    options: &RenderOptions,
) -> RgbaImage {
    let ss = options.supersampling.max(1);
    let (w, h) = (camera.width * ss, camera.height * ss);
    let background = options.background.map(|c| c as f64 / 255.0);
    let mut color = vec![background; (w * h) as usize];
    let mut depth = vec![f64::NEG_INFINITY; (w * h) as usize];
    let values = match shading {
        Shading::Scalar(v) if v.len() == mesh.vertex_count() => Some(v),
        _ => None,
    };
    let light =
        (camera.right * LIGHT_FROM.x + camera.up * LIGHT_FROM.y + camera.toward_eye * LIGHT_FROM.z)
            .normalize();
    let edge_width = EDGE_WIDTH * ss as f64;
    let positions = mesh.positions();
    for (t, tri) in mesh.triangles().iter().enumerate() {
        let normal = mesh.face_cross(t).normalize_or_zero();
        if normal == DVec3::ZERO {
            continue;
        }
        let lit = AMBIENT + (1.0 - AMBIENT) * normal.dot(light).abs();
        let corners = tri.map(|i| camera.project(positions[i as usize].as_dvec3(), ss as f64));
        let [(a, za), (b, zb), (c, zc)] = corners;
        let area2 = (b - a).perp_dot(c - a);
        if area2 == 0.0 {
            continue;
        }
        // Distance in pixels from a point to side i (opposite corner i) is λ_i · |2A| / |side i|.
        let side = [(c - b).length(), (a - c).length(), (b - a).length()];
        let lo = a.min(b).min(c).max(DVec2::ZERO);
        let hi = a.max(b).max(c).min(DVec2::new(w as f64, h as f64));
        if lo.x >= hi.x || lo.y >= hi.y {
            continue;
        }
        for y in lo.y.floor() as u32..(hi.y.ceil() as u32).min(h) {
            for x in lo.x.floor() as u32..(hi.x.ceil() as u32).min(w) {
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
                let at = (y * w + x) as usize;
                if z <= depth[at] {
                    continue;
                }
                depth[at] = z;
                let base = match values {
                    Some(v) => {
                        let s = l[0] * v[tri[0] as usize] as f64
                            + l[1] * v[tri[1] as usize] as f64
                            + l[2] * v[tri[2] as usize] as f64;
                        color_map(s)
                    }
                    None => SURFACE,
                };
                let mut rgb = base.map(|c| c * lit);
                if options.edges {
                    let near = (0..3)
                        .map(|i| l[i] * area2.abs() / side[i])
                        .fold(f64::INFINITY, f64::min);
                    let cover = (1.0 - near / edge_width).clamp(0.0, 1.0);
                    for (c, e) in rgb.iter_mut().zip(EDGE) {
                        *c += (e - *c) * cover;
                    }
                }
                color[at] = [rgb[0], rgb[1], rgb[2], 1.0];
            }
        }
    }
    downsample(&color, camera.width, camera.height, ss)
}

/// Box-filters a `ss`-times supersampled image down to `width` × `height`.
fn downsample(color: &[[f64; 4]], width: u32, height: u32, ss: u32) -> RgbaImage {
    let mut pixels = Vec::with_capacity((width * height * 4) as usize);
    let n = (ss * ss) as f64;
    for y in 0..height {
        for x in 0..width {
            let mut sum = [0.0f64; 4];
            for sy in 0..ss {
                let row = ((y * ss + sy) * width * ss) as usize;
                for sx in 0..ss {
                    let c = color[row + (x * ss + sx) as usize];
                    for (s, c) in sum.iter_mut().zip(c) {
                        *s += c;
                    }
                }
            }
            pixels.extend(sum.map(|s| (s / n * 255.0).round().clamp(0.0, 255.0) as u8));
        }
    }
    RgbaImage {
        width,
        height,
        pixels,
    }
}

/// The colour of a scalar in [0, 1]: dark blue through teal, green and yellow to red, so that
/// low values read as quiet and high ones stand out warm. NaN is mid grey.
pub fn color_map(s: f64) -> [f64; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [0.19, 0.23, 0.56],
        [0.13, 0.52, 0.60],
        [0.45, 0.76, 0.36],
        [0.98, 0.80, 0.20],
        [0.86, 0.22, 0.16],
    ];
    if s.is_nan() {
        return [0.5; 3];
    }
    let t = s.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - i as f64;
    [0, 1, 2].map(|k| STOPS[i][k] + (STOPS[i + 1][k] - STOPS[i][k]) * f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use curvlod_mesh::{shapes, Vec3};

    fn pixel(image: &RgbaImage, x: u32, y: u32) -> [u8; 4] {
        let at = ((y * image.width + x) * 4) as usize;
        image.pixels[at..at + 4].try_into().unwrap()
    }

    fn covered(image: &RgbaImage) -> usize {
        image
            .pixels
            .chunks(4)
            .filter(|p| p != &[255, 255, 255, 255])
            .count()
    }

    #[test]
    fn a_sphere_fills_a_disc_in_the_middle_of_the_frame() {
        let sphere = shapes::icosphere(1.0, 3);
        let camera = Camera::framing(&sphere.bounding_box().unwrap(), 100, 100);
        let image = render(&sphere, &camera, Shading::Flat, &RenderOptions::default());
        assert_eq!(image.pixels.len(), 100 * 100 * 4);
        assert_ne!(pixel(&image, 50, 50), [255; 4]);
        assert_eq!(pixel(&image, 1, 1), [255; 4]);
        // The framed cube's projection is wider than the sphere's disc: the disc's diameter
        // is (1 − 2·margin)·100 px times the sphere's share of the cube's projected width.
        let share = covered(&image) as f64 / 10_000.0;
        assert!(share > 0.25 && share < 0.6, "{share}");
    }

    #[test]
    fn the_nearer_surface_hides_the_farther_one() {
        // Two parallel squares facing the camera's side; the near one is red in scalar mode.
        let near = VIEW_FROM.normalize().as_vec3() * 0.5;
        let square = |offset: Vec3| {
            [
                Vec3::new(-1.0, -1.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(-1.0, 1.0, 0.0),
            ]
            .map(|p| p + offset)
        };
        let mut positions = square(Vec3::ZERO).to_vec();
        positions.extend(square(near));
        // The near square first in one mesh and last in the other: order must not matter.
        for triangles in [
            vec![[4, 5, 6], [4, 6, 7], [0, 1, 2], [0, 2, 3]],
            vec![[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]],
        ] {
            let mesh = Mesh::from_triangles(positions.clone(), triangles).unwrap();
            let values = [0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0];
            let camera = Camera::framing(&mesh.bounding_box().unwrap(), 64, 64);
            let image = render(
                &mesh,
                &camera,
                Shading::Scalar(&values),
                &RenderOptions::default(),
            );
            let [r, g, b, a] = pixel(&image, 32, 32);
            assert!(r > 2 * g && r > 2 * b && a == 255, "{:?}", [r, g, b, a]);
        }
    }

    #[test]
    fn edges_darken_a_finely_split_surface_more_than_a_coarse_one() {
        let darkness = |n: usize| {
            let grid = shapes::grid(n, n);
            let camera = Camera::framing(&grid.bounding_box().unwrap(), 80, 80);
            let options = RenderOptions {
                edges: true,
                ..RenderOptions::default()
            };
            let image = render(&grid, &camera, Shading::Flat, &options);
            image
                .pixels
                .chunks(4)
                .map(|p| 255 - p[0] as u32)
                .sum::<u32>()
        };
        assert!(darkness(16) > darkness(2) + darkness(2) / 4);
    }

    #[test]
    fn the_colour_map_runs_from_blue_to_red_and_is_grey_for_nan() {
        let (low, high) = (color_map(0.0), color_map(1.0));
        assert!(low[2] > low[0] && high[0] > high[2]);
        assert_eq!(color_map(f64::NAN), [0.5; 3]);
        assert_eq!(color_map(-3.0), low);
    }
}
