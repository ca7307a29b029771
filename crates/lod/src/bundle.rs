//! The glTF bundle: every mesh node of a scene gets its lower levels as `MSFT_lod` nodes.
//!
//! For each scene mesh that a node instances, the mesh's primitives are merged into one mesh
//! (welded, with the glTF material as the per-triangle material, so that material borders are
//! seams the decimator keeps), a [`LodChain`] is built, and each level is split back into
//! one primitive per material. Then every node that instances the mesh becomes LOD0: its
//! `extensions.MSFT_lod.ids` lists new nodes (same transform, one per coarser level, not part
//! of the scene's node tree, so a loader without `MSFT_lod` shows LOD0 only) and its
//! `extras.MSFT_screencoverage` holds one threshold per level. A mesh node that also has
//! children keeps them and hands its mesh to a new child, so a lower level never replaces a
//! subtree. `MSFT_lod` is added to `extensionsUsed`, never to `extensionsRequired`.

use curvlod_decimate::{Guidance, Progress};
use curvlod_scene::{Node, Scene, SceneMesh, Transform};
use serde::Serialize;
use serde_json::{json, Value};

use crate::chain::{LevelSummary, RunSummary};
use crate::{LodChain, LodError, LodOptions};

/// The extension's name.
const MSFT_LOD: &str = "MSFT_lod";

/// What [`bundle`] made for one source mesh.
#[derive(Clone, Debug, Serialize)]
pub struct BundleReport {
    /// The source mesh's index in the input scene.
    pub mesh: usize,
    /// Its name, if any.
    pub name: Option<String>,
    /// The levels, finest first.
    pub levels: Vec<LevelSummary>,
    /// What the decimation run did, and what stopped it short of a level's target.
    pub run: RunSummary,
    /// Seconds in the decimation run.
    pub simplify_seconds: f64,
    /// Seconds rebuilding the levels from the collapse record.
    pub replay_seconds: f64,
    /// Seconds measuring the levels (summed over levels measured in parallel).
    pub measure_seconds: f64,
}

/// Gives the decimator's guidance for a source mesh (`None`: plain quadric error): called
/// with the mesh's index and its merged primitives.
pub type Importance<'a, E> =
    dyn FnMut(usize, &curvlod_mesh::Mesh) -> Result<Option<Guidance>, E> + 'a;

/// What [`bundle`] made: the scene with `MSFT_lod` nodes, a report per source mesh, and
/// where each source mesh's levels are, for writing levels one by one.
#[derive(Clone, Debug)]
pub struct Bundle {
    /// The input scene with every mesh node's lower levels attached through `MSFT_lod`.
    pub scene: Scene,
    /// One report per source mesh that got levels.
    pub reports: Vec<BundleReport>,
    /// Per source mesh: its index in the input scene and its levels' indices in
    /// [`Bundle::scene`]'s meshes, finest first.
    pub levels: Vec<(usize, Vec<usize>)>,
}

impl Bundle {
    /// The number of levels (the longest chain's).
    pub fn level_count(&self) -> usize {
        self.levels
            .iter()
            .map(|(_, ids)| ids.len())
            .max()
            .unwrap_or(0)
    }

    /// Level `k` alone, as a plain scene: `source` (the scene given to [`bundle`]) with every
    /// mesh replaced by its level `k` (or its coarsest level, for a shorter chain). No
    /// `MSFT_lod`: this is what `--split` writes.
    pub fn level(&self, source: &Scene, k: usize) -> Scene {
        let mut out = source.clone();
        for (m, ids) in &self.levels {
            if let Some(&id) = ids.get(k).or(ids.last()) {
                out.meshes[*m] = self.scene.meshes[id].clone();
            }
        }
        out
    }
}

/// Builds a chain for every mesh that a node of `scene` instances and returns the scene with
/// `MSFT_lod` nodes added, with one report per mesh. `importance(mesh_index, merged_mesh)`
/// gives each mesh's guidance for the decimator (`None` for plain QEM): guidance is per mesh,
/// so `options.simplify.guidance` must be `None` ([`LodError::GuidancePerMesh`] otherwise).
/// `progress` sees each decimation run, with [`Progress::item`] the scene mesh's index.
pub fn bundle<E: From<LodError>>(
    scene: &Scene,
    options: &LodOptions,
    importance: &mut Importance<E>,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Bundle, E> {
    if options.simplify.guidance.is_some() {
        return Err(E::from(LodError::GuidancePerMesh));
    }
    if let Some(n) = scene.nodes.iter().position(|n| !n.transform.is_finite()) {
        return Err(E::from(LodError::Node {
            node: n,
            message: "its transform is not finite (glTF holds only finite numbers)".into(),
        }));
    }
    let mut out = scene.clone();
    let used: Vec<usize> = {
        let mut m: Vec<usize> = scene.nodes.iter().filter_map(|n| n.mesh).collect();
        m.sort_unstable();
        m.dedup();
        m.retain(|&i| i < scene.meshes.len());
        m
    };
    // For each source mesh: the scene-mesh indices of its levels (finest first) and coverages.
    let mut lods: Vec<Option<(Vec<usize>, Vec<f32>)>> = vec![None; scene.meshes.len()];
    let mut reports = Vec::new();
    for &m in &used {
        let source = &scene.meshes[m];
        let merged = merge_mesh(source).map_err(|message| LodError::Scene { mesh: m, message })?;
        let mut opts = options.clone();
        opts.simplify.guidance = importance(m, &merged)?;
        let chain =
            LodChain::build(&merged, &opts, &|p| progress(p.on_item(m))).map_err(E::from)?;
        let mut ids = Vec::with_capacity(chain.levels.len());
        for (k, level) in chain.levels.iter().enumerate() {
            if k == 0 && level.target_triangles >= merged.triangle_count() {
                // LOD0 is the input: keep the source mesh as it was, primitives and all.
                ids.push(m);
                continue;
            }
            let split =
                Scene::from_mesh(&level.mesh, scene.materials.clone()).map_err(LodError::from)?;
            let mut lod = split
                .meshes
                .into_iter()
                .next()
                .expect("Scene::from_mesh makes one mesh");
            lod.name = Some(format!(
                "{}_LOD{k}",
                source.name.as_deref().unwrap_or("mesh")
            ));
            lod.extras = source.extras.clone();
            if k == 0 {
                out.meshes[m] = lod;
                ids.push(m);
            } else {
                out.meshes.push(lod);
                ids.push(out.meshes.len() - 1);
            }
        }
        reports.push(BundleReport {
            mesh: m,
            name: source.name.clone(),
            levels: chain.summaries(),
            run: RunSummary::of(&chain.report),
            simplify_seconds: chain.simplify_seconds,
            replay_seconds: chain.replay_seconds,
            measure_seconds: chain.reference_seconds
                + chain.levels.iter().map(|l| l.measure_seconds).sum::<f64>(),
        });
        lods[m] = Some((ids, chain.levels.iter().map(|l| l.coverage).collect()));
    }

    for n in 0..scene.nodes.len() {
        let Some(m) = scene.nodes[n].mesh else {
            continue;
        };
        let Some((ids, coverage)) = lods.get(m).and_then(|l| l.as_ref()) else {
            continue;
        };
        if ids.len() < 2 {
            continue;
        }
        // The node that carries LOD0: this one, or a new child when it has children.
        let lod0 = if scene.nodes[n].children.is_empty() {
            n
        } else {
            out.nodes.push(Node {
                name: scene.nodes[n].name.as_ref().map(|s| format!("{s}_mesh")),
                mesh: Some(m),
                ..Node::default()
            });
            let child = out.nodes.len() - 1;
            out.nodes[n].mesh = None;
            out.nodes[n].children.push(child);
            child
        };
        let transform = if lod0 == n {
            scene.nodes[n].transform
        } else {
            Transform::default()
        };
        let base = out.nodes[lod0]
            .name
            .clone()
            .unwrap_or_else(|| format!("node{n}"));
        let mut node_ids = Vec::with_capacity(ids.len() - 1);
        for (k, &mesh) in ids.iter().enumerate().skip(1) {
            out.nodes.push(Node {
                name: Some(format!("{base}_LOD{k}")),
                transform,
                mesh: Some(mesh),
                ..Node::default()
            });
            node_ids.push(out.nodes.len() - 1);
        }
        let node = &mut out.nodes[lod0];
        node.mesh = Some(ids[0]);
        insert(&mut node.extensions, MSFT_LOD, json!({ "ids": node_ids }));
        insert(&mut node.extras, "MSFT_screencoverage", json!(coverage));
    }
    if lods.iter().flatten().any(|(ids, _)| ids.len() > 1)
        && !out.extensions_used.iter().any(|e| e == MSFT_LOD)
    {
        out.extensions_used.push(MSFT_LOD.to_string());
    }
    let levels = lods
        .into_iter()
        .enumerate()
        .filter_map(|(m, l)| l.map(|(ids, _)| (m, ids)))
        .collect();
    Ok(Bundle {
        scene: out,
        reports,
        levels,
    })
}

/// Sets `key` in a JSON object held in `slot`, creating the object when there is none (an
/// `extras` that is not an object is kept under `"value"` rather than lost).
fn insert(slot: &mut Option<Value>, key: &str, value: Value) {
    let object = match slot.take() {
        Some(Value::Object(map)) => map,
        Some(other) => {
            let mut map = serde_json::Map::new();
            map.insert("value".into(), other);
            map
        }
        None => serde_json::Map::new(),
    };
    let mut object = object;
    object.insert(key.to_string(), value);
    *slot = Some(Value::Object(object));
}

/// A scene mesh's primitives merged into one welded mesh, material per triangle (the mesh a
/// chain is built from, and what a level is measured as).
pub fn merge_mesh(mesh: &SceneMesh) -> Result<curvlod_mesh::Mesh, String> {
    let single = Scene {
        nodes: vec![Node {
            mesh: Some(0),
            ..Node::default()
        }],
        roots: vec![0],
        meshes: vec![mesh.clone()],
        ..Scene::default()
    };
    single.merged_meshes().map_err(|e| e.to_string())
}
