//! The triangles of a COLLADA (`.dae`) file, the mesh format of many URDF packages: every
//! `<triangles>` and `<polylist>` (polygons fan-triangulated) of every `<geometry>`, positions
//! scaled by `<asset><unit meter>`. Scene-node transforms are not applied: URDF tools read the
//! geometry in the file's coordinates, and so do we.

use super::xml::{child, numbers, parse_document, XmlContext};
use super::ImportError;
use nalgebra::Point3;
use std::collections::BTreeMap;
use std::path::Path;

/// Most indices read from one file (bounds the allocation a hostile file can ask for).
const MAX_INDICES: usize = 30_000_000;

/// Positions and triangles.
pub type Triangles = (Vec<Point3<f64>>, Vec<[u32; 3]>);

/// Positions and triangles of all geometries in the file.
pub fn read_collada(path: &Path) -> Result<Triangles, ImportError> {
    let text = std::fs::read_to_string(path).map_err(|e| ImportError::Io {
        file: path.display().to_string(),
        message: e.to_string(),
    })?;
    let doc = parse_document(&text, path)?;
    let cx = XmlContext::new(&doc, path);
    let root = doc.root_element();
    let unit = child(root, "asset")
        .and_then(|a| child(a, "unit"))
        .and_then(|u| u.attribute("meter"))
        .and_then(|m| m.trim().parse::<f64>().ok())
        .filter(|m| m.is_finite() && *m > 0.0)
        .unwrap_or(1.0);
    // Float sources by id, and `<vertices>` ids → their POSITION source id.
    let mut sources: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let mut vertices: BTreeMap<String, String> = BTreeMap::new();
    for n in root.descendants() {
        if n.has_tag_name("source") {
            if let (Some(id), Some(fa)) = (n.attribute("id"), child(n, "float_array")) {
                let v = numbers(fa.text().unwrap_or(""))
                    .ok_or_else(|| cx.invalid(fa, "not finite numbers"))?;
                sources.insert(id.to_string(), v);
            }
        } else if n.has_tag_name("vertices") {
            let pos = n
                .children()
                .find(|i| i.has_tag_name("input") && i.attribute("semantic") == Some("POSITION"));
            if let (Some(id), Some(src)) =
                (n.attribute("id"), pos.and_then(|p| p.attribute("source")))
            {
                vertices.insert(id.to_string(), src.trim_start_matches('#').to_string());
            }
        }
    }
    let mut positions: Vec<Point3<f64>> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    for prim in root
        .descendants()
        .filter(|n| n.has_tag_name("triangles") || n.has_tag_name("polylist"))
    {
        let inputs: Vec<roxmltree::Node> = prim
            .children()
            .filter(|n| n.has_tag_name("input"))
            .collect();
        let stride = inputs
            .iter()
            .filter_map(|i| i.attribute("offset").and_then(|o| o.parse::<usize>().ok()))
            .max()
            .map_or(1, |m| m + 1);
        let Some(vin) = inputs
            .iter()
            .find(|i| i.attribute("semantic") == Some("VERTEX"))
        else {
            return Err(cx.invalid(prim, "no VERTEX input"));
        };
        let offset = vin
            .attribute("offset")
            .and_then(|o| o.parse::<usize>().ok())
            .unwrap_or(0);
        let vid = vin
            .attribute("source")
            .unwrap_or("")
            .trim_start_matches('#');
        let src = vertices.get(vid).map(String::as_str).unwrap_or(vid);
        let Some(coords) = sources.get(src) else {
            return Err(cx.invalid(*vin, &format!("source \"{vid}\" not found")));
        };
        let base = positions.len();
        positions.extend(
            coords
                .chunks_exact(3)
                .map(|c| Point3::new(c[0] * unit, c[1] * unit, c[2] * unit)),
        );
        let p_text = child(prim, "p").and_then(|p| p.text()).unwrap_or("");
        let idx: Vec<usize> = p_text
            .split_whitespace()
            .take(MAX_INDICES)
            .map(|t| t.parse::<usize>())
            .collect::<Result<_, _>>()
            .map_err(|_| cx.invalid(prim, "<p> holds a value that is not an index"))?;
        let corner = |k: usize| -> Result<u32, ImportError> {
            let v = idx.get(k * stride + offset).copied().unwrap_or(usize::MAX);
            if v >= coords.len() / 3 {
                return Err(cx.invalid(prim, &format!("vertex index {v} out of range")));
            }
            u32::try_from(base + v).map_err(|_| cx.invalid(prim, "too many vertices"))
        };
        let counts: Vec<usize> = if prim.has_tag_name("polylist") {
            let vc = child(prim, "vcount").and_then(|v| v.text()).unwrap_or("");
            vc.split_whitespace()
                .map(|t| t.parse::<usize>())
                .collect::<Result<_, _>>()
                .map_err(|_| cx.invalid(prim, "<vcount> holds a value that is not a count"))?
        } else {
            vec![3; idx.len() / stride / 3]
        };
        let mut k = 0usize;
        for n in counts {
            if n >= 3 {
                let first = corner(k)?;
                for i in 1..n - 1 {
                    triangles.push([first, corner(k + i)?, corner(k + i + 1)?]);
                }
            }
            k += n;
        }
    }
    if triangles.is_empty() {
        return Err(ImportError::Invalid {
            file: path.display().to_string(),
            line: 1,
            reason: "no triangles in the COLLADA file".into(),
        });
    }
    Ok((positions, triangles))
}
