import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from pathfinder.agent.config import FilterConfig
from pathfinder.agent.sensor_filters import (
    CircularBuffer,
    SensorFilter,
    angle_average,
    median,
    weighted_average,
)
from pathfinder.config import IRModelConfig, RobotConfig
from pathfinder.robots.mr32 import MR32Observer, adc_to_cm, adc_to_m
from pathfinder.testing.mock import blank_frame
from pathfinder.types import Pose

IR = IRModelConfig()


def test_weighted_average_weights_newest_most():
    # (1*1 + 2*2 + 3*3 + 4*4 + 5*5) / 15
    assert weighted_average([1, 2, 3, 4, 5]) == pytest.approx(55 / 15)
    assert weighted_average([10]) == 10
    assert weighted_average([0, 0, 0, 0, 15]) == pytest.approx(5.0)


def test_angles_average_through_sin_cos():
    assert angle_average([math.radians(355), math.radians(5)]) == pytest.approx(
        math.radians(1.6667), abs=1e-3
    )
    assert abs(angle_average([math.pi - 0.01, -math.pi + 0.01])) == pytest.approx(math.pi, abs=0.01)


def test_median_odd_and_even():
    assert median([5, 1, 9, 3, 7]) == 5
    assert median([4, 1, 3, 2]) == 2.5
    assert median([12.0, 12.1, 70.0, 11.9, 12.0]) == 12.0  # a spike does not move it


def test_adc_law_and_clamp():
    assert adc_to_cm(390, IR, 70) == pytest.approx(20.0)
    assert adc_to_cm(80 + 6200 / 35, IR, 70) == pytest.approx(35.0)
    assert adc_to_cm(1000, IR, 70) == 10  # 6.7 cm clamps to 10
    assert adc_to_cm(100, IR, 70) == 70  # 310 cm clamps to 70
    assert adc_to_cm(50, IR, 70) == 70  # at or below the offset: nothing seen


def test_circular_buffer_keeps_newest():
    buf = CircularBuffer(5)
    for v in range(8):
        buf.push(v)
    assert list(buf.values()) == [3, 4, 5, 6, 7]


class _MR32Filter:
    """The filter as a run drives it: SENSORS frames through the MR32 adapter."""

    def __init__(self, size: int) -> None:
        self.inner = SensorFilter(
            FilterConfig(buffer_size=size), RobotConfig(), IR, Pose(1.0, 2.0, math.pi / 2)
        )
        self.observe = MR32Observer(RobotConfig(), IR)

    def update(self, frame):
        return self.inner.update(self.observe(frame))

    def report_offset(self, offset):
        self.inner.report_offset(offset)

    @property
    def transform(self):
        return self.inner.transform


def _filter(size: int = 5) -> _MR32Filter:
    return _MR32Filter(size)


def test_odometry_maps_into_the_arena_from_the_start_pose():
    f = _filter()
    p = f.update(blank_frame(x_mm=100, y_mm=0, theta_mrad=0))  # 10 cm straight ahead
    assert (p.pose.x, p.pose.y) == pytest.approx((1.0, 2.1))
    assert p.pose.theta == pytest.approx(math.pi / 2)


def test_reported_offset_is_in_every_later_reading():
    f = _filter()
    f.update(blank_frame(x_mm=0))
    f.report_offset(Pose(0.05, -0.02, 0.0))
    p = f.update(blank_frame(x_mm=0))
    assert (p.pose.x, p.pose.y) == pytest.approx((1.05, 1.98))
    assert (p.pose_avg.x, p.pose_avg.y) == pytest.approx((1.05, 1.98))
    assert p.offset_seq == 1
    p = f.update(blank_frame(x_mm=100))
    assert (p.pose.x, p.pose.y) == pytest.approx((1.05, 2.08))


def test_ir_median_and_latest():
    f = _filter()
    cm = [20, 20, 70, 20, 20]
    adcs = [round(6200 / c + 80) for c in cm]
    p = None
    for a in adcs:
        p = f.update(blank_frame(ir_front=a))
    assert p is not None
    assert p.ir_cm[1] == pytest.approx(20, abs=0.1)
    assert p.ir_latest_cm[1] == pytest.approx(20, abs=0.1)


def test_ground_black_needs_most_recent_readings():
    f = _filter()
    p = f.update(blank_frame(ground=0b11111))
    assert p.black
    for _ in range(3):
        p = f.update(blank_frame(ground=0))
    assert not p.black
    assert p.ground[0] == pytest.approx(1 / 10)  # weight 1 of 1+2+3+4


_frames = st.lists(
    st.builds(
        blank_frame,
        t_ms=st.integers(0, 10**6),
        ir_left=st.integers(-50, 1100),  # past both ends of the ADC: the law still applies
        ir_front=st.integers(0, 1023),
        ir_right=st.integers(0, 1023),
        ground=st.integers(0, 31),
        x_mm=st.integers(-5000, 5000),
        y_mm=st.integers(-5000, 5000),
        theta_mrad=st.integers(-3142, 3142),
    ),
    min_size=1,
    max_size=30,
)


def _recomputed(frames, size: int, transform: Pose) -> tuple:
    """What the filter must report after ``frames``: every buffer recomputed from scratch."""
    window = frames[-size:]
    cm = [[_clamped_cm(adc_to_m(getattr(f, k), IR)) for f in window] for k in _IR_FIELDS]
    shares = [sum(w for w, f in enumerate(window, 1) if f.ground >> b & 1) for b in range(5)]
    total = len(window) * (len(window) + 1) / 2
    avg = transform.compose(
        Pose(
            weighted_average([f.x_mm / 1000.0 for f in window]),
            weighted_average([f.y_mm / 1000.0 for f in window]),
            angle_average([f.theta_mrad / 1000.0 for f in window]),
        )
    )
    return (
        tuple(median(c) for c in cm),
        tuple(c[-1] for c in cm),
        tuple(s / total for s in shares),
        avg,
    )


_IR_FIELDS = ("ir_left", "ir_front", "ir_right")


def _clamped_cm(m: float) -> float:
    return min(70.0, max(IR.min_range_cm, m * 100.0))


def test_mr32_ranges_reach_the_agent_as_the_papers_law_says():
    """ADC → metres at the link, → cm in the filter: the paper's law to within rounding."""
    for adc in range(1024):
        assert _clamped_cm(adc_to_m(adc, IR)) == pytest.approx(adc_to_cm(adc, IR, 70.0), rel=1e-12)


@pytest.mark.parametrize(
    "ir",
    [IR, IRModelConfig(gain=3000.0, offset=0.0, min_range_cm=4.0, max_range_cm=120.0)],
)
def test_mr32_adc_table_is_the_law_for_every_count(ir: IRModelConfig) -> None:
    """The observer's per-run table gives every ADC count exactly what ``adc_to_m`` does."""
    observe = MR32Observer(RobotConfig(), ir)
    assert [observe._m(adc) for adc in range(1024)] == [adc_to_m(adc, ir) for adc in range(1024)]


@given(frames=_frames, size=st.integers(1, 8))
def test_incremental_filter_equals_recomputing_every_buffer(frames, size: int) -> None:
    """The per-frame shortcuts (ADC table, running ground sums) change no bit of a Perception."""
    f = _filter(size)
    for i, frame in enumerate(frames):
        p = f.update(frame)
        ir_cm, latest, ground, avg = _recomputed(frames[: i + 1], size, f.transform)
        assert p.ir_cm == ir_cm
        assert p.ir_latest_cm == latest
        assert p.ground == ground
        assert p.pose_avg == avg
