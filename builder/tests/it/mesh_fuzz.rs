//! Fuzz-style robustness in the normal suite (design.md: cargo-fuzz needs nightly): random
//! bytes and mutated valid files of every format go into every parser. The property is that
//! loading returns (`Ok` or a `MeshError` naming the input) and never panics; that it never
//! allocates without bound is enforced by the header-count checks, exercised here with
//! mutated counts (a claimed 10^9 elements must fail fast, not reserve gigabytes).

use crate::binary_ply;
use graspdb_builder::mesh::io::{load_mesh_bytes, MeshFormat};
use proptest::prelude::*;

const FORMATS: [MeshFormat; 4] = [
    MeshFormat::Obj,
    MeshFormat::Off,
    MeshFormat::Ply,
    MeshFormat::Stl,
];

/// A small closed mesh (a tetrahedron) in every encoding: the seeds for mutation.
fn seeds() -> Vec<(MeshFormat, Vec<u8>)> {
    let v = [
        [0.0f64, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let f = [[0u32, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    let mut off = String::from("OFF\n4 4 0\n");
    let mut obj = String::from("o tet\n");
    let mut ply = String::from(
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\n\
         property double z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n",
    );
    let mut stl = String::from("solid tet\n");
    for p in v {
        off += &format!("{} {} {}\n", p[0], p[1], p[2]);
        obj += &format!("v {} {} {}\nvt 0 0\n", p[0], p[1], p[2]);
        ply += &format!("{} {} {}\n", p[0], p[1], p[2]);
    }
    for t in f {
        off += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
        obj += &format!("f {}/1 {}/2 {}/3\n", t[0] + 1, t[1] + 1, t[2] + 1);
        ply += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
        stl += "facet normal 0 0 0\nouter loop\n";
        for i in t {
            let p = v[i as usize];
            stl += &format!("vertex {} {} {}\n", p[0], p[1], p[2]);
        }
        stl += "endloop\nendfacet\n";
    }
    stl += "endsolid tet\n";
    let binary_ply = |big: bool| {
        let mut b = format!(
            "ply\nformat {} 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
             property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n",
            binary_ply::encoding(big)
        )
        .into_bytes();
        for p in v {
            for c in p {
                b.extend(binary_ply::ordered((c as f32).to_le_bytes(), big));
            }
        }
        for t in f {
            b.push(3);
            for i in t {
                b.extend(binary_ply::ordered((i as i32).to_le_bytes(), big));
            }
        }
        b
    };
    let mut bin_stl = vec![0u8; 80];
    bin_stl.extend(4u32.to_le_bytes());
    for t in f {
        bin_stl.extend([0u8; 12]);
        for i in t {
            for c in v[i as usize] {
                bin_stl.extend((c as f32).to_le_bytes());
            }
        }
        bin_stl.extend([0u8; 2]);
    }
    vec![
        (MeshFormat::Off, off.into_bytes()),
        (MeshFormat::Obj, obj.into_bytes()),
        (MeshFormat::Ply, ply.into_bytes()),
        (MeshFormat::Ply, binary_ply(false)),
        (MeshFormat::Ply, binary_ply(true)),
        (MeshFormat::Stl, stl.into_bytes()),
        (MeshFormat::Stl, bin_stl),
    ]
}

/// Loads and checks the outcome is well-formed: an error names the input; a mesh satisfies
/// the `SurfaceMesh` invariants.
fn check(bytes: &[u8], format: MeshFormat) {
    match load_mesh_bytes(bytes, format, "fuzz-input") {
        Err(e) => assert!(e.to_string().starts_with("fuzz-input"), "{e}"),
        Ok(m) => {
            let n = m.mesh.vertex_count();
            assert!(!m.mesh.triangles.is_empty());
            assert_eq!(m.mesh.normals.len(), n);
            for t in &m.mesh.triangles {
                assert!(t.iter().all(|&i| (i as usize) < n));
                assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
            }
            assert!(m
                .mesh
                .positions
                .iter()
                .all(|p| p.coords.iter().all(|c| c.is_finite())));
        }
    }
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Insert(usize, Vec<u8>),
    Delete(usize, usize),
    Truncate(usize),
    /// Replace the n-th run of ASCII digits by another number (header counts, indices).
    Number(usize, u64),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Flip(i, b)),
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(i, v)| Mutation::Insert(i, v)),
        (any::<usize>(), 1usize..16).prop_map(|(i, n)| Mutation::Delete(i, n)),
        any::<usize>().prop_map(Mutation::Truncate),
        (
            any::<usize>(),
            prop_oneof![
                Just(0u64),
                Just(1),
                Just(3),
                Just(u32::MAX as u64),
                Just(1_000_000_000),
                Just(u64::MAX),
                any::<u64>()
            ]
        )
            .prop_map(|(i, n)| Mutation::Number(i, n)),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    let len = bytes.len().max(1);
    match m {
        Mutation::Flip(i, b) => {
            if let Some(x) = bytes.get_mut(i % len) {
                *x ^= b | 1;
            }
        }
        Mutation::Insert(i, v) => {
            let at = i % (bytes.len() + 1);
            bytes.splice(at..at, v.iter().copied());
        }
        Mutation::Delete(i, n) => {
            let at = i % len;
            let end = (at + n).min(bytes.len());
            if at < end {
                bytes.drain(at..end);
            }
        }
        Mutation::Truncate(i) => bytes.truncate(i % len),
        Mutation::Number(i, n) => {
            let mut runs = Vec::new();
            let mut k = 0;
            while k < bytes.len() {
                if bytes[k].is_ascii_digit() {
                    let s = k;
                    while k < bytes.len() && bytes[k].is_ascii_digit() {
                        k += 1;
                    }
                    runs.push((s, k));
                } else {
                    k += 1;
                }
            }
            if !runs.is_empty() {
                let (s, e) = runs[i % runs.len()];
                bytes.splice(s..e, n.to_string().into_bytes());
            }
        }
    }
}

#[test]
fn seeds_load() {
    for (format, bytes) in seeds() {
        let m = load_mesh_bytes(&bytes, format, "seed").unwrap_or_else(|e| panic!("{format}: {e}"));
        assert!(m.report.closed);
        assert!((m.mesh.signed_volume() - 1.0 / 6.0).abs() < 1e-7);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        for format in FORMATS {
            check(&bytes, format);
        }
    }

    #[test]
    fn random_bytes_after_a_valid_magic_never_panic(
        magic in prop_oneof![Just(&b"OFF\n"[..]), Just(&b"ply\nformat ascii 1.0\n"[..]),
            Just(&b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n"[..]),
            Just(&b"solid x\n"[..]), Just(&b"v 0 0 0\nf "[..])],
        tail in prop::collection::vec(any::<u8>(), 0..300),
    ) {
        let mut bytes = magic.to_vec();
        bytes.extend(tail);
        for format in FORMATS {
            check(&bytes, format);
        }
    }

    #[test]
    fn mutated_valid_files_never_panic(
        seed in 0usize..7,
        mutations in prop::collection::vec(mutation(), 1..5),
    ) {
        let (format, mut bytes) = seeds().swap_remove(seed);
        for m in &mutations {
            apply(&mut bytes, m);
        }
        // Into its own parser and, for good measure, every other one.
        check(&bytes, format);
        for other in FORMATS {
            check(&bytes, other);
        }
    }
}
