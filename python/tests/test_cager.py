"""The Python module against the CLI on the demo sequence, and its errors."""
import os
import re
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import cager
from conftest import cli, run_cli


def read_inputs(demo_dir):
    """What `cager encode` reads: the mesh, its frames (exact reference frame) and the cage."""
    mesh = cager.read_obj(str(demo_dir / "input" / "bar.obj"))
    seq = cager.read_pc2(str(demo_dir / "input" / "bar.pc2"))
    cage = cager.read_obj(str(demo_dir / "input" / "cage.obj"))
    cager.use_exact_reference(seq, mesh.V, 0)
    return mesh, seq, cage


def write_cages(path, result, cage, seq):
    """cages.pc2 as `cager encode` writes it: the cage-vertex rows, the input's timing."""
    nv = cage.V.shape[0]
    cager.write_pc2(str(path), result.cages[:nv], seq.start_frame, 24.0 / seq.fps)


def assert_same_file(a, b):
    assert open(a, "rb").read() == open(b, "rb").read(), f"{a} and {b} differ"


def test_encode_default_matches_cli_bit_for_bit(demo_dir, tmp_path):
    mesh, seq, cage = read_inputs(demo_dir)
    result = cager.encode(seq, cage.V, cage.F)
    write_cages(tmp_path / "cages.pc2", result, cage, seq)
    cli_cages = demo_dir / "encoded" / "cages.pc2"
    assert_same_file(tmp_path / "cages.pc2", cli_cages)
    np.testing.assert_array_equal(cager.read_pc2(str(cli_cages)).X,
                                  result.cages[:cage.V.shape[0]].astype(np.float32).astype(np.float64))
    assert result.measures.linf_max < 1e-2


def test_encode_options_match_cli_bit_for_bit(demo_dir, tmp_path):
    """Green coordinates, rectangular maxvol, global regularization with the cotan term."""
    inp = demo_dir / "input"
    out = tmp_path / "cli"
    run_cli("encode", "--mesh", str(inp / "bar.obj"), "--frames", str(inp / "bar.pc2"),
            "--cage", str(inp / "cage.obj"), "-o", str(out), "--coords", "green",
            "--solver", "rect_maxvol", "--reg", "global", "--mu", "0.05", "--term", "cotan",
            "--delta", "0.05")
    mesh, seq, cage = read_inputs(demo_dir)
    o = cager.EncodeOptions()
    o.coordinates = cager.CoordinatesOptions(cager.CoordinateSystem.green)
    o.solver = cager.parse_solver("rect_maxvol")
    o.maxvol.delta = 0.05
    o.rect_maxvol.maxvol.delta = 0.05
    o.inversion.regularization = cager.Regularization.global_
    o.inversion.mu = 0.05
    o.term = cager.TermKind.cotan
    result = cager.encode(seq, cage.V, cage.F, o)
    write_cages(tmp_path / "cages.pc2", result, cage, seq)
    assert_same_file(tmp_path / "cages.pc2", out / "cages.pc2")
    # The sub-spectral count: unset by default (20, or 5% of the unknowns
    # beyond 400), an explicit count taken as given.
    assert cager.InversionOptions().spectrum is None
    assert [cager.default_spectrum(m) for m in (8, 400, 401, 2000)] == [20, 20, 21, 100]
    o.inversion.spectrum = 7
    assert o.inversion.spectrum == 7
    # Green's face vectors: unknowns.npy holds every row in float64.
    np.testing.assert_array_equal(cager.read_npy(str(out / "unknowns.npy")), result.cages)
    assert result.cages.shape == (cage.V.shape[0] + cage.F.shape[0], 3 * seq.frames)


def test_decode_matches_cli_bit_for_bit(demo_dir, tmp_path):
    inp = demo_dir / "input"
    run_cli("decode", "--mesh", str(inp / "bar.obj"), "--cages", str(demo_dir / "encoded" / "cages.pc2"),
            "-o", str(tmp_path / "cli.pc2"))
    mesh = cager.read_obj(str(inp / "bar.obj"))
    cage = cager.read_obj(str(demo_dir / "encoded" / "cage.obj"))
    cages = cager.read_pc2(str(demo_dir / "encoded" / "cages.pc2"))
    decoder = cager.make_frame_decoder(mesh.V, cage.V, cage.F)
    frames = cager.Sequence(cager.decode_frames(decoder, cages.X), cages.fps, cages.start_frame)
    cager.write_sequence(str(tmp_path / "py.pc2"), frames, mesh.F)
    assert_same_file(tmp_path / "py.pc2", tmp_path / "cli.pc2")
    # The float64 decode agrees with it to float32 round-off.
    exact = cager.decode(mesh.V, cage.V, cage.F, cages.X)
    np.testing.assert_allclose(exact, frames.X, atol=1e-5 * cager.bounding_box_diagonal(mesh.V))


def test_coordinates_maxvol_measures(demo_dir):
    mesh, seq, cage = read_inputs(demo_dir)
    W = cager.compute_coordinates(cage.V, cage.F, mesh.V)
    assert W.shape == (mesh.V.shape[0], cage.V.shape[0])
    np.testing.assert_allclose(W.sum(axis=1), 1.0, atol=1e-9)  # partition of unity
    np.testing.assert_allclose(W @ cage.V, mesh.V, atol=1e-9)   # linear precision
    sel = cager.maxvol(W)
    assert sel.converged and sorted(set(sel.rows)) == sorted(sel.rows)
    assert len(sel.rows) == cage.V.shape[0] and sel.max_abs_coefficient <= 1 + 1e-2 + 1e-12
    result = cager.encode(seq, cage.V, cage.F)
    np.testing.assert_array_equal(result.selection.rows, sel.rows)
    # The spectrum of W through MaxVol's selection: numpy's SVD of W, and the
    # one the encode reports.
    keep = cager.MaxVolOptions()
    keep.keep_coefficients = True
    kept = cager.maxvol(W, keep)
    through = cager.singular_values_through(W, kept.rows, kept.coefficients)
    np.testing.assert_allclose(through, np.linalg.svd(W, compute_uv=False), rtol=1e-9)
    np.testing.assert_allclose(cager.singular_values_through(W, kept.rows), through, rtol=1e-12)
    np.testing.assert_array_equal(through, result.conditioning.sv_W)
    m = cager.measure_sequence(result.W, result.cages, seq.X, cage.V, cage.F, mesh.V)
    assert m.linf_max == result.measures.linf_max and m.l2.shape == (seq.frames,)
    assert 0 <= m.worst_frame < seq.frames and m.worst_point == m.linf_point[m.worst_frame]
    assert m.linf[m.worst_frame] == m.linf_max and m.worst_point == result.measures.worst_point


def test_pack_unpack_round_trip(demo_dir, tmp_path):
    mesh, seq, cage = read_inputs(demo_dir)
    result = cager.encode(seq, cage.V, cage.F)
    a = cager.CagerArchive()
    a.reference_points, a.reference_faces = mesh.V, mesh.F
    a.cage_vertices, a.cage_faces = cage.V, cage.F
    a.cages, a.fps = result.cages, seq.fps
    data = cager.pack(a)
    assert isinstance(data, bytes) and data[:4] != b"\0\0\0\0"
    b = cager.unpack(data, "demo.cager")
    np.testing.assert_array_equal(b.reference_faces, mesh.F)
    np.testing.assert_array_equal(b.cage_faces, cage.F)
    assert b.cages.shape == result.cages.shape and b.fps == seq.fps
    # 12-bit quantisation of the cages: within a step of the fit.
    span = np.ptp(result.cages)
    assert np.abs(b.cages - result.cages).max() <= span / 2**11
    cager.write_cager_file(str(tmp_path / "d.cager"), a)
    np.testing.assert_array_equal(cager.read_cager_file(str(tmp_path / "d.cager")).cages, b.cages)
    with pytest.raises(cager.FormatError, match="^demo.cager"):
        cager.unpack(data[: len(data) // 2], "demo.cager")


@pytest.mark.parametrize("name", ["s.pc2", "s.mdd", "s.glb", "frames/"])
def test_sequence_formats_round_trip(demo_dir, tmp_path, name):
    mesh, seq, cage = read_inputs(demo_dir)
    path = str(tmp_path / name)
    cager.write_sequence(path, seq, mesh.F)
    back = cager.read_sequence(path)
    assert back.X.shape == seq.X.shape
    np.testing.assert_allclose(back.X, seq.X, atol=1e-5)


def test_obj_npy_round_trip(tmp_path):
    scene = cager.make_demo_scene(frames=3, resolution=6)
    cager.write_obj(str(tmp_path / "c.obj"), scene.cage.V, scene.cage.F)
    back = cager.read_obj(str(tmp_path / "c.obj"))
    np.testing.assert_array_equal(back.F, scene.cage.F)
    np.testing.assert_allclose(back.V, scene.cage.V, rtol=1e-6)
    A = np.arange(12.0).reshape(3, 4)
    cager.write_npy(str(tmp_path / "a.npy"), A)
    np.testing.assert_array_equal(cager.read_npy(str(tmp_path / "a.npy")), A)
    np.testing.assert_array_equal(np.load(tmp_path / "a.npy"), A)


def test_errors_are_python_exceptions_with_the_library_messages(demo_dir, tmp_path):
    missing = str(tmp_path / "missing.obj")
    with pytest.raises(cager.IoError) as e:
        cager.read_obj(missing)
    assert isinstance(e.value, OSError) and isinstance(e.value, cager.Error)
    # The same message the CLI prints.
    r = subprocess.run([cli(), "encode", "--mesh", missing, "--frames", str(demo_dir / "input" / "bar.pc2"),
                        "--cage", str(demo_dir / "input" / "cage.obj"), "-o", str(tmp_path / "o")],
                       capture_output=True, text=True)
    assert r.returncode != 0 and f"cager: error: {e.value}" in r.stderr
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nf 1 2 x\n")
    with pytest.raises(cager.FormatError, match=re.escape(str(bad)) + ":2: "):
        cager.read_obj(str(bad))
    mesh, seq, cage = read_inputs(demo_dir)
    with pytest.raises(cager.InvalidInputError) as e:
        cager.encode(seq, cage.V, cage.F[:-1])  # an open cage
    assert isinstance(e.value, ValueError)
    with pytest.raises(cager.InvalidInputError):
        cager.parse_solver("nope")
    nan = seq.X.copy()
    nan[0, 0] = np.nan
    with pytest.raises(cager.InvalidInputError):
        cager.encode(nan, cage.V, cage.F)


def test_encode_releases_the_gil(demo_dir):
    """Python runs on while encode works in another thread, and threads give the same cages."""
    scene = cager.make_demo_scene(frames=60, resolution=80)
    seq, cage = scene.sequence, scene.cage
    t = time.perf_counter()
    alone = cager.encode(seq, cage.V, cage.F).cages
    alone_s = time.perf_counter() - t
    out = [None, None]

    def run(i):
        out[i] = cager.encode(seq, cage.V, cage.F).cages

    threads = [threading.Thread(target=run, args=(i,)) for i in range(2)]
    for th in threads:
        th.start()
    # Holding the GIL, encode would stop this loop for its whole run.
    longest, last = 0.0, time.perf_counter()
    while any(th.is_alive() for th in threads):
        now = time.perf_counter()
        longest, last = max(longest, now - last), now
    for th in threads:
        th.join()
    assert longest < 0.5 * alone_s, f"the main thread stalled {longest:.3f} s of a {alone_s:.3f} s encode"
    for c in out:
        np.testing.assert_array_equal(c, alone)


def test_readme_example_runs(tmp_path):
    """The README's Python example, as it is there."""
    readme = open(os.environ.get("CAGER_README", os.path.join(os.path.dirname(__file__), "..", "..",
                                                             "README.md"))).read()
    blocks = re.findall(r"<!-- python-example -->\n```python\n(.*?)```", readme, re.S)
    assert len(blocks) == 1, "README.md has one ```python block after <!-- python-example -->"
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        exec(compile(blocks[0], "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    assert (tmp_path / "cages.pc2").exists()


def test_cage_builder_module(demo_dir):
    cagegen = pytest.importorskip("cager_cagegen", reason="built with CAGER_BUILD_CAGEGEN only")
    mesh, seq, cage = read_inputs(demo_dir)
    o = cagegen.CageGenOptions()
    o.target_vertices = 60
    r = cagegen.build_cage_for_sequence(seq.X, mesh.F, 0, o)
    assert cagegen.check_generated_cage(r.C, r.CF, mesh.V).ok()
    assert r.measures.points_outside == 0 and r.C.shape[1] == 3 and r.CF.shape[1] == 3
    # The built cage encodes the sequence.
    assert cager.encode(seq, r.C, r.CF).measures.linf_max < 0.05
    with pytest.raises(cager.InvalidInputError):
        cagegen.build_cage(mesh.V, mesh.F[:, :2])


def test_cage_by_example_refines_the_automatic_cage(demo_dir):
    cagegen = pytest.importorskip("cager_cagegen", reason="built with CAGER_BUILD_CAGEGEN only")
    mesh, seq, cage = read_inputs(demo_dir)
    o = cagegen.CageByExampleOptions()
    o.cage.target_vertices = 40
    o.iterations = 2
    assert o.encode.solver == cager.Solver.lsq  # the default measuring encode
    r = cagegen.cage_by_example(mesh.V, mesh.F, seq.X, o)
    assert len(r.trace) == 3 and 0 <= r.chosen < len(r.trace)
    plain, chosen = r.trace[0], r.trace[r.chosen]
    assert plain.built and chosen.built and chosen.frames_invalid >= 0
    assert chosen.linf_max <= plain.linf_max and chosen.frames_broken <= plain.frames_broken
    assert cagegen.check_generated_cage(r.cage.C, r.cage.CF, mesh.V).ok()
    # The chosen cage's own encode (the measuring one) gives the trace's figures.
    m = cager.encode(seq, r.cage.C, r.cage.CF, o.encode).measures
    assert m.linf_max == pytest.approx(chosen.linf_max, rel=1e-9)
    with pytest.raises(cager.InvalidInputError):
        cagegen.cage_by_example(mesh.V, mesh.F, seq.X[:-1], o)


def test_results_are_views_not_copies(demo_dir):
    mesh, seq, cage = read_inputs(demo_dir)
    r = cager.encode(seq, cage.V, cage.F)
    # A field read twice is the same memory, the result's own matrix.
    assert np.shares_memory(r.cages, r.cages) and not r.cages.flags.owndata
    assert not r.cages.flags.writeable  # the result is read-only
    assert np.shares_memory(seq.X, seq.X)
    # A float64 Fortran-ordered input and a C-ordered copy give the same fit.
    X = np.asfortranarray(seq.X)
    np.testing.assert_array_equal(cager.encode(X, cage.V, cage.F).cages, r.cages)
    np.testing.assert_array_equal(cager.encode(np.ascontiguousarray(seq.X), cage.V, cage.F).cages, r.cages)


def test_cmake_install_puts_an_importable_module(tmp_path):
    build = os.environ.get("CAGER_BUILD_DIR")
    if not build:
        pytest.skip("CAGER_BUILD_DIR (the build folder) is not set")
    subprocess.run(["cmake", "--install", build, "--component", "python", "--prefix", str(tmp_path)],
                   check=True, capture_output=True)
    found = list(tmp_path.glob("lib*/python3.*/*-packages/cager*.so"))
    assert len(found) == 1, found
    env = dict(os.environ, PYTHONPATH=str(found[0].parent))
    r = subprocess.run([sys.executable, "-c", "import cager; print(cager.__file__)"],
                       capture_output=True, text=True, env=env, cwd=tmp_path)
    assert r.returncode == 0 and r.stdout.strip() == str(found[0]), r.stderr


def test_encode_folder_and_pc2_header(demo_dir):
    enc = str(demo_dir / "encoded")
    assert cager.is_encode_folder(enc)
    f = cager.read_encode_folder(enc)
    mesh, seq, cage = read_inputs(demo_dir)
    assert f.coords == "mvc" and f.unknowns is None and not f.user_weights
    np.testing.assert_array_equal(f.cages, cager.read_pc2(enc + "/cages.pc2").X)
    h = cager.read_pc2_header(enc + "/cages.pc2")
    assert (h.points, h.samples) == (cage.V.shape[0], seq.frames)
    np.testing.assert_array_equal(cager.read_pc2_frames(enc + "/cages.pc2", 2, 3), f.cages[:, 6:15])
    assert cager.check_cage(f.cage.V, f.cage.F).ok()
    assert not cager.check_cage(cage.V, cage.F[:-1]).ok()


def test_progress_callback_and_cancel(demo_dir):
    mesh, seq, cage = read_inputs(demo_dir)
    seen = []
    o = cager.EncodeOptions()
    o.progress = lambda stage, fraction: seen.append((stage, fraction)) is None
    assert o.progress
    np.testing.assert_array_equal(cager.encode(seq, cage.V, cage.F, o).cages,
                                  cager.encode(seq, cage.V, cage.F).cages)
    assert seen and all(0.0 <= f <= 1.0 for _, f in seen)
    o.progress = lambda stage, fraction: False
    with pytest.raises(cager.Cancelled):
        cager.encode(seq, cage.V, cage.F, o)
    o.progress = None
    assert not o.progress


def test_contacts_of_two_cubes_that_part():
    """Two unit cubes 0.01 apart: their facing corners are in contact once the
    frames pull them apart, and not under a rigid motion of both."""
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    faces = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                      [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], dtype=np.int32)
    a = corners - [1.005, 0, 0]
    b = corners + [0.005, 0, 0]
    V = np.vstack([a, b])
    F = np.vstack([faces, faces + 8])
    parted = V.copy()
    parted[8:, 0] += 0.5
    r = cager.find_contacts(V, F, np.hstack([V, parted]))
    assert len(r.pairs) == 4 and len(r.region_of_pair) == 4
    for p in r.pairs:
        assert p.i < 8 <= p.j
        assert p.rest == pytest.approx(0.01)
        assert p.widest == pytest.approx(0.51)
        assert p.frame == 1
    assert cager.widest_contact_of(r, r.pairs[0].j).i == r.pairs[0].i
    assert cager.widest_contact_of(r, 0).i == -1  # a corner away from the gap
    moved = np.hstack([V, V + [3.0, 1.0, -2.0]])
    assert cager.find_contacts(V, F, moved).pairs == []
    with pytest.raises(cager.InvalidInputError):
        cager.find_contacts(V, F, np.hstack([V, parted])[:5])


def test_winding_numbers_and_cage_validity_of_a_moving_cube():
    """The fast winding numbers classify points as the exact sum does, and
    cage_validity counts per frame the points a rigidly moving cube leaves out."""
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    faces = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                      [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], dtype=np.int32)
    P = np.random.default_rng(3).uniform(-0.5, 1.5, size=(200, 3))
    exact = cager.winding_numbers(corners, faces, P)
    fast = cager.fast_winding_numbers(corners, faces, P)
    inside = np.all((P > 0) & (P < 1), axis=1)
    assert np.array_equal(exact > 0.5, inside)
    assert np.array_equal(fast > 0.5, inside)
    # frame 0 as is; frame 1 the cube moved by 0.25 along x, the points not
    cages = np.hstack([corners, corners + [0.25, 0, 0]])
    Q = np.hstack([P, P])
    v = cager.cage_validity(cages, faces, Q)
    moved_inside = np.all((P - [0.25, 0, 0] > 0) & (P - [0.25, 0, 0] < 1), axis=1)
    assert list(v.outside) == [int((~inside).sum()), int((~moved_inside).sum())]
    assert list(v.self_intersections) == [0, 0] and list(v.folded) == [0, 0]
    assert v.frames_invalid == 2 and not v.valid()
    # a top corner pushed down through the bottom: a crossing of faces a ring or
    # two apart, a local fold, not two parts of the cage meeting
    folded = corners.copy()
    folded[7] = [0.6, 0.3, -0.5]
    f = cager.cage_validity(folded, faces, P[:1])
    assert f.self_intersections[0] > 0
    assert list(f.local_intersections) == list(f.self_intersections)
    assert f.distant_intersections_max == 0


def test_enclose_frames_brings_points_back_inside_a_cube():
    """A unit cube cage around points inside it; in frame 1 the points spread
    by up to 5% past the cube's faces. Moving the cube encloses them again, and
    encode with options.enclose reports the same counts."""
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    faces = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                      [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], dtype=np.int32)
    P = np.random.default_rng(5).uniform(0.05, 0.95, size=(300, 3))
    W = cager.compute_coordinates(corners, faces, P)
    Q = np.hstack([P, 0.5 + 1.12 * (P - 0.5)])  # up to 0.054 past the faces
    cages = np.hstack([corners, corners])  # the rest cage for both frames
    diag = float(np.linalg.norm(P.max(0) - P.min(0)))
    moved, r = cager.enclose_frames(W, diag, faces, cages, Q)
    assert list(r.outside_before)[0] == 0 and r.outside_before[1] > 0
    assert list(r.outside_after) == [0, 0]
    np.testing.assert_array_equal(moved[:, :3], corners)
    assert cager.cage_validity(moved, faces, Q).outside_max == 0
    o = cager.EncodeOptions()
    o.solver = cager.Solver.lsq
    o.enclose.enabled = True
    e = cager.encode(cager.Sequence(Q), corners, faces, o)
    assert list(e.enclose.outside_after) == list(e.validity.outside)
    with pytest.raises(cager.InvalidInputError):
        cager.enclose_frames(W, 0.0, faces, cages, Q)


def test_untangle_frames_unfolds_a_cube_and_encloses_its_points():
    """A unit cube cage around points inside it; in frame 1 the points spread
    past the faces, in frame 2 a top corner is pushed down through the bottom
    (a fold). Untangled, neither frame crosses itself or leaves a point out,
    the valid frame 0 is left as it was, and encode with options.untangle
    measures the moved cages."""
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    faces = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                      [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], dtype=np.int32)
    P = np.random.default_rng(5).uniform(0.05, 0.95, size=(300, 3))
    W = cager.compute_coordinates(corners, faces, P)
    folded = corners.copy()
    folded[7] = [0.6, 0.3, -0.5]
    Q = np.hstack([P, 0.5 + 1.12 * (P - 0.5), P])
    cages = np.hstack([corners, corners, folded])
    diag = float(np.linalg.norm(P.max(0) - P.min(0)))
    before = cager.cage_validity(cages, faces, Q)
    assert list(before.outside)[:2] == [0, before.outside[1]] and before.outside[1] > 0
    assert before.self_intersections[2] > 0
    moved, r = cager.untangle_frames(W, diag, faces, cages, Q)
    assert list(r.crossings_before) == list(before.self_intersections)
    assert list(r.outside_after) == [0, 0, 0] and list(r.crossings_after) == [0, 0, 0]
    np.testing.assert_array_equal(moved[:, :3], corners)
    after = cager.cage_validity(moved, faces, Q)
    assert after.frames_invalid == 0
    o = cager.EncodeOptions()
    o.solver = cager.Solver.lsq
    o.untangle.enabled = True
    e = cager.encode(cager.Sequence(Q), corners, faces, o)
    assert list(e.untangle.outside_after) == list(e.validity.outside)
    assert list(e.untangle.crossings_after) == list(e.validity.self_intersections)
    with pytest.raises(cager.InvalidInputError):
        cager.untangle_frames(W, 0.0, faces, cages, Q)


def test_corrected_coordinates_follow_points_the_cage_cannot_and_decode_as_encoded():
    """A cube cage twisting over 8 frames; ten points move with the far corners
    instead of following their coordinates. encode with options.corrections
    corrects them; decode and a packed archive rebuild what it measured, and
    the corrected rows still sum to one and reproduce the reference points."""
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    faces = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                      [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], dtype=np.int32)
    P = np.random.default_rng(7).uniform(0.1, 0.9, size=(200, 3))
    W = cager.compute_coordinates(corners, faces, P)
    frames = []
    for t in range(8):
        a = 0.1 * t
        c = corners.copy()
        c[:, 0] = np.cos(a * corners[:, 2]) * corners[:, 0] - np.sin(a * corners[:, 2]) * corners[:, 1]
        c[:, 1] = np.sin(a * corners[:, 2]) * corners[:, 0] + np.cos(a * corners[:, 2]) * corners[:, 1]
        frames.append(c)
    cages = np.hstack(frames)
    X = W @ cages
    X[:10] += 0.3 * (np.hstack([f[7] - corners[7] for f in frames]) - np.hstack([f[0] - corners[0] for f in frames]))
    o = cager.EncodeOptions()
    o.solver = cager.Solver.lsq
    o.compute_validity = False
    assert o.corrections.linf == 0.005  # on by default
    o.corrections.linf = 0
    plain = cager.encode(cager.Sequence(X), corners, faces, o)
    assert len(plain.corrections) == 0
    o.corrections.linf = 0.01
    e = cager.encode(cager.Sequence(X), corners, faces, o)
    assert len(e.corrections) > 0 and e.corrections.nonzeros > 0
    assert e.measures.linf_max < 0.5 * plain.measures.linf_max
    decoded = cager.decode(X[:, :3], corners, faces, e.cages, corrections=e.corrections)
    diag = float(np.linalg.norm(X[:, :3].max(0) - X[:, :3].min(0)))
    err = np.linalg.norm((decoded - X).reshape(len(P), -1, 3), axis=2).max()
    assert abs(err / diag - e.measures.linf_max) < 1e-9
    F = cager.make_frame_decoder(X[:, :3], corners, faces, corrections=e.corrections).F64
    np.testing.assert_allclose(F.sum(1), 1.0, atol=1e-12)
    # linear precision to the rounding of the values to multiples of 2^-16
    np.testing.assert_allclose(F @ corners, X[:, :3], atol=e.corrections.nonzeros * 2.0**-17 * 1.5)
    a = cager.CagerArchive()
    a.reference_points, a.reference_faces = X[:, :3], np.zeros((0, 3), dtype=np.int32)
    a.cage_vertices, a.cage_faces, a.cages = corners, faces, e.cages
    a.corrections = e.corrections
    back = cager.unpack(cager.pack(a))
    np.testing.assert_array_equal(back.corrections.values, e.corrections.values)
    np.testing.assert_array_equal(back.corrections.columns, e.corrections.columns)
