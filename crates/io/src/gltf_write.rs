//! The GLB writer: a [`Scene`] to one self-contained binary glTF file.

use std::io::Write;
use std::path::Path;

use serde_json::{json, Map, Value};

use crate::error::{Error, ErrorKind};
use curvlod_scene::{Scene, Transform};

const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;
const UNSIGNED_SHORT: u32 = 5123;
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

    /// An index accessor: `UNSIGNED_INT`, or `UNSIGNED_SHORT` when `short` (every index
    /// under 65 536).
    fn indices(&mut self, values: &[u32], short: bool) -> usize {
        let (data, kind): (Vec<u8>, u32) = if short {
            let data = values
                .iter()
                .flat_map(|&x| (x as u16).to_le_bytes())
                .collect();
            (data, UNSIGNED_SHORT)
        } else {
            (
                values.iter().flat_map(|x| x.to_le_bytes()).collect(),
                UNSIGNED_INT,
            )
        };
        let view = self.view(&data, Some(ELEMENT_ARRAY_BUFFER));
        self.accessors.push(json!({"bufferView": view, "componentType": kind, "count": values.len(), "type": "SCALAR"}));
        self.accessors.len() - 1
    }
}

/// How [`glb_bytes_with`] lays out the geometry.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct GlbOptions {
    /// Reorder each primitive for the GPU with meshoptimizer: triangles for the post-transform
    /// vertex cache (`meshopt_optimizeVertexCache`), then vertices in the order the triangles
    /// first use them (`meshopt_optimizeVertexFetch`), and 16-bit indices where a primitive
    /// has under 65 536 vertices. The same triangles and vertices, deterministically ordered.
    /// Default `false`: the mesh's own order, as [`glb_bytes`] writes it.
    pub optimize: bool,
}

impl GlbOptions {
    /// This value with [`GlbOptions::optimize`] set to `optimize`.
    pub fn with_optimize(mut self, optimize: bool) -> Self {
        self.optimize = optimize;
        self
    }
}

/// What [`glb_bytes_with`] wrote: the file's size and each scene mesh's share of it.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GlbSizes {
    /// Bytes of the whole file.
    pub total: usize,
    /// Per scene mesh (in the scene's order), the bytes of its accessors' data.
    pub meshes: Vec<usize>,
}

/// The GPU order of one primitive: which wedge goes in each new vertex slot, and the corners
/// rewritten to the new slots (see [`GlbOptions::optimize`]).
fn gpu_order(corners: &[u32], wedges: usize) -> (Vec<u32>, Vec<u32>) {
    let cached = meshopt::optimize_vertex_cache(corners, wedges);
    let remap = meshopt::optimize_vertex_fetch_remap(&cached, wedges);
    let used = remap.iter().filter(|&&r| r != u32::MAX).count();
    let mut order = vec![0u32; used];
    for (old, &new) in remap.iter().enumerate() {
        if new != u32::MAX {
            order[new as usize] = old as u32;
        }
    }
    let indices = cached.iter().map(|&c| remap[c as usize]).collect();
    (order, indices)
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
    glb_bytes_with(scene, &GlbOptions::default()).0
}

/// [`glb_bytes`] laid out as `options` say, with the sizes written.
pub fn glb_bytes_with(scene: &Scene, options: &GlbOptions) -> (Vec<u8>, GlbSizes) {
    let mut bin = Binary::default();
    let mut mesh_bytes = Vec::with_capacity(scene.meshes.len());
    let meshes: Vec<Value> = scene
        .meshes
        .iter()
        .map(|m| {
            let start = bin.bytes.len();
            let primitives: Vec<Value> = m
                .primitives
                .iter()
                .filter(|p| p.mesh.triangle_count() > 0)
                .map(|p| {
                    let mesh = &p.mesh;
                    let corners: Vec<u32> = mesh.corners().iter().flatten().copied().collect();
                    // Which wedge each written vertex is, and the indices into them.
                    let (order, corners) = if options.optimize {
                        gpu_order(&corners, mesh.wedge_count())
                    } else {
                        ((0..mesh.wedge_count() as u32).collect(), corners)
                    };
                    let gather = |width: usize, get: &dyn Fn(usize) -> Vec<f32>| -> Vec<f32> {
                        let mut out = Vec::with_capacity(order.len() * width);
                        for &w in &order {
                            out.extend(get(w as usize));
                        }
                        out
                    };
                    let wedge_positions = mesh.wedge_positions();
                    let positions = gather(3, &|w| {
                        mesh.positions()[wedge_positions[w] as usize].to_array().to_vec()
                    });
                    let mut attributes = Map::new();
                    attributes.insert("POSITION".into(), json!(bin.floats(&positions, 3, true)));
                    let a = mesh.attributes();
                    if let Some(n) = &a.normals {
                        let flat = gather(3, &|w| n[w].to_array().to_vec());
                        attributes.insert("NORMAL".into(), json!(bin.floats(&flat, 3, false)));
                    }
                    for (k, uv) in a.uvs.iter().enumerate() {
                        let flat = gather(2, &|w| uv[w].to_array().to_vec());
                        attributes.insert(format!("TEXCOORD_{k}"), json!(bin.floats(&flat, 2, false)));
                    }
                    if let Some(c) = &a.colors {
                        let flat = gather(4, &|w| c[w].to_array().to_vec());
                        attributes.insert("COLOR_0".into(), json!(bin.floats(&flat, 4, false)));
                    }
                    let short = options.optimize && order.len() <= 65_536;
                    let mut prim = json!({"attributes": attributes, "indices": bin.indices(&corners, short), "mode": 4});
                    if let Some(mat) = p.material {
                        prim["material"] = json!(mat);
                    }
                    prim
                })
                .collect();
            mesh_bytes.push(bin.bytes.len() - start);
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
    let sizes = GlbSizes {
        total: out.len(),
        meshes: mesh_bytes,
    };
    (out, sizes)
}

/// Writes `scene` as a GLB file (atomically; see [`crate::write_atomic`]).
pub fn write_glb(path: impl AsRef<Path>, scene: &Scene) -> Result<(), Error> {
    write_glb_with(path, scene, &GlbOptions::default()).map(|_| ())
}

/// [`write_glb`] laid out as `options` say; returns the sizes written.
pub fn write_glb_with(
    path: impl AsRef<Path>,
    scene: &Scene,
    options: &GlbOptions,
) -> Result<GlbSizes, Error> {
    if let Some(n) = scene.nodes.iter().position(|n| !n.transform.is_finite()) {
        return Err(Error::new(
            path.as_ref(),
            None,
            ErrorKind::Malformed(format!(
                "node {n} has a transform that is not finite (glTF holds only finite numbers)"
            )),
        ));
    }
    let (bytes, sizes) = glb_bytes_with(scene, options);
    crate::write_atomic(path, |w| w.write_all(&bytes))?;
    Ok(sizes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use curvlod_mesh::shapes;

    /// Each triangle as its three corner positions, rotated to start at the smallest, sorted:
    /// the same surface whatever the vertex and triangle order.
    fn triangles(mesh: &curvlod_mesh::Mesh) -> Vec<[[u32; 3]; 3]> {
        let mut out: Vec<[[u32; 3]; 3]> = (0..mesh.triangle_count())
            .map(|t| {
                let c = mesh
                    .triangle_positions(t)
                    .map(|p| p.to_array().map(f32::to_bits));
                let first = (0..3).min_by_key(|&k| c[k]).unwrap();
                [c[first], c[(first + 1) % 3], c[(first + 2) % 3]]
            })
            .collect();
        out.sort_unstable();
        out
    }

    #[test]
    fn optimized_output_reads_back_as_the_same_surface_with_short_indices() {
        let mesh = shapes::bumpy_blob(3);
        let scene = Scene::from_mesh(&mesh, Vec::new()).unwrap();
        let (plain, plain_sizes) = glb_bytes_with(&scene, &GlbOptions::default());
        let (optimized, sizes) = glb_bytes_with(&scene, &GlbOptions { optimize: true });
        assert_ne!(plain, optimized, "the order changed");
        assert!(
            sizes.total < plain_sizes.total,
            "16-bit indices are smaller"
        );
        assert_eq!(sizes.meshes.len(), 1);
        let back = crate::read_bytes("optimized.glb", &optimized).unwrap();
        assert_eq!(triangles(&back.mesh), triangles(&mesh));
        // Deterministic: the same bytes again.
        assert_eq!(
            glb_bytes_with(&scene, &GlbOptions { optimize: true }).0,
            optimized
        );
    }

    #[test]
    fn the_vertex_cache_order_needs_fewer_vertex_shader_runs() {
        let mesh = shapes::bumpy_blob(4);
        let corners: Vec<u32> = mesh.corners().iter().flatten().copied().collect();
        let (_, optimized) = gpu_order(&corners, mesh.wedge_count());
        let acmr = |indices: &[u32]| {
            meshopt::analyze_vertex_cache(indices, mesh.wedge_count(), 16, 0, 0).acmr
        };
        assert!(
            acmr(&optimized) < acmr(&corners),
            "{} vs {}",
            acmr(&optimized),
            acmr(&corners)
        );
    }
}
