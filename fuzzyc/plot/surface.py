"""Control surface of an output over two inputs, the others held (MATLAB's gensurf).

Drawn twice side by side: as a 3D surface, and as a heatmap that is easier to read values off.
"""

from __future__ import annotations

import numpy as np

from fuzzyc.plot import figure


def surface_grid(kernel, rulebook, x: str, y: str, hold: dict[str, float], grid: int, output: str):
    """(X, Y, Z) arrays of the output over the x/y ranges; every other input at ``hold``."""
    names = [i.name for i in kernel.inputs]
    xs = np.linspace(*rulebook.input(x).range, grid)
    ys = np.linspace(*rulebook.input(y).range, grid)
    X, Y = np.meshgrid(xs, ys)
    columns = []
    for name in names:
        if name == x:
            columns.append(X.ravel())
        elif name == y:
            columns.append(Y.ravel())
        else:
            columns.append(np.full(X.size, hold[name]))
    values = np.asarray(kernel(np.column_stack(columns)))
    if values.ndim == 2:
        values = values[:, [o.name for o in kernel.outputs].index(output)]
    return X, Y, values.reshape(X.shape)


def plot_surface(rulebook, kernel, x: str, y: str, hold: dict[str, float], grid: int, output: str, defuzz: str):
    X, Y, Z = surface_grid(kernel, rulebook, x, y, hold, grid, output)
    fig = figure(12, 5)
    ax3d = fig.add_subplot(1, 2, 1, projection="3d")
    ax3d.plot_surface(X, Y, Z, cmap="viridis", linewidth=0, antialiased=True)
    ax3d.set_xlabel(x)
    ax3d.set_ylabel(y)
    ax3d.set_zlabel(output)
    ax2d = fig.add_subplot(1, 2, 2)
    image = ax2d.pcolormesh(X, Y, Z, cmap="viridis", shading="auto")
    fig.colorbar(image, ax=ax2d, label=output)
    ax2d.set_xlabel(x)
    ax2d.set_ylabel(y)
    held = ", ".join(f"{k} = {v:g}" for k, v in hold.items() if k not in (x, y))
    fig.suptitle(f"{rulebook.name}: {output} over {x} x {y}" + (f" ({held})" if held else "") + f" [{defuzz}]")
    return fig
