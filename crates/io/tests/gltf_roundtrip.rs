//! A glTF scene written by the GLB writer reads back the same: geometry with seams and
//! attributes, materials, textures, samplers, images, node transforms, extensions and extras.

use curvlod_io::{
    glb_bytes, read, read_bytes, write_glb, Image, Node, Primitive, Scene, SceneMesh, Texture,
    Transform,
};
use curvlod_mesh::{MeshBuilder, Vec2, Vec3, Vec4};
use serde_json::json;

/// A test that cannot run here skips with `why` on a user's machine; under CI (`CI=true`),
/// which has every tool and ../shared, what is missing is a failure instead.
fn skip(why: &str) {
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "CI=true, but this test cannot run: {why}"
    );
    eprintln!("{why}");
}

fn scene() -> Scene {
    let corners = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
    let points = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
    let mut b = MeshBuilder::new();
    // One wedge per corner: every corner its own UV and colour, like a fully seamed mesh.
    for (t, c) in corners.iter().enumerate() {
        for &i in c {
            b.add_vertex(points[i]);
        }
        b.add_triangle([3 * t as u32, 3 * t as u32 + 1, 3 * t as u32 + 2]);
    }
    b.set_normals(
        (0..12)
            .map(|i| Vec3::new(0.0, (i as f32).cos(), (i as f32).sin()))
            .collect(),
    );
    b.add_uv_set((0..12).map(|i| Vec2::new(i as f32 / 12.0, 0.5)).collect());
    b.add_uv_set((0..12).map(|i| Vec2::new(0.25, i as f32 / 12.0)).collect());
    b.set_colors(
        (0..12)
            .map(|i| Vec4::new(i as f32 / 12.0, 0.5, 0.25, 1.0))
            .collect(),
    );
    let mesh = b.build().unwrap();
    Scene {
        nodes: vec![
            Node {
                name: Some("root".into()),
                transform: Transform::Trs {
                    translation: [1.0, 2.0, 3.0],
                    rotation: [0.0, 0.6, 0.0, 0.8],
                    scale: [2.0, 2.0, 2.0],
                },
                children: vec![1],
                extras: Some(json!({"note": "kept"})),
                ..Node::default()
            },
            Node {
                name: Some("lod0".into()),
                transform: Transform::Matrix([
                    1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 5.0, 0.0, 0.0, 1.0,
                ]),
                mesh: Some(0),
                extensions: Some(json!({"MSFT_lod": {"ids": []}})),
                ..Node::default()
            },
        ],
        roots: vec![0],
        meshes: vec![SceneMesh {
            name: Some("tetra".into()),
            primitives: vec![Primitive {
                mesh,
                material: Some(0),
            }],
            extras: Some(json!({"units": "mm"})),
        }],
        materials: vec![json!({
            "name": "painted",
            "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "baseColorFactor": [1.0, 0.5, 0.25, 1.0]},
            "doubleSided": true
        })],
        textures: vec![Texture {
            name: Some("albedo".into()),
            source: Some(0),
            sampler: Some(0),
            extensions: None,
        }],
        samplers: vec![json!({"magFilter": 9729, "wrapS": 33648})],
        images: vec![Image {
            name: Some("albedo.png".into()),
            mime_type: "image/png".into(),
            data: b"\x89PNG not really".to_vec(),
        }],
        extensions_used: vec!["MSFT_lod".into()],
        extensions_required: Vec::new(),
    }
}

#[test]
fn a_written_scene_reads_back_identically() {
    let original = scene();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.glb");
    write_glb(&path, &original).unwrap();
    let model = read(&path).unwrap();
    assert_eq!(model.scene.as_ref().unwrap(), &original);
    // The analysis mesh places the instance: root TRS times the child's matrix.
    let world = original.nodes[0].transform.matrix() * original.nodes[1].transform.matrix();
    assert_eq!(
        model.mesh.positions()[0],
        world.transform_point3(Vec3::ZERO)
    );
    assert_eq!(model.mesh.triangle_count(), 4);
    assert_eq!(model.mesh.material(0), 0);
}

#[test]
fn a_shared_gltf_round_trips_through_the_writer() {
    let shared = match std::env::var_os("CURVLOD_SHARED") {
        Some(d) => std::path::PathBuf::from(d),
        None => std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"),
    };
    let path = shared.join("meshes/trimesh/models/BoxTextured.glb");
    if !path.exists() {
        skip(&format!("skipping: {} not found", path.display()));
        return;
    }
    let first = read(&path).unwrap();
    let scene = first.scene.unwrap();
    let back = read_bytes("again.glb", &glb_bytes(&scene)).unwrap();
    assert_eq!(back.scene.unwrap(), scene);
    assert_eq!(back.mesh, first.mesh);
}
