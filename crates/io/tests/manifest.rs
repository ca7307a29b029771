//! Every mesh of the shared test collection (`../shared/meshes/MANIFEST.tsv`) reads, and its
//! topology counts equal the manifest's, except where a table below names the file, the field
//! and why curvlod legitimately differs. Skips, saying so, when the shared folder is absent.

use std::collections::HashMap;
use std::path::PathBuf;

use curvlod_mesh::TopologyReport;

/// A test that cannot run here skips with `why` on a user's machine; under CI (`CI=true`),
/// which has every tool and ../shared, what is missing is a failure instead.
fn skip(why: &str) {
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "CI=true, but this test cannot run: {why}"
    );
    eprintln!("{why}");
}

/// Where curvlod's count legitimately differs from the manifest: (file, field, reason).
const DIFFERENCES: &[(&str, &str, &str)] = &[];

/// Files curvlod must refuse with an error whose message contains the given text.
const REFUSED: &[(&str, &str, &str)] = &[(
    "assimp-testmodels/models/glTF2/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb",
    "vertex 0 has a coordinate that is not finite",
    "its POSITION accessor holds infinite coordinates (the file exists to test that); the \
         manifest counts the topology of the indices anyway, but a position at infinity has no \
         place in a bounding box, a curvature or a quadric, so curvlod names the first bad \
         vertex instead",
)];

/// Files whose counts the manifest could not measure (it left them empty) and that hold the
/// same model as another row: (file, the other row's file, why). Their empty fields are taken
/// from the other row.
const SAME_AS: &[(&str, &str, &str)] = &[(
    "meshoptimizer/demo/pirate.glb",
    "meshoptimizer/demo/pirate.obj",
    "meshopt-compressed and quantized, which the manifest's tool did not decode (it counted \
     accessor metadata only); it is meshoptimizer's own compression of pirate.obj, so the \
     decoded topology must be pirate.obj's",
)];

fn shared_dir() -> PathBuf {
    match std::env::var_os("CURVLOD_SHARED") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"),
    }
}

fn field(report: &TopologyReport, name: &str) -> String {
    match name {
        "triangles" => report.triangles.to_string(),
        "unique_positions" => report.unique_positions.to_string(),
        "boundary_edges" => report.boundary_edges.to_string(),
        "nonmanifold_edges" => report.nonmanifold_edges.to_string(),
        "nonmanifold_vertices" => report.nonmanifold_vertices.to_string(),
        "degenerate_faces" => report.degenerate_faces.to_string(),
        "duplicate_faces" => report.duplicate_faces.to_string(),
        "components" => report.components.to_string(),
        "euler_char" => report.euler_characteristic.to_string(),
        "genus" => report.genus.map(|g| g.to_string()).unwrap_or_default(),
        _ => unreachable!("unknown manifest field {name}"),
    }
}

const FIELDS: &[&str] = &[
    "triangles",
    "unique_positions",
    "boundary_edges",
    "nonmanifold_edges",
    "nonmanifold_vertices",
    "degenerate_faces",
    "duplicate_faces",
    "components",
    "euler_char",
    "genus",
];

#[test]
fn every_manifest_mesh_matches_its_counts() {
    let meshes = shared_dir().join("meshes");
    let manifest = meshes.join("MANIFEST.tsv");
    let Ok(text) = std::fs::read_to_string(&manifest) else {
        skip(&format!("skipping: {} not found", manifest.display()));
        return;
    };
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split('\t').collect();
    let column: HashMap<&str, usize> = header.iter().enumerate().map(|(i, h)| (*h, i)).collect();
    let rows: HashMap<&str, Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| {
            let row: Vec<&str> = l.split('\t').collect();
            (row[0], row)
        })
        .collect();
    let mut failures = Vec::new();
    let mut used_differences = vec![false; DIFFERENCES.len()];
    let mut checked = 0;
    for line in lines {
        let row: Vec<&str> = line.split('\t').collect();
        let get = |name: &str| row.get(column[name]).copied().unwrap_or("");
        let file = get("file");
        if get("triangles").is_empty() {
            continue;
        }
        checked += 1;
        let result = curvlod_io::read(meshes.join(file));
        if let Some((_, needle, _)) = REFUSED.iter().find(|r| r.0 == file) {
            match result {
                Err(e) if e.to_string().contains(needle) => {}
                Err(e) => failures.push(format!(
                    "{file}: expected an error naming {needle}, got: {e}"
                )),
                Ok(_) => failures.push(format!(
                    "{file}: expected an error naming {needle}, but it read"
                )),
            }
            continue;
        }
        let model = match result {
            Ok(m) => m,
            Err(e) => {
                failures.push(format!("{file}: {e}"));
                continue;
            }
        };
        // glTF rows count every mesh once, in its own space ("instancing ignored").
        let report = match &model.scene {
            Some(scene) => match scene.merged_meshes() {
                Ok(m) => m.topology_report(),
                Err(e) => {
                    failures.push(format!("{file}: {e}"));
                    continue;
                }
            },
            None => model.mesh.topology_report(),
        };
        let same_as = SAME_AS.iter().find(|s| s.0 == file).map(|s| &rows[s.1]);
        for name in FIELDS {
            let want = match (get(name), same_as) {
                ("", Some(other)) => other.get(column[name]).copied().unwrap_or(""),
                (w, _) => w,
            };
            let got = field(&report, name);
            if want == got {
                continue;
            }
            match DIFFERENCES.iter().position(|d| d.0 == file && d.1 == *name) {
                Some(i) => used_differences[i] = true,
                None => failures.push(format!("{file}: {name} is {got}, the manifest says {want}")),
            }
        }
    }
    for (i, d) in DIFFERENCES.iter().enumerate() {
        if !used_differences[i] {
            failures.push(format!(
                "{}: {} now matches; remove it from DIFFERENCES",
                d.0, d.1
            ));
        }
    }
    println!("checked {checked} meshes");
    assert!(
        failures.is_empty(),
        "{} mismatches:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
