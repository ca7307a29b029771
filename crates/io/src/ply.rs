//! Stanford PLY: ascii, binary little and big endian; `face` lists of any integer types,
//! `tristrips` (as in the Stanford igea scan), extra per-vertex properties kept as scalars;
//! and a binary little-endian writer.
//!
//! Hand-written rather than ply-rs-bw: ply-rs-bw builds a map of named properties for every
//! vertex and face row, and has no `tristrips` support. A binary vertex element of fixed
//! stride is read column by column, and triangle rows of a face element go straight into the
//! triangle list ([`TriangleRows`]); the general row path remains for polygons, strips and
//! lists in vertex rows. BENCHMARKS.md "Reading" has what these two paths gained.

use std::io::Write;
use std::path::Path;

use curvlod_mesh::{Mesh, MeshBuilder, Vec2, Vec3, Vec4};

use crate::error::{Error, ErrorKind, Location};
use crate::model::{Format, Model, PlyEncoding};
use crate::text::{describe_content, number, Tokens};

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// The full-scale value of an unsigned colour channel of this type, for normalizing.
    fn colour_scale(self) -> f32 {
        match self {
            Scalar::U8 | Scalar::I8 => 255.0,
            Scalar::U16 | Scalar::I16 => 65535.0,
            _ => 1.0,
        }
    }

    /// Reads one value at `at`; the caller has checked that the bytes are there.
    #[inline(always)]
    fn get(self, b: &[u8], at: usize, big: bool) -> f64 {
        macro_rules! rd {
            ($t:ty, $n:literal) => {{
                let a: [u8; $n] = b[at..at + $n].try_into().unwrap_or([0; $n]);
                (if big {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                }) as f64
            }};
        }
        match self {
            Scalar::I8 => b[at] as i8 as f64,
            Scalar::U8 => b[at] as f64,
            Scalar::I16 => rd!(i16, 2),
            Scalar::U16 => rd!(u16, 2),
            Scalar::I32 => rd!(i32, 4),
            Scalar::U32 => rd!(u32, 4),
            Scalar::F32 => rd!(f32, 4),
            Scalar::F64 => rd!(f64, 8),
        }
    }

    /// Reads one integer at `at` (for list counts and indices).
    #[inline(always)]
    fn get_int(self, b: &[u8], at: usize, big: bool) -> i64 {
        macro_rules! rd {
            ($t:ty, $n:literal) => {{
                let a: [u8; $n] = b[at..at + $n].try_into().unwrap_or([0; $n]);
                (if big {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                }) as i64
            }};
        }
        match self {
            Scalar::I8 => b[at] as i8 as i64,
            Scalar::U8 => b[at] as i64,
            Scalar::I16 => rd!(i16, 2),
            Scalar::U16 => rd!(u16, 2),
            Scalar::I32 => rd!(i32, 4),
            Scalar::U32 => rd!(u32, 4),
            Scalar::F32 => rd!(f32, 4),
            Scalar::F64 => rd!(f64, 8),
        }
    }
}

#[derive(Clone, Debug)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

impl Element {
    /// The row size when every property is a scalar.
    fn fixed_stride(&self) -> Option<usize> {
        self.properties
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => Some(s.size()),
                Kind::List { .. } => None,
            })
            .sum()
    }
}

struct Header {
    encoding: PlyEncoding,
    elements: Vec<Element>,
    /// Byte offset of the body.
    body: usize,
    /// Line number of the first body line (for ascii files).
    body_line: usize,
    /// What was tolerated in the header.
    warnings: Vec<String>,
}

/// The keywords of a PLY header line.
const HEADER_KEYWORDS: &[&str] = &[
    "ply",
    "format",
    "comment",
    "obj_info",
    "element",
    "property",
    "end_header",
];

fn parse_header(path: &Path, bytes: &[u8]) -> Result<Header, Error> {
    let err = |line: usize, msg: String| {
        Error::new(path, Some(Location::Line(line)), ErrorKind::Malformed(msg))
    };
    if !(bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n")) {
        return Err(Error::new(
            path,
            None,
            ErrorKind::NotAMesh {
                format: "PLY",
                found: describe_content(bytes),
            },
        ));
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut warnings = Vec::new();
    let mut at = 0;
    let mut line_no = 0;
    loop {
        let Some(len) = bytes[at..].iter().position(|&b| b == b'\n') else {
            return Err(err(line_no + 1, "the header has no end_header line".into()));
        };
        line_no += 1;
        let raw = &bytes[at..at + len];
        at += len + 1;
        let Ok(line) = std::str::from_utf8(raw) else {
            return Err(err(line_no, "the header is not text".into()));
        };
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["ply"] if line_no == 1 => {}
            ["format", f, _version] => {
                encoding = Some(match *f {
                    "ascii" => PlyEncoding::Ascii,
                    "binary_little_endian" => PlyEncoding::BinaryLittleEndian,
                    "binary_big_endian" => PlyEncoding::BinaryBigEndian,
                    other => return Err(err(line_no, format!("unknown PLY format {other:?}"))),
                })
            }
            ["comment", ..] | ["obj_info", ..] | [] => {}
            ["element", name, count] => {
                let count = count
                    .parse::<usize>()
                    .map_err(|_| err(line_no, format!("element {name}: bad count {count:?}")))?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            ["property", "list", count, item, name] => {
                let (Some(c), Some(i)) = (Scalar::parse(count), Scalar::parse(item)) else {
                    return Err(err(line_no, format!("unknown type in {line:?}")));
                };
                if !c.is_integer() {
                    return Err(err(
                        line_no,
                        format!("list count type {count} is not an integer"),
                    ));
                }
                let Some(e) = elements.last_mut() else {
                    return Err(err(line_no, "property before any element".into()));
                };
                e.properties.push(Property {
                    name: name.to_string(),
                    kind: Kind::List { count: c, item: i },
                });
            }
            ["property", ty, name] => {
                let Some(s) = Scalar::parse(ty) else {
                    return Err(err(line_no, format!("unknown property type {ty:?}")));
                };
                let Some(e) = elements.last_mut() else {
                    return Err(err(line_no, "property before any element".into()));
                };
                e.properties.push(Property {
                    name: name.to_string(),
                    kind: Kind::Scalar(s),
                });
            }
            ["end_header"] => break,
            [first, ..] if !HEADER_KEYWORDS.contains(first) => {
                // Old exporters wrote free text in the header (Blender 2.47: "Created by
                // Blender3D 247 - www.blender.org, source file: ..."): a comment without the
                // keyword, taken as one, as assimp does.
                warnings.push(format!(
                    "line {line_no}: header line {line:?} is not a PLY keyword; read as a comment"
                ));
            }
            _ => return Err(err(line_no, format!("cannot parse header line {line:?}"))),
        }
    }
    let Some(encoding) = encoding else {
        return Err(err(2, "the header has no format line".into()));
    };
    Ok(Header {
        encoding,
        elements,
        body: at,
        body_line: line_no + 1,
        warnings,
    })
}

/// What a vertex property feeds.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Slot {
    Position(usize),
    Normal(usize),
    Colour(usize, f32),
    Uv(usize),
    Scalar(usize),
    Skip,
}

/// The vertex data gathered from the file, one entry per file vertex.
#[derive(Default)]
struct Vertices {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    colours: Vec<Vec4>,
    uvs: Vec<Vec2>,
    scalars: Vec<(String, Vec<f32>)>,
}

struct Layout {
    slots: Vec<Slot>,
    has_normals: bool,
    has_colours: bool,
    has_uvs: bool,
}

fn vertex_layout(e: &Element, vertices: &mut Vertices) -> Layout {
    let name_of = |names: &[&str]| {
        e.properties
            .iter()
            .position(|p| names.contains(&p.name.as_str()) && matches!(p.kind, Kind::Scalar(_)))
    };
    let normal = [name_of(&["nx"]), name_of(&["ny"]), name_of(&["nz"])];
    let has_normals = normal.iter().all(Option::is_some);
    let uv_pairs: [(&[&str], &[&str]); 4] = [
        (&["s"], &["t"]),
        (&["u"], &["v"]),
        (&["texture_u"], &["texture_v"]),
        (&["texture_s"], &["texture_t"]),
    ];
    let uv = uv_pairs
        .iter()
        .map(|(a, b)| (name_of(a), name_of(b)))
        .find(|(a, b)| a.is_some() && b.is_some());
    let colour = [
        name_of(&["red", "r"]),
        name_of(&["green", "g"]),
        name_of(&["blue", "b"]),
    ];
    let has_colours = colour.iter().all(Option::is_some);
    let alpha = name_of(&["alpha", "a"]);
    let mut slots = Vec::with_capacity(e.properties.len());
    for (i, p) in e.properties.iter().enumerate() {
        let Kind::Scalar(ty) = p.kind else {
            slots.push(Slot::Skip);
            continue;
        };
        let slot = match p.name.as_str() {
            "x" => Slot::Position(0),
            "y" => Slot::Position(1),
            "z" => Slot::Position(2),
            _ if has_normals && normal.contains(&Some(i)) => {
                Slot::Normal(normal.iter().position(|&n| n == Some(i)).unwrap_or(0))
            }
            _ if has_colours && colour.contains(&Some(i)) => Slot::Colour(
                colour.iter().position(|&n| n == Some(i)).unwrap_or(0),
                ty.colour_scale(),
            ),
            _ if has_colours && alpha == Some(i) => Slot::Colour(3, ty.colour_scale()),
            _ if uv.is_some_and(|(a, _)| a == Some(i)) => Slot::Uv(0),
            _ if uv.is_some_and(|(_, b)| b == Some(i)) => Slot::Uv(1),
            _ => {
                vertices.scalars.push((p.name.clone(), Vec::new()));
                Slot::Scalar(vertices.scalars.len() - 1)
            }
        };
        slots.push(slot);
    }
    Layout {
        slots,
        has_normals,
        has_colours,
        has_uvs: uv.is_some(),
    }
}

/// One vertex row being assembled.
struct Row {
    p: [f32; 3],
    n: [f32; 3],
    c: [f32; 4],
    uv: [f32; 2],
}

impl Row {
    fn new() -> Row {
        Row {
            p: [0.0; 3],
            n: [0.0; 3],
            c: [0.0, 0.0, 0.0, 1.0],
            uv: [0.0; 2],
        }
    }

    #[inline(always)]
    fn set(&mut self, slot: Slot, v: f64, vertices: &mut Vertices) {
        match slot {
            Slot::Position(k) => self.p[k] = v as f32,
            Slot::Normal(k) => self.n[k] = v as f32,
            Slot::Colour(k, scale) => self.c[k] = v as f32 / scale,
            Slot::Uv(k) => self.uv[k] = v as f32,
            Slot::Scalar(k) => vertices.scalars[k].1.push(v as f32),
            Slot::Skip => {}
        }
    }

    fn finish(&self, layout: &Layout, vertices: &mut Vertices) {
        vertices.positions.push(Vec3::from_array(self.p));
        if layout.has_normals {
            vertices.normals.push(Vec3::from_array(self.n));
        }
        if layout.has_colours {
            vertices.colours.push(Vec4::from_array(self.c));
        }
        if layout.has_uvs {
            vertices.uvs.push(Vec2::from_array(self.uv));
        }
    }
}

/// How a list element turns into triangles.
#[derive(Clone, Copy, PartialEq)]
enum Faces {
    /// Polygons, fan-triangulated.
    Polygons,
    /// Triangle strips with `-1` restarts and alternating winding.
    Strips,
}

/// Triangles gathered from face or strip elements.
struct Triangles {
    list: Vec<[u32; 3]>,
}

impl Triangles {
    /// Adds one face or strip row whose indices have been checked.
    #[inline(always)]
    fn add(&mut self, mode: Faces, indices: &[i64]) {
        match mode {
            Faces::Polygons => {
                for k in 2..indices.len() {
                    self.list
                        .push([indices[0] as u32, indices[k - 1] as u32, indices[k] as u32]);
                }
            }
            Faces::Strips => {
                for strip in indices.split(|&i| i < 0) {
                    for k in 2..strip.len() {
                        let (a, b, c) = (strip[k - 2], strip[k - 1], strip[k]);
                        // Strips repeat a vertex to turn a corner or join strips: those
                        // triangles are padding, not surface.
                        if a == b || b == c || a == c {
                            continue;
                        }
                        let t = if k % 2 == 0 { [a, b, c] } else { [b, a, c] };
                        self.list.push(t.map(|i| i as u32));
                    }
                }
            }
        }
    }
}

fn faces_mode(e: &Element) -> Option<(Faces, usize)> {
    let mode = match e.name.as_str() {
        "face" => Faces::Polygons,
        "tristrips" => Faces::Strips,
        _ => return None,
    };
    let lists: Vec<usize> = e
        .properties
        .iter()
        .enumerate()
        .filter(|(_, p)| matches!(p.kind, Kind::List { .. }))
        .map(|(i, _)| i)
        .collect();
    let named = lists.iter().copied().find(|&i| {
        matches!(
            e.properties[i].name.as_str(),
            "vertex_indices" | "vertex_index"
        )
    });
    named.or(lists.first().copied()).map(|i| (mode, i))
}

/// Checks the indices of one face row against the vertex count.
fn check_indices(
    path: &Path,
    indices: &[i64],
    mode: Faces,
    vertex_count: usize,
    location: impl Fn() -> Location,
) -> Result<(), Error> {
    for &i in indices {
        if (i < 0 && !(mode == Faces::Strips && i == -1)) || i >= vertex_count as i64 {
            return Err(Error::new(
                path,
                Some(location()),
                ErrorKind::IndexOutOfRange {
                    index: i,
                    count: vertex_count,
                },
            ));
        }
    }
    Ok(())
}

fn non_finite(path: &Path, vertex: usize, p: [f32; 3], location: Location) -> Error {
    Error::new(
        path,
        Some(location),
        ErrorKind::NonFinite { vertex, value: p },
    )
}

/// Reads a PLY file's bytes.
pub(crate) fn read(path: &Path, bytes: &[u8]) -> Result<Model, Error> {
    let header = parse_header(path, bytes)?;
    let mut vertices = Vertices::default();
    let mut triangles = Triangles { list: Vec::new() };
    let mut saw_vertex = false;
    match header.encoding {
        PlyEncoding::Ascii => read_ascii(path, bytes, &header, &mut vertices, &mut triangles)?,
        PlyEncoding::BinaryLittleEndian | PlyEncoding::BinaryBigEndian => read_binary(
            path,
            bytes,
            &header,
            header.encoding == PlyEncoding::BinaryBigEndian,
            &mut vertices,
            &mut triangles,
        )?,
    }
    for e in &header.elements {
        saw_vertex |= e.name == "vertex";
    }
    if !saw_vertex {
        return Err(Error::new(
            path,
            None,
            ErrorKind::Malformed("the header declares no vertex element".into()),
        ));
    }
    let mut b = MeshBuilder::new();
    b.add_vertices(&vertices.positions);
    if !vertices.normals.is_empty() {
        b.set_normals(vertices.normals);
    }
    if !vertices.colours.is_empty() {
        b.set_colors(vertices.colours);
    }
    if !vertices.uvs.is_empty() {
        b.add_uv_set(vertices.uvs);
    }
    for (name, values) in vertices.scalars {
        b.add_scalar(&name, values);
    }
    b.add_triangles(triangles.list);
    let mesh = b
        .build()
        .map_err(|e| Error::new(path, None, ErrorKind::Mesh(e)))?;
    let mut model = Model::from_mesh(Format::Ply(header.encoding), mesh);
    model.warnings = header.warnings;
    Ok(model)
}

/// The next token of an ascii body, or an error naming the row that the file ends in.
fn next_token<'a>(
    path: &Path,
    tokens: &mut Tokens<'a>,
    e: &Element,
    row: usize,
    prop: &str,
) -> Result<(&'a str, usize), Error> {
    let line = tokens.line();
    tokens.next_token().ok_or_else(|| {
        Error::new(
            path,
            Some(Location::Line(line)),
            ErrorKind::Malformed(format!(
                "the file ends in {} {row} (property {prop}); the header announces {}",
                e.name, e.count
            )),
        )
    })
}

fn read_ascii<'a>(
    path: &Path,
    bytes: &'a [u8],
    header: &Header,
    vertices: &mut Vertices,
    triangles: &mut Triangles,
) -> Result<(), Error> {
    let mut tokens = Tokens::new(bytes, header.body, header.body_line);
    let mut vertex_count = 0;
    let mut indices: Vec<i64> = Vec::new();
    for e in &header.elements {
        let what = |line: usize, msg: String| {
            Error::new(path, Some(Location::Line(line)), ErrorKind::Malformed(msg))
        };
        let next = |tokens: &mut Tokens<'a>, row: usize, prop: &str| {
            next_token(path, tokens, e, row, prop)
        };
        if e.name == "vertex" {
            let layout = vertex_layout(e, vertices);
            vertices.positions.reserve(e.count.min(bytes.len() / 2));
            for row in 0..e.count {
                let mut r = Row::new();
                let line = tokens.line();
                for (p, &slot) in e.properties.iter().zip(&layout.slots) {
                    match p.kind {
                        Kind::Scalar(_) => {
                            let (t, l) = next(&mut tokens, row, &p.name)?;
                            let v: f64 = number(t, &p.name).map_err(|m| what(l, m))?;
                            r.set(slot, v, vertices);
                        }
                        Kind::List { .. } => {
                            let (t, l) = next(&mut tokens, row, &p.name)?;
                            let n: usize = number(t, "a list count").map_err(|m| what(l, m))?;
                            for _ in 0..n {
                                next(&mut tokens, row, &p.name)?;
                            }
                        }
                    }
                }
                if !r.p.iter().all(|c| c.is_finite()) {
                    return Err(non_finite(path, row, r.p, Location::Line(line)));
                }
                r.finish(&layout, vertices);
            }
            vertex_count = e.count;
            continue;
        }
        let faces = faces_mode(e);
        for row in 0..e.count {
            let line = tokens.line();
            for (pi, p) in e.properties.iter().enumerate() {
                match p.kind {
                    Kind::Scalar(_) => {
                        next(&mut tokens, row, &p.name)?;
                    }
                    Kind::List { .. } => {
                        let (t, l) = next(&mut tokens, row, &p.name)?;
                        let n: usize = number(t, "a list count").map_err(|m| what(l, m))?;
                        let keep = faces.is_some_and(|(_, i)| i == pi);
                        indices.clear();
                        for _ in 0..n {
                            let (t, l) = next(&mut tokens, row, &p.name)?;
                            if keep {
                                indices.push(number(t, "a vertex index").map_err(|m| what(l, m))?);
                            }
                        }
                        if let (true, Some((mode, _))) = (keep, faces) {
                            check_indices(path, &indices, mode, vertex_count, || {
                                Location::Line(line)
                            })?;
                            triangles.add(mode, &indices);
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

fn read_binary(
    path: &Path,
    bytes: &[u8],
    header: &Header,
    big: bool,
    vertices: &mut Vertices,
    triangles: &mut Triangles,
) -> Result<(), Error> {
    let len = bytes.len();
    let truncated = |e: &Element, row: usize, needed: usize| {
        Error::new(
            path,
            Some(Location::Element {
                kind: e.name.clone(),
                index: row,
            }),
            ErrorKind::Truncated {
                what: format!("{} {row} of {}", e.name, e.count),
                needed: needed as u64,
                available: len as u64,
            },
        )
    };
    let mut at = header.body;
    let mut vertex_count = 0;
    let mut indices: Vec<i64> = Vec::new();
    for e in &header.elements {
        if e.name == "vertex" {
            let layout = vertex_layout(e, vertices);
            let Some(stride) = e.fixed_stride() else {
                at = read_binary_vertex_rows(path, bytes, e, &layout, big, vertices, at)?;
                vertex_count = e.count;
                continue;
            };
            let needed = e.count.checked_mul(stride).and_then(|n| n.checked_add(at));
            match needed {
                Some(n) if n <= len => {}
                _ => {
                    let row = (len - at) / stride.max(1);
                    return Err(truncated(e, row, at + (row + 1) * stride));
                }
            }
            read_vertex_columns(path, bytes, at, e, stride, &layout, big, vertices)?;
            at += e.count * stride;
            vertex_count = e.count;
            continue;
        }
        let faces = faces_mode(e);
        if faces.is_some() {
            triangles.list.reserve(e.count.min(len / 4));
        }
        let fast = faces.and_then(|(mode, list)| TriangleRows::of(e, mode, list));
        let mut row = 0;
        while row < e.count {
            if let Some(fast) = &fast {
                let (rows, next) = fast.read(
                    bytes,
                    at,
                    e.count - row,
                    big,
                    vertex_count,
                    &mut triangles.list,
                );
                row += rows;
                at = next;
                if row == e.count {
                    break;
                }
            }
            for (pi, p) in e.properties.iter().enumerate() {
                match p.kind {
                    Kind::Scalar(ty) => {
                        at += ty.size();
                        if at > len {
                            return Err(truncated(e, row, at));
                        }
                    }
                    Kind::List { count, item } => {
                        if at + count.size() > len {
                            return Err(truncated(e, row, at + count.size()));
                        }
                        let n = count.get_int(bytes, at, big);
                        at += count.size();
                        if n < 0 {
                            return Err(Error::new(
                                path,
                                Some(Location::Element {
                                    kind: e.name.clone(),
                                    index: row,
                                }),
                                ErrorKind::Malformed(format!("negative list length {n}")),
                            ));
                        }
                        let n = n as usize;
                        let end = n
                            .checked_mul(item.size())
                            .and_then(|s| s.checked_add(at))
                            .filter(|&end| end <= len)
                            .ok_or_else(|| truncated(e, row, at + n * item.size()))?;
                        if let Some((mode, _)) = faces.filter(|&(_, i)| i == pi) {
                            indices.clear();
                            indices.extend(
                                (0..n).map(|k| item.get_int(bytes, at + k * item.size(), big)),
                            );
                            check_indices(path, &indices, mode, vertex_count, || {
                                Location::Element {
                                    kind: e.name.clone(),
                                    index: row,
                                }
                            })?;
                            triangles.add(mode, &indices);
                        }
                        at = end;
                    }
                }
            }
            row += 1;
        }
    }
    Ok(())
}

/// A binary polygon element whose rows are fixed-size scalars around one index list, as in
/// nearly every file (`property list uchar int vertex_indices`, maybe with per-face flags or
/// colours): its triangle rows are read straight into the triangle list, without the general
/// per-property path, which took about 120 instructions per triangle on the turbine blade.
struct TriangleRows {
    /// Bytes of the scalar properties before the list.
    before: usize,
    /// Bytes of the scalar properties after the list.
    after: usize,
    count: Scalar,
    item: Scalar,
}

impl TriangleRows {
    fn of(e: &Element, mode: Faces, list: usize) -> Option<TriangleRows> {
        if mode != Faces::Polygons {
            return None;
        }
        let Kind::List { count, item } = e.properties[list].kind else {
            return None;
        };
        let scalar_bytes = |props: &[Property]| -> Option<usize> {
            props
                .iter()
                .map(|p| match p.kind {
                    Kind::Scalar(s) => Some(s.size()),
                    Kind::List { .. } => None,
                })
                .sum()
        };
        Some(TriangleRows {
            before: scalar_bytes(&e.properties[..list])?,
            after: scalar_bytes(&e.properties[list + 1..])?,
            count,
            item,
        })
    }

    /// Reads up to `rows` rows from `at` while they are triangles in range, into `out`.
    /// Returns how many rows it read and the offset after them; the general path reads the
    /// next row, which is a polygon, truncated, or out of range (and says so).
    #[inline(always)]
    fn read(
        &self,
        bytes: &[u8],
        mut at: usize,
        rows: usize,
        big: bool,
        vertex_count: usize,
        out: &mut Vec<[u32; 3]>,
    ) -> (usize, usize) {
        let list = self.before + self.count.size();
        let in_range = |i: i64| i >= 0 && (i as u64) < vertex_count as u64;
        // One loop per index type, so that each corner is a plain load.
        macro_rules! rows {
            ($t:ty) => {{
                const N: usize = std::mem::size_of::<$t>();
                let row_size = list + 3 * N + self.after;
                for row in 0..rows {
                    let Some(r) = bytes.get(at..at + row_size) else {
                        return (row, at);
                    };
                    if self.count.get_int(r, self.before, big) != 3 {
                        return (row, at);
                    }
                    let corner = |k: usize| {
                        let start = list + k * N;
                        let a: [u8; N] = r[start..start + N].try_into().unwrap_or([0; N]);
                        (if big {
                            <$t>::from_be_bytes(a)
                        } else {
                            <$t>::from_le_bytes(a)
                        }) as i64
                    };
                    let t = [corner(0), corner(1), corner(2)];
                    if !(in_range(t[0]) && in_range(t[1]) && in_range(t[2])) {
                        return (row, at);
                    }
                    out.push(t.map(|i| i as u32));
                    at += row_size;
                }
            }};
        }
        match self.item {
            Scalar::I8 => rows!(i8),
            Scalar::U8 => rows!(u8),
            Scalar::I16 => rows!(i16),
            Scalar::U16 => rows!(u16),
            Scalar::I32 => rows!(i32),
            Scalar::U32 => rows!(u32),
            // Float indices are read (and rounded) by the general path.
            Scalar::F32 | Scalar::F64 => return (0, at),
        }
        (rows, at)
    }
}

/// Reads a fixed-stride binary vertex element (the usual one) column by column: each kept
/// property is one tight loop over the rows with its type and byte order decided once,
/// writing straight into its array. A row-by-row pass that dispatched on every property of
/// every row was a fifth of reading the turbine blade.
#[allow(clippy::too_many_arguments)]
fn read_vertex_columns(
    path: &Path,
    bytes: &[u8],
    at: usize,
    e: &Element,
    stride: usize,
    layout: &Layout,
    big: bool,
    vertices: &mut Vertices,
) -> Result<(), Error> {
    let rows = &bytes[at..at + e.count * stride];
    let first = vertices.positions.len();
    let end = first + e.count;
    vertices.positions.resize(end, Vec3::ZERO);
    if layout.has_normals {
        vertices.normals.resize(end, Vec3::ZERO);
    }
    if layout.has_colours {
        vertices.colours.resize(end, Vec4::new(0.0, 0.0, 0.0, 1.0));
    }
    if layout.has_uvs {
        vertices.uvs.resize(end, Vec2::ZERO);
    }
    let mut offset = 0;
    for (p, &slot) in e.properties.iter().zip(&layout.slots) {
        let Kind::Scalar(ty) = p.kind else {
            continue;
        };
        let column = Column {
            rows,
            stride,
            offset,
            ty,
            big,
        };
        offset += ty.size();
        match slot {
            Slot::Position(k) => {
                column.read_into(&mut vertices.positions[first..], |p, v| p[k] = v)
            }
            Slot::Normal(k) => column.read_into(&mut vertices.normals[first..], |n, v| n[k] = v),
            Slot::Colour(k, scale) => {
                column.read_into(&mut vertices.colours[first..], |c, v| c[k] = v / scale)
            }
            Slot::Uv(k) => column.read_into(&mut vertices.uvs[first..], |uv, v| uv[k] = v),
            Slot::Scalar(k) => {
                let values = &mut vertices.scalars[k].1;
                values.resize(end, 0.0);
                column.read_into(&mut values[first..], |s, v| *s = v)
            }
            Slot::Skip => {}
        }
    }
    let positions = &vertices.positions[first..];
    if let Some(row) = positions.iter().position(|p| !p.is_finite()) {
        let location = Location::Byte((at + row * stride) as u64);
        return Err(non_finite(path, row, positions[row].to_array(), location));
    }
    Ok(())
}

/// One scalar property of every row of a fixed-stride binary element.
struct Column<'a> {
    rows: &'a [u8],
    stride: usize,
    offset: usize,
    ty: Scalar,
    big: bool,
}

impl Column<'_> {
    /// Calls `set(&mut out[row], value)` for every row, the value converted to `f32` as the
    /// row path does (through `f64`, which holds every PLY scalar exactly).
    fn read_into<T>(&self, out: &mut [T], mut set: impl FnMut(&mut T, f32)) {
        macro_rules! column {
            ($t:ty) => {{
                const N: usize = std::mem::size_of::<$t>();
                let rows = self.rows.chunks_exact(self.stride);
                for (o, row) in out.iter_mut().zip(rows) {
                    let mut a = [0u8; N];
                    a.copy_from_slice(&row[self.offset..self.offset + N]);
                    let v = if self.big {
                        <$t>::from_be_bytes(a)
                    } else {
                        <$t>::from_le_bytes(a)
                    };
                    set(o, v as f64 as f32);
                }
            }};
        }
        match self.ty {
            Scalar::I8 => column!(i8),
            Scalar::U8 => column!(u8),
            Scalar::I16 => column!(i16),
            Scalar::U16 => column!(u16),
            Scalar::I32 => column!(i32),
            Scalar::U32 => column!(u32),
            Scalar::F32 => column!(f32),
            Scalar::F64 => column!(f64),
        }
    }
}

/// The slow path for a binary vertex element that holds lists (rare): reads every row property
/// by property. Returns the offset after the element.
fn read_binary_vertex_rows(
    path: &Path,
    bytes: &[u8],
    e: &Element,
    layout: &Layout,
    big: bool,
    vertices: &mut Vertices,
    mut at: usize,
) -> Result<usize, Error> {
    let len = bytes.len();
    let truncated = |row: usize, needed: usize| {
        Error::new(
            path,
            Some(Location::Element {
                kind: "vertex".into(),
                index: row,
            }),
            ErrorKind::Truncated {
                what: format!("vertex {row} of {}", e.count),
                needed: needed as u64,
                available: len as u64,
            },
        )
    };
    for row in 0..e.count {
        let base = at;
        let mut r = Row::new();
        for (p, &slot) in e.properties.iter().zip(&layout.slots) {
            match p.kind {
                Kind::Scalar(ty) => {
                    if at + ty.size() > len {
                        return Err(truncated(row, at + ty.size()));
                    }
                    r.set(slot, ty.get(bytes, at, big), vertices);
                    at += ty.size();
                }
                Kind::List { count, item } => {
                    if at + count.size() > len {
                        return Err(truncated(row, at + count.size()));
                    }
                    let n = count.get_int(bytes, at, big).max(0) as usize;
                    at = n
                        .checked_mul(item.size())
                        .and_then(|s| s.checked_add(at + count.size()))
                        .filter(|&end| end <= len)
                        .ok_or_else(|| truncated(row, len + 1))?;
                }
            }
        }
        if !r.p.iter().all(|c| c.is_finite()) {
            return Err(non_finite(path, row, r.p, Location::Byte(base as u64)));
        }
        r.finish(layout, vertices);
    }
    Ok(at)
}

/// Writes `mesh` as binary little-endian PLY: one PLY vertex per wedge (so seams and their
/// attributes survive), with `x y z`, `nx ny nz`, `red green blue alpha` (uchar), `s t` (the
/// first UV set) when present, and every per-position scalar as a `float` property, then the
/// triangles as `list uchar int vertex_indices`. Reading the file back welds the wedges into
/// the same positions.
pub fn write_ply(path: impl AsRef<Path>, mesh: &Mesh) -> Result<(), Error> {
    crate::write_atomic(path, |w| write_ply_to(w, mesh))
}

fn write_ply_to(w: &mut impl Write, mesh: &Mesh) -> std::io::Result<()> {
    let attributes = mesh.attributes();
    let wedges = mesh.wedge_positions();
    let uv = attributes.uvs.first();
    writeln!(
        w,
        "ply\nformat binary_little_endian 1.0\ncomment written by curvlod"
    )?;
    writeln!(w, "element vertex {}", wedges.len())?;
    writeln!(w, "property float x\nproperty float y\nproperty float z")?;
    if attributes.normals.is_some() {
        writeln!(w, "property float nx\nproperty float ny\nproperty float nz")?;
    }
    if attributes.colors.is_some() {
        writeln!(
            w,
            "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha"
        )?;
    }
    if uv.is_some() {
        writeln!(w, "property float s\nproperty float t")?;
    }
    for s in mesh.scalars() {
        let name: String = s
            .name
            .chars()
            .map(|c| if c.is_whitespace() { '_' } else { c })
            .collect();
        writeln!(w, "property float {name}")?;
    }
    writeln!(w, "element face {}", mesh.triangle_count())?;
    writeln!(w, "property list uchar int vertex_indices\nend_header")?;
    let mut row = Vec::with_capacity(64);
    for (k, &p) in wedges.iter().enumerate() {
        row.clear();
        for c in mesh.positions()[p as usize].to_array() {
            row.extend_from_slice(&c.to_le_bytes());
        }
        if let Some(n) = &attributes.normals {
            for c in n[k].to_array() {
                row.extend_from_slice(&c.to_le_bytes());
            }
        }
        if let Some(colours) = &attributes.colors {
            for c in colours[k].to_array() {
                row.push((c.clamp(0.0, 1.0) * 255.0).round() as u8);
            }
        }
        if let Some(uv) = uv {
            for c in uv[k].to_array() {
                row.extend_from_slice(&c.to_le_bytes());
            }
        }
        for s in mesh.scalars() {
            row.extend_from_slice(&s.values[p as usize].to_le_bytes());
        }
        w.write_all(&row)?;
    }
    for c in mesh.corners() {
        row.clear();
        row.push(3);
        for i in c {
            row.extend_from_slice(&(*i as i32).to_le_bytes());
        }
        w.write_all(&row)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_bytes(bytes: &[u8]) -> Result<Model, Error> {
        read(Path::new("t.ply"), bytes)
    }

    #[test]
    fn ascii_quad_is_fan_triangulated_with_extra_scalars() {
        let text = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
                    property float z\nproperty float confidence\nelement face 1\n\
                    property list uchar int vertex_indices\nend_header\n\
                    0 0 0 1\n1 0 0 2\n1 1 0 3\n0 1 0 4\n4 0 1 2 3\n";
        let m = read_bytes(text.as_bytes()).unwrap();
        assert_eq!(m.mesh.triangles(), &[[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.mesh.scalars()[0].name, "confidence");
        assert_eq!(m.mesh.scalars()[0].values, vec![1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn tristrips_restart_and_alternate_winding() {
        let text = "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n\
                    property float z\nelement tristrips 1\nproperty list int int vertex_indices\n\
                    end_header\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 2 0\n6 0 1 2 3 -1 2\n";
        let m = read_bytes(text.as_bytes()).unwrap();
        assert_eq!(m.mesh.triangles(), &[[0, 1, 2], [2, 1, 3]]);
    }

    #[test]
    fn big_endian_binary_with_a_camera_element_first() {
        let mut bytes = b"ply\nformat binary_big_endian 1.0\nelement camera 1\nproperty float a\n\
                          property list uchar short junk\nelement vertex 3\nproperty double x\n\
                          property double y\nproperty double z\nproperty uchar red\n\
                          property uchar green\nproperty uchar blue\nelement face 1\n\
                          property list uchar ushort vertex_indices\nend_header\n"
            .to_vec();
        bytes.extend_from_slice(&1.0f32.to_be_bytes());
        bytes.push(2);
        bytes.extend_from_slice(&[0, 7, 0, 8]);
        for p in [[0.0f64, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            for c in p {
                bytes.extend_from_slice(&c.to_be_bytes());
            }
            bytes.extend_from_slice(&[255, 0, 51]);
        }
        bytes.push(3);
        for i in [0u16, 1, 2] {
            bytes.extend_from_slice(&i.to_be_bytes());
        }
        let m = read_bytes(&bytes).unwrap();
        assert_eq!(m.format, Format::Ply(PlyEncoding::BinaryBigEndian));
        assert_eq!(m.mesh.triangles(), &[[0, 1, 2]]);
        assert_eq!(m.mesh.positions()[1], Vec3::X);
        let c = m.mesh.attributes().colors.as_ref().unwrap()[0];
        assert_eq!(c, Vec4::new(1.0, 0.0, 0.2, 1.0));
    }

    /// A binary face element with a per-face flag after the list: triangle rows take the
    /// direct path, a quad and an out-of-range index fall back to the general one.
    fn binary_faces(faces: &[&[i32]]) -> Vec<u8> {
        let mut bytes = format!(
            "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n\
             property float y\nproperty float z\nelement face {}\n\
             property list uchar int vertex_indices\nproperty uchar flags\nend_header\n",
            faces.len()
        )
        .into_bytes();
        for p in [
            [0.0f32, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ] {
            for c in p {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        for f in faces {
            bytes.push(f.len() as u8);
            for i in *f {
                bytes.extend_from_slice(&i.to_le_bytes());
            }
            bytes.push(7);
        }
        bytes
    }

    #[test]
    fn binary_triangles_and_polygons_mix_in_file_order() {
        let m = read_bytes(&binary_faces(&[&[0, 1, 2], &[0, 1, 2, 3], &[3, 2, 1]])).unwrap();
        assert_eq!(
            m.mesh.triangles(),
            &[[0, 1, 2], [0, 1, 2], [0, 2, 3], [3, 2, 1]]
        );
    }

    #[test]
    fn binary_index_out_of_range_names_its_face_row() {
        let e = read_bytes(&binary_faces(&[&[0, 1, 2], &[0, 1, 2], &[0, -1, 2]])).unwrap_err();
        assert!(
            matches!(
                e.kind,
                ErrorKind::IndexOutOfRange {
                    index: -1,
                    count: 4
                }
            ),
            "{e}"
        );
        let face = |index| Location::Element {
            kind: "face".into(),
            index,
        };
        assert_eq!(e.location, Some(face(2)));
        let e = read_bytes(&binary_faces(&[&[0, 1, 2], &[0, 4, 2]])).unwrap_err();
        assert_eq!(e.location, Some(face(1)));
    }

    #[test]
    fn written_ply_reads_back_with_attributes_and_scalars() {
        let mut b = MeshBuilder::new();
        b.add_vertices(&[Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::X]);
        b.set_normals(vec![Vec3::Z; 4]);
        b.add_uv_set(vec![Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::ONE]);
        b.add_triangle([0, 1, 2]);
        b.add_triangle([2, 3, 0]);
        let mut mesh = b.build().unwrap();
        mesh.set_scalar("curvature 0.05", vec![0.5, 1.5, 2.5])
            .unwrap();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.ply");
        write_ply(&p, &mesh).unwrap();
        let back = crate::read(&p).unwrap().mesh;
        assert_eq!(back.positions(), mesh.positions());
        assert_eq!(back.triangles(), mesh.triangles());
        assert_eq!(back.corners(), mesh.corners());
        assert_eq!(back.attributes(), mesh.attributes());
        assert_eq!(back.scalars()[0].name, "curvature_0.05");
        assert_eq!(back.scalars()[0].values, mesh.scalars()[0].values);
    }
}
