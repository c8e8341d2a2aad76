//! Fits superellipsoids to each LAAS Move3D link mesh of the SAH
//! (`../shared/data/hands/sah_laas_move3d/links/*.off`) and prints the `[[links]]` entries
//! of `data/hands/sah.toml`, which were made with it.
//!
//! The meshes are in the hand root frame at the zero configuration, so each mesh is taken
//! into its link's frame by the forward kinematics of the hand file at q = 0. Its convex hull
//! (the phalanx meshes are open shells, whose inside is undefined) is fitted by the builder's
//! `hand::fitting::fit_link` (least squares on the inside-outside function, split into at most
//! `MAX_BODIES` bodies when one fits poorly). Prints the volume IoU against the hull and the
//! largest surface distance of each fit.
//!
//! `cargo run --release -p graspdb-builder --example fit_sah_links -- data/hands/sah.toml`

use graspdb_builder::collision::convert;
use graspdb_builder::hand::fitting::{fit_link, FitOptions, LinkGeometry};
use nalgebra::Point3;

mod support;

/// Most bodies per link mesh.
const MAX_BODIES: usize = 3;

/// (mesh stem, link it belongs to).
const LINKS: &[(&str, &str)] = &[
    ("palm", "palm"),
    ("palmBase", "palm"),
    ("thumbBase", "thumb_metacarpal"),
    ("thumbFingerBase", "thumb_base"),
    ("thumbFingerPhaProx", "thumb_proximal"),
    ("thumbFingerPhaMid", "thumb_middle"),
    ("thumbFingerPhaDist", "thumb_distal"),
    ("foreFingerBase", "fore_base"),
    ("foreFingerPhaProx", "fore_proximal"),
    ("foreFingerPhaMid", "fore_middle"),
    ("foreFingerPhaDist", "fore_distal"),
    ("middleFingerBase", "middle_base"),
    ("middleFingerPhaProx", "middle_proximal"),
    ("middleFingerPhaMid", "middle_middle"),
    ("middleFingerPhaDist", "middle_distal"),
    ("ringFingerBase", "ring_base"),
    ("ringFingerPhaProx", "ring_proximal"),
    ("ringFingerPhaMid", "ring_middle"),
    ("ringFingerPhaDist", "ring_distal"),
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (dir, kin) = support::sah_and_laas_links(&support::first_arg_or("data/hands/sah.toml"))?;
    let poses = kin.link_poses(&vec![0.0; kin.joint_count()]);
    let opts = FitOptions {
        max_bodies: MAX_BODIES,
        ..FitOptions::default()
    };
    let mut last_link = "";
    for &(stem, link) in LINKS {
        let li = kin.link_index(link).ok_or(format!("no link {link}"))?;
        let file = dir.join(format!("SAHandRight_{stem}.off"));
        let mesh = graspdb_builder::mesh::io::load_mesh(&file)?.mesh;
        let to_link = poses[li].inverse();
        let pts: Vec<Point3<f64>> = mesh.positions.iter().map(|p| to_link * p).collect();
        // The phalanx meshes are open shells (600–1100 boundary edges each), so their inside is
        // not defined; their convex hull is closed and, for these near-convex parts, close.
        let parry: Vec<_> = pts.iter().map(convert::point_to_parry).collect();
        let (hull, triangles) = parry3d_f64::transformation::convex_hull(&parry);
        let hull = hull.into_iter().map(convert::point_from_parry).collect();
        let (bodies, report) = fit_link(&LinkGeometry::from_mesh(hull, triangles), &opts)?;
        if link != last_link {
            println!("[[links]]\nname = \"{link}\"");
            last_link = link;
        }
        for b in bodies {
            let t = b.pose.translation;
            let r = b.pose.rotation;
            println!(
                "[[links.bodies]] # SAHandRight_{stem}.off: IoU {:.3}, largest surface distance {:.1} mm",
                report.volume_iou,
                report.max_surface_distance * 1e3
            );
            println!(
                "semi_axes = [{:.4}, {:.4}, {:.4}]",
                b.semi_axes[0], b.semi_axes[1], b.semi_axes[2]
            );
            println!("exponents = [{:.3}, {:.3}]", b.exponents[0], b.exponents[1]);
            println!(
                "pose = {{ translation = [{:.5}, {:.5}, {:.5}], rotation = [{:.6}, {:.6}, {:.6}, {:.6}] }}",
                t[0], t[1], t[2], r[0], r[1], r[2], r[3]
            );
        }
        println!();
    }
    Ok(())
}
