"""What the figure modules share: matplotlib without a screen, a titled grid of panels, an atomic PNG write."""

from __future__ import annotations

from pathlib import Path

from agv_mj.formats.files import atomic_write


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, bbox_inches="tight", format=path.suffix.lstrip(".") or "png"))
    _plt().close(fig)
    return path


def _panels(title, n, ncol=2):
    plt = _plt()
    nrow = -(-n // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.2 * ncol, 3.0 * nrow), squeeze=False, layout="constrained")
    fig.suptitle(title, fontsize=11)
    return fig, list(axes.flat)
