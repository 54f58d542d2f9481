"""The scenario measures against hand computations on synthetic traces: per hand (the walk's
hands were averaged, which hid a right hand the delta did nothing for), the heading drift of a
commanded straight walk and its path speed."""

import numpy as np
import pytest

from locomanip.scenarios import measures as M


def test_per_hand_oscillation_reports_each_hand_and_the_worst():
    t = np.arange(1, 501) * 0.02  # 10 s
    left = 0.9 + 0.01 * np.sin(2 * np.pi * 1.5 * t)  # 1 cm amplitude
    right = 0.9 + 0.03 * np.sin(2 * np.pi * 1.5 * t + np.pi)  # 3 cm, in antiphase
    right[t < 2.0] += 0.5  # a transient that must be left out
    out = M.per_hand_oscillation(t, np.stack([left, right], -1), transient_s=2.0)
    # half the 5-95 % spread of a sine of amplitude A is A sin(0.45 pi) (the 5th / 95th percentiles)
    assert out["hand_height_oscillation_left_m"] == pytest.approx(0.01 * np.sin(0.45 * np.pi), rel=1e-2)
    assert out["hand_height_oscillation_right_m"] == pytest.approx(0.03 * np.sin(0.45 * np.pi), rel=1e-2)
    assert out["hand_height_oscillation_worst_m"] == out["hand_height_oscillation_right_m"]
    assert out["hand_height_peak_to_peak_right_m"] == pytest.approx(0.06, rel=1e-3)
    # the mean of the two hands, the old measure, is 2 cm: neither hand's
    assert M.amplitude(M.after(t, (left + right) / 2, 2.0)) == pytest.approx(0.01 * np.sin(0.45 * np.pi), rel=1e-2)


def test_reduction_is_one_minus_the_ratio():
    assert M.reduction(1.5, 3.5) == pytest.approx(1 - 1.5 / 3.5)
    assert np.isnan(M.reduction(1.0, 0.0)) and np.isnan(M.reduction(1.0, float("nan")))


def test_yaw_drift_is_the_net_heading_change_over_time_unwrapped():
    t = np.arange(1, 1001) * 0.02  # 20 s
    yaw = np.angle(np.exp(1j * (0.125 * t)))  # turning 0.125 rad/s, wrapped into (-pi, pi]
    assert M.yaw_drift_radps(t, yaw, 2.0) == pytest.approx(0.125, rel=1e-9)
    wobble = 0.2 * np.sin(2 * np.pi * t)  # a sway that returns: no net drift over whole periods
    assert M.yaw_drift_radps(t, wobble, 2.0) == pytest.approx(0.0, abs=1e-9)


def test_path_speed_counts_the_path_not_the_displacement():
    t = np.arange(1, 1001) * 0.02
    r, w = 2.0, 0.35  # a circle of 2 m radius at 0.35 rad/s: 0.7 m/s along the path
    xy = np.stack([r * np.sin(w * t), r * (1 - np.cos(w * t))], -1)
    assert M.path_speed_mps(t, xy, 2.0) == pytest.approx(0.7, rel=1e-3)
    assert M.displacement_m(xy) < 0.7 * 20


def test_hand_drops_by_hand_computation():
    t = np.arange(1, 601) * 0.02  # 12 s
    z = np.full((600, 2), 0.9)
    z[t >= 4.0, 0] = 0.85  # the left hand sinks 5 cm under the load, the right rises 1 cm
    z[t >= 4.0, 1] = 0.91
    drops = M.hand_drops(t, z, 4.0, 12.0)
    assert drops[0] == pytest.approx(0.05) and drops[1] == pytest.approx(-0.01)
    # a run that ended (fell) before the last window: no number, not a flattering one
    assert np.isnan(M.hand_drops(t[:400], z[:400], 4.0, 12.0)).all()


def test_squat_hand_error_is_per_hand_and_a_tilted_pair_does_not_cancel():
    """The squat's hand error was |mean of the two hands' z - 0.9 m|: a pair held 1 cm high on
    the left and 1 cm low on the right read 0 cm. The gate's measure is the worse hand's."""
    from locomanip.scenarios.squat import HAND_HEIGHT_M, SQUAT_AT_S, SQUAT_OVER_S, squat_numbers

    t = np.arange(1, 501) * 0.02  # 10 s: the hold window starts 1 s after h* stops (7 s)
    low = t >= SQUAT_AT_S + SQUAT_OVER_S + 1.0
    left = np.full_like(t, HAND_HEIGHT_M + 0.01)
    right = np.full_like(t, HAND_HEIGHT_M - 0.01)
    right[low & (t < 8.0)] = HAND_HEIGHT_M - 0.03  # 1 s of 3 cm low inside the 3 s window
    torso = np.where(t < SQUAT_AT_S, 0.78, 0.68)
    out = squat_numbers(t, torso, np.stack([left, right], -1))
    n_low, n_3cm = low.sum(), (low & (t < 8.0)).sum()
    right_err = (0.03 * n_3cm + 0.01 * (n_low - n_3cm)) / n_low
    assert out["hand_height_error_left_m"] == pytest.approx(0.01)
    assert out["hand_height_error_right_m"] == pytest.approx(right_err)
    assert out["hand_height_error_worst_m"] == pytest.approx(right_err)
    mean_err = (0.01 * n_3cm) / n_low  # the pair's mean height is off only while the right hand is 3 cm low
    assert out["hand_height_error_m"] == pytest.approx(mean_err)
    assert out["torso_drop_m"] == pytest.approx(0.10)
