//! What a reader returns: the analysis mesh plus what the file says about materials and scenes.

use std::fmt;

use curvlod_mesh::Mesh;

use curvlod_scene::Scene;

/// How a PLY file stores its data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlyEncoding {
    /// `format ascii 1.0`.
    Ascii,
    /// `format binary_little_endian 1.0`.
    BinaryLittleEndian,
    /// `format binary_big_endian 1.0`.
    BinaryBigEndian,
}

/// The format a model was read from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Wavefront OBJ.
    Obj,
    /// Stanford PLY.
    Ply(PlyEncoding),
    /// STL, ascii or binary.
    Stl {
        /// True for binary STL.
        binary: bool,
    },
    /// OFF (and its COFF/NOFF/CNOFF variants).
    Off,
    /// glTF 2.0 JSON (`.gltf`).
    Gltf,
    /// glTF 2.0 binary (`.glb`).
    Glb,
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Format::Obj => "OBJ",
            Format::Ply(PlyEncoding::Ascii) => "PLY (ascii)",
            Format::Ply(PlyEncoding::BinaryLittleEndian) => "PLY (binary little-endian)",
            Format::Ply(PlyEncoding::BinaryBigEndian) => "PLY (binary big-endian)",
            Format::Stl { binary: false } => "STL (ascii)",
            Format::Stl { binary: true } => "STL (binary)",
            Format::Off => "OFF",
            Format::Gltf => "glTF",
            Format::Glb => "GLB",
        })
    }
}

/// A material as OBJ/MTL describes it; for glTF, the name and base colour of each material
/// (the full material stays in [`Scene::materials`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Material {
    /// The material's name (`newmtl`, or the glTF `name`).
    pub name: String,
    /// Diffuse (base) colour, linear RGB (`Kd`, or glTF `baseColorFactor`).
    pub diffuse: Option<[f32; 3]>,
    /// Ambient colour (`Ka`).
    pub ambient: Option<[f32; 3]>,
    /// Specular colour (`Ks`).
    pub specular: Option<[f32; 3]>,
    /// Specular exponent (`Ns`).
    pub shininess: Option<f32>,
    /// Opacity (`d`, or glTF base colour alpha).
    pub opacity: Option<f32>,
    /// Diffuse texture path as written in the file (`map_Kd`).
    pub diffuse_texture: Option<String>,
    /// Normal or bump map path as written in the file (`norm` / `map_Bump`).
    pub normal_texture: Option<String>,
}

/// An OBJ group or object (`g` / `o`) and the triangles it holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ObjGroup {
    /// The group's name (empty for triangles before any `g` or `o`).
    pub name: String,
    /// Its triangles, a contiguous range of [`Mesh::triangles`].
    pub triangles: std::ops::Range<usize>,
}

/// A mesh file as read: the analysis mesh and what else the file says.
#[derive(Clone, Debug)]
pub struct Model {
    /// The format read.
    pub format: Format,
    /// The whole file as one mesh: positions welded bit-exactly, one wedge per file vertex,
    /// per-triangle material indices into [`Model::materials`]. For glTF every mesh instance
    /// of the default scene is placed by its node's world transform.
    pub mesh: Mesh,
    /// Materials the file names, indexed by [`Mesh::material`]. Empty for PLY, STL and OFF.
    pub materials: Vec<Material>,
    /// OBJ groups and objects, in file order. Empty for other formats.
    pub groups: Vec<ObjGroup>,
    /// The glTF scene, kept for writing back. `None` for other formats.
    pub scene: Option<Scene>,
    /// What the reader tolerated and the user should know (a PLY header line that is not a
    /// keyword, read as a comment), each with its line or element.
    pub warnings: Vec<String>,
}

impl Model {
    /// A model of a plain mesh without materials, groups or scene.
    pub fn from_mesh(format: Format, mesh: Mesh) -> Model {
        Model {
            format,
            mesh,
            materials: Vec::new(),
            groups: Vec::new(),
            scene: None,
            warnings: Vec::new(),
        }
    }
}
