//! The one error type of the crate: which file, where in it, and what is wrong.

use std::fmt;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// Where in a file an error is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Location {
    /// A line of a text file (1-based).
    Line(usize),
    /// A byte offset into a binary file.
    Byte(u64),
    /// An element of a file: a PLY element row, an STL facet, a glTF object (`mesh 2`).
    Element {
        /// What kind of element (`vertex`, `face`, `facet`, `accessor`, ...).
        kind: String,
        /// Its index.
        index: usize,
    },
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(l) => write!(f, "line {l}"),
            Location::Byte(b) => write!(f, "byte {b}"),
            Location::Element { kind, index } => write!(f, "{kind} {index}"),
        }
    }
}

/// What is wrong.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The operating system refused to read or write.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// The file has no bytes.
    #[error("the file is empty")]
    Empty,
    /// The extension names no known format.
    #[error("unknown mesh extension {0:?} (known: obj, ply, stl, off, gltf, glb)")]
    UnknownExtension(String),
    /// [`write`](fn@crate::write) has no writer for the extension.
    #[error("cannot write {0:?} files: the output must end in .ply, .obj or .glb")]
    UnsupportedOutput(String),
    /// The content is not the format the extension promises (a PNG named `.ply`).
    #[error("not a {format} file: {found}")]
    NotAMesh {
        /// The format the extension promised.
        format: &'static str,
        /// What the content looks like instead.
        found: String,
    },
    /// A header, a statement or a value that cannot be parsed.
    #[error("{0}")]
    Malformed(String),
    /// The file ends before the data its header announces.
    #[error("truncated: {what} needs {needed} bytes, the file has {available}")]
    Truncated {
        /// What was being read.
        what: String,
        /// Bytes needed from the start of the file.
        needed: u64,
        /// Bytes in the file.
        available: u64,
    },
    /// A face names a vertex that does not exist.
    #[error("vertex index {index} is out of range: there are {count} vertices")]
    IndexOutOfRange {
        /// The index as written in the file (OBJ indices may be negative).
        index: i64,
        /// The number of vertices.
        count: usize,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {vertex} has a coordinate that is not finite: {value:?}")]
    NonFinite {
        /// The vertex (0-based, in file order).
        vertex: usize,
        /// Its coordinates.
        value: [f32; 3],
    },
    /// The file describes no triangle at all.
    #[error("the file has no triangles")]
    NoTriangles,
    /// A glTF file requires an extension curvlod does not decode.
    #[error("requires the glTF extension {extension}, {why}")]
    UnsupportedExtension {
        /// The extension's name.
        extension: String,
        /// Why it is not supported and what to do.
        why: &'static str,
    },
    /// The gltf crate rejected the document.
    #[error("invalid glTF: {0}")]
    Gltf(String),
    /// The parts read do not make a valid mesh.
    #[error("{0}")]
    Mesh(#[from] curvlod_mesh::MeshError),
}

/// An error reading or writing a mesh file: the file, where in it, and what is wrong.
#[derive(Debug, Error)]
#[error("{}{}: {kind}", path.display(), location.as_ref().map(|l| format!(": {l}")).unwrap_or_default())]
pub struct Error {
    /// The file.
    pub path: PathBuf,
    /// Where in the file, when known.
    pub location: Option<Location>,
    /// What is wrong.
    pub kind: ErrorKind,
}

impl Error {
    /// An error about `path` at `location`.
    pub fn new(path: &Path, location: Option<Location>, kind: ErrorKind) -> Error {
        Error {
            path: path.to_path_buf(),
            location,
            kind,
        }
    }
}
