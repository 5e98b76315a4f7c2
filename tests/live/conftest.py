"""A franka-sim FR3 for the live tests: its own virtual environment (franka-sim pins NumPy 1.26 and MuJoCo < 3.3),
made by the tests themselves and cached, and nsmo's launcher (``nsmo/live/franka_sim_server.py``) started in it per
test on a loopback address of its own. The tests fail, not skip, when it cannot start."""

import json
import os
import socket
import subprocess
import time
import venv
from pathlib import Path

import pytest

import nsmo.live

FRANKA_SIM = "franka-sim==1.1.7"
LAUNCHER = Path(nsmo.live.__file__).parent / "franka_sim_server.py"
VENV = Path(os.environ.get("NSMO_FRANKA_SIM_VENV", Path.home() / ".cache" / "nsmo" / "franka-sim-venv"))
#: libfranka's command port is fixed; each server gets a loopback address of its own instead.
PORT = 1337


def _python() -> Path:
    return VENV / "bin" / "python"


@pytest.fixture(scope="session")
def franka_python() -> Path:
    """franka-sim's interpreter, its environment created (once; then cached) if missing."""
    ready = _python().exists() and subprocess.run([str(_python()), "-c", "import franka_sim, mujoco"],
                                                  capture_output=True).returncode == 0
    if not ready:
        VENV.parent.mkdir(parents=True, exist_ok=True)
        venv.create(VENV, with_pip=True, clear=True)
        proc = subprocess.run([str(_python()), "-m", "pip", "install", "-q", FRANKA_SIM], capture_output=True,
                              text=True, timeout=900)
        if proc.returncode != 0:
            pytest.fail(f"cannot install {FRANKA_SIM} into {VENV}: {proc.stderr[-2000:]}")
    return _python()


@pytest.fixture(scope="session")
def fr3_urdf(franka_python, tmp_path_factory) -> Path:
    """The FR3 URDF franka-sim serves, copied beside nothing (its meshes are not needed for dynamics)."""
    out = subprocess.run([str(franka_python), "-c", "from franka_sim import FrankaSimServer as S; print(S.DEFAULT_ARM_URDF)"],
                         capture_output=True, text=True, check=True).stdout.strip()
    dest = tmp_path_factory.mktemp("fr3") / "fr3.urdf"
    dest.write_text(Path(out).read_text())
    return dest


def _free_host() -> str:
    for last in range(2 + os.getpid() % 200, 254):
        host = f"127.0.0.{last}"
        with socket.socket() as s:
            try:
                s.bind((host, PORT))
                return host
            except OSError:
                continue
    pytest.fail("no free loopback address for a franka-sim server")


class Server:
    """A running launcher: its address, its ground truth, and a way to read it."""

    def __init__(self, host, proc, truth, log):
        self.host, self.proc, self.truth, self.log = host, proc, truth, log
        self.address = f"franka://{host}"
        # franka-sim applies a torque write 2 periods after the loop otherwise counts it as acting (measured by
        # benchmarks/live_latency.py on a recorded trajectory start)
        self.drive_address = f"franka://{host}?latency=2"

    def events(self) -> list:
        return [json.loads(line) for line in self.truth.read_text().splitlines() if line.strip()]

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


@pytest.fixture
def franka_server(franka_python, tmp_path):
    """A factory: ``franka_server(config)`` starts a launcher with that scene and waits until it accepts a client."""
    started = []

    def start(config: dict | None = None, timeout: float = 90.0) -> Server:
        host = _free_host()
        cfg, truth, log = tmp_path / f"scene-{host}.json", tmp_path / f"truth-{host}.jsonl", tmp_path / f"sim-{host}.log"
        cfg.write_text(json.dumps(config or {}))
        proc = subprocess.Popen([str(franka_python), str(LAUNCHER), "--host", host, "--port", str(PORT), "--config",
                                 str(cfg), "--truth", str(truth), "--mjcf", str(tmp_path / f"fr3-{host}.xml")],
                                stdout=open(log, "w"), stderr=subprocess.STDOUT, start_new_session=True)
        server = Server(host, proc, truth, log)
        started.append(server)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:      # the server logs this once it listens and its physics runs
            if proc.poll() is not None:
                pytest.fail(f"the franka-sim launcher exited ({proc.returncode}): {log.read_text()[-3000:]}")
            if "Server running in background thread" in log.read_text():
                time.sleep(0.3)
                return server
            time.sleep(0.2)
        pytest.fail(f"the franka-sim launcher did not listen on {host}:{PORT} within {timeout:g} s: "
                    f"{log.read_text()[-3000:]}")

    yield start
    for server in started:
        server.stop()
