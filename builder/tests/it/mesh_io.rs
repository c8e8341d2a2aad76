//! Mesh input: every format on analytic shapes, every shared test mesh against SOURCES.md,
//! and the broken-input suite (each error names the file and the reason).

use std::path::Path;

use crate::binary_ply;
use graspdb_builder::mesh::cleanup::clean;
use graspdb_builder::mesh::io::{
    load_mesh, load_mesh_bytes, parse_raw, LoadedMesh, MeshError, MeshErrorKind as Kind,
    MeshFormat, RawMesh,
};
use graspdb_builder::mesh::ply_write::{write_ply, write_ply_to, write_ply_with, PlyOptions};
use graspdb_builder::mesh::scale::{longest_side, scale_to_longest_side};
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_fixtures::shared_data::shared_data_dir;
use nalgebra::Point3;

// ---------------------------------------------------------------- analytic unit cube

const CUBE_V: [[f64; 3]; 8] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [1.0, 0.0, 1.0],
    [1.0, 1.0, 1.0],
    [0.0, 1.0, 1.0],
];
/// Outward quads of the unit cube.
const CUBE_Q: [[u32; 4]; 6] = [
    [0, 3, 2, 1],
    [4, 5, 6, 7],
    [0, 1, 5, 4],
    [2, 3, 7, 6],
    [1, 2, 6, 5],
    [0, 4, 7, 3],
];

fn cube_tris() -> Vec<[u32; 3]> {
    CUBE_Q
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect()
}

/// The unit cube as parsed: `triangles` over its eight corners, no warnings.
fn cube_raw(triangles: Vec<[u32; 3]>) -> RawMesh {
    RawMesh {
        positions: CUBE_V.iter().map(|v| Point3::from(*v)).collect(),
        triangles,
        warnings: vec![],
    }
}

fn cube_off() -> String {
    let mut s = String::from("OFF\n# a unit cube\n8 6 0\n");
    for v in CUBE_V {
        s += &format!("{} {} {}\n", v[0], v[1], v[2]);
    }
    for q in CUBE_Q {
        s += &format!("4 {} {} {} {}\n", q[0], q[1], q[2], q[3]);
    }
    s
}

/// OBJ with quads and a UV seam: every face has its own copy of its corners (as exporters
/// write at texture seams), so only position welding makes it closed.
fn cube_obj_seams() -> String {
    let mut s = String::from("# cube with per-face vertices\nmtllib missing.mtl\n");
    for (f, q) in CUBE_Q.iter().enumerate() {
        for &i in q {
            let v = CUBE_V[i as usize];
            s += &format!("v {} {} {}\nvt 0.{f} 0.5\n", v[0], v[1], v[2]);
        }
        let b = 4 * f + 1;
        s += &format!(
            "f {}/{} {}/{} {}/{} {}/{}\n",
            b,
            b,
            b + 1,
            b + 1,
            b + 2,
            b + 2,
            b + 3,
            b + 3
        );
    }
    s
}

fn cube_ply_ascii() -> String {
    let mut s = String::from(
        "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n\
         property float z\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n",
    );
    for v in CUBE_V {
        s += &format!("{} {} {}\n", v[0], v[1], v[2]);
    }
    for q in CUBE_Q {
        s += &format!("4 {} {} {} {}\n", q[0], q[1], q[2], q[3]);
    }
    s
}

fn cube_ply_binary(big: bool) -> Vec<u8> {
    let mut b = format!(
        "ply\nformat {} 1.0\nelement vertex 8\nproperty double x\nproperty double y\n\
         property double z\nproperty uchar red\nelement face 6\n\
         property list uchar uint vertex_indices\nend_header\n",
        binary_ply::encoding(big)
    )
    .into_bytes();
    for v in CUBE_V {
        for c in v {
            b.extend(binary_ply::ordered(c.to_le_bytes(), big));
        }
        b.push(200);
    }
    for q in CUBE_Q {
        b.push(4);
        for i in q {
            b.extend(binary_ply::ordered(i.to_le_bytes(), big));
        }
    }
    b
}

fn cube_stl_ascii() -> String {
    let mut s = String::from("solid cube\n");
    for t in cube_tris() {
        s += "facet normal 0 0 0\nouter loop\n";
        for i in t {
            let v = CUBE_V[i as usize];
            s += &format!("vertex {} {} {}\n", v[0], v[1], v[2]);
        }
        s += "endloop\nendfacet\n";
    }
    s + "endsolid cube\n"
}

fn cube_stl_binary(header: &[u8]) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b[..header.len()].copy_from_slice(header);
    b.extend(12u32.to_le_bytes());
    for t in cube_tris() {
        b.extend([0u8; 12]);
        for i in t {
            for c in CUBE_V[i as usize] {
                b.extend((c as f32).to_le_bytes());
            }
        }
        b.extend([0u8; 2]);
    }
    b
}

/// Every encoding of the unit cube, with its format.
fn cube_files() -> Vec<(&'static str, MeshFormat, Vec<u8>)> {
    vec![
        ("cube.off", MeshFormat::Off, cube_off().into_bytes()),
        ("cube.obj", MeshFormat::Obj, cube_obj_seams().into_bytes()),
        (
            "cube_ascii.ply",
            MeshFormat::Ply,
            cube_ply_ascii().into_bytes(),
        ),
        ("cube_le.ply", MeshFormat::Ply, cube_ply_binary(false)),
        ("cube_be.ply", MeshFormat::Ply, cube_ply_binary(true)),
        (
            "cube_ascii.stl",
            MeshFormat::Stl,
            cube_stl_ascii().into_bytes(),
        ),
        (
            "cube_bin.stl",
            MeshFormat::Stl,
            cube_stl_binary(b"binary cube"),
        ),
        // A binary STL whose header starts with "solid", as some exporters write.
        (
            "cube_solid_bin.stl",
            MeshFormat::Stl,
            cube_stl_binary(b"solid but binary"),
        ),
    ]
}

fn assert_unit_cube(name: &str, m: &LoadedMesh) {
    assert_eq!(m.mesh.vertex_count(), 8, "{name}");
    assert_eq!(m.mesh.triangles.len(), 12, "{name}");
    assert!(m.report.closed, "{name}: {:?}", m.report);
    assert_eq!(m.report.components, 1, "{name}");
    assert_eq!(m.report.boundary_edges, 0, "{name}");
    assert!((m.mesh.signed_volume() - 1.0).abs() < 1e-12, "{name}");
    assert!((m.mesh.area() - 6.0).abs() < 1e-12, "{name}");
    // A corner's area-weighted normal is a positive mix of its three face normals, so
    // every component has the sign of the outward diagonal, and it is a unit vector.
    for (p, n) in m.mesh.positions.iter().zip(&m.mesh.normals) {
        let out = p.coords - nalgebra::Vector3::repeat(0.5);
        assert!(
            (0..3).all(|i| n[i] * out[i] > 0.0),
            "{name}: normal {n:?} at {p:?}"
        );
        assert!((n.norm() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn every_format_reads_the_unit_cube() {
    for (name, format, bytes) in cube_files() {
        let m = load_mesh_bytes(&bytes, format, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_unit_cube(name, &m);
    }
}

#[test]
fn obj_uv_seams_are_welded() {
    let m = load_mesh_bytes(cube_obj_seams().as_bytes(), MeshFormat::Obj, "seams.obj").unwrap();
    assert_eq!(m.report.input_vertices, 24);
    assert_eq!(m.report.welded_vertices, 16);
}

#[test]
fn near_coincident_vertices_weld_within_tolerance_only() {
    // Two copies of vertex 0, 1e-12 apart (≪ 1e-9 · √3): welded. A copy 1e-6 away: not.
    let mut raw = cube_raw(cube_tris());
    raw.positions.push(Point3::new(1e-12, 0.0, 0.0));
    raw.triangles[0][0] = 8;
    let m = clean(raw.clone(), "near.off").unwrap();
    assert_unit_cube("near", &m);
    raw.positions[8] = Point3::new(1e-6, 0.0, 0.0);
    let m = clean(raw, "far.off").unwrap();
    assert_eq!(m.mesh.vertex_count(), 9);
    assert!(!m.report.closed);
}

#[test]
fn inward_and_mixed_windings_are_made_outward() {
    let mut inward = cube_tris();
    for t in &mut inward {
        t.swap(1, 2);
    }
    let raw = cube_raw(inward.clone());
    let m = clean(raw.clone(), "inward.off").unwrap();
    assert_unit_cube("inward", &m);
    assert_eq!(m.report.flipped_faces, 12);

    // Flip every third face of the outward cube: the BFS makes them agree again.
    let mut mixed = cube_tris();
    for t in mixed.iter_mut().step_by(3) {
        t.swap(0, 1);
    }
    let m = clean(
        RawMesh {
            triangles: mixed,
            ..raw
        },
        "mixed.off",
    )
    .unwrap();
    assert_unit_cube("mixed", &m);
    assert_eq!(m.report.flipped_faces, 4);
}

#[test]
fn degenerate_duplicate_and_unreferenced_are_dropped() {
    let mut raw = cube_raw(cube_tris());
    raw.positions.push(Point3::new(5.0, 5.0, 5.0)); // unreferenced
    raw.positions.push(Point3::new(0.5, 0.0, 0.0)); // on edge 0–1
    raw.triangles.push([0, 0, 3]); // repeated index
    raw.triangles.push([0, 9, 1]); // collinear, zero area
    raw.triangles.push(raw.triangles[0]); // duplicate
    let m = clean(raw, "dirty.off").unwrap();
    assert_eq!(m.report.dropped_degenerate, 2);
    assert_unit_cube("dirty", &m);
    assert!(m.report.warnings.iter().any(|w| w.contains("unreferenced")));
    assert!(m.report.warnings.iter().any(|w| w.contains("duplicate")));
}

/// A cube of 1e300-metre coordinates was refused as "all 12 faces are degenerate": its areas
/// overflow to infinity. It is refused for what it is, naming the vertex; a cube of 1e90 (areas
/// 1e180, volume 1e270, all finite) still loads.
#[test]
fn huge_coordinates_are_refused_as_huge_not_as_degenerate() {
    let mut raw = cube_raw(cube_tris());
    for p in &mut raw.positions {
        p.coords *= 1e300;
    }
    let err = clean(raw, "huge.off").unwrap_err();
    assert!(
        matches!(err.kind, Kind::HugeCoordinate { vertex: 1, .. }),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(
        text.starts_with("huge.off: vertex 1 has a coordinate of magnitude 1e300"),
        "{text}"
    );
    let mut raw = cube_raw(cube_tris());
    for p in &mut raw.positions {
        p.coords *= 1e90;
    }
    let m = clean(raw, "big.off").unwrap();
    assert!(m.report.closed && m.report.dropped_degenerate == 0);
}

#[test]
fn open_split_and_non_manifold_meshes_are_reported() {
    // A unit square: 4 boundary edges, open.
    let sq = "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n";
    let m = load_mesh_bytes(sq.as_bytes(), MeshFormat::Off, "square.off").unwrap();
    assert_eq!(m.report.boundary_edges, 4);
    assert!(!m.report.closed);
    assert!(m.report.warnings.iter().any(|w| w.contains("boundary")));

    // Two disjoint cubes: 2 components, both outward.
    let mut raw = RawMesh::default();
    for shift in [0.0, 3.0] {
        let base = raw.positions.len() as u32;
        raw.positions
            .extend(CUBE_V.iter().map(|v| Point3::new(v[0] + shift, v[1], v[2])));
        raw.triangles
            .extend(cube_tris().iter().map(|t| t.map(|i| i + base)));
    }
    let m = clean(raw, "two.off").unwrap();
    assert_eq!(m.report.components, 2);
    assert!((m.mesh.signed_volume() - 2.0).abs() < 1e-12);

    // Three fins on one edge: one non-manifold edge; no loop, no panic.
    let fins = "OFF\n5 3 0\n0 0 0\n0 0 1\n1 0 0\n0 1 0\n-1 -1 0\n3 0 1 2\n3 1 0 3\n3 0 1 4\n";
    let m = load_mesh_bytes(fins.as_bytes(), MeshFormat::Off, "fins.off").unwrap();
    assert_eq!(m.report.non_manifold_edges, 1);
    assert!(!m.report.closed);
    assert!(m.report.warnings.iter().any(|w| w.contains("non-manifold")));
}

#[test]
fn mobius_strip_is_reported_non_orientable_without_panic() {
    // A Möbius band of 2n triangles: the orientation search must hit a conflict.
    let n = 12;
    let mut raw = RawMesh::default();
    for i in 0..n {
        let u = std::f64::consts::TAU * i as f64 / n as f64;
        for s in [-0.3, 0.3] {
            let r = 1.0 + s * (u / 2.0).cos();
            raw.positions
                .push(Point3::new(r * u.cos(), r * u.sin(), s * (u / 2.0).sin()));
        }
    }
    for i in 0..n {
        let (a, b) = (2 * i as u32, 2 * i as u32 + 1);
        let (c, d) = if i + 1 == n { (1, 0) } else { (a + 2, a + 3) };
        raw.triangles.push([a, c, b]);
        raw.triangles.push([b, c, d]);
    }
    let m = clean(raw, "mobius.off").unwrap();
    assert!(!m.report.closed);
    assert!(m
        .report
        .warnings
        .iter()
        .any(|w| w.contains("non-orientable")));
}

// ---------------------------------------------------------------- scale and PLY writer

#[test]
fn scaling_is_about_the_file_origin() {
    let off = "OFF\n4 4 0\n1 1 1\n3 1 1\n1 2 1\n1 1 1.5\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
    let mut m = load_mesh_bytes(off.as_bytes(), MeshFormat::Off, "tet.off")
        .unwrap()
        .mesh;
    assert_eq!(longest_side(&m), 2.0);
    let before = m.positions.clone();
    let k = scale_to_longest_side(&mut m, 0.3);
    assert!((k - 0.15).abs() < 1e-15);
    assert!((longest_side(&m) - 0.3).abs() < 1e-15);
    for (p, q) in before.iter().zip(&m.positions) {
        assert!((p * 0.15 - q).norm() < 1e-15, "not scaled about the origin");
    }
}

#[test]
fn ply_writer_round_trips() {
    let m = load_mesh_bytes(cube_off().as_bytes(), MeshFormat::Off, "cube.off").unwrap();
    let mut bytes = Vec::new();
    write_ply_to(&m.mesh, &mut bytes).unwrap();
    assert_eq!(bytes.len() - header_len(&bytes), 8 * 24 + 12 * 13);
    let back = load_mesh_bytes(&bytes, MeshFormat::Ply, "written.ply").unwrap();
    assert_unit_cube("written.ply", &back);
    assert_eq!(back.mesh.positions, m.mesh.positions);
    assert_eq!(back.mesh.triangles, m.mesh.triangles);

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("Cube.PLY");
    write_ply(&m.mesh, &path).unwrap();
    assert_unit_cube("Cube.PLY", &load_mesh(&path).unwrap());
}

/// The one writer in both encodings with the header `graspdb hand-mesh` asks for (its
/// comments, `int` indices): each reads back through the loader to the same mesh (positions
/// to f32), and the header says what was asked; a line break in a comment cannot end it.
#[test]
fn ply_writer_round_trips_ascii_and_binary_with_comments_and_int_indices() {
    let mut m = load_mesh_bytes(cube_off().as_bytes(), MeshFormat::Off, "cube.off")
        .unwrap()
        .mesh;
    // 0.1 is not a float: the positions are written rounded to f32.
    m.map_positions(|p| p * 0.1);
    let f32s = |m: &SurfaceMesh| -> Vec<[f32; 3]> {
        m.positions
            .iter()
            .map(|p| [p.x as f32, p.y as f32, p.z as f32])
            .collect()
    };
    for ascii in [false, true] {
        let opts = PlyOptions {
            ascii,
            comments: vec!["a hand\nmesh".into(), "contact_vertex 5".into()],
            signed_indices: true,
        };
        let mut bytes = Vec::new();
        write_ply_with(&m, &opts, &mut bytes).unwrap();
        let header = std::str::from_utf8(&bytes[..header_len(&bytes)]).unwrap();
        let format = if ascii {
            "ascii"
        } else {
            "binary_little_endian"
        };
        let want = format!(
            "ply\nformat {format} 1.0\ncomment a hand mesh\ncomment contact_vertex 5\nelement vertex 8\n"
        );
        assert!(header.starts_with(&want), "{header}");
        assert!(
            header
                .ends_with("element face 12\nproperty list uchar int vertex_indices\nend_header\n"),
            "{header}"
        );
        let back = load_mesh_bytes(&bytes, MeshFormat::Ply, "written.ply").unwrap();
        assert_eq!(f32s(&back.mesh), f32s(&m), "{format}");
        assert_eq!(back.mesh.triangles, m.triangles, "{format}");
    }
}

fn header_len(b: &[u8]) -> usize {
    let tag = b"end_header\n";
    b.windows(tag.len()).position(|w| w == tag).unwrap() + tag.len()
}

// ---------------------------------------------------------------- broken inputs

/// Loads `bytes` as `format` under `name` and returns the error, checking it names the file.
fn fail(name: &str, format: MeshFormat, bytes: &[u8]) -> MeshError {
    match load_mesh_bytes(bytes, format, name) {
        Ok(m) => panic!(
            "{name}: loaded {} faces, expected an error",
            m.mesh.triangles.len()
        ),
        Err(e) => {
            assert!(
                e.to_string().starts_with(name),
                "message does not name the file: {e}"
            );
            e
        }
    }
}

#[test]
fn empty_inputs_are_errors() {
    for format in [
        MeshFormat::Obj,
        MeshFormat::Off,
        MeshFormat::Ply,
        MeshFormat::Stl,
    ] {
        assert!(matches!(
            fail("empty", format, b"").kind,
            Kind::Empty { .. }
        ));
        assert!(matches!(
            fail("blank", format, b" \n\t\n").kind,
            Kind::Empty { .. }
        ));
    }
    // Headers with zero elements.
    let e = fail("zero.off", MeshFormat::Off, b"OFF\n0 0 0\n");
    assert!(matches!(e.kind, Kind::Empty { .. }), "{e}");
    let e = fail(
        "verts_only.obj",
        MeshFormat::Obj,
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\n",
    );
    assert!(matches!(e.kind, Kind::Empty { .. }), "{e}");
    let e = fail("zero.stl", MeshFormat::Stl, &{
        let mut b = vec![0u8; 80];
        b.extend(0u32.to_le_bytes());
        b
    });
    assert!(matches!(e.kind, Kind::Empty { .. }), "{e}");
}

#[test]
fn truncated_inputs_are_errors() {
    let off = cube_off();
    let cut = &off[..off.len() - 12];
    let e = fail("cut.off", MeshFormat::Off, cut.as_bytes());
    assert!(
        matches!(e.kind, Kind::Truncated { .. } | Kind::Malformed { .. }),
        "{e}"
    );
    let cut = &off[..30];
    // Cut so short that the header's counts cannot fit: caught before parsing.
    let e = fail("cut2.off", MeshFormat::Off, cut.as_bytes());
    assert!(matches!(e.kind, Kind::AbsurdCount { .. }), "{e}");
    let cut = &off[..off.find("4 0 3").unwrap()];
    assert!(matches!(
        fail("cut3.off", MeshFormat::Off, cut.as_bytes()).kind,
        Kind::Truncated { .. }
    ));

    let ply = cube_ply_binary(false);
    let e = fail("cut.ply", MeshFormat::Ply, &ply[..ply.len() - 7]);
    assert!(
        matches!(e.kind, Kind::Truncated { .. } | Kind::AbsurdCount { .. }),
        "{e}"
    );

    let stl = cube_stl_binary(b"x");
    let e = fail("cut.stl", MeshFormat::Stl, &stl[..stl.len() - 20]);
    assert!(matches!(e.kind, Kind::AbsurdCount { .. }), "{e}");
    let e = fail("tiny.stl", MeshFormat::Stl, b"\x01\x02\x03");
    assert!(matches!(e.kind, Kind::Truncated { .. }), "{e}");
    let stl = cube_stl_ascii();
    let e = fail(
        "cut_ascii.stl",
        MeshFormat::Stl,
        &stl.as_bytes()[..stl.len() / 2],
    );
    assert!(
        matches!(e.kind, Kind::Truncated { .. } | Kind::Malformed { .. }),
        "{e}"
    );
}

#[test]
fn non_finite_coordinates_are_errors() {
    for bad in ["nan", "inf", "-inf", "NaN"] {
        let off = cube_off().replacen("1 1 0", &format!("1 {bad} 0"), 1);
        let e = fail("nan.off", MeshFormat::Off, off.as_bytes());
        assert!(matches!(e.kind, Kind::NonFinite { vertex: 2, .. }), "{e}");
    }
    let obj = cube_obj_seams().replacen("v 0 0 0", "v 0 NaN 0", 1);
    let e = fail("nan.obj", MeshFormat::Obj, obj.as_bytes());
    assert!(
        matches!(e.kind, Kind::NonFinite { .. } | Kind::Malformed { .. }),
        "{e}"
    );
    let mut ply = cube_ply_binary(false);
    let at = header_len(&ply) + 8;
    ply[at..at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    assert!(matches!(
        fail("nan.ply", MeshFormat::Ply, &ply).kind,
        Kind::NonFinite { vertex: 0, .. }
    ));
    let mut stl = cube_stl_binary(b"x");
    stl[84 + 12..84 + 16].copy_from_slice(&f32::INFINITY.to_le_bytes());
    assert!(matches!(
        fail("inf.stl", MeshFormat::Stl, &stl).kind,
        Kind::NonFinite { .. }
    ));
}

#[test]
fn out_of_range_indices_are_errors() {
    let off = cube_off().replacen("4 0 3 2 1", "4 0 3 2 8", 1);
    let e = fail("oob.off", MeshFormat::Off, off.as_bytes());
    assert!(matches!(e.kind, Kind::IndexOutOfRange { .. }), "{e}");
    let off = cube_off().replacen("4 0 3 2 1", "4 0 3 -2 1", 1);
    let e = fail("neg.off", MeshFormat::Off, off.as_bytes());
    assert!(matches!(e.kind, Kind::IndexOutOfRange { .. }), "{e}");
    let e = fail(
        "oob.obj",
        MeshFormat::Obj,
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
    );
    assert!(
        matches!(
            e.kind,
            Kind::IndexOutOfRange { .. } | Kind::Malformed { .. }
        ),
        "{e}"
    );
    let ply = cube_ply_ascii().replacen("4 0 3 2 1", "4 0 3 2 99", 1);
    let e = fail("oob.ply", MeshFormat::Ply, ply.as_bytes());
    assert!(matches!(e.kind, Kind::IndexOutOfRange { .. }), "{e}");
}

#[test]
fn all_degenerate_is_an_error() {
    let off = "OFF\n3 2 0\n0 0 0\n1 1 1\n2 2 2\n3 0 1 2\n3 0 0 1\n";
    let e = fail("flat.off", MeshFormat::Off, off.as_bytes());
    assert!(
        matches!(e.kind, Kind::AllDegenerate { faces: 2, .. }),
        "{e}"
    );
    // All corners welded to one point.
    let off = "OFF\n3 1 0\n1 1 1\n1 1 1\n1 1 1\n3 0 1 2\n";
    assert!(matches!(
        fail("point.off", MeshFormat::Off, off.as_bytes()).kind,
        Kind::AllDegenerate { .. }
    ));
}

/// The count an [`Kind::AbsurdCount`] says the header claimed; `None` for any other
/// error.
fn absurd_claim(e: &MeshError) -> Option<u64> {
    match e.kind {
        Kind::AbsurdCount { claimed, .. } => Some(claimed),
        _ => None,
    }
}

#[test]
fn absurd_header_counts_are_rejected_before_allocating() {
    let e = fail(
        "huge.off",
        MeshFormat::Off,
        b"OFF\n3 1000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
    );
    assert_eq!(absurd_claim(&e), Some(1_000_000_000), "{e}");
    let e = fail(
        "huge2.off",
        MeshFormat::Off,
        b"OFF 18446744073709551615 1 0\n0 0 0\n",
    );
    assert!(matches!(e.kind, Kind::AbsurdCount { .. }), "{e}");
    let ply = cube_ply_ascii().replace("element face 6", "element face 1000000000");
    let e = fail("huge.ply", MeshFormat::Ply, ply.as_bytes());
    assert_eq!(absurd_claim(&e), Some(1_000_000_000), "{e}");
    let ply = String::from_utf8_lossy(&cube_ply_binary(true))
        .replace("element vertex 8", "element vertex 4000000000")
        .into_bytes();
    let e = fail("huge_be.ply", MeshFormat::Ply, &ply);
    assert!(
        matches!(e.kind, Kind::AbsurdCount { .. } | Kind::Malformed { .. }),
        "{e}"
    );
    let mut stl = cube_stl_binary(b"x");
    stl[80..84].copy_from_slice(&1_000_000_000u32.to_le_bytes());
    let e = fail("huge.stl", MeshFormat::Stl, &stl);
    assert_eq!(absurd_claim(&e), Some(1_000_000_000), "{e}");
    // An element without properties cannot claim unbounded counts either.
    let ply = "ply\nformat binary_little_endian 1.0\nelement nothing 4000000000\nend_header\n";
    let e = fail("empty_elem.ply", MeshFormat::Ply, ply.as_bytes());
    assert!(matches!(e.kind, Kind::AbsurdCount { .. }), "{e}");
}

#[test]
fn binary_garbage_is_an_error() {
    // Deterministic pseudo-random bytes (an LCG), not starting with any magic.
    let mut x = 0x1234_5678u32;
    let garbage: Vec<u8> = (0..4096)
        .map(|_| {
            x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (x >> 24) as u8 | 0x80
        })
        .collect();
    for (name, format) in [
        ("g.obj", MeshFormat::Obj),
        ("g.off", MeshFormat::Off),
        ("g.ply", MeshFormat::Ply),
        ("g.stl", MeshFormat::Stl),
    ] {
        let e = fail(name, format, &garbage);
        assert!(
            matches!(
                e.kind,
                Kind::Malformed { .. } | Kind::AbsurdCount { .. } | Kind::Truncated { .. }
            ),
            "{name}: {e}"
        );
    }
}

#[test]
fn unknown_extension_and_missing_file_are_errors() {
    let e = load_mesh(Path::new("/nonexistent/thing.xyz")).unwrap_err();
    assert!(matches!(e.kind, Kind::UnknownExtension { .. }), "{e}");
    assert!(e.to_string().contains("thing.xyz"), "{e}");
    let e = load_mesh(Path::new("/nonexistent/thing")).unwrap_err();
    assert!(matches!(e.kind, Kind::UnknownExtension { .. }), "{e}");
    let e = load_mesh(Path::new("/nonexistent/thing.Obj")).unwrap_err();
    assert!(matches!(e.kind, Kind::Io { .. }), "{e}");
    assert!(e.to_string().contains("/nonexistent/thing.Obj"), "{e}");
    assert_eq!(MeshFormat::from_extension("StL"), Some(MeshFormat::Stl));
}

#[test]
fn parse_raw_keeps_the_file_polygons() {
    // Quads become two triangles each; no clean-up yet.
    let raw = parse_raw(cube_off().as_bytes(), MeshFormat::Off, "cube.off").unwrap();
    assert_eq!(raw.positions.len(), 8);
    assert_eq!(raw.triangles.len(), 12);
}

// ---------------------------------------------------------------- the shared test meshes

/// One row of `meshes/SOURCES.md`: file, stored V and F, merged Vm.
struct SourceRow {
    file: String,
    faces: usize,
    merged_vertices: usize,
    inward: bool,
}

fn source_rows(text: &str) -> Vec<SourceRow> {
    text.lines()
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            // | file | V | F | Vm | closed | ...
            let file = cells.get(1)?;
            if !(file.ends_with(".off")
                || file.ends_with(".obj")
                || file.ends_with(".ply")
                || file.ends_with(".stl"))
            {
                return None;
            }
            Some(SourceRow {
                file: file.to_string(),
                faces: cells.get(3)?.parse().ok()?,
                merged_vertices: cells.get(4)?.parse().ok()?,
                inward: cells.get(5)?.contains("inwards"),
            })
        })
        .collect()
}

#[test]
fn shared_meshes_load_closed_outward_with_the_documented_counts() {
    let Some(dir) = shared_data_dir() else { return };
    let meshes = dir.join("meshes");
    let Ok(sources) = std::fs::read_to_string(meshes.join("SOURCES.md")) else {
        eprintln!("skipped: {} not found", meshes.join("SOURCES.md").display());
        return;
    };
    let rows = source_rows(&sources);
    assert!(rows.len() >= 10, "SOURCES.md table not understood");
    for row in rows {
        let path = meshes.join(&row.file);
        if !path.is_file() {
            eprintln!("skipped: {} not found", path.display());
            continue;
        }
        let m = load_mesh(&path).unwrap_or_else(|e| panic!("{e}"));
        let r = &m.report;
        assert_eq!(
            m.mesh.vertex_count(),
            row.merged_vertices,
            "{}: {r:?}",
            row.file
        );
        assert_eq!(m.mesh.triangles.len(), row.faces, "{}: {r:?}", row.file);
        assert!(r.closed, "{}: {r:?}", row.file);
        assert_eq!(r.components, 1, "{}", row.file);
        assert_eq!(r.non_manifold_edges, 0, "{}", row.file);
        assert!(
            m.mesh.signed_volume() > 0.0,
            "{}: volume not positive",
            row.file
        );
        if row.inward {
            assert_eq!(
                r.flipped_faces, row.faces,
                "{}: inward file not flipped",
                row.file
            );
        } else {
            assert_eq!(r.flipped_faces, 0, "{}: outward file was flipped", row.file);
        }
        // Area-weighted normals are unit and point outwards on average.
        assert!(m.mesh.normals.iter().all(|n| (n.norm() - 1.0).abs() < 1e-9));
    }
}

// ---------------------------------------------------------------- demo objects

use graspdb_fixtures::demo_objects::{
    bottle, bottle_profile, demo_files, mug, mug_sdf, rounded_box,
};

/// Euler characteristic V − E + F of a closed triangle mesh (E = 3F/2): 2 − 2·genus.
fn euler(m: &graspdb_builder::mesh::SurfaceMesh) -> i64 {
    let f = m.triangles.len() as i64;
    m.vertex_count() as i64 - 3 * f / 2 + f
}

/// Re-checks a generated mesh the way a loaded file is checked.
fn check_demo(name: &str, m: &graspdb_builder::mesh::SurfaceMesh, genus: i64) {
    let raw = RawMesh {
        positions: m.positions.clone(),
        triangles: m.triangles.clone(),
        warnings: vec![],
    };
    let again = clean(raw, name).unwrap();
    let r = &again.report;
    assert!(
        r.closed && r.components == 1 && r.flipped_faces == 0,
        "{name}: {r:?}"
    );
    assert_eq!(
        again.mesh.vertex_count(),
        m.vertex_count(),
        "{name}: not welded"
    );
    assert_eq!(euler(m), 2 - 2 * genus, "{name}: wrong genus");
    assert!(
        (2000..=6000).contains(&m.vertex_count()),
        "{name}: {} vertices",
        m.vertex_count()
    );
    assert!(m.signed_volume() > 0.0);
    assert!(longest_side(m) <= 0.30 && longest_side(m) > 0.05, "{name}");
}

#[test]
fn demo_mug_is_a_closed_genus_one_surface_on_its_implicit_definition() {
    let m = mug();
    check_demo("mug", &m, 1);
    // Every vertex lies on the zero set of the defining function (to 0.1 mm).
    let worst = m
        .positions
        .iter()
        .map(|p| mug_sdf(p).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-4, "vertex {worst} m off the surface");
    // Volume of the ceramic: outer cylinder minus cavity, ignoring roundings and the
    // handle (which adds ~2π²·ring·tube²·(236/360) ≈ 1.9e-5 m³): within 15 %.
    let shell = std::f64::consts::PI * (0.042f64.powi(2) * 0.105 - 0.0345f64.powi(2) * 0.096);
    let v = m.signed_volume();
    assert!(
        v > shell * 0.85 && v < (shell + 2.5e-5) * 1.15,
        "volume {v} vs shell {shell}"
    );
}

#[test]
fn demo_bottle_matches_its_profile_by_pappus() {
    let m = bottle();
    check_demo("bottle", &m, 0);
    // Volume of revolution π∫r² dz of the analytic profile (trapezoids on 1400 points).
    let p = bottle_profile();
    let v: f64 = p
        .windows(2)
        .map(|w| std::f64::consts::PI * (w[0].0.powi(2) + w[1].0.powi(2)) / 2.0 * (w[1].1 - w[0].1))
        .sum();
    let rel = (m.signed_volume() - v).abs() / v;
    assert!(rel < 0.01, "bottle volume off by {rel}");
}

#[test]
fn demo_box_matches_the_steiner_formulas() {
    let m = rounded_box();
    check_demo("box", &m, 0);
    // Inner box (A, B, C) grown by a ball of radius r: V = ABC + r·S + πr²(A+B+C) + 4/3πr³,
    // S_total = S + 2πr(A+B+C) + 4πr².
    let r = 0.012;
    let [a, b, c] = [0.1 - 2.0 * r, 0.07 - 2.0 * r, 0.18 - 2.0 * r];
    let pi = std::f64::consts::PI;
    let s = 2.0 * (a * b + b * c + c * a);
    let v = a * b * c + r * s + pi * r * r * (a + b + c) + 4.0 / 3.0 * pi * r.powi(3);
    let area = s + 2.0 * pi * r * (a + b + c) + 4.0 * pi * r * r;
    assert!(
        (m.signed_volume() - v).abs() / v < 0.005,
        "volume {} vs {v}",
        m.signed_volume()
    );
    assert!(
        (m.area() - area).abs() / area < 0.005,
        "area {} vs {area}",
        m.area()
    );
}

#[test]
fn demo_files_are_committed_and_regenerate_byte_for_byte() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/objects");
    let mut total = 0;
    for (name, bytes) in demo_files() {
        let path = dir.join(name);
        let stored = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            stored == bytes,
            "{name} differs from a fresh generation: rerun make_demo_objects"
        );
        total += stored.len();
        // And they load as what they are.
        let m = load_mesh(&path).unwrap();
        assert!(m.report.closed, "{name}");
        assert_eq!(m.report.flipped_faces, 0, "{name}");
    }
    assert!(total < 500_000, "demo objects take {total} bytes");
}
