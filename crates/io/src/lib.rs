//! Mesh readers and writers for curvlod.
//!
//! Every reader returns a [`Model`]: the whole file as one analysis [`Mesh`] (welded positions,
//! triangles, wedges with the file's own attributes, per-triangle materials), the materials the
//! file names, and for glTF the kept [`Scene`] (nodes, meshes, materials, textures, samplers,
//! images) so that it can be written back with LOD nodes added.
//!
//! | format | read | write |
//! | --- | --- | --- |
//! | OBJ (+ .mtl) | [`read`], hand-written (`.mtl` via tobj) | [`write_obj`] |
//! | PLY ascii, binary LE/BE, `tristrips` | [`read`], hand-written | [`write_ply`] (binary LE) |
//! | STL ascii and binary | [`read`] | — |
//! | OFF, COFF, NOFF | [`read`] | — |
//! | glTF 2.0 `.gltf` / `.glb` | [`read`] via gltf; `EXT_meshopt_compression` (meshopt), `KHR_draco_mesh_compression` (draco-core) and `KHR_mesh_quantization` decoded | [`write_glb`] |
//!
//! Every error is an [`Error`] that names the file, where in it (a line for text, a byte offset
//! or an element for binary data) and what is wrong. No input makes a reader panic.
//!
//! All output goes through [`write_atomic`] (a temporary file in the same directory, renamed
//! into place), and [`same_file`] tells a caller whether an output would overwrite the input.
//!
//! # Memory limits
//!
//! No input makes a reader allocate more than the file (and the files it names) can hold,
//! whatever its headers claim, with one documented exception, decompression:
//!
//! * PLY, STL and OFF element counts are checked against the bytes that follow the header
//!   before anything is reserved (a binary element needs its row size per element, a text
//!   one at least two bytes), so a header announcing 10⁹ vertices over a kilobyte is a
//!   `Truncated` or `Malformed` error, not a 12 GB allocation.
//! * glTF accessors are read only after their whole extent (offset, stride × count, size)
//!   has been checked, without overflow, against their buffer view and buffer; an accessor
//!   without a buffer view (sparse only) may not claim more elements than the file's buffers
//!   have bytes. Node hierarchies are walked without recursion, any depth, cycles visited once.
//! * Files that a document names (glTF buffers and images, OBJ `mtllib`) are read only when
//!   they are regular files: a URI naming `/dev/zero` or a pipe is an error.
//! * Images stay encoded bytes: they are never decoded, so a corrupt or huge image costs its
//!   size in the file and nothing more.
//! * `EXT_meshopt_compression` decodes to more than the file holds, which is what compression
//!   is for: at most [`MAX_DECODED_RATIO`] bytes per compressed byte for each view, and
//!   [`MAX_DECODED_BYTES`] for the whole file, checked before the decoded buffers are allocated.
//!
//! * `KHR_draco_mesh_compression` streams decode within draco-core's default limits (2 GiB
//!   of decoded attributes, 256 M points, 512 M faces).
//!
//! What this crate is not for: mesh algorithms (those take a [`Mesh`] and never see a file),
//! or texture decoding (images stay encoded bytes).
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod convert;
mod error;
mod gltf_decode;
mod gltf_read;
mod gltf_write;
mod model;
mod obj;
mod off;
mod ply;

mod stl;
mod text;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

pub use convert::scene_of;
pub use curvlod_mesh::Mesh;
pub use curvlod_scene::{
    Image, Node, PositionGrid, Primitive, Scene, SceneMesh, Texture, Transform, NO_MATERIAL,
    POSITION_BITS,
};
pub use error::{Error, ErrorKind, Location};
pub use gltf_decode::{MAX_DECODED_BYTES, MAX_DECODED_RATIO};
pub use gltf_write::{
    glb_bytes, glb_bytes_with, write_glb, write_glb_with, GlbOptions, GlbSizes, NORMAL_BITS,
    UV_BITS,
};
pub use model::{Format, Material, Model, ObjGroup, PlyEncoding};
pub use obj::write_obj;
pub use ply::write_ply;

/// Reads a mesh file, choosing the reader by the file extension (case-insensitive): `obj`,
/// `ply`, `stl`, `off`, `gltf`, `glb`. The content is checked too: a PNG renamed `.ply` is an
/// error that says so, and an STL is told ascii or binary by its content, not its name.
pub fn read(path: impl AsRef<Path>) -> Result<Model, Error> {
    let path = path.as_ref();
    extension(path)?;
    let bytes = std::fs::read(path).map_err(|e| Error::new(path, None, ErrorKind::Io(e)))?;
    read_bytes(path, &bytes)
}

/// Reads a mesh from bytes already in memory. `path` chooses the reader by its extension,
/// names the file in errors and locates external glTF buffers, images and OBJ `.mtl` files
/// (which are read from disk).
pub fn read_bytes(path: impl AsRef<Path>, bytes: &[u8]) -> Result<Model, Error> {
    let path = path.as_ref();
    let ext = extension(path)?;
    if bytes.is_empty() {
        return Err(Error::new(path, None, ErrorKind::Empty));
    }
    let model = match ext.as_str() {
        "obj" => obj::read(path, bytes)?,
        "ply" => ply::read(path, bytes)?,
        "stl" => stl::read(path, bytes)?,
        "off" => off::read(path, bytes)?,
        _ => gltf_read::read(path, bytes)?,
    };
    if model.mesh.triangle_count() == 0 {
        return Err(Error::new(path, None, ErrorKind::NoTriangles));
    }
    Ok(model)
}

/// The formats [`write`](fn@write) chooses from by extension.
pub const WRITE_EXTENSIONS: [&str; 3] = ["ply", "obj", "glb"];

/// Writes `model.mesh` atomically, in the format `path`'s extension names (mirroring
/// [`read`]): `.ply` (with its per-vertex scalars), `.obj` (with `model.materials` in an MTL
/// file beside it) or `.glb` (one node, with the materials, textures, samplers and images of
/// `model.scene` when there is one, laid out as `glb` says). Other extensions are refused
/// with [`ErrorKind::UnsupportedOutput`]. Returns what a GLB's bytes went to.
pub fn write(
    path: impl AsRef<Path>,
    model: &Model,
    glb: &GlbOptions,
) -> Result<Option<GlbSizes>, Error> {
    let path = path.as_ref();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    match ext.as_str() {
        "ply" => write_ply(path, &model.mesh).map(|_| None),
        "obj" => write_obj(path, &model.mesh, &model.materials).map(|_| None),
        "glb" => {
            let source = model.scene.clone().unwrap_or_default();
            let mut scene = Scene::from_mesh(&model.mesh, source.materials)
                .map_err(|e| Error::new(path, None, ErrorKind::Mesh(e)))?;
            scene.textures = source.textures;
            scene.samplers = source.samplers;
            scene.images = source.images;
            scene.extensions_used = source.extensions_used;
            scene.extensions_required = source.extensions_required;
            write_glb_with(path, &scene, glb).map(Some)
        }
        _ => Err(Error::new(path, None, ErrorKind::UnsupportedOutput(ext))),
    }
}

/// The lower-case extension of `path`, if it names a known format.
fn extension(path: &Path) -> Result<String, Error> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let known = ["obj", "ply", "stl", "off", "gltf", "glb"];
    if known.contains(&ext.as_str()) {
        Ok(ext)
    } else {
        Err(Error::new(path, None, ErrorKind::UnknownExtension(ext)))
    }
}

/// Writes a file atomically: `write` fills a temporary file in the same directory, which is
/// renamed over `path` only when everything succeeded, so a failed or interrupted write never
/// leaves a half-written file (or a damaged previous version) behind.
pub fn write_atomic(
    path: impl AsRef<Path>,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<(), Error> {
    let path = path.as_ref();
    let fail = |e: std::io::Error| Error::new(path, None, ErrorKind::Io(e));
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let temp = temp_file(dir).map_err(fail)?;
    let mut out = BufWriter::new(temp.reopen().map_err(fail)?);
    write(&mut out).map_err(fail)?;
    out.flush().map_err(fail)?;
    drop(out);
    temp.persist(path).map_err(|e| fail(e.error))?;
    Ok(())
}

/// A temporary file in `dir` for [`write_atomic`]. On Unix it is created with mode 0666 less
/// the umask, as any new file would be: the default of temporary files, 0600, would make every
/// mesh we write unreadable to other users once renamed into place.
fn temp_file(dir: &Path) -> std::io::Result<tempfile::NamedTempFile> {
    let mut builder = tempfile::Builder::new();
    builder.prefix(".curvlod-").suffix(".tmp");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    builder.tempfile_in(dir)
}

/// True when `a` and `b` name the same existing file (through links, `..` or another
/// spelling); false when either does not exist. The CLI uses it to refuse to overwrite its input.
pub fn same_file(a: impl AsRef<Path>, b: impl AsRef<Path>) -> bool {
    let (Ok(ma), Ok(mb)) = (std::fs::metadata(a.as_ref()), std::fs::metadata(b.as_ref())) else {
        return false;
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        ma.dev() == mb.dev() && ma.ino() == mb.ino()
    }
    #[cfg(not(unix))]
    {
        let _ = (ma, mb);
        match (a.as_ref().canonicalize(), b.as_ref().canonicalize()) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_file_sees_through_another_spelling() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.obj");
        std::fs::write(&a, "v 0 0 0\n").unwrap();
        let b = dir.path().join(".").join("a.obj");
        assert!(same_file(&a, &b));
        assert!(!same_file(&a, dir.path().join("missing.obj")));
    }

    #[test]
    fn atomic_write_replaces_the_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.txt");
        write_atomic(&p, |w| w.write_all(b"one")).unwrap();
        write_atomic(&p, |w| w.write_all(b"two")).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let failed = write_atomic(&p, |_| Err(std::io::Error::other("boom")));
        assert!(failed.is_err());
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
