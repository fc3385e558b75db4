"""The bifurcation test functions and the root finder that locates them, against algebraic facts."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroctl.lco.bifurcations import _complex_counts, _pair_test, _root, _tests

LP, PD, NS = 0, 1, 2  # det(M - I), det(M + I), the bialternate product
OTHERS = [0.3, 0.2 + 0.1j, 0.2 - 0.1j]  # multipliers well inside the circle, away from every test's zero


def flips(before, after):
    """Which test functions change sign between two sets of multipliers."""
    a, b = (_tests(np.array(m + OTHERS, dtype=complex)) for m in (before, after))
    return {k for k in (LP, PD, NS) if np.sign(a[k]) != np.sign(b[k])}


def test_each_crossing_flips_its_own_test_function_only():
    assert flips([0.9], [1.1]) == {LP}  # a real multiplier through +1: fold or branch point
    assert flips([-0.9], [-1.1]) == {PD}  # through -1: period doubling
    z0, z1 = 0.9 * np.exp(0.7j), 1.1 * np.exp(0.7j)
    assert flips([z0, np.conj(z0)], [z1, np.conj(z1)]) == {NS}  # a complex pair through the circle


def test_multipliers_meeting_off_the_circle_flip_nothing():
    """Two real multipliers outside the circle becoming a complex pair there (or inside, the other way)
    is no bifurcation; a count of unstable multipliers by kind would see one."""
    assert flips([1.2, 1.3], [1.25 + 0.05j, 1.25 - 0.05j]) == set()
    assert flips([-0.5, -0.6], [-0.55 + 0.05j, -0.55 - 0.05j]) == set()


def test_a_neutral_saddle_flips_the_bialternate_product_but_not_the_complex_counts():
    """Two real multipliers whose product passes through 1: the bialternate product changes sign, while
    the complex multipliers (how many, how many outside) do not change: the screening skips it."""
    assert flips([2.0, 0.45], [2.0, 0.55]) == {NS}

    class Orbit:
        def __init__(self, mu):
            self.map_multipliers = np.array(mu + OTHERS, dtype=complex)

    assert _complex_counts(Orbit([2.0, 0.45])) == _complex_counts(Orbit([2.0, 0.55]))


def test_test_functions_do_not_overflow_for_huge_multipliers():
    t = _tests(np.array([1e200, -1e200, 1e150 + 1e150j, 1e150 - 1e150j], dtype=complex))
    assert np.all(np.isfinite(t))


@settings(max_examples=60, deadline=None)
@given(root=st.floats(0.02, 0.98), a=st.floats(-0.9, 3.0), b=st.floats(0.0, 3.0), sharp=st.booleans())
def test_root_finder_locates_the_bracketed_root(root, a, b, sharp):
    """A smooth function (a cubic with one root in the bracket) or a nearly discontinuous one (tanh of a
    steep ramp): the root to the tolerance, within the iteration limit (bisection where interpolation fails)."""
    if sharp:
        def g(s):
            return math.tanh(200.0 * (s - root))
    else:
        def g(s):
            return (s - root) * (1.0 + a * s + b * s * s)
    calls = []

    def counted(s):
        calls.append(s)
        return g(s)

    s = _root(counted, 0.0, 1.0, 1e-9, [(0.0, g(0.0)), (1.0, g(1.0))], max_iter=80)
    assert s == pytest.approx(root, abs=1e-7)
    assert s in calls  # the root returned is a point where g was evaluated (its corrected orbit is at hand)
    if not sharp:
        assert len(calls) <= 12


def test_root_finder_does_not_bisect_while_interpolation_converges_from_one_side():
    """(s - 0.05)(1 + 3 s^2) on [0, 1]: inverse interpolation closes in from one side, so the bracket stays wide
    while the steps shrink superlinearly; a bracket-width rule bisects there (8 values), Brent's step rule not."""
    def g(s):
        return (s - 0.05) * (1.0 + 3.0 * s * s)

    calls = []
    s = _root(lambda q: calls.append(q) or g(q), 0.0, 1.0, 1e-6, [(0.0, g(0.0)), (1.0, g(1.0))])
    assert s == pytest.approx(0.05, abs=2e-6)
    assert len(calls) <= 5


def test_root_finder_brackets_only_inside_its_interval():
    """A known value beyond the interval, of the other sign, interpolates but never bounds the root: the root
    found is the one inside [lo, hi]."""
    def g(s):
        return math.sin(3.0 * s)  # roots at 0 and pi/3 ~ 1.047

    calls = []
    s = _root(lambda q: calls.append(q) or g(q), 0.5, 1.5, 1e-9, [(-0.3, g(-0.3)), (0.5, g(0.5)), (1.5, g(1.5))])
    assert s == pytest.approx(math.pi / 3, abs=1e-8)
    assert all(0.5 <= q <= 1.5 for q in calls)


def test_a_pair_crossing_with_a_collision_in_the_same_step_flips_the_pair_test():
    """Multipliers on either side of the torus point near 0.512 U_f (branch from 0.5 U_f, a long step): a pair
    leaves the circle (|mu| 1.024 -> 0.919) while a pair inside meets on the real axis and a real multiplier
    outside grows, so the bialternate product keeps its sign; the pair nearest the circle does not."""
    before = [1.309, 0.2079 + 1.0023j, 0.2079 - 1.0023j, -0.8801, 0.3417 + 0.3661j, 0.3417 - 0.3661j, 0.1, 0.05]
    after = [2.5193, 0.0616 + 0.9186j, 0.0616 - 0.9186j, -0.8843, 0.7221, 0.18, 0.1, 0.05]
    a, b = (np.array(m, dtype=complex) for m in (before, after))
    assert np.sign(_tests(a)[NS]) == np.sign(_tests(b)[NS])
    assert _pair_test(a) == pytest.approx(abs(0.2079 + 1.0023j) - 1.0)
    assert _pair_test(b) == pytest.approx(abs(0.0616 + 0.9186j) - 1.0)
    assert _pair_test(np.array([0.5, -0.3], dtype=complex)) == -1.0  # no complex multiplier
