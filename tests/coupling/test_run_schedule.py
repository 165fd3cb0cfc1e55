"""The output schedule of every run loop (coupler.runs.loop, coupler.runs.schedule): each
output once per interval, at its time, however much round-off the summed time carries."""
import math

import pytest

from coupler.runs.loop import Output, advance
from coupler.runs.schedule import next_after, reached


def _run(dt: float, t_end: float, every: float) -> list[float]:
    """Times at which an output due every ``every`` is written when a clock summed from
    steps of ``dt`` runs to ``t_end``."""
    clock = [0.0]
    written = []

    def step(max_dt):
        clock[0] += min(dt, max_dt)

    out = Output("dump", every, lambda: written.append(clock[0]))
    out.schedule(0.0)
    assert advance(lambda: clock[0], step, t_end, [out])
    return written


@pytest.mark.parametrize("dt, every", [(0.05, 1.0), (0.025, 1.0), (0.05, 20.0),
                                       (0.047, 3.0)])
def test_an_output_is_written_once_per_interval_over_a_long_run(dt, every):
    # summing 0.05 forty-thousand times leaves t a few 1e-9 below the multiples of 1 T0
    # (t = 1701.999999999 at the 34,040th step): the output written there must not fall
    # due again one step later
    t_end = 2200.0
    written = _run(dt, t_end, every)
    expected = [every * k for k in range(1, int(round(t_end / every)) + 1)]
    assert len(written) == len(expected)
    # each within one step of its time, never before it (beyond round-off)
    gaps = [w - e for w, e in zip(written, expected)]
    assert max(gaps) < dt and min(gaps) > -1e-6


def test_next_after_skips_a_multiple_that_counts_as_reached():
    t = 1701.9999999989998      # the summed time of the 34,040th step of 0.05
    assert reached(t, 1702.0)
    assert next_after(t, 1.0) == 1703.0
    assert next_after(1702.02, 1.0) == 1703.0
    assert next_after(0.0, 1.0) == 1.0
    assert next_after(5.0, 0.0) == math.inf
