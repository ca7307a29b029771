//! glTF 2.0 (`.gltf` with external or data-URI buffers, and `.glb`) through the gltf crate.
//!
//! The GLB container is split here rather than by the gltf crate, to read files whose JSON
//! chunk is not padded to 4 bytes (trimesh wrote such files, for example `pins.glb`): the
//! chunk lengths say where everything is, so nothing is ambiguous. Every accessor is checked
//! (type, count, stride, bounds) before the gltf crate reads it, because its readers assert
//! on mismatches instead of returning an error.

use std::path::Path;

use curvlod_mesh::{Mesh, MeshBuilder, Vec2, Vec3, Vec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;
use serde_json::Value;

use crate::error::{Error, ErrorKind, Location};
use crate::gltf_decode;
use crate::model::{Format, Material, Model};
use crate::text::describe_content;
use curvlod_scene::{Image, Node, Primitive, Scene, SceneMesh, Texture, Transform};

/// Extensions that compress geometry which curvlod does not decode, and names (none since
/// Draco and meshopt are decoded; kept so that a new one is named for what it is).
const COMPRESSION: &[&str] = &[];

/// Component types of quantized positions and texture coordinates (KHR_mesh_quantization),
/// and plain floats.
const QUANTIZED: &[DataType] = &[
    DataType::F32,
    DataType::I8,
    DataType::U8,
    DataType::I16,
    DataType::U16,
];

const GLB_JSON: u32 = 0x4E4F_534A;
const GLB_BIN: u32 = 0x004E_4942;

fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    bytes
        .get(at..at + 4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Splits a GLB into its JSON and BIN chunks.
fn split_glb<'a>(path: &Path, bytes: &'a [u8]) -> Result<(&'a [u8], Option<&'a [u8]>), Error> {
    let truncated = |what: &str, needed: usize, at: usize| {
        Error::new(
            path,
            Some(Location::Byte(at as u64)),
            ErrorKind::Truncated {
                what: what.to_string(),
                needed: needed as u64,
                available: bytes.len() as u64,
            },
        )
    };
    let (Some(version), Some(length)) = (u32_at(bytes, 4), u32_at(bytes, 8)) else {
        return Err(truncated("the GLB header", 12, 0));
    };
    if version != 2 {
        return Err(Error::new(
            path,
            Some(Location::Byte(4)),
            ErrorKind::Malformed(format!("GLB version {version}; only glTF 2.0 is supported")),
        ));
    }
    if length as usize > bytes.len() {
        return Err(truncated(
            "the GLB its header announces",
            length as usize,
            8,
        ));
    }
    let (Some(json_len), Some(json_type)) = (u32_at(bytes, 12), u32_at(bytes, 16)) else {
        return Err(truncated("the GLB JSON chunk header", 20, 12));
    };
    if json_type != GLB_JSON {
        return Err(Error::new(
            path,
            Some(Location::Byte(16)),
            ErrorKind::Malformed(format!(
                "the first GLB chunk is not JSON (type {json_type:#x})"
            )),
        ));
    }
    let json_end = 20usize.saturating_add(json_len as usize);
    let Some(json) = bytes.get(20..json_end) else {
        return Err(truncated("the GLB JSON chunk", json_end, 12));
    };
    // The spec pads chunks to 4 bytes; a writer that forgot starts BIN right after the JSON.
    let aligned = (json_end + 3) & !3;
    for at in [aligned, json_end] {
        if u32_at(bytes, at + 4) == Some(GLB_BIN) {
            let len = u32_at(bytes, at).unwrap_or(0) as usize;
            let end = (at + 8).saturating_add(len);
            let Some(bin) = bytes.get(at + 8..end) else {
                return Err(truncated("the GLB BIN chunk", end, at));
            };
            return Ok((json, Some(bin)));
        }
    }
    Ok((json, None))
}

fn component_name(t: DataType) -> &'static str {
    match t {
        DataType::I8 => "BYTE",
        DataType::U8 => "UNSIGNED_BYTE",
        DataType::I16 => "SHORT",
        DataType::U16 => "UNSIGNED_SHORT",
        DataType::U32 => "UNSIGNED_INT",
        DataType::F32 => "FLOAT",
    }
}

/// Checks that an accessor has one of the `dims`/`types` the reader expects and that all its
/// data (and its sparse data) lies inside its buffer views and buffers.
fn check_accessor(
    accessor: &gltf::Accessor,
    what: &str,
    dims: &[Dimensions],
    types: &[DataType],
    buffers: &[gltf::buffer::Data],
) -> Result<(), String> {
    let i = accessor.index();
    if !dims.contains(&accessor.dimensions()) || !types.contains(&accessor.data_type()) {
        return Err(format!(
            "{what} accessor {i} is {:?} of {}, which curvlod cannot read here",
            accessor.dimensions(),
            component_name(accessor.data_type())
        ));
    }
    if accessor.count() == 0 {
        return Err(format!("{what} accessor {i} has no elements"));
    }
    let check_view = |view: &gltf::buffer::View, offset: usize, count: usize, size: usize| {
        let stride = view.stride().unwrap_or(size);
        if stride < size {
            return Err(format!(
                "{what} accessor {i}: stride {stride} is smaller than an element ({size} bytes)"
            ));
        }
        let end = stride
            .checked_mul(count - 1)
            .and_then(|x| x.checked_add(offset))
            .and_then(|x| x.checked_add(size))
            .unwrap_or(usize::MAX);
        if end > view.length() {
            return Err(format!(
                "{what} accessor {i} needs {end} bytes of buffer view {}, which has {}",
                view.index(),
                view.length()
            ));
        }
        let buffer = view.buffer().index();
        let have = buffers.get(buffer).map_or(0, |b| b.len());
        if view.offset().saturating_add(view.length()) > have {
            return Err(format!(
                "buffer view {} ends at byte {} of buffer {buffer}, which has {have} bytes",
                view.index(),
                view.offset().saturating_add(view.length())
            ));
        }
        Ok(())
    };
    if let Some(view) = accessor.view() {
        check_view(&view, accessor.offset(), accessor.count(), accessor.size())?;
    } else if accessor.sparse().is_none() {
        return Err(format!(
            "{what} accessor {i} has neither a buffer view nor sparse data"
        ));
    } else {
        // Without a view every element is zero but for the sparse ones: a count that no byte
        // of the file backs would still be allocated, so it may not exceed the buffers' bytes.
        let bytes: usize = buffers.iter().map(|b| b.len()).sum();
        if accessor.count() > bytes {
            return Err(format!(
                "{what} accessor {i} has no buffer view and claims {} elements, more than the {bytes} bytes of the file's buffers",
                accessor.count()
            ));
        }
    }
    if let Some(sparse) = accessor.sparse() {
        let n = sparse.count();
        if n == 0 {
            return Err(format!("{what} accessor {i}: sparse count is 0"));
        }
        let indices = sparse.indices();
        check_view(
            &indices.view(),
            indices.offset(),
            n,
            indices.index_type().size(),
        )?;
        let values = sparse.values();
        check_view(&values.view(), values.offset(), n, accessor.size())?;
    }
    Ok(())
}

/// Reads one primitive into a local-space mesh, or `None` for points and lines.
fn read_primitive(
    primitive: &gltf::Primitive,
    draco: Option<&Value>,
    document: &gltf::Document,
    buffers: &[gltf::buffer::Data],
) -> Result<Option<Mesh>, (Location, ErrorKind)> {
    let mode = primitive.mode();
    if !matches!(
        mode,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    ) {
        return Ok(None);
    }
    let bad = |msg: String| {
        (
            Location::Element {
                kind: "mesh primitive".into(),
                index: primitive.index(),
            },
            ErrorKind::Malformed(msg),
        )
    };
    if let Some(ext) = draco {
        return read_draco(ext, document, buffers).map(Some).map_err(bad);
    }
    let get = |b: gltf::Buffer| buffers.get(b.index()).map(|d| &d.0[..]);
    let reader = primitive.reader(get);
    let Some(pos_acc) = primitive.get(&gltf::Semantic::Positions) else {
        return Err(bad("the primitive has no POSITION attribute".into()));
    };
    check_accessor(
        &pos_acc,
        "POSITION",
        &[Dimensions::Vec3],
        QUANTIZED,
        buffers,
    )
    .map_err(bad)?;
    let positions: Vec<Vec3> = if pos_acc.data_type() == DataType::F32 {
        reader
            .read_positions()
            .ok_or_else(|| bad("cannot read POSITION".into()))?
            .map(Vec3::from_array)
            .collect()
    } else {
        gltf_decode::read_f32::<3>(&pos_acc, buffers)
            .ok_or_else(|| bad("cannot read POSITION".into()))?
            .into_iter()
            .map(Vec3::from_array)
            .collect()
    };
    let n = positions.len();
    for (k, p) in positions.iter().enumerate() {
        if !p.is_finite() {
            return Err((
                Location::Element {
                    kind: "accessor".into(),
                    index: pos_acc.index(),
                },
                ErrorKind::NonFinite {
                    vertex: k,
                    value: p.to_array(),
                },
            ));
        }
    }
    let indices: Vec<u32> = match primitive.indices() {
        Some(acc) => {
            check_accessor(
                &acc,
                "indices",
                &[Dimensions::Scalar],
                &[DataType::U8, DataType::U16, DataType::U32],
                buffers,
            )
            .map_err(bad)?;
            let list: Vec<u32> = reader
                .read_indices()
                .ok_or_else(|| bad("cannot read the indices".into()))?
                .into_u32()
                .collect();
            if let Some(&i) = list.iter().find(|&&i| i as usize >= n) {
                return Err((
                    Location::Element {
                        kind: "accessor".into(),
                        index: acc.index(),
                    },
                    ErrorKind::IndexOutOfRange {
                        index: i as i64,
                        count: n,
                    },
                ));
            }
            list
        }
        None => (0..n as u32).collect(),
    };
    let mut b = MeshBuilder::new();
    b.add_vertices(&positions);
    let expect = |what: &str, len: usize| {
        if len == n {
            Ok(())
        } else {
            Err(bad(format!("{what} has {len} entries for {n} vertices")))
        }
    };
    if let Some(acc) = primitive.get(&gltf::Semantic::Normals) {
        check_accessor(
            &acc,
            "NORMAL",
            &[Dimensions::Vec3],
            &[DataType::F32, DataType::I8, DataType::I16],
            buffers,
        )
        .map_err(bad)?;
        let normals: Vec<Vec3> = if acc.data_type() == DataType::F32 {
            reader
                .read_normals()
                .into_iter()
                .flatten()
                .map(Vec3::from_array)
                .collect()
        } else {
            gltf_decode::read_f32::<3>(&acc, buffers)
                .unwrap_or_default()
                .into_iter()
                .map(|n| Vec3::from_array(n).normalize_or_zero())
                .collect()
        };
        expect("NORMAL", normals.len())?;
        b.set_normals(normals);
    }
    let uv_types = [DataType::F32, DataType::U8, DataType::U16];
    for set in 0.. {
        let Some(acc) = primitive.get(&gltf::Semantic::TexCoords(set)) else {
            break;
        };
        check_accessor(&acc, "TEXCOORD", &[Dimensions::Vec2], QUANTIZED, buffers).map_err(bad)?;
        // Integer UVs are normalized or plain (dequantized by a texture transform); the
        // accessor's own flag says which, so every non-float type is read by that flag.
        let uv: Vec<Vec2> = if acc.data_type() == DataType::F32 {
            reader
                .read_tex_coords(set)
                .map(|t| t.into_f32().map(Vec2::from_array).collect())
                .unwrap_or_default()
        } else {
            gltf_decode::read_f32::<2>(&acc, buffers)
                .unwrap_or_default()
                .into_iter()
                .map(Vec2::from_array)
                .collect()
        };
        expect("TEXCOORD", uv.len())?;
        b.add_uv_set(uv);
    }
    if let Some(acc) = primitive.get(&gltf::Semantic::Colors(0)) {
        check_accessor(
            &acc,
            "COLOR_0",
            &[Dimensions::Vec3, Dimensions::Vec4],
            &uv_types,
            buffers,
        )
        .map_err(bad)?;
        let colours: Vec<Vec4> = reader
            .read_colors(0)
            .map(|c| c.into_rgba_f32().map(Vec4::from_array).collect())
            .unwrap_or_default();
        expect("COLOR_0", colours.len())?;
        b.set_colors(colours);
    }
    match mode {
        Mode::Triangles => {
            for t in indices.chunks_exact(3) {
                b.add_triangle([t[0], t[1], t[2]]);
            }
        }
        Mode::TriangleStrip => {
            for k in 2..indices.len() {
                let (a, c) = (indices[k - 2], indices[k]);
                let m = indices[k - 1];
                // Every other strip triangle is mirrored, to keep one winding.
                b.add_triangle(if k % 2 == 0 { [a, m, c] } else { [m, a, c] });
            }
        }
        _ => {
            for k in 2..indices.len() {
                b.add_triangle([indices[0], indices[k - 1], indices[k]]);
            }
        }
    }
    b.build().map(Some).map_err(|e| {
        (
            Location::Element {
                kind: "mesh primitive".into(),
                index: primitive.index(),
            },
            ErrorKind::Mesh(e),
        )
    })
}

/// A `KHR_draco_mesh_compression` primitive as a mesh.
fn read_draco(
    ext: &Value,
    document: &gltf::Document,
    buffers: &[gltf::buffer::Data],
) -> Result<Mesh, String> {
    let d = gltf_decode::decode_draco(ext, document, buffers)?;
    let n = d.positions.len();
    let mut b = MeshBuilder::new();
    for (k, p) in d.positions.iter().enumerate() {
        let p = Vec3::from_array(*p);
        if !p.is_finite() {
            return Err(format!("decoded vertex {k} is not finite: {p:?}"));
        }
        b.add_vertex(p);
    }
    if let Some(normals) = d.normals {
        b.set_normals(
            normals
                .into_iter()
                .map(|x| Vec3::from_array(x).normalize_or_zero())
                .collect(),
        );
    }
    for set in d.uvs {
        b.add_uv_set(set.into_iter().map(Vec2::from_array).collect());
    }
    if let Some(colors) = d.colors {
        b.set_colors(colors.into_iter().map(Vec4::from_array).collect());
    }
    debug_assert!(d.triangles.iter().flatten().all(|&i| (i as usize) < n));
    b.add_triangles(d.triangles);
    b.build().map_err(|e| e.to_string())
}

fn guess_mime(uri: &str, data: &[u8]) -> String {
    if data.starts_with(b"\x89PNG") || uri.to_ascii_lowercase().ends_with(".png") {
        "image/png".into()
    } else if data.starts_with(b"\xff\xd8")
        || [".jpg", ".jpeg"]
            .iter()
            .any(|e| uri.to_ascii_lowercase().ends_with(e))
    {
        "image/jpeg".into()
    } else if data.starts_with(b"RIFF") {
        "image/webp".into()
    } else {
        "application/octet-stream".into()
    }
}

/// Reads an image's bytes from its buffer view, data URI or file. Works from the raw JSON
/// because the gltf crate unwraps a missing `mimeType` of a buffer-view image.
fn read_image(
    path: &Path,
    index: usize,
    raw: &Value,
    document: &gltf::Document,
    buffers: &[gltf::buffer::Data],
) -> Result<Image, Error> {
    let at = Location::Element {
        kind: "image".into(),
        index,
    };
    let fail = |msg: String| Error::new(path, Some(at.clone()), ErrorKind::Malformed(msg));
    let json = &raw["images"][index];
    let text = |key: &str| json.get(key).and_then(Value::as_str).map(str::to_string);
    let (data, uri) = if let Some(view) = json.get("bufferView").and_then(Value::as_u64) {
        let view = document
            .views()
            .nth(view as usize)
            .ok_or_else(|| fail(format!("no buffer view {view}")))?;
        let data = buffers
            .get(view.buffer().index())
            .and_then(|b| b.get(view.offset()..view.offset() + view.length()))
            .ok_or_else(|| {
                fail(format!(
                    "buffer view {} lies outside its buffer",
                    view.index()
                ))
            })?;
        (data.to_vec(), String::new())
    } else if let Some(uri) = text("uri") {
        let data = match gltf_decode::data_uri(&uri) {
            Some(decoded) => decoded.map_err(fail)?,
            None => {
                let file = gltf_decode::uri_file(path.parent().unwrap_or(Path::new("")), &uri);
                gltf_decode::read_named_file(&file)
                    .map_err(|e| fail(format!("cannot read {}: {e}", file.display())))?
            }
        };
        (data, uri)
    } else {
        return Err(fail("the image has neither a bufferView nor a uri".into()));
    };
    let mime_type = text("mimeType").unwrap_or_else(|| guess_mime(&uri, &data));
    Ok(Image {
        name: text("name"),
        mime_type,
        data,
    })
}

/// Checks what the gltf crate would otherwise panic on: its validation indexes `accessors`
/// with a primitive's `POSITION` without a bounds check, and its buffer loader unwraps the
/// percent-decoding of a URI.
fn precheck(raw: &Value) -> Result<(), String> {
    fn list(v: Option<&Value>) -> &[Value] {
        v.and_then(Value::as_array).map_or(&[], Vec::as_slice)
    }
    let accessors = list(raw.get("accessors")).len();
    for (m, mesh) in list(raw.get("meshes")).iter().enumerate() {
        for (p, primitive) in list(mesh.get("primitives")).iter().enumerate() {
            if let Some(position) = primitive.get("attributes").and_then(|a| a.get("POSITION")) {
                if position.as_u64().is_none_or(|i| (i as usize) >= accessors) {
                    return Err(format!(
                        "meshes[{m}].primitives[{p}].attributes.POSITION: {position} is not an accessor (there are {accessors})"
                    ));
                }
            }
        }
    }
    for (b, buffer) in list(raw.get("buffers")).iter().enumerate() {
        if let Some(uri) = buffer.get("uri").and_then(Value::as_str) {
            if !uri.starts_with("data:") && gltf_decode::percent_decode(uri).contains('\u{fffd}') {
                return Err(format!(
                    "buffers[{b}].uri is not valid percent-encoded UTF-8"
                ));
            }
        }
    }
    Ok(())
}

/// The gltf crate's validation, less the rule that `POSITION` accessors carry `min` and `max`:
/// those bounds are hints that curvlod never uses, and exporters omit them (assimp's
/// BoxWithInfinites). Every other rule stands, since the readers rely on valid indices.
fn validate(document: &gltf::Gltf, raw: &Value) -> Result<(), String> {
    // Accessors of Draco primitives describe decoded data and have no buffer view.
    let mut draco: Vec<String> = Vec::new();
    for mesh in raw["meshes"].as_array().map_or(&[][..], Vec::as_slice) {
        for p in mesh["primitives"].as_array().map_or(&[][..], Vec::as_slice) {
            if p["extensions"].get("KHR_draco_mesh_compression").is_some() {
                let attributes = p["attributes"]
                    .as_object()
                    .into_iter()
                    .flat_map(|a| a.values());
                for a in attributes.chain(p.get("indices")) {
                    if let Some(i) = a.as_u64() {
                        draco.push(format!("accessors[{i}].bufferView"));
                    }
                }
            }
        }
    }
    use gltf::json::validation::Validate;
    let root = document.as_json();
    let mut kept = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |path, error| {
        let p = path();
        let bounds = p.as_str().ends_with(".min") || p.as_str().ends_with(".max");
        // Extensions that curvlod decodes itself are unknown to the gltf crate.
        // (The path reads `extensionsRequired[0] = "NAME"`.)
        let decoded = p.as_str().starts_with("extensionsRequired[")
            && gltf_decode::DECODED
                .iter()
                .any(|e| p.as_str().ends_with(&format!("= \"{e}\"")));
        let missing = matches!(error, gltf::json::validation::Error::Missing);
        let draco_view = missing && draco.iter().any(|d| d == p.as_str());
        if !(decoded || draco_view || bounds && missing) {
            kept.push(format!("{}: {error}", p.as_str()));
        }
    });
    if kept.is_empty() {
        Ok(())
    } else {
        Err(kept.join("; "))
    }
}

fn raw_field(raw: &Value, list: &str, index: usize, field: &str) -> Option<Value> {
    raw.get(list)?.get(index)?.get(field).cloned()
}

/// Reads a `.gltf` or `.glb` file's bytes.
pub(crate) fn read(path: &Path, bytes: &[u8]) -> Result<Model, Error> {
    let err = |location: Option<Location>, kind: ErrorKind| Error::new(path, location, kind);
    let (json, blob, format) = if bytes.starts_with(b"glTF") {
        let (json, blob) = split_glb(path, bytes)?;
        (json, blob, Format::Glb)
    } else {
        (bytes, None, Format::Gltf)
    };
    if json.trim_ascii_start().first() != Some(&b'{') {
        return Err(err(
            None,
            ErrorKind::NotAMesh {
                format: "glTF",
                found: describe_content(bytes),
            },
        ));
    }
    let raw: Value = serde_json::from_slice(json).map_err(|e| {
        let location = (format == Format::Gltf).then_some(Location::Line(e.line()));
        err(location, ErrorKind::Malformed(format!("invalid JSON: {e}")))
    })?;
    let names = |key: &str| -> Vec<String> {
        raw.get(key)
            .and_then(Value::as_array)
            .map(|a| {
                a.iter()
                    .filter_map(|v| v.as_str().map(str::to_string))
                    .collect()
            })
            .unwrap_or_default()
    };
    let (used, required) = (names("extensionsUsed"), names("extensionsRequired"));
    // Compression first: it is the reason that matters, whatever else is required.
    if let Some(ext) = required.iter().find(|e| COMPRESSION.contains(&e.as_str())) {
        return Err(err(None, ErrorKind::UnsupportedExtension {
            extension: ext.clone(),
            why: "which compresses the geometry and which curvlod does not decode; decompress the file first (for example with gltf-transform or gltfpack)",
        }));
    }
    for ext in &required {
        if !gltf::json::extensions::ENABLED_EXTENSIONS.contains(&ext.as_str())
            && !gltf_decode::DECODED.contains(&ext.as_str())
        {
            return Err(err(
                None,
                ErrorKind::UnsupportedExtension {
                    extension: ext.clone(),
                    why: "which curvlod does not support",
                },
            ));
        }
    }
    precheck(&raw).map_err(|e| err(None, ErrorKind::Gltf(e)))?;
    let document = gltf::Gltf::from_slice_without_validation(json)
        .map_err(|e| err(None, ErrorKind::Gltf(e.to_string())))?;
    validate(&document, &raw).map_err(|e| err(None, ErrorKind::Gltf(e)))?;
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let mut buffers =
        gltf_decode::load_buffers(path, &raw, &document, dir, blob.map(<[u8]>::to_vec))?;
    gltf_decode::decode_meshopt(path, &raw, &document, &mut buffers)?;

    let mut meshes = Vec::new();
    for mesh in document.meshes() {
        let mut primitives = Vec::new();
        for primitive in mesh.primitives() {
            if let Some(m) = read_primitive(
                &primitive,
                raw["meshes"][mesh.index()]["primitives"][primitive.index()]
                    .get("extensions")
                    .and_then(|e| e.get("KHR_draco_mesh_compression")),
                &document,
                &buffers,
            )
            .map_err(|(mut location, kind)| {
                if let Location::Element { kind: k, index } = &location {
                    if k == "mesh primitive" {
                        location = Location::Element {
                            kind: format!("mesh {} primitive", mesh.index()),
                            index: *index,
                        };
                    }
                }
                err(Some(location), kind)
            })? {
                primitives.push(Primitive {
                    mesh: m,
                    material: primitive.material().index(),
                });
            }
        }
        meshes.push(SceneMesh {
            name: mesh.name().map(str::to_string),
            primitives,
            extras: raw_field(&raw, "meshes", mesh.index(), "extras"),
        });
    }
    let nodes: Vec<Node> = document
        .nodes()
        .map(|n| Node {
            name: n.name().map(str::to_string),
            transform: match n.transform() {
                gltf::scene::Transform::Matrix { matrix } => {
                    Transform::Matrix(glam::Mat4::from_cols_array_2d(&matrix).to_cols_array())
                }
                gltf::scene::Transform::Decomposed {
                    translation,
                    rotation,
                    scale,
                } => Transform::Trs {
                    translation,
                    rotation,
                    scale,
                },
            },
            mesh: n.mesh().map(|m| m.index()),
            children: n.children().map(|c| c.index()).collect(),
            extensions: raw_field(&raw, "nodes", n.index(), "extensions"),
            extras: raw_field(&raw, "nodes", n.index(), "extras"),
        })
        .collect();
    let roots = match document
        .default_scene()
        .or_else(|| document.scenes().next())
    {
        Some(s) => s.nodes().map(|n| n.index()).collect(),
        None => {
            let mut child = vec![false; nodes.len()];
            for n in &nodes {
                for &c in &n.children {
                    if let Some(x) = child.get_mut(c) {
                        *x = true;
                    }
                }
            }
            (0..nodes.len()).filter(|&i| !child[i]).collect()
        }
    };
    let list = |key: &str| -> Vec<Value> {
        raw.get(key)
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default()
    };
    let index_of = |v: Option<Value>| v.and_then(|v| v.as_u64()).map(|i| i as usize);
    let textures = document
        .textures()
        .map(|t| Texture {
            name: t.name().map(str::to_string),
            source: index_of(raw_field(&raw, "textures", t.index(), "source")),
            sampler: index_of(raw_field(&raw, "textures", t.index(), "sampler")),
            extensions: raw_field(&raw, "textures", t.index(), "extensions"),
        })
        .collect();
    let images = document
        .images()
        .map(|i| read_image(path, i.index(), &raw, &document, &buffers))
        .collect::<Result<Vec<_>, _>>()?;
    let scene = Scene {
        nodes,
        roots,
        meshes,
        materials: list("materials"),
        textures,
        samplers: list("samplers"),
        images,
        // The scene holds decoded floats: what was decoded is no longer used or required.
        extensions_used: used
            .into_iter()
            .filter(|e| !gltf_decode::DECODED.contains(&e.as_str()))
            .collect(),
        extensions_required: required
            .into_iter()
            .filter(|e| !gltf_decode::DECODED.contains(&e.as_str()))
            .collect(),
    };
    let materials = document
        .materials()
        .map(|m| {
            let base = m.pbr_metallic_roughness().base_color_factor();
            Material {
                name: m.name().unwrap_or_default().to_string(),
                diffuse: Some([base[0], base[1], base[2]]),
                opacity: Some(base[3]),
                ..Material::default()
            }
        })
        .collect();
    let mesh = scene.flatten().map_err(|e| err(None, ErrorKind::Mesh(e)))?;
    Ok(Model {
        format,
        mesh,
        materials,
        groups: Vec::new(),
        scene: Some(scene),
        warnings: Vec::new(),
    })
}
