//! Small, fully specified records for the store tests.

use graspdb_schema::store_records::{GraspSet, HandPatchRecord, StageTiming};
use graspdb_schema::*;
use graspdb_test_records as test_records;

pub fn hand(name: &str) -> HandModel {
    test_records::palm_hand(name, &["open"])
}

pub fn descriptor(vertex: u32) -> PatchDescriptor {
    PatchDescriptor {
        vertex,
        position: [vertex as f64 * 1e-3, 0.0, 0.0],
        frame: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        kappa_min: 10.0,
        kappa_max: 20.0,
        shape_index: 0.5,
        curvedness: 15.8,
        symmetry_distance: 0.01,
        umbilic: false,
        circles: 2,
        points: 3,
        normal_variation: vec![1.0, 0.9, 0.8, 0.7, 0.6, 0.5],
        circle_complete: vec![true, true],
    }
}

pub fn object(name: &str, n: u32) -> (ObjectRecord, StoredMesh, Vec<PatchDescriptor>) {
    let rec = ObjectRecord {
        file: format!("{name}.off"),
        mesh_hash: 42,
        vertex_count: 4,
        face_count: 4,
        area: 1.0,
        volume: 0.1,
        descriptors: n,
        input_hash: 7,
        ..test_records::object_record(name)
    };
    let mesh = StoredMesh {
        positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        normals: vec![[0.0, 0.0, 1.0]; 4],
    };
    (rec, mesh, (0..n).map(descriptor).collect())
}

pub fn grasp(preshape: &str, rank: u32) -> Grasp {
    Grasp {
        placement_rank: rank,
        sample: rank * 3,
        pose: Pose {
            translation: [0.1, 0.0, rank as f64],
            rotation: [0.0, 0.0, 0.0, 1.0],
        },
        joints: vec![0.1, 0.2],
        contacts: vec![test_records::contact([0.0, 0.0, 0.05], [0.0, 0.0, 1.0], 0)],
        ..test_records::grasp(preshape, true, 0.01, 0.25 * rank as f64)
    }
}

pub fn placement(rank: u32) -> HandPlacement {
    HandPlacement {
        sample: rank,
        pose: Pose::IDENTITY,
        dissimilarity: rank as f64,
        shape_index: 0.5,
        symmetry_distance: 0.01,
    }
}

pub fn set(object: &str, hand: &str, preshape: &str, n: u32) -> GraspSet {
    let grasps = (0..n).map(|r| grasp(preshape, r)).collect();
    GraspSet {
        input_hash: 99,
        ..test_records::grasp_set(object, hand, preshape, grasps)
    }
}

pub fn hand_patch(hand: &str, preshape: &str) -> HandPatchRecord {
    HandPatchRecord {
        hand: hand.into(),
        preshape: preshape.into(),
        descriptor: descriptor(5),
        mesh_vertices: 100,
        mesh_faces: 196,
        input_hash: 3,
    }
}

pub fn metadata() -> BuildMetadata {
    BuildMetadata {
        started_unix: 1,
        finished_unix: 2,
        wall_seconds: 1.0,
        stages: vec![StageTiming {
            stage: "plan".into(),
            seconds: 0.5,
            items: 2,
        }],
        units_built: 2,
        failed: vec![FailedInput {
            file: "broken.off".into(),
            reason: "empty file".into(),
        }],
        ..test_records::metadata(&[("sah", &["open"])])
    }
}

/// Writes one generation with a hand, two objects and their results.
pub fn build_sample(dir: &std::path::Path) -> u64 {
    let w = graspdb_store::StoreWriter::begin(dir).unwrap();
    w.put_hand(&hand("sah")).unwrap();
    w.put_hand_patch(&hand_patch("sah", "open")).unwrap();
    for (name, n) in [("mug", 5), ("box", 3)] {
        let (rec, mesh, d) = object(name, n);
        w.put_object(&rec, &mesh, &d).unwrap();
        for p in ["open", "closed"] {
            w.put_results(&set(name, "sah", p, 2), &[placement(0), placement(1)])
                .unwrap();
        }
    }
    w.commit(&metadata()).unwrap()
}

/// A temporary store holding the [`build_sample`] generation (1).
pub fn sample_store() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    build_sample(dir.path());
    dir
}

/// Flips one byte of the record at `key` in `tree` of generation `g`, in its file.
pub fn flip(dir: &std::path::Path, g: u64, tree: &str, key: &[u8], at: usize) {
    let path = graspdb_store::gen_file::file_path(dir, g);
    let f = graspdb_store::gen_file::GenFile::read(&path).unwrap();
    let span = f.record_span(tree, key).expect("record exists");
    flip_at(dir, g, span.start + at % span.len());
}

/// Flips one byte of generation `g`'s file at `offset`.
pub fn flip_at(dir: &std::path::Path, g: u64, offset: usize) {
    let path = graspdb_store::gen_file::file_path(dir, g);
    let mut bytes = std::fs::read(&path).unwrap();
    bytes[offset] ^= 0x10;
    std::fs::write(&path, bytes).unwrap();
}

/// The text of a pointer file.
pub fn pointer_text(dir: &std::path::Path, generation: u64, schema: u32) -> String {
    let id = graspdb_store::Store::current_identity(dir)
        .unwrap()
        .map(|(id, _)| id)
        .unwrap_or_else(graspdb_store::StoreId::new_random);
    format!("generation {generation}\nschema {schema}\nstore {id}\n")
}
