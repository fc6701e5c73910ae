"""Known verdicts of masonry exercises (issue 16): arches pass or fail on ``stands`` and
``max_weight_kN``, by ``lib.solvers.masonry.analyze``.

A semicircular arch of 12 voussoirs (radius 5 m) stands at t/R 0.107 and falls at 0.103 (the
continuous arch needs 0.1075, Milankovitch; twelve voussoirs slightly less). Its blocks weigh
ρ·V: the centre-line length π·R times the thickness t times the depth 0.5 m times 20 kN/m³,
i.e. 83.08 kN at t/R 0.107 (π·5·0.535·0.5·20 = 84.0 for the true annulus; the voussoirs' flat
faces make the polygon's area π·R·t·sin(π/n)/(π/n) = 0.9886 of it).
"""
import math

import pytest

from lib.solvers.masonry.generators import semicircular_arch
from lib.teach import check, make_exercise, shipped


def arch(t_over_r):
    return semicircular_arch(12, 5.0, t_over_r * 5.0)


@pytest.fixture(scope="module")
def m2():
    return shipped("M2")


def test_the_thin_arch_falls_and_fails_on_stands(m2):
    r = check(m2, arch(0.103))
    assert r.failed == ("stands",)
    assert r.criterion("stands").value is False
    assert r.criterion("stands").text.startswith("It falls")


def test_the_arch_at_0_107_stands_and_passes(m2):
    r = check(m2, arch(0.107))
    assert r.passed and r.score == 100
    w = r.criterion("max_weight_kN").value
    polygon_share = math.sin(math.pi / 12) / (math.pi / 12)
    assert w == pytest.approx(math.pi * 5.0 * 0.535 * 0.5 * 20.0 * polygon_share, rel=1e-3)   # kN


def test_a_thick_arch_stands_but_fails_on_weight(m2):
    r = check(m2, arch(0.14))
    assert r.criterion("stands").passed
    assert r.failed == ("max_weight_kN",)
    assert r.criterion("max_weight_kN").value > 84.0
    assert "at most 84 kN" in r.criterion("max_weight_kN").text


def test_fewer_voussoirs_change_the_locked_block_count(m2):
    r = check(m2, semicircular_arch(10, 5.0, 0.107 * 5.0))
    assert "blocks" in r.failed and r.score == 0


def test_stands_false_asks_for_a_model_that_falls():
    ex = make_exercise(arch(0.12), id="fall", title="Make it fall", brief="", goals={"stands": False})
    assert not check(ex, arch(0.12)).passed
    assert check(ex, arch(0.103)).passed


def test_a_model_that_cannot_be_analysed_fails_with_the_reason(m2):
    from dataclasses import replace
    a = arch(0.107)
    no_ground = replace(a, blocks=tuple(replace(b, support=False) for b in a.blocks))
    r = check(m2, no_ground)
    assert not r.criterion("stands").passed and r.criterion("stands").value is None
    assert "cannot be analysed" in r.criterion("stands").text and "support" in r.criterion("stands").text
