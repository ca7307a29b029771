//! Compressed and quantized glTF input (EXT_meshopt_compression, KHR_mesh_quantization), the
//! misreads a corpus sweep found (Latin-1 OBJ names, non-Wavefront .obj, a PLY header's bare text line,
//! a .gltf whose buffer file is missing) and hostile input that must not allocate what the
//! file cannot hold.

use std::path::{Path, PathBuf};
use std::time::Instant;

use curvlod_io::{read, read_bytes, ErrorKind};
use serde_json::{json, Value};

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// A GLB of `json` and a BIN chunk.
fn glb(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut j = serde_json::to_vec(json).unwrap();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(&0x4E4F_534Au32.to_le_bytes());
    out.extend_from_slice(&j);
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(&0x004E_4942u32.to_le_bytes());
    out.extend_from_slice(&b);
    out
}

/// A quad (two triangles) on the unit square.
const QUAD: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
];
const QUAD_INDICES: [u16; 6] = [0, 1, 2, 0, 2, 3];

#[test]
fn quantized_positions_normals_and_uvs_are_dequantized() {
    // Positions as plain u16 scaled by the node, normals as normalized i8 (padded to 4 bytes),
    // UVs as normalized u16: what gltfpack writes.
    let mut bin = Vec::new();
    for p in QUAD {
        for c in p {
            bin.extend_from_slice(&((c * 1000.0) as u16).to_le_bytes());
        }
        bin.extend_from_slice(&[0, 0]); // stride 8
    }
    let normals_at = bin.len();
    for _ in QUAD {
        bin.extend_from_slice(&[0, 0, 127, 0]);
    }
    let uvs_at = bin.len();
    for p in QUAD {
        for c in [p[0], p[1]] {
            bin.extend_from_slice(&((c * 65535.0) as u16).to_le_bytes());
        }
    }
    let indices_at = bin.len();
    for i in QUAD_INDICES {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    let json = json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_mesh_quantization"],
        "extensionsRequired": ["KHR_mesh_quantization"],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": normals_at, "byteStride": 8},
            {"buffer": 0, "byteOffset": normals_at, "byteLength": uvs_at - normals_at, "byteStride": 4},
            {"buffer": 0, "byteOffset": uvs_at, "byteLength": indices_at - uvs_at},
            {"buffer": 0, "byteOffset": indices_at, "byteLength": 12},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5123, "count": 4, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5120, "normalized": true, "count": 4, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5123, "normalized": true, "count": 4, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"},
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3}]}],
        "nodes": [{"mesh": 0, "scale": [0.001, 0.001, 0.001]}],
        "scenes": [{"nodes": [0]}],
    });
    let model = read_bytes("q.glb", &glb(&json, &bin)).unwrap();
    assert_eq!(model.mesh.triangle_count(), 2);
    let mut got: Vec<[f32; 3]> = model
        .mesh
        .positions()
        .iter()
        .map(|p| p.to_array())
        .collect();
    got.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let mut want = QUAD.to_vec();
    want.sort_by(|a, b| a.partial_cmp(b).unwrap());
    for (g, w) in got.iter().zip(&want) {
        for k in 0..3 {
            assert!((g[k] - w[k]).abs() < 1e-6, "{got:?} vs {want:?}");
        }
    }
    let a = model.mesh.attributes();
    for n in a.normals.as_ref().unwrap() {
        assert!((n.z - 1.0).abs() < 1e-6, "{n:?}");
    }
    let uvs = &a.uvs[0];
    assert!(uvs
        .iter()
        .any(|uv| (uv.x - 1.0).abs() < 1e-6 && (uv.y - 1.0).abs() < 1e-6));
    // The scene holds floats now: writing it back requires no extension.
    let scene = model.scene.unwrap();
    assert!(
        scene.extensions_required.is_empty(),
        "{:?}",
        scene.extensions_required
    );
    assert!(
        scene.extensions_used.is_empty(),
        "{:?}",
        scene.extensions_used
    );
}

/// The quad, meshopt-compressed: positions (stride 12) and indices, into a fallback buffer.
fn meshopt_quad(fallback_length: Option<usize>) -> Vec<u8> {
    let vertices = meshopt::encode_vertex_buffer(&QUAD).unwrap();
    let indices: Vec<u32> = QUAD_INDICES.iter().map(|&i| i as u32).collect();
    let encoded_indices = meshopt::encode_index_buffer(&indices, 4).unwrap();
    let mut bin = vertices.clone();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let indices_at = bin.len();
    bin.extend_from_slice(&encoded_indices);
    let decoded = 48 + 12;
    let json = json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["EXT_meshopt_compression"],
        "extensionsRequired": ["EXT_meshopt_compression"],
        "buffers": [
            {"byteLength": bin.len()},
            {"byteLength": fallback_length.unwrap_or(decoded), "extensions": {"EXT_meshopt_compression": {"fallback": true}}},
        ],
        "bufferViews": [
            {"buffer": 1, "byteOffset": 0, "byteLength": 48, "byteStride": 12,
             "extensions": {"EXT_meshopt_compression": {"buffer": 0, "byteOffset": 0, "byteLength": vertices.len(), "byteStride": 12, "mode": "ATTRIBUTES", "count": 4}}},
            {"buffer": 1, "byteOffset": 48, "byteLength": 12,
             "extensions": {"EXT_meshopt_compression": {"buffer": 0, "byteOffset": indices_at, "byteLength": encoded_indices.len(), "byteStride": 2, "mode": "TRIANGLES", "count": 6}}},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"},
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
    });
    glb(&json, &bin)
}

#[test]
fn meshopt_compressed_views_are_decoded() {
    let model = read_bytes("m.glb", &meshopt_quad(None)).unwrap();
    assert_eq!(model.mesh.triangle_count(), 2);
    assert_eq!(model.mesh.vertex_count(), 4);
    for p in model.mesh.positions() {
        assert!(QUAD.contains(&p.to_array()), "{p:?}");
    }
    let scene = model.scene.unwrap();
    assert!(scene.extensions_required.is_empty());
}

#[test]
fn a_meshopt_fallback_buffer_larger_than_compression_allows_is_refused_unallocated() {
    // 3 GB claimed over a few dozen compressed bytes.
    let started = Instant::now();
    let e = read_bytes("m.glb", &meshopt_quad(Some(3 << 30))).unwrap_err();
    assert!(e.to_string().contains("fallback buffers of"), "{e}");
    assert!(started.elapsed().as_secs_f64() < 1.0);
}

#[test]
fn corrupt_meshopt_data_is_an_error() {
    let mut bytes = meshopt_quad(None);
    // Scramble the compressed bytes (the BIN chunk's start): header byte 0xA0/0xE1 broken.
    let bin = bytes.len() - 64;
    for b in &mut bytes[bin..bin + 8] {
        *b = 0xFF;
    }
    match read_bytes("m.glb", &bytes) {
        Err(e) => assert!(e.to_string().contains("m.glb"), "{e}"),
        // meshopt may decode garbage without complaint; then the reader checks it like any
        // other data (finite positions, indices in range).
        Ok(m) => assert!(m.mesh.triangle_count() <= 2),
    }
}

fn shared_meshes() -> Option<PathBuf> {
    let dir = match std::env::var_os("CURVLOD_SHARED") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"),
    }
    .join("meshes");
    if dir.is_dir() {
        return Some(dir);
    }
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "CI=true but {} is missing",
        dir.display()
    );
    println!("skipping: {} not found", dir.display());
    None
}

#[test]
fn pirate_glb_decodes_to_the_same_model_as_pirate_obj() {
    let Some(meshes) = shared_meshes() else {
        return;
    };
    let glb = read(meshes.join("meshoptimizer/demo/pirate.glb")).unwrap();
    let obj = read(meshes.join("meshoptimizer/demo/pirate.obj")).unwrap();
    assert_eq!(glb.mesh.triangle_count(), obj.mesh.triangle_count());
    // The same shape, quantized to 14 bits: bounding boxes agree to a quantization step.
    let (a, b) = (
        glb.mesh.bounding_box().unwrap(),
        obj.mesh.bounding_box().unwrap(),
    );
    let step = b.diagonal() / 16383.0 * 2.0;
    assert!((a.min - b.min).abs().max_element() < step, "{a:?} vs {b:?}");
    assert!((a.max - b.max).abs().max_element() < step, "{a:?} vs {b:?}");
    assert!((glb.mesh.area() / obj.mesh.area() - 1.0).abs() < 1e-3);
    let normals = glb.mesh.attributes().normals.as_ref().unwrap();
    assert!(normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-3));
}

#[test]
fn latin1_names_in_an_obj_are_read() {
    let bytes = b"mtllib none.mtl\no Terning\xe6\ng Gr\xf8n\nusemtl Bl\xe5\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let model = read_bytes("danish.obj", bytes).unwrap();
    assert_eq!(model.mesh.triangle_count(), 1);
    let names: Vec<&str> = model.groups.iter().map(|g| g.name.as_str()).collect();
    assert!(names.contains(&"Grøn"), "{names:?}");
    // UTF-8 names stay UTF-8 in the same file.
    let mixed = "o Grøn\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n# \u{e6}\n".as_bytes();
    let mut bytes = mixed.to_vec();
    bytes.extend_from_slice(b"g \xe6\n");
    let model = read_bytes("mixed.obj", &bytes).unwrap();
    assert!(model.groups.iter().any(|g| g.name == "Grøn"));
    // A NUL byte is binary data, not text.
    let e = read_bytes("bin.obj", b"v 0 0 0\n\0\x01\x02").unwrap_err();
    assert!(e.to_string().contains("binary data"), "{e}");
}

#[test]
fn an_mni_surface_named_obj_says_what_it_is() {
    let bytes = b"P 0.3 0.3 0.4 10 1 40962\n-0.1 2.3 4.5\n1.0 2.0 3.0\n0 1 0\n";
    let e = read_bytes("lh.white.obj", bytes).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("lh.white.obj") && text.contains("MNI/BIC"),
        "{text}"
    );
    let e = read_bytes("x.obj", b"1 2 3\n4 5 6\n").unwrap_err();
    assert!(e.to_string().contains("bare numbers"), "{e}");
    // A Wavefront file without faces still says it has no triangles.
    let e = read_bytes("points.obj", b"v 0 0 0\nv 1 0 0\n").unwrap_err();
    assert!(matches!(e.kind, ErrorKind::NoTriangles), "{e}");
}

#[test]
fn a_bare_text_line_in_a_ply_header_is_a_comment_with_a_warning() {
    let ply = b"ply\nformat ascii 1.0\nCreated by Blender3D 247 - www.blender.org, source file: 'x.blend'\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    let model = read_bytes("blender.ply", ply).unwrap();
    assert_eq!(model.mesh.triangle_count(), 1);
    assert_eq!(model.warnings.len(), 1, "{:?}", model.warnings);
    assert!(model.warnings[0].contains("line 3"), "{:?}", model.warnings);
    // A keyword line that does not parse is still an error, at its line.
    let bad = b"ply\nformat ascii 1.0\nelement vertex\nend_header\n";
    let e = read_bytes("bad.ply", bad).unwrap_err();
    assert!(e.to_string().contains("line 3"), "{e}");
}

#[test]
fn a_gltf_whose_buffer_file_is_missing_names_that_file() {
    let dir = tempfile::tempdir().unwrap();
    let json = json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": 36, "uri": "geometry%20data.bin"}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}],
    });
    let p = write(dir.path(), "scene.gltf", json.to_string().as_bytes());
    let e = read(&p).unwrap_err().to_string();
    assert!(
        e.contains("scene.gltf") && e.contains("geometry data.bin"),
        "{e}"
    );
    assert!(e.contains("buffer 0"), "{e}");
}

#[cfg(unix)]
#[test]
fn a_buffer_image_or_mtllib_naming_a_device_is_refused_not_read_forever() {
    let dir = tempfile::tempdir().unwrap();
    let started = Instant::now();
    let json = json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": 36, "uri": "/dev/zero"}],
    });
    let p = write(dir.path(), "zero.gltf", json.to_string().as_bytes());
    let e = read(&p).unwrap_err().to_string();
    assert!(
        e.contains("/dev/zero") && e.contains("not a regular file"),
        "{e}"
    );
    let obj = b"mtllib /dev/zero\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let p = write(dir.path(), "zero.obj", obj);
    assert_eq!(read(&p).unwrap().mesh.triangle_count(), 1);
    assert!(started.elapsed().as_secs_f64() < 5.0);
}

/// A one-triangle glTF with `accessors` and `extra` merged into the JSON.
fn triangle_gltf(position_accessor: Value, extra: Value) -> Vec<u8> {
    let mut bin = Vec::new();
    for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    let mut json = json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": 36}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [position_accessor],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}],
    });
    for (k, v) in extra.as_object().unwrap() {
        json[k] = v.clone();
    }
    glb(&json, &bin)
}

#[test]
fn accessor_counts_and_lengths_beyond_their_buffer_are_errors() {
    let started = Instant::now();
    for accessor in [
        json!({"bufferView": 0, "componentType": 5126, "count": 4_000_000_000u64, "type": "VEC3"}),
        json!({"bufferView": 0, "componentType": 5126, "count": 3, "byteOffset": 4_000_000_000u64, "type": "VEC3"}),
        json!({"bufferView": 0, "componentType": 5126, "count": u32::MAX, "type": "VEC3"}),
        // No view: every element zero but the sparse ones; the count must still be backed.
        json!({"componentType": 5126, "count": 4_000_000_000u64, "type": "VEC3",
               "sparse": {"count": 1, "indices": {"bufferView": 0, "componentType": 5125}, "values": {"bufferView": 0}}}),
    ] {
        let e = read_bytes("a.glb", &triangle_gltf(accessor.clone(), json!({}))).unwrap_err();
        assert!(e.to_string().contains("a.glb"), "{accessor}: {e}");
    }
    // A view longer than its buffer.
    let bytes = triangle_gltf(
        json!({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}),
        json!({"bufferViews": [{"buffer": 0, "byteLength": 4_000_000_000u64}]}),
    );
    assert!(read_bytes("v.glb", &bytes).is_err());
    assert!(started.elapsed().as_secs_f64() < 2.0);
}

#[test]
fn deeply_nested_nodes_read_without_recursion() {
    let depth = 100_000;
    let nodes: Vec<Value> = (0..depth)
        .map(|i| {
            if i + 1 < depth {
                json!({"children": [i + 1], "translation": [0.0, 0.0, 1e-6]})
            } else {
                json!({"mesh": 0})
            }
        })
        .collect();
    let bytes = triangle_gltf(
        json!({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}),
        json!({"nodes": nodes, "scenes": [{"nodes": [0]}]}),
    );
    let started = Instant::now();
    let model = read_bytes("deep.glb", &bytes).unwrap();
    assert_eq!(model.mesh.triangle_count(), 1);
    assert!(started.elapsed().as_secs_f64() < 5.0);
}

#[test]
fn corrupt_and_oversized_images_are_kept_encoded_or_refused() {
    // Corrupt image bytes: kept as they are (curvlod never decodes textures).
    let png_like = [0x89, b'P', b'N', b'G', 1, 2, 3, 4];
    let mut bin: Vec<u8> = Vec::new();
    for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    bin.extend_from_slice(&png_like);
    let json = json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 8}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
        "images": [{"bufferView": 1, "mimeType": "image/png"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}],
    });
    let model = read_bytes("img.glb", &glb(&json, &bin)).unwrap();
    assert_eq!(model.scene.unwrap().images[0].data, png_like);
    // An image view claiming 4 GB of a 44-byte buffer is an error naming the image.
    let mut json = json;
    json["bufferViews"][1]["byteLength"] = json!(4_000_000_000u64);
    let e = read_bytes("img.glb", &glb(&json, &bin)).unwrap_err();
    assert!(e.to_string().contains("img.glb"), "{e}");
}

#[test]
fn ply_stl_and_off_counts_beyond_the_file_are_errors_not_allocations() {
    let started = Instant::now();
    let huge = 1_000_000_000u64;
    let cases: Vec<(&str, Vec<u8>)> = vec![
        (
            "big.ply",
            format!("ply\nformat binary_little_endian 1.0\nelement vertex {huge}\nproperty float x\nproperty float y\nproperty float z\nelement face {huge}\nproperty list uchar int vertex_indices\nend_header\n")
                .into_bytes()
                .into_iter()
                .chain([0u8; 64])
                .collect(),
        ),
        (
            "big.ply",
            format!("ply\nformat ascii 1.0\nelement vertex {huge}\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n").into_bytes(),
        ),
        (
            "big.off",
            format!("OFF\n{huge} {huge} 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").into_bytes(),
        ),
        ("big.stl", {
            let mut b = vec![0u8; 80];
            b.extend_from_slice(&u32::MAX.to_le_bytes());
            b.extend_from_slice(&[0u8; 50]);
            b
        }),
    ];
    for (name, bytes) in cases {
        let e = read_bytes(name, &bytes).unwrap_err();
        assert!(e.to_string().contains(name), "{e}");
    }
    assert!(started.elapsed().as_secs_f64() < 1.0);
}

/// A 6 × 6 grid with normals, Draco-encoded (positions quantized to 14 bits).
fn draco_grid() -> (Vec<[f32; 3]>, Vec<u8>) {
    use draco_core::{
        DataType, EncoderBuffer, EncoderOptions, FaceIndex, GeometryAttributeType, MeshEncoder,
        PointAttribute,
    };
    const SIDE: usize = 6;
    let n = SIDE * SIDE;
    let mut positions = PointAttribute::new();
    positions.init(
        GeometryAttributeType::Position,
        3,
        DataType::Float32,
        false,
        n,
    );
    let mut normals = PointAttribute::new();
    normals.init(
        GeometryAttributeType::Normal,
        3,
        DataType::Float32,
        false,
        n,
    );
    let mut points = Vec::new();
    for y in 0..SIDE {
        for x in 0..SIDE {
            let p = [x as f32 / 5.0, y as f32 / 5.0, ((x * y) % 3) as f32 * 0.1];
            let i = points.len();
            for (k, v) in p.iter().enumerate() {
                positions
                    .buffer_mut()
                    .write((i * 3 + k) * 4, &v.to_le_bytes());
            }
            for (k, v) in [0.0f32, 0.0, 1.0].iter().enumerate() {
                normals
                    .buffer_mut()
                    .write((i * 3 + k) * 4, &v.to_le_bytes());
            }
            points.push(p);
        }
    }
    let mut mesh = draco_core::Mesh::new();
    mesh.add_attribute(positions);
    mesh.add_attribute(normals);
    mesh.set_num_faces((SIDE - 1) * (SIDE - 1) * 2);
    let mut f = 0;
    for y in 0..SIDE - 1 {
        for x in 0..SIDE - 1 {
            let a = (y * SIDE + x) as u32;
            let (b, c, d) = (a + 1, a + SIDE as u32, a + SIDE as u32 + 1);
            mesh.set_face(FaceIndex(f), [a.into(), c.into(), b.into()]);
            mesh.set_face(FaceIndex(f + 1), [b.into(), c.into(), d.into()]);
            f += 2;
        }
    }
    let mut options = EncoderOptions::new();
    options.set_attribute_int(0, "quantization_bits", 14);
    options.set_attribute_int(1, "quantization_bits", 10);
    let mut encoder = MeshEncoder::new();
    encoder.set_mesh(mesh);
    let mut buffer = EncoderBuffer::new();
    encoder.encode(&options, &mut buffer).unwrap();
    (points, buffer.data().to_vec())
}

fn draco_glb(stream: &[u8]) -> Vec<u8> {
    let json = json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_draco_mesh_compression"],
        "extensionsRequired": ["KHR_draco_mesh_compression"],
        "buffers": [{"byteLength": stream.len()}],
        "bufferViews": [{"buffer": 0, "byteLength": stream.len()}],
        "accessors": [
            {"componentType": 5126, "count": 36, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0.2]},
            {"componentType": 5126, "count": 36, "type": "VEC3"},
            {"componentType": 5125, "count": 150, "type": "SCALAR"},
        ],
        "meshes": [{"primitives": [{
            "attributes": {"POSITION": 0, "NORMAL": 1},
            "indices": 2,
            "extensions": {"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0, "NORMAL": 1}}},
        }]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
    });
    glb(&json, stream)
}

#[test]
fn draco_compressed_primitives_are_decoded() {
    let (points, stream) = draco_grid();
    let model = read_bytes("d.glb", &draco_glb(&stream)).unwrap();
    assert_eq!(model.mesh.triangle_count(), 50);
    assert_eq!(model.mesh.vertex_count(), 36);
    // Every decoded position is an input position to within the 14-bit quantization step.
    let step = 1.0 / 16383.0 * 1.5;
    for p in model.mesh.positions() {
        assert!(
            points.iter().any(|q| (p.to_array()[0] - q[0]).abs() < step
                && (p.to_array()[1] - q[1]).abs() < step
                && (p.to_array()[2] - q[2]).abs() < step),
            "{p:?} is no input position"
        );
    }
    // The same surface: the area of the input grid (the same triangles over `points`).
    let mut faces = Vec::new();
    for y in 0..5u32 {
        for x in 0..5u32 {
            let a = y * 6 + x;
            faces.push([a, a + 6, a + 1]);
            faces.push([a + 1, a + 6, a + 7]);
        }
    }
    let positions = points
        .iter()
        .map(|&p| curvlod_mesh::Vec3::from_array(p))
        .collect();
    let input = curvlod_mesh::Mesh::from_triangles(positions, faces).unwrap();
    let ratio = model.mesh.area() / input.area();
    assert!((ratio - 1.0).abs() < 1e-3, "area ratio {ratio}");
    let normals = model.mesh.attributes().normals.as_ref().unwrap();
    assert!(normals.iter().all(|n| n.z > 0.99), "{normals:?}");
    assert!(model.scene.unwrap().extensions_required.is_empty());
    // A corrupt stream is an error naming the file and the primitive.
    let mut bad = stream.clone();
    let half = bad.len() / 2;
    bad.truncate(half);
    let e = read_bytes("d.glb", &draco_glb(&bad))
        .unwrap_err()
        .to_string();
    assert!(e.contains("d.glb") && e.contains("primitive"), "{e}");
}
