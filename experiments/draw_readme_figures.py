"""The README's pictures: one of each map generator, and a planned, smoothed and timed path.

    python experiments/draw_readme_figures.py     # writes docs/images/*.png

Every picture comes from the public API (``tgaco_jax.maps`` generators, ``tgaco_jax.plan``,
``tgaco_jax.smooth``, ``tgaco_jax.viz.plot_paths``) with fixed seeds, so it is the same on
every machine.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import tgaco_jax as tj
from tgaco_jax.maps import city, random_boxes, terrain, walls
from tgaco_jax.viz import plot_paths, save_figure

OUT = Path(__file__).resolve().parents[1] / "docs" / "images"
SHAPE = (30, 30, 20)
START, GOAL = (0, 0, 0), (29, 29, 19)


def generators() -> Path:
    """A 2x2 figure: city, walls, terrain and random_boxes on 30x30x20, each with its A* path."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 10), dpi=110)
    calls = [
        ("city(shape, fill=0.25, seed=1)", city(SHAPE, 0.25, seed=1)),
        ("walls(shape, fill=0.25, seed=1)", walls(SHAPE, 0.25, seed=1)),
        ("terrain(shape, fill=0.25, seed=1)", terrain(SHAPE, 0.25, seed=1)),
        ("random_boxes(shape, fill=0.25, seed=1)", random_boxes(SHAPE, 0.25, seed=1)),
    ]
    for i, (title, occ) in enumerate(calls):
        ax = fig.add_subplot(2, 2, i + 1, projection="3d", computed_zorder=False)
        res = tj.plan(occ, START, GOAL, algorithm="astar")
        plot_paths(occ, {"A*": res.path}, ax=ax, start=START, goal=GOAL, title=title)
    fig.subplots_adjust(left=0.0, right=0.98, bottom=0.03, top=0.95, wspace=0.05, hspace=0.12)
    return save_figure(fig, OUT / "generators.png")


def timed_plan() -> Path:
    """TGACO-plus on walls-30, smoothed and timed (v_max 2, a_max 1), with its corridor:
    the three panels."""
    md = tj.load_map("walls-30")
    res = tj.plan(md, algorithm="tgaco-plus", seed=0)
    sm = tj.smooth(res.path, md.occupancy, v_max=2.0, a_max=1.0)
    assert sm.timed is not None
    fig = plot_paths(
        md.occupancy,
        {"tgaco-plus": res.path},
        trajectories={"tgaco-plus": sm.timed.position},
        speeds={"tgaco-plus": sm.timed.speed},
        start=md.start,
        goal=md.goal,
        title=f"tgaco-plus on walls-30, smoothed and timed: {sm.timed.duration:.1f} s",
        layout="panels",
        view=(35.0, -110.0),
        boxes=sm.extras.get("corridor"),
    )
    return save_figure(fig, OUT / "plan_walls30.png")


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    np.seterr(all="ignore")
    for p in (generators(), timed_plan()):
        print(f"wrote {p}")


if __name__ == "__main__":
    main()
