//! A headless software rasteriser for [`Scene`]s: no GPU, no display.
//!
//! Triangles are projected through a pinhole (perspective) or orthographic [`Camera`],
//! filled by edge functions at pixel centres, depth-tested in a z-buffer, and shaded per
//! pixel by Lambert's law plus an ambient term, with perspective-correct interpolation of
//! the vertex normals. Lighting is two-sided (a normal facing away from the eye is flipped),
//! so open meshes and their inner sides still read. Anti-aliasing is optional: the picture is
//! rendered `supersample`² times larger and box-filtered down. Part colours are drawn
//! opaque; alpha is ignored here (the glTF export keeps it).
//!
//! The camera frame is OpenGL's: x right, y up, the camera looking along −z. Pixel (0, 0) is
//! the top-left corner; pixel (i, j) covers [i, i+1) × [j, j+1), so its centre is
//! (i + ½, j + ½). Views are named for an object frame with z up: `front` looks along +y,
//! `side` along −x, `top` down −z (with +y up in the picture), `iso` from (+1, −1, +1).

use super::{channel_u8, Rgba, Scene, SceneError};
use nalgebra::{Isometry3, Point3, Vector3};
use std::io::Write;
use std::path::Path;
use std::str::FromStr;

/// Largest width or height accepted (after supersampling): keeps a typo in `--size` from
/// asking for gigabytes.
pub const MAX_SIDE: u32 = 16384;

/// A named viewing direction, for an object frame with z up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum View {
    /// From (+1, −1, +1): front, right and above.
    #[default]
    Iso,
    /// From −y, looking along +y.
    Front,
    /// From +x, looking along −x.
    Side,
    /// From +z, looking down; +y is up in the picture.
    Top,
}

impl View {
    /// Unit direction from the target towards the eye, and the scene's up direction.
    pub fn eye_direction_and_up(self) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            View::Iso => (Vector3::new(1.0, -1.0, 1.0).normalize(), Vector3::z()),
            View::Front => (-Vector3::y(), Vector3::z()),
            View::Side => (Vector3::x(), Vector3::z()),
            View::Top => (Vector3::z(), Vector3::y()),
        }
    }
}

impl FromStr for View {
    type Err = SceneError;
    fn from_str(s: &str) -> Result<View, SceneError> {
        match s.to_ascii_lowercase().as_str() {
            "iso" => Ok(View::Iso),
            "front" => Ok(View::Front),
            "side" => Ok(View::Side),
            "top" => Ok(View::Top),
            _ => Err(SceneError::UnknownView(s.to_string())),
        }
    }
}

/// How camera coordinates become picture coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// Pinhole camera with the given full vertical field of view (radians).
    Perspective { fov_y: f64 },
    /// Parallel projection; the picture spans ±`half_height` metres vertically.
    Orthographic { half_height: f64 },
}

/// A camera: its pose and its projection. The picture's aspect ratio comes from the image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Camera ← scene.
    pub camera_from_scene: Isometry3<f64>,
    pub projection: Projection,
}

/// Distances closer than this to the eye (m) are behind the near plane and not drawn.
const NEAR: f64 = 1e-6;

impl Camera {
    /// A camera at `eye` looking at `target` with `up` pointing up in the picture.
    /// Falls back to another up vector when `up` is parallel to the viewing direction.
    pub fn look_at(
        eye: &Point3<f64>,
        target: &Point3<f64>,
        up: &Vector3<f64>,
        projection: Projection,
    ) -> Camera {
        let forward = target - eye;
        let up = if forward.cross(up).norm() > 1e-12 * forward.norm() * up.norm() {
            *up
        } else if forward.cross(&Vector3::y()).norm() > 1e-9 * forward.norm() {
            Vector3::y()
        } else {
            Vector3::x()
        };
        // nalgebra's look_at_rh is the view matrix: camera ← scene, looking along −z.
        Camera {
            camera_from_scene: Isometry3::look_at_rh(eye, target, &up),
            projection,
        }
    }

    /// A camera looking along `view` that frames the box `(lo, hi)` in a picture of aspect
    /// `width / height`, with the box's bounding sphere filling 90 % of the shorter side.
    /// `perspective` picks a 30° pinhole camera; otherwise orthographic.
    pub fn fit(
        bounds: (Point3<f64>, Point3<f64>),
        view: View,
        perspective: bool,
        aspect: f64,
    ) -> Camera {
        let (lo, hi) = bounds;
        let centre = nalgebra::center(&lo, &hi);
        let radius = (0.5 * (hi - lo).norm()).max(1e-9);
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let (dir, up) = view.eye_direction_and_up();
        let margin = 1.0 / 0.9;
        if perspective {
            let fov_y = 30f64.to_radians();
            let half_v = 0.5 * fov_y;
            let half_h = (half_v.tan() * aspect).atan();
            let distance = radius * margin / half_v.min(half_h).sin();
            let eye = centre + dir * distance;
            Camera::look_at(&eye, &centre, &up, Projection::Perspective { fov_y })
        } else {
            let half_height = radius * margin * (1.0 / aspect).max(1.0);
            let eye = centre + dir * (3.0 * radius);
            Camera::look_at(&eye, &centre, &up, Projection::Orthographic { half_height })
        }
    }

    /// The point `p` (scene frame) in a `width × height` picture: `[x, y, depth]` with x to
    /// the right and y down in pixels, and depth the distance in front of the eye along the
    /// viewing axis. `None` behind the near plane.
    pub fn project(&self, p: &Point3<f64>, width: u32, height: u32) -> Option<[f64; 3]> {
        let c = self.camera_from_scene * p;
        self.project_camera(&c, width, height)
    }

    fn project_camera(&self, c: &Point3<f64>, width: u32, height: u32) -> Option<[f64; 3]> {
        let depth = -c.z;
        let (w, h) = (f64::from(width), f64::from(height));
        let aspect = w / h;
        let (nx, ny) = match self.projection {
            Projection::Perspective { fov_y } => {
                if depth < NEAR {
                    return None;
                }
                let t = (0.5 * fov_y).tan();
                (c.x / (depth * t * aspect), c.y / (depth * t))
            }
            Projection::Orthographic { half_height } => {
                (c.x / (half_height * aspect), c.y / half_height)
            }
        };
        Some([0.5 * (nx + 1.0) * w, 0.5 * (1.0 - ny) * h, depth])
    }
}

/// Picture settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    pub width: u32,
    pub height: u32,
    /// Supersampling factor per axis (1 = none); 2–4 smooths the edges.
    pub supersample: u32,
    pub background: Rgba,
    /// Ambient share of the light, in [0, 1].
    pub ambient: f32,
    /// Direction towards the light in the camera frame (x right, y up, +z towards the
    /// viewer); the light moves with the camera so every view is lit from the front.
    pub light: Vector3<f64>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 800,
            height: 800,
            supersample: 2,
            background: [1.0, 1.0, 1.0, 1.0],
            ambient: 0.25,
            light: Vector3::new(-0.35, 0.5, 1.0),
        }
    }
}

/// An 8-bit RGBA picture, rows top to bottom.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    /// `width · height` pixels, row-major from the top-left.
    pub pixels: Vec<[u8; 4]>,
}

impl Image {
    /// A picture filled with `color`.
    pub fn filled(width: u32, height: u32, color: Rgba) -> Image {
        Image {
            width,
            height,
            pixels: vec![color.map(channel_u8); width as usize * height as usize],
        }
    }

    /// The pixel at column `x`, row `y`, or `None` outside.
    pub fn get(&self, x: u32, y: u32) -> Option<[u8; 4]> {
        if x < self.width && y < self.height {
            self.pixels
                .get(y as usize * self.width as usize + x as usize)
                .copied()
        } else {
            None
        }
    }

    /// Sets a pixel; outside the picture it does nothing.
    pub fn set(&mut self, x: i64, y: i64, color: [u8; 4]) {
        if x >= 0 && y >= 0 && x < i64::from(self.width) && y < i64::from(self.height) {
            let i = y as usize * self.width as usize + x as usize;
            if let Some(p) = self.pixels.get_mut(i) {
                *p = color;
            }
        }
    }

    /// Copies `other` with its top-left corner at (`x`, `y`), clipped to this picture.
    pub fn blit(&mut self, other: &Image, x: i64, y: i64) {
        for j in 0..other.height {
            for i in 0..other.width {
                if let Some(c) = other.get(i, j) {
                    self.set(x + i64::from(i), y + i64::from(j), c);
                }
            }
        }
    }

    /// The picture encoded as an 8-bit RGB PNG (it is always opaque).
    pub fn encode_png(&self) -> Result<Vec<u8>, SceneError> {
        let enc = |e: png::EncodingError| SceneError::Encode {
            what: "PNG",
            reason: e.to_string(),
        };
        let mut out = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut out, self.width, self.height);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header().map_err(enc)?;
            let rgb: Vec<u8> = self
                .pixels
                .iter()
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect();
            writer.write_image_data(&rgb).map_err(enc)?;
            writer.finish().map_err(enc)?;
        }
        Ok(out)
    }

    /// Writes the picture as a PNG file.
    pub fn write_png(&self, path: &Path) -> Result<(), SceneError> {
        let bytes = self.encode_png()?;
        let io = |source| SceneError::Io {
            path: path.to_path_buf(),
            source,
        };
        let mut file = std::fs::File::create(path).map_err(io)?;
        file.write_all(&bytes).map_err(io)?;
        file.flush().map_err(io)
    }

    /// Box-filters the picture down by `factor` per axis (the sizes must be multiples).
    fn downsample(&self, factor: u32) -> Image {
        if factor <= 1 {
            return self.clone();
        }
        let (w, h) = (self.width / factor, self.height / factor);
        let mut out = Image::filled(w, h, [0.0, 0.0, 0.0, 1.0]);
        let n = factor * factor;
        for y in 0..h {
            for x in 0..w {
                let mut sum = [0u32; 4];
                for j in 0..factor {
                    for i in 0..factor {
                        if let Some(p) = self.get(x * factor + i, y * factor + j) {
                            for (s, c) in sum.iter_mut().zip(p) {
                                *s += u32::from(c);
                            }
                        }
                    }
                }
                let avg = sum.map(|s| ((s + n / 2) / n) as u8);
                out.set(i64::from(x), i64::from(y), avg);
            }
        }
        out
    }
}

/// Checks a requested picture size.
pub fn check_size(width: u32, height: u32, supersample: u32) -> Result<(), SceneError> {
    let bad = |reason: &str| SceneError::InvalidImageSize {
        width,
        height,
        reason: reason.to_string(),
    };
    if width == 0 || height == 0 {
        return Err(bad("width and height must be positive"));
    }
    let ss = supersample.max(1);
    if width.saturating_mul(ss) > MAX_SIDE || height.saturating_mul(ss) > MAX_SIDE {
        return Err(bad(&format!(
            "a side times the supersampling ({ss}) exceeds {MAX_SIDE} pixels"
        )));
    }
    // Colour (4), depth (8) and x-ray owner (4) per supersampled pixel, and the colour of the
    // picture itself (4 per pixel): 4.3 GiB at the largest side.
    let (w, h) = (u64::from(width), u64::from(height));
    let sampled = w * u64::from(ss) * h * u64::from(ss);
    crate::budget::MemoryBudget::default().check(
        crate::budget::Site::Picture,
        sampled * 16 + w * h * 4,
        || format!("{width}×{height} pixels supersampled {ss}×"),
    )?;
    Ok(())
}

/// Renders `scene` through `camera`.
pub fn render(
    scene: &Scene,
    camera: &Camera,
    options: &RenderOptions,
) -> Result<Image, SceneError> {
    scene.validate()?;
    check_size(options.width, options.height, options.supersample)?;
    let ss = options.supersample.max(1);
    let (w, h) = (options.width * ss, options.height * ss);
    let mut target = Target {
        color: Image::filled(w, h, options.background),
        depth: vec![f64::INFINITY; w as usize * h as usize],
        ghost: vec![0; w as usize * h as usize],
    };
    let light = options
        .light
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::z);
    let ambient = options.ambient.clamp(0.0, 1.0);
    // Opaque parts first, then the x-ray parts, so these know what hides them.
    let order = scene
        .parts
        .iter()
        .enumerate()
        .filter(|(_, p)| !p.xray)
        .chain(scene.parts.iter().enumerate().filter(|(_, p)| p.xray));
    for (index, part) in order {
        let to_camera = camera.camera_from_scene * part.pose;
        let cam_points: Vec<Point3<f64>> =
            part.mesh.positions.iter().map(|p| to_camera * p).collect();
        let cam_normals: Vec<Vector3<f64>> = part
            .mesh
            .normals
            .iter()
            .map(|n| to_camera.rotation * n)
            .collect();
        let screen: Vec<Option<[f64; 3]>> = cam_points
            .iter()
            .map(|c| camera.project_camera(c, w, h))
            .collect();
        let shade = Shading {
            color: part.color,
            ambient,
            light,
            perspective: matches!(camera.projection, Projection::Perspective { .. }),
            xray: part.xray.then_some(index as u32 + 1),
        };
        for t in &part.mesh.triangles {
            let idx = t.map(|i| i as usize);
            // validate() guarantees the indices; `get` keeps this panic-free regardless.
            let Some([&Some(a), &Some(b), &Some(c)]) = corners(&screen, idx) else {
                continue; // a vertex is behind the near plane: not clipped, skipped
            };
            let (Some([pa, pb, pc]), Some([na, nb, nc])) =
                (corners(&cam_points, idx), corners(&cam_normals, idx))
            else {
                continue;
            };
            let face = (pb - pa).cross(&(pc - pa));
            target.triangle([a, b, c], [pa, pb, pc], [na, nb, nc], &face, &shade);
        }
    }
    Ok(target.color.downsample(ss))
}

/// The elements of `v` at a triangle's three corner indices; `None` if one is out of range.
fn corners<T>(v: &[T], [i, j, k]: [usize; 3]) -> Option<[&T; 3]> {
    Some([v.get(i)?, v.get(j)?, v.get(k)?])
}

struct Shading {
    color: Rgba,
    ambient: f32,
    light: Vector3<f64>,
    perspective: bool,
    /// `Some(part index + 1)` for an x-ray part: hidden pixels are blended, once per part.
    xray: Option<u32>,
}

struct Target {
    color: Image,
    depth: Vec<f64>,
    /// Per pixel, the x-ray part (index + 1) that last blended its ghost there, so a part's
    /// front and back faces do not blend twice; 0 = none.
    ghost: Vec<u32>,
}

impl Target {
    fn triangle(
        &mut self,
        s: [[f64; 3]; 3],
        p: [&Point3<f64>; 3],
        n: [&Vector3<f64>; 3],
        face: &Vector3<f64>,
        shade: &Shading,
    ) {
        let edge = |a: &[f64; 3], b: &[f64; 3], x: f64, y: f64| {
            (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
        };
        let area = edge(&s[0], &s[1], s[2][0], s[2][1]);
        if !area.is_finite() || area.abs() < 1e-12 {
            return;
        }
        let (w, h) = (f64::from(self.color.width), f64::from(self.color.height));
        let min_x = s.iter().map(|v| v[0]).fold(f64::INFINITY, f64::min);
        let max_x = s.iter().map(|v| v[0]).fold(f64::NEG_INFINITY, f64::max);
        let min_y = s.iter().map(|v| v[1]).fold(f64::INFINITY, f64::min);
        let max_y = s.iter().map(|v| v[1]).fold(f64::NEG_INFINITY, f64::max);
        // Pixels whose centres can fall inside, clamped to the picture.
        let x0 = (min_x - 0.5).ceil().max(0.0);
        let x1 = (max_x - 0.5).floor().min(w - 1.0);
        let y0 = (min_y - 0.5).ceil().max(0.0);
        let y1 = (max_y - 0.5).floor().min(h - 1.0);
        if x0 > x1 || y0 > y1 {
            return;
        }
        let inv_depth = s.map(|v| 1.0 / v[2]);
        let width = self.color.width as usize;
        for py in (y0 as u32)..=(y1 as u32) {
            let y = f64::from(py) + 0.5;
            for px in (x0 as u32)..=(x1 as u32) {
                let x = f64::from(px) + 0.5;
                // Screen-space barycentrics, positive inside for either winding.
                let b0 = edge(&s[1], &s[2], x, y) / area;
                let b1 = edge(&s[2], &s[0], x, y) / area;
                let b2 = edge(&s[0], &s[1], x, y) / area;
                if b0 < 0.0 || b1 < 0.0 || b2 < 0.0 {
                    continue;
                }
                // Perspective-correct weights: 1/depth is affine in screen space.
                let (depth, wts) = if shade.perspective {
                    let q = [b0 * inv_depth[0], b1 * inv_depth[1], b2 * inv_depth[2]];
                    let sum = q[0] + q[1] + q[2];
                    (1.0 / sum, [q[0] / sum, q[1] / sum, q[2] / sum])
                } else {
                    (b0 * s[0][2] + b1 * s[1][2] + b2 * s[2][2], [b0, b1, b2])
                };
                let i = py as usize * width + px as usize;
                let Some(zb) = self.depth.get_mut(i) else {
                    continue;
                };
                let hidden = depth.partial_cmp(zb) != Some(std::cmp::Ordering::Less);
                if hidden {
                    let Some(id) = shade.xray else { continue };
                    match self.ghost.get_mut(i) {
                        Some(g) if *g != id => *g = id,
                        _ => continue,
                    }
                } else {
                    *zb = depth;
                    if let (Some(id), Some(g)) = (shade.xray, self.ghost.get_mut(i)) {
                        *g = id; // its own hidden faces must not blend over it
                    }
                }
                let point = p[0].coords * wts[0] + p[1].coords * wts[1] + p[2].coords * wts[2];
                let to_eye = if shade.perspective {
                    -point
                } else {
                    Vector3::z()
                };
                let mut normal = n[0] * wts[0] + n[1] * wts[1] + n[2] * wts[2];
                if normal.norm_squared() < 1e-20 {
                    normal = *face;
                }
                let mut normal = normal.try_normalize(1e-30).unwrap_or_else(Vector3::z);
                if normal.dot(&to_eye) < 0.0 {
                    normal = -normal;
                }
                let lambert = normal.dot(&shade.light).max(0.0) as f32;
                let k = shade.ambient + (1.0 - shade.ambient) * lambert;
                let rgb = [
                    channel_u8(shade.color[0] * k),
                    channel_u8(shade.color[1] * k),
                    channel_u8(shade.color[2] * k),
                    255,
                ];
                if let Some(c) = self.color.pixels.get_mut(i) {
                    *c = if hidden {
                        // The x-ray ghost: half the marker over what hides it.
                        let mix = |a: u8, b: u8| (u16::from(a) + u16::from(b)).div_ceil(2) as u8;
                        [mix(c[0], rgb[0]), mix(c[1], rgb[1]), mix(c[2], rgb[2]), 255]
                    } else {
                        rgb
                    };
                }
            }
        }
    }
}
