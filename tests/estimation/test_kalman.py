"""Disturbance Kalman filter: its gain gives the mean delay it is tuned for, and on a simulated arm its estimate
settles on a constant disturbance with that delay, from encoder readings alone."""

import numpy as np
import pytest

import nsmo
from nsmo.errors import DesignError, InputError
from nsmo.estimation import DisturbanceKalmanFilter
from nsmo.estimation.kalman import kalman_gain, mean_delay
from _shared import ConstantTorque
from nsmo.sim import Plant, quantize

DT = 1e-3


@pytest.mark.parametrize("delay", [0.006, 0.02, 0.06])
def test_gain_has_the_mean_delay_asked_for(delay):
    gain, ratio = kalman_gain(DT, delay)
    assert mean_delay(gain, DT) == pytest.approx(delay, rel=1e-6)
    # the closed form against the recursion it sums: e_k = (I - K H) A e_{k-1} from e_0 = (0, 1)
    A = np.array([[1.0, DT], [0.0, 1.0]])
    F = (np.eye(2) - np.outer(gain, [1.0, 0.0])) @ A
    e, total = np.array([0.0, 1.0]), 0.0
    for _ in range(200000):
        total += e[1]
        e = F @ e
    assert total * DT == pytest.approx(delay, rel=1e-6)
    assert 0 < gain[0] < 1 and gain[1] > 0 and ratio > 0


def test_a_delay_below_one_period_is_refused():
    with pytest.raises(DesignError, match="fastest"):
        kalman_gain(DT, 0.5 * DT)


@pytest.mark.parametrize("name", ["paper_2dof", "ur5"])
def test_settles_on_a_constant_disturbance_with_its_mean_delay(name):
    robot = nsmo.load_robot(name)
    q0 = robot.neutral() + 0.2
    plant = Plant(robot, DT, substeps=4, q0=q0)
    counts = 2**20
    obs = DisturbanceKalmanFilter(robot, DT, 150.0, encoder_resolution=2 * np.pi / counts, q0=q0)
    tau_d = np.linspace(0.5, -0.8, robot.n)
    u_prev, u = np.zeros(robot.n), np.zeros(robot.n)
    out = []
    for k in range(700):
        y = quantize(plant.q, counts)
        out.append(obs.update(y, u_prev).tau_d)
        u = robot.mass_matrix(plant.q) @ (100 * (q0 - plant.q) - 20 * plant.v) + robot.nonlinear_effects(plant.q, plant.v)
        plant.step(u, ConstantTorque(tau_d if k >= 100 else np.zeros(robot.n)))
        u_prev = u
    r = np.array(out)
    np.testing.assert_allclose(r[-50:].mean(axis=0), tau_d, atol=0.02)
    # the step's mean delay, Σ (1 − τ̂/τ) Δt from the onset, is 3/ω = 20 ms (plus about a sample: the reading of the
    # period in which the disturbance starts shows it only at the next one)
    big = int(np.argmax(np.abs(tau_d)))
    delay = ((1 - r[100:, big] / tau_d[big]) * DT).sum()
    assert delay == pytest.approx(3 / 150.0 + DT, abs=2.5e-3)


def test_bad_input_leaves_the_state(paper_arm):
    obs = DisturbanceKalmanFilter(paper_arm, DT, 100.0)
    obs.update([0.1, 0.2], [0.0, 0.0])
    obs.update([0.1001, 0.2], [0.3, 0.0])
    before = obs.estimate
    with pytest.raises(InputError, match="q"):
        obs.update([np.nan, 0.2], [0.0, 0.0])
    with pytest.raises(InputError):
        obs.update([0.1, 0.2, 0.3], [0.0, 0.0])
    after = obs.estimate
    for a, b in zip(before, after):
        np.testing.assert_array_equal(a, b)
    assert obs.name == "kalman(omega=100)" and obs.initialized
    obs.clear()
    assert not obs.initialized
    assert np.all(obs.R > 0) and np.all(obs.Q > 0)


def test_on_a_plant_unlike_its_model_it_reads_the_model_error_as_the_smo_does():
    """ur5-model-error's arm (10 % heavier, a 1 kg tool, rotor inertia, Coulomb and load-dependent friction the URDF
    lacks) tracking its task: the true disturbance is that model error, several N m; the filter, replayed on the
    loop's readings, follows it about as closely as the loop's own sliding mode observer."""
    from nsmo.sim import load_scenario, run_scenario
    from nsmo.sweep.evaluate import make_observer, replay

    sc = load_scenario("ur5-model-error").replace(events=(), duration=3.0)
    S = run_scenario(sc, protected=False).signals
    late = S["t"] >= 1.0
    truth = S["tau_d"][late]
    kal = replay(make_observer("kalman", sc), S["y"], S["u"])[late]
    rms = lambda x: np.sqrt((x ** 2).mean(axis=0))                          # noqa: E731
    assert rms(truth).max() > 2.0                                            # the model error is large
    err_k, err_s = rms(kal - truth), rms(S["tau_d_hat"][late] - truth)
    assert np.all(err_k < 0.15 * rms(truth) + 0.05)
    assert np.all(err_k < 2.0 * err_s + 0.02)
