//! Binary glTF 2.0 (`.glb`) export of a [`Scene`], the JSON built with `gltf-json`.
//!
//! Layout: one scene whose single root node, `object_frame`, turns the object frame (z up, the
//! robotics convention) into glTF's y-up frame; under it one node per part, named after the
//! part, carrying the part's pose (translation + rotation) and, when the part has triangles,
//! a mesh of one indexed triangle primitive (POSITION and NORMAL as f32 VEC3, indices u32)
//! with its own material whose base colour is the part's colour. Materials are double-sided
//! (object meshes may be open) and non-metallic.
//!
//! One BIN buffer holds, part after part, positions, normals and indices; every view starts
//! on a 4-byte boundary (all components are 4 bytes), the JSON chunk is padded with spaces
//! and the BIN chunk with zeros to multiples of 4, as the GLB container requires. Position
//! accessors carry `min`/`max` computed from the f32 values written.

use super::{Scene, SceneError};
use gltf_json as json;
use json::validation::Checked::Valid;
use json::validation::USize64;
use std::collections::BTreeMap;
use std::path::Path;

const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// Writes `scene` as a `.glb` file at `path`.
pub fn write_glb(scene: &Scene, path: &Path) -> Result<(), SceneError> {
    super::write_file(path, &glb_bytes(scene)?)
}

/// The `.glb` file of `scene`, in memory.
pub fn glb_bytes(scene: &Scene) -> Result<Vec<u8>, SceneError> {
    scene.validate()?;
    let mut root = json::Root {
        asset: json::Asset {
            generator: Some(format!("graspdb {}", env!("CARGO_PKG_VERSION"))),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut bin: Vec<u8> = Vec::new();
    let buffer = json::Index::<json::Buffer>::new(0);
    let mut part_nodes = Vec::with_capacity(scene.parts.len());

    for part in &scene.parts {
        let mesh = if part.mesh.triangles.is_empty() {
            None
        } else {
            let positions: Vec<[f32; 3]> = part
                .mesh
                .positions
                .iter()
                .map(|p| f32x3(&p.coords))
                .collect();
            let normals: Vec<[f32; 3]> = part.mesh.normals.iter().map(f32x3).collect();
            let (min, max) = f32_bounds(&positions);
            // Positions, then normals: one vertex-attribute view each.
            let [pos_view, nrm_view] = [&positions, &normals].map(|v| {
                push_view(
                    &mut root,
                    &mut bin,
                    buffer,
                    bytes_of_vec3(v),
                    json::buffer::Target::ArrayBuffer,
                )
            });
            let indices: Vec<u8> = part
                .mesh
                .triangles
                .iter()
                .flatten()
                .flat_map(|i| i.to_le_bytes())
                .collect();
            let idx_view = push_view(
                &mut root,
                &mut bin,
                buffer,
                indices,
                json::buffer::Target::ElementArrayBuffer,
            );
            let n = positions.len();
            let pos_acc = root.push(accessor(
                pos_view,
                n,
                json::accessor::ComponentType::F32,
                json::accessor::Type::Vec3,
                Some((min, max)),
            ));
            let nrm_acc = root.push(accessor(
                nrm_view,
                n,
                json::accessor::ComponentType::F32,
                json::accessor::Type::Vec3,
                None,
            ));
            let idx_acc = root.push(accessor(
                idx_view,
                3 * part.mesh.triangles.len(),
                json::accessor::ComponentType::U32,
                json::accessor::Type::Scalar,
                None,
            ));
            let material = root.push(json::Material {
                name: Some(part.name.clone()),
                double_sided: true,
                alpha_mode: Valid(if part.color[3] < 1.0 {
                    json::material::AlphaMode::Blend
                } else {
                    json::material::AlphaMode::Opaque
                }),
                pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                    base_color_factor: json::material::PbrBaseColorFactor(part.color),
                    metallic_factor: json::material::StrengthFactor(0.0),
                    roughness_factor: json::material::StrengthFactor(0.8),
                    ..Default::default()
                },
                ..Default::default()
            });
            let mut attributes = BTreeMap::new();
            attributes.insert(Valid(json::mesh::Semantic::Positions), pos_acc);
            attributes.insert(Valid(json::mesh::Semantic::Normals), nrm_acc);
            Some(root.push(json::Mesh {
                extensions: None,
                extras: Default::default(),
                name: Some(part.name.clone()),
                primitives: vec![json::mesh::Primitive {
                    attributes,
                    extensions: None,
                    extras: Default::default(),
                    indices: Some(idx_acc),
                    material: Some(material),
                    mode: Valid(json::mesh::Mode::Triangles),
                    targets: None,
                }],
                weights: None,
            }))
        };
        let t = part.pose.translation.vector;
        let q = part.pose.rotation.coords; // [x, y, z, w]
        let qf = [q.x as f32, q.y as f32, q.z as f32, q.w as f32];
        let qn = qf.iter().map(|v| v * v).sum::<f32>().sqrt();
        part_nodes.push(root.push(json::Node {
            mesh,
            name: Some(part.name.clone()),
            translation: Some([t.x as f32, t.y as f32, t.z as f32]),
            rotation: Some(json::scene::UnitQuaternion(qf.map(|v| v / qn))),
            ..Default::default()
        }));
    }

    // Object frame (z up) → glTF (y up): −90° about x maps +z to +y.
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let frame = root.push(json::Node {
        name: Some("object_frame".into()),
        children: Some(part_nodes),
        rotation: Some(json::scene::UnitQuaternion([-h, 0.0, 0.0, h])),
        ..Default::default()
    });
    let scene_index = root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: Some("graspdb".into()),
        nodes: vec![frame],
    });
    root.scene = Some(scene_index);
    root.buffers.push(json::Buffer {
        byte_length: USize64::from(bin.len()),
        extensions: None,
        extras: Default::default(),
        name: None,
        uri: None,
    });

    let mut json_bytes = json::serialize::to_vec(&root).map_err(|e| SceneError::Encode {
        what: "glTF JSON",
        reason: e.to_string(),
    })?;
    pad(&mut json_bytes, b' ');
    pad(&mut bin, 0);
    let total = 12 + 8 + json_bytes.len() + 8 + bin.len();
    let total32 = u32::try_from(total).map_err(|_| SceneError::TooLarge {
        format: "glb",
        reason: format!("{total} bytes exceed the 4 GiB GLB limit"),
    })?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(GLB_MAGIC);
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    out.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(&CHUNK_JSON.to_le_bytes());
    out.extend_from_slice(&json_bytes);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(&CHUNK_BIN.to_le_bytes());
    out.extend_from_slice(&bin);
    Ok(out)
}

fn pad(bytes: &mut Vec<u8>, with: u8) {
    while !bytes.len().is_multiple_of(4) {
        bytes.push(with);
    }
}

fn bytes_of_vec3(v: &[[f32; 3]]) -> Vec<u8> {
    v.iter().flatten().flat_map(|c| c.to_le_bytes()).collect()
}

fn f32_bounds(v: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
    v.iter().fold(
        ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
        |(lo, hi), p| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])],
                [hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])],
            )
        },
    )
}

/// Appends `data` to the BIN buffer as a new view, aligned to 4 bytes.
fn push_view(
    root: &mut json::Root,
    bin: &mut Vec<u8>,
    buffer: json::Index<json::Buffer>,
    data: Vec<u8>,
    target: json::buffer::Target,
) -> json::Index<json::buffer::View> {
    pad(bin, 0);
    let offset = bin.len();
    bin.extend_from_slice(&data);
    root.push(json::buffer::View {
        buffer,
        byte_length: USize64::from(data.len()),
        byte_offset: Some(USize64::from(offset)),
        byte_stride: None,
        extensions: None,
        extras: Default::default(),
        name: None,
        target: Some(Valid(target)),
    })
}

fn accessor(
    view: json::Index<json::buffer::View>,
    count: usize,
    component: json::accessor::ComponentType,
    type_: json::accessor::Type,
    bounds: Option<([f32; 3], [f32; 3])>,
) -> json::Accessor {
    json::Accessor {
        buffer_view: Some(view),
        byte_offset: Some(USize64(0)),
        count: USize64::from(count),
        component_type: Valid(json::accessor::GenericComponentType(component)),
        extensions: None,
        extras: Default::default(),
        type_: Valid(type_),
        min: bounds.map(|(lo, _)| json::Value::from(lo.to_vec())),
        max: bounds.map(|(_, hi)| json::Value::from(hi.to_vec())),
        name: None,
        normalized: false,
        sparse: None,
    }
}

/// A vector as glTF's f32 triple.
fn f32x3(v: &nalgebra::Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}
