//! The bytes behind a glTF document: its buffers (the GLB BIN chunk, data URIs, files beside
//! it), decompressed where `EXT_meshopt_compression` says so, and accessors read whatever their
//! component type (`KHR_mesh_quantization` stores positions, normals and texture coordinates as
//! normalized or plain integers).
//!
//! `KHR_draco_mesh_compression` primitives are decoded with draco-core.
//!
//! Memory: a buffer is never larger than what holds it (the BIN chunk, the data URI, the file
//! on disk, which must be a regular file: a URI naming `/dev/zero` is refused, not read
//! forever), and an accessor is read only after its whole extent has been checked against its
//! buffer. The one allocation larger than the file is decompression, which is what
//! compression is for: a meshopt view decodes to at most [`MAX_DECODED_RATIO`] times its
//! compressed size and a file to at most [`MAX_DECODED_BYTES`] in all.

use std::path::{Path, PathBuf};

use base64::Engine;
use gltf::accessor::{DataType, Dimensions};
use gltf::buffer::Data;
use serde_json::Value;

use crate::error::{Error, ErrorKind, Location};

/// Extensions whose data this module decodes, so that a file requiring them can be read. The
/// scene that comes out holds plain floats, so none of them is required to write it back.
pub(crate) const DECODED: &[&str] = &[
    "EXT_meshopt_compression",
    "KHR_mesh_quantization",
    "KHR_draco_mesh_compression",
];

/// The most bytes all of a file's meshopt views may decode to: 2 GiB.
pub const MAX_DECODED_BYTES: u64 = 2 << 30;

/// The most bytes one meshopt view may decode to per compressed byte. meshopt's codecs reach
/// about 64:1 on constant attributes; 1024 leaves room for any real stream and refuses a
/// header that claims gigabytes over a few bytes.
pub const MAX_DECODED_RATIO: u64 = 1024;

fn element(kind: &str, index: usize) -> Option<Location> {
    Some(Location::Element {
        kind: kind.into(),
        index,
    })
}

/// The `EXT_meshopt_compression` object of `raw[list][index]`, if any.
fn meshopt<'a>(raw: &'a Value, list: &str, index: usize) -> Option<&'a Value> {
    raw.get(list)?
        .get(index)?
        .get("extensions")?
        .get("EXT_meshopt_compression")
}

/// Decodes `%xx` escapes of a relative URI into a file name.
pub(crate) fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The file a non-data URI names, relative to `dir` unless absolute.
pub(crate) fn uri_file(dir: &Path, uri: &str) -> PathBuf {
    let name = percent_decode(uri.strip_prefix("file://").unwrap_or(uri));
    dir.join(name)
}

/// Reads a file that a glTF document or an OBJ `mtllib` names: a regular file only (not a
/// device, a pipe or a folder), read whole.
pub(crate) fn read_named_file(file: &Path) -> std::io::Result<Vec<u8>> {
    let meta = std::fs::metadata(file)?;
    if !meta.is_file() {
        return Err(std::io::Error::other("not a regular file"));
    }
    std::fs::read(file)
}

/// The payload of a base64 `data:` URI.
pub(crate) fn data_uri(uri: &str) -> Option<Result<Vec<u8>, String>> {
    let rest = uri.strip_prefix("data:")?;
    Some(match rest.split_once(";base64,") {
        Some((_, payload)) => base64::engine::general_purpose::STANDARD
            .decode(payload)
            .map_err(|e| format!("bad base64 in a data URI: {e}")),
        None => Err("a data URI that is not base64".into()),
    })
}

/// Every buffer of the document, each at least as long as its `byteLength`. Buffers that only
/// exist to receive meshopt-decoded data (`"fallback": true`) are filled by [`decode_meshopt`].
pub(crate) fn load_buffers(
    path: &Path,
    raw: &Value,
    document: &gltf::Document,
    dir: &Path,
    mut blob: Option<Vec<u8>>,
) -> Result<Vec<Data>, Error> {
    let mut out = Vec::new();
    for buffer in document.buffers() {
        let i = buffer.index();
        let at = || element("buffer", i);
        let fail = |msg: String| Error::new(path, at(), ErrorKind::Malformed(msg));
        let fallback = meshopt(raw, "buffers", i)
            .and_then(|m| m.get("fallback"))
            .and_then(Value::as_bool)
            == Some(true);
        if fallback {
            out.push(Data(Vec::new()));
            continue;
        }
        let mut data = match buffer.source() {
            gltf::buffer::Source::Bin => blob.take().ok_or_else(|| {
                fail("the buffer has no uri and the file has no GLB BIN chunk for it".into())
            })?,
            gltf::buffer::Source::Uri(uri) => match data_uri(uri) {
                Some(decoded) => decoded.map_err(fail)?,
                None => {
                    let file = uri_file(dir, uri);
                    read_named_file(&file).map_err(|e| {
                        fail(format!(
                            "cannot read its file {} (uri {uri:?}): {e}",
                            file.display()
                        ))
                    })?
                }
            },
        };
        if data.len() < buffer.length() {
            return Err(Error::new(
                path,
                at(),
                ErrorKind::Truncated {
                    what: format!("buffer {i}"),
                    needed: buffer.length() as u64,
                    available: data.len() as u64,
                },
            ));
        }
        while !data.len().is_multiple_of(4) {
            data.push(0);
        }
        out.push(Data(data));
    }
    Ok(out)
}

/// One meshopt-compressed buffer view, as its extension object describes it.
struct Compressed {
    buffer: usize,
    offset: usize,
    length: usize,
    stride: usize,
    count: usize,
    mode: String,
    filter: String,
}

impl Compressed {
    fn parse(ext: &Value) -> Result<Compressed, String> {
        let int = |key: &str, default: Option<u64>| -> Result<usize, String> {
            match ext.get(key) {
                None => default.map(|d| d as usize).ok_or(format!("no {key}")),
                Some(v) => v
                    .as_u64()
                    .and_then(|x| usize::try_from(x).ok())
                    .ok_or(format!("{key} {v} is not a byte count")),
            }
        };
        let text = |key: &str, default: &str| {
            ext.get(key)
                .and_then(Value::as_str)
                .unwrap_or(default)
                .to_string()
        };
        Ok(Compressed {
            buffer: int("buffer", None)?,
            offset: int("byteOffset", Some(0))?,
            length: int("byteLength", None)?,
            stride: int("byteStride", None)?,
            count: int("count", None)?,
            mode: text("mode", ""),
            filter: text("filter", "NONE"),
        })
    }

    /// Decodes `source` (the compressed bytes) into `count × stride` bytes.
    fn decode(&self, source: &[u8]) -> Result<Vec<u8>, String> {
        let (stride, count) = (self.stride, self.count);
        let mut bytes = match self.mode.as_str() {
            "ATTRIBUTES" => {
                if stride == 0 || stride % 4 != 0 || stride > 256 {
                    return Err(format!(
                        "ATTRIBUTES stride {stride} is not a multiple of 4 up to 256"
                    ));
                }
                decode_vertices(source, count, stride)?
            }
            "TRIANGLES" | "INDICES" => {
                if self.mode == "TRIANGLES" && count % 3 != 0 {
                    return Err(format!("TRIANGLES count {count} is not a multiple of 3"));
                }
                let triangles = self.mode == "TRIANGLES";
                let words: Vec<u32> = match (stride, triangles) {
                    (2, true) => widen(meshopt::decode_index_buffer::<u16>(source, count)),
                    (4, true) => meshopt::decode_index_buffer::<u32>(source, count),
                    (2, false) => widen(meshopt::decode_index_sequence::<u16>(source, count)),
                    (4, false) => meshopt::decode_index_sequence::<u32>(source, count),
                    _ => return Err(format!("index stride {stride} is not 2 or 4")),
                }
                .map_err(|e| format!("meshopt cannot decode the indices: {e:?}"))?;
                match stride {
                    2 => words
                        .iter()
                        .flat_map(|&w| (w as u16).to_le_bytes())
                        .collect(),
                    _ => words.iter().flat_map(|&w| w.to_le_bytes()).collect(),
                }
            }
            other => return Err(format!("unknown mode {other:?}")),
        };
        apply_filter(&self.filter, &mut bytes, stride)?;
        Ok(bytes)
    }
}

fn widen(r: meshopt::Result<Vec<u16>>) -> meshopt::Result<Vec<u32>> {
    r.map(|v| v.into_iter().map(u32::from).collect())
}

/// A vertex of `N` bytes, for meshopt's typed vertex decoder.
#[derive(Clone, Copy)]
struct Bytes<const N: usize>([u8; N]);

impl<const N: usize> Default for Bytes<N> {
    fn default() -> Self {
        Bytes([0; N])
    }
}

fn decode_n<const N: usize>(source: &[u8], count: usize) -> Result<Vec<u8>, String> {
    let v: Vec<Bytes<N>> = meshopt::decode_vertex_buffer(source, count)
        .map_err(|e| format!("meshopt cannot decode the vertices: {e:?}"))?;
    Ok(v.iter().flat_map(|b| b.0).collect())
}

/// meshopt's vertex decoder for a stride known only at run time (a multiple of 4, up to 256).
fn decode_vertices(source: &[u8], count: usize, stride: usize) -> Result<Vec<u8>, String> {
    macro_rules! strides {
        ($($n:literal)*) => {
            match stride {
                $($n => decode_n::<$n>(source, count),)*
                _ => Err(format!("stride {stride} is not a multiple of 4 up to 256")),
            }
        };
    }
    strides!(4 8 12 16 20 24 28 32 36 40 44 48 52 56 60 64 68 72 76 80 84 88 92 96 100 104 108
        112 116 120 124 128 132 136 140 144 148 152 156 160 164 168 172 176 180 184 188 192 196
        200 204 208 212 216 220 224 228 232 236 240 244 248 252 256)
}

/// Applies a meshopt filter in place on `bytes`, `stride` bytes per element.
fn apply_filter(filter: &str, bytes: &mut [u8], stride: usize) -> Result<(), String> {
    fn typed<T: Copy, const K: usize>(
        bytes: &mut [u8],
        from: impl Fn([u8; K]) -> T,
        to: impl Fn(T) -> [u8; K],
        run: impl FnOnce(&mut [[T; 4]]),
    ) {
        let mut v: Vec<[T; 4]> = bytes
            .chunks_exact(4 * K)
            .map(|c| std::array::from_fn(|j| from(c[j * K..(j + 1) * K].try_into().unwrap())))
            .collect();
        run(&mut v);
        for (c, e) in bytes.chunks_exact_mut(4 * K).zip(&v) {
            for j in 0..4 {
                c[j * K..(j + 1) * K].copy_from_slice(&to(e[j]));
            }
        }
    }
    let i8s = |b: &mut [u8], run: fn(&mut [[i8; 4]])| {
        typed::<i8, 1>(b, i8::from_le_bytes, i8::to_le_bytes, run)
    };
    let i16s = |b: &mut [u8], run: fn(&mut [[i16; 4]])| {
        typed::<i16, 2>(b, i16::from_le_bytes, i16::to_le_bytes, run)
    };
    // Colours decode to unsigned normalized components, the rest to signed ones.
    let u8s = |b: &mut [u8], run: fn(&mut [[u8; 4]])| {
        typed::<u8, 1>(b, u8::from_le_bytes, u8::to_le_bytes, run)
    };
    let u16s = |b: &mut [u8], run: fn(&mut [[u16; 4]])| {
        typed::<u16, 2>(b, u16::from_le_bytes, u16::to_le_bytes, run)
    };
    match (filter, stride) {
        ("NONE", _) => {}
        ("OCTAHEDRAL", 4) => i8s(bytes, meshopt::decode_filter_oct),
        ("OCTAHEDRAL", 8) => i16s(bytes, meshopt::decode_filter_oct),
        ("QUATERNION", 8) => i16s(bytes, meshopt::decode_filter_quat),
        ("COLOR", 4) => u8s(bytes, meshopt::decode_filter_color),
        ("COLOR", 8) => u16s(bytes, meshopt::decode_filter_color),
        ("EXPONENTIAL", s) if s % 4 == 0 => {
            let mut v: Vec<[u32; 1]> = bytes
                .chunks_exact(4)
                .map(|c| [u32::from_le_bytes(c.try_into().unwrap())])
                .collect();
            meshopt::decode_filter_exp(&mut v);
            for (c, e) in bytes.chunks_exact_mut(4).zip(&v) {
                c.copy_from_slice(&e[0].to_le_bytes());
            }
        }
        (f, s) => return Err(format!("filter {f} does not apply to stride {s}")),
    }
    Ok(())
}

/// Decodes every `EXT_meshopt_compression` buffer view into its (fallback) buffer, which is
/// allocated here at its `byteLength` once the limits allow it.
pub(crate) fn decode_meshopt(
    path: &Path,
    raw: &Value,
    document: &gltf::Document,
    buffers: &mut [Data],
) -> Result<(), Error> {
    let views: Vec<(gltf::buffer::View, &Value)> = document
        .views()
        .filter_map(|v| meshopt(raw, "bufferViews", v.index()).map(|e| (v, e)))
        .collect();
    // Fallback buffers are sized by their byteLength, which only decoding fills: check it
    // against what the compressed views could produce before allocating.
    let mut compressed_total: u64 = 0;
    for (view, ext) in &views {
        let fail = |m: String| {
            Error::new(
                path,
                element("buffer view", view.index()),
                ErrorKind::Malformed(format!("EXT_meshopt_compression: {m}")),
            )
        };
        let c = Compressed::parse(ext).map_err(fail)?;
        compressed_total += c.length as u64;
    }
    let budget = (compressed_total.saturating_mul(MAX_DECODED_RATIO)).min(MAX_DECODED_BYTES);
    let mut fallback_total: u64 = 0;
    for buffer in document.buffers() {
        if buffers[buffer.index()].0.is_empty() && buffer.length() > 0 {
            fallback_total += buffer.length() as u64;
            if fallback_total > budget {
                return Err(Error::new(
                    path,
                    element("buffer", buffer.index()),
                    ErrorKind::Malformed(format!(
                        "EXT_meshopt_compression fallback buffers of {fallback_total} bytes, more than {budget} that {compressed_total} compressed bytes may decode to"
                    )),
                ));
            }
            buffers[buffer.index()].0 = vec![0; buffer.length().next_multiple_of(4)];
        }
    }
    for (view, ext) in views {
        let fail = |m: String| {
            Error::new(
                path,
                element("buffer view", view.index()),
                ErrorKind::Malformed(format!("EXT_meshopt_compression: {m}")),
            )
        };
        let c = Compressed::parse(ext).map_err(fail)?;
        let size = c
            .count
            .checked_mul(c.stride)
            .filter(|&s| s <= view.length())
            .ok_or_else(|| {
                fail(format!(
                    "{} elements of {} bytes do not fit the view's {} bytes",
                    c.count,
                    c.stride,
                    view.length()
                ))
            })?;
        if (size as u64) > (c.length as u64).saturating_mul(MAX_DECODED_RATIO) {
            return Err(fail(format!(
                "{size} bytes from {} compressed bytes is more than the {MAX_DECODED_RATIO}:1 curvlod accepts",
                c.length
            )));
        }
        let source = buffers
            .get(c.buffer)
            .and_then(|b| b.0.get(c.offset..c.offset.checked_add(c.length)?))
            .ok_or_else(|| {
                fail(format!(
                    "the compressed bytes {}..{} are not in buffer {}",
                    c.offset,
                    c.offset.saturating_add(c.length),
                    c.buffer
                ))
            })?;
        let decoded = c.decode(source).map_err(fail)?;
        let target = view.buffer().index();
        let at = view.offset();
        let slot = buffers
            .get_mut(target)
            .and_then(|b| b.0.get_mut(at..at.checked_add(decoded.len())?))
            .ok_or_else(|| {
                fail(format!(
                    "the view ({} bytes at {at}) lies outside buffer {target}",
                    decoded.len()
                ))
            })?;
        slot.copy_from_slice(&decoded);
    }
    Ok(())
}

/// The byte size of one component.
fn component_size(t: DataType) -> usize {
    match t {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

/// One component as f32: a float as is, an integer as its value, or mapped to [0, 1] / [−1, 1]
/// when the accessor is normalized (the glTF rules: `max(c / 127, −1)` for bytes, and so on).
fn component(t: DataType, normalized: bool, b: &[u8]) -> f32 {
    match t {
        DataType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        DataType::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
        DataType::I8 => {
            let v = b[0] as i8 as f32;
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U8 => {
            let v = b[0] as f32;
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        DataType::I16 => {
            let v = i16::from_le_bytes([b[0], b[1]]) as f32;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U16 => {
            let v = u16::from_le_bytes([b[0], b[1]]) as f32;
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
    }
}

/// The element at `bytes[at..]` of an accessor of `N` components.
fn element_at<const N: usize>(t: DataType, normalized: bool, bytes: &[u8]) -> [f32; N] {
    let size = component_size(t);
    std::array::from_fn(|k| component(t, normalized, &bytes[k * size..]))
}

/// Reads an accessor of `N` components of any component type as f32 (normalized or not),
/// sparse substitutions included. The caller has checked its extent with `check_accessor`.
pub(crate) fn read_f32<const N: usize>(
    accessor: &gltf::Accessor,
    buffers: &[Data],
) -> Option<Vec<[f32; N]>> {
    let dims = match accessor.dimensions() {
        Dimensions::Scalar => 1,
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 => 4,
        _ => return None,
    };
    if dims != N {
        return None;
    }
    let t = accessor.data_type();
    let normalized = accessor.normalized();
    let size = accessor.size();
    let view_bytes = |view: &gltf::buffer::View| -> Option<&[u8]> {
        let b = buffers.get(view.buffer().index())?;
        b.0.get(view.offset()..view.offset().checked_add(view.length())?)
    };
    let mut out = match accessor.view() {
        Some(view) => {
            let bytes = view_bytes(&view)?;
            let stride = view.stride().unwrap_or(size);
            (0..accessor.count())
                .map(|i| {
                    let at = accessor.offset() + i * stride;
                    bytes
                        .get(at..at + size)
                        .map(|e| element_at::<N>(t, normalized, e))
                })
                .collect::<Option<Vec<_>>>()?
        }
        None => vec![[0.0; N]; accessor.count()],
    };
    if let Some(sparse) = accessor.sparse() {
        let indices = sparse.indices();
        let ib = view_bytes(&indices.view())?;
        let isize = indices.index_type().size();
        let values = sparse.values();
        let vb = view_bytes(&values.view())?;
        for k in 0..sparse.count() {
            let at = indices.offset() + k * isize;
            let i = ib.get(at..at + isize)?;
            let index = match isize {
                1 => i[0] as usize,
                2 => u16::from_le_bytes([i[0], i[1]]) as usize,
                _ => u32::from_le_bytes([i[0], i[1], i[2], i[3]]) as usize,
            };
            let at = values.offset() + k * size;
            let e = element_at::<N>(t, normalized, vb.get(at..at + size)?);
            *out.get_mut(index)? = e;
        }
    }
    Some(out)
}

/// A primitive decoded from its `KHR_draco_mesh_compression` stream: one vertex per Draco
/// point, triangles over them.
pub(crate) struct DracoPrimitive {
    pub positions: Vec<[f32; 3]>,
    pub normals: Option<Vec<[f32; 3]>>,
    pub uvs: Vec<Vec<[f32; 2]>>,
    pub colors: Option<Vec<[f32; 4]>>,
    pub triangles: Vec<[u32; 3]>,
}

/// The largest value of an integer Draco type, by which a normalized attribute is divided.
fn draco_max(t: draco_core::DataType) -> Option<f32> {
    use draco_core::DataType as D;
    Some(match t {
        D::Int8 => 127.0,
        D::Uint8 => 255.0,
        D::Int16 => 32767.0,
        D::Uint16 => 65535.0,
        D::Int32 => i32::MAX as f32,
        D::Uint32 => u32::MAX as f32,
        _ => return None,
    })
}

/// Reads attribute `id` (a Draco unique id) of `mesh` as `N` floats per point.
fn draco_attribute<const N: usize>(
    mesh: &draco_core::Mesh,
    name: &str,
    id: &Value,
) -> Result<Vec<[f32; N]>, String> {
    let uid = id
        .as_u64()
        .and_then(|u| u32::try_from(u).ok())
        .ok_or_else(|| format!("attribute {name}: {id} is not a Draco attribute id"))?;
    let attribute = mesh
        .attribute_by_unique_id(uid)
        .ok_or_else(|| format!("attribute {name}: the Draco stream has no attribute {uid}"))?;
    let n = mesh.num_points();
    let values = attribute.read_f32s(n, N);
    let scale = match (attribute.normalized(), draco_max(attribute.data_type())) {
        (true, Some(max)) => 1.0 / max,
        _ => 1.0,
    };
    Ok(values
        .chunks_exact(N)
        .map(|c| std::array::from_fn(|k| c[k] * scale))
        .collect())
}

/// Decodes a primitive's `KHR_draco_mesh_compression` object (`ext`) from its buffer view.
/// The decoder's own limits (2 GiB of decoded attributes, as [`MAX_DECODED_BYTES`]) bound
/// what a stream may claim.
pub(crate) fn decode_draco(
    ext: &Value,
    document: &gltf::Document,
    buffers: &[Data],
) -> Result<DracoPrimitive, String> {
    let view = ext
        .get("bufferView")
        .and_then(Value::as_u64)
        .and_then(|v| document.views().nth(v as usize))
        .ok_or("KHR_draco_mesh_compression: no valid bufferView")?;
    let bytes = buffers
        .get(view.buffer().index())
        .and_then(|b| {
            b.0.get(view.offset()..view.offset().checked_add(view.length())?)
        })
        .ok_or_else(|| format!("buffer view {} lies outside its buffer", view.index()))?;
    let limits = draco_core::DecodeLimits::default();
    let mut buffer = draco_core::DecoderBuffer::new(bytes).with_limits(limits);
    let mut mesh = draco_core::Mesh::new();
    draco_core::MeshDecoder::new()
        .decode(&mut buffer, &mut mesh)
        .map_err(|e| {
            format!("KHR_draco_mesh_compression: the Draco stream does not decode: {e}")
        })?;
    let attributes = ext
        .get("attributes")
        .and_then(Value::as_object)
        .ok_or("KHR_draco_mesh_compression: no attributes")?;
    let position = attributes
        .get("POSITION")
        .ok_or("KHR_draco_mesh_compression: no POSITION attribute")?;
    let n = mesh.num_points() as u32;
    let mut triangles = Vec::with_capacity(mesh.num_faces());
    for (f, face) in mesh.faces().iter().enumerate() {
        let t = face.map(|p| p.0);
        if let Some(&bad) = t.iter().find(|&&p| p >= n) {
            return Err(format!(
                "KHR_draco_mesh_compression: face {f} names point {bad} of {n}"
            ));
        }
        triangles.push(t);
    }
    let mut uvs = Vec::new();
    for set in 0.. {
        let Some(id) = attributes.get(&format!("TEXCOORD_{set}")) else {
            break;
        };
        uvs.push(draco_attribute::<2>(&mesh, "TEXCOORD", id)?);
    }
    Ok(DracoPrimitive {
        positions: draco_attribute::<3>(&mesh, "POSITION", position)?,
        normals: attributes
            .get("NORMAL")
            .map(|id| draco_attribute::<3>(&mesh, "NORMAL", id))
            .transpose()?,
        uvs,
        colors: attributes
            .get("COLOR_0")
            .map(|id| {
                let c = draco_attribute::<4>(&mesh, "COLOR_0", id)?;
                // A colour of three components reads a zero alpha: opaque instead.
                let rgb = mesh
                    .attribute_by_unique_id(id.as_u64().unwrap_or(0) as u32)
                    .is_some_and(|a| a.num_components() == 3);
                Ok::<_, String>(
                    c.into_iter()
                        .map(|[r, g, b, a]| [r, g, b, if rgb { 1.0 } else { a }])
                        .collect(),
                )
            })
            .transpose()?,
        triangles,
    })
}
