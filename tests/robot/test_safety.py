import numpy as np
import pytest

from lfs_lerobot.robot.safety import SafetyError, SafetyLimits, clip_step, clip_to_workspace, safe_target

LIMITS = SafetyLimits((0.2, -0.3, 0.0), (0.6, 0.3, 0.4), table_z=0.0, min_clearance=0.01, max_step=0.03,
                      max_speed=0.2, dt=0.1)


def test_step_is_clipped_per_axis_to_the_smaller_of_max_step_and_speed_times_dt():
    assert LIMITS.step_limit == pytest.approx(0.02)  # 0.2 m/s * 0.1 s < 0.03
    np.testing.assert_allclose(clip_step([0.5, -0.5, 0.01], LIMITS), [0.02, -0.02, 0.01])


def test_target_stays_in_the_box_and_never_below_the_table():
    np.testing.assert_allclose(clip_to_workspace([1.0, -1.0, -0.5], LIMITS), [0.6, -0.3, 0.01])
    # From just above the floor, a full step down stops at table + clearance.
    np.testing.assert_allclose(safe_target([0.4, 0.0, 0.015], [0, 0, -1], 0.02, LIMITS), [0.4, 0.0, 0.01])
    np.testing.assert_allclose(safe_target([0.4, 0.0, 0.2], [1, 0, 0], 0.02, LIMITS), [0.42, 0.0, 0.2])


@pytest.mark.parametrize("bad", [[np.nan, 0, 0], [0, np.inf, 0], [0, 0]])
def test_non_finite_or_malformed_steps_are_refused(bad):
    with pytest.raises(SafetyError, match="3 finite numbers"):
        clip_step(bad, LIMITS)


def test_a_box_without_room_above_the_table_is_rejected():
    with pytest.raises(ValueError, match="below workspace_max"):
        SafetyLimits((0.2, 0.3, 0.0), (0.6, -0.3, 0.4), 0.0, 0.01, 0.03, 0.2, 0.1)
    with pytest.raises(ValueError, match="no room"):
        SafetyLimits((0.2, -0.3, 0.0), (0.6, 0.3, 0.005), 0.0, 0.01, 0.03, 0.2, 0.1)
