//! Why the SAH hand patch is (or is not) a saddle: a table of the hand patch's κmin, κmax, Si
//! and principal directions for each preshape, against the anchor, R and the hand-mesh spacing,
//! with per-circle diagnostics and quadric refits on the inner circles only.
//!
//! Directions are given relative to the middle finger's middle phalanx (the contact link):
//! `along` is the phalanx axis (link +y, the direction of the curl), `across` is the flexion
//! axis (link −x, across the finger, from ring to fore side). `|λmin·along|` near 1 means the
//! κmin direction runs along the finger.
//!
//! Per circle m (radius R·m/M): `palmar` is the fraction of circle points whose outward hand
//! normal is within 45° of the anchor's palmar direction, `back` the fraction facing away from it
//! (dot < 0), `lat` the largest lateral distance of a circle point from the contact phalanx's
//! mid-plane (|d·across|, mm; the phalanx half-width is 15.5 mm, the next finger's mid-plane is
//! at 40 mm), and `nv` the mean normal variation n_{m,k}·n.
//!
//! `cargo run --release -p graspdb-builder --example hand_patch_report [hand.toml]`
//! (default `data/hands/sah.toml`, run from the workspace root).

use graspdb_builder::descriptor::patch::{describe_patch, DescribedPatch, DescriptorParams};
use graspdb_builder::descriptor::quadric::{Curvatures, Quadric};
use graspdb_builder::descriptor::shape_index::shape_index;
use graspdb_builder::geodesic::{FastMarching, MeshTopology};
use graspdb_builder::hand::contact_zone::anchor;
use graspdb_builder::hand::hand_mesh::{hand_mesh, HandMesh};
use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::hand::superellipsoid::PosedSuperellipsoid;
use graspdb_schema::HandModel;
use nalgebra::{Unit, Vector3};
use std::collections::BTreeMap;

type BoxError = Box<dyn std::error::Error>;

/// The contact link's axes in the root frame: (along the phalanx, across it, palmar).
fn link_axes(
    kin: &HandKinematics,
    joints: &[f64],
) -> (Vector3<f64>, Vector3<f64>, Unit<Vector3<f64>>) {
    let cz = &kin.model().contact_zone;
    let pose = kin
        .link_index(&cz.link)
        .and_then(|i| kin.link_poses(joints).get(i).copied())
        .unwrap_or_else(nalgebra::Isometry3::identity);
    let (_, palmar) = anchor(kin, joints);
    (
        pose.rotation * Vector3::y(),
        pose.rotation * -Vector3::x(),
        palmar,
    )
}

/// Quadric refit on circles `0..upto` in the descriptor's own frame.
fn refit(d: &DescribedPatch, upto: usize, radius: f64) -> Option<Curvatures> {
    let p = d.descriptor.position;
    let f = d.descriptor.frame;
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let pts = d.circles.points.iter().take(upto).flatten().map(|q| {
        let r = [q.x - p[0], q.y - p[1], q.z - p[2]];
        [dot(r, f[0]), dot(r, f[1]), dot(r, f[2])]
    });
    let scale = radius * upto as f64 / d.circles.points.len().max(1) as f64;
    Quadric::fit(pts, scale).map(|q| Curvatures::from_quadric(&q, scale))
}

struct Row {
    label: String,
    described: DescribedPatch,
    along: Vector3<f64>,
    across: Vector3<f64>,
    palmar: Unit<Vector3<f64>>,
    radius: f64,
    /// The hand's posed bodies, with their link names, to say which link a circle point is on.
    bodies: Vec<(String, PosedSuperellipsoid)>,
}

fn describe(
    kin: &HandKinematics,
    joints: &[f64],
    mesh: &HandMesh,
    radius: f64,
    label: String,
) -> Result<Row, BoxError> {
    let topo = MeshTopology::new(&mesh.mesh);
    let mut fm = FastMarching::new(mesh.mesh.vertex_count());
    let params = DescriptorParams {
        radius,
        circles: 8,
        points: 50,
    };
    let described = describe_patch(
        &mesh.mesh,
        &topo,
        &mut fm,
        mesh.contact_vertex,
        &params,
        true,
    )?;
    let (along, across, palmar) = link_axes(kin, joints);
    let bodies = kin
        .bodies(joints)
        .iter()
        .map(|b| {
            let name = kin
                .model()
                .links
                .get(b.link as usize)
                .map(|l| l.name.clone())
                .unwrap_or_default();
            (name, PosedSuperellipsoid::new(&b.shape, &b.pose))
        })
        .collect();
    Ok(Row {
        label,
        described,
        along,
        across,
        palmar,
        radius,
        bodies,
    })
}

fn print_row(r: &Row) {
    let d = &r.described.descriptor;
    let v = |a: [f64; 3]| Vector3::new(a[0], a[1], a[2]);
    let lmin = v(d.frame[0]);
    let n = v(d.frame[2]);
    let inner = |m| {
        refit(&r.described, m, r.radius)
            .map(|c| format!("{:+.2}", shape_index(&c)))
            .unwrap_or_else(|| "  -  ".into())
    };
    println!(
        "{:<34} κmin {:+7.1} κmax {:+7.1} (1/m)  Si {:+.3}  |λmin·along| {:.2} |λmin·across| {:.2}  n·palmar {:+.2}  Si(inner 2/4/6 of 8) {} {} {}",
        r.label,
        d.kappa_min,
        d.kappa_max,
        d.shape_index,
        lmin.dot(&r.along).abs(),
        lmin.dot(&r.across).abs(),
        n.dot(&r.palmar),
        inner(2),
        inner(4),
        inner(6),
    );
}

fn print_circles(r: &Row) {
    let d = &r.described.descriptor;
    let c = v3(d.position);
    let n = v3(d.frame[2]);
    println!("    circle  r(mm)  palmar  back  lat(mm)  nv     complete  links (nearest body)");
    for (m, (pts, nrm)) in r
        .described
        .circles
        .points
        .iter()
        .zip(&r.described.circles.normals)
        .enumerate()
    {
        let k = pts.len().max(1) as f64;
        // The circle normals are negated (inward); the outward normal is −x.
        let palmar = nrm.iter().filter(|x| -x.dot(&r.palmar) >= 0.7).count() as f64 / k;
        let back = nrm.iter().filter(|x| -x.dot(&r.palmar) < 0.0).count() as f64 / k;
        let lat = pts
            .iter()
            .map(|q| (q.coords - c).dot(&r.across).abs())
            .fold(0.0, f64::max);
        let nv = nrm.iter().map(|x| x.dot(&n)).sum::<f64>() / k;
        let mut links: BTreeMap<&str, usize> = BTreeMap::new();
        for q in pts {
            let nearest = r
                .bodies
                .iter()
                .map(|(name, b)| (name.as_str(), b.radial_distance(q).abs()))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((name, _)) = nearest {
                *links.entry(name).or_default() += 1;
            }
        }
        println!(
            "    {:>6}  {:5.1}  {:6.2}  {:4.2}  {:7.1}  {:+.3}  {:<8}  {:?}",
            m + 1,
            1e3 * r.described.circles.radii.get(m).copied().unwrap_or(0.0),
            palmar,
            back,
            1e3 * lat,
            nv,
            r.described
                .circles
                .complete
                .get(m)
                .copied()
                .unwrap_or(false),
            links
        );
    }
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

fn main() -> Result<(), BoxError> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "data/hands/sah.toml".to_string());
    let model = HandModel::from_toml_str(&std::fs::read_to_string(&path)?, &path)?;
    let kin = HandKinematics::new(&model)?;
    let spacing = 0.0022;

    println!("== each preshape, anchor = hand file's, R = 30 mm, spacing 2.2 mm");
    let mut base_rows = Vec::new();
    for ps in &model.preshapes {
        let joints = kin.preshape(&ps.name)?;
        let mesh = hand_mesh(&kin, &joints, spacing)?;
        let row = describe(&kin, &joints, &mesh, 0.030, ps.name.clone())?;
        print_row(&row);
        base_rows.push(row);
    }
    // The same preshapes with the thumb swung back into the palm plane and straightened: the
    // middle finger is unchanged, so any difference is the thumb's share of the patch.
    for name in ["paper_closed", "cylindrical"] {
        let mut joints = kin.preshape(name)?;
        for j in ["thumb_rot", "thumb_prox", "thumb_mid"] {
            if let Some(slot) = kin.joint_index(j).and_then(|i| joints.get_mut(i)) {
                *slot = 0.0;
            }
        }
        kin.apply_couplings(&mut joints);
        let mesh = hand_mesh(&kin, &joints, spacing)?;
        let row = describe(&kin, &joints, &mesh, 0.030, format!("{name}, thumb away"))?;
        print_row(&row);
        base_rows.push(row);
    }
    for row in &base_rows {
        println!("-- circles of {}", row.label);
        print_circles(row);
    }

    // Does the opposed thumb overlap the middle finger? Volume common to a thumb body and a
    // middle-finger body, on a 0.5 mm grid over the thumb body's bounding box.
    println!("\n== thumb ∩ middle finger (bodies' common volume, 0.5 mm grid)");
    for ps in &model.preshapes {
        let joints = kin.preshape(&ps.name)?;
        let named: Vec<(String, PosedSuperellipsoid)> = kin
            .bodies(&joints)
            .iter()
            .map(|b| {
                let name = kin
                    .model()
                    .links
                    .get(b.link as usize)
                    .map(|l| l.name.clone())
                    .unwrap_or_default();
                (name, PosedSuperellipsoid::new(&b.shape, &b.pose))
            })
            .collect();
        let h = 0.0005;
        let mut common = 0usize;
        let mut pairs: BTreeMap<(String, String), usize> = BTreeMap::new();
        for (tn, t) in named.iter().filter(|(n, _)| n.starts_with("thumb")) {
            let (lo, hi) = t.aabb();
            let steps = |a: f64, b: f64| ((b - a) / h).ceil().max(0.0) as usize;
            for i in 0..steps(lo.x, hi.x) {
                for j in 0..steps(lo.y, hi.y) {
                    for k in 0..steps(lo.z, hi.z) {
                        let q = nalgebra::Point3::new(
                            lo.x + h * i as f64,
                            lo.y + h * j as f64,
                            lo.z + h * k as f64,
                        );
                        if !t.contains(&q) {
                            continue;
                        }
                        let hit = named
                            .iter()
                            .find(|(n, b)| n.starts_with("middle") && b.contains(&q));
                        if let Some((mn, _)) = hit {
                            common += 1;
                            *pairs.entry((tn.clone(), mn.clone())).or_default() += 1;
                        }
                    }
                }
            }
        }
        let cm3 = |c: usize| c as f64 * h * h * h * 1e6;
        let detail: Vec<String> = pairs
            .iter()
            .map(|((a, b), c)| format!("{a}∩{b} {:.2}", cm3(*c)))
            .collect();
        println!(
            "{:<16} {:.2} cm³  {}",
            ps.name,
            cm3(common),
            detail.join(", ")
        );
    }

    let preshapes = ["paper_closed", "paper_open"];
    println!("\n== R = 20 / 30 / 40 mm (spacing 2.2 mm, anchor = hand file's)");
    for name in preshapes {
        let joints = kin.preshape(name)?;
        let mesh = hand_mesh(&kin, &joints, spacing)?;
        for radius in [0.020, 0.030, 0.040] {
            let row = describe(
                &kin,
                &joints,
                &mesh,
                radius,
                format!("{name} R {:.0} mm", radius * 1e3),
            )?;
            print_row(&row);
        }
    }

    println!("\n== hand-mesh spacing (R = 30 mm, anchor = hand file's)");
    for name in preshapes {
        let joints = kin.preshape(name)?;
        for s in [0.0030, 0.0022, 0.0016] {
            let mesh = hand_mesh(&kin, &joints, s)?;
            let row = describe(
                &kin,
                &joints,
                &mesh,
                0.030,
                format!(
                    "{name} h {:.1} mm ({} v)",
                    s * 1e3,
                    mesh.mesh.vertex_count()
                ),
            )?;
            print_row(&row);
        }
    }

    println!("\n== anchor (R = 30 mm, spacing 2.2 mm)");
    let anchors: [(&str, [f64; 3]); 6] = [
        ("middle_middle", [0.0, 0.005, 0.002]),
        ("middle_middle", [0.0, 0.015, 0.002]),
        ("middle_middle", [0.0, 0.025, 0.002]),
        ("middle_proximal", [0.0, 0.0348, 0.0035]),
        ("middle_proximal", [0.0, 0.055, 0.0035]),
        ("middle_distal", [0.0, 0.0085, 0.0015]),
    ];
    for name in preshapes {
        for (link, point) in anchors {
            let mut m = model.clone();
            m.contact_zone.link = link.to_string();
            m.contact_zone.point = point;
            let k = HandKinematics::new(&m)?;
            let joints = k.preshape(name)?;
            let mesh = hand_mesh(&k, &joints, spacing)?;
            let row = describe(
                &k,
                &joints,
                &mesh,
                0.030,
                format!("{name} {link} y {:.1} mm", point[1] * 1e3),
            )?;
            print_row(&row);
        }
    }
    Ok(())
}
