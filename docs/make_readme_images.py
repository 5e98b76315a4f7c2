"""Make the README's two pictures: a frame of the paper-2dof replay and Fig. 4.

    python docs/make_readme_images.py      # needs Chromium for the replay screenshot

Writes docs/images/replay.png and docs/images/fig4_disturbance.png.
"""

import shutil
import subprocess
import tempfile
from pathlib import Path

from nsmo.report.experiment import write_experiment
from nsmo.sim import load_scenario, run_experiment

here = Path(__file__).parent / "images"
here.mkdir(exist_ok=True)
with tempfile.TemporaryDirectory() as tmp:
    sc = load_scenario("paper-2dof")
    write_experiment(sc, run_experiment(sc), tmp)
    shutil.copy(Path(tmp) / "fig4_disturbance.png", here / "fig4_disturbance.png")
    html = Path(tmp) / "replay.html"
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    profile = tempfile.mkdtemp()
    subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                    "--disable-background-networking", "--disable-component-update", "--disable-sync",
                    "--enable-unsafe-swiftshader", "--use-angle=swiftshader", f"--user-data-dir={profile}",
                    "--window-size=900,600", "--virtual-time-budget=10000",
                    f"--screenshot={here / 'replay.png'}", html.as_uri() + "#t=5.06"], check=True,
                   capture_output=True)
    shutil.rmtree(profile, ignore_errors=True)
print(f"wrote {here / 'replay.png'} and {here / 'fig4_disturbance.png'}")
