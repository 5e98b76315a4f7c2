"""Every figure nsmo writes, as a person reads it (issue 27 item 6): fonts of at least 10 pt, a named line for each
dashed limit, the nominal model beside the identified one, and τ̂_d zoomed on its band."""

import matplotlib
import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.text import Text

import nsmo
from nsmo.detect import estimate_log
from nsmo.io import JointLog
from nsmo.live import SimulatedArm, drive
from nsmo.report.drive import write_drive
from nsmo.report.estimate import write_estimate
from nsmo.report.experiment import write_experiment
from nsmo.sim import load_scenario, run_experiment

matplotlib.use("Agg")


@pytest.fixture
def figures(monkeypatch):
    """Every figure saved while the test runs, as (file name, figure) in the order written."""
    seen = []
    save = Figure.savefig

    def spy(fig, path, *a, **k):
        fig.canvas.draw()                                  # ticks exist once drawn
        seen.append((str(path).rsplit("/", 1)[-1], fig))
        return save(fig, path, *a, **k)

    monkeypatch.setattr(Figure, "savefig", spy)
    return seen


def _small_texts(fig):
    """(size, text) of every visible, non-empty text of ``fig`` under 10 pt."""
    return [(t.get_fontsize(), t.get_text()) for t in fig.findobj(Text)
            if t.get_visible() and t.get_text().strip() and t.get_fontsize() < 10]


def test_experiment_estimate_and_drive_figures_are_readable(tmp_path, figures, paper_arm):
    sc = load_scenario("paper-2dof").replace(duration=2.0)
    runs = run_experiment(sc)
    write_experiment(sc, runs, tmp_path / "run", replay=None)
    log = runs.protected
    small = nsmo.ProtectionParams(n=2, tau_s=[0.02, 0.02])          # a band of 0.02 N m beside 1.7 N m peaks
    est = estimate_log(paper_arm, JointLog(log.t, log.y, paper_arm.joint_names, tau=log.u), protection=small)
    write_estimate(paper_arm, est, tmp_path / "est", html=False)
    held = drive(SimulatedArm(sc.replace(events=())), paper_arm, duration=0.5)
    write_drive(tmp_path / "drive", held, paper_arm, {}, html=False)
    names = [name for name, _ in figures]
    assert {"fig3_state.png", "fig7_trajectory.png", "fig_tau_d_hat.png", "fig_periods.png"} <= set(names)
    for name, fig in figures:
        assert not _small_texts(fig), (name, _small_texts(fig)[:5])
    # fig_tau_d_hat: a zoomed column whose range is a few bands (the band is seen), the other the peaks.
    fig = figures[names.index("fig_tau_d_hat.png")][1]      # the estimate's (the drive's comes after)
    for i in range(2):
        full, zoom = fig.axes[2 * i], fig.axes[2 * i + 1]
        assert np.ptp(zoom.get_ylim()) <= 6 * 0.02 + 1e-9 and np.ptp(full.get_ylim()) > 1.5


def test_a_dashed_joint_limit_says_what_it_is():
    import matplotlib.pyplot as plt

    from nsmo.report.plots import _limits

    fig, ax = plt.subplots()
    _limits(ax, 0.0, 0.2, np.linspace(0.0, 0.18, 50), "m")            # a prismatic joint near both limits
    assert sorted(line.get_ydata()[0] for line in ax.get_lines()) == [0.0, 0.2]
    assert sorted(t.get_text() for t in ax.texts) == ["lower joint limit 0 m", "upper joint limit 0.2 m"]
    fig2, ax2 = plt.subplots()
    _limits(ax2, -6.28, 6.28, np.linspace(0.0, 0.5, 50), "rad")       # far from a small motion: named, not drawn
    assert not ax2.get_lines() and [t.get_text() for t in ax2.texts] == ["limits [-6.28, 6.28] rad"]
    plt.close("all")


def test_identification_figure_shows_the_nominal_model(tmp_path, figures, paper_arm):
    from nsmo.identify import identify, samples_from_log
    from nsmo.identify.excite import excite
    from nsmo.report.identification import write_identification

    traj, _ = excite(paper_arm, 4.0, harmonics=3, q0=np.array([0.3, 0.5]), iterations=3)
    t = np.arange(0.0, 4.0, 1e-3)
    q, v, a = traj.sample(t)
    tau = np.array([paper_arm.inverse_dynamics(q[k], v[k], a[k]) for k in range(len(t))]) * 1.1
    S = samples_from_log(JointLog(t, q, paper_arm.joint_names, tau=tau))
    write_identification(paper_arm, identify(paper_arm, S, method="consistent"), [S], tmp_path / "id")
    fig = dict(figures)["fig_torque.png"]
    assert not _small_texts(fig)
    labels = [line.get_label() for line in fig.axes[0].get_lines()]
    assert labels == ["measured", "nominal model (the URDF)", "identified model"]
    nominal = fig.axes[0].get_lines()[1].get_ydata()
    # the measured torque is 1.1 × the nominal model's, both through the data's low-pass (the filter of τ and that of
    # q, q̇, q̈ agree to 1e-4 of the torque here; the identified model is 10 % away)
    np.testing.assert_allclose(nominal * 1.1, fig.axes[0].get_lines()[0].get_ydata(), rtol=1e-3, atol=1e-4)
