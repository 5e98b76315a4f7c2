"""`nsmo` commands of report/ run end to end (moved from tests/report/test_viz.py)."""

import matplotlib.image as mpimg
import numpy as np
from nsmo.report.plots import FIGURES


def test_figures_are_sensible_pngs(tmp_path):
    from nsmo.cli import main

    out = tmp_path / "run"
    assert main(["run", "paper-2dof", "--duration", "4", "--out", str(out), "--no-html"]) == 0
    assert not (out / "replay.html").exists()
    for name in FIGURES:
        img = mpimg.imread(out / name)
        h, w = img.shape[:2]
        assert w >= 800 and h >= 250, name
        rgb = img[..., :3]
        assert rgb.std() > 0.05, f"{name} looks blank"
        # Lines of several colours were drawn (not a single-colour image).
        colours = np.unique((rgb.reshape(-1, 3) * 8).astype(int), axis=0)
        assert len(colours) > 20, name
