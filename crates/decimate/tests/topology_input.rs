//! Inconsistently wound, double-sided and duplicated input: simplified as the surface it
//! stands for, and written back as it came (see the decimate crate's `orient` and `twins`).

use curvlod_decimate::{simplify, SimplifyOptions, StopReason, Target};
use curvlod_mesh::{shapes, Mesh, MeshBuilder, MeshParts, Vec3};

mod support;
use support::{each_engine, shared_mesh, ENGINE};

fn to(n: usize) -> SimplifyOptions {
    SimplifyOptions::default()
        .with_engine(ENGINE.get())
        .with_target(Target::Triangles(n))
}

/// Whether the record of `out` replays on `input` to its output: the same positions,
/// triangles and corners (a replay renormalizes the normals once more, which may move their
/// last bit, one-sided input too).
fn replays(input: &Mesh, out: &curvlod_decimate::Simplified) -> bool {
    let r = out.record.replay(input, out.report.triangles).unwrap();
    let m = &out.mesh;
    r.positions() == m.positions() && r.triangles() == m.triangles() && r.corners() == m.corners()
}

/// Triangle `t`'s corner positions.
fn corners_of(m: &Mesh, t: usize) -> [Vec3; 3] {
    m.triangle_positions(t)
}

/// `m` with every triangle of `turn` wound the other way (corners along).
fn turned(m: &Mesh, turn: impl Fn(usize) -> bool) -> Mesh {
    let mut parts: MeshParts = m.clone().into_parts();
    for (f, t) in parts.triangles.iter_mut().enumerate() {
        if turn(f) {
            t.swap(1, 2);
            if let Some(c) = parts.corners.get_mut(f) {
                c.swap(1, 2);
            }
        }
    }
    Mesh::from_parts(parts).unwrap()
}

/// A wavy open sheet of `2·n²` triangles with a normal per vertex (so with attributes).
fn wavy_sheet(n: usize) -> (Vec<Vec3>, Vec<Vec3>, Vec<[u32; 3]>) {
    let (mut p, mut normals, mut tris) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
            let (a, b) = (6.0 * x, 4.0 * y);
            p.push(Vec3::new(x, y, 0.1 * a.sin() * b.cos()));
            let (dx, dy) = (0.6 * a.cos() * b.cos(), -0.4 * a.sin() * b.sin());
            normals.push(Vec3::new(-dx, -dy, 1.0).normalize());
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    for j in 0..n {
        for i in 0..n {
            tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (p, normals, tris)
}

/// The sheet one-sided, and double-sided: every triangle again, wound the other way, over
/// the same positions with its own wedges and the negated normals (after the front ones).
fn sheet_one_and_two_sided(n: usize) -> (Mesh, Mesh) {
    let (p, normals, tris) = wavy_sheet(n);
    let mut one = MeshBuilder::new();
    one.add_vertices(&p);
    one.set_normals(normals.clone());
    one.add_triangles(tris.clone());
    let mut two = MeshBuilder::new();
    two.add_vertices(&p);
    two.add_vertices(&p);
    two.set_normals(
        normals
            .iter()
            .copied()
            .chain(normals.iter().map(|&v| -v))
            .collect(),
    );
    let back = p.len() as u32;
    two.add_triangles(
        tris.iter()
            .copied()
            .chain(tris.iter().map(|t| [t[0] + back, t[2] + back, t[1] + back]))
            .collect(),
    );
    (one.build().unwrap(), two.build().unwrap())
}

#[test]
fn a_double_sided_sheet_simplifies_as_its_front_and_writes_both_sides() {
    let (one, two) = sheet_one_and_two_sided(24);
    assert_eq!(two.triangle_count(), 2 * one.triangle_count());
    assert!(two.topology_report().nonmanifold_edges > 0);
    each_engine(|| {
        let single = simplify(&one, &to(one.triangle_count() / 10)).unwrap();
        assert_eq!(single.report.stop, StopReason::TargetReached);
        let out = simplify(&two, &to(two.triangle_count() / 10)).unwrap();
        let r = &out.report;
        assert_eq!(r.stop, StopReason::TargetReached, "{r:?}");
        assert_eq!(r.triangles, two.triangle_count() / 10);
        assert_eq!((r.double_sided, r.duplicates), (one.triangle_count(), 0));
        // The front half is the one-sided run, bit for bit; the back half its mirror.
        let (k, m) = (single.mesh.triangle_count(), &out.mesh);
        assert_eq!(m.triangle_count(), 2 * k);
        assert_eq!(m.positions(), single.mesh.positions());
        assert_eq!(&m.triangles()[..k], single.mesh.triangles());
        let (fronts, backs) = (single.mesh.attributes(), m.attributes());
        let (nf, nb) = (
            fronts.normals.as_ref().unwrap(),
            backs.normals.as_ref().unwrap(),
        );
        for f in 0..k {
            let t = m.triangles()[f];
            assert_eq!(m.triangles()[k + f], [t[0], t[2], t[1]], "back of {f}");
            let (cf, cb) = (m.corners()[f], m.corners()[k + f]);
            for (s, b) in [(0, 0), (1, 2), (2, 1)] {
                assert_eq!(nb[cf[s] as usize], nf[single.mesh.corners()[f][s] as usize]);
                let (front, back) = (nb[cf[s] as usize], nb[cb[b] as usize]);
                assert!(front.dot(back) < -0.9999, "normal of {f}: {front} {back}");
            }
        }
        // The record replays to the same output.
        assert!(replays(&two, &out));
    });
}

#[test]
fn duplicated_triangles_follow_their_original() {
    let (one, _) = sheet_one_and_two_sided(12);
    let mut parts = one.clone().into_parts();
    let extra: Vec<usize> = (0..parts.triangles.len()).step_by(7).collect();
    for &f in &extra {
        let (t, c) = (parts.triangles[f], parts.corners[f]);
        parts.triangles.push(t);
        parts.corners.push(c);
    }
    let dup = Mesh::from_parts(parts).unwrap();
    each_engine(|| {
        let out = simplify(&dup, &to(dup.triangle_count() / 5)).unwrap();
        let r = &out.report;
        assert_eq!(r.duplicates, extra.len(), "{r:?}");
        assert!(r.triangles <= r.target_triangles + 1, "{r:?}");
        // Every duplicate in the output sits on a triangle of the output.
        let m = &out.mesh;
        let tris: std::collections::HashSet<[u32; 3]> = m.triangles().iter().copied().collect();
        assert!(tris.len() < m.triangle_count());
        assert!(replays(&dup, &out));
    });
}

#[test]
fn a_sphere_with_every_third_face_turned_simplifies_like_the_consistent_one() {
    let sphere = shapes::icosphere(1.0, 4);
    // Face 0 keeps its winding, so the consistent winding found is the sphere's own.
    let turn = |f: usize| f % 3 == 2;
    let bad = turned(&sphere, turn);
    assert!(bad.topology_report().misoriented_edges > 0);
    each_engine(|| {
        let target = sphere.triangle_count() / 20;
        let good = simplify(&sphere, &to(target)).unwrap();
        let out = simplify(&bad, &to(target)).unwrap();
        let r = &out.report;
        assert_eq!(r.stop, StopReason::TargetReached, "{r:?}");
        assert_eq!(r.triangles, good.report.triangles);
        assert_eq!(
            r.reoriented,
            (0..sphere.triangle_count()).filter(|&f| turn(f)).count()
        );
        // The same triangles, each with its input winding: some turned, the rest as they were.
        let mut as_input = 0;
        for f in 0..r.triangles {
            let (a, b) = (corners_of(&good.mesh, f), corners_of(&out.mesh, f));
            if a == b {
                as_input += 1;
            } else {
                assert_eq!([a[0], a[2], a[1]], b, "triangle {f}");
            }
        }
        assert!(as_input > 0 && as_input < r.triangles, "{as_input}");
        assert!(out.mesh.topology_report().misoriented_edges > 0);
        assert!(replays(&bad, &out));
    });
}

#[test]
fn the_misoriented_conrod_reaches_its_target() {
    let Some(m) = shared_mesh("meshlab/sample/conrod.stl") else {
        return;
    };
    each_engine(|| {
        let out = simplify(&m, &to(m.triangle_count() / 10)).unwrap();
        let r = &out.report;
        assert!(r.reoriented > 0 && r.duplicates > 0, "{r:?}");
        assert!(
            r.triangles <= r.target_triangles + r.target_triangles / 100 + 1,
            "{r:?}"
        );
    });
}

#[test]
fn the_double_sided_office_chair_simplifies_like_its_front() {
    let Some(chair) = shared_mesh("meshlab/sample/office_chair.obj") else {
        return;
    };
    // Every triangle again, wound the other way, over the same positions.
    let mut parts = chair.clone().into_parts();
    let n = parts.triangles.len();
    for f in 0..n {
        let (t, c) = (parts.triangles[f], parts.corners[f]);
        parts.triangles.push([t[0], t[2], t[1]]);
        parts.corners.push([c[0], c[2], c[1]]);
        if !parts.materials.is_empty() {
            parts.materials.push(parts.materials[f]);
        }
    }
    let two = Mesh::from_parts(parts).unwrap();
    each_engine(|| {
        let ratio = Target::Ratio(0.1);
        let one = simplify(&chair, &to(0).with_target(ratio)).unwrap();
        let out = simplify(&two, &to(0).with_target(ratio)).unwrap();
        let r = &out.report;
        assert!(r.double_sided >= n / 2, "{r:?}");
        // Both sides of what the one-sided chair keeps, at least as far down.
        assert!(
            r.triangles <= 2 * one.report.triangles + 2,
            "{r:?} vs {:?}",
            one.report
        );
        assert!(r.triangles < two.triangle_count() / 5, "{r:?}");
    });
}
