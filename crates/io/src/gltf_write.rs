//! The GLB writer: a [`Scene`] to one self-contained binary glTF file.

use std::io::Write;
use std::path::Path;

use serde_json::{json, Map, Value};

use crate::error::Error;
use crate::scene::{Scene, Transform};

const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;

/// The binary chunk being built, with its buffer views and accessors.
#[derive(Default)]
struct Binary {
    bytes: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Binary {
    fn view(&mut self, data: &[u8], target: Option<u32>) -> usize {
        while !self.bytes.len().is_multiple_of(4) {
            self.bytes.push(0);
        }
        let mut v = json!({"buffer": 0, "byteOffset": self.bytes.len(), "byteLength": data.len()});
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.bytes.extend_from_slice(data);
        self.views.push(v);
        self.views.len() - 1
    }

    /// A float accessor over `values`, `width` components per element.
    fn floats(&mut self, values: &[f32], width: usize, with_bounds: bool) -> usize {
        let data: Vec<u8> = values.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&data, Some(ARRAY_BUFFER));
        let kind = ["SCALAR", "VEC2", "VEC3", "VEC4"][width - 1];
        let mut a = json!({"bufferView": view, "componentType": FLOAT, "count": values.len() / width, "type": kind});
        if with_bounds {
            let mut min = vec![f32::INFINITY; width];
            let mut max = vec![f32::NEG_INFINITY; width];
            for e in values.chunks_exact(width) {
                for k in 0..width {
                    min[k] = min[k].min(e[k]);
                    max[k] = max[k].max(e[k]);
                }
            }
            a["min"] = json!(min);
            a["max"] = json!(max);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    fn indices(&mut self, values: &[u32]) -> usize {
        let data: Vec<u8> = values.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&data, Some(ELEMENT_ARRAY_BUFFER));
        self.accessors.push(json!({"bufferView": view, "componentType": UNSIGNED_INT, "count": values.len(), "type": "SCALAR"}));
        self.accessors.len() - 1
    }
}

fn put(object: &mut Map<String, Value>, key: &str, value: Option<Value>) {
    if let Some(v) = value {
        object.insert(key.to_string(), v);
    }
}

/// The GLB bytes of `scene`: every primitive's wedges as vertices (`POSITION` with bounds,
/// `NORMAL`, `TEXCOORD_n`, `COLOR_0` as float RGBA) with `UNSIGNED_INT` indices, images embedded
/// in the binary chunk, and materials, samplers, node extensions and extras as given.
/// Primitives without triangles are left out (glTF forbids empty accessors).
pub fn glb_bytes(scene: &Scene) -> Vec<u8> {
    let mut bin = Binary::default();
    let meshes: Vec<Value> = scene
        .meshes
        .iter()
        .map(|m| {
            let primitives: Vec<Value> = m
                .primitives
                .iter()
                .filter(|p| p.mesh.triangle_count() > 0)
                .map(|p| {
                    let mesh = &p.mesh;
                    let positions: Vec<f32> = mesh
                        .wedge_positions()
                        .iter()
                        .flat_map(|&w| mesh.positions()[w as usize].to_array())
                        .collect();
                    let mut attributes = Map::new();
                    attributes.insert("POSITION".into(), json!(bin.floats(&positions, 3, true)));
                    let a = mesh.attributes();
                    if let Some(n) = &a.normals {
                        let flat: Vec<f32> = n.iter().flat_map(|v| v.to_array()).collect();
                        attributes.insert("NORMAL".into(), json!(bin.floats(&flat, 3, false)));
                    }
                    for (k, uv) in a.uvs.iter().enumerate() {
                        let flat: Vec<f32> = uv.iter().flat_map(|v| v.to_array()).collect();
                        attributes.insert(format!("TEXCOORD_{k}"), json!(bin.floats(&flat, 2, false)));
                    }
                    if let Some(c) = &a.colors {
                        let flat: Vec<f32> = c.iter().flat_map(|v| v.to_array()).collect();
                        attributes.insert("COLOR_0".into(), json!(bin.floats(&flat, 4, false)));
                    }
                    let corners: Vec<u32> = mesh.corners().iter().flatten().copied().collect();
                    let mut prim = json!({"attributes": attributes, "indices": bin.indices(&corners), "mode": 4});
                    if let Some(mat) = p.material {
                        prim["material"] = json!(mat);
                    }
                    prim
                })
                .collect();
            let mut o = Map::new();
            put(&mut o, "name", m.name.clone().map(Value::from));
            o.insert("primitives".into(), Value::Array(primitives));
            put(&mut o, "extras", m.extras.clone());
            Value::Object(o)
        })
        .collect();
    let images: Vec<Value> = scene
        .images
        .iter()
        .map(|i| {
            let view = bin.view(&i.data, None);
            let mut o = Map::new();
            put(&mut o, "name", i.name.clone().map(Value::from));
            o.insert("bufferView".into(), json!(view));
            o.insert("mimeType".into(), json!(i.mime_type));
            Value::Object(o)
        })
        .collect();
    let textures: Vec<Value> = scene
        .textures
        .iter()
        .map(|t| {
            let mut o = Map::new();
            put(&mut o, "name", t.name.clone().map(Value::from));
            put(&mut o, "source", t.source.map(Value::from));
            put(&mut o, "sampler", t.sampler.map(Value::from));
            put(&mut o, "extensions", t.extensions.clone());
            Value::Object(o)
        })
        .collect();
    let nodes: Vec<Value> = scene
        .nodes
        .iter()
        .map(|n| {
            let mut o = Map::new();
            put(&mut o, "name", n.name.clone().map(Value::from));
            match n.transform {
                Transform::Matrix(m) => {
                    if m != glam::Mat4::IDENTITY.to_cols_array() {
                        o.insert("matrix".into(), json!(m));
                    }
                }
                Transform::Trs {
                    translation,
                    rotation,
                    scale,
                } => {
                    if translation != [0.0; 3] {
                        o.insert("translation".into(), json!(translation));
                    }
                    if rotation != [0.0, 0.0, 0.0, 1.0] {
                        o.insert("rotation".into(), json!(rotation));
                    }
                    if scale != [1.0; 3] {
                        o.insert("scale".into(), json!(scale));
                    }
                }
            }
            put(&mut o, "mesh", n.mesh.map(Value::from));
            if !n.children.is_empty() {
                o.insert("children".into(), json!(n.children));
            }
            put(&mut o, "extensions", n.extensions.clone());
            put(&mut o, "extras", n.extras.clone());
            Value::Object(o)
        })
        .collect();
    let mut root = Map::new();
    root.insert(
        "asset".into(),
        json!({"version": "2.0", "generator": "curvlod"}),
    );
    let mut list = |key: &str, values: Vec<Value>| {
        if !values.is_empty() {
            root.insert(key.to_string(), Value::Array(values));
        }
    };
    list(
        "extensionsUsed",
        scene.extensions_used.iter().map(|e| json!(e)).collect(),
    );
    list(
        "extensionsRequired",
        scene.extensions_required.iter().map(|e| json!(e)).collect(),
    );
    list("scenes", vec![json!({"nodes": scene.roots})]);
    list("nodes", nodes);
    list("meshes", meshes);
    list("materials", scene.materials.clone());
    list("textures", textures);
    list("samplers", scene.samplers.clone());
    list("images", images);
    list("accessors", std::mem::take(&mut bin.accessors));
    list("bufferViews", std::mem::take(&mut bin.views));
    while !bin.bytes.len().is_multiple_of(4) {
        bin.bytes.push(0);
    }
    if !bin.bytes.is_empty() {
        root.insert("buffers".into(), json!([{"byteLength": bin.bytes.len()}]));
    }
    root.insert("scene".into(), json!(0));
    let mut json_chunk = Value::Object(root).to_string().into_bytes();
    while !json_chunk.len().is_multiple_of(4) {
        json_chunk.push(b' ');
    }
    let total = 12
        + 8
        + json_chunk.len()
        + if bin.bytes.is_empty() {
            0
        } else {
            8 + bin.bytes.len()
        };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_chunk.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json_chunk);
    if !bin.bytes.is_empty() {
        out.extend_from_slice(&(bin.bytes.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin.bytes);
    }
    out
}

/// Writes `scene` as a GLB file (atomically; see [`crate::write_atomic`]).
pub fn write_glb(path: impl AsRef<Path>, scene: &Scene) -> Result<(), Error> {
    let bytes = glb_bytes(scene);
    crate::write_atomic(path, |w| w.write_all(&bytes))
}
