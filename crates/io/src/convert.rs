//! A glTF scene for any model: the glTF scene itself, or one node holding the mesh with its
//! OBJ materials (textures loaded from beside the file) or a default material.

use std::path::Path;

use serde_json::{json, Value};

use crate::model::{Material, Model};
use curvlod_scene::{Image, Scene, Texture};

/// The base colour of the material given to models that name none: a light neutral grey.
const DEFAULT_BASE_COLOR: [f32; 4] = [0.8, 0.8, 0.8, 1.0];

/// The scene to write `model` back as glTF. A glTF model keeps its own scene (nodes,
/// materials, textures). Any other model becomes one node holding [`Model::mesh`]: with its
/// OBJ materials, each diffuse texture read from `base_dir` (the input file's folder) and
/// embedded when it is a PNG or JPEG there, or with one default material when the file names
/// none. Returns the scene and the textures that could not be embedded, as warnings.
pub fn scene_of(
    model: &Model,
    base_dir: &Path,
) -> Result<(Scene, Vec<String>), curvlod_mesh::MeshError> {
    if let Some(scene) = &model.scene {
        return Ok((scene.clone(), Vec::new()));
    }
    let mut warnings = Vec::new();
    let mut images = Vec::new();
    let mut textures = Vec::new();
    let materials: Vec<Value> = if model.materials.is_empty() {
        vec![json!({
            "name": "default",
            "pbrMetallicRoughness": {
                "baseColorFactor": DEFAULT_BASE_COLOR,
                "metallicFactor": 0.0,
                "roughnessFactor": 0.8,
            },
            "doubleSided": open_surface(model),
        })]
    } else {
        model
            .materials
            .iter()
            .map(|m| {
                let texture =
                    m.diffuse_texture
                        .as_ref()
                        .and_then(|t| match load_image(base_dir, t) {
                            Ok(image) => {
                                images.push(image);
                                textures.push(Texture {
                                    source: Some(images.len() - 1),
                                    ..Texture::default()
                                });
                                Some(textures.len() - 1)
                            }
                            Err(why) => {
                                warnings.push(format!(
                                    "material {}: texture {t} not embedded: {why}",
                                    m.name
                                ));
                                None
                            }
                        });
                material_json(m, texture)
            })
            .collect()
    };
    let mut scene = Scene::from_mesh(&model.mesh, materials)?;
    scene.images = images;
    scene.textures = textures;
    Ok((scene, warnings))
}

/// An open mesh shows its back faces, so it gets a double-sided default material.
fn open_surface(model: &Model) -> bool {
    model.mesh.topology_report().boundary_edges > 0
}

/// An OBJ/MTL material as a glTF metallic-roughness material. The Phong exponent `Ns` maps to
/// roughness through the usual Blinn-Phong to GGX match, α = √(2 / (Ns + 2)) with
/// roughness = √α; without `Ns`, a matte 0.8.
fn material_json(m: &Material, texture: Option<usize>) -> Value {
    let [r, g, b] = m.diffuse.unwrap_or([
        DEFAULT_BASE_COLOR[0],
        DEFAULT_BASE_COLOR[1],
        DEFAULT_BASE_COLOR[2],
    ]);
    let alpha = m.opacity.unwrap_or(1.0).clamp(0.0, 1.0);
    let roughness = m
        .shininess
        .map_or(0.8, |ns| (2.0 / (ns.max(0.0) + 2.0)).sqrt().sqrt());
    let mut pbr = json!({
        "baseColorFactor": [r, g, b, alpha],
        "metallicFactor": 0.0,
        "roughnessFactor": roughness,
    });
    if let Some(index) = texture {
        pbr["baseColorTexture"] = json!({ "index": index });
    }
    let mut out = json!({ "name": m.name, "pbrMetallicRoughness": pbr });
    if alpha < 1.0 {
        out["alphaMode"] = json!("BLEND");
    }
    out
}

/// Reads an image beside the model; glTF carries PNG and JPEG only.
fn load_image(base_dir: &Path, file: &str) -> Result<Image, String> {
    let path = base_dir.join(file.replace('\\', "/"));
    let data = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mime_type = if data.starts_with(b"\x89PNG\r\n\x1a\n") {
        "image/png"
    } else if data.starts_with(&[0xFF, 0xD8, 0xFF]) {
        "image/jpeg"
    } else {
        return Err(format!("{} is neither PNG nor JPEG", path.display()));
    };
    Ok(Image {
        name: Path::new(file)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned()),
        mime_type: mime_type.to_string(),
        data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Format;
    use curvlod_mesh::shapes;

    #[test]
    fn a_plain_mesh_gets_one_default_material() {
        let model = Model::from_mesh(Format::Off, shapes::icosphere(1.0, 1));
        let (scene, warnings) = scene_of(&model, Path::new(".")).unwrap();
        assert!(warnings.is_empty());
        assert_eq!(scene.materials.len(), 1);
        assert_eq!(scene.materials[0]["doubleSided"], json!(false));
        assert_eq!(scene.meshes[0].primitives[0].material, Some(0));
    }

    #[test]
    fn obj_materials_become_gltf_materials_and_textures_are_embedded() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("wood.png"), b"\x89PNG\r\n\x1a\nrest").unwrap();
        let mut model = Model::from_mesh(Format::Obj, shapes::grid(2, 2));
        model.materials = vec![
            Material {
                name: "wood".into(),
                diffuse: Some([0.5, 0.25, 0.0]),
                shininess: Some(0.0),
                diffuse_texture: Some("wood.png".into()),
                ..Material::default()
            },
            Material {
                name: "glass".into(),
                opacity: Some(0.5),
                diffuse_texture: Some("missing.jpg".into()),
                ..Material::default()
            },
        ];
        let (scene, warnings) = scene_of(&model, dir.path()).unwrap();
        assert_eq!(scene.images.len(), 1);
        assert_eq!(scene.images[0].mime_type, "image/png");
        let wood = &scene.materials[0]["pbrMetallicRoughness"];
        assert_eq!(wood["baseColorTexture"]["index"], json!(0));
        assert_eq!(wood["roughnessFactor"], json!(1.0));
        assert_eq!(scene.materials[1]["alphaMode"], json!("BLEND"));
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(warnings[0].contains("missing.jpg"));
    }
}
