//! Wavefront OBJ (+ MTL): a hand-written reader, and an OBJ writer.
//!
//! Hand-written rather than through tobj (the obvious crate for OBJ), for speed and for errors
//! with their line: tobj allocates per line and per face, hashes every (v, vt, vn) tuple even
//! when faces name positions only, and reports errors without a line. This reader makes one
//! pass over the text, parses numbers with `str::parse` (the standard library's exact
//! Eisel–Lemire parser), and builds wedges without any map when faces name positions only;
//! BENCHMARKS.md "Reading" has the numbers (2.5× fewer instructions than tobj). tobj still
//! parses `.mtl` libraries ([`tobj::load_mtl`]).
//!
//! What it reads:
//! * `v x y z` with an optional `w` (divides) or `r g b` (a vertex colour), `vt u [v]`,
//!   `vn x y z`;
//! * `f` with `v`, `v/vt`, `v//vn` or `v/vt/vn` corners, indices from 1 or negative (relative
//!   to the elements defined so far); polygons are triangulated as fans, faces of one or two
//!   corners (and `p`, `l` statements) are skipped;
//! * `g` and `o` (groups, [`ObjGroup`]), `usemtl` (a bare `usemtl` or an unknown name means no
//!   material), `mtllib` (looked up beside the file; a missing or broken library is not an
//!   error: its triangles keep their material indices, unnamed);
//! * `\` line continuations; every error names its line.
//!
//! Wedges: when no face corner names a `vt` or `vn`, the wedges are the file's `v` in file
//! order, so unreferenced vertices stay where they are. Otherwise each distinct (v, vt, vn) of
//! the faces is one wedge, in order of first use, and positions no face uses follow as wedges
//! of their own with neutral attributes (zero normal and UV).

use std::borrow::Cow;
use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

use curvlod_mesh::{Mesh, MeshBuilder, Vec2, Vec3, Vec4};

use crate::error::{Error, ErrorKind, Location};
use crate::model::{Format, Material, Model, ObjGroup};
use crate::text::known_signature;
use curvlod_scene::NO_MATERIAL;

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

/// A `vt` or `vn` slot that a face corner leaves empty.
const MISSING: u32 = u32::MAX;

/// One face corner: its position, texture coordinate and normal indices (0-based, resolved).
#[derive(Clone, Copy, PartialEq, Eq)]
struct Corner {
    v: u32,
    vt: u32,
    vn: u32,
}

/// A run of triangles with one group name and one material.
struct Run {
    name: String,
    first: usize,
    material: Option<usize>,
}

/// Everything a pass over the statements gathers.
#[derive(Default)]
struct Parsed {
    positions: Vec<Vec3>,
    /// Vertex colours, one per position once the first `v` with a colour is seen.
    colours: Vec<Vec4>,
    uvs: Vec<Vec2>,
    normals: Vec<Vec3>,
    /// Triangles over positions.
    triangles: Vec<[u32; 3]>,
    /// Per triangle, the `vt` of each corner, from the first corner that names one on.
    triangle_uvs: Option<Vec<[u32; 3]>>,
    /// Per triangle, the `vn` of each corner, from the first corner that names one on.
    triangle_normals: Option<Vec<[u32; 3]>>,
    runs: Vec<Run>,
    materials: Vec<Material>,
    material_names: HashMap<String, usize>,
}

/// A statement's parse error, with what to say about it.
type Statement<T> = Result<T, ErrorKind>;

fn malformed<T>(message: String) -> Statement<T> {
    Err(ErrorKind::Malformed(message))
}

/// Parses `count` numbers of a `what` statement (tobj's words for them: "position", ...).
fn numbers<'a>(
    words: &mut impl Iterator<Item = &'a str>,
    out: &mut [f32],
    what: &str,
    statement: &str,
) -> Statement<()> {
    for o in out {
        match words.next().map(str::parse::<f32>) {
            Some(Ok(x)) => *o = x,
            _ => return malformed(format!("{what} parse error: {statement:?}")),
        }
    }
    Ok(())
}

/// An OBJ index: an optional sign and decimal digits, as `i64::from_str` takes them.
fn index(bytes: &[u8]) -> Option<i64> {
    let (negative, digits) = match bytes.first()? {
        b'-' => (true, &bytes[1..]),
        b'+' => (false, &bytes[1..]),
        _ => (false, bytes),
    };
    if digits.is_empty() {
        return None;
    }
    let mut n: i64 = 0;
    for &d in digits {
        if !d.is_ascii_digit() {
            return None;
        }
        // Negative numbers accumulate downwards, so that `i64::MIN` fits.
        let d = i64::from(d - b'0');
        n = n.checked_mul(10)?;
        n = if negative {
            n.checked_sub(d)
        } else {
            n.checked_add(d)
        }?;
    }
    Some(n)
}

/// Resolves a face index against the `count` elements defined so far (1-based, or negative
/// from the end), as OBJ requires.
fn resolve(i: i64, count: usize, slot: usize) -> Statement<u32> {
    let resolved = if i < 0 { count as i64 + i } else { i - 1 };
    if i == 0 || resolved < 0 || resolved >= count as i64 {
        return Err(if slot == 0 {
            ErrorKind::IndexOutOfRange { index: i, count }
        } else {
            let what = ["vertex", "texture coordinate", "normal"][slot];
            ErrorKind::Malformed(format!(
                "{what} index {i} is out of range: there are {count}"
            ))
        });
    }
    Ok(resolved as u32)
}

impl Parsed {
    fn vertex<'a>(
        &mut self,
        mut words: impl Iterator<Item = &'a str>,
        statement: &str,
    ) -> Statement<()> {
        let mut p = [0.0f32; 3];
        numbers(&mut words, &mut p, "position", statement)?;
        let extra: [Option<&str>; 4] = std::array::from_fn(|_| words.next());
        let mut colour = None;
        match extra {
            [None, ..] => {}
            [Some(w), None, ..] => {
                let Ok(w) = w.parse::<f32>() else {
                    return malformed(format!("position parse error: {statement:?}"));
                };
                if w == 0.0 {
                    return malformed(format!("scaling (w) by zero: {statement:?}"));
                }
                p = p.map(|c| c / w);
            }
            [Some(_), Some(_), Some(_), None] => {
                let mut c = [0.0f32; 3];
                numbers(
                    &mut extra[..3].iter().flatten().copied(),
                    &mut c,
                    "color",
                    statement,
                )?;
                colour = Some(Vec4::new(c[0], c[1], c[2], 1.0));
            }
            _ => {
                return malformed(format!(
                    "color parse error (too many or too few components): {statement:?}"
                ))
            }
        }
        if !p.iter().all(|c| c.is_finite()) {
            return Err(ErrorKind::NonFinite {
                vertex: self.positions.len(),
                value: p,
            });
        }
        if let Some(c) = colour {
            self.colours.resize(self.positions.len(), Vec4::ONE);
            self.colours.push(c);
        } else if !self.colours.is_empty() {
            self.colours.push(Vec4::ONE);
        }
        self.positions.push(Vec3::from_array(p));
        Ok(())
    }

    /// Reads one face's corners into `corners` and adds its fan of triangles.
    fn face<'a>(
        &mut self,
        words: impl Iterator<Item = &'a str>,
        corners: &mut Vec<Corner>,
    ) -> Statement<()> {
        corners.clear();
        let counts = [self.positions.len(), self.uvs.len(), self.normals.len()];
        let (mut any_uv, mut any_normal) = (false, false);
        for word in words {
            let mut c = [MISSING; 3];
            // Splitting bytes: `str::split` runs a substring searcher per corner, which took a
            // sixth of the whole read.
            for (slot, field) in word.as_bytes().split(|&b| b == b'/').enumerate() {
                if slot > 2 {
                    return malformed(format!("face corner {word:?} has more than three indices"));
                }
                if field.is_empty() && slot > 0 {
                    continue;
                }
                let Some(i) = index(field) else {
                    return malformed(format!("face corner {word:?} is not an index"));
                };
                c[slot] = resolve(i, counts[slot], slot)?;
            }
            any_uv |= c[1] != MISSING;
            any_normal |= c[2] != MISSING;
            corners.push(Corner {
                v: c[0],
                vt: c[1],
                vn: c[2],
            });
        }
        if corners.len() < 3 {
            return Ok(());
        }
        let earlier = || Some(vec![[MISSING; 3]; self.triangles.len()]);
        if any_uv && self.triangle_uvs.is_none() {
            self.triangle_uvs = earlier();
        }
        if any_normal && self.triangle_normals.is_none() {
            self.triangle_normals = earlier();
        }
        let first = corners[0];
        for pair in corners[1..].windows(2) {
            let t = [first, pair[0], pair[1]];
            self.triangles.push(t.map(|c| c.v));
            if let Some(uvs) = &mut self.triangle_uvs {
                uvs.push(t.map(|c| c.vt));
            }
            if let Some(normals) = &mut self.triangle_normals {
                normals.push(t.map(|c| c.vn));
            }
        }
        Ok(())
    }

    /// Starts a new run when the current one has triangles (an empty one is renamed or
    /// re-materialed in place), as tobj splits its models.
    fn start_run(&mut self, name: Option<String>, material: Option<usize>) {
        let current = self
            .runs
            .last_mut()
            .filter(|r| r.first == self.triangles.len());
        match current {
            Some(run) => {
                if let Some(name) = name {
                    run.name = name;
                }
                run.material = material;
            }
            None => {
                let name = name.unwrap_or_else(|| {
                    self.runs.last().map(|r| r.name.clone()).unwrap_or_default()
                });
                self.runs.push(Run {
                    name,
                    first: self.triangles.len(),
                    material,
                });
            }
        }
    }

    fn current_material(&self) -> Option<usize> {
        self.runs.last().and_then(|r| r.material)
    }

    fn material_library(&mut self, dir: &Path, file: &str) {
        // A library that cannot be read leaves its names undefined: their triangles get no
        // material, as tobj does.
        // Only a regular file is read (an `mtllib /dev/zero` would never end).
        let Ok(bytes) = crate::gltf_decode::read_named_file(&dir.join(file)) else {
            return;
        };
        if let Ok((materials, names)) = tobj::load_mtl_buf(&mut &bytes[..]) {
            let offset = self.materials.len();
            self.materials
                .extend(materials.into_iter().map(convert_material));
            self.material_names
                .extend(names.into_iter().map(|(name, i)| (name, i + offset)));
        }
    }
}

/// The text after a statement's keyword, trimmed (names may hold spaces).
fn rest<'a>(statement: &'a str, keyword: &str) -> &'a str {
    statement.trim_start()[keyword.len()..].trim()
}

fn parse(path: &Path, text: &str) -> Result<Parsed, Error> {
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut parsed = Parsed {
        runs: vec![Run {
            name: String::new(),
            first: 0,
            material: None,
        }],
        ..Parsed::default()
    };
    let mut corners = Vec::new();
    for (n, line) in text.split('\n').enumerate() {
        let statement = line.strip_suffix('\r').unwrap_or(line);
        let mut words = statement.split_ascii_whitespace();
        let result = match words.next() {
            Some("v") => parsed.vertex(words, statement),
            Some("vt") => {
                let mut uv = [0.0f32; 2];
                numbers(&mut words, &mut uv[..1], "texcoord", statement)
                    .and_then(|()| {
                        // `v` is optional and 0 by default.
                        match words.next().map(str::parse::<f32>) {
                            None => Ok(()),
                            Some(Ok(v)) => {
                                uv[1] = v;
                                Ok(())
                            }
                            Some(Err(_)) => {
                                malformed(format!("texcoord parse error: {statement:?}"))
                            }
                        }
                    })
                    .map(|()| parsed.uvs.push(Vec2::from_array(uv)))
            }
            Some("vn") => {
                let mut normal = [0.0f32; 3];
                numbers(&mut words, &mut normal, "normal", statement)
                    .map(|()| parsed.normals.push(Vec3::from_array(normal)))
            }
            Some("f") => parsed.face(words, &mut corners),
            Some(keyword @ ("g" | "o")) => {
                let material = parsed.current_material();
                parsed.start_run(Some(rest(statement, keyword).to_string()), material);
                Ok(())
            }
            Some("usemtl") => {
                let material = parsed
                    .material_names
                    .get(rest(statement, "usemtl"))
                    .copied();
                if material != parsed.current_material() {
                    parsed.start_run(None, material);
                }
                Ok(())
            }
            Some("mtllib") => {
                parsed.material_library(dir, rest(statement, "mtllib"));
                Ok(())
            }
            _ => Ok(()),
        };
        result.map_err(|kind| Error::new(path, Some(Location::Line(n + 1)), kind))?;
    }
    Ok(parsed)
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

/// The text of an OBJ file. Exporters write names (`usemtl`, `g`, `o`, `mtllib`) in their
/// own 8-bit code page (a Danish "æ" as the Latin-1 byte 0xE6): bytes that are not UTF-8 are
/// read as Latin-1 characters, as assimp and MeshLab do, since keywords and numbers are ASCII
/// either way. A NUL byte, which no text holds, makes it binary data instead.
fn decode_text(bytes: &[u8]) -> Result<std::borrow::Cow<'_, str>, String> {
    if let Some(at) = bytes.iter().position(|&b| b == 0) {
        return Err(format!("binary data, not text (a NUL byte at {at})"));
    }
    if let Ok(text) = std::str::from_utf8(bytes) {
        return Ok(text.into());
    }
    let mut text = String::with_capacity(bytes.len() + bytes.len() / 8);
    for chunk in bytes.utf8_chunks() {
        text.push_str(chunk.valid());
        text.extend(chunk.invalid().iter().map(|&b| char::from(b)));
    }
    Ok(text.into())
}

/// What a file that gave no face looks like, when it is not Wavefront OBJ at all: `None` when
/// it has Wavefront statements (`v`, `f`, ...), so that "no triangles" is the right answer.
fn not_wavefront(text: &str) -> Option<String> {
    let mut lines = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'));
    let first = lines.next()?;
    let keyword = first.split_ascii_whitespace().next().unwrap_or("");
    const WAVEFRONT: &[&str] = &[
        "v", "vt", "vn", "vp", "f", "l", "p", "g", "o", "s", "usemtl", "mtllib", "cstype", "deg",
        "curv", "surf", "fo", "usemap", "maplib", "lod", "bevel", "c_interp", "d_interp",
    ];
    if WAVEFRONT.contains(&keyword) {
        return None;
    }
    let numeric = |l: &str| {
        let mut words = l.split_ascii_whitespace().peekable();
        words.peek().is_some() && words.all(|w| w.parse::<f64>().is_ok())
    };
    let second = lines.next().unwrap_or("");
    let head: String = first.chars().take(40).collect();
    Some(if keyword == "P" && numeric(second) {
        format!(
            "an MNI/BIC surface file (a first line {head:?}, then bare coordinate rows), not Wavefront OBJ; convert it to a mesh format first"
        )
    } else if numeric(first) {
        format!("rows of bare numbers ({head:?}), not Wavefront OBJ statements")
    } else {
        format!("text without Wavefront OBJ statements (it starts with {head:?})")
    })
}

/// Reads an OBJ file's bytes; `.mtl` libraries are looked up beside the file.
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
    let text = decode_text(bytes).map_err(not_obj)?;
    // A byte-order mark is not part of the first statement.
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut parsed = parse(path, &join_continuations(text))?;
    if parsed.triangles.is_empty() {
        if let Some(found) = not_wavefront(text) {
            return Err(not_obj(found));
        }
    }
    let any_material =
        !parsed.materials.is_empty() || parsed.runs.iter().any(|r| r.material.is_some());
    let triangle_count = parsed.triangles.len();
    let groups: Vec<ObjGroup> = parsed
        .runs
        .iter()
        .enumerate()
        .map(|(i, run)| ObjGroup {
            name: run.name.clone(),
            triangles: run.first..parsed.runs.get(i + 1).map_or(triangle_count, |r| r.first),
        })
        .collect();
    let materials: Vec<u32> = if any_material {
        let mut per_triangle = Vec::with_capacity(triangle_count);
        for (run, group) in parsed.runs.iter().zip(&groups) {
            let m = run.material.map_or(NO_MATERIAL, |i| i as u32);
            per_triangle.resize(per_triangle.len() + group.triangles.len(), m);
        }
        per_triangle
    } else {
        Vec::new()
    };
    let library = std::mem::take(&mut parsed.materials);
    let (mut b, triangles) = if parsed.triangle_uvs.is_none() && parsed.triangle_normals.is_none() {
        builder_over_positions(parsed)
    } else {
        builder_over_wedges(&parsed)
    };
    if materials.is_empty() {
        b.add_triangles(triangles);
    } else {
        for (t, m) in triangles.into_iter().zip(materials) {
            b.add_triangle_with_material(t, m);
        }
    }
    let mesh = b
        .build()
        .map_err(|e| Error::new(path, None, ErrorKind::Mesh(e)))?;
    Ok(Model {
        format: Format::Obj,
        mesh,
        materials: library,
        groups,
        scene: None,
        warnings: Vec::new(),
    })
}

/// Without `vt` or `vn` in any face, the wedges are the file's vertices: no map at all.
fn builder_over_positions(parsed: Parsed) -> (MeshBuilder, Vec<[u32; 3]>) {
    let mut b = MeshBuilder::new();
    b.add_vertices(&parsed.positions);
    if !parsed.colours.is_empty() {
        b.set_colors(parsed.colours);
    }
    (b, parsed.triangles)
}

/// One wedge per distinct (v, vt, vn) of the faces, in order of first use, then the positions
/// no face uses. Returns the builder and the triangles over its wedges.
fn builder_over_wedges(parsed: &Parsed) -> (MeshBuilder, Vec<[u32; 3]>) {
    // The wedges at each position form a chain (`first` and `next`). A position has few
    // wedges, one per side of a seam, so walking its chain is cheaper than hashing every
    // corner.
    let mut first = vec![MISSING; parsed.positions.len()];
    let mut next: Vec<u32> = Vec::new();
    let mut wedges: Vec<Corner> = Vec::new();
    let mut wedge_of = |c: Corner| {
        let mut w = first[c.v as usize];
        while w != MISSING {
            if wedges[w as usize] == c {
                return w;
            }
            w = next[w as usize];
        }
        let w = wedges.len() as u32;
        wedges.push(c);
        next.push(first[c.v as usize]);
        first[c.v as usize] = w;
        w
    };
    let slots =
        |corners: &Option<Vec<[u32; 3]>>, t: usize| corners.as_ref().map_or([MISSING; 3], |c| c[t]);
    let triangles: Vec<[u32; 3]> = parsed
        .triangles
        .iter()
        .enumerate()
        .map(|(t, &v)| {
            let (vt, vn) = (
                slots(&parsed.triangle_uvs, t),
                slots(&parsed.triangle_normals, t),
            );
            [0, 1, 2].map(|k| {
                wedge_of(Corner {
                    v: v[k],
                    vt: vt[k],
                    vn: vn[k],
                })
            })
        })
        .collect();
    for (v, &w) in first.iter().enumerate() {
        if w == MISSING {
            wedges.push(Corner {
                v: v as u32,
                vt: MISSING,
                vn: MISSING,
            });
        }
    }
    let mut b = MeshBuilder::new();
    let positions: Vec<Vec3> = wedges
        .iter()
        .map(|w| parsed.positions[w.v as usize])
        .collect();
    b.add_vertices(&positions);
    fn attribute<T: Copy>(slot: u32, values: &[T], missing: T) -> T {
        values.get(slot as usize).copied().unwrap_or(missing)
    }
    if parsed.triangle_uvs.is_some() {
        b.add_uv_set(
            wedges
                .iter()
                .map(|w| attribute(w.vt, &parsed.uvs, Vec2::ZERO))
                .collect(),
        );
    }
    if parsed.triangle_normals.is_some() {
        b.set_normals(
            wedges
                .iter()
                .map(|w| attribute(w.vn, &parsed.normals, Vec3::ZERO))
                .collect(),
        );
    }
    if !parsed.colours.is_empty() {
        b.set_colors(
            wedges
                .iter()
                .map(|w| parsed.colours[w.v as usize])
                .collect(),
        );
    }
    (b, triangles)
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
    fn without_vt_or_vn_the_wedges_are_the_file_vertices_in_order() {
        let m = read_text("v 0 0 0\nv 9 9 9\nv 1 0 0\nv 0 1 0\nf 4 3 1\n").unwrap();
        assert_eq!(m.mesh.positions()[1], Vec3::splat(9.0));
        assert_eq!(m.mesh.triangles(), &[[3, 2, 0]]);
        assert!(m.mesh.wedges_are_positions());
    }

    #[test]
    fn corners_without_vt_get_a_zero_uv_beside_corners_with_one() {
        let m = read_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5\nf 1/1 2/1 3/1\nf 1 3 2\n").unwrap();
        let uvs = &m.mesh.attributes().uvs[0];
        let corners = m.mesh.corners();
        assert_eq!(uvs[corners[0][1] as usize], Vec2::new(0.5, 0.0));
        assert_eq!(uvs[corners[1][1] as usize], Vec2::ZERO);
        assert_eq!(m.mesh.wedge_count(), 6);
    }

    #[test]
    fn vertex_colours_and_w_are_read() {
        let m = read_text("v 0 0 0 1 0 0\nv 2 0 0 2\nv 0 1 0 0 0 1\nf 1 2 3\n").unwrap();
        assert_eq!(m.mesh.positions()[1], Vec3::X);
        let colours = m.mesh.attributes().colors.as_ref().unwrap();
        assert_eq!(
            colours,
            &[Vec4::new(1.0, 0.0, 0.0, 1.0), Vec4::ONE, Vec4::Z + Vec4::W]
        );
    }

    #[test]
    fn an_unused_non_finite_vertex_is_reported_with_its_line() {
        let e = read_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1e39\nf 1 2 3\n").unwrap_err();
        assert!(
            matches!(e.kind, ErrorKind::NonFinite { vertex: 3, .. }),
            "{e}"
        );
        assert_eq!(e.location, Some(Location::Line(4)));
    }

    #[test]
    fn groups_before_any_name_are_unnamed_and_a_material_change_splits_a_group() {
        let m = read_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\no  part one \nf 1 2 3\n").unwrap();
        let names: Vec<&str> = m.groups.iter().map(|g| g.name.as_str()).collect();
        assert_eq!(names, ["", "part one"]);
        assert_eq!(m.groups[1].triangles, 1..2);
    }

    #[test]
    fn face_indices_parse_as_i64_from_str_does() {
        for field in [
            "1",
            "+7",
            "-3",
            "0",
            "-0",
            "",
            "-",
            "+",
            "1x",
            "x",
            " 1",
            "9223372036854775807",
            "9223372036854775808",
            "-9223372036854775808",
            "00012",
            "1.0",
        ] {
            assert_eq!(
                index(field.as_bytes()),
                field.parse::<i64>().ok(),
                "{field:?}"
            );
        }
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
