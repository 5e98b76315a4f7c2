"""Compiled (numba) arithmetic of the live loop (:mod:`nsmo.live.loop`): what each period sends the arm.

Eagerly typed, so that the first period of a drive does not wait for a compilation.
"""

from __future__ import annotations

from .._numba import njit


@njit("void(float64[::1], float64[::1], float64[::1], float64[::1], float64[::1], float64)", cache=True)
def send(u, bias, sent, acted, limit, step):
    """The command of one period, in place: ``sent ← clip(sent + clip(u − bias − sent, ±step), ±limit)`` (the change
    limited by the drives' rate over the periods that passed, then the size by the arm's limits), and
    ``acted ← sent + bias`` (what acts: the command plus the gravity torque an arm that carries its weight adds)."""
    for i in range(u.shape[0]):
        d = u[i] - bias[i] - sent[i]
        if d > step:
            d = step
        elif d < -step:
            d = -step
        s = sent[i] + d
        lim = limit[i]
        if s > lim:
            s = lim
        elif s < -lim:
            s = -lim
        sent[i] = s
        acted[i] = s + bias[i]
