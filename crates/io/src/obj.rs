//! Wavefront OBJ (+ MTL) through tobj, and an OBJ writer.
//!
//! tobj does the parsing (polygons fan-triangulated, negative indices, groups, `usemtl`,
//! `mtllib`). Around it this module adds what tobj lacks:
//! * `\` line continuations, which tobj reads as part of a number (it fails on them);
//! * a fast index pass before tobj, because tobj reports a bad index without its line, and an
//!   index of 0 in a `vt`/`vn` slot overflows inside tobj;
//! * line numbers for every error, found by re-scanning the text only when tobj fails.

use std::borrow::Cow;
use std::io::Write;
use std::path::Path;

use curvlod_mesh::{Mesh, MeshBuilder, Vec2, Vec3, Vec4};

use crate::error::{Error, ErrorKind, Location};
use crate::model::{Format, Material, Model, ObjGroup};
use crate::scene::NO_MATERIAL;
use crate::text::known_signature;

/// Joins `\`-continued lines. The joined statement keeps the line number of its first line,
/// and blank lines are appended after it so that every later line keeps its number.
fn join_continuations(text: &str) -> Cow<'_, str> {
    if !text.contains("\\\n") && !text.contains("\\\r\n") {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len());
    let mut pending_newlines = 0;
    for line in text.split_inclusive('\n') {
        let body = line.trim_end_matches(['\n', '\r']);
        if let Some(head) = body.strip_suffix('\\') {
            out.push_str(head);
            out.push(' ');
            pending_newlines += 1;
        } else {
            out.push_str(body);
            out.push('\n');
            for _ in 0..pending_newlines {
                out.push('\n');
            }
            pending_newlines = 0;
        }
    }
    Cow::Owned(out)
}

/// The material name given to a bare `usemtl` (which means "no material"): tobj rejects an
/// empty name, and maps a name no library defines to no material, which is what it means.
const NO_MATERIAL_NAME: &str = "curvlod:no-material";

/// What the pass before tobj finds.
struct Checked {
    /// Lines that are a bare `usemtl`, 0-based.
    bare_usemtl: Vec<usize>,
    /// Positions no face uses, which tobj drops but which count as the file's vertices.
    unreferenced: Vec<Vec3>,
}

/// Checks every face index (position, texture and normal slots) against the number of
/// elements defined before it, as OBJ requires, and reports the first bad one with its line.
/// Also notes bare `usemtl` lines and the positions no face uses.
fn check_indices(path: &Path, text: &str) -> Result<Checked, Error> {
    let mut counts = [0i64; 3];
    let mut bare_usemtl = Vec::new();
    let mut vertex_lines: Vec<&str> = Vec::new();
    let mut referenced: Vec<bool> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim_start();
        let mut words = line.split_ascii_whitespace();
        match words.next() {
            Some("v") => {
                counts[0] += 1;
                vertex_lines.push(line);
            }
            Some("vt") => counts[1] += 1,
            Some("vn") => counts[2] += 1,
            Some("usemtl") if words.next().is_none() => bare_usemtl.push(n),
            Some("f") => {
                for corner in words {
                    for (slot, field) in corner.split('/').enumerate().take(3) {
                        if field.is_empty() && slot > 0 {
                            continue;
                        }
                        let bad = |msg: ErrorKind| {
                            Err(Error::new(path, Some(Location::Line(n + 1)), msg))
                        };
                        let Ok(i) = field.parse::<i64>() else {
                            return bad(ErrorKind::Malformed(format!(
                                "face corner {corner:?} is not an index"
                            )));
                        };
                        let count = counts[slot];
                        let resolved = if i < 0 { count + i } else { i - 1 };
                        if i == 0 || resolved < 0 || resolved >= count {
                            let what = ["vertex", "texture coordinate", "normal"][slot];
                            return bad(if slot == 0 {
                                ErrorKind::IndexOutOfRange {
                                    index: i,
                                    count: count as usize,
                                }
                            } else {
                                ErrorKind::Malformed(format!(
                                    "{what} index {i} is out of range: there are {count}"
                                ))
                            });
                        }
                        if slot == 0 {
                            if referenced.len() < count as usize {
                                referenced.resize(count as usize, false);
                            }
                            referenced[resolved as usize] = true;
                        }
                    }
                }
            }
            _ => {}
        }
    }
    referenced.resize(vertex_lines.len(), false);
    let unreferenced = vertex_lines
        .iter()
        .zip(&referenced)
        .filter(|(_, &r)| !r)
        .filter_map(|(line, _)| {
            let c: Vec<f32> = line
                .split_ascii_whitespace()
                .skip(1)
                .take(3)
                .filter_map(|w| w.parse().ok())
                .collect();
            (c.len() == 3).then(|| Vec3::new(c[0], c[1], c[2]))
        })
        .collect();
    Ok(Checked {
        bare_usemtl,
        unreferenced,
    })
}

/// Gives every bare `usemtl` line a name no library defines (see [`NO_MATERIAL_NAME`]).
fn name_bare_usemtl<'a>(text: Cow<'a, str>, lines: &[usize]) -> Cow<'a, str> {
    if lines.is_empty() {
        return text;
    }
    let mut out = String::with_capacity(text.len() + lines.len() * 24);
    let mut next = lines.iter().peekable();
    for (n, line) in text.split_inclusive('\n').enumerate() {
        if next.peek() == Some(&&n) {
            next.next();
            out.push_str("usemtl ");
            out.push_str(NO_MATERIAL_NAME);
            out.push('\n');
        } else {
            out.push_str(line);
        }
    }
    Cow::Owned(out)
}

/// The line of the first statement `keyword` whose numbers do not parse (for tobj's errors,
/// which carry no line).
fn find_unparsable(text: &str, keyword: &str, needed: usize) -> Option<(usize, String)> {
    text.lines().enumerate().find_map(|(n, line)| {
        let mut words = line.split_ascii_whitespace();
        if words.next() != Some(keyword) {
            return None;
        }
        let numbers: Vec<&str> = words.collect();
        let ok = numbers.len() >= needed && numbers.iter().all(|w| w.parse::<f32>().is_ok());
        (!ok).then(|| (n + 1, line.trim().to_string()))
    })
}

/// The first `v` statement with a non-finite coordinate: its vertex index and line.
fn find_non_finite(text: &str) -> Option<(usize, usize, [f32; 3])> {
    let mut vertex = 0;
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_ascii_whitespace();
        if words.next() != Some("v") {
            continue;
        }
        let mut p = [0.0f32; 3];
        for (c, w) in p.iter_mut().zip(words) {
            *c = w.parse().unwrap_or(f32::NAN);
        }
        if !p.iter().all(|c| c.is_finite()) {
            return Some((vertex, n + 1, p));
        }
        vertex += 1;
    }
    None
}

fn tobj_error(path: &Path, text: &str, e: tobj::LoadError) -> Error {
    let statement = match e {
        tobj::LoadError::PositionParseError => Some(("v", 3)),
        tobj::LoadError::NormalParseError => Some(("vn", 3)),
        tobj::LoadError::TexcoordParseError => Some(("vt", 1)),
        tobj::LoadError::ColorParseError => Some(("v", 6)),
        _ => None,
    };
    match statement.and_then(|(k, n)| find_unparsable(text, k, n)) {
        Some((line, s)) => Error::new(
            path,
            Some(Location::Line(line)),
            ErrorKind::Malformed(format!("{e}: {s:?}")),
        ),
        None => Error::new(path, None, ErrorKind::Malformed(e.to_string())),
    }
}

fn convert_material(m: tobj::Material) -> Material {
    Material {
        name: m.name,
        diffuse: m.diffuse,
        ambient: m.ambient,
        specular: m.specular,
        shininess: m.shininess,
        opacity: m.dissolve,
        diffuse_texture: m.diffuse_texture,
        normal_texture: m.normal_texture,
    }
}

/// Reads an OBJ file's bytes; `.mtl` libraries are looked up beside the file. A missing or
/// broken `.mtl` is not an error: the triangles keep their material indices, unnamed.
pub(crate) fn read(path: &Path, bytes: &[u8]) -> Result<Model, Error> {
    let not_obj = |found: String| {
        Error::new(
            path,
            None,
            ErrorKind::NotAMesh {
                format: "OBJ",
                found,
            },
        )
    };
    if let Some(found) = known_signature(bytes) {
        return Err(not_obj(found.to_string()));
    }
    let text = std::str::from_utf8(bytes)
        .map_err(|e| not_obj(format!("binary data, not text (byte {})", e.valid_up_to())))?;
    let text = join_continuations(text);
    let checked = check_indices(path, &text)?;
    let text = name_bare_usemtl(text, &checked.bare_usemtl);
    let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, materials) = tobj::load_obj_buf(&mut text.as_bytes(), &options, |p| {
        tobj::load_mtl(dir.join(p))
    })
    .map_err(|e| tobj_error(path, &text, e))?;
    let materials: Vec<Material> = materials
        .unwrap_or_default()
        .into_iter()
        .map(convert_material)
        .collect();
    let vertex_total: usize = models.iter().map(|m| m.mesh.positions.len() / 3).sum();
    let has = |f: fn(&tobj::Mesh) -> bool| models.iter().any(|m| f(&m.mesh));
    let (has_normals, has_uvs, has_colours) = (
        has(|m| !m.normals.is_empty()),
        has(|m| !m.texcoords.is_empty()),
        has(|m| !m.vertex_color.is_empty()),
    );
    let mut positions = Vec::with_capacity(vertex_total);
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    let mut colours = Vec::new();
    let mut b = MeshBuilder::new();
    let mut groups = Vec::with_capacity(models.len());
    let any_material = !materials.is_empty() || models.iter().any(|m| m.mesh.material_id.is_some());
    for model in &models {
        let m = &model.mesh;
        let base = positions.len() as u32;
        let n = m.positions.len() / 3;
        positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|c| Vec3::new(c[0], c[1], c[2])),
        );
        // Missing attributes in a group are filled so that every wedge has every attribute.
        if has_normals {
            if m.normals.len() == 3 * n {
                normals.extend(
                    m.normals
                        .chunks_exact(3)
                        .map(|c| Vec3::new(c[0], c[1], c[2])),
                );
            } else {
                normals.resize(positions.len(), Vec3::ZERO);
            }
        }
        if has_uvs {
            if m.texcoords.len() == 2 * n {
                uvs.extend(m.texcoords.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])));
            } else {
                uvs.resize(positions.len(), Vec2::ZERO);
            }
        }
        if has_colours {
            if m.vertex_color.len() == 3 * n {
                colours.extend(
                    m.vertex_color
                        .chunks_exact(3)
                        .map(|c| Vec4::new(c[0], c[1], c[2], 1.0)),
                );
            } else {
                colours.resize(positions.len(), Vec4::ONE);
            }
        }
        let first = b.triangle_count();
        let material = m.material_id.map_or(NO_MATERIAL, |i| i as u32);
        for t in m.indices.chunks_exact(3) {
            let t = [base + t[0], base + t[1], base + t[2]];
            if any_material {
                b.add_triangle_with_material(t, material);
            } else {
                b.add_triangle(t);
            }
        }
        groups.push(ObjGroup {
            name: model.name.clone(),
            triangles: first..b.triangle_count(),
        });
    }
    if positions.iter().any(|p| !p.is_finite()) {
        if let Some((vertex, line, value)) = find_non_finite(&text) {
            return Err(Error::new(
                path,
                Some(Location::Line(line)),
                ErrorKind::NonFinite { vertex, value },
            ));
        }
    }
    // Unused positions join as wedges no triangle uses, with neutral attributes.
    positions.extend_from_slice(&checked.unreferenced);
    b.add_vertices(&positions);
    let total = positions.len();
    if has_normals {
        normals.resize(total, Vec3::ZERO);
        b.set_normals(normals);
    }
    if has_uvs {
        uvs.resize(total, Vec2::ZERO);
        b.add_uv_set(uvs);
    }
    if has_colours {
        colours.resize(total, Vec4::ONE);
        b.set_colors(colours);
    }
    let mesh = b
        .build()
        .map_err(|e| Error::new(path, None, ErrorKind::Mesh(e)))?;
    Ok(Model {
        format: Format::Obj,
        mesh,
        materials,
        groups,
        scene: None,
    })
}

/// Writes `mesh` as OBJ: welded positions as `v`, one `vt` (first UV set) and one `vn` per
/// wedge, so seams and their attributes read back unchanged, and `usemtl` runs by triangle
/// material. With `materials`, a `.mtl` beside the file (same stem) defines them by name; a
/// triangle whose material index has no entry gets no `usemtl`.
pub fn write_obj(path: impl AsRef<Path>, mesh: &Mesh, materials: &[Material]) -> Result<(), Error> {
    let path = path.as_ref();
    let mtl = path.with_extension("mtl");
    let mtl_name = mtl
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    if !materials.is_empty() {
        crate::write_atomic(&mtl, |w| write_mtl(w, materials))?;
    }
    crate::write_atomic(path, |w| {
        write_obj_to(
            w,
            mesh,
            materials,
            (!materials.is_empty()).then_some(&mtl_name),
        )
    })
}

fn write_mtl(w: &mut impl Write, materials: &[Material]) -> std::io::Result<()> {
    writeln!(w, "# written by curvlod")?;
    for (i, m) in materials.iter().enumerate() {
        writeln!(w, "newmtl {}", material_name(materials, i))?;
        let rgb = |w: &mut dyn Write, key: &str, c: Option<[f32; 3]>| match c {
            Some([r, g, b]) => writeln!(w, "{key} {r} {g} {b}"),
            None => Ok(()),
        };
        rgb(w, "Ka", m.ambient)?;
        rgb(w, "Kd", m.diffuse)?;
        rgb(w, "Ks", m.specular)?;
        if let Some(s) = m.shininess {
            writeln!(w, "Ns {s}")?;
        }
        if let Some(d) = m.opacity {
            writeln!(w, "d {d}")?;
        }
        if let Some(t) = &m.diffuse_texture {
            writeln!(w, "map_Kd {t}")?;
        }
        if let Some(t) = &m.normal_texture {
            writeln!(w, "norm {t}")?;
        }
        writeln!(w)?;
    }
    Ok(())
}

/// A usable `newmtl`/`usemtl` name: the material's own, or `material_<i>` when it has none.
fn material_name(materials: &[Material], i: usize) -> String {
    let name = materials[i].name.trim();
    if name.is_empty() {
        format!("material_{i}")
    } else {
        name.replace(char::is_whitespace, "_")
    }
}

fn write_obj_to(
    w: &mut impl Write,
    mesh: &Mesh,
    materials: &[Material],
    mtllib: Option<&String>,
) -> std::io::Result<()> {
    writeln!(w, "# written by curvlod")?;
    if let Some(lib) = mtllib {
        writeln!(w, "mtllib {lib}")?;
    }
    for p in mesh.positions() {
        writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
    }
    let attributes = mesh.attributes();
    let uv = attributes.uvs.first();
    if let Some(uv) = uv {
        for t in uv {
            writeln!(w, "vt {} {}", t.x, t.y)?;
        }
    }
    if let Some(normals) = &attributes.normals {
        for n in normals {
            writeln!(w, "vn {} {} {}", n.x, n.y, n.z)?;
        }
    }
    let mut current = None;
    for (t, (tri, corners)) in mesh.triangles().iter().zip(mesh.corners()).enumerate() {
        let m = mesh.material(t) as usize;
        if m < materials.len() && current != Some(m) {
            writeln!(w, "usemtl {}", material_name(materials, m))?;
            current = Some(m);
        }
        w.write_all(b"f")?;
        for k in 0..3 {
            let (v, wedge) = (tri[k] + 1, corners[k] + 1);
            match (uv.is_some(), attributes.normals.is_some()) {
                (true, true) => write!(w, " {v}/{wedge}/{wedge}")?,
                (true, false) => write!(w, " {v}/{wedge}")?,
                (false, true) => write!(w, " {v}//{wedge}")?,
                (false, false) => write!(w, " {v}")?,
            }
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_text(text: &str) -> Result<Model, Error> {
        read(Path::new("t.obj"), text.as_bytes())
    }

    #[test]
    fn continuations_are_joined_and_later_lines_keep_their_numbers() {
        let m = read_text("v 0 0 0\nv 1 0 0\nv 0 \\\n 1 0\nf 1 2 \\\n3\n").unwrap();
        assert_eq!(m.mesh.triangle_count(), 1);
        let e = read_text("v 0 0 0\nv 1 \\\n0 0\nv 0 1 0\nf 1 2 9\n").unwrap_err();
        assert_eq!(e.location, Some(Location::Line(5)));
    }

    #[test]
    fn negative_indices_and_quads() {
        let m = read_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4 -3 -2 -1\n").unwrap();
        assert_eq!(m.mesh.triangles(), &[[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn zero_texture_index_is_an_error_with_its_line_not_a_panic() {
        let e = read_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/0 2/1 3/1\n").unwrap_err();
        assert_eq!(e.location, Some(Location::Line(5)));
    }

    #[test]
    fn groups_and_materials_are_kept_per_triangle() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("m.mtl"),
            "newmtl red\nKd 1 0 0\nmap_Kd red.png\nnewmtl blue\nKd 0 0 1\n",
        )
        .unwrap();
        let obj = dir.path().join("m.obj");
        std::fs::write(
            &obj,
            "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\ng a\nusemtl blue\nf 1 2 3\n\
             g b\nusemtl red\nf 2 4 3\n",
        )
        .unwrap();
        let m = crate::read(&obj).unwrap();
        assert_eq!(m.materials.len(), 2);
        assert_eq!(m.materials[0].diffuse_texture.as_deref(), Some("red.png"));
        assert_eq!(m.mesh.materials(), &[1, 0]);
        assert_eq!(m.groups.len(), 2);
        assert_eq!(m.groups[1].name, "b");

        let out = dir.path().join("out.obj");
        write_obj(&out, &m.mesh, &m.materials).unwrap();
        let back = crate::read(&out).unwrap();
        assert_eq!(back.mesh.positions(), m.mesh.positions());
        assert_eq!(back.mesh.triangles(), m.mesh.triangles());
        assert_eq!(back.materials[1].name, "blue");
        assert_eq!(back.mesh.materials(), &[1, 0]);
    }

    #[test]
    fn a_seam_writes_back_unchanged() {
        let mut b = MeshBuilder::new();
        b.add_vertices(&[Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::X, Vec3::ONE, Vec3::Y]);
        b.add_uv_set((0..6).map(|i| Vec2::splat(i as f32 / 8.0)).collect());
        b.set_normals(vec![Vec3::Z; 6]);
        b.add_triangle([0, 1, 2]);
        b.add_triangle([3, 4, 5]);
        let mesh = b.build().unwrap();
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("seam.obj");
        write_obj(&out, &mesh, &[]).unwrap();
        let back = crate::read(&out).unwrap().mesh;
        assert_eq!(back.wedge_count(), 6);
        assert_eq!(back.corners(), mesh.corners());
        assert_eq!(back.attributes(), mesh.attributes());
    }
}
