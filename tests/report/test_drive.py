"""The figures of a live drive (nsmo.report.drive) that need no arm."""

from types import SimpleNamespace

import numpy as np

from nsmo.report.drive import SUCCESS_WINDOW, drive_metrics


def _log(success_rate):
    m = len(success_rate)
    return SimpleNamespace(t=np.arange(m) * 1e-3, loop_s=np.full(m, 2e-5), write_s=np.full(m, 1e-5),
                           success_rate=np.asarray(success_rate, dtype=float), mode=np.zeros(m, dtype=np.int8),
                           q=np.zeros((m, 2)), q_d=np.zeros((m, 2)), joint_names=("a", "b"), flags=np.zeros((m, 2), bool),
                           tau_d_hat=np.zeros((m, 2)), address="sim://x", model="m", stop_reason="end of the target",
                           compensates_gravity=False, startup_s=0.1, dt=1e-3, periods=np.ones(m, dtype=np.int64))


def test_the_success_rate_is_counted_once_libfrankas_window_has_filled():
    """libfranka's rate over its last 100 commands starts at 0 (none sent yet) and climbs while the window fills:
    the mean and the lowest count from the 100th state on; one late command then costs 0.01 for 100 states."""
    filling = np.arange(SUCCESS_WINDOW) / SUCCESS_WINDOW
    steady = np.ones(1000)
    steady[500:600] = 0.99
    sr = drive_metrics(_log(np.r_[filling, steady]))["command_success_rate"]
    assert sr["min"] == 0.99 and sr["last"] == 1.0
    assert sr["mean"] == np.mean(steady)
    assert drive_metrics(_log([np.nan] * 5))["command_success_rate"] is None
