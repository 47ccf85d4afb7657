"""Map helpers: inflate (against a brute-force ball), threshold and free_is_one in plan()."""

from __future__ import annotations

import itertools
import json

import hypothesis.extra.numpy as hnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import tgaco_jax as tj
from tgaco_jax.cli import main
from tgaco_jax.world import as_occupancy, inflate


def brute_inflate(occ: np.ndarray, r: float, edges: bool) -> np.ndarray:
    """Blocked where some blocked cell (or, with edges, some cell outside) is within r."""
    out = np.zeros_like(occ)
    shape = np.array(occ.shape)
    r2 = r * r * (1 + 1e-9)  # inclusive, as inflate documents (sqrt(3) reaches distance sqrt(3))
    blocked = [tuple(c) for c in np.argwhere(occ)]
    for c in itertools.product(*map(range, occ.shape)):
        if any(sum((a - b) ** 2 for a, b in zip(c, bc, strict=True)) <= r2 for bc in blocked):
            out[c] = True
        elif edges:
            # the nearest cell outside the box along one axis is at distance min(c+1, n-c)
            gap = min(min(ci + 1, n - ci) for ci, n in zip(c, shape, strict=True))
            out[c] = gap * gap <= r2
    return out


@settings(max_examples=40, deadline=None)
@given(
    occ=hnp.arrays(np.bool_, st.tuples(*[st.integers(1, 6)] * 3), elements=st.booleans()),
    r=st.sampled_from([0.0, 0.5, 1.0, 1.2, 1.5, np.sqrt(2.0), np.sqrt(3.0), 2.0, 2.3]),
    edges=st.booleans(),
)
def test_inflate_is_the_exact_ball_dilation(occ, r, edges):
    np.testing.assert_array_equal(inflate(occ, r, edges=edges), brute_inflate(occ, r, edges))


def test_inflate_reaches_a_radius_given_as_a_square_root():
    """np.sqrt(3) ** 2 is 2.9999999999999996 in floats: the corner at distance √3 is still in."""
    occ = np.zeros((2, 2, 2), bool)
    occ[0, 0, 0] = True
    assert inflate(occ, np.sqrt(3.0)).all() and not inflate(occ, 1.7).all()


def test_inflate_by_hand():
    """One blocked cell: radius 1 adds its 6 axis neighbours, 1.5 the 12 face diagonals too,
    sqrt(3) the 8 corners: 7, 19 and 27 cells."""
    occ = np.zeros((5, 5, 5), bool)
    occ[2, 2, 2] = True
    assert [int(inflate(occ, r).sum()) for r in (0, 0.99, 1, 1.5, np.sqrt(3))] == [1, 1, 7, 19, 27]
    assert inflate(occ, 0) is not occ  # a copy, never the caller's array


@pytest.mark.parametrize(
    "radius, message",
    [(-1, "finite number >= 0"), (float("inf"), "finite number >= 0"), ("2", "a number")],
)
def test_inflate_refuses_a_bad_radius(radius, message):
    with pytest.raises(ValueError, match=message):
        inflate(np.zeros((3, 3, 3), bool), radius)


def test_threshold_reads_a_probability_map():
    p = np.array([0.0, 0.49, 0.5, 0.9]).reshape(1, 1, 4)
    np.testing.assert_array_equal(as_occupancy(p, threshold=0.5)[0, 0], [0, 0, 1, 1])
    np.testing.assert_array_equal(
        as_occupancy(p, threshold=0.5, free_is_one=True)[0, 0], [1, 1, 0, 0]
    )
    with pytest.raises(ValueError, match=r"found 0.49 at \(0, 0, 1\); for other values give a"):
        as_occupancy(p)
    with pytest.raises(ValueError, match="NaN at"):
        as_occupancy(np.full((1, 1, 2), np.nan), threshold=0.5)
    with pytest.raises(ValueError, match="finite number"):
        as_occupancy(p, threshold=float("nan"))


def test_plan_takes_free_is_one_and_threshold_for_arrays_and_files(tmp_path):
    occ = np.zeros((4, 4, 4), bool)
    occ[1:3, 1:3, :] = True
    want = tj.plan(occ, algorithm="astar")
    paper = tj.plan((~occ).astype(np.uint8), algorithm="astar", free_is_one=True)
    np.testing.assert_array_equal(paper.path, want.path)
    probs = np.where(occ, 0.8, 0.1)
    np.testing.assert_array_equal(tj.plan(probs, algorithm="astar", threshold=0.5).path, want.path)
    f = tmp_path / "p.npy"
    np.save(f, probs)
    np.testing.assert_array_equal(tj.plan(str(f), algorithm="astar", threshold=0.5).path, want.path)
    with pytest.raises(ValueError, match="paper-20: threshold applies to .npy/.npz files only"):
        tj.plan("paper-20", algorithm="astar", threshold=0.5)


def test_cli_inflate_and_threshold(tmp_path, capsys):
    occ = np.zeros((9, 9, 9), np.float32)
    occ[4, :, :6] = 0.9  # a wall with a gap above z = 5
    f = tmp_path / "m.npy"
    np.save(f, occ)
    out = tmp_path / "r.json"
    args = ["plan", "--map", str(f), "--algorithm", "astar", "--threshold", "0.5"]
    assert main([*args, "--start", "0,4,0", "--goal", "8,4,0", "--json", str(out)]) == 0
    capsys.readouterr()
    # a vehicle of radius 1.5 keeps off the wall: the path clears it by more than 1.5 cells
    grown = tmp_path / "g.json"
    rc = main(
        [*args, "--start", "0,4,0", "--goal", "8,4,0", "--inflate", "1.5", "--json", str(grown)]
    )
    assert rc == 0
    wall = np.argwhere(occ >= 0.5)
    for doc, clear in ((json.loads(out.read_text()), 1.0), (json.loads(grown.read_text()), 1.5)):
        path = np.asarray(doc["path"])
        gap = np.sqrt(((path[:, None, :] - wall[None, :, :]) ** 2).sum(-1)).min()
        assert gap > clear if clear > 1.0 else gap >= 1.0
    assert json.loads(grown.read_text())["extras"]["map_options"]["inflate"] == 1.5
    rc = main([*args, "--start", "3,4,0", "--goal", "8,4,0", "--inflate", "1.5"])
    err = capsys.readouterr().err
    assert rc == 2 and "--inflate 1.5" in err and len(err.strip().splitlines()) == 1
