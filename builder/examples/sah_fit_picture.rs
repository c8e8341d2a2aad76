//! The picture of docs/img/sah_fit_over_laas_links.png: the SAH's fitted superellipsoids
//! (`data/hands/sah.toml`, at q = 0) over the LAAS Move3D link meshes they were fitted to
//! (`../shared/data/hands/sah_laas_move3d/links/*.off`, which are posed at q = 0). Top row from
//! the palmar side, bottom row from the thumb's side; left the link meshes alone, middle the
//! bodies alone, right both, where grey shows the mesh outside the bodies and orange the bodies
//! outside the mesh.
//!
//! `cargo run --release -p graspdb-builder --example sah_fit_picture -- docs/img/sah_fit_over_laas_links.png`

use graspdb_builder::scene::grid::{render_grid, GridOptions, Tile};
use graspdb_builder::scene::raster::{RenderOptions, View};
use graspdb_builder::scene::{hand_body_mesh, palette, HandBody, Scene};
use nalgebra::{Isometry3, Vector3};

mod support;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = support::first_arg_or("docs/img/sah_fit_over_laas_links.png");
    let (dir, kin) = support::sah_and_laas_links(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../data/hands/sah.toml"
    ))?;

    let mut links = Vec::new();
    for entry in std::fs::read_dir(&dir)? {
        let file = entry?.path();
        if file.extension().is_some_and(|e| e == "off") {
            links.push(graspdb_builder::mesh::io::load_mesh(&file)?.mesh);
        }
    }
    let bodies: Vec<HandBody> = kin
        .bodies(&vec![0.0; kin.joint_count()])
        .into_iter()
        .map(|b| HandBody {
            pose: b.pose,
            semi_axes: b.shape.semi_axes,
            exponents: b.shape.exponents,
        })
        .collect();
    let fitted = hand_body_mesh(&bodies);

    // Hand frame (fingers +y, palmar −z) → a z-up scene with the palm towards the front
    // camera (−y); the bottom row turns it a quarter so the thumb's side faces the camera.
    let palmar = Isometry3::rotation(Vector3::z() * std::f64::consts::PI)
        * Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
    let side = Isometry3::rotation(Vector3::z() * -std::f64::consts::FRAC_PI_2) * palmar;
    let grey = [0.62, 0.64, 0.68, 1.0];
    let mut tiles = Vec::new();
    for (view, pose) in [("palmar side", palmar), ("thumb side", side)] {
        let scene = |meshes: bool, fit: bool| {
            let mut s = Scene::new();
            if meshes {
                for (i, m) in links.iter().enumerate() {
                    s.add(format!("laas_{i}"), m.clone(), grey, pose);
                }
            }
            if fit {
                s.add("fitted", fitted.clone(), palette::HAND, pose);
            }
            s
        };
        for (meshes, fit, what) in [
            (true, false, "LAAS link meshes"),
            (false, true, "fitted bodies"),
            (true, true, "both"),
        ] {
            tiles.push(Tile {
                scene: scene(meshes, fit),
                caption: vec![format!("{what}, {view}")],
            });
        }
    }
    let options = GridOptions {
        render: RenderOptions {
            width: 960,
            height: 800,
            ..RenderOptions::default()
        },
        view: View::Front,
        perspective: false,
        columns: Some(3),
    };
    render_grid(&tiles, &options)?.write_png(std::path::Path::new(&out))?;
    println!(
        "wrote {out}: {} bodies over {} link meshes",
        bodies.len(),
        links.len()
    );
    Ok(())
}
