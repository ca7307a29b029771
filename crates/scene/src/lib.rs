//! An in-memory glTF scene: what the glTF reader of `curvlod-io` keeps, what the LOD bundle
//! of `curvlod-lod` extends, and what the GLB writer writes. It is its own crate so that the
//! LOD crate can build scenes without linking io's readers.
//!
//! Geometry lives in [`Mesh`]es (one per primitive, local space, wedges = the glTF vertices);
//! everything else that a writer must carry over untouched (materials, samplers, extensions,
//! extras) stays as JSON values, with texture and image references as indices into
//! [`Scene::textures`] and [`Scene::images`]. The LOD crate adds `MSFT_lod` nodes by pushing
//! [`Node`]s with `extensions` and naming the extension in [`Scene::extensions_used`].
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod msft_lod;
mod quantize;

pub use quantize::{PositionGrid, POSITION_BITS};

use curvlod_mesh::{Mesh, MeshBuilder, MeshError, Vec3};
use glam::{Mat3, Mat4, Quat};
use serde_json::Value;

/// The material index of triangles that have none (a glTF primitive without `material`, an
/// OBJ face before any `usemtl`).
pub const NO_MATERIAL: u32 = u32::MAX;

/// A node's local transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Transform {
    /// Translation, rotation (unit quaternion `x y z w`) and scale.
    Trs {
        /// Translation.
        translation: [f32; 3],
        /// Rotation quaternion, `[x, y, z, w]`.
        rotation: [f32; 4],
        /// Scale.
        scale: [f32; 3],
    },
    /// A column-major 4×4 matrix.
    Matrix([f32; 16]),
}

impl Default for Transform {
    fn default() -> Self {
        Transform::Trs {
            translation: [0.0; 3],
            rotation: [0.0, 0.0, 0.0, 1.0],
            scale: [1.0; 3],
        }
    }
}

impl Transform {
    /// Whether every number of the transform is finite (JSON, and so glTF, holds no NaN or
    /// infinity: a writer must refuse a transform that is not).
    pub fn is_finite(&self) -> bool {
        match self {
            Transform::Trs {
                translation,
                rotation,
                scale,
            } => translation
                .iter()
                .chain(rotation)
                .chain(scale)
                .all(|x| x.is_finite()),
            Transform::Matrix(m) => m.iter().all(|x| x.is_finite()),
        }
    }

    /// The transform as a matrix.
    pub fn matrix(&self) -> Mat4 {
        match *self {
            Transform::Trs {
                translation,
                rotation,
                scale,
            } => Mat4::from_scale_rotation_translation(
                Vec3::from_array(scale),
                Quat::from_array(rotation),
                Vec3::from_array(translation),
            ),
            Transform::Matrix(m) => Mat4::from_cols_array(&m),
        }
    }
}

/// A scene node.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Node {
    /// The node's name.
    pub name: Option<String>,
    /// Its local transform.
    pub transform: Transform,
    /// The mesh it instances, an index into [`Scene::meshes`].
    pub mesh: Option<usize>,
    /// Its children, indices into [`Scene::nodes`].
    pub children: Vec<usize>,
    /// The node's `extensions` object (for example `MSFT_lod`), written as is.
    pub extensions: Option<Value>,
    /// The node's `extras`, written as is.
    pub extras: Option<Value>,
}

/// A primitive: a local-space mesh drawn with one material.
#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    /// The geometry; its wedges are the glTF vertices, in order.
    pub mesh: Mesh,
    /// Index into [`Scene::materials`], or `None` for the glTF default material.
    pub material: Option<usize>,
}

/// A glTF mesh: a list of primitives.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneMesh {
    /// The mesh's name.
    pub name: Option<String>,
    /// Its primitives.
    pub primitives: Vec<Primitive>,
    /// The mesh's `extras`, written as is.
    pub extras: Option<Value>,
}

/// A texture: an image and how to sample it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Texture {
    /// The texture's name.
    pub name: Option<String>,
    /// Index into [`Scene::images`].
    pub source: Option<usize>,
    /// Index into [`Scene::samplers`].
    pub sampler: Option<usize>,
    /// The texture's `extensions` object, written as is.
    pub extensions: Option<Value>,
}

/// An image, kept encoded (PNG, JPEG, ...).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Image {
    /// The image's name.
    pub name: Option<String>,
    /// The MIME type (`image/png`, `image/jpeg`, ...).
    pub mime_type: String,
    /// The encoded bytes.
    pub data: Vec<u8>,
}

/// A glTF scene as curvlod keeps it. Skins, animations, cameras and morph targets are not
/// kept: the scene is for writing simplified geometry back with its materials.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// Every node.
    pub nodes: Vec<Node>,
    /// The root nodes of the scene that is shown, indices into `nodes`.
    pub roots: Vec<usize>,
    /// Every mesh.
    pub meshes: Vec<SceneMesh>,
    /// Materials as glTF JSON objects; texture references index [`Scene::textures`].
    pub materials: Vec<Value>,
    /// Textures.
    pub textures: Vec<Texture>,
    /// Samplers as glTF JSON objects.
    pub samplers: Vec<Value>,
    /// Images.
    pub images: Vec<Image>,
    /// Extensions the scene uses (`extensionsUsed`).
    pub extensions_used: Vec<String>,
    /// Extensions a reader must support (`extensionsRequired`).
    pub extensions_required: Vec<String>,
}

impl Scene {
    /// A scene of one node holding `mesh`, one primitive per material index in
    /// `mesh.materials()` (in increasing order); `materials` are glTF material objects indexed
    /// by those indices. Triangles whose index has no material get the default material.
    pub fn from_mesh(mesh: &Mesh, materials: Vec<Value>) -> Result<Scene, MeshError> {
        let mut ids: Vec<u32> = (0..mesh.triangle_count())
            .map(|t| mesh.material(t))
            .collect();
        ids.sort_unstable();
        ids.dedup();
        let primitives = if ids.len() <= 1 {
            let id = ids.first().copied().unwrap_or(0) as usize;
            vec![Primitive {
                mesh: mesh.clone(),
                material: (id < materials.len()).then_some(id),
            }]
        } else {
            ids.iter()
                .map(|&id| {
                    Ok(Primitive {
                        mesh: submesh(mesh, |t| mesh.material(t) == id)?,
                        material: ((id as usize) < materials.len()).then_some(id as usize),
                    })
                })
                .collect::<Result<Vec<_>, MeshError>>()?
        };
        Ok(Scene {
            nodes: vec![Node {
                mesh: Some(0),
                ..Node::default()
            }],
            roots: vec![0],
            meshes: vec![SceneMesh {
                name: None,
                primitives,
                extras: None,
            }],
            materials,
            ..Scene::default()
        })
    }

    /// A scene of one node holding `mesh` (see [`Scene::from_mesh`]) with one matte,
    /// non-metallic material on every primitive, named `name`: the material for showing
    /// vertex colours (curvature's), which glTF's default material (fully metallic) shows
    /// nearly black without an environment map.
    pub fn from_mesh_matte(mesh: &Mesh, name: &str) -> Result<Scene, MeshError> {
        let material = serde_json::json!({
            "name": name,
            "pbrMetallicRoughness": { "metallicFactor": 0.0, "roughnessFactor": 1.0 }
        });
        let mut scene = Scene::from_mesh(mesh, vec![material])?;
        for mesh in &mut scene.meshes {
            for primitive in &mut mesh.primitives {
                primitive.material = Some(0);
            }
        }
        Ok(scene)
    }

    /// Every mesh instance of the scene with its node's world transform, in depth-first order
    /// from the roots. A node reached twice (a malformed cycle) is visited once.
    pub fn instances(&self) -> Vec<(usize, Mat4)> {
        let mut out = Vec::new();
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<(usize, Mat4)> = self
            .roots
            .iter()
            .rev()
            .map(|&r| (r, Mat4::IDENTITY))
            .collect();
        while let Some((n, parent)) = stack.pop() {
            if n >= self.nodes.len() || std::mem::replace(&mut seen[n], true) {
                continue;
            }
            let node = &self.nodes[n];
            let world = parent * node.transform.matrix();
            if let Some(m) = node.mesh.filter(|&m| m < self.meshes.len()) {
                out.push((m, world));
            }
            stack.extend(node.children.iter().rev().map(|&c| (c, world)));
        }
        out
    }

    /// Every instance of every mesh, placed in world space and merged into one mesh for
    /// analysis; the per-triangle material is the glTF material index (or [`NO_MATERIAL`]).
    pub fn flatten(&self) -> Result<Mesh, MeshError> {
        let parts: Vec<(&Primitive, Mat4)> = self
            .instances()
            .into_iter()
            .flat_map(|(m, world)| self.meshes[m].primitives.iter().map(move |p| (p, world)))
            .collect();
        merge(&parts)
    }

    /// Every mesh once, in its own local space, merged: the per-mesh view (instancing
    /// ignored) that the test manifest counts.
    pub fn merged_meshes(&self) -> Result<Mesh, MeshError> {
        let parts: Vec<(&Primitive, Mat4)> = self
            .meshes
            .iter()
            .flat_map(|m| m.primitives.iter().map(|p| (p, Mat4::IDENTITY)))
            .collect();
        merge(&parts)
    }
}

/// The triangles of `mesh` for which `keep` holds, with the wedges they use (in order).
fn submesh(mesh: &Mesh, keep: impl Fn(usize) -> bool) -> Result<Mesh, MeshError> {
    let mut map = vec![u32::MAX; mesh.wedge_count()];
    let mut wedges = Vec::new();
    let mut b = MeshBuilder::new();
    let mut corners = Vec::new();
    for (t, c) in mesh.corners().iter().enumerate() {
        if !keep(t) {
            continue;
        }
        corners.push(c.map(|w| {
            if map[w as usize] == u32::MAX {
                map[w as usize] = wedges.len() as u32;
                wedges.push(w);
            }
            map[w as usize]
        }));
    }
    let positions: Vec<Vec3> = wedges
        .iter()
        .map(|&w| mesh.positions()[mesh.wedge_positions()[w as usize] as usize])
        .collect();
    b.add_vertices(&positions);
    let attributes = mesh.attributes().select(&wedges);
    if let Some(n) = attributes.normals {
        b.set_normals(n);
    }
    for uv in attributes.uvs {
        b.add_uv_set(uv);
    }
    if let Some(c) = attributes.colors {
        b.set_colors(c);
    }
    for c in corners {
        b.add_triangle(c);
    }
    b.build()
}

/// Merges primitives (each under a transform) into one mesh, filling attributes a primitive
/// lacks (zero normals and UVs, white colours) so that every wedge has every attribute.
fn merge(parts: &[(&Primitive, Mat4)]) -> Result<Mesh, MeshError> {
    let uv_sets = parts
        .iter()
        .map(|(p, _)| p.mesh.attributes().uvs.len())
        .max()
        .unwrap_or(0);
    let has_normals = parts
        .iter()
        .any(|(p, _)| p.mesh.attributes().normals.is_some());
    let has_colours = parts
        .iter()
        .any(|(p, _)| p.mesh.attributes().colors.is_some());
    let mut b = MeshBuilder::new();
    let mut normals = Vec::new();
    let mut uvs = vec![Vec::new(); uv_sets];
    let mut colours = Vec::new();
    for (p, world) in parts {
        let m = &p.mesh;
        let base = b.vertex_count() as u32;
        let normal_matrix = Mat3::from_mat4(*world).inverse().transpose();
        for &wp in m.wedge_positions() {
            b.add_vertex(world.transform_point3(m.positions()[wp as usize]));
        }
        let a = m.attributes();
        let n = m.wedge_count();
        if has_normals {
            match &a.normals {
                Some(ns) => {
                    normals.extend(ns.iter().map(|&v| (normal_matrix * v).normalize_or_zero()))
                }
                None => normals.resize(normals.len() + n, Vec3::ZERO),
            }
        }
        for (k, set) in uvs.iter_mut().enumerate() {
            match a.uvs.get(k) {
                Some(u) => set.extend_from_slice(u),
                None => set.resize(set.len() + n, glam::Vec2::ZERO),
            }
        }
        if has_colours {
            match &a.colors {
                Some(c) => colours.extend_from_slice(c),
                None => colours.resize(colours.len() + n, glam::Vec4::ONE),
            }
        }
        let material = p.material.map_or(NO_MATERIAL, |i| i as u32);
        for c in m.corners() {
            b.add_triangle_with_material(c.map(|w| base + w), material);
        }
    }
    if has_normals {
        b.set_normals(normals);
    }
    for set in uvs {
        b.add_uv_set(set);
    }
    if has_colours {
        b.set_colors(colours);
    }
    b.build()
}
