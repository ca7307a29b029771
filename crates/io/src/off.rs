//! OFF and its variants (COFF, NOFF, CNOFF, STOFF, ...): `#` comments, polygons
//! fan-triangulated, per-vertex normals, colours and texture coordinates kept.

use std::path::Path;

use curvlod_mesh::{MeshBuilder, Vec2, Vec3, Vec4};

use crate::error::{Error, ErrorKind, Location};
use crate::model::{Format, Model};
use crate::text::{describe_content, number};

/// Reads an OFF file's bytes. OFF is read line by line: each vertex and each face on its own
/// line, which is what every writer does and what lets a COFF colour have 3 or 4 channels.
pub(crate) fn read(path: &Path, bytes: &[u8]) -> Result<Model, Error> {
    let err = |line: usize, msg: String| {
        Error::new(path, Some(Location::Line(line)), ErrorKind::Malformed(msg))
    };
    let Ok(text) = std::str::from_utf8(bytes) else {
        return Err(Error::new(
            path,
            None,
            ErrorKind::NotAMesh {
                format: "OFF",
                found: describe_content(bytes),
            },
        ));
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.split('#').next().unwrap_or("")))
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((line, first)) = lines.next() else {
        return Err(err(
            1,
            "no OFF header (the file holds only comments)".into(),
        ));
    };
    let mut words = first.split_whitespace();
    let keyword = words.next().unwrap_or("");
    let Some(prefix) = keyword.strip_suffix("OFF") else {
        return Err(Error::new(
            path,
            Some(Location::Line(line)),
            ErrorKind::NotAMesh {
                format: "OFF",
                found: format!("the first line is {:?}, not OFF", first.trim()),
            },
        ));
    };
    if prefix.contains('4') || prefix.contains('n') {
        return Err(err(
            line,
            format!("{keyword}: only 3-dimensional OFF is supported"),
        ));
    }
    let (uv, colour, normal) = (
        prefix.contains("ST"),
        prefix.contains('C'),
        prefix.contains('N'),
    );
    let mut counts: Vec<&str> = words.collect();
    let mut count_line = line;
    if counts.is_empty() {
        let Some((l, c)) = lines.next() else {
            return Err(err(
                line,
                "no vertex and face counts after the header".into(),
            ));
        };
        counts = c.split_whitespace().collect();
        count_line = l;
    }
    if counts.len() < 2 {
        return Err(err(count_line, "expected vertex and face counts".into()));
    }
    let nv: usize = number(counts[0], "a vertex count").map_err(|m| err(count_line, m))?;
    let nf: usize = number(counts[1], "a face count").map_err(|m| err(count_line, m))?;
    let mut positions = Vec::with_capacity(nv.min(bytes.len() / 6));
    let mut normals = Vec::new();
    let mut colours = Vec::new();
    let mut uvs = Vec::new();
    let mut values: Vec<f32> = Vec::with_capacity(12);
    for v in 0..nv {
        let Some((line, l)) = lines.next() else {
            return Err(err(
                text.lines().count(),
                format!("the file ends at vertex {v}; the header announces {nv}"),
            ));
        };
        values.clear();
        for w in l.split_whitespace() {
            values.push(number(w, "a number").map_err(|m| err(line, m))?);
        }
        let needed = 3 + 3 * normal as usize + 2 * uv as usize;
        if values.len() < needed {
            return Err(err(
                line,
                format!("vertex {v} has {} numbers, needs {needed}", values.len()),
            ));
        }
        let p = Vec3::new(values[0], values[1], values[2]);
        if !p.is_finite() {
            return Err(Error::new(
                path,
                Some(Location::Line(line)),
                ErrorKind::NonFinite {
                    vertex: v,
                    value: p.to_array(),
                },
            ));
        }
        positions.push(p);
        let mut at = 3;
        if normal {
            normals.push(Vec3::new(values[3], values[4], values[5]));
            at = 6;
        }
        if colour {
            let channels = values.len() - at - 2 * uv as usize;
            let c = &values[at..at + channels.min(4)];
            let scale = if c.iter().any(|&x| x > 1.0) {
                255.0
            } else {
                1.0
            };
            let get = |i: usize, default: f32| c.get(i).map_or(default, |x| x / scale);
            colours.push(Vec4::new(
                get(0, 0.0),
                get(1, 0.0),
                get(2, 0.0),
                get(3, 1.0),
            ));
            at += channels;
        }
        if uv {
            uvs.push(Vec2::new(values[at], values[at + 1]));
        }
    }
    let mut b = MeshBuilder::new();
    b.reserve(0, nf.min(bytes.len() / 6));
    b.add_vertices(&positions);
    for f in 0..nf {
        let Some((line, l)) = lines.next() else {
            return Err(err(
                text.lines().count(),
                format!("the file ends at face {f}; the header announces {nf}"),
            ));
        };
        let mut words = l.split_whitespace();
        let n: usize =
            number(words.next().unwrap_or(""), "a vertex count").map_err(|m| err(line, m))?;
        let mut face = Vec::with_capacity(n);
        for _ in 0..n {
            let w = words
                .next()
                .ok_or_else(|| err(line, format!("face {f} has fewer than {n} indices")))?;
            let i: i64 = number(w, "a vertex index").map_err(|m| err(line, m))?;
            if i < 0 || i >= nv as i64 {
                return Err(Error::new(
                    path,
                    Some(Location::Line(line)),
                    ErrorKind::IndexOutOfRange {
                        index: i,
                        count: nv,
                    },
                ));
            }
            face.push(i as u32);
        }
        for k in 2..face.len() {
            b.add_triangle([face[0], face[k - 1], face[k]]);
        }
    }
    if normal {
        b.set_normals(normals);
    }
    if colour {
        b.set_colors(colours);
    }
    if uv {
        b.add_uv_set(uvs);
    }
    let mesh = b
        .build()
        .map_err(|e| Error::new(path, None, ErrorKind::Mesh(e)))?;
    Ok(Model::from_mesh(Format::Off, mesh))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coff_with_comments_and_a_quad() {
        let text =
            "COFF # coloured\n# a comment line\n4 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n\
                    1 1 0 0 0 255 255\n0 1 0 255 255 255 255\n4 0 1 2 3\n";
        let m = read(Path::new("t.off"), text.as_bytes()).unwrap();
        assert_eq!(m.mesh.triangles(), &[[0, 1, 2], [0, 2, 3]]);
        let c = m.mesh.attributes().colors.as_ref().unwrap();
        assert_eq!(c[1], Vec4::new(0.0, 1.0, 0.0, 1.0));
    }
}
