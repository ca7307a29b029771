//! STL, ascii and binary, told apart by content: a binary file is exactly `84 + 50 n` bytes
//! for the `n` its header announces (a binary header may well begin with `solid`), an ascii
//! file begins with `solid` and is text.

use std::path::Path;

use curvlod_mesh::{MeshBuilder, Vec3};

use crate::error::{Error, ErrorKind, Location};
use crate::model::{Format, Model};
use crate::text::{describe_content, number, Tokens};

fn looks_like_text(bytes: &[u8]) -> bool {
    bytes
        .iter()
        .all(|&b| b.is_ascii_graphic() || b.is_ascii_whitespace())
}

/// Reads an STL file's bytes.
pub(crate) fn read(path: &Path, bytes: &[u8]) -> Result<Model, Error> {
    let announced = bytes
        .get(80..84)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as u64);
    if let Some(n) = announced {
        if 84 + 50 * n == bytes.len() as u64 {
            return read_binary(path, bytes, n as usize);
        }
    }
    let head = &bytes[..bytes.len().min(512)];
    let trimmed = head.trim_ascii_start();
    if trimmed.starts_with(b"solid") && looks_like_text(head) {
        return read_ascii(path, bytes);
    }
    if looks_like_text(&bytes[..bytes.len().min(84)]) {
        return Err(Error::new(
            path,
            None,
            ErrorKind::NotAMesh {
                format: "STL",
                found: format!(
                    "text that does not begin with \"solid\" ({})",
                    describe_content(bytes)
                ),
            },
        ));
    }
    if let Some(found) = crate::text::known_signature(bytes) {
        return Err(Error::new(
            path,
            None,
            ErrorKind::NotAMesh {
                format: "STL",
                found: found.to_string(),
            },
        ));
    }
    let Some(n) = announced else {
        return Err(Error::new(
            path,
            None,
            ErrorKind::Truncated {
                what: "the binary STL header".into(),
                needed: 84,
                available: bytes.len() as u64,
            },
        ));
    };
    let needed = 84 + 50 * n;
    if needed > bytes.len() as u64 {
        let facet = (bytes.len() - 84) / 50;
        return Err(Error::new(
            path,
            Some(Location::Element {
                kind: "facet".into(),
                index: facet,
            }),
            ErrorKind::Truncated {
                what: format!("a binary STL of {n} facets"),
                needed,
                available: bytes.len() as u64,
            },
        ));
    }
    // Longer than announced: some exporters append bytes after the facets; the header count
    // is what the file means.
    read_binary(path, bytes, n as usize)
}

fn read_binary(path: &Path, bytes: &[u8], n: usize) -> Result<Model, Error> {
    let mut positions = Vec::with_capacity(3 * n);
    for facet in 0..n {
        let base = 84 + 50 * facet;
        for k in 0..3 {
            let at = base + 12 + 12 * k;
            let c = |i: usize| {
                let o = at + 4 * i;
                f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]])
            };
            let p = Vec3::new(c(0), c(1), c(2));
            if !p.is_finite() {
                return Err(Error::new(
                    path,
                    Some(Location::Byte(at as u64)),
                    ErrorKind::NonFinite {
                        vertex: 3 * facet + k,
                        value: p.to_array(),
                    },
                ));
            }
            positions.push(p);
        }
    }
    build(path, positions, true)
}

fn build(path: &Path, positions: Vec<Vec3>, binary: bool) -> Result<Model, Error> {
    let mut b = MeshBuilder::new();
    b.reserve(0, positions.len() / 3);
    b.add_vertices(&positions);
    for t in 0..positions.len() as u32 / 3 {
        b.add_triangle([3 * t, 3 * t + 1, 3 * t + 2]);
    }
    let mesh = b
        .build()
        .map_err(|e| Error::new(path, None, ErrorKind::Mesh(e)))?;
    Ok(Model::from_mesh(Format::Stl { binary }, mesh))
}

fn read_ascii(path: &Path, bytes: &[u8]) -> Result<Model, Error> {
    let mut tokens = Tokens::new(bytes, 0, 1);
    let err = |line: usize, msg: String| {
        Error::new(path, Some(Location::Line(line)), ErrorKind::Malformed(msg))
    };
    let mut positions = Vec::new();
    let mut polygon: Vec<Vec3> = Vec::new();
    while let Some((word, line)) = tokens.next_token() {
        match word {
            "solid" | "endsolid" => {
                tokens.rest_of_line();
            }
            "facet" => {
                tokens.rest_of_line();
                polygon.clear();
            }
            "outer" | "loop" | "endloop" => {}
            "vertex" => {
                let mut p = [0.0f32; 3];
                for c in &mut p {
                    let (t, l) = tokens
                        .next_token()
                        .ok_or_else(|| err(line, "the file ends inside a vertex".into()))?;
                    *c = number(t, "a coordinate").map_err(|m| err(l, m))?;
                }
                let p = Vec3::from_array(p);
                if !p.is_finite() {
                    return Err(Error::new(
                        path,
                        Some(Location::Line(line)),
                        ErrorKind::NonFinite {
                            vertex: positions.len() + polygon.len(),
                            value: p.to_array(),
                        },
                    ));
                }
                polygon.push(p);
            }
            "endfacet" => {
                for k in 2..polygon.len() {
                    positions.extend_from_slice(&[polygon[0], polygon[k - 1], polygon[k]]);
                }
                polygon.clear();
            }
            other => {
                return Err(err(
                    line,
                    format!("unexpected {other:?} (expected facet, vertex or endfacet)"),
                ))
            }
        }
    }
    build(path, positions, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_stl_whose_header_begins_with_solid_is_read_as_binary() {
        let mut bytes = b"solid but really binary".to_vec();
        bytes.resize(80, b' ');
        bytes.extend_from_slice(&1u32.to_le_bytes());
        for v in [
            [0.0f32, 0.0, 1.0],
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ] {
            for c in v {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        bytes.extend_from_slice(&[0, 0]);
        let m = read(Path::new("t.stl"), &bytes).unwrap();
        assert_eq!(m.format, Format::Stl { binary: true });
        assert_eq!(m.mesh.triangle_count(), 1);
    }

    #[test]
    fn ascii_stl_welds_shared_corners() {
        let text = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n\
                    vertex 0 1 0\nendloop\nendfacet\nfacet normal 0 0 1\nouter loop\n\
                    vertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        let m = read(Path::new("t.stl"), text.as_bytes()).unwrap();
        assert_eq!(m.format, Format::Stl { binary: false });
        assert_eq!(m.mesh.vertex_count(), 4);
        assert_eq!(m.mesh.triangle_count(), 2);
    }
}
