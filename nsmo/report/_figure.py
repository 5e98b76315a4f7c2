"""One style for every figure nsmo writes: fonts a person reads at 100 % zoom, one way to open and save."""

from __future__ import annotations

from pathlib import Path

LABEL, LEGEND, NOTE, TITLE = 11, 10, 10, 13      # points; the ticks take LABEL - 1
DPI = 100
_RC = {"font.size": LABEL, "xtick.labelsize": LABEL - 1, "ytick.labelsize": LABEL - 1, "legend.fontsize": LEGEND,
       "axes.labelsize": LABEL, "figure.titlesize": TITLE}


def subplots(n: int, ncols: int = 1, height: float = 1.9, **kw):
    """``plt.subplots(n, ncols)`` 11 in wide, ``height`` per row, shared time axis, in nsmo's style (Agg backend)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with plt.rc_context(_RC):
        fig, axes = plt.subplots(n, ncols, figsize=(11, max(2.8, height * n)), sharex=True, squeeze=False, **kw)
    for a in axes.flat:                     # ticks are made when drawn, outside the rc context: set them here
        a.tick_params(labelsize=LABEL - 1)
    return fig, axes


def save(fig, path: Path, title: str, xlabel: str = "t [s]") -> Path:
    """Title, time label, tight layout, write ``path`` and close the figure."""
    import matplotlib.pyplot as plt

    fig.suptitle(title, fontsize=TITLE)
    fig.supxlabel(xlabel, fontsize=LABEL)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path
