//! The paper's §VI, side by side (issue 14): the mug, the elephant and the horse of
//! `../shared/data/meshes`, scaled as the paper scales them, each planned by the real
//! `graspdb plan` with both paper preshapes, with the default 1 mm contacts and with the paper's
//! 6 mm rule. Every stable grasp is put in the body region where most of its contacts lie, by
//! the region rules below, and the counts per region are asserted: they are the table in
//! BENCHMARKS.md ("The paper's §VI, side by side"). Every stable grasp is also checked by the
//! independent sampling checker (`common/penetration.rs`): no unjoined link pair overlapping
//! by more than 0.5 mm, and every contact within the contact distance of the hand.
//!
//! The rules are boxes in the object's bounding box normalised to [0, 1]³, read off renders
//! of each mesh from three sides:
//! - mug (axis z, opening at +z, handle at +x): handle where x > 0.80 (the body's wall ends
//!   at 0.79); rim where z > 0.90 (the top 15 mm of the unscaled 150 mm mug, 22 mm at this
//!   scale); body elsewhere;
//! - elephant (y up, trunk raised, head at +x, turned): trunk above y 0.68; ears where
//!   0.38 < y ≤ 0.68, x > 0.45 and z outside 0.40–0.68 (the two flaps stand out sideways from
//!   the head); legs below y 0.25; body elsewhere, the head included;
//! - horse (z up, head at +y): legs below z 0.40; head where y > 0.84 and z > 0.62; neck where
//!   y > 0.64 and z > 0.55; body elsewhere.
//!
//! `GRASPDB_SECTION_VI_TABLE=1 cargo test --test it paper_section_vi -- --nocapture` prints the
//! Markdown rows (counts, then placements by region). Skipped, with the reason printed, where
//! `../shared/data` is absent.

use crate::common::{cli, grasp_checks, penetration, realbuild};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

type Rule = fn([f64; 3]) -> &'static str;

fn mug(u: [f64; 3]) -> &'static str {
    if u[0] > 0.80 {
        "handle"
    } else if u[2] > 0.90 {
        "rim"
    } else {
        "body"
    }
}

fn elephant(u: [f64; 3]) -> &'static str {
    if u[1] > 0.68 {
        "trunk"
    } else if u[1] > 0.38 && u[0] > 0.45 && !(0.40..=0.68).contains(&u[2]) {
        "ears"
    } else if u[1] < 0.25 {
        "legs"
    } else {
        "body"
    }
}

fn horse(u: [f64; 3]) -> &'static str {
    if u[2] < 0.40 {
        "legs"
    } else if u[1] > 0.84 && u[2] > 0.62 {
        "head"
    } else if u[1] > 0.64 && u[2] > 0.55 {
        "neck"
    } else {
        "body"
    }
}

struct PaperObject {
    name: &'static str,
    file: &'static str,
    /// Sampled points (§VI: 1000 on the elephant and the mug, 700 on the horse).
    samples: u32,
    rule: Rule,
    regions: &'static [&'static str],
}

const OBJECTS: &[PaperObject] = &[
    PaperObject {
        name: "mug",
        file: "mug_laas_move3d.off",
        samples: 1000,
        rule: mug,
        regions: &["rim", "handle", "body"],
    },
    PaperObject {
        name: "elephant",
        file: "elephant_cgal.off",
        samples: 1000,
        rule: elephant,
        regions: &["ears", "trunk", "legs", "body"],
    },
    PaperObject {
        name: "horse",
        file: "horse_gatech.ply",
        samples: 700,
        rule: horse,
        regions: &["legs", "body", "neck", "head"],
    },
];

/// §VI: "roughly scaled to adapt to the dimensions of the hand (with a length of about 30cm)";
/// at 30 cm the mug's handle loop is 49 × 117 mm, so every finger goes through it, as the paper
/// asks of its mug.
const LONGEST_SIDE: &str = "0.3";

/// One cell of the table: an object, a preshape and a contact distance.
#[derive(Debug, PartialEq)]
struct Outcome {
    placements: u64,
    candidates: u64,
    grasps: usize,
    stable: usize,
    by_region: BTreeMap<&'static str, usize>,
}

/// A paper object's mesh file and its unscaled bounding box, which the region rules are
/// written in (read once per object).
struct PaperMesh {
    object: &'static PaperObject,
    path: PathBuf,
    bbox: ([f64; 3], [f64; 3]),
}

impl PaperMesh {
    fn new(dir: &Path, object: &'static PaperObject) -> PaperMesh {
        let path = dir.join("meshes").join(object.file);
        let mesh = graspdb_builder::mesh::io::load_mesh(&path).unwrap().mesh;
        let mut bbox = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in &mesh.positions {
            for k in 0..3 {
                bbox.0[k] = bbox.0[k].min(p[k]);
                bbox.1[k] = bbox.1[k].max(p[k]);
            }
        }
        PaperMesh { object, path, bbox }
    }

    /// `graspdb COMMAND --json` on this mesh at the paper's scale and sample count, with
    /// `args`, parsed.
    fn run(&self, command: &str, args: &[&str]) -> Value {
        cli::json(
            &cli::graspdb()
                .args([command, "--json", "--longest-side", LONGEST_SIDE])
                .args(["--samples", &self.object.samples.to_string()])
                .args(args)
                .arg("--mesh")
                .arg(&self.path)
                .output()
                .unwrap(),
        )
    }

    /// The region of a point printed in a reply whose object was scaled by `scale`.
    fn region_at(&self, point: &Value, scale: f64) -> &'static str {
        let (lo, hi) = self.bbox;
        let u =
            std::array::from_fn(|k| (point[k].as_f64().unwrap() / scale - lo[k]) / (hi[k] - lo[k]));
        (self.object.rule)(u)
    }

    /// The region where most of a grasp's contacts lie (ties go to the region listed first).
    fn region_of(&self, grasp: &Value, scale: f64) -> &'static str {
        let mut votes: BTreeMap<&'static str, usize> = BTreeMap::new();
        for c in grasp["contacts"].as_array().unwrap() {
            *votes.entry(self.region_at(&c["point"], scale)).or_default() += 1;
        }
        let most = votes.values().copied().max().unwrap_or(0);
        self.object
            .regions
            .iter()
            .copied()
            .find(|r| votes.get(r).copied() == Some(most))
            .unwrap_or("none")
    }

    /// `plan` with one preshape and contact distance. Every stable grasp is one a real hand
    /// can hold (issue 14), by the independent checker: no two unjoined links (`pairs`)
    /// overlap by more than 0.5 mm, no contact is farther than the contact distance.
    fn plan(&self, preshape: &str, distance: &str, pairs: &[(String, String)]) -> Outcome {
        let v = self.run(
            "plan",
            &[
                "-k",
                "50",
                "--preshape",
                preshape,
                "--contact-distance",
                distance,
            ],
        );
        let scale = v["object_scale"].as_f64().unwrap();
        let stable = grasp_checks::stable_grasps(&v);
        let limit: f64 = distance.parse().unwrap();
        let mut by_region = BTreeMap::new();
        for g in &stable {
            penetration::assert_no_self_overlap(g, pairs, 0.0005, 0.0005);
            let far = penetration::farthest_contact(g);
            assert!(
                far <= limit + 1e-9,
                "{} {preshape}: a contact lies {:.3} mm from the hand",
                self.object.name,
                far * 1e3
            );
            *by_region.entry(self.region_of(g, scale)).or_default() += 1;
        }
        Outcome {
            placements: v["placements"].as_u64().unwrap(),
            candidates: v["candidates"].as_u64().unwrap(),
            grasps: v["grasps"].as_array().unwrap().len(),
            stable: stable.len(),
            by_region,
        }
    }

    /// Where the placements of `graspdb match` lie (the matched object point), with the
    /// paper's filters (ΔS 0.3, a third kept by symmetry) or without them (ΔS 2, all kept),
    /// and each region's best rank by Ds: whether a region is proposed at all, and whether it
    /// reaches the 50 placements the final configuration tries.
    fn placements_by_region(&self, preshape: &str, filters: bool) -> String {
        let (tolerance, keep) = if filters {
            ("0.3", "0.3333333333333333")
        } else {
            ("2", "1")
        };
        let v = self.run(
            "match",
            &[
                "-k",
                "100000",
                "--preshape",
                preshape,
                "--shape-index-tolerance",
                tolerance,
                "--symmetry-keep",
                keep,
            ],
        );
        let scale = v["object_scale"].as_f64().unwrap();
        let mut count: BTreeMap<&str, (usize, u64)> = BTreeMap::new();
        for p in v["placements"].as_array().unwrap() {
            let e = count
                .entry(self.region_at(&p["position"], scale))
                .or_insert((0, u64::MAX));
            e.0 += 1;
            e.1 = e.1.min(p["rank"].as_u64().unwrap() + 1);
        }
        self.object
            .regions
            .iter()
            .map(|r| match count.get(r) {
                Some((n, best)) => format!("{r} {n} (#{best})"),
                None => format!("{r} 0"),
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// "REGION COUNT, ..." in the object's region order, or "—".
fn regions_text(object: &PaperObject, o: &Outcome) -> String {
    let parts: Vec<String> = object
        .regions
        .iter()
        .filter_map(|r| o.by_region.get(r).map(|n| format!("{r} {n}")))
        .collect();
    if parts.is_empty() {
        "—".into()
    } else {
        parts.join(", ")
    }
}

/// The cells as BENCHMARKS.md reports them.
const EXPECTED: &[&str] = &[
    "mug paper_closed 1 mm: 3 stable; handle 3",
    "mug paper_closed 6 mm: 5 stable; handle 5",
    "mug paper_open 1 mm: 6 stable; handle 1, body 5",
    "mug paper_open 6 mm: 8 stable; handle 1, body 7",
    "elephant paper_closed 1 mm: 3 stable; ears 2, body 1",
    "elephant paper_closed 6 mm: 8 stable; ears 4, trunk 1, body 3",
    "elephant paper_open 1 mm: 7 stable; trunk 2, body 5",
    "elephant paper_open 6 mm: 8 stable; ears 1, trunk 2, body 5",
    "horse paper_closed 1 mm: 6 stable; legs 1, body 5",
    "horse paper_closed 6 mm: 7 stable; body 6, head 1",
    "horse paper_open 1 mm: 3 stable; body 2, head 1",
    "horse paper_open 6 mm: 3 stable; body 2, head 1",
];

#[test]
fn paper_section_vi_stable_grasps_by_region_are_the_ones_benchmarks_md_reports() {
    let Some(dir) = graspdb_fixtures::shared_data::shared_data_dir() else {
        return;
    };
    let print = std::env::var_os("GRASPDB_SECTION_VI_TABLE").is_some();
    let hand = graspdb_schema::HandModel::from_toml_str(
        &std::fs::read_to_string(realbuild::repo_file("data/hands/sah.toml")).unwrap(),
        "sah.toml",
    )
    .unwrap();
    let pairs = penetration::checked_link_pairs(&hand);
    let meshes: Vec<PaperMesh> = OBJECTS.iter().map(|o| PaperMesh::new(&dir, o)).collect();
    let mut cells = Vec::new();
    for mesh in &meshes {
        for preshape in ["paper_closed", "paper_open"] {
            for distance in ["0.001", "0.006"] {
                cells.push((mesh, preshape, distance));
            }
        }
    }
    // Two plans at a time: each is one process, and the machine has two cores.
    let outcomes: Vec<Outcome> = std::thread::scope(|s| {
        let handles: Vec<_> = cells
            .chunks(cells.len().div_ceil(2))
            .map(|chunk| {
                let pairs = &pairs;
                s.spawn(move || {
                    chunk
                        .iter()
                        .map(|(m, p, d)| m.plan(p, d, pairs))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    let mut got = Vec::new();
    for ((mesh, preshape, distance), o) in cells.iter().zip(&outcomes) {
        let mm = (distance.parse::<f64>().unwrap() * 1e3).round();
        if print {
            println!(
                "| {} | {preshape} | {mm} mm | {} | {} | {} | {} | {} |",
                mesh.object.name,
                o.placements,
                o.candidates,
                o.grasps,
                o.stable,
                regions_text(mesh.object, o)
            );
        }
        got.push(format!(
            "{} {preshape} {mm} mm: {} stable; {}",
            mesh.object.name,
            o.stable,
            regions_text(mesh.object, o)
        ));
    }
    if print {
        for mesh in &meshes {
            for preshape in ["paper_closed", "paper_open"] {
                println!(
                    "| {} | {preshape} | {} | {} |",
                    mesh.object.name,
                    mesh.placements_by_region(preshape, true),
                    mesh.placements_by_region(preshape, false)
                );
            }
        }
    }
    assert_eq!(got, EXPECTED, "the §VI cells differ from BENCHMARKS.md");
}
