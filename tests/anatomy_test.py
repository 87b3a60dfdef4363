"""Figures compared by what they show (compliant.report.anatomy), not by their pixels."""

import matplotlib
import numpy as np
import pytest

from compliant.report import anatomy
from compliant.report.figures import plot_force
from compliant.sim import Result


def _result(F_scale=1.0, extra=0.0):
    t = np.arange(1001) * 1e-3
    F = F_scale * 10.0 * (1 - np.exp(-5 * t)) + extra
    k_e = np.where(t < 0.5, 100.0, 25.0)
    columns = {"t": t, "F": F, "F_target": np.full_like(t, 10.0), "k_e": k_e}
    return Result(columns, {"units": "in, s, lbf"})


def _made(tmp_path, name, result, **kw):
    kw = {"title": "a press", "target_label": "setpoint", **kw}
    return anatomy.read(plot_force(result, tmp_path / name, **kw))


def test_the_same_figure_in_another_font_is_the_same_figure(tmp_path):
    a = _made(tmp_path, "a.png", _result())
    with matplotlib.rc_context({"font.size": 14, "font.family": "serif"}):
        b = _made(tmp_path, "b.png", _result())
    pixels = [matplotlib.image.imread(tmp_path / n) for n in ("a.png", "b.png")]
    assert pixels[0].shape != pixels[1].shape or np.abs(pixels[0] - pixels[1]).max() > 0.1
    assert anatomy.differences(b, a) == []
    assert anatomy.differences(_made(tmp_path, "c.png", _result(extra=1e-9)), a) == []


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"others": [("one-axis", _result())]}, "lines"),  # a curve more (or missing)
        ({"label": "F (N)"}, "legend"),
        ({"title": "another press"}, "title"),
        ({"result": _result(F_scale=1.05)}, "moved"),  # the data 5 % off
    ],
)
def test_a_figure_that_shows_something_else_differs(tmp_path, change, words):
    a = _made(tmp_path, "a.png", _result())
    result = change.pop("result", _result())
    b = _made(tmp_path, "b.png", result, **change)
    wrong = anatomy.differences(b, a)
    assert any(words in w for w in wrong), wrong


def test_a_wrong_axis_is_a_difference(tmp_path):
    a = _made(tmp_path, "a.png", _result())
    b = dict(a, axes=[dict(a["axes"][0], ylabel="force (N)")])
    assert any("ylabel" in w for w in anatomy.differences(b, a))
    assert any("axes" in w for w in anatomy.differences(dict(a, axes=[]), a))
