//! Ds of real descriptors is unchanged by a rigid motion of the object and by random cyclic
//! shifts of the object's circles, to 1e-9 (f64 normal variations recomputed from the
//! full-precision circles).
//!
//! Re-describing a moved mesh reproduces the circles only to ~1e-5 (the descriptor stage
//! anchors each circle's resampling on λmin, which moves by rounding), so that end-to-end check
//! uses a 1e-4 relative tolerance; the 1e-9 check moves the described circles themselves.

use graspdb_builder::descriptor::patch::{describe_patch, DescribedPatch, DescriptorParams};
use graspdb_builder::geodesic::fast_marching::FastMarching;
use graspdb_builder::geodesic::topology::MeshTopology;
use graspdb_builder::matching::HandCircles;
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_fixtures::analytic_meshes::{saddle, torus};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

fn describe(mesh: &SurfaceMesh, vertices: &[u32], negate: bool) -> Vec<DescribedPatch> {
    let topo = MeshTopology::new(mesh);
    let mut fm = FastMarching::new(mesh.vertex_count());
    let params = DescriptorParams::default();
    vertices
        .iter()
        .map(|&v| describe_patch(mesh, &topo, &mut fm, v, &params, negate).unwrap())
        .collect()
}

/// n_{m,k}·n in f64 from the described circles, M·K row-major.
fn variation(p: &DescribedPatch) -> Vec<f64> {
    let n = Vector3::from(p.descriptor.frame[2]);
    p.circles
        .normals
        .iter()
        .flat_map(|c| c.iter().map(move |v| v.dot(&n)))
        .collect()
}

#[test]
fn ds_is_invariant_under_rigid_motion_and_cyclic_shifts() {
    // Reference ("hand") patch: the centre of a saddle, seen with negated normals.
    let s = saddle(0.12, 61, 0.05);
    let centre = (0..s.vertex_count() as u32)
        .min_by(|&a, &b| {
            s.positions[a as usize]
                .coords
                .norm()
                .total_cmp(&s.positions[b as usize].coords.norm())
        })
        .unwrap();
    let hand = describe(&s, &[centre], true).remove(0);
    let hand64 = HandCircles::new(&variation(&hand), 8, 50).unwrap();
    let hand32 = HandCircles::from_descriptor(&hand.descriptor).unwrap();

    let object = torus(0.08, 0.03, 120, 48);
    let mut moved = object.clone();
    let motion = Isometry3::from_parts(
        Translation3::new(0.3, -1.2, 0.7),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.4, -1.1, 2.3)),
    );
    moved.map_positions(|p| motion * p);
    let vertices: Vec<u32> = (0..12)
        .map(|i| i * 457 % object.vertex_count() as u32)
        .collect();
    let a = describe(&object, &vertices, false);
    let b = describe(&moved, &vertices, false);
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    for (pa, pb) in a.iter().zip(&b) {
        let va = variation(pa);
        let vb = variation(pb);
        let da = hand64.dissimilarity_only(&va).unwrap();
        // The described patch moved rigidly: every normal and the centre normal rotated.
        let rotated: Vec<f64> = {
            let n = motion.rotation * Vector3::from(pa.descriptor.frame[2]);
            pa.circles
                .normals
                .iter()
                .flat_map(|c| c.iter().map(move |v| (motion.rotation * v).dot(&n)))
                .collect()
        };
        let dr = hand64.dissimilarity_only(&rotated).unwrap();
        assert!((da - dr).abs() <= 1e-9, "rigid motion: {da} vs {dr}");
        // The moved mesh described afresh.
        let db = hand64.dissimilarity_only(&vb).unwrap();
        assert!(
            (da - db).abs() <= 1e-4 * (1.0 + da),
            "re-described: {da} vs {db}"
        );
        // Random cyclic shift of every circle of the moved patch.
        let shifted: Vec<f64> = vb
            .chunks_exact(50)
            .flat_map(|c| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let s = (seed >> 33) as usize % 50;
                (0..50).map(move |j| c[(j + s) % 50])
            })
            .collect();
        let ds = hand64.dissimilarity_only(&shifted).unwrap();
        assert!((db - ds).abs() <= 1e-9, "cyclic shift: {db} vs {ds}");
        // The stored f32 descriptors agree to f32 precision.
        let fa = hand32
            .dissimilarity_only(&pa.descriptor.normal_variation)
            .unwrap();
        let fb = hand32
            .dissimilarity_only(&pb.descriptor.normal_variation)
            .unwrap();
        assert!((fa - fb).abs() <= 1e-4 * (1.0 + fa), "f32: {fa} vs {fb}");
    }
}
