//! The rasteriser against the camera model, computed analytically for spheres.

use graspdb_builder::scene::grid::{render_grid, GridOptions, Tile};
use graspdb_builder::scene::primitives::uv_sphere;
use graspdb_builder::scene::raster::{render, Camera, Image, Projection, RenderOptions, View};
use graspdb_builder::scene::{palette, Scene};
use nalgebra::{Isometry3, Point3, Vector3};
use std::f64::consts::PI;

const WHITE: [u8; 4] = [255, 255, 255, 255];

fn sphere_scene(centre: Point3<f64>, radius: f64) -> Scene {
    let mut s = Scene::new();
    s.add(
        "ball",
        uv_sphere(radius, 96, 64),
        palette::OBJECT,
        Isometry3::translation(centre.x, centre.y, centre.z),
    );
    s
}

/// Count and centroid (pixel centres) of the pixels that are not background.
fn coverage(img: &Image) -> (f64, f64, f64) {
    let (mut n, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for y in 0..img.height {
        for x in 0..img.width {
            if img.get(x, y) != Some(WHITE) {
                n += 1.0;
                sx += f64::from(x) + 0.5;
                sy += f64::from(y) + 0.5;
            }
        }
    }
    (n, sx / n, sy / n)
}

fn options(w: u32, h: u32) -> RenderOptions {
    RenderOptions {
        width: w,
        height: h,
        supersample: 1,
        ..RenderOptions::default()
    }
}

#[test]
fn orthographic_sphere_is_a_disc_of_the_predicted_centre_and_area() {
    // Front view: the camera looks along +y, x right, z up; the picture spans ±0.1 m
    // vertically and ±0.15 m horizontally (300×200 pixels, 1000 px/m).
    let (w, h) = (300u32, 200u32);
    let camera = Camera::look_at(
        &Point3::new(0.0, -1.0, 0.0),
        &Point3::origin(),
        &Vector3::z(),
        Projection::Orthographic { half_height: 0.1 },
    );
    let (c, r) = (Point3::new(0.04, 0.02, 0.03), 0.03);
    let img = render(&sphere_scene(c, r), &camera, &options(w, h)).unwrap();
    assert_eq!((img.width, img.height), (w, h));
    let (n, cx, cy) = coverage(&img);
    let ppm = f64::from(h) / 0.2;
    let expect_area = PI * (r * ppm).powi(2); // 2827 px
    assert!(
        (n - expect_area).abs() < 0.02 * expect_area,
        "{n} vs {expect_area}"
    );
    let (ex, ey) = (150.0 + c.x * ppm, 100.0 - c.z * ppm);
    assert!(
        (cx - ex).abs() < 0.5 && (cy - ey).abs() < 0.5,
        "({cx},{cy}) vs ({ex},{ey})"
    );
    // The projection agrees with the picture.
    let p = camera.project(&c, w, h).unwrap();
    assert!((p[0] - ex).abs() < 1e-9 && (p[1] - ey).abs() < 1e-9);
    assert!((p[2] - 1.02).abs() < 1e-9);
}

#[test]
fn perspective_sphere_on_the_axis_covers_the_predicted_cone() {
    // A sphere of radius r at distance d subtends a cone of half-angle asin(r/d); on the
    // image plane at focal length f (pixels) its silhouette is a circle of radius f·tan α.
    let (w, h) = (240u32, 240u32);
    let fov_y = 40f64.to_radians();
    let camera = Camera::look_at(
        &Point3::new(0.3, 0.3, 0.8),
        &Point3::new(0.3, 0.3, 0.0),
        &Vector3::y(),
        Projection::Perspective { fov_y },
    );
    let (d, r) = (0.8, 0.1);
    let img = render(
        &sphere_scene(Point3::new(0.3, 0.3, 0.0), r),
        &camera,
        &options(w, h),
    )
    .unwrap();
    let f = 0.5 * f64::from(h) / (0.5 * fov_y).tan();
    let alpha = (r / d).asin();
    let expect_area = PI * (f * alpha.tan()).powi(2);
    let (n, cx, cy) = coverage(&img);
    assert!(
        (n - expect_area).abs() < 0.02 * expect_area,
        "{n} vs {expect_area}"
    );
    assert!((cx - 120.0).abs() < 0.5 && (cy - 120.0).abs() < 0.5);
}

#[test]
fn the_nearer_part_hides_the_farther_one_and_shading_falls_off_towards_the_rim() {
    let camera = Camera::look_at(
        &Point3::new(0.0, -1.0, 0.0),
        &Point3::origin(),
        &Vector3::z(),
        Projection::Orthographic { half_height: 0.1 },
    );
    let mut scene = sphere_scene(Point3::new(0.0, 0.2, 0.0), 0.05); // farther, object colour
    scene.add(
        "near",
        uv_sphere(0.02, 32, 16),
        palette::HAND,
        Isometry3::translation(0.0, -0.2, 0.0),
    );
    let opts = RenderOptions {
        light: Vector3::z(), // head-on
        ambient: 0.2,
        ..options(200, 200)
    };
    let img = render(&scene, &camera, &opts).unwrap();
    let centre = img.get(100, 100).unwrap();
    // Head-on light on the facing pole: full hand colour.
    let expect = palette::HAND.map(|c| (c * 255.0).round() as u8);
    for k in 0..3 {
        assert!(
            (i32::from(centre[k]) - i32::from(expect[k])).abs() <= 3,
            "{centre:?}"
        );
    }
    // Outside the small sphere but inside the big one: the object, darker at the rim.
    let mid = img.get(100 + 30, 100).unwrap();
    let rim = img.get(100 + 48, 100).unwrap();
    assert!(mid[2] > mid[0], "object colour is bluish: {mid:?}");
    assert!(
        rim[2] < mid[2],
        "Lambert falls off towards the rim: {rim:?} vs {mid:?}"
    );
}

#[test]
fn fitted_cameras_keep_the_scene_inside_the_picture_for_every_view() {
    let scene = sphere_scene(Point3::new(0.3, -0.1, 0.5), 0.07);
    let bounds = scene.bounds().unwrap();
    for view in [View::Iso, View::Front, View::Side, View::Top] {
        for perspective in [false, true] {
            for (w, h) in [(320u32, 200u32), (200, 320)] {
                let camera = Camera::fit(bounds, view, perspective, f64::from(w) / f64::from(h));
                let img = render(&scene, &camera, &options(w, h)).unwrap();
                let (n, cx, cy) = coverage(&img);
                assert!(n > 0.05 * f64::from(w * h), "{view:?} {perspective}: {n}");
                // Centred, and no coloured pixel touches the border.
                assert!(
                    (cx - f64::from(w) / 2.0).abs() < 2.0 && (cy - f64::from(h) / 2.0).abs() < 2.0
                );
                for x in 0..w {
                    assert_eq!(img.get(x, 0), Some(WHITE));
                    assert_eq!(img.get(x, h - 1), Some(WHITE));
                }
                for y in 0..h {
                    assert_eq!(img.get(0, y), Some(WHITE));
                    assert_eq!(img.get(w - 1, y), Some(WHITE));
                }
            }
        }
    }
}

#[test]
fn png_round_trip_has_the_requested_size_and_is_not_blank() {
    let scene = sphere_scene(Point3::origin(), 0.1);
    let camera = Camera::fit(scene.bounds().unwrap(), View::Iso, true, 1.5);
    let img = render(
        &scene,
        &camera,
        &RenderOptions {
            width: 150,
            height: 100,
            supersample: 3,
            ..RenderOptions::default()
        },
    )
    .unwrap();
    let bytes = img.encode_png().unwrap();
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (150, 100));
    let pixels = &buf[..info.buffer_size()];
    let distinct: std::collections::BTreeSet<&[u8]> = pixels.chunks(3).collect();
    assert!(
        distinct.len() > 20,
        "shaded, antialiased: {} colours",
        distinct.len()
    );
}

#[test]
fn grid_tiles_are_laid_out_with_captions() {
    let tiles: Vec<Tile> = (0..5)
        .map(|i| Tile {
            scene: sphere_scene(Point3::new(i as f64, 0.0, 0.0), 0.1),
            caption: vec![format!("#{} Ds 0.{i}", i + 1), "ε 0.01".into()],
        })
        .collect();
    let img = render_grid(
        &tiles,
        &GridOptions {
            render: options(600, 400),
            view: View::Front,
            perspective: false,
            columns: None,
        },
    )
    .unwrap();
    assert_eq!((img.width, img.height), (600, 400));
    // 3×2 tiles of 200×200; each of the five has object pixels near its own centre, the
    // sixth is empty.
    for k in 0..6u32 {
        let (x0, y0) = ((k % 3) * 200, (k / 3) * 200);
        let mut n = 0;
        for y in y0 + 2..y0 + 198 {
            for x in x0 + 2..x0 + 198 {
                let p = img.get(x, y).unwrap();
                if u16::from(p[2]) > u16::from(p[0]) + 20 {
                    n += 1; // bluish object pixel
                }
            }
        }
        if k < 5 {
            assert!(n > 2000, "tile {k}: {n}");
        } else {
            assert_eq!(n, 0);
        }
    }
    // Caption ink (dark grey) lies in the strip under each picture.
    let dark = |p: [u8; 4]| p == [30, 30, 30, 255]; // the caption ink
    let ink_rows: Vec<u32> = (0..200)
        .filter(|&y| (0..200).any(|x| dark(img.get(x, y).unwrap())))
        .collect();
    assert!(
        !ink_rows.is_empty() && *ink_rows.first().unwrap() > 140,
        "{ink_rows:?}"
    );
    if let Ok(dir) = std::env::var("GRASPDB_SCENE_OUT") {
        img.write_png(&std::path::Path::new(&dir).join("grid.png"))
            .unwrap();
    }
}

/// Regression: a caption whose first line was too wide for the tile's text size came out in
/// two sizes (the long line shrunk, the short one not). Every line of a tile now shares the
/// largest size at which all of them fit.
#[test]
fn caption_lines_of_a_tile_share_one_text_size() {
    // 26 digits: at the 320 × 340 tile's size 3 (18 px per glyph) they do not fit in 320 px,
    // at size 2 (12 px) they do. Digits fill the whole 7-row glyph box, so the ink height of
    // a line is 7 × size.
    let tiles = vec![Tile {
        scene: sphere_scene(Point3::origin(), 0.1),
        caption: vec!["12345678901234567890123456".into(), "1".into()],
    }];
    let img = render_grid(
        &tiles,
        &GridOptions {
            render: options(320, 340),
            view: View::Front,
            perspective: false,
            columns: None,
        },
    )
    .unwrap();
    let dark = |p: [u8; 4]| p == [30, 30, 30, 255];
    let ink_rows: Vec<u32> = (0..340)
        .filter(|&y| (0..320).any(|x| dark(img.get(x, y).unwrap())))
        .collect();
    // Contiguous runs of inked rows: one per caption line.
    let mut runs: Vec<(u32, u32)> = Vec::new();
    for y in ink_rows {
        match runs.last_mut() {
            Some((_, end)) if *end + 1 == y => *end = y,
            _ => runs.push((y, y)),
        }
    }
    let heights: Vec<u32> = runs.iter().map(|(a, b)| b - a + 1).collect();
    assert_eq!(heights, vec![14, 14], "two lines at size 2: {runs:?}");
}

/// Contact markers are x-ray parts: where a nearer part hides them they are blended half and
/// half over it (so an enveloping hand does not hide its contacts), where nothing hides them
/// they are drawn as usual, and an ordinary part hidden the same way leaves no trace.
#[test]
fn hidden_contact_markers_show_through_at_half_strength() {
    // Full ambient light: every pixel of a part is exactly its colour, whatever its normal.
    let opts = RenderOptions {
        ambient: 1.0,
        ..options(200, 200)
    };
    let camera = Camera::fit(
        (Point3::new(-0.1, -0.1, -0.1), Point3::new(0.1, 0.1, 0.1)),
        View::Front,
        false,
        1.0,
    );
    let wall = [0.2f32, 0.4, 0.6, 1.0];
    let marker = [1.0f32, 0.8, 0.0, 1.0];
    let build = |xray: bool| {
        let mut s = Scene::new();
        // A ball in front (towards the camera, −y for the front view) and a marker ball
        // behind it, straddling its rim on the right so part of it is not hidden.
        s.add(
            "wall",
            uv_sphere(0.05, 48, 32),
            wall,
            Isometry3::translation(0.0, -0.05, 0.0),
        );
        let k = s.add(
            "marker",
            uv_sphere(0.02, 24, 16),
            marker,
            Isometry3::translation(0.05, 0.05, 0.0),
        );
        s.parts[k].xray = xray;
        s
    };
    let px = |c: [f32; 4]| c.map(|v| (v * 255.0).round() as u8);
    let (w, m) = (px(wall), px(marker));
    let ghost = [0, 1, 2].map(|k| (u16::from(w[k]) + u16::from(m[k])).div_ceil(2) as u8);
    let project = |p: Point3<f64>| camera.project(&p, 200, 200).unwrap();
    // Hidden: the marker's left edge region, inside the wall's disc.
    let hidden = project(Point3::new(0.04, 0.05, 0.0));
    // Not hidden: the marker's right side, outside the wall's disc (r 0.05).
    let open = project(Point3::new(0.065, 0.05, 0.0));
    let at = |img: &Image, s: [f64; 3]| img.get(s[0] as u32, s[1] as u32).unwrap();

    let img = render(&build(true), &camera, &opts).unwrap();
    assert_eq!(at(&img, hidden), [ghost[0], ghost[1], ghost[2], 255]);
    assert_eq!(at(&img, open), [m[0], m[1], m[2], 255]);

    let img = render(&build(false), &camera, &opts).unwrap();
    assert_eq!(at(&img, hidden), [w[0], w[1], w[2], 255]);
    assert_eq!(at(&img, open), [m[0], m[1], m[2], 255]);
}

#[test]
fn add_contacts_marks_its_markers_xray_and_nothing_else() {
    let mut s = sphere_scene(Point3::origin(), 0.05);
    s.add_contacts(
        "",
        &[graspdb_builder::scene::ContactMarker {
            point: Point3::new(0.05, 0.0, 0.0),
            normal: Vector3::x(),
        }],
        graspdb_builder::scene::ContactStyle::for_extent(0.1),
    );
    let flags: Vec<(&str, bool)> = s.parts.iter().map(|p| (p.name.as_str(), p.xray)).collect();
    assert_eq!(
        flags,
        vec![("ball", false), ("contact_0", true), ("normal_0", true)]
    );
}
