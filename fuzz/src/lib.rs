//! What the fuzz targets share: reading with the checks every successful read must pass, and
//! arbitrary triangle soups, decimator options, curvature options and scenes built from the
//! fuzzer's bytes.
//!
//! Inputs are kept small on purpose (libFuzzer's default `-max_len` is 4096 bytes and soups
//! are capped below): a crash or a slow input of a few hundred triangles is one a user can hit
//! on a million, and a small input runs thousands of times a second.

use std::path::Path;

use arbitrary::{Arbitrary, Result, Unstructured};
use curvlod_decimate::{
    AttributeWeights, Engine, Guidance, GuidanceForm, Seams, SimplifyOptions, Target,
};
use curvlod_mesh::{Mesh, MeshBuilder, Vec2, Vec3, Vec4, Weld};

/// Reads `data` as the file `name` (its extension picks the reader). A successful read must
/// give a mesh with triangles that writes to GLB and reads back with as many triangles.
pub fn read_and_check(name: &str, data: &[u8]) {
    let Ok(model) = curvlod_io::read_bytes(name, data) else {
        return;
    };
    let triangles = model.mesh.triangle_count();
    assert!(triangles > 0, "a read model has triangles");
    let (scene, _warnings) =
        curvlod_io::scene_of(&model, Path::new(".")).expect("a read model has a scene");
    let glb = curvlod_io::glb_bytes(&scene);
    let back = curvlod_io::read_bytes("back.glb", &glb).expect("the written GLB reads back");
    assert_eq!(
        back.mesh.triangle_count(),
        scene.flatten().expect("flattens").triangle_count(),
        "the written GLB has the scene's triangles"
    );
}

/// At most this many vertices and triangles in a soup.
pub const MAX_SOUP: usize = 400;

/// A coordinate: mostly on a coarse lattice, so that coincident, collinear and coplanar
/// vertices (the degenerate cases) are common; sometimes any finite float.
fn coordinate(u: &mut Unstructured) -> Result<f32> {
    Ok(if u.ratio(7u8, 8u8)? {
        f32::from(i8::arbitrary(u)?) / 8.0
    } else {
        let x = f32::arbitrary(u)?;
        if x.is_finite() {
            x
        } else {
            0.0
        }
    })
}

fn vec3(u: &mut Unstructured) -> Result<Vec3> {
    Ok(Vec3::new(coordinate(u)?, coordinate(u)?, coordinate(u)?))
}

/// Any float at all, NaN and infinities included: options must be checked, not trusted.
fn any_f32(u: &mut Unstructured) -> Result<f32> {
    f32::arbitrary(u)
}

/// A float that is mostly in a sensible range and sometimes anything.
fn mostly(u: &mut Unstructured, lo: f32, hi: f32) -> Result<f32> {
    if u.ratio(15u8, 16u8)? {
        let t = f32::from(u8::arbitrary(u)?) / 255.0;
        Ok(lo + t * (hi - lo))
    } else {
        any_f32(u)
    }
}

/// An arbitrary triangle soup with optional normals, UV sets, colours and materials, welded
/// as a reader would weld it.
pub fn soup(u: &mut Unstructured) -> Result<Mesh> {
    let vertices = u.int_in_range(1..=MAX_SOUP)?;
    let mut b = MeshBuilder::new().weld(match u.int_in_range(0..=2u8)? {
        0 => Weld::Exact,
        1 => Weld::None,
        _ => Weld::Epsilon(mostly(u, 0.0, 0.5)?.abs()),
    });
    for _ in 0..vertices {
        b.add_vertex(vec3(u)?);
    }
    if bool::arbitrary(u)? {
        let normals = (0..vertices).map(|_| vec3(u)).collect::<Result<_>>()?;
        b.set_normals(normals);
    }
    for _ in 0..u.int_in_range(0..=2u8)? {
        let uv = (0..vertices)
            .map(|_| Ok(Vec2::new(coordinate(u)?, coordinate(u)?)))
            .collect::<Result<_>>()?;
        b.add_uv_set(uv);
    }
    if bool::arbitrary(u)? {
        let colours = (0..vertices)
            .map(|_| {
                Ok(Vec4::new(
                    coordinate(u)?,
                    coordinate(u)?,
                    coordinate(u)?,
                    1.0,
                ))
            })
            .collect::<Result<_>>()?;
        b.set_colors(colours);
    }
    let triangles = u.int_in_range(1..=MAX_SOUP)?;
    let materials = bool::arbitrary(u)?;
    for _ in 0..triangles {
        let mut corner = || -> Result<u32> { Ok(u.int_in_range(0..=vertices as u32 - 1)?) };
        let t = [corner()?, corner()?, corner()?];
        if materials {
            b.add_triangle_with_material(t, u.int_in_range(0..=3u32)?);
        } else {
            b.add_triangle(t);
        }
    }
    // An input the builder refuses is not interesting to the algorithms.
    b.build().map_err(|_| arbitrary::Error::IncorrectFormat)
}

/// Arbitrary decimator options for `mesh`, every field reachable, out-of-range values included.
pub fn simplify_options(u: &mut Unstructured, mesh: &Mesh) -> Result<SimplifyOptions> {
    let positions = mesh.vertex_count();
    let target = if bool::arbitrary(u)? {
        Target::Ratio(mostly(u, 0.0, 1.0)?)
    } else {
        Target::Triangles(u.int_in_range(0..=mesh.triangle_count() + 2)?)
    };
    let importance = match u.int_in_range(0..=3u8)? {
        0 => Vec::new(),
        // One value per position, as the options require.
        1 | 2 => (0..positions)
            .map(|_| mostly(u, 0.0, 1.0))
            .collect::<Result<_>>()?,
        // Any length.
        _ => (0..u.int_in_range(0..=positions + 1)?)
            .map(|_| any_f32(u))
            .collect::<Result<_>>()?,
    };
    let max_error = if bool::arbitrary(u)? {
        Some(mostly(u, 0.0, 0.2)?)
    } else {
        None
    };
    let boundary_weight = mostly(u, 0.0, 100.0)?;
    let lock_border = bool::arbitrary(u)?;
    let locked_vertices = (0..u.int_in_range(0..=4u8)?)
        .map(|_| u.int_in_range(0..=positions as u32))
        .collect::<Result<_>>()?;
    let attributes = bool::arbitrary(u)?;
    let attribute_weights = AttributeWeights::default()
        .with_normal(mostly(u, 0.0, 10.0)?)
        .with_uv(mostly(u, 0.0, 10.0)?)
        .with_color(mostly(u, 0.0, 10.0)?);
    let max_normal_change_degrees = mostly(u, 0.0, 180.0)?;
    let min_quality = mostly(u, 0.0, 1.0)?;
    let weight = mostly(u, 0.0, 20.0)?;
    // No guidance, or a weight with the importance drawn above (whatever its length) and any
    // form.
    let guidance = if bool::arbitrary(u)? {
        let form = match u.int_in_range(0..=2u8)? {
            0 => GuidanceForm::Cost,
            1 => GuidanceForm::Quadric,
            _ => GuidanceForm::Placement,
        };
        Some(Guidance::new(weight, importance).with_form(form))
    } else {
        None
    };
    let engine = if bool::arbitrary(u)? {
        Engine::Passes
    } else {
        Engine::Greedy
    };
    let seams = match u.int_in_range(0..=2u8)? {
        0 => Seams::Strict,
        1 => Seams::Permissive,
        _ => Seams::Auto,
    };
    Ok(SimplifyOptions::default()
        .with_target(target)
        .with_max_error(max_error)
        .with_boundary_weight(boundary_weight)
        .with_lock_border(lock_border)
        .with_locked_vertices(locked_vertices)
        .with_attributes(attributes)
        .with_attribute_weights(attribute_weights)
        .with_max_normal_change_degrees(max_normal_change_degrees)
        .with_min_quality(min_quality)
        .with_guidance(guidance)
        .with_engine(engine)
        .with_seams(seams))
}

/// Arbitrary curvature radii and options: radii and weights out of range included; the octree
/// depth at most `max_depth` (see the curvature target for why).
pub fn curvature_options(
    u: &mut Unstructured,
    max_depth: u32,
) -> Result<(Vec<f64>, curvlod_curvature::ControlSphereOptions)> {
    use curvlod_curvature::{ControlSphereOptions, PlaneFit, PointPlacement};
    let radii = (0..u.int_in_range(0..=3u8)?)
        .map(|_| Ok(f64::from(mostly(u, 0.02, 1.5)?)))
        .collect::<Result<_>>()?;
    let w1 = f64::from(mostly(u, 0.0, 2.0)?);
    let w2 = f64::from(mostly(u, 0.0, 2.0)?);
    let points = if bool::arbitrary(u)? {
        PointPlacement::Surface
    } else {
        PointPlacement::Centers
    };
    let depth = if u.ratio(1u8, 4u8)? {
        Some(u.int_in_range(0..=max_depth + 1)?)
    } else {
        None
    };
    let cells_per_radius = f64::from(mostly(u, 1.0, 12.0)?);
    let fit = match u.int_in_range(0..=2u8)? {
        0 => PlaneFit::Centroid,
        1 => PlaneFit::ThroughVertex,
        _ => PlaneFit::NormalEquations,
    };
    let exact = u.ratio(1u8, 4u8)?;
    let absolute = u.ratio(1u8, 8u8)?;
    // Mostly the default budget; sometimes a small one, to reach the coarsening.
    let max_voxels = if !u.is_empty() && u.ratio(1u8, 4u8)? {
        Some(u64::from(u.int_in_range(1..=100_000u32)?))
    } else {
        None
    };
    let options = ControlSphereOptions::default()
        .with_w1(w1)
        .with_w2(w2)
        .with_points(points)
        .with_depth(depth)
        .with_cells_per_radius(cells_per_radius)
        .with_fit(fit)
        .with_exact(exact)
        .with_absolute(absolute)
        .with_max_voxels(max_voxels);
    Ok((radii, options))
}

fn transform(u: &mut Unstructured) -> Result<curvlod_io::Transform> {
    use curvlod_io::Transform;
    Ok(match u.int_in_range(0..=2u8)? {
        0 => Transform::default(),
        1 => Transform::Trs {
            translation: [coordinate(u)?, coordinate(u)?, coordinate(u)?],
            rotation: [
                mostly(u, -1.0, 1.0)?,
                mostly(u, -1.0, 1.0)?,
                mostly(u, -1.0, 1.0)?,
                mostly(u, -1.0, 1.0)?,
            ],
            scale: [
                mostly(u, -4.0, 4.0)?,
                mostly(u, -4.0, 4.0)?,
                mostly(u, -4.0, 4.0)?,
            ],
        },
        _ => {
            let mut m = [0.0; 16];
            for x in &mut m {
                *x = mostly(u, -2.0, 2.0)?;
            }
            Transform::Matrix(m)
        }
    })
}

/// An arbitrary scene: a few meshes of a few primitives, nodes with arbitrary transforms,
/// children (cycles included) and roots.
pub fn scene(u: &mut Unstructured) -> Result<curvlod_io::Scene> {
    use curvlod_io::{Node, Primitive, Scene, SceneMesh};
    let meshes = (0..u.int_in_range(0..=3u8)?)
        .map(|_| {
            let primitives = (0..u.int_in_range(0..=2u8)?)
                .map(|_| {
                    Ok(Primitive {
                        mesh: soup(u)?,
                        material: if bool::arbitrary(u)? {
                            Some(u.int_in_range(0..=1usize)?)
                        } else {
                            None
                        },
                    })
                })
                .collect::<Result<_>>()?;
            Ok(SceneMesh {
                name: None,
                primitives,
                extras: None,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let n_nodes = u.int_in_range(0..=6usize)?;
    let nodes = (0..n_nodes)
        .map(|_| {
            Ok(Node {
                transform: transform(u)?,
                // Indices in range, as a reader (which validates them) makes them; cycles and
                // nodes shared by several parents stay possible.
                mesh: if u.ratio(3u8, 4u8)? && !meshes.is_empty() {
                    Some(u.int_in_range(0..=meshes.len() - 1)?)
                } else {
                    None
                },
                children: (0..u.int_in_range(0..=2u8)?)
                    .map(|_| u.int_in_range(0..=n_nodes - 1))
                    .collect::<Result<_>>()?,
                ..Node::default()
            })
        })
        .collect::<Result<_>>()?;
    let roots = (0..if n_nodes == 0 {
        0
    } else {
        u.int_in_range(0..=3u8)?
    })
        .map(|_| u.int_in_range(0..=n_nodes - 1))
        .collect::<Result<_>>()?;
    // Two materials, so that every primitive's material index (0 or 1) is valid, as every
    // reader makes it.
    let materials = (0..2)
        .map(|k| serde_json::json!({ "name": format!("m{k}") }))
        .collect();
    Ok(Scene {
        nodes,
        roots,
        meshes,
        materials,
        ..Scene::default()
    })
}
