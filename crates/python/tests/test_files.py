"""read, write, curvature and lod: the CLI's outputs, errors as OSError / ValueError with the
CLI's messages."""

import json

import numpy as np
import pytest

import curvlod


def test_write_then_read_gives_the_same_arrays(blob, tmp_path):
    points, triangles, _ = blob
    for name in ("m.ply", "m.obj", "m.glb"):
        curvlod.write(tmp_path / name, points, triangles)
        p, t, attrs = curvlod.read(tmp_path / name)
        assert np.array_equal(p, points) and np.array_equal(t, triangles), name
        assert p.dtype == np.float64 and t.dtype == np.int32


def test_attributes_survive_a_round_trip(blob, tmp_path):
    points, triangles, _ = blob
    n = len(points)
    normals = (points / np.linalg.norm(points, axis=1, keepdims=True)).astype(np.float32)
    uvs = [np.stack([points[:, 0], points[:, 2]], axis=1).astype(np.float32)]
    colors = np.tile(np.array([[0.25, 0.5, 0.75, 1.0]], dtype=np.float32), (n, 1))
    attrs = {"normals": normals, "uvs": uvs, "colors": colors}
    for name in ("a.ply", "a.glb"):
        curvlod.write(tmp_path / name, points, triangles, attrs)
        p, t, back = curvlod.read(tmp_path / name)
        assert np.array_equal(p, points) and np.array_equal(t, triangles), name
        np.testing.assert_allclose(back["normals"], normals, atol=1e-6, err_msg=name)
        np.testing.assert_allclose(back["uvs"][0], uvs[0], atol=1e-6, err_msg=name)
        np.testing.assert_allclose(back["colors"], colors, atol=1e-2, err_msg=name)
        # What read returns, write takes.
        curvlod.write(tmp_path / ("again-" + name), p, t, back)
        p2, t2, again = curvlod.read(tmp_path / ("again-" + name))
        assert np.array_equal(p2, p) and np.array_equal(t2, t)
        np.testing.assert_allclose(again["normals"], back["normals"], atol=1e-6)


def test_read_errors_are_oserror_or_valueerror_naming_the_file(tmp_path):
    with pytest.raises(OSError, match="missing.ply"):
        curvlod.read(tmp_path / "missing.ply")
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nf 1 2 9\n")
    with pytest.raises(ValueError, match=r"bad\.obj.*line 3.*out of range"):
        curvlod.read(bad)
    with pytest.raises(ValueError, match="unknown mesh extension"):
        curvlod.read(tmp_path / "x.txt")


def test_write_refuses_unknown_formats_and_bad_meshes(blob, tmp_path):
    points, triangles, _ = blob
    with pytest.raises(ValueError, match=r"\.ply, \.obj or \.glb"):
        curvlod.write(tmp_path / "m.stl", points, triangles)
    with pytest.raises(ValueError, match="refers to position"):
        curvlod.write(tmp_path / "m.ply", points[:10], triangles)
    with pytest.raises(OSError):
        curvlod.write(tmp_path / "no/such/folder/m.ply", points, triangles)


def test_curvature_has_a_row_per_point_and_a_column_per_radius(blob, cli, tmp_path):
    points, triangles, path = blob
    c = curvlod.curvature(points, triangles, radii=(0.02, 0.05, 0.1))
    assert c.shape == (len(points), 3) and c.dtype == np.float32
    finite = c[np.isfinite(c)]
    assert finite.size > 0.9 * c.size and finite.min() >= 0 and finite.max() <= 1
    # The CLI's CSV holds the same numbers.
    cli("curvature", path, "--radius", "0.02,0.05,0.1", "-o", tmp_path / "c.csv", "--quiet")
    rows = np.genfromtxt(tmp_path / "c.csv", delimiter=",", names=True)
    columns = rows.dtype.names[4:]  # vertex, x, y, z, then one per radius
    assert len(columns) == 3 and len(rows) == len(points), rows.dtype.names
    for k, name in enumerate(columns):
        np.testing.assert_array_equal(rows[name].astype(np.float32), c[:, k])
    # Duplicated points (welded inside) still get one row each.
    doubled = np.vstack([points, points[:5]])
    c2 = curvlod.curvature(doubled, triangles, radii=(0.05,))
    assert c2.shape == (len(points) + 5, 1)
    assert np.array_equal(c2[-5:], c2[:5], equal_nan=True)


def test_lod_writes_what_the_cli_writes_and_returns_its_report(blob, cli, tmp_path):
    _, _, path = blob
    options = ["--ratios", "1,0.3,0.1", "--samples", "5000", "--curvature-weight", "2"]
    out = cli("lod", path, "-o", tmp_path / "cli.glb", *options, "--json")
    expected = json.loads(out.stdout)
    report = curvlod.lod(path, tmp_path / "py.glb", ratios=[1, 0.3, 0.1], samples=5000, curvature_weight=2)
    assert (tmp_path / "py.glb").read_bytes() == (tmp_path / "cli.glb").read_bytes()
    strip = lambda r: [
        {k: v for k, v in m.items() if not k.endswith("seconds")} for m in r["meshes"]
    ]
    assert strip(report) == strip(expected)
    assert [l["triangles"] for l in report["meshes"][0]["levels"]] == [20480, 6144, 2048]
    with pytest.raises(ValueError, match="must end in .glb"):
        curvlod.lod(path, tmp_path / "x.ply")
    with pytest.raises(TypeError, match="unknown LOD option 'ratio'"):
        curvlod.lod(path, tmp_path / "x.glb", ratio=0.5)
    with pytest.raises(OSError, match="nothing.obj"):
        curvlod.lod(tmp_path / "nothing.obj", tmp_path / "x.glb")


def test_lod_takes_the_seams_and_the_ladder_as_the_cli_does(blob, cli, tmp_path):
    _, _, path = blob
    flags = ["--ratios", "1,0.01", "--samples", "2000", "--seams", "strict", "--ladder", "turn,border"]
    out = cli("lod", path, "-o", tmp_path / "cli.glb", *flags, "--json")
    expected = json.loads(out.stdout)
    report = curvlod.lod(
        path, tmp_path / "py.glb", ratios=[1, 0.01], samples=2000, seams="strict", ladder=["turn", "border"]
    )
    assert (tmp_path / "py.glb").read_bytes() == (tmp_path / "cli.glb").read_bytes()
    levels = lambda r: [{k: v for k, v in l.items()} for l in r["meshes"][0]["levels"]]
    assert levels(report) == levels(expected)
    with pytest.raises(ValueError, match="unknown ladder stage \"sloppy\""):
        curvlod.lod(path, tmp_path / "x.glb", ladder=["seams", "sloppy"])
