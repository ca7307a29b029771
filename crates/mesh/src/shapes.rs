//! Analytic shapes generated in code: the project's own test meshes and the built-in demo
//! model, so that nothing needs files. Every shape is closed and consistently oriented
//! (outward normals) unless its name says otherwise.

use std::f32::consts::TAU;

use glam::Vec3;

use crate::{Mesh, MeshBuilder};

fn build(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Mesh {
    let mut b = MeshBuilder::new();
    b.add_vertices(&positions);
    for t in triangles {
        b.add_triangle(t);
    }
    b.build()
        .expect("generated shapes have finite positions and valid indices")
}

/// A flat `n` × `m` grid of squares (two triangles each) on the unit square in the z = 0
/// plane, facing +z. Open: its border is one boundary loop.
pub fn grid(n: usize, m: usize) -> Mesh {
    let (n, m) = (n.max(1), m.max(1));
    let mut positions = Vec::with_capacity((n + 1) * (m + 1));
    for j in 0..=m {
        for i in 0..=n {
            positions.push(Vec3::new(i as f32 / n as f32, j as f32 / m as f32, 0.0));
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut triangles = Vec::with_capacity(2 * n * m);
    for j in 0..m {
        for i in 0..n {
            triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    build(positions, triangles)
}

/// A sphere of `radius` around the origin from a subdivided icosahedron (`subdivisions` = 0
/// is the icosahedron, each step quadruples the triangles: 20·4^s).
pub fn icosphere(radius: f32, subdivisions: u32) -> Mesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut positions: Vec<Vec3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|&p| Vec3::from_array(p).normalize())
    .collect();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut midpoints = std::collections::HashMap::new();
        let mut mid = |a: u32, b: u32, positions: &mut Vec<Vec3>| -> u32 {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let p = (positions[a as usize] + positions[b as usize]).normalize();
                positions.push(p);
                (positions.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(triangles.len() * 4);
        for [a, b, c] in triangles {
            let ab = mid(a, b, &mut positions);
            let bc = mid(b, c, &mut positions);
            let ca = mid(c, a, &mut positions);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        triangles = next;
    }
    for p in &mut positions {
        *p *= radius;
    }
    build(positions, triangles)
}

/// A torus around the z axis: tube centre at distance `major` from the axis, tube radius
/// `minor`, `rings` segments around the axis and `sides` around the tube. Genus 1.
pub fn torus(major: f32, minor: f32, rings: usize, sides: usize) -> Mesh {
    let (rings, sides) = (rings.max(3), sides.max(3));
    let mut positions = Vec::with_capacity(rings * sides);
    for i in 0..rings {
        let u = TAU * i as f32 / rings as f32;
        for j in 0..sides {
            let v = TAU * j as f32 / sides as f32;
            let r = major + minor * v.cos();
            positions.push(Vec3::new(r * u.cos(), r * u.sin(), minor * v.sin()));
        }
    }
    let id = |i: usize, j: usize| ((i % rings) * sides + j % sides) as u32;
    let mut triangles = Vec::with_capacity(2 * rings * sides);
    for i in 0..rings {
        for j in 0..sides {
            triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    build(positions, triangles)
}

/// A surface of revolution around the z axis through the profile `radius(z)` sampled at
/// `stacks + 1` heights from `z0` to `z1`, closed by flat fans at both ends when the radius
/// there is positive. `slices` segments around the axis.
pub fn revolution(
    radius: impl Fn(f32) -> f32,
    z0: f32,
    z1: f32,
    stacks: usize,
    slices: usize,
) -> Mesh {
    let (stacks, slices) = (stacks.max(1), slices.max(3));
    let mut positions = Vec::new();
    for k in 0..=stacks {
        let z = z0 + (z1 - z0) * k as f32 / stacks as f32;
        let r = radius(z);
        for s in 0..slices {
            let a = TAU * s as f32 / slices as f32;
            positions.push(Vec3::new(r * a.cos(), r * a.sin(), z));
        }
    }
    let id = |k: usize, s: usize| (k * slices + s % slices) as u32;
    let mut triangles = Vec::new();
    for k in 0..stacks {
        for s in 0..slices {
            triangles.push([id(k, s), id(k, s + 1), id(k + 1, s + 1)]);
            triangles.push([id(k, s), id(k + 1, s + 1), id(k + 1, s)]);
        }
    }
    for (k, z, outward) in [(0, z0, false), (stacks, z1, true)] {
        if radius(z) > 0.0 {
            positions.push(Vec3::new(0.0, 0.0, z));
            let c = (positions.len() - 1) as u32;
            for s in 0..slices {
                let (a, b) = (id(k, s), id(k, s + 1));
                triangles.push(if outward { [c, a, b] } else { [c, b, a] });
            }
        }
    }
    build(positions, triangles)
}

/// The shapes `parts` side by side as one mesh of several components (positions and triangles
/// only: their attributes are dropped).
pub fn disjoint(parts: &[&Mesh]) -> Mesh {
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for part in parts {
        let offset = positions.len() as u32;
        positions.extend_from_slice(part.positions());
        triangles.extend(part.triangles().iter().map(|t| t.map(|v| v + offset)));
    }
    build(positions, triangles)
}

/// A closed cylinder of `radius` and `height` around the z axis, centred at the origin.
pub fn cylinder(radius: f32, height: f32, stacks: usize, slices: usize) -> Mesh {
    revolution(|_| radius, -height / 2.0, height / 2.0, stacks, slices)
}

/// An axis-aligned cube with side `size` centred at the origin, each face an `n` × `n` grid.
pub fn cube(size: f32, n: usize) -> Mesh {
    let n = n.max(1);
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    // Each face: a normal axis and sign, and two in-plane axes ordered so the grid faces out.
    let faces: [(Vec3, Vec3, Vec3); 6] = [
        (Vec3::X, Vec3::Y, Vec3::Z),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::Z, Vec3::X),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::Y, Vec3::X),
    ];
    for (normal, u, v) in faces {
        let base = positions.len() as u32;
        for j in 0..=n {
            for i in 0..=n {
                let s = i as f32 / n as f32 - 0.5;
                let t = j as f32 / n as f32 - 0.5;
                positions.push((normal * 0.5 + u * s + v * t) * size);
            }
        }
        let id = |i: usize, j: usize| base + (j * (n + 1) + i) as u32;
        for j in 0..n {
            for i in 0..n {
                triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
    }
    build(positions, triangles)
}

/// The built-in demo model: a sphere of radius 0.5 with smooth bumps of several sizes, cut
/// flat at z = −0.3 (a sharp circular crease and a planar base), `subdivisions` levels of
/// icosphere detail (5 gives 20 480 triangles before the cut). Organic, with sharp and smooth
/// regions, so that curvature guidance has something to see.
pub fn bumpy_blob(subdivisions: u32) -> Mesh {
    let sphere = icosphere(1.0, subdivisions);
    // Bumps: (direction, angular width, height). Fixed so that the model is the same everywhere.
    let bumps: [(Vec3, f32, f32); 7] = [
        (Vec3::new(0.3, 0.8, 0.5), 0.35, 0.12),
        (Vec3::new(-0.7, 0.2, 0.6), 0.25, 0.08),
        (Vec3::new(0.6, -0.6, 0.3), 0.5, 0.10),
        (Vec3::new(-0.2, -0.9, 0.1), 0.18, 0.06),
        (Vec3::new(0.1, 0.1, 1.0), 0.3, -0.07),
        (Vec3::new(-0.8, -0.3, -0.2), 0.4, 0.09),
        (Vec3::new(0.9, 0.3, -0.1), 0.15, 0.05),
    ];
    let cut = -0.3;
    let positions: Vec<Vec3> = sphere
        .positions()
        .iter()
        .map(|&d| {
            let mut r = 0.5;
            for (dir, width, height) in bumps {
                let angle = d.dot(dir.normalize()).clamp(-1.0, 1.0).acos();
                r += height * 0.5 * (-(angle / width).powi(2)).exp();
            }
            // A gentle ripple adds fine detail that plain QEM tends to wash out.
            r += 0.008 * (12.0 * d.x).sin() * (12.0 * d.y).sin();
            let mut p = d * r;
            if p.z < cut {
                p.z = cut;
            }
            p
        })
        .collect();
    build(positions, sphere.triangles().to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_have_the_topology_their_names_promise() {
        for (name, mesh, genus) in [
            ("icosphere", icosphere(1.0, 2), 0),
            ("torus", torus(1.0, 0.3, 24, 12), 1),
            ("cylinder", cylinder(0.3, 1.0, 4, 16), 0),
            ("cube", cube(1.0, 3), 0),
            ("blob", bumpy_blob(3), 0),
        ] {
            let r = mesh.topology_report();
            assert!(r.watertight, "{name} is not watertight: {r:?}");
            assert_eq!(r.genus, Some(genus), "{name}");
            assert_eq!(r.misoriented_edges, 0, "{name}");
        }
        let g = grid(4, 3).topology_report();
        assert_eq!(
            (g.triangles, g.boundary_edges, g.boundary_loops),
            (24, 14, 1)
        );
    }

    #[test]
    fn shapes_face_outward() {
        for mesh in [
            icosphere(1.0, 1),
            cube(2.0, 2),
            cylinder(0.5, 1.0, 2, 12),
            torus(1.0, 0.3, 12, 8),
        ] {
            // The divergence theorem: the signed volume of an outward-facing closed mesh is positive.
            let volume: f64 = (0..mesh.triangle_count())
                .map(|t| {
                    let [a, b, c] = mesh.triangle_positions(t).map(|p| p.as_dvec3());
                    a.dot(b.cross(c)) / 6.0
                })
                .sum();
            assert!(volume > 0.0);
        }
    }
}
