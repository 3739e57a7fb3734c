"""Pictures: the paper's Fig. 5 training curves and Fig. 4-style trajectories.

matplotlib is optional (`pip install fuzzyc[plot]`) and imported only here, only when drawing.
"""

from __future__ import annotations

import math
from pathlib import Path

INSTALL_HINT = "matplotlib is not installed, so no pictures: pip install 'fuzzyc[plot]'"


class PlotUnavailable(RuntimeError):
    pass


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")  # files only; never needs a display
        import matplotlib.pyplot as plt
    except ImportError:
        raise PlotUnavailable(INSTALL_HINT) from None
    return plt


def training_curves(records: list[dict], path: str | Path, title: str = "") -> Path:
    """Episode reward, average reward and episode Q0 against the episode number (Fig. 5)."""
    plt = _pyplot()
    episodes = [r["episode"] for r in records]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(episodes, [r["reward"] for r in records], color="#9ecae1", lw=0.8, label="Episode reward")
    ax.plot(episodes, [r["average_reward"] for r in records], color="#08519c", lw=1.6, label="Average reward")
    q0 = [r["q0"] if r.get("q0") is not None else math.nan for r in records]
    ax.plot(episodes, q0, color="#e6550d", lw=0.9, label="Episode Q0")
    ax.set_xlabel("Episode number")
    ax.set_ylabel("Episode reward")
    ax.set_title(title or "Training progress")
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def trajectories(paths: list[dict], path: str | Path, title: str, map_yaml: str | None = None) -> Path:
    """Sample trajectories (x, y) with start and end marks; the map image underneath when the
    map is a ROS map_server YAML file (origin = lower-left pixel, row 0 = top)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 7))
    if map_yaml:
        _draw_ros_map(ax, map_yaml)
    for item in paths:
        xy = item["xy"]
        if len(xy) == 0:
            continue
        xs, ys = [p[0] for p in xy], [p[1] for p in xy]
        colour = "#2ca25f" if item["success"] else "#de2d26"
        ax.plot(xs, ys, color=colour, lw=1.0, alpha=0.85)
        ax.plot(xs[0], ys[0], "o", color="#3182bd", ms=4)
        ax.plot(xs[-1], ys[-1], "x" if item["collision"] else "s", color=colour, ms=5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    ax.plot([], [], color="#2ca25f", label="success")
    ax.plot([], [], color="#de2d26", label="collision / failure")
    ax.plot([], [], "o", color="#3182bd", label="start")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _draw_ros_map(ax, map_yaml: str) -> None:
    import yaml

    try:
        meta = yaml.safe_load(Path(map_yaml).read_text())
        image = plt_imread(Path(map_yaml).parent / meta["image"])
    except Exception:  # a picture is a nicety: never fail an evaluation over it
        return
    resolution = float(meta["resolution"])
    x0, y0 = float(meta["origin"][0]), float(meta["origin"][1])
    height, width = image.shape[:2]
    ax.imshow(image, cmap="gray", extent=(x0, x0 + width * resolution, y0, y0 + height * resolution), origin="upper")


def plt_imread(path: Path):
    """Read PGM (P5) ourselves; other formats through matplotlib."""
    import numpy as np

    data = path.read_bytes()
    if data[:2] == b"P5":
        tokens, index = [], 2
        while len(tokens) < 3:
            while data[index : index + 1].isspace():
                index += 1
            if data[index : index + 1] == b"#":
                index = data.index(b"\n", index)
                continue
            start = index
            while not data[index : index + 1].isspace():
                index += 1
            tokens.append(int(data[start:index]))
        width, height, maxval = tokens
        dtype = np.uint8 if maxval < 256 else ">u2"
        return np.frombuffer(data, dtype=dtype, count=width * height, offset=index + 1).reshape(height, width)
    import matplotlib.image

    return matplotlib.image.imread(path)
