//! `curvlod info`: what a mesh file holds.

use std::path::PathBuf;

use serde::Serialize;

use crate::input;

/// Report format, size, attributes and topology of a mesh file.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  curvlod info bunny.ply\n  curvlod info scene.glb --json\n  curvlod info builtin:torus"
)]
pub struct Args {
    /// The mesh file (OBJ, PLY, STL, OFF, glTF, GLB) or a built-in shape (`builtin:blob`, ...).
    pub input: PathBuf,
    /// Print machine-readable JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Everything `info` reports, as printed with `--json`.
#[derive(Serialize)]
struct Info {
    file: String,
    format: String,
    vertices: usize,
    triangles: usize,
    unique_positions: usize,
    normals: bool,
    uv_sets: usize,
    colors: bool,
    scalars: Vec<String>,
    materials: Vec<String>,
    bbox_min: [f32; 3],
    bbox_max: [f32; 3],
    bbox_diagonal: f32,
    edges: usize,
    boundary_edges: usize,
    boundary_loops: usize,
    nonmanifold_edges: usize,
    nonmanifold_vertices: usize,
    degenerate_faces: usize,
    duplicate_faces: usize,
    misoriented_edges: usize,
    unreferenced_vertices: usize,
    components: usize,
    euler_characteristic: i64,
    genus: Option<i64>,
    watertight: bool,
    /// The fewest triangles a mesh of this topology can have (every component, hole and
    /// handle kept): how far simplification can go at most.
    triangle_floor: usize,
    /// For glTF: the scene around the meshes.
    scene: Option<SceneInfo>,
}

/// What a glTF scene holds besides geometry.
#[derive(Serialize)]
struct SceneInfo {
    nodes: usize,
    meshes: usize,
    primitives: usize,
    /// Mesh instances the node tree places (the counts above take each mesh once).
    instances: usize,
    materials: usize,
    textures: usize,
    images: usize,
    extensions_used: Vec<String>,
}

pub fn run(_ctx: &super::Context, args: Args) -> anyhow::Result<()> {
    let model = input::load(&args.input)?;
    // A glTF scene is counted mesh by mesh, each once in its own space, as the file stores
    // it: the instances a node tree places would double every shared edge and vertex.
    let stored = match &model.scene {
        Some(scene) => Some(
            scene
                .merged_meshes()
                .map_err(|e| anyhow::anyhow!("{}: {e}", args.input.display()))?,
        ),
        None => None,
    };
    let mesh = stored.as_ref().unwrap_or(&model.mesh);
    let topo = mesh.topology_report();
    let bbox = mesh
        .bounding_box()
        .expect("a model that was read has triangles, hence positions");
    let attrs = mesh.attributes();
    let info = Info {
        file: args.input.display().to_string(),
        format: if input::is_builtin(&args.input) {
            "built-in shape".to_string()
        } else {
            model.format.to_string()
        },
        vertices: mesh.wedge_count(),
        triangles: topo.triangles,
        unique_positions: topo.unique_positions,
        normals: attrs.normals.is_some(),
        uv_sets: attrs.uvs.len(),
        colors: attrs.colors.is_some(),
        scalars: mesh.scalars().iter().map(|s| s.name.clone()).collect(),
        materials: model.materials.iter().map(|m| m.name.clone()).collect(),
        bbox_min: bbox.min.to_array(),
        bbox_max: bbox.max.to_array(),
        bbox_diagonal: bbox.diagonal(),
        edges: topo.edges,
        boundary_edges: topo.boundary_edges,
        boundary_loops: topo.boundary_loops,
        nonmanifold_edges: topo.nonmanifold_edges,
        nonmanifold_vertices: topo.nonmanifold_vertices,
        degenerate_faces: topo.degenerate_faces,
        duplicate_faces: topo.duplicate_faces,
        misoriented_edges: topo.misoriented_edges,
        unreferenced_vertices: topo.unreferenced_vertices,
        components: topo.components,
        euler_characteristic: topo.euler_characteristic,
        genus: topo.genus,
        watertight: topo.watertight,
        triangle_floor: mesh.triangle_floor().triangles,
        scene: model.scene.as_ref().map(|s| SceneInfo {
            nodes: s.nodes.len(),
            meshes: s.meshes.len(),
            primitives: s.meshes.iter().map(|m| m.primitives.len()).sum(),
            instances: s.instances().len(),
            materials: s.materials.len(),
            textures: s.textures.len(),
            images: s.images.len(),
            extensions_used: s.extensions_used.clone(),
        }),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&info)?);
        return Ok(());
    }
    let yes_no = |b: bool| if b { "yes" } else { "no" };
    let list = |v: &[String]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    let f3 = |v: [f32; 3]| format!("({:.6}, {:.6}, {:.6})", v[0], v[1], v[2]);
    let rows: Vec<(&str, String)> = vec![
        ("file", info.file.clone()),
        ("format", info.format.clone()),
        ("vertices (file)", info.vertices.to_string()),
        ("unique positions", info.unique_positions.to_string()),
        ("triangles", info.triangles.to_string()),
        ("normals", yes_no(info.normals).to_string()),
        ("uv sets", info.uv_sets.to_string()),
        ("colours", yes_no(info.colors).to_string()),
        ("vertex scalars", list(&info.scalars)),
        ("materials", list(&info.materials)),
        ("bbox min", f3(info.bbox_min)),
        ("bbox max", f3(info.bbox_max)),
        ("bbox diagonal", format!("{:.6}", info.bbox_diagonal)),
        ("edges", info.edges.to_string()),
        ("boundary edges", info.boundary_edges.to_string()),
        ("boundary loops", info.boundary_loops.to_string()),
        ("non-manifold edges", info.nonmanifold_edges.to_string()),
        (
            "non-manifold vertices",
            info.nonmanifold_vertices.to_string(),
        ),
        ("degenerate faces", info.degenerate_faces.to_string()),
        ("duplicate faces", info.duplicate_faces.to_string()),
        ("misoriented edges", info.misoriented_edges.to_string()),
        (
            "unreferenced vertices",
            info.unreferenced_vertices.to_string(),
        ),
        ("components", info.components.to_string()),
        (
            "euler characteristic",
            info.euler_characteristic.to_string(),
        ),
        (
            "genus",
            info.genus.map_or(
                "- (not a closed oriented manifold of one piece)".into(),
                |g| g.to_string(),
            ),
        ),
        ("watertight", yes_no(info.watertight).to_string()),
        (
            "triangle floor",
            format!(
                "{} (the fewest triangles for these components, holes and handles)",
                info.triangle_floor
            ),
        ),
    ];
    for (k, v) in rows {
        println!("{k:<22} {v}");
    }
    if let Some(s) = &info.scene {
        println!(
            "{:<22} {} nodes, {} meshes, {} primitives, {} instances, {} materials, {} textures, {} images",
            "glTF scene", s.nodes, s.meshes, s.primitives, s.instances, s.materials, s.textures, s.images
        );
        if !s.extensions_used.is_empty() {
            println!("{:<22} {}", "extensions used", s.extensions_used.join(", "));
        }
    }
    Ok(())
}
