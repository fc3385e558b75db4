"""The digital loop: servo models, the discrete plant the controller sees, limits, validation."""

import math

import control
import numpy as np
import pytest
import scipy.linalg

from aeroctl.loop import HINGE_LIMIT_NM_PER_M, DigitalLoop, Servo
from aeroctl.lti import to_statespace


@pytest.fixture(scope="module")
def plant(rom4):
    return to_statespace(rom4, 20.0, gust=True)


def _zoh_markov(A, B, C, Ts, n):
    """Markov parameters C Ad^k Bd of the ZOH-sampled system, from scipy's expm of the augmented matrix."""
    m = B.shape[1]
    E = scipy.linalg.expm(np.block([[A, B], [np.zeros((m, A.shape[0] + m))]]) * Ts)
    Ad, Bd = E[:A.shape[0], :A.shape[0]], E[:A.shape[0], A.shape[0]:]
    out, M = [], Bd
    for _ in range(n):
        out.append(C @ M)
        M = Ad @ M
    return np.array(out)


def test_servo_transfer_functions():
    s1 = Servo.first_order(5e-3).statespace()
    assert s1.poles() == pytest.approx([-200.0])
    assert float(s1.dcgain()) == pytest.approx(1.0)
    s2 = Servo.second_order(300.0, 0.5).statespace()
    assert np.sort_complex(s2.poles()) == pytest.approx(np.sort_complex(np.roots([1, 300.0, 300.0 ** 2])))
    assert float(s2.dcgain()) == pytest.approx(1.0)
    assert Servo.ideal().statespace() is None


def test_discrete_plant_without_servo_and_delay_is_the_zoh_sampled_plant(plant):
    loop = DigitalLoop(Ts=1e-3, delay_samples=0, servo=Servo.ideal())
    Pd = loop.discretize(plant)
    assert Pd.dt == 1e-3 and Pd.output_labels == ["h", "alpha", "beta"]
    P = plant[["h", "alpha", "beta"], ["hinge_moment", "gust"]]
    ref = _zoh_markov(P.A, P.B, P.C, 1e-3, 20)
    ours = np.array([Pd.C @ np.linalg.matrix_power(Pd.A, k) @ Pd.B for k in range(20)])
    assert ours == pytest.approx(ref, rel=1e-9, abs=1e-14)


@pytest.mark.parametrize("d", [1, 3])
def test_delay_shifts_the_command_response_by_whole_samples(plant, d):
    base = DigitalLoop(Ts=1e-3, delay_samples=0).discretize(plant)
    delayed = DigitalLoop(Ts=1e-3, delay_samples=d).discretize(plant)
    k = 30
    h0 = control.impulse_response(base[:, 0], T=np.arange(k) * 1e-3).outputs
    hd = control.impulse_response(delayed[:, 0], T=np.arange(k + d) * 1e-3).outputs
    assert np.allclose(hd[..., :d], 0.0)
    assert hd[..., d:] == pytest.approx(h0, rel=1e-10, abs=1e-16)
    # the gust is not delayed
    g0 = control.impulse_response(base[:, 1], T=np.arange(k) * 1e-3).outputs
    gd = control.impulse_response(delayed[:, 1], T=np.arange(k) * 1e-3).outputs
    assert gd == pytest.approx(g0, rel=1e-10, abs=1e-16)


def test_servo_in_the_discrete_plant_matches_the_series_connection(plant):
    loop = DigitalLoop(Ts=1e-3, delay_samples=0, servo=Servo.first_order(5e-3))
    Pd = loop.discretize(plant)
    tau = 5e-3
    P = plant[["h", "alpha", "beta"], "hinge_moment"]
    n = P.nstates
    A = np.block([[P.A, P.B], [np.zeros((1, n)), np.array([[-1 / tau]])]])
    B = np.r_[np.zeros((n, 1)), [[1 / tau]]]
    C = np.hstack([P.C, np.zeros((3, 1))])
    ref = _zoh_markov(A, B, C, 1e-3, 15)
    ours = np.array([Pd.C @ np.linalg.matrix_power(Pd.A, k) @ Pd.B[:, :1] for k in range(15)])
    assert ours == pytest.approx(ref, rel=1e-9, abs=1e-14)


def test_limits_rate_then_saturation():
    loop = DigitalLoop(Ts=1e-3, rate_limit=10.0, hinge_limit=0.05)
    assert loop.apply_limits(1.0, 0.0) == pytest.approx(0.01)      # 10 N m/m/s over 1 ms
    assert loop.apply_limits(1.0, 0.045) == pytest.approx(0.05)    # then the authority
    assert loop.apply_limits(-0.003, 0.0) == pytest.approx(-0.003)
    assert DigitalLoop().hinge_limit == HINGE_LIMIT_NM_PER_M


def test_round_trip_and_continuous():
    loop = DigitalLoop(Ts=2e-3, delay_samples=2, servo=Servo.second_order(400.0, 0.7), rate_limit=5.0,
                       sensors=("h", "alpha", "beta", "beta_dot"), noise={"beta": 1e-4})
    assert DigitalLoop.from_dict(loop.as_dict()) == loop
    c = DigitalLoop.continuous()
    assert c.is_continuous and c.delay_s == 0 and c.actuator() is None


@pytest.mark.parametrize("kwargs, match", [
    ({"Ts": -1e-3}, "Ts"),
    ({"Ts": 0.0, "delay_samples": 1}, "continuous"),
    ({"delay_samples": -1}, "delay_samples"),
    ({"delay_samples": 1.5}, "delay_samples"),
    ({"hinge_limit": 0.0}, "hinge_limit"),
    ({"rate_limit": -1.0}, "rate_limit"),
    ({"sensors": ("lift",)}, "sensor"),
    ({"noise": {"alpha_dot": 1e-3}}, "not a sensor"),
    ({"servo": "fast"}, "Servo"),
], ids=["negative_Ts", "delay_in_continuous", "negative_delay", "fractional_delay", "zero_limit",
        "negative_rate", "unknown_sensor", "noise_on_unmeasured", "servo_type"])
def test_bad_loop_parameters(kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        DigitalLoop(**kwargs)


def test_bad_servo_and_slow_sampling():
    with pytest.raises(ValueError, match="tau"):
        Servo.first_order(0.0)
    with pytest.raises(ValueError, match="omega"):
        Servo.second_order(-1.0, 0.7)
    flutter_w = 38.4  # rad/s, the paper wing's flutter frequency
    DigitalLoop(Ts=1e-3).check_sampling(flutter_w)
    with pytest.raises(ValueError, match="samples per period"):
        DigitalLoop(Ts=0.05).check_sampling(flutter_w)
    assert 2 * math.pi / flutter_w / 0.05 < 10


def test_extra_delay_of_a_whole_sample_is_one_more_delay_sample(plant):
    a = DigitalLoop(Ts=1e-3, delay_samples=1).discretize(plant, extra_delay=1e-3)
    b = DigitalLoop(Ts=1e-3, delay_samples=2).discretize(plant)
    k = np.arange(25) * 1e-3
    ya = control.impulse_response(a[:, 0], T=k).outputs
    yb = control.impulse_response(b[:, 0], T=k).outputs
    assert ya == pytest.approx(yb, rel=1e-9, abs=1e-16)


def _held_input(A, B, t):
    """``(e^{A t}, int_0^t e^{A s} ds B)`` from scipy's expm of the augmented matrix ``[[A, B], [0, 0]] t``."""
    n, m = A.shape[0], B.shape[1]
    E = scipy.linalg.expm(np.block([[A, B], [np.zeros((m, n + m))]]) * t)
    return E[:n, :n], E[:n, n:]


def _series_servo(P, servo):
    """``(A, B, C)`` of the command channel of ``P`` with ``servo`` (None, or a first-order tau) in series."""
    A, B, C = P.A, P.B[:, :1], P.C
    if servo is None:
        return A, B, C
    n = A.shape[0]
    A = np.block([[A, B], [np.zeros((1, n)), np.array([[-1 / servo]])]])
    return A, np.r_[np.zeros((n, 1)), [[1 / servo]]], np.hstack([C, np.zeros((C.shape[0], 1))])


@pytest.mark.parametrize("delay_samples, extra, tau", [
    (0, 0.25, None), (0, 0.5, None), (1, 0.5, None), (1, 0.8, None), (2, 1.3, None), (1, 0.4, 5e-3),
], ids=["0+0.25", "0+0.5", "1+0.5", "1+0.8", "2+1.3", "1+0.4_servo"])
def test_fractional_extra_delay_splits_the_hold_interval(plant, delay_samples, extra, tau):
    """The modified z-transform: a total command delay ``(n0 + delta) Ts`` (``n0`` whole, ``0 < delta < 1``)
    behind a zero-order hold gives exactly ``x[k+1] = Ad x[k] + Gamma1 u[k-n0-1] + Gamma0 u[k-n0]`` with
    ``Gamma0 = int_0^{(1-delta) Ts} e^{A s} ds B`` and ``Gamma1 = e^{A (1-delta) Ts} int_0^{delta Ts} e^{A s} ds B``
    (the older command held over the first ``delta Ts`` of the sample, the newer one over the rest). The
    response of the library's discrete plant to a random command sequence must be that recursion's."""
    Ts = 1e-3
    servo = Servo.ideal() if tau is None else Servo.first_order(tau)
    Pd = DigitalLoop(Ts=Ts, delay_samples=delay_samples, servo=servo).discretize(plant, extra_delay=extra * Ts)
    A, B, C = _series_servo(plant[["h", "alpha", "beta"], ["hinge_moment", "gust"]], tau)
    n0, delta = int(math.floor(extra)) + delay_samples, extra - math.floor(extra)
    Ad, _ = _held_input(A, B, Ts)
    E_new, gamma0 = _held_input(A, B, (1 - delta) * Ts)
    gamma1 = E_new @ _held_input(A, B, delta * Ts)[1]
    assert gamma0 + gamma1 == pytest.approx(_held_input(A, B, Ts)[1], rel=1e-9, abs=1e-14)  # one full hold
    steps = 40
    u = np.random.default_rng(7).standard_normal(steps)
    past = lambda j: u[j] if j >= 0 else 0.0  # noqa: E731
    x, ref = np.zeros((A.shape[0], 1)), []
    for k in range(steps):
        ref.append((C @ x)[:, 0])
        x = Ad @ x + gamma1 * past(k - n0 - 1) + gamma0 * past(k - n0)
    z, ours = np.zeros(Pd.nstates), []
    for k in range(steps):  # the library's plant, run as it stands (gust input zero)
        ours.append(Pd.C @ z + Pd.D[:, 0] * u[k])
        z = Pd.A @ z + Pd.B[:, 0] * u[k]
    ref, ours = np.array(ref), np.array(ours)
    assert np.abs(ref[n0 + 1:]).max(axis=0).min() > 0  # every output responds
    for i in range(3):  # per output (h in m, alpha and beta in rad)
        np.testing.assert_allclose(ours[:, i], ref[:, i], rtol=1e-9, atol=1e-10 * np.abs(ref[:, i]).max())


def test_extra_delay_must_be_non_negative(plant):
    with pytest.raises(ValueError, match="extra_delay"):
        DigitalLoop().discretize(plant, extra_delay=-1e-3)
