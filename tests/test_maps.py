"""Tests of tgaco_jax.maps: readers/writers, generators, reachability, built-in maps."""

from __future__ import annotations

import heapq
import importlib.util
import itertools
import math
import re
from collections import deque
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from tgaco_jax.maps import (
    BUILTIN_SPECS,
    DEFAULT_MAP,
    GENERATORS,
    MapData,
    Scenario,
    builtin_map,
    builtin_names,
    builtin_path,
    city,
    default_endpoints,
    list_maps,
    load_3dmap,
    load_3dscen,
    load_map,
    load_npz,
    random_boxes,
    reachable,
    save_3dmap,
    save_3dscen,
    save_map,
    shells,
    step_distances,
    walls,
)
from tgaco_jax.world import CORNER_RULES, MOVE_LENGTHS, MOVES, legal_move_mask

REPO = Path(__file__).resolve().parents[1]
WARFRAME = Path(__file__).resolve().parents[2] / "shared" / "data" / "warframe"


def rand_occ(shape=(6, 5, 4), p=0.3, seed=0) -> np.ndarray:
    return np.random.default_rng(seed).random(shape) < p


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


# --------------------------------------------------------------------------- NumPy files


def test_npy_round_trip(tmp_path):
    """save_map/load_map keep a .npy occupancy exactly; no start/goal in a .npy."""
    occ = rand_occ()
    save_map(tmp_path / "m.npy", occ)
    data = load_map(tmp_path / "m.npy")
    assert isinstance(data, MapData) and data.name == "m.npy"
    np.testing.assert_array_equal(data.occupancy, occ)
    assert data.occupancy.dtype == np.bool_ and data.start is None and data.goal is None


def test_npy_and_npz_in_the_paper_convention(tmp_path):
    """free_is_one=True reads 0 = obstacle, 1 = free (paper §2.1) from .npy and .npz."""
    occ = rand_occ()
    paper = (~occ).astype(np.uint8)  # 1 = free
    np.save(tmp_path / "p.npy", paper)
    np.savez(tmp_path / "p.npz", occupancy=paper)
    for name in ("p.npy", "p.npz"):
        np.testing.assert_array_equal(load_map(tmp_path / name, free_is_one=True).occupancy, occ)
        np.testing.assert_array_equal(load_map(tmp_path / name).occupancy, ~occ)


def test_npz_round_trip_with_start_goal_and_name(tmp_path):
    """Our .npz stores occupancy, start, goal and name, and reads them back."""
    occ = rand_occ()
    occ[0, 0, 0] = occ[-1, -1, -1] = False
    save_map(tmp_path / "m.npz", occ, (0, 0, 0), (5, 4, 3), name="mine")
    data = load_map(str(tmp_path / "m.npz"))
    np.testing.assert_array_equal(data.occupancy, occ)
    assert data.name == "mine"
    assert data.start.dtype == np.int32 and tuple(data.start) == (0, 0, 0)
    assert tuple(data.goal) == (5, 4, 3)


def test_npz_with_a_single_array_of_any_key(tmp_path):
    """A .npz without 'occupancy' but with one array uses that array."""
    occ = rand_occ()
    np.savez(tmp_path / "one.npz", grid=occ.astype(np.int8))
    data = load_map(tmp_path / "one.npz")
    np.testing.assert_array_equal(data.occupancy, occ)
    assert data.start is None and data.name == "one.npz"


def test_npz_errors_name_the_file_and_the_problem(tmp_path):
    """Several arrays but no 'occupancy', bad values, a blocked start: one clear line each."""
    np.savez(tmp_path / "two.npz", a=np.zeros((2, 2, 2)), b=np.zeros((2, 2, 2)))
    with pytest.raises(ValueError, match=r"two\.npz: no 'occupancy' array among \['a', 'b'\]"):
        load_map(tmp_path / "two.npz")
    np.savez(tmp_path / "vals.npz", occupancy=np.full((2, 2, 2), 3))
    with pytest.raises(ValueError, match=r"vals\.npz: occupancy must be boolean-like"):
        load_map(tmp_path / "vals.npz")
    np.savez(tmp_path / "flat.npz", occupancy=np.zeros((4, 4), bool))
    with pytest.raises(ValueError, match="3D"):
        load_map(tmp_path / "flat.npz")
    np.savez(tmp_path / "st.npz", occupancy=np.ones((2, 2, 2), bool), start=np.zeros(3, int))
    with pytest.raises(ValueError, match=r"st\.npz: start \(0, 0, 0\) is on a blocked cell"):
        load_map(tmp_path / "st.npz")
    np.savez(tmp_path / "big.npz", occupancy=np.zeros((2, 2, 2)), goal=np.array([2**40, 0, 0]))
    with pytest.raises(ValueError, match=r"big\.npz: goal: coordinates .* too large"):
        load_map(tmp_path / "big.npz")
    write(tmp_path / "junk.npz", "not a zip")
    with pytest.raises(ValueError, match=r"junk\.npz: not a readable \.npz"):
        load_map(tmp_path / "junk.npz")
    np.save(tmp_path / "obj.npy", np.array([None, 1], dtype=object), allow_pickle=True)
    with pytest.raises(ValueError, match=r"obj\.npy: not a readable \.npy"):
        load_map(tmp_path / "obj.npy")


# --------------------------------------------------------------------------- .3dmap / .3dscen


def test_3dmap_round_trip_and_format(tmp_path):
    """save_3dmap writes 'voxel X Y Z' then blocked voxels row-major; load_3dmap reads it back."""
    occ = rand_occ()
    save_map(tmp_path / "m.3dmap", occ)
    lines = (tmp_path / "m.3dmap").read_text().splitlines()
    assert lines[0] == "voxel 6 5 4" and len(lines) == 1 + occ.sum()
    assert lines[1:] == [f"{x} {y} {z}" for x, y, z in np.argwhere(occ)]
    data = load_map(tmp_path / "m.3dmap")
    np.testing.assert_array_equal(data.occupancy, occ)
    assert data.start is None and data.name == "m.3dmap"
    save_3dmap(tmp_path / "n.3dmap", occ.astype(np.uint8))
    assert (tmp_path / "n.3dmap").read_text() == (tmp_path / "m.3dmap").read_text()


def test_3dmap_empty_map_and_blank_lines(tmp_path):
    """A map without voxels is all free; blank lines are skipped."""
    np.testing.assert_array_equal(
        load_3dmap(write(tmp_path / "e.3dmap", "voxel 2 3 4\n")), np.zeros((2, 3, 4), bool)
    )
    occ = load_3dmap(write(tmp_path / "b.3dmap", "voxel 2 2 2\n\n1 0 1\n  \n"))
    assert occ.sum() == 1 and occ[1, 0, 1]


@pytest.mark.parametrize(
    ("text", "line", "what"),
    [
        ("", 1, "header"),
        ("voxl 2 2 2\n", 1, "bad header"),
        ("voxel 2 2\n0 0 0\n", 1, "bad header"),
        ("voxel 2 0 2\n", 1, "positive"),
        ("voxel 2 2 2\n0 0 0\n1 1\n", 3, "expected 3 fields"),
        ("voxel 2 2 2\n0 0 0 0\n", 2, "expected 3 fields"),
        ("voxel 2 2 2\n0 0 0\n0 x 1\n", 3, "'x' is not an integer"),
        ("voxel 2 2 2\n0 0 0.5\n", 2, "'0.5' is not an integer"),
        ("voxel 2 2 2\n0 0 0\n\n2 0 0\n", 4, r"\(2, 0, 0\) is outside the declared size"),
        ("voxel 2 2 2\n-1 0 0\n", 2, "outside"),
        ("voxel 2 2 2\n0 0 0\n1 99999999999999999999 0\n", 3, "out of range"),
        ("voxel 100000 100000 100000\n", 1, "too large"),
    ],
)
def test_malformed_3dmap_errors_name_the_file_and_line(tmp_path, text, line, what):
    """Every malformed .3dmap error is 'file:LINE: what is wrong'."""
    path = write(tmp_path / "bad.3dmap", text)
    with pytest.raises(ValueError, match=what) as e:
        load_map(path)
    assert str(e.value).startswith(f"{path}:{line}: ")
    assert "\n" not in str(e.value)


def test_3dscen_round_trip(tmp_path):
    """save_3dscen/load_3dscen keep starts, goals, costs and ratios."""
    scen = [
        Scenario(np.array([0, 1, 2], np.int32), np.array([3, 2, 1], np.int32), 4.24264069, 1.0),
        Scenario(np.array([5, 4, 3], np.int32), np.array([0, 0, 0], np.int32), 7.5, 1.25),
    ]
    save_3dscen(tmp_path / "m.3dmap.3dscen", "m.3dmap", scen)
    lines = (tmp_path / "m.3dmap.3dscen").read_text().splitlines()
    assert lines[:2] == ["version 1", "m.3dmap"]
    got = load_3dscen(tmp_path / "m.3dmap.3dscen", shape=(6, 5, 4))
    assert len(got) == 2
    for a, b in zip(got, scen, strict=True):
        assert a.start.dtype == np.int32 and a.goal.dtype == np.int32
        np.testing.assert_array_equal(a.start, b.start)
        np.testing.assert_array_equal(a.goal, b.goal)
        assert a.optimal_cost == pytest.approx(b.optimal_cost, abs=1e-8)
        assert a.ratio == pytest.approx(b.ratio, abs=1e-3)


@pytest.mark.parametrize(
    ("text", "line", "what"),
    [
        ("", 1, "expected 'version 1'"),
        ("version 2\nm\n", 1, "expected 'version 1'"),
        ("version 1\n", 2, "missing map name"),
        ("version 1\nm\n0 0 0 1 1 1 1.7\n", 3, "expected 8 fields"),
        ("version 1\nm\n0 0 0 1 1 1 1.7 1.0\n0 0 a 1 1 1 1.7 1.0\n", 4, "'a' is not an integer"),
        ("version 1\nm\n0 0 0 1 1 1 nan 1.0\n", 3, "'nan' is not a finite number"),
        ("version 1\nm\n0 0 0 9 1 1 1.7 1.0\n", 3, r"goal \(9, 1, 1\) is outside"),
        ("version 1\nm\n0 0 0 1 1 1 1.7 1.0\n0 0 0 1 1 4294967296 1 1\n", 4, "int32 range"),
    ],
)
def test_malformed_3dscen_errors_name_the_file_and_line(tmp_path, text, line, what):
    """Every malformed .3dscen error is 'file:LINE: what is wrong'."""
    path = write(tmp_path / "bad.3dmap.3dscen", text)
    with pytest.raises(ValueError, match=what) as e:
        load_3dscen(path, shape=(4, 4, 4))
    assert str(e.value).startswith(f"{path}:{line}: ")


# --------------------------------------------------------------------------- dispatch


def test_unknown_map_name_lists_the_built_in_maps():
    """A name that is neither a file nor a built-in lists every built-in name."""
    with pytest.raises(ValueError, match="unknown map 'paper-21'") as e:
        load_map("paper-21")
    for name in builtin_names():
        assert name in str(e.value)
    with pytest.raises(ValueError, match=r"map file not found.*paper-20"):
        load_map("no/such/file.npy")


def test_unknown_suffixes_list_the_allowed_ones(tmp_path):
    """Loading or saving an unknown suffix names .npy, .npz and .3dmap."""
    path = write(tmp_path / "m.txt", "voxel 1 1 1\n")
    with pytest.raises(
        ValueError, match=r"unknown map file suffix '\.txt'; allowed: \.npy, \.npz, \.3dmap"
    ):
        load_map(path)
    with pytest.raises(ValueError, match=r"allowed: \.npy, \.npz, \.3dmap"):
        save_map(tmp_path / "m.png", np.zeros((2, 2, 2), bool))
    with pytest.raises(ValueError, match="scenarios, not a map"):
        load_map(write(tmp_path / "m.3dmap.3dscen", "version 1\nm\n"))


def test_save_map_stores_endpoints_in_npz_only_and_checks_them(tmp_path):
    """.npy/.3dmap keep only the occupancy; endpoints are still checked in every format."""
    occ = np.zeros((2, 2, 2), bool)
    occ[1, 0, 0] = True
    for name in ("m.npy", "m.3dmap"):
        save_map(tmp_path / name, occ, (0, 0, 0), (1, 1, 1))
        data = load_map(tmp_path / name)
        np.testing.assert_array_equal(data.occupancy, occ)
        assert data.start is None and data.goal is None
        with pytest.raises(ValueError, match=r"goal \(1, 0, 0\) is on a blocked cell"):
            save_map(tmp_path / name, occ, (0, 0, 0), (1, 0, 0))
    with pytest.raises(ValueError, match="free_is_one applies to .npy/.npz files only"):
        load_map(tmp_path / "m.3dmap", free_is_one=True)


def test_default_endpoints_are_the_corners():
    """(0,0,0) and (X-1,Y-1,Z-1) when free; a blocked corner suggests --start/--goal."""
    occ = np.zeros((3, 4, 5), bool)
    s, g = default_endpoints(occ)
    assert s.dtype == np.int32 and tuple(s) == (0, 0, 0) and tuple(g) == (2, 3, 4)
    occ[2, 3, 4] = True
    with pytest.raises(ValueError, match=r"goal corner \(2, 3, 4\) is blocked.*--goal"):
        default_endpoints(occ)


# --------------------------------------------------------------------------- reachability


def python_bfs(occ: np.ndarray, start, rule: str) -> dict[tuple, int]:
    """Reference: BFS from ``start`` with the corner rules spelled out per move (DESIGN §1)."""

    def free(c) -> bool:
        return all(0 <= c[i] < occ.shape[i] for i in range(3)) and not occ[c]

    def legal(c, d) -> bool:
        if rule == "none":
            need = [d]
        elif rule == "sides":
            need = [d] + [tuple(d[i] if j == i else 0 for j in range(3)) for i in range(3) if d[i]]
        else:
            need = [e for e in itertools.product(*[(0, v) if v else (0,) for v in d]) if any(e)]
        return all(free(tuple(c[i] + e[i] for i in range(3))) for e in need)

    start = tuple(int(v) for v in start)
    if not free(start):
        return {}
    dist = {start: 0}
    queue = deque([start])
    moves = [tuple(int(v) for v in m) for m in MOVES]
    while queue:
        c = queue.popleft()
        for d in moves:
            n = (c[0] + d[0], c[1] + d[1], c[2] + d[2])
            if n not in dist and legal(c, d):
                dist[n] = dist[c] + 1
                queue.append(n)
    return dist


SHAPE = (5, 4, 4)
cells = st.tuples(*(st.integers(0, n - 1) for n in SHAPE))


@settings(max_examples=25)
@given(
    occ=hnp.arrays(np.bool_, SHAPE, elements=st.booleans()),
    start=cells,
    goal=cells,
    rule=st.sampled_from(CORNER_RULES),
)
def test_reachable_and_step_distances_agree_with_a_python_bfs(occ, start, goal, rule):
    """The vectorised wavefront gives the same reachability and step counts as a plain BFS."""
    ref = python_bfs(occ, start, rule)
    assert reachable(occ, start, goal, rule) == (goal in ref)
    dist = step_distances(occ, start, rule)
    assert dist.shape == SHAPE and dist.dtype == np.int32
    expected = np.full(SHAPE, -1, np.int32)
    for c, d in ref.items():
        expected[c] = d
    np.testing.assert_array_equal(dist, expected)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("rule", CORNER_RULES)
def test_reachable_on_denser_random_maps(seed, rule):
    """On random 40 %-blocked maps the wavefront and the plain BFS agree for every rule."""
    occ = rand_occ((6, 6, 5), 0.4, seed)
    occ[0, 0, 0] = False
    ref = python_bfs(occ, (0, 0, 0), rule)
    dist = step_distances(occ, (0, 0, 0), rule)
    assert {tuple(int(v) for v in c): int(dist[tuple(c)]) for c in np.argwhere(dist >= 0)} == ref
    for goal in [(5, 5, 4), (5, 0, 4), (0, 5, 0), (3, 2, 2)]:
        assert reachable(occ, (0, 0, 0), goal, rule) == (goal in ref)


def test_reachable_edge_cases():
    """A blocked start or goal is unreachable; a wall cuts the map; start == goal is reachable."""
    occ = np.zeros((4, 4, 4), bool)
    occ[2] = True
    assert not reachable(occ, (0, 0, 0), (3, 3, 3))
    assert reachable(occ, (0, 0, 0), (1, 3, 3))
    assert not reachable(occ, (2, 0, 0), (0, 0, 0)) and not reachable(occ, (0, 0, 0), (2, 1, 1))
    assert reachable(occ, (1, 1, 1), (1, 1, 1))
    with pytest.raises(ValueError, match="outside"):
        reachable(occ, (0, 0, 0), (4, 0, 0))


# --------------------------------------------------------------------------- generators

GEN_SHAPE = (16, 14, 12)


@pytest.mark.parametrize("name", sorted(GENERATORS))
def test_generator_is_deterministic_hits_its_fill_and_keeps_the_goal_reachable(name):
    """Same seed, same map; about `fill` blocked; start, goal and their margin free; goal reachable."""
    gen = GENERATORS[name]
    a = gen(GEN_SHAPE, 0.25, 3)
    b = gen(GEN_SHAPE, 0.25, 3)
    assert a.shape == GEN_SHAPE and a.dtype == np.bool_
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, gen(GEN_SHAPE, 0.25, 4))
    assert abs(a.mean() - 0.25) < 0.04
    assert not a[:2, :2, :2].any() and not a[-2:, -2:, -2:].any()
    assert reachable(a, (0, 0, 0), np.array(GEN_SHAPE) - 1)


@pytest.mark.parametrize("name", sorted(GENERATORS))
@pytest.mark.parametrize("rule", CORNER_RULES)
def test_generator_honours_custom_endpoints_and_rule(name, rule):
    """Custom start/goal stay free (with margin 2) and connected under the requested rule."""
    start, goal = (3, 10, 1), (12, 2, 10)
    occ = GENERATORS[name](GEN_SHAPE, 0.3, 7, start, goal, rule=rule, margin=2)
    assert not occ[1:6, 8:13, 0:4].any() and not occ[10:15, 0:5, 8:13].any()
    assert reachable(occ, start, goal, rule)


def test_walls_are_planes_with_holes_across_the_longest_axis():
    """walls() puts n_walls nearly-full planes across the start→goal axis, each with holes."""
    occ = walls((24, 10, 10), 0.0, 1, n_walls=3, holes=2)
    blocked_per_plane = occ.sum(axis=(1, 2))
    planes = np.flatnonzero(blocked_per_plane > 50)
    assert len(planes) == 3 and planes.min() > 2 and planes.max() < 21
    assert np.all(blocked_per_plane[planes] < 100)  # every wall has holes
    assert reachable(occ, (0, 0, 0), (23, 9, 9))


def test_city_stands_on_the_ground():
    """More of a city is blocked near the ground than near the top (buildings from z = 0)."""
    occ = city((30, 30, 30), 0.25, 2)
    per_level = occ.mean(axis=(0, 1))
    assert per_level[:5].mean() > per_level[-5:].mean()


def test_generator_argument_errors():
    """Bad shape, fill, seed, endpoints and an impossible fill give one clear line each."""
    with pytest.raises(ValueError, match="shape must be three positive integers"):
        random_boxes((4, 4), 0.2, 0)
    with pytest.raises(ValueError, match=r"fill must be in \[0, 0.9\]"):
        random_boxes((4, 4, 4), 1.5, 0)
    with pytest.raises(ValueError, match="seed must be a non-negative integer"):
        random_boxes((4, 4, 4), 0.2, -1)
    with pytest.raises(ValueError, match="start and goal are the same cell"):
        random_boxes((4, 4, 4), 0.2, 0, (1, 1, 1), (1, 1, 1))
    with pytest.raises(ValueError, match=r"goal \(4, 0, 0\) is outside"):
        city((4, 4, 4), 0.2, 0, None, (4, 0, 0))
    with pytest.raises(ValueError, match="unknown corner rule"):
        walls((8, 8, 8), 0.2, 0, rule="diag")
    with pytest.raises(ValueError, match=r"not reachable .* after 2 tries \(seed 0, fill 0.9\)"):
        random_boxes((12, 12, 12), 0.9, 0, max_tries=2)


# --------------------------------------------------------------------------- built-in maps


def diagonal_runs(occ: np.ndarray) -> int:
    """The number of separate blocked stretches on the body diagonal (i, i, i) of a cube."""
    d = occ[np.arange(occ.shape[0]), np.arange(occ.shape[0]), np.arange(occ.shape[0])]
    return int(d[0]) + int(np.count_nonzero(d[1:] & ~d[:-1]))


@pytest.mark.parametrize("spec", BUILTIN_SPECS, ids=lambda s: s.name)
def test_built_in_maps_load_with_their_shape_start_and_goal(spec):
    """Every built-in map loads from the package with its shape, corner start/goal, reachable goal."""
    data = load_map(spec.name)
    n = spec.shape[0]
    assert data.name == spec.name and data.occupancy.shape == (n, n, n)
    assert tuple(data.start) == (0, 0, 0) and tuple(data.goal) == (n - 1, n - 1, n - 1)
    assert data.start.dtype == np.int32 and data.goal.dtype == np.int32
    assert reachable(data.occupancy, data.start, data.goal)
    assert builtin_path(spec.name).is_file()
    np.testing.assert_array_equal(load_npz(builtin_path(spec.name)).occupancy, data.occupancy)
    if spec.name.startswith("paper-open"):
        # the paper's regime: the shortest path only 1-3 % above the free body diagonal
        from tgaco_jax import plan

        detour = plan(data, algorithm="astar").distance / (np.sqrt(3.0) * (n - 1))
        assert 1.01 <= detour <= 1.03
    else:
        assert diagonal_runs(data.occupancy) >= 3  # a planner has to go around, several times


@pytest.mark.parametrize("name", ["paper-20", "paper-30", "paper-100"])
def test_paper_maps_are_20_to_30_percent_blocked(name):
    """The paper-like maps are 20–30 % blocked and block the diagonal in several places."""
    occ = builtin_map(name).occupancy
    assert 0.2 <= occ.mean() <= 0.3
    assert occ[tuple(np.arange(occ.shape[0]) for _ in range(3))].sum() >= 5


def test_list_maps_and_default():
    """list_maps shows every built-in map with its shape, fill and description; the default is one."""
    rows = list_maps()
    assert [r[0] for r in rows] == list(builtin_names())
    assert {r[0] for r in rows} >= {"paper-20", "paper-30", "paper-100", "walls-20", "walls-30"}
    for name, shape, fill, desc in rows:
        assert shape == builtin_map(name).occupancy.shape and 0 < fill < 1 and desc
    assert DEFAULT_MAP == "paper-20" and DEFAULT_MAP in builtin_names()


def test_built_in_files_are_small():
    """The shipped files are packed bits, compressed: a few KiB each."""
    for name in builtin_names():
        assert builtin_path(name).stat().st_size < 64 * 1024


def test_make_maps_check_passes(capsys):
    """experiments/make_maps.py regenerates every built-in map exactly from its recipe."""
    spec = importlib.util.spec_from_file_location(
        "make_maps", REPO / "experiments" / "make_maps.py"
    )
    make_maps = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_maps)
    assert make_maps.main([]) == 0
    out = capsys.readouterr().out
    assert all(re.search(rf"^{re.escape(n)} .* ok$", out, re.M) for n in builtin_names())


# --------------------------------------------------------------------------- the MovingAI data


def astar_cost(legal: np.ndarray, start, goal) -> float:
    """Reference A* (octile heuristic) over a legal-move mask: the cost with lengths 1/√2/√3."""

    def h(c) -> float:
        a, b, m = sorted(abs(int(c[i]) - int(goal[i])) for i in range(3))
        return (math.sqrt(3) - math.sqrt(2)) * a + (math.sqrt(2) - 1) * b + m

    moves = [tuple(int(v) for v in m) for m in MOVES]
    s, g = tuple(int(v) for v in start), tuple(int(v) for v in goal)
    best = {s: 0.0}
    heap = [(h(s), 0.0, s)]
    done = set()
    while heap:
        _, cost, c = heapq.heappop(heap)
        if c == g:
            return cost
        if c in done:
            continue
        done.add(c)
        bits = int(legal[c])
        for k, d in enumerate(moves):
            if bits >> k & 1:
                n = (c[0] + d[0], c[1] + d[1], c[2] + d[2])
                nc = cost + MOVE_LENGTHS[k]
                if nc < best.get(n, math.inf) - 1e-12:
                    best[n] = nc
                    heapq.heappush(heap, (nc + h(n), nc, n))
    return math.inf


def test_real_movingai_map_and_scenarios():
    """Simple.3dmap reads as 105×132×105; its scenarios' optimal costs are those of the strict rule."""
    if not (WARFRAME / "Simple.3dmap").is_file():
        pytest.skip(f"MovingAI data not found at {WARFRAME} (shared/ is expected beside the repo)")
    data = load_map(WARFRAME / "Simple.3dmap")
    occ = data.occupancy
    assert data.name == "Simple.3dmap" and occ.shape == (105, 132, 105) and occ.sum() == 512
    scen = load_3dscen(WARFRAME / "Simple.3dmap.3dscen", shape=occ.shape)
    assert len(scen) == 10000
    starts = np.array([s.start for s in scen])
    goals = np.array([s.goal for s in scen])
    assert not occ[tuple(starts.T)].any() and not occ[tuple(goals.T)].any()
    assert scen[0].optimal_cost == pytest.approx(15.31710829) and scen[0].ratio == 1.054
    assert reachable(occ, scen[0].start, scen[0].goal)
    legal = legal_move_mask(occ, "strict")
    for s in sorted(scen, key=lambda s: s.optimal_cost)[::2000]:
        assert astar_cost(legal, s.start, s.goal) == pytest.approx(s.optimal_cost, abs=1e-6)


def test_shells_are_box_surfaces_with_open_faces_and_doors():
    """One shell (a tiny fill stops after the first): every blocked cell lies on the surface
    of its bounding box, the box's rims are whole, exactly ``open_faces`` faces are empty
    inside and, without doors, the others are whole."""
    for seed in range(4):
        occ = shells((20, 20, 20), 1e-4, seed, max_side=6, open_faces=2, doors=0)
        idx = np.argwhere(occ)
        lo, hi = idx.min(0), idx.max(0)
        box = occ[lo[0] : hi[0] + 1, lo[1] : hi[1] + 1, lo[2] : hi[2] + 1]
        assert np.all(np.array(box.shape) >= 3)
        assert not box[1:-1, 1:-1, 1:-1].any()  # hollow
        empty = 0
        for ax in range(3):
            for end in (0, -1):
                face = np.take(box, end, axis=ax)
                assert (
                    face[0, :].all()
                    and face[-1, :].all()
                    and face[:, 0].all()
                    and face[:, -1].all()
                )
                inside = face[1:-1, 1:-1]
                assert inside.all() or not inside.any()
                empty += int(not inside.any() and inside.size > 0)
        assert empty == 2
    with_doors = shells((20, 20, 20), 1e-4, 0, max_side=6, open_faces=0, doors=6)
    assert with_doors.sum() < shells((20, 20, 20), 1e-4, 0, max_side=6, open_faces=0, doors=0).sum()
    for kw, what in (
        ({"open_faces": 7}, r"open_faces must be an integer in \[0, 6\]"),
        ({"doors": -1}, r"doors must be an integer in \[0, 6\]"),
        ({"max_side": 2}, "max_side must be integers >= 3"),
    ):
        with pytest.raises(ValueError, match=what):
            shells((10, 10, 10), 0.01, 0, **kw)
