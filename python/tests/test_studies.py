"""Sweeps equal their variants run one by one; Dask's sweeps and searches equal the in-process
calls bit for bit; synthesis designs pass through their targets in nbar's own runs; mechanisms
pickle; the package imports without pandas and matplotlib."""

import json
import pickle
import subprocess
import sys

import numpy as np
import pytest

import nbar

from conftest import EXAMPLES, SPECS

FOUR_BAR = next(p for p in EXAMPLES if p.stem == "fourbar-crank-rocker")


def variants():
    rng = np.random.default_rng(4)
    return {"A.x": 2.0 + 0.2 * rng.standard_normal(12), "B.y": 6.7 + 0.3 * rng.standard_normal(12)}


def test_a_sweep_equals_its_variants_one_by_one():
    m = nbar.load(FOUR_BAR)
    vs = variants()
    s = nbar.sweep(m, vs, steps=90)
    assert len(s) == 12 and s.ok.all()
    base = m.to_dict()
    start = {j["id"]: (j["x"], j["y"]) for j in base["joints"]}
    for k in range(12):
        one = m.with_joints({"A": (vs["A.x"][k], start["A"][1]), "B": (start["B"][0], vs["B.y"][k])}).simulate(steps=90)
        assert np.array_equal(s.p[k], one.p)
        assert np.array_equal(s.vectors[k][:, :, 1], one.theta)
        assert np.array_equal(s.run(k).p, one.p)


def test_driver_settings_vary_like_dimensions():
    m = nbar.load(FOUR_BAR)
    driver = m.drivers[0]
    omegas = [0.5, 1.0, 2.0]
    s = nbar.sweep(m, {f"driver.{driver}.omega": omegas, "A.x": [2.0, 2.1, 2.2]}, steps=10, dt=0.05)
    for k, w in enumerate(omegas):
        one = m.with_dimensions({f"driver.{driver}.omega": w, "A.x": [2.0, 2.1, 2.2][k]}).simulate(steps=10, dt=0.05)
        assert np.array_equal(s.run(k).p, one.p)
        assert np.allclose(one.driver_rate[:, 0], w)
    with pytest.raises(KeyError, match="no driver"):
        m.with_dimensions({"driver.nobody.omega": 1.0})
    with pytest.raises(ValueError, match="no `speed`"):
        m.with_dimensions({f"driver.{driver}.speed": 1.0})


def test_a_variant_that_cannot_assemble_is_kept_as_its_error():
    m = nbar.load(FOUR_BAR)
    # The second puts the crank pin on its pivot: a crank of no length.
    s = nbar.sweep(m, {"A.x": [2.0, 0.0, 2.1], "A.y": [0.0, 0.0, 0.1]}, steps=10)
    assert s.status[0] is None and s.status[2] is None
    assert isinstance(s.status[1], str) and s.status[1]
    assert np.isnan(s.p[1]).all() and not np.isnan(s.p[0]).any()


def test_mechanisms_and_their_inversions_pickle():
    m = nbar.load(FOUR_BAR).inversion("L3")
    back = pickle.loads(pickle.dumps(m))
    assert back == m and back.ground == "L3"
    assert np.array_equal(back.simulate(steps=20).p, m.simulate(steps=20).p)


def test_synthesis_designs_pass_through_their_targets_in_nbar_s_runs():
    spec = SPECS / "five-points-timed.json"
    found = nbar.synthesize(spec, candidates=2)
    assert found and found[0].feasible and found[0].check[0]
    import json

    targets = np.array(json.loads(spec.read_text())["targets"])
    for c in found:
        crank = np.radians(c.crank_deg)
        run = c.mechanism.simulate(times=list(crank - crank[0]))
        d = np.linalg.norm(run.joint("C") - targets, axis=1)
        assert np.allclose(d, c.errors, rtol=0, atol=1e-9)
        assert abs(float((d**2).sum()) - c.objective) <= 1e-9 * max(c.objective, 1e-12)
    assert nbar.synthesize(spec, candidates=2) == found


def test_a_template_spec_is_searched_over_its_sketch_and_its_designs_run_there():
    """The Jansen template spec (its sketch found beside it), cut short: the best design is an
    ordinary mechanism whose own run puts the foot where the candidate says; a template passed as
    a Mechanism reads the same; a four-bar-only item beside a template is a SpecError."""
    import json

    spec = json.loads((SPECS / "jansen-template.json").read_text())
    spec["search"] = {"generations": 30, "restarts": 1}
    spec["template"] = str(SPECS.parent / "examples" / "jansen.json")
    found = nbar.synthesize(spec, candidates=1)
    best = found[0]
    assert best.feasible and best.check[0] and best.grashof is None
    assert set(best.design) == set(spec["vary"]) and best.reached.shape == (len(spec["targets"]), 2)
    assert np.allclose(np.linalg.norm(best.reached - np.array(spec["targets"]), axis=1), best.errors, atol=1e-12)
    inputs = np.radians(best.crank_deg)
    run = best.mechanism.simulate(times=list(np.abs(inputs - inputs[0])))
    assert np.allclose(run.joint("H"), best.reached, rtol=0, atol=1e-9)
    del spec["template"]
    again = nbar.synthesize(spec, candidates=1, template=nbar.load(SPECS.parent / "examples" / "jansen.json"))
    assert again == found
    with pytest.raises(nbar.SpecError, match="bounds is of the four-bar search"):
        nbar.synthesize({**spec, "bounds": {"r1": [0, 1]}}, template=SPECS.parent / "examples" / "jansen.json")


def test_bad_specs_raise_spec_errors():
    with pytest.raises(nbar.SpecError, match="2 targets"):
        nbar.synthesize({"kind": "path", "targets": [[0, 0], [1, 1]]})
    with pytest.raises(ValueError, match="time_limit"):
        nbar.synthesize(SPECS / "five-points-timed.json", time_limit=0)
    with pytest.raises(TypeError, match="seed"):
        nbar.synthesize(SPECS / "five-points-timed.json", seed="one")


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address=None)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_a_dask_sweep_equals_the_in_process_sweep(client):
    import nbar.dask

    m = nbar.load(FOUR_BAR)
    vs = variants()
    here = nbar.sweep(m, vs, steps=90)
    for chunks in (1, 3, 12):
        there = nbar.dask.sweep(client, m, vs, chunks=chunks, steps=90)
        assert there.status == here.status
        for key in ("t", "p", "v", "a", "vectors", "drivers"):
            assert np.array_equal(getattr(there, key), getattr(here, key), equal_nan=True), key
    paths = nbar.dask.sweep(client, m, vs, steps=90, keep=["p"])
    assert paths.v is None and paths.vectors is None
    assert np.array_equal(paths.p, here.p) and np.array_equal(nbar.sweep(m, vs, steps=90, keep=["p"]).p, here.p)
    with pytest.raises(ValueError, match="keep"):
        nbar.sweep(m, vs, keep=["q"])


def test_a_dask_synthesis_equals_the_in_process_one(client):
    import nbar.dask

    spec = SPECS / "five-points-timed.json"
    here = nbar.synthesize(spec, restarts=3, candidates=3)
    there = nbar.dask.synthesize(client, spec, restarts=3, candidates=3)
    assert there == here


def test_the_package_imports_and_runs_without_pandas_and_matplotlib():
    code = (
        "import sys; sys.modules['pandas'] = None; sys.modules['matplotlib'] = None\n"
        "import nbar\n"
        f"r = nbar.load({str(FOUR_BAR)!r}).simulate(steps=5)\n"
        "assert r.p.shape == (6, 4, 2)\n"
        "try:\n    r.to_pandas()\nexcept ImportError as e:\n    assert 'pandas' in str(e)\nelse:\n    raise SystemExit('no ImportError')\n"
        "try:\n    r.plot()\nexcept ImportError as e:\n    assert 'matplotlib' in str(e)\nelse:\n    raise SystemExit('no ImportError')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr


def test_pandas_and_plot():
    pd = pytest.importorskip("pandas")
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    run = nbar.load(FOUR_BAR).simulate(steps=36)
    df = run.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == 37
    assert np.array_equal(df["B.x"].to_numpy(), run.joint("B")[:, 0])
    ax = run.plot("B")
    assert len(ax.lines) == 1
    assert nbar.load(FOUR_BAR)._repr_svg_().startswith("<svg")


def test_closed_form_specs_give_designs_through_their_poses():
    import json

    spec = json.loads((SPECS / "motion-5.json").read_text())
    found = nbar.synthesize(spec, candidates=3)
    assert found and found[0].check[0] and found[0].feasible
    poses = np.array(spec["poses"])
    for c in found:
        if not c.check[0]:
            continue
        crank = np.radians(c.crank_deg)
        run = c.mechanism.simulate(times=list(np.abs(crank - crank[0])))
        assert np.allclose(run.joint("C"), poses[:, :2], atol=1e-8)
        assert np.all(c.errors < 1e-8)
    assert nbar.synthesize(SPECS / "function-log.json")[0].feasible


def test_tolerance_bands_over_a_turn_match_the_command_line_and_read_as_a_frame(cli):
    """The bands of the four-bar with holes and lengths ±0.05: a ground pivot's worst case is 2t
    (both coordinates) and its RSS t√2; each joint's widest band is the one `nbar check
    --tolerance` prints; bad tolerances are ValueErrors; the frame has a row per step and joint."""
    m = nbar.load(FOUR_BAR)
    b = m.tolerance_bands(0.05)
    assert b.worst.shape == (361, 4) and b.rss.shape == (361, 4) and len(b.t) == 361
    o2 = b.joints.index("O2")
    assert np.allclose(b.worst[:, o2], 0.1) and np.allclose(b.rss[:, o2], 0.05 * np.sqrt(2))
    out = cli("check", str(FOUR_BAR), "--tolerance", "0.05")
    assert out.returncode == 0, out.stderr
    rows = out.stdout.split("tolerance bands over the run")[1].split("  ranked at")[0].splitlines()[2:]
    for line in rows:
        cells = line.split()
        worst, _, lead = b.widest(cells[0])
        assert abs(float(cells[1]) - worst) <= 1e-9 * (1 + worst), line
        assert line.rstrip().endswith(lead), line
    frame = b.to_frame()
    assert len(frame) == 361 * 4 and set(frame.columns) == {"t", "joint", "worst", "rss", "leading"}
    with pytest.raises(ValueError, match="finite non-negative"):
        m.tolerance_bands(-1.0)
    with pytest.raises(ValueError, match="as large as the length"):
        m.tolerance_bands(0.0, lengths=100.0)
    with pytest.raises(KeyError, match="no joint"):
        b.widest("Q")


DRAG_LINK = json.loads((EXAMPLES[0].parents[2] / "tests" / "data" / "drag-link-interference.json").read_text())


def test_interference_reads_as_a_frame_and_matches_the_closed_form_and_the_command_line(cli):
    """A drag link whose crank sweeps over the pin O4: the frame's row for that pair has the least
    clearance −R (R = 0.1 + 0.05) and the first contact at θ = 2π − asin(R) (d = 1); the same rows
    as `nbar check --interference`; the suggested layers leave one pair touching, which no layers
    can part; Jansen's leg keeps clear; bad shapes are refused on loading, naming the item."""
    m = nbar.load(DRAG_LINK)
    frame = m.interference()
    assert list(frame["least"]) == sorted(frame["least"])
    row = frame[(frame["a"] == "pin O4") & (frame["b"] == "L2")].iloc[0]
    assert abs(row["least"] + 0.15) < 1e-9 and row["contact"]
    assert abs(row["contact_driver"] - (2 * np.pi - np.arcsin(0.15))) < 1e-10
    assert int(frame["contact"].sum()) == 3
    path = EXAMPLES[0].parents[2] / "tests" / "data" / "drag-link-interference.json"
    out = cli("check", str(path), "--interference")
    assert out.returncode == 0, out.stderr
    lines = [line for line in out.stdout.splitlines() if " – " in line and "least clearance" in line]
    assert len(lines) == len(frame)
    for line, (_, r) in zip(lines, frame.iterrows()):
        assert line.strip().startswith(f"{r['a']} – {r['b']}"), line
        value = float(line.split("least clearance ")[1].split()[0])
        assert abs(value - r["least"]) < 1e-9, line
    layers, remaining = m.suggest_layers()
    assert remaining == 1 and set(layers) == {"L2", "L3", "L4"} and layers["L2"] != layers["L3"]
    assert not nbar.load(EXAMPLES[[p.stem for p in EXAMPLES].index("jansen")]).interference()["contact"].any()
    bad = dict(DRAG_LINK, shapes={"links": {"L3": {"layer": 2.5}}})
    with pytest.raises(nbar.ModelError, match=r"shapes\.links\.L3: layer: 2\.5 is not a whole number"):
        nbar.load(bad)
