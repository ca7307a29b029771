//! Reading an `MSFT_lod` chain back: each level of a bundle as a plain scene of its own.
//!
//! A node whose `extensions.MSFT_lod.ids` lists other nodes is LOD0; `ids[k - 1]` is its level
//! `k` (the chain's coarser levels, finest first). [`Scene::lod_level`] swaps every such node's
//! mesh (and transform) for its level's and keeps only what the scene's tree then reaches, so
//! that a viewer can show one level at a time without an `MSFT_lod` loader.

use serde_json::Value;

use crate::{Node, Scene};

/// The extension's name.
const MSFT_LOD: &str = "MSFT_lod";
/// The node `extras` key that holds one screen-coverage threshold per level.
const SCREEN_COVERAGE: &str = "MSFT_screencoverage";

impl Scene {
    /// The node's `MSFT_lod` level nodes, finest first, when it has any (indices outside the
    /// scene are dropped).
    fn lod_ids(&self, node: &Node) -> Vec<usize> {
        node.extensions
            .as_ref()
            .and_then(|e| e.get(MSFT_LOD))
            .and_then(|l| l.get("ids"))
            .and_then(Value::as_array)
            .map(|ids| {
                ids.iter()
                    .filter_map(Value::as_u64)
                    .map(|i| i as usize)
                    .filter(|&i| i < self.nodes.len())
                    .collect()
            })
            .unwrap_or_default()
    }

    /// The number of levels of the scene's `MSFT_lod` chains: one more than the longest list
    /// of level nodes (1 when the scene has none).
    pub fn lod_level_count(&self) -> usize {
        1 + self
            .nodes
            .iter()
            .map(|n| self.lod_ids(n).len())
            .max()
            .unwrap_or(0)
    }

    /// The screen-coverage thresholds (`extras.MSFT_screencoverage`) of the first node that
    /// has both `MSFT_lod` and thresholds, one per level.
    pub fn lod_coverage(&self) -> Option<Vec<f64>> {
        self.nodes
            .iter()
            .filter(|n| !self.lod_ids(n).is_empty())
            .find_map(|n| {
                let list = n.extras.as_ref()?.get(SCREEN_COVERAGE)?.as_array()?;
                list.iter().map(Value::as_f64).collect()
            })
    }

    /// Level `k` alone as a plain scene: every `MSFT_lod` node takes the mesh and transform of
    /// its level `k` node (its coarsest when its chain is shorter; itself for `k = 0`), loses
    /// the extension and its coverage, and only the nodes the roots reach and the meshes they
    /// use are kept (renumbered in order). `MSFT_lod` leaves `extensionsUsed`.
    pub fn lod_level(&self, k: usize) -> Scene {
        let mut out = self.clone();
        for (n, node) in self.nodes.iter().enumerate() {
            let ids = self.lod_ids(node);
            if ids.is_empty() {
                continue;
            }
            if k > 0 {
                let level = &self.nodes[ids[(k - 1).min(ids.len() - 1)]];
                out.nodes[n].mesh = level.mesh;
                out.nodes[n].transform = level.transform;
            }
            out.nodes[n].extensions = remove_key(out.nodes[n].extensions.take(), MSFT_LOD);
            out.nodes[n].extras = remove_key(out.nodes[n].extras.take(), SCREEN_COVERAGE);
        }
        out.extensions_used.retain(|e| e != MSFT_LOD);
        out.extensions_required.retain(|e| e != MSFT_LOD);
        out.compact();
        out
    }

    /// Keeps only the nodes reachable from the roots (each once, cycles cut) and the meshes
    /// they use, renumbered in first-seen order.
    fn compact(&mut self) {
        let mut node_map = vec![usize::MAX; self.nodes.len()];
        let mut order = Vec::new();
        let mut stack: Vec<usize> = self.roots.iter().rev().copied().collect();
        while let Some(n) = stack.pop() {
            if n >= self.nodes.len() || node_map[n] != usize::MAX {
                continue;
            }
            node_map[n] = order.len();
            order.push(n);
            stack.extend(self.nodes[n].children.iter().rev());
        }
        let mut mesh_map = vec![usize::MAX; self.meshes.len()];
        let mut meshes = Vec::new();
        let mut nodes = Vec::with_capacity(order.len());
        for &n in &order {
            let mut node = self.nodes[n].clone();
            node.children = node
                .children
                .iter()
                .filter(|&&c| c < node_map.len() && node_map[c] != usize::MAX)
                .map(|&c| node_map[c])
                .collect();
            node.mesh = node.mesh.filter(|&m| m < mesh_map.len()).map(|m| {
                if mesh_map[m] == usize::MAX {
                    mesh_map[m] = meshes.len();
                    meshes.push(self.meshes[m].clone());
                }
                mesh_map[m]
            });
            nodes.push(node);
        }
        self.roots = self
            .roots
            .iter()
            .filter(|&&r| r < node_map.len() && node_map[r] != usize::MAX)
            .map(|&r| node_map[r])
            .collect();
        self.roots.dedup();
        self.nodes = nodes;
        self.meshes = meshes;
    }
}

/// `slot` without `key`; `None` when the object is then empty.
fn remove_key(slot: Option<Value>, key: &str) -> Option<Value> {
    match slot {
        Some(Value::Object(mut map)) => {
            map.remove(key);
            (!map.is_empty()).then_some(Value::Object(map))
        }
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Primitive, SceneMesh, Transform};
    use curvlod_mesh::shapes;
    use serde_json::json;

    fn mesh(triangles: usize) -> SceneMesh {
        // A grid of `triangles` triangles (2 per cell, one row).
        let m = shapes::grid(triangles / 2, 1);
        assert_eq!(m.triangle_count(), triangles);
        SceneMesh {
            name: None,
            primitives: vec![Primitive {
                mesh: m,
                material: None,
            }],
            extras: None,
        }
    }

    /// Two mesh nodes under a root: one with three levels, one with two.
    fn bundle() -> Scene {
        let shifted = Transform::Trs {
            translation: [2.0, 0.0, 0.0],
            rotation: [0.0, 0.0, 0.0, 1.0],
            scale: [1.0; 3],
        };
        let node = |mesh, transform| Node {
            mesh: Some(mesh),
            transform,
            ..Node::default()
        };
        let mut a = node(0, Transform::default());
        a.extensions = Some(json!({ "MSFT_lod": { "ids": [3, 4] }, "OTHER": {} }));
        a.extras = Some(json!({ "MSFT_screencoverage": [0.5, 0.2, 0.0] }));
        let mut b = node(1, shifted);
        b.extensions = Some(json!({ "MSFT_lod": { "ids": [5] } }));
        Scene {
            nodes: vec![
                Node {
                    children: vec![1, 2],
                    ..Node::default()
                },
                a,
                b,
                node(2, Transform::default()),
                node(3, Transform::default()),
                node(4, shifted),
            ],
            roots: vec![0],
            meshes: vec![mesh(8), mesh(6), mesh(4), mesh(2), mesh(4)],
            extensions_used: vec!["MSFT_lod".into()],
            ..Scene::default()
        }
    }

    fn triangles(scene: &Scene) -> usize {
        scene.flatten().unwrap().triangle_count()
    }

    #[test]
    fn each_level_swaps_every_chain_and_keeps_only_what_it_shows() {
        let s = bundle();
        assert_eq!(s.lod_level_count(), 3);
        assert_eq!(s.lod_coverage(), Some(vec![0.5, 0.2, 0.0]));
        let expected = [8 + 6, 4 + 4, 2 + 4];
        for (k, &t) in expected.iter().enumerate() {
            let level = s.lod_level(k);
            assert_eq!(triangles(&level), t, "level {k}");
            assert_eq!(level.nodes.len(), 3, "the level nodes are dropped");
            assert_eq!(level.meshes.len(), 2, "only the shown meshes are kept");
            assert!(level.extensions_used.is_empty());
            assert_eq!(level.lod_level_count(), 1);
            assert_eq!(level.lod_coverage(), None);
            assert_eq!(level.nodes[1].extensions, Some(json!({ "OTHER": {} })));
            assert_eq!(level.nodes[2].extensions, None);
        }
        // Past the end, every chain shows its coarsest level.
        assert_eq!(triangles(&s.lod_level(7)), 2 + 4);
    }

    #[test]
    fn a_scene_without_msft_lod_is_its_own_only_level() {
        let mut s = bundle();
        for n in &mut s.nodes {
            n.extensions = None;
        }
        assert_eq!(s.lod_level_count(), 1);
        assert_eq!(triangles(&s.lod_level(0)), 8 + 6);
        assert_eq!(triangles(&s.lod_level(3)), 8 + 6);
    }

    #[test]
    fn malformed_ids_and_cycles_are_ignored() {
        let mut s = bundle();
        s.nodes[1].extensions = Some(json!({ "MSFT_lod": { "ids": [99, "x", 3] } }));
        s.nodes[3].children = vec![0];
        s.nodes[0].children.push(0);
        assert_eq!(s.lod_level_count(), 2);
        assert_eq!(triangles(&s.lod_level(1)), 4 + 4);
    }
}
