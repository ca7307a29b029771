//! The GLB writer: a [`Scene`] to one self-contained binary glTF file.

use std::io::Write;
use std::path::Path;

use rayon::prelude::*;
use serde_json::{json, Map, Value};

use crate::error::{Error, ErrorKind};
use curvlod_scene::{Node, PositionGrid, Scene, Transform};

const FLOAT: u32 = 5126;
const BYTE: u32 = 5120;
const UNSIGNED_BYTE: u32 = 5121;
const UNSIGNED_INT: u32 = 5125;
const UNSIGNED_SHORT: u32 = 5123;
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;

const MESH_QUANTIZATION: &str = "KHR_mesh_quantization";
const TEXTURE_TRANSFORM: &str = "KHR_texture_transform";
const MESHOPT_COMPRESSION: &str = "EXT_meshopt_compression";

/// Bits of a quantized normal component (gltfpack's default, `-vn 8`).
pub const NORMAL_BITS: u32 = 8;
/// Bits of a quantized texture coordinate, over the material's UV range (gltfpack's default,
/// `-vt 12`).
pub const UV_BITS: u32 = 12;

/// The UV frame of one material: `uv = offset + scale · q / (2^UV_BITS − 1)` for the stored
/// 12-bit integers `q`, which are written as `UNSIGNED_SHORT` normalized (so the texture
/// transform's scale carries the factor 65535 / 4095).
#[derive(Clone, Copy, Debug, PartialEq)]
struct UvFrame {
    offset: [f32; 2],
    scale: [f32; 2],
}

impl UvFrame {
    fn quantize(&self, uv: [f32; 2]) -> [u16; 2] {
        let top = ((1u32 << UV_BITS) - 1) as f32;
        std::array::from_fn(|k| {
            ((uv[k] - self.offset[k]) / self.scale[k] * top)
                .round()
                .clamp(0.0, top) as u16
        })
    }

    /// The `KHR_texture_transform` scale that maps the normalized stored values back.
    fn transform_scale(&self) -> [f32; 2] {
        let top = ((1u32 << UV_BITS) - 1) as f32;
        self.scale.map(|s| s * 65535.0 / top)
    }
}

/// How a view's bytes go into the file.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    /// Vertex attributes, `stride` bytes per vertex.
    Vertices(usize),
    /// Triangle indices, `stride` bytes per index.
    Indices(usize),
    /// Anything else (images), never compressed.
    Other,
}

/// The binary chunk being built, with its buffer views and accessors.
#[derive(Default)]
struct Binary {
    bytes: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
    /// With `EXT_meshopt_compression`: the uncompressed size the fallback buffer (buffer 1,
    /// no data) describes so far.
    compress: bool,
    fallback: usize,
}

fn align4(bytes: &mut Vec<u8>) {
    while !bytes.len().is_multiple_of(4) {
        bytes.push(0);
    }
}

/// `data` as `[u8; N]` elements, for meshopt's typed vertex encoder.
fn encode_vertices_n<const N: usize>(data: &[u8]) -> Vec<u8> {
    let v: Vec<[u8; N]> = data
        .chunks_exact(N)
        .map(|c| c.try_into().expect("chunks of N"))
        .collect();
    // Vertex codec version 0: the one EXT_meshopt_compression specifies.
    meshopt::encode_vertex_buffer_level(&v, 2, Some(0)).expect("a bounded output buffer")
}

fn encode_vertices(data: &[u8], stride: usize) -> Vec<u8> {
    match stride {
        4 => encode_vertices_n::<4>(data),
        8 => encode_vertices_n::<8>(data),
        12 => encode_vertices_n::<12>(data),
        16 => encode_vertices_n::<16>(data),
        _ => unreachable!("the writer's strides are 4, 8, 12 or 16 bytes"),
    }
}

impl Binary {
    fn view(&mut self, data: &[u8], kind: Kind) -> usize {
        align4(&mut self.bytes);
        let compressed = match kind {
            Kind::Vertices(stride) if self.compress => {
                Some((encode_vertices(data, stride), stride, "ATTRIBUTES"))
            }
            Kind::Indices(stride) if self.compress => {
                let indices: Vec<u32> = match stride {
                    2 => data
                        .chunks_exact(2)
                        .map(|c| u16::from_le_bytes([c[0], c[1]]) as u32)
                        .collect(),
                    _ => data
                        .chunks_exact(4)
                        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                        .collect(),
                };
                let vertices = indices.iter().max().map_or(0, |&m| m as usize + 1);
                let encoded =
                    meshopt::encode_index_buffer(&indices, vertices).expect("a bounded buffer");
                Some((encoded, stride, "TRIANGLES"))
            }
            _ => None,
        };
        let mut v = match compressed {
            Some((encoded, stride, mode)) => {
                while !self.fallback.is_multiple_of(4) {
                    self.fallback += 1;
                }
                let v = json!({
                    "buffer": 1,
                    "byteOffset": self.fallback,
                    "byteLength": data.len(),
                    "extensions": {MESHOPT_COMPRESSION: {
                        "buffer": 0,
                        "byteOffset": self.bytes.len(),
                        "byteLength": encoded.len(),
                        "byteStride": stride,
                        "count": data.len() / stride,
                        "mode": mode,
                    }},
                });
                self.fallback += data.len();
                self.bytes.extend_from_slice(&encoded);
                v
            }
            None => {
                let v =
                    json!({"buffer": 0, "byteOffset": self.bytes.len(), "byteLength": data.len()});
                self.bytes.extend_from_slice(data);
                v
            }
        };
        match kind {
            Kind::Vertices(stride) => {
                v["byteStride"] = json!(stride);
                v["target"] = json!(ARRAY_BUFFER);
            }
            Kind::Indices(_) => v["target"] = json!(ELEMENT_ARRAY_BUFFER),
            Kind::Other => {}
        }
        self.views.push(v);
        self.views.len() - 1
    }

    /// A vertex accessor: `data` holds `count` elements of `stride` bytes, each `width`
    /// components of `component` type (padded to the stride).
    fn attribute(
        &mut self,
        data: &[u8],
        stride: usize,
        width: usize,
        component: u32,
        normalized: bool,
        bounds: Option<(Vec<f64>, Vec<f64>)>,
    ) -> usize {
        let view = self.view(data, Kind::Vertices(stride));
        let kind = ["SCALAR", "VEC2", "VEC3", "VEC4"][width - 1];
        let mut a = json!({"bufferView": view, "componentType": component, "count": data.len() / stride, "type": kind});
        if normalized {
            a["normalized"] = json!(true);
        }
        if let Some((min, max)) = bounds {
            a["min"] = json!(min);
            a["max"] = json!(max);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    /// A float accessor over `values`, `width` components per element.
    fn floats(&mut self, values: &[f32], width: usize, with_bounds: bool) -> usize {
        let data: Vec<u8> = values.iter().flat_map(|x| x.to_le_bytes()).collect();
        let bounds = with_bounds.then(|| {
            bounds_of(
                values
                    .chunks_exact(width)
                    .map(|e| e.iter().map(|&x| x as f64).collect()),
            )
        });
        self.attribute(&data, 4 * width, width, FLOAT, false, bounds)
    }

    /// An index accessor: `UNSIGNED_INT`, or `UNSIGNED_SHORT` when `short` (every index
    /// under 65 536).
    fn indices(&mut self, values: &[u32], short: bool) -> usize {
        let (data, kind, stride): (Vec<u8>, u32, usize) = if short {
            let data = values
                .iter()
                .flat_map(|&x| (x as u16).to_le_bytes())
                .collect();
            (data, UNSIGNED_SHORT, 2)
        } else {
            (
                values.iter().flat_map(|x| x.to_le_bytes()).collect(),
                UNSIGNED_INT,
                4,
            )
        };
        let view = self.view(&data, Kind::Indices(stride));
        self.accessors.push(json!({"bufferView": view, "componentType": kind, "count": values.len(), "type": "SCALAR"}));
        self.accessors.len() - 1
    }
}

/// Per-component min and max of `elements`.
fn bounds_of(elements: impl Iterator<Item = Vec<f64>>) -> (Vec<f64>, Vec<f64>) {
    let mut min: Vec<f64> = Vec::new();
    let mut max: Vec<f64> = Vec::new();
    for e in elements {
        if min.is_empty() {
            min = e.clone();
            max = e;
            continue;
        }
        for k in 0..e.len() {
            min[k] = min[k].min(e[k]);
            max[k] = max[k].max(e[k]);
        }
    }
    (min, max)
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
    /// `KHR_mesh_quantization` (required), at gltfpack's default precisions: positions as
    /// 14-bit integers on each scene mesh's [`PositionGrid`] (`UNSIGNED_SHORT`, the node
    /// carries the dequantization), normals as 8-bit normalized `BYTE`s, texture coordinates
    /// as 12-bit values over the material's UV range (`UNSIGNED_SHORT` normalized, with a
    /// `KHR_texture_transform` on the material's textures, required too), colours as
    /// normalized `UNSIGNED_BYTE`s. A material whose textures already rotate their UVs keeps
    /// float UVs. 16-bit indices where they fit.
    pub quantize: bool,
    /// `EXT_meshopt_compression` (required) on every vertex and index view: meshopt's vertex
    /// codec (version 0) and index codec, the views pointing into a fallback buffer without
    /// data as the extension specifies for a required compression. Images are not touched.
    pub compress: bool,
}

impl GlbOptions {
    /// This value with [`GlbOptions::optimize`] set to `optimize`.
    pub fn with_optimize(mut self, optimize: bool) -> Self {
        self.optimize = optimize;
        self
    }

    /// This value with [`GlbOptions::quantize`] set to `quantize`.
    pub fn with_quantize(mut self, quantize: bool) -> Self {
        self.quantize = quantize;
        self
    }

    /// This value with [`GlbOptions::compress`] set to `compress`.
    pub fn with_compress(mut self, compress: bool) -> Self {
        self.compress = compress;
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
    // Fetch order: each wedge gets the next slot the first time a corner uses it, so the
    // vertex buffer is read front to back. This is what `meshopt_optimizeVertexFetchRemap`
    // computes, done here because meshopt 0.7's wrapper truncates its remap table to the
    // used count, which loses the slots of wedges past that count when some are unused.
    let mut remap = vec![u32::MAX; wedges];
    let mut order = Vec::with_capacity(wedges);
    let indices = cached
        .iter()
        .map(|&c| {
            let slot = &mut remap[c as usize];
            if *slot == u32::MAX {
                *slot = order.len() as u32;
                order.push(c);
            }
            *slot
        })
        .collect();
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

/// The UV frame of every material whose primitives' texture coordinates are quantized:
/// the range of all their UV sets, over every mesh of the scene. A material whose textures
/// already rotate their coordinates gets none (its UVs stay floats).
fn uv_frames(scene: &Scene) -> Vec<Option<UvFrame>> {
    // Index materials.len() stands for "no material".
    let mut ranges: Vec<Option<([f32; 2], [f32; 2])>> = vec![None; scene.materials.len() + 1];
    for m in &scene.meshes {
        for p in m.primitives.iter().filter(|p| p.mesh.triangle_count() > 0) {
            let slot = p
                .material
                .filter(|&i| i < scene.materials.len())
                .unwrap_or(scene.materials.len());
            for set in &p.mesh.attributes().uvs {
                for uv in set {
                    let r =
                        ranges[slot].get_or_insert(([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]));
                    for k in 0..2 {
                        r.0[k] = r.0[k].min(uv[k]);
                        r.1[k] = r.1[k].max(uv[k]);
                    }
                }
            }
        }
    }
    ranges
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            let (min, max) = r?;
            if !(min.iter().chain(&max).all(|x| x.is_finite())) {
                return None;
            }
            if scene.materials.get(i).is_some_and(rotates_uvs) {
                return None;
            }
            let scale = std::array::from_fn(|k| {
                if max[k] > min[k] {
                    max[k] - min[k]
                } else {
                    1.0
                }
            });
            Some(UvFrame { offset: min, scale })
        })
        .collect()
}

/// Calls `f` on every texture reference (`…Texture` with an `index`) in a material, its
/// extensions included.
fn texture_infos(value: &mut Value, f: &mut dyn FnMut(&mut Map<String, Value>)) {
    match value {
        Value::Object(map) => {
            for (key, v) in map.iter_mut() {
                if key.ends_with("Texture") {
                    if let Value::Object(info) = v {
                        if info.contains_key("index") {
                            f(info);
                            continue;
                        }
                    }
                }
                texture_infos(v, f);
            }
        }
        Value::Array(list) => list.iter_mut().for_each(|v| texture_infos(v, f)),
        _ => {}
    }
}

/// Whether a material's textures rotate their coordinates (`KHR_texture_transform.rotation`).
fn rotates_uvs(material: &Value) -> bool {
    let mut rotates = false;
    texture_infos(&mut material.clone(), &mut |info| {
        let r = info
            .get("extensions")
            .and_then(|e| e.get(TEXTURE_TRANSFORM))
            .and_then(|t| t.get("rotation"))
            .and_then(Value::as_f64)
            .unwrap_or(0.0);
        rotates |= r != 0.0;
    });
    rotates
}

/// `material` with the dequantization of `frame` composed into each texture reference's
/// `KHR_texture_transform` (uv' = offset + scale·uv, then the transform it had).
fn dequantize_material(material: &Value, frame: &UvFrame) -> Value {
    let mut out = material.clone();
    texture_infos(&mut out, &mut |info| {
        let ext = info.entry("extensions").or_insert_with(|| json!({}));
        if !ext.is_object() {
            *ext = json!({});
        }
        let old = ext
            .get(TEXTURE_TRANSFORM)
            .cloned()
            .unwrap_or_else(|| json!({}));
        let pair = |key: &str, default: f32| -> [f32; 2] {
            match old.get(key).and_then(Value::as_array) {
                Some(a) if a.len() == 2 => {
                    std::array::from_fn(|k| a[k].as_f64().map_or(default, |x| x as f32))
                }
                _ => [default; 2],
            }
        };
        let (o, s) = (pair("offset", 0.0), pair("scale", 1.0));
        let scale = frame.transform_scale();
        let mut t = old.as_object().cloned().unwrap_or_default();
        t.insert(
            "offset".into(),
            json!([o[0] + s[0] * frame.offset[0], o[1] + s[1] * frame.offset[1]]),
        );
        t.insert("scale".into(), json!([s[0] * scale[0], s[1] * scale[1]]));
        ext[TEXTURE_TRANSFORM] = Value::Object(t);
    });
    out
}

/// `transform` followed by the dequantization `offset + step · q` (applied first).
fn dequantized(transform: Transform, grid: &PositionGrid) -> Transform {
    match transform {
        Transform::Trs {
            translation,
            rotation,
            scale,
        } => {
            // T·R·S·(O·s) = (T + R·(S·o))·R·(S·s): the uniform step commutes with R.
            let offset = glam::Vec3::from_array(grid.offset) * glam::Vec3::from_array(scale);
            let moved = glam::Quat::from_array(rotation) * offset;
            Transform::Trs {
                translation: (glam::Vec3::from_array(translation) + moved).to_array(),
                rotation,
                scale: scale.map(|x| x * grid.step),
            }
        }
        Transform::Matrix(m) => {
            let d = glam::Mat4::from_scale_rotation_translation(
                glam::Vec3::splat(grid.step),
                glam::Quat::IDENTITY,
                glam::Vec3::from_array(grid.offset),
            );
            Transform::Matrix((glam::Mat4::from_cols_array(&m) * d).to_cols_array())
        }
    }
}

/// The bytes of `values` (`bytes` of each component), `width` components per element, each
/// element padded with zeros to `stride` bytes (glTF aligns vertex elements to 4 bytes).
fn packed<T: Copy>(
    values: &[T],
    width: usize,
    stride: usize,
    bytes: impl Fn(T) -> Vec<u8>,
) -> Vec<u8> {
    let mut out = Vec::with_capacity(values.len() / width * stride);
    for e in values.chunks_exact(width) {
        let start = out.len();
        for &x in e {
            out.extend(bytes(x));
        }
        out.resize(start + stride, 0);
    }
    out
}

/// [`glb_bytes`] laid out as `options` say, with the sizes written.
pub fn glb_bytes_with(scene: &Scene, options: &GlbOptions) -> (Vec<u8>, GlbSizes) {
    let mut bin = Binary {
        compress: options.compress,
        ..Binary::default()
    };
    let uv_frames = if options.quantize {
        uv_frames(scene)
    } else {
        Vec::new()
    };
    let no_material = scene.materials.len();
    let mut grids: Vec<Option<PositionGrid>> = Vec::with_capacity(scene.meshes.len());
    let mut mesh_bytes = Vec::with_capacity(scene.meshes.len());
    // Each primitive's written vertices and indices, all at once in parallel: meshopt's
    // vertex-cache order is most of the writer's time on a chain of levels, and each
    // primitive's is its own (the same whatever the thread count).
    let orders: Vec<Vec<(Vec<u32>, Vec<u32>)>> = scene
        .meshes
        .par_iter()
        .map(|m| {
            m.primitives
                .par_iter()
                .filter(|p| p.mesh.triangle_count() > 0)
                .map(|p| {
                    let mesh = &p.mesh;
                    let corners: Vec<u32> = mesh.corners().iter().flatten().copied().collect();
                    // Which wedge each written vertex is, and the indices into them.
                    if options.optimize {
                        gpu_order(&corners, mesh.wedge_count())
                    } else {
                        ((0..mesh.wedge_count() as u32).collect(), corners)
                    }
                })
                .collect()
        })
        .collect();
    let meshes: Vec<Value> = scene
        .meshes
        .iter()
        .zip(orders)
        .map(|(m, orders)| {
            let start = bin.bytes.len();
            let grid = options
                .quantize
                .then(|| PositionGrid::over(m.primitives.iter().map(|p| &p.mesh)))
                .flatten();
            grids.push(grid);
            let primitives: Vec<Value> = m
                .primitives
                .iter()
                .filter(|p| p.mesh.triangle_count() > 0)
                .zip(orders)
                .map(|(p, (order, corners))| {
                    let mesh = &p.mesh;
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
                    let position = match &grid {
                        Some(g) => {
                            let q: Vec<u16> = positions
                                .chunks_exact(3)
                                .flat_map(|p| g.quantize([p[0], p[1], p[2]]))
                                .collect();
                            let bounds = bounds_of(q.chunks_exact(3).map(|e| e.iter().map(|&x| x as f64).collect()));
                            let data = packed(&q, 3, 8, |x| x.to_le_bytes().to_vec());
                            bin.attribute(&data, 8, 3, UNSIGNED_SHORT, false, Some(bounds))
                        }
                        None => bin.floats(&positions, 3, true),
                    };
                    attributes.insert("POSITION".into(), json!(position));
                    let a = mesh.attributes();
                    if let Some(n) = &a.normals {
                        let flat = gather(3, &|w| n[w].to_array().to_vec());
                        let accessor = if options.quantize {
                            let q: Vec<i8> = flat
                                .iter()
                                .map(|&x| meshopt::quantize_snorm(x, NORMAL_BITS) as i8)
                                .collect();
                            let data = packed(&q, 3, 4, |x| x.to_le_bytes().to_vec());
                            bin.attribute(&data, 4, 3, BYTE, true, None)
                        } else {
                            bin.floats(&flat, 3, false)
                        };
                        attributes.insert("NORMAL".into(), json!(accessor));
                    }
                    let slot = p.material.filter(|&i| i < no_material).unwrap_or(no_material);
                    let frame = uv_frames.get(slot).copied().flatten();
                    for (k, uv) in a.uvs.iter().enumerate() {
                        let flat = gather(2, &|w| uv[w].to_array().to_vec());
                        let accessor = match &frame {
                            Some(f) => {
                                let q: Vec<u16> = flat
                                    .chunks_exact(2)
                                    .flat_map(|e| f.quantize([e[0], e[1]]))
                                    .collect();
                                let data = packed(&q, 2, 4, |x| x.to_le_bytes().to_vec());
                                bin.attribute(&data, 4, 2, UNSIGNED_SHORT, true, None)
                            }
                            None => bin.floats(&flat, 2, false),
                        };
                        attributes.insert(format!("TEXCOORD_{k}"), json!(accessor));
                    }
                    if let Some(c) = &a.colors {
                        let flat = gather(4, &|w| c[w].to_array().to_vec());
                        let accessor = if options.quantize {
                            let q: Vec<u8> = flat
                                .iter()
                                .map(|&x| meshopt::quantize_unorm(x.clamp(0.0, 1.0), 8) as u8)
                                .collect();
                            bin.attribute(&q, 4, 4, UNSIGNED_BYTE, true, None)
                        } else {
                            bin.floats(&flat, 4, false)
                        };
                        attributes.insert("COLOR_0".into(), json!(accessor));
                    }
                    let short = (options.optimize || options.quantize || options.compress)
                        && order.len() <= 65_536;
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
    let materials: Vec<Value> = scene
        .materials
        .iter()
        .enumerate()
        .map(|(i, m)| match uv_frames.get(i).copied().flatten() {
            Some(frame) => dequantize_material(m, &frame),
            None => m.clone(),
        })
        .collect();
    let uvs_quantized = scene.materials.iter().enumerate().any(|(i, m)| {
        let mut textured = false;
        texture_infos(&mut m.clone(), &mut |_| textured = true);
        textured && uv_frames.get(i).copied().flatten().is_some()
    });
    // The nodes, each mesh node carrying its mesh's dequantization (a node with children
    // hands its mesh to a new child, so that the children keep their own space).
    let mut scene_nodes = scene.nodes.clone();
    if options.quantize {
        for n in 0..scene_nodes.len() {
            let Some(grid) = scene_nodes[n]
                .mesh
                .and_then(|m| grids.get(m).copied().flatten())
            else {
                continue;
            };
            if scene_nodes[n].children.is_empty() {
                scene_nodes[n].transform = dequantized(scene_nodes[n].transform, &grid);
            } else {
                let child = Node {
                    name: scene_nodes[n].name.as_ref().map(|s| format!("{s}_mesh")),
                    transform: dequantized(Transform::default(), &grid),
                    mesh: scene_nodes[n].mesh.take(),
                    ..Node::default()
                };
                scene_nodes.push(child);
                let id = scene_nodes.len() - 1;
                scene_nodes[n].children.push(id);
            }
        }
    }
    let images: Vec<Value> = scene
        .images
        .iter()
        .map(|i| {
            let view = bin.view(&i.data, Kind::Other);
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
    let nodes: Vec<Value> = scene_nodes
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
    let mut used = scene.extensions_used.clone();
    let mut required = scene.extensions_required.clone();
    let mut add = |name: &str| {
        for list in [&mut used, &mut required] {
            if !list.iter().any(|e| e == name) {
                list.push(name.to_string());
            }
        }
    };
    if options.quantize {
        add(MESH_QUANTIZATION);
        if uvs_quantized {
            add(TEXTURE_TRANSFORM);
        }
    }
    if bin.fallback > 0 {
        add(MESHOPT_COMPRESSION);
    }
    list("extensionsUsed", used.iter().map(|e| json!(e)).collect());
    list(
        "extensionsRequired",
        required.iter().map(|e| json!(e)).collect(),
    );
    list("scenes", vec![json!({"nodes": scene.roots})]);
    list("nodes", nodes);
    list("meshes", meshes);
    list("materials", materials);
    list("textures", textures);
    list("samplers", scene.samplers.clone());
    list("images", images);
    list("accessors", std::mem::take(&mut bin.accessors));
    list("bufferViews", std::mem::take(&mut bin.views));
    while !bin.bytes.len().is_multiple_of(4) {
        bin.bytes.push(0);
    }
    if !bin.bytes.is_empty() || bin.fallback > 0 {
        let mut buffers = vec![json!({"byteLength": bin.bytes.len()})];
        if bin.fallback > 0 {
            // The compressed views' fallback: no data, as the extension allows when required.
            buffers.push(json!({"byteLength": bin.fallback, "extensions": {MESHOPT_COMPRESSION: {"fallback": true}}}));
        }
        root.insert("buffers".into(), json!(buffers));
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
        let (optimized, sizes) = glb_bytes_with(&scene, &GlbOptions::default().with_optimize(true));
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
            glb_bytes_with(&scene, &GlbOptions::default().with_optimize(true)).0,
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

    #[test]
    fn the_gpu_order_drops_unused_wedges_wherever_they_are() {
        // Wedges 0, 2 and 5 of 7 are used by no corner (a simplified level can leave such
        // wedges behind): the order keeps the four used ones and the corners point at them.
        let corners = [6u32, 1, 3, 3, 1, 4];
        let (order, indices) = gpu_order(&corners, 7);
        assert_eq!(order.len(), 4);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, [1, 3, 4, 6]);
        let back: Vec<u32> = indices.iter().map(|&i| order[i as usize]).collect();
        // The same triangles (the cache order may rotate or reorder them).
        let tris = |c: &[u32]| {
            let mut t: Vec<[u32; 3]> = c
                .chunks(3)
                .map(|t| {
                    let k = (0..3).min_by_key(|&k| t[k]).unwrap();
                    [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
                })
                .collect();
            t.sort_unstable();
            t
        };
        assert_eq!(tris(&back), tris(&corners));
    }

    /// The largest distance from a position of `a` to the nearest position of `b`.
    fn furthest(a: &curvlod_mesh::Mesh, b: &curvlod_mesh::Mesh) -> f32 {
        a.positions()
            .iter()
            .map(|p| {
                b.positions()
                    .iter()
                    .map(|q| p.distance(*q))
                    .fold(f32::INFINITY, f32::min)
            })
            .fold(0.0, f32::max)
    }

    fn json_of(glb: &[u8]) -> Value {
        let len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        serde_json::from_slice(&glb[20..20 + len]).unwrap()
    }

    #[test]
    fn quantized_and_compressed_outputs_read_back_within_the_grid() {
        let mesh = shapes::bumpy_blob(3);
        let scene = Scene::from_mesh(&mesh, Vec::new()).unwrap();
        let optimized = GlbOptions::default().with_optimize(true);
        let (plain, plain_sizes) = glb_bytes_with(&scene, &optimized);
        let grid = PositionGrid::over([&mesh]).unwrap();
        let mut sizes = Vec::new();
        for (quantize, compress) in [(true, false), (false, true), (true, true)] {
            let options = GlbOptions {
                optimize: true,
                quantize,
                compress,
            };
            let (bytes, s) = glb_bytes_with(&scene, &options);
            assert_eq!(s.total, bytes.len());
            let back = crate::read_bytes("q.glb", &bytes).unwrap();
            assert_eq!(back.mesh.triangle_count(), mesh.triangle_count());
            // Every vertex within the grid's error of an input vertex, and back: the same
            // surface up to quantization.
            let bound = if quantize {
                grid.max_error() * 1.001
            } else {
                0.0
            };
            assert!(
                furthest(&back.mesh, &mesh) <= bound + 1e-6,
                "{quantize} {compress}"
            );
            assert!(
                furthest(&mesh, &back.mesh) <= bound + 1e-6,
                "{quantize} {compress}"
            );
            if !quantize {
                assert_eq!(
                    triangles(&back.mesh),
                    triangles(&mesh),
                    "compression is lossless"
                );
            }
            let json = json_of(&bytes);
            let required: Vec<&str> = json["extensionsRequired"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_str().unwrap())
                .collect();
            assert_eq!(required.contains(&MESH_QUANTIZATION), quantize);
            assert_eq!(required.contains(&MESHOPT_COMPRESSION), compress);
            // Deterministic.
            assert_eq!(glb_bytes_with(&scene, &options).0, bytes);
            sizes.push(s.total);
        }
        assert!(
            sizes.iter().all(|&s| s < plain_sizes.total),
            "{sizes:?} vs {}",
            plain.len()
        );
        assert!(sizes[2] < sizes[0] && sizes[2] < sizes[1], "{sizes:?}");
    }

    #[test]
    fn the_position_grid_moves_points_at_most_its_max_error() {
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 2.0, 3.0],
            [0.123_456, 1.777_7, 2.999_9],
        ];
        let grid = PositionGrid::of(points).unwrap();
        assert!((grid.step - 3.0 / 16383.0).abs() < 1e-9);
        for p in points {
            let q = grid.snap(p);
            let d = (0..3).map(|k| (q[k] - p[k]).powi(2)).sum::<f32>().sqrt();
            assert!(d <= grid.max_error() * 1.0001, "{d} > {}", grid.max_error());
            // Snapping is idempotent.
            assert_eq!(grid.snap(q), q);
        }
        assert_eq!(grid.quantize([1.0, 2.0, 3.0])[2], 16383);
    }

    #[test]
    fn quantized_uvs_get_a_texture_transform_that_maps_them_back() {
        let mesh = shapes::bumpy_blob(2);
        let n = mesh.wedge_count();
        let uv: Vec<glam::Vec2> = (0..n)
            .map(|i| glam::Vec2::new(2.0 + i as f32 / n as f32, -1.0 + 0.5 * (i % 7) as f32))
            .collect();
        let mut parts = mesh.clone().into_parts();
        parts.attributes.uvs = vec![uv.clone()];
        let mesh = curvlod_mesh::Mesh::from_parts(parts).unwrap();
        let material = json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}});
        let mut scene = Scene::from_mesh(&mesh, vec![material]).unwrap();
        // A 1×1 PNG.
        let png: &[u8] = &[
            137, 80, 78, 71, 13, 10, 26, 10, 0, 0, 0, 13, 73, 72, 68, 82, 0, 0, 0, 1, 0, 0, 0, 1,
            8, 6, 0, 0, 0, 31, 21, 196, 137, 0, 0, 0, 13, 73, 68, 65, 84, 120, 218, 99, 252, 207,
            192, 80, 15, 0, 4, 133, 1, 128, 132, 169, 140, 33, 0, 0, 0, 0, 73, 69, 78, 68, 174, 66,
            96, 130,
        ];
        scene.images.push(curvlod_scene::Image {
            name: None,
            mime_type: "image/png".into(),
            data: png.to_vec(),
        });
        scene.textures.push(curvlod_scene::Texture {
            source: Some(0),
            ..Default::default()
        });
        let options = GlbOptions {
            optimize: false,
            quantize: true,
            compress: false,
        };
        let (bytes, _) = glb_bytes_with(&scene, &options);
        let json = json_of(&bytes);
        let t = &json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"]
            [TEXTURE_TRANSFORM];
        let offset: Vec<f32> = t["offset"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap() as f32)
            .collect();
        let scale: Vec<f32> = t["scale"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap() as f32)
            .collect();
        let back = crate::read_bytes("uv.glb", &bytes).unwrap();
        let scene_back = back.scene.unwrap();
        let read = &scene_back.meshes[0].primitives[0].mesh.attributes().uvs[0];
        assert_eq!(read.len(), uv.len());
        let range = [1.0, 3.0];
        for (r, u) in read.iter().zip(&uv) {
            for k in 0..2 {
                let mapped = offset[k] + scale[k] * r[k];
                // Within half a 12-bit step of the range.
                assert!(
                    (mapped - u[k]).abs() <= 0.5 * range[k] / 4095.0 + 1e-5,
                    "{mapped} vs {}",
                    u[k]
                );
            }
        }
    }
}
