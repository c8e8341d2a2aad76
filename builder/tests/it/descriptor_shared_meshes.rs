//! Every mesh in `../shared/data/meshes`, scaled to 30 cm: sampled patches are described
//! without panics, with well-formed values (skipped when the shared data is absent).

use graspdb_builder::descriptor::{describe_samples, DescriptorParams};
use graspdb_builder::mesh::io::load_mesh;
use graspdb_builder::mesh::sampling::sample_vertices;
use graspdb_builder::mesh::scale::scale_to_longest_side;
use graspdb_fixtures::shared_data::shared_data_dir;
use nalgebra::{Matrix3, Vector3};

#[test]
fn shared_meshes_give_well_formed_descriptors() {
    let Some(dir) = shared_data_dir() else {
        return;
    };
    let Ok(entries) = std::fs::read_dir(dir.join("meshes")) else {
        eprintln!("skipped: no meshes folder");
        return;
    };
    let mut described = 0;
    for entry in entries.flatten() {
        let path = entry.path();
        if path.extension().is_some_and(|e| e == "md") {
            continue;
        }
        let mut mesh = match load_mesh(&path) {
            Ok(l) => l.mesh,
            Err(e) => {
                eprintln!(
                    "{}: not loadable ({e}), not this test's concern",
                    path.display()
                );
                continue;
            }
        };
        scale_to_longest_side(&mut mesh, 0.30);
        let samples = sample_vertices(&mesh, 24, 1);
        let results = describe_samples(&mesh, &samples, &DescriptorParams::default());
        let ok = results.iter().filter(|r| r.is_ok()).count();
        eprintln!(
            "{}: {ok}/{} patches described",
            path.display(),
            results.len()
        );
        assert!(
            ok * 10 >= results.len() * 9,
            "{}: too many failures",
            path.display()
        );
        for d in results.iter().flatten() {
            assert!((-1.0..=1.0).contains(&d.shape_index));
            assert!(d.kappa_min <= d.kappa_max);
            assert!(d.symmetry_distance.is_finite() && d.symmetry_distance >= 0.0);
            assert_eq!(d.normal_variation.len(), 8 * 50);
            assert!(d
                .normal_variation
                .iter()
                .all(|c| c.is_finite() && c.abs() <= 1.0 + 1e-5));
            let r = Matrix3::from_rows(&[
                Vector3::from(d.frame[0]).transpose(),
                Vector3::from(d.frame[1]).transpose(),
                Vector3::from(d.frame[2]).transpose(),
            ]);
            assert!((r * r.transpose() - Matrix3::identity()).norm() < 1e-9);
            assert!((r.determinant() - 1.0).abs() < 1e-9);
        }
        described += 1;
    }
    assert!(described > 0);
}
