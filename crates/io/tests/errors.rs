//! Bad input gets an error that names the file, where in it, and what is wrong; never a panic.

use std::path::{Path, PathBuf};

use curvlod_io::{glb_bytes, read, read_bytes, write_ply, ErrorKind, Location, Scene};
use curvlod_mesh::{Mesh, Vec3};

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn tetrahedron() -> Mesh {
    Mesh::from_triangles(
        vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
        vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
    )
    .unwrap()
}

fn binary_ply() -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("t.ply");
    write_ply(&p, &tetrahedron()).unwrap();
    std::fs::read(p).unwrap()
}

fn binary_stl(facets: u32) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&facets.to_le_bytes());
    for f in 0..facets {
        for v in [
            [0.0f32, 0.0, 1.0],
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0 + f as f32, 0.0],
        ] {
            for c in v {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0, 0]);
    }
    b
}

fn glb() -> Vec<u8> {
    glb_bytes(&Scene::from_mesh(&tetrahedron(), Vec::new()).unwrap())
}

#[test]
fn truncated_binary_ply_names_the_element_row() {
    let dir = tempfile::tempdir().unwrap();
    let full = binary_ply();
    let p = write(dir.path(), "t.ply", &full[..full.len() - 5]);
    let e = read(&p).unwrap_err();
    assert!(matches!(e.kind, ErrorKind::Truncated { .. }), "{e}");
    assert_eq!(
        e.location,
        Some(Location::Element {
            kind: "face".into(),
            index: 3
        })
    );
    assert!(e.to_string().contains("t.ply"), "{e}");
}

#[test]
fn truncated_binary_stl_says_how_many_bytes_are_missing() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "t.stl", &binary_stl(3)[..150]);
    let e = read(&p).unwrap_err();
    assert!(
        matches!(
            e.kind,
            ErrorKind::Truncated {
                needed: 234,
                available: 150,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(
        e.location,
        Some(Location::Element {
            kind: "facet".into(),
            index: 1
        })
    );
}

#[test]
fn truncated_glb_is_reported_with_its_byte_offset() {
    let dir = tempfile::tempdir().unwrap();
    let full = glb();
    let p = write(dir.path(), "t.glb", &full[..full.len() - 10]);
    let e = read(&p).unwrap_err();
    assert!(matches!(e.kind, ErrorKind::Truncated { .. }), "{e}");
    assert!(matches!(e.location, Some(Location::Byte(_))), "{e}");
}

#[test]
fn malformed_ply_header_names_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "t.ply",
        b"ply\nformat binary_middle_endian 1.0\nend_header\n",
    );
    let e = read(&p).unwrap_err();
    assert_eq!(e.location, Some(Location::Line(2)));
    assert!(e.to_string().contains("binary_middle_endian"), "{e}");
}

#[test]
fn malformed_off_counts_name_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "t.off", b"OFF\n# counts follow\nthree 1 0\n");
    let e = read(&p).unwrap_err();
    assert_eq!(e.location, Some(Location::Line(3)), "{e}");
}

#[test]
fn face_index_out_of_range_names_the_line_and_the_index() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "t.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    let e = read(&p).unwrap_err();
    assert!(
        matches!(e.kind, ErrorKind::IndexOutOfRange { index: 9, count: 3 }),
        "{e}"
    );
    assert_eq!(e.location, Some(Location::Line(4)));
    let ply = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
                end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n";
    let e = read(write(dir.path(), "t.ply", ply)).unwrap_err();
    assert!(
        matches!(e.kind, ErrorKind::IndexOutOfRange { index: 7, .. }),
        "{e}"
    );
    assert_eq!(e.location, Some(Location::Line(13)));
}

#[test]
fn non_finite_coordinates_report_the_first_bad_vertex() {
    let dir = tempfile::tempdir().unwrap();
    let obj = b"v 0 0 0\n# two more\nv 1 0 0\nv nan 1 0\nv 0 inf 0\nf 1 2 3\n";
    let e = read(write(dir.path(), "t.obj", obj)).unwrap_err();
    assert!(
        matches!(e.kind, ErrorKind::NonFinite { vertex: 2, .. }),
        "{e}"
    );
    assert_eq!(e.location, Some(Location::Line(4)));
    let off = b"OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n";
    let e = read(write(dir.path(), "t.off", off)).unwrap_err();
    assert!(
        matches!(e.kind, ErrorKind::NonFinite { vertex: 1, .. }),
        "{e}"
    );
    assert_eq!(e.location, Some(Location::Line(4)));
    let mut stl = binary_stl(2);
    stl[84 + 50 + 12 + 12 + 4..84 + 50 + 12 + 12 + 8].copy_from_slice(&f32::NAN.to_le_bytes());
    let e = read(write(dir.path(), "t.stl", &stl)).unwrap_err();
    assert!(
        matches!(e.kind, ErrorKind::NonFinite { vertex: 4, .. }),
        "{e}"
    );
}

#[test]
fn a_required_unknown_extension_is_named() {
    let dir = tempfile::tempdir().unwrap();
    // EXT_meshopt_compression and KHR_draco_mesh_compression are decoded (tests/compressed.rs);
    // any other required extension is named.
    let ext = "EXT_some_future_compression";
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"extensionsUsed":["{ext}"],"extensionsRequired":["{ext}"]}}"#
    );
    let e = read(write(dir.path(), "t.gltf", json.as_bytes())).unwrap_err();
    assert!(
        matches!(&e.kind, ErrorKind::UnsupportedExtension { extension, .. } if extension == ext),
        "{e}"
    );
    assert!(e.to_string().contains(ext), "{e}");
}

#[test]
fn a_png_named_ply_or_text_named_stl_is_not_a_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let png = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\0\x01\0\0\0\x01\x08\x06\0\0\0";
    for name in ["t.ply", "t.obj", "t.stl", "t.off", "t.glb"] {
        let e = read(write(dir.path(), name, png)).unwrap_err();
        assert!(matches!(e.kind, ErrorKind::NotAMesh { .. }), "{name}: {e}");
        assert!(e.to_string().contains("PNG"), "{name}: {e}");
    }
    let garbage = "Dear reader, this is a letter and not a triangle mesh at all. ".repeat(4);
    let e = read(write(dir.path(), "t.stl", garbage.as_bytes())).unwrap_err();
    assert!(matches!(e.kind, ErrorKind::NotAMesh { .. }), "{e}");
}

#[test]
fn an_empty_file_says_so() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["t.ply", "t.obj", "t.stl", "t.off", "t.gltf", "t.glb"] {
        let e = read(write(dir.path(), name, b"")).unwrap_err();
        assert!(matches!(e.kind, ErrorKind::Empty), "{name}: {e}");
    }
}

#[test]
fn a_mesh_without_triangles_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let e = read(write(dir.path(), "t.obj", b"v 0 0 0\nv 1 0 0\nl 1 2\n")).unwrap_err();
    assert!(matches!(e.kind, ErrorKind::NoTriangles), "{e}");
}

/// Valid small files of every format and encoding.
fn valid_files() -> Vec<(&'static str, Vec<u8>)> {
    let ascii_ply = b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
                      property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
                      element face 2\nproperty list uchar int vertex_indices\nend_header\n\
                      0 0 0 1 2 3\n1 0 0 4 5 6\n0 1 0 7 8 9\n0 0 1 1 1 1\n3 0 1 2\n4 0 1 3 2\n"
        .to_vec();
    let stl =
        b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n\
                endloop\nendfacet\nendsolid t\n"
            .to_vec();
    let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvn 0 0 1\ng a\n\
                f 1/1/1 2/2/1 3/1/1\nf -1 -3 \\\n-2\n"
        .to_vec();
    let off = b"OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n".to_vec();
    vec![
        ("t.ply", binary_ply()),
        ("t.ply", ascii_ply),
        ("t.stl", binary_stl(2)),
        ("t.stl", stl),
        ("t.obj", obj),
        ("t.off", off),
        ("t.glb", glb()),
    ]
}

#[test]
fn every_truncation_and_corruption_of_valid_files_is_an_error_or_a_mesh_never_a_panic() {
    for (name, bytes) in valid_files() {
        read_bytes(name, &bytes).unwrap_or_else(|e| panic!("{name} should read: {e}"));
        for len in 0..bytes.len() {
            let _ = read_bytes(name, &bytes[..len]);
        }
        for at in 0..bytes.len() {
            for value in [0u8, 0xff, b'9', b'-', b' '] {
                let mut corrupt = bytes.clone();
                corrupt[at] = value;
                let _ = read_bytes(name, &corrupt);
            }
        }
    }
}
