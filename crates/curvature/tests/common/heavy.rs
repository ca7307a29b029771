//! Meshes whose voxelization is heavy for their size, shared by the tests, the benchmark and
//! `time_curvature` (tools/harness) (included with `#[path]`).

// Each includer uses only some of these.
#![allow(dead_code)]
use curvlod_mesh::{Mesh, Vec3};

/// A lattice of internal faces: every face of an n × n × n grid of unit cubes, each square
/// two triangles (6 n² (n + 1) triangles; n = 25 gives 97 500). Its area is 3 (n + 1) times
/// its bounding box's side squared, so at a fixed radius its voxels grow like n while its
/// triangles grow like n³.
pub fn lattice(n: u32) -> Mesh {
    let side = n + 1;
    let id = |x: u32, y: u32, z: u32| x + side * (y + side * z);
    let mut positions = Vec::with_capacity((side * side * side) as usize);
    for z in 0..side {
        for y in 0..side {
            for x in 0..side {
                positions.push(Vec3::new(x as f32, y as f32, z as f32));
            }
        }
    }
    let mut triangles = Vec::with_capacity(6 * (n * n * side) as usize);
    for k in 0..side {
        for j in 0..n {
            for i in 0..n {
                // The square at (i, j) of plane k, normal to each axis in turn.
                let squares = [
                    [
                        id(k, i, j),
                        id(k, i + 1, j),
                        id(k, i + 1, j + 1),
                        id(k, i, j + 1),
                    ],
                    [
                        id(i, k, j),
                        id(i, k, j + 1),
                        id(i + 1, k, j + 1),
                        id(i + 1, k, j),
                    ],
                    [
                        id(i, j, k),
                        id(i + 1, j, k),
                        id(i + 1, j + 1, k),
                        id(i, j + 1, k),
                    ],
                ];
                for [a, b, c, d] in squares {
                    triangles.push([a, b, c]);
                    triangles.push([a, c, d]);
                }
            }
        }
    }
    Mesh::from_triangles(positions, triangles).expect("the lattice is a valid mesh")
}

/// `n` large random triangles in the unit cube, each with its own three vertices (a
/// deterministic LCG): a soup, like trimesh's `soup.stl`.
pub fn soup(n: usize, seed: u64) -> Mesh {
    let mut s = seed;
    let mut rnd = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    let positions: Vec<Vec3> = (0..3 * n).map(|_| Vec3::new(rnd(), rnd(), rnd())).collect();
    let triangles = (0..n as u32)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    Mesh::from_triangles(positions, triangles).expect("the soup is a valid mesh")
}
