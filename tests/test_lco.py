"""Limit-cycle metrics, regime classification and the paper's sequence of regimes."""

import math

import numpy as np
import pytest

from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, FreeplayResponse, edge_initial_state
from aeroctl.lco import (
    LcoMetrics,
    SweepBranch,
    analyze,
    bifurcation,
    cycle_rms,
    poincare_crossings,
    regime_boundaries,
    regime_boundaries_ratio,
    sweep,
)

B = 0.127




def synthetic(t, beta, beta_dot):
    """A response whose states are h = alpha = beta / 10 (enough for the metrics)."""
    x = np.zeros((6, len(t)))
    x[0], x[1], x[2] = 0.1 * beta, 0.1 * beta, beta
    x[3], x[4], x[5] = 0.1 * beta_dot, 0.1 * beta_dot, beta_dot
    return FreeplayResponse(t=t, x=x, u=0 * t, w=0 * t, freeplay_moment=0 * t,
                            state_names=["h", "alpha", "beta", "h_dot", "alpha_dot", "beta_dot"])


# -- metrics on known signals --------------------------------------------------
def test_poincare_crossings_of_a_sine():
    w = 2 * np.pi * 3.0
    t = np.arange(0, 2.0, 0.01)
    cr = poincare_crossings(t, np.sin(w * t + 0.3), w * np.cos(w * t + 0.3))
    expected = (2 * np.pi * np.arange(1, 7) - 0.3) / w
    assert np.allclose(cr, expected, atol=1e-7)


def test_cycle_rms_of_a_sine():
    w = 2 * np.pi * 2.0
    t = np.arange(0, 3.0, 0.005)
    rms, mean = cycle_rms(t, 2 * np.sin(w * t) + 0.5, 2 * w * np.cos(w * t), 0.1, 2.1)
    assert rms == pytest.approx(math.sqrt(2 + 0.25), rel=1e-7)
    assert mean == pytest.approx(0.5, abs=1e-7)


def test_regimes_of_synthetic_signals():
    t = np.arange(0, 40, 0.005)
    w, d = 2 * np.pi * 4, 0.03
    dec = synthetic(t, d * np.exp(-0.5 * t) * np.sin(w * t), d * np.exp(-0.5 * t) * (w * np.cos(w * t)))
    assert analyze(dec, d).regime == "decay"
    grow = synthetic(t, d * np.exp(0.1 * t) * np.sin(w * t), d * np.exp(0.1 * t) * w * np.cos(w * t))
    assert analyze(grow, d).regime == "divergent"
    p1 = synthetic(t, d * np.sin(w * t), d * w * np.cos(w * t))
    m1 = analyze(p1, d)
    assert (m1.regime, m1.period_k) == ("lco", 1)
    assert m1.frequency_hz == pytest.approx(4.0, rel=1e-6)
    assert m1.rms["beta"] == pytest.approx(d / math.sqrt(2), rel=1e-6)
    sig = np.sin(w * t) + 0.1 * np.cos(w * t / 2)  # period doubling: two different cycles alternate
    dsig = w * np.cos(w * t) - 0.05 * w * np.sin(w * t / 2)
    m2 = analyze(synthetic(t, d * sig, d * dsig), d)
    assert (m2.regime, m2.period_k) == ("lco", 2)
    qp = np.sin(w * t) + 0.3 * np.sin(w * t / math.sqrt(5))
    dqp = w * np.cos(w * t) + 0.3 * w / math.sqrt(5) * np.cos(w * t / math.sqrt(5))
    assert analyze(synthetic(t, d * qp, d * dqp), d).regime == "nonperiodic"


def test_analyze_rejects_bad_delta():
    t = np.arange(0, 1, 0.01)
    with pytest.raises(ValueError):
        analyze(synthetic(t, 0 * t, 0 * t), 0.0)


# -- the paper's sequence of regimes -------------------------------------------
def test_paper_regime_sequence(rom4, U_f):
    """Flap released from the gap edge, path-following up in U (paper "Nonlinear Analysis")."""
    ratios = [0.12, 0.30, 0.40, 0.60, 0.80, 0.98, 1.03]
    br = sweep(rom4, FreeplayHinge.from_deg(2.12), [r * U_f for r in ratios], U_f=U_f, t_transient=20.0,
               t_record=10.0)
    reg = dict(zip(br.U_ratio, br.regimes))
    met = dict(zip(br.U_ratio, br.metrics))
    amp = {r: m.normalised(math.radians(2.12), B) for r, m in met.items()}
    assert reg[0.12] == "decay"
    assert reg[0.30] == reg[0.40] == "lco"  # low-frequency LCO, amplitude growing with U
    for dof in ("alpha", "beta", "h"):
        assert amp[0.40][dof] > amp[0.30][dof]
    assert reg[0.60] == reg[0.80] == "lco"  # high-frequency LCO after the jump
    assert met[0.60].frequency_hz > 1.5 * met[0.40].frequency_hz
    assert amp[0.60]["h"] < 0.5 * amp[0.40]["h"]  # sharp drop in plunge
    assert amp[0.60]["beta"] > amp[0.40]["beta"]  # higher flap amplitude ...
    assert amp[0.80]["beta"] == pytest.approx(amp[0.60]["beta"], rel=0.1)  # ... nearly constant
    assert reg[0.98] != "divergent" and reg[1.03] == "divergent"  # within ~2 % of linear flutter


def test_sweep_amplitudes_scale_with_the_gap(rom4, U_f):
    """Normalised amplitudes of two gaps coincide (exact homogeneity of the law)."""
    a, b = (sweep(rom4, FreeplayHinge.from_deg(g), [0.3 * U_f, 0.7 * U_f], U_f=U_f, t_transient=5.0, t_record=5.0)
            for g in (1.15, 2.12))
    for dof in ("alpha", "beta", "h"):
        assert np.allclose(a.normalised(B)[dof], b.normalised(B)[dof], rtol=1e-6)
    assert a.regimes == b.regimes


def test_bifurcation_uses_the_given_executor(rom4, U_f, counting_executor):
    Counting = counting_executor
    with Counting(max_workers=2) as ex:
        branches = bifurcation(rom4, [FreeplayHinge.from_deg(2.12)], [0.3 * U_f, 0.6 * U_f], executor=ex, U_f=U_f,
                               t_transient=4.0, t_record=4.0)
    assert Counting.submitted == 2
    assert [(b.hinge, b.direction) for b in branches] == [(FreeplayHinge.from_deg(2.12), "up"),
                                                          (FreeplayHinge.from_deg(2.12), "down")]
    assert list(branches[1].U) == [0.6 * U_f, 0.3 * U_f]  # SI inside
    # the paper's coordinates are derived, and they are exactly the numbers converted at the edge
    assert [(b.gap_deg, b.direction) for b in branches] == [(2.12, "up"), (2.12, "down")]
    assert list(branches[1].U_ratio) == [0.6, 0.3]
    d = branches[1].as_dict(B)
    assert list(d) == ["gap_deg", "direction", "U_f_m_s", "U_ratio", "regime", "period_k", "frequency_hz",
                       "rms_normalised"]
    assert (d["gap_deg"], d["U_f_m_s"], d["U_ratio"]) == (2.12, U_f, [0.6, 0.3])
    bounds = regime_boundaries(branches[0])
    assert set(bounds) == {"lco_onset", "jump", "divergence"}


def test_sweep_in_si_is_the_run_built_by_hand(rom4, U_f):
    """One speed in m/s: the sweep is the plant run from the gap edge, analysed; the next speed starts
    from where that run ended."""
    hinge = FreeplayHinge.from_deg(2.12)
    U1, U2 = 0.3 * U_f, 0.4 * U_f
    br = sweep(rom4, hinge, [U2, U1], U_f=U_f, t_transient=20.0, t_record=10.0, max_extend=0)
    assert br.hinge == hinge and list(br.U) == [U1, U2] and br.U_f == U_f
    first = FreeplayPlant(rom4, U1, hinge).simulate(edge_initial_state(rom4, hinge), 30.0, 5e-3,
                                                    beta_bound=100 * hinge.half_width)
    m1 = analyze(first, hinge.half_width, 20.0)
    assert m1.regime == "lco"  # so the second speed continues from the first's end state
    m2 = analyze(FreeplayPlant(rom4, U2, hinge).simulate(first.final_state, 30.0, 5e-3,
                                                         beta_bound=100 * hinge.half_width), hinge.half_width, 20.0)
    for got, want in zip(br.metrics, (m1, m2)):
        assert (got.regime, got.period_k, got.n_cycles) == (want.regime, want.period_k, want.n_cycles)
        assert got.frequency_hz == pytest.approx(want.frequency_hz, rel=1e-12)
        for dof in ("alpha", "beta", "h"):
            assert got.rms[dof] == pytest.approx(want.rms[dof], rel=1e-12)
    assert br.normalised(B)["beta"][0] == pytest.approx(m1.rms["beta"] / math.radians(2.12), rel=1e-12)


def test_sweep_takes_a_preloaded_hinge(rom4, U_f):
    """An offset gap: the flap starts on delta_hi, the analysis scales by the half-width."""
    hinge = FreeplayHinge.preloaded(math.radians(1.0), 0.1 * rom4.section.K_beta * math.radians(1.0),
                                    rom4.section.K_beta)
    assert hinge.delta_lo > 0
    U = 0.7 * U_f
    (got,) = sweep(rom4, hinge, [U], U_f=U_f, t_transient=5.0, t_record=5.0, max_extend=0).metrics
    x0 = edge_initial_state(rom4, hinge)
    assert x0[2] == hinge.delta_hi
    bound = 0.5 * (hinge.delta_lo + hinge.delta_hi) + 100 * hinge.half_width
    want = analyze(FreeplayPlant(rom4, U, hinge).simulate(x0, 10.0, 5e-3, beta_bound=bound), hinge.half_width, 5.0)
    assert (got.regime, got.period_k) == (want.regime, want.period_k) and want.regime == "lco"
    assert got.rms["beta"] == pytest.approx(want.rms["beta"], rel=1e-12)
    br = SweepBranch(hinge=hinge, direction="up", U_f=U_f, U=[U], metrics=[got])
    assert br.gap_deg == pytest.approx(1.0, rel=1e-12)


def test_regime_boundaries_are_in_m_per_s(U_f):
    def met(regime, f):
        return LcoMetrics(regime=regime, period_k=int(regime == "lco"), frequency_hz=f, period_s=math.nan,
                          rms={}, peak={}, mean={}, n_cycles=0, growth_rate=0.0)

    U = [10.0, 12.0, 14.0, 16.0, 18.0]
    br = SweepBranch(hinge=FreeplayHinge.from_deg(1.0), direction="down", U_f=U_f, U=U[::-1],
                     metrics=[met("divergent", math.nan), met("lco", 8.0), met("lco", 3.5), met("lco", 3.0),
                              met("decay", math.nan)])
    assert regime_boundaries(br) == {"lco_onset": 11.0, "jump": 15.0, "divergence": 17.0}
    assert regime_boundaries_ratio(br) == pytest.approx({"lco_onset": 11.0 / U_f, "jump": 15.0 / U_f,
                                                         "divergence": 17.0 / U_f}, rel=1e-15)


def test_sweep_refuses_the_old_call_in_degrees_and_ratios(rom4):
    """Old call sites (half-gap in degrees, U/U_f) fail loudly, saying what to write instead."""
    with pytest.raises(TypeError, match=r"m/s.*FreeplayHinge\.from_deg\(2\.12\)"):
        sweep(rom4, 2.12, [0.3], U_f=24.0)
    with pytest.raises(TypeError, match=r"FreeplayHinge\.from_deg\(2\.12\)"):
        bifurcation(rom4, [2.12], [0.3], U_f=24.0)
    with pytest.raises(TypeError, match=r"FreeplayHinge\.from_deg\(1\.15\)"):
        bifurcation(rom4, 1.15, [0.3], U_f=24.0)


def test_sweep_rejects_bad_input(rom4):
    gap = FreeplayHinge.from_deg(2.12)
    with pytest.raises(TypeError, match="FreeplayHinge"):
        sweep(rom4, "2.12", [10.0], U_f=24.0)
    with pytest.raises(ValueError, match="zero-width"):
        sweep(rom4, FreeplayHinge.linear(), [10.0], U_f=24.0)
    with pytest.raises(ValueError, match="zero-width"):
        sweep(rom4, FreeplayHinge(0.01, 0.01), [10.0], U_f=24.0)
    with pytest.raises(ValueError):
        sweep(rom4, gap, [10.0], direction="sideways", U_f=24.0)
    with pytest.raises(ValueError, match="speeds"):
        sweep(rom4, gap, [-10.0], U_f=24.0)
    with pytest.raises(ValueError, match="speeds"):
        sweep(rom4, gap, [], U_f=24.0)
    with pytest.raises(TypeError, match="speeds"):
        sweep(rom4, gap, 10.0, U_f=24.0)
    with pytest.raises(ValueError, match="U_f"):
        sweep(rom4, gap, [10.0], U_f=0.0)
    with pytest.raises(ValueError):
        bifurcation(rom4, [], [10.0], U_f=24.0)
    with pytest.raises(TypeError, match="list"):
        bifurcation(rom4, gap, [10.0], U_f=24.0)
    with pytest.raises(ValueError, match="zero-width"):
        bifurcation(rom4, [gap, FreeplayHinge.linear()], [10.0], U_f=24.0)
    with pytest.raises(TypeError, match="FreeplayHinge"):
        SweepBranch(hinge=2.12, direction="up", U_f=24.0, U=[10.0], metrics=[None])


@pytest.mark.slow
def test_regime_boundaries_near_the_paper(rom4, U_f):
    """Paper: LCO onset 0.18 U_f, jump 0.53-0.55 U_f, divergence within 2 % of U_f.

    Tolerances are honest, not tuned: see designs/freeplay.md for where and
    why this implementation's boundaries differ.
    """
    ratios = np.round(np.arange(0.1, 1.1001, 0.02), 4)
    gap = FreeplayHinge.from_deg(2.12)
    up = sweep(rom4, gap, ratios * U_f, U_f=U_f)
    down = sweep(rom4, gap, ratios * U_f, direction="down", U_f=U_f)
    bu, bd = ({k: v / U_f for k, v in regime_boundaries(b).items()} for b in (up, down))  # [m/s] -> [U/U_f]
    assert bu["lco_onset"] == pytest.approx(0.18, abs=0.1)
    assert bd["lco_onset"] == pytest.approx(0.18, abs=0.05)
    assert bu["jump"] == pytest.approx(0.54, abs=0.1)
    assert bu["divergence"] == pytest.approx(1.0, abs=0.03)


# -- the analysis window is chosen from the signal -------------------------------
def _prefix(res, t_end):
    keep = res.t <= t_end + 1e-9
    return FreeplayResponse(t=res.t[keep], x=res.x[:, keep], u=res.u[keep], w=res.w[keep],
                            freeplay_moment=res.freeplay_moment[keep], state_names=res.state_names)


@pytest.fixture(scope="module")
def plant049(rom4, U_f):
    return FreeplayPlant(rom4, 0.49 * U_f, FreeplayHinge.from_deg(2.12))


def test_regime_at_049_settles_once_and_stays(rom4, plant049):
    """From the gap edge (the CLI's run) at t_end = 30, 40, 60, 100 s.

    This run wanders on a chaotic set that coexists with the stable 10.9 Hz
    cycle; when (or whether) it lands on the cycle is decided by rounding, so
    the exact label is not a property of the physics. What must hold: once a
    run is labelled a limit cycle, every longer run is too, with the same
    detected end of the transient and the same frequency (a fixed half of the
    record would move with t_end); and Floquet multipliers are either given or
    explained.
    """
    hinge = plant049.hinge
    res = plant049.simulate(edge_initial_state(rom4, hinge), 100.0, 5e-3)
    mets = [analyze(_prefix(res, T), hinge.delta_hi, plant=plant049) for T in (30, 40, 60, 100)]
    regimes = [m.regime for m in mets]
    first = regimes.index("lco") if "lco" in regimes else len(regimes)
    assert set(regimes[first:]) <= {"lco"} and set(regimes[:first]) <= {"nonperiodic"}, regimes
    settled = mets[first:]
    if settled:
        starts, freqs = [m.t_start for m in settled], [m.frequency_hz for m in settled]
        assert max(starts) - min(starts) < 0.01  # the same crossing (the section level moves a little)
        assert max(freqs) - min(freqs) < 1e-4 * freqs[0]
    for m in mets:
        assert (len(m.floquet) > 0) != bool(m.floquet_note)  # multipliers, or a reason why not


def test_transient_is_detected_not_assumed(rom4, plant049):
    """A slow transient onto the 10.9 Hz cycle (|mu| = 0.98): 30 s already give the cycle, with the window
    starting where the signal became periodic; the period agrees with a 100 s run's last cycles."""
    hinge = plant049.hinge
    ref = FreeplayPlant(rom4, 0.73 * plant049.U / 0.49, hinge)  # seed the 10.9 Hz cycle from its branch
    x0 = ref.simulate(edge_initial_state(rom4, hinge), 20.0, 5e-3).final_state
    res = plant049.simulate(1.1 * x0, 100.0, 5e-3)
    mets = {T: analyze(_prefix(res, T), hinge.delta_hi, plant=plant049) for T in (30, 40, 60, 100)}
    assert {m.regime for m in mets.values()} == {"lco"}
    assert {m.period_k for m in mets.values()} == {1}
    starts = [m.t_start for m in mets.values()]
    assert max(starts) - min(starts) < 0.5 and 5.0 < starts[0] < 28.0  # the transient's end, from the signal
    tail = res.t >= 90.0
    cr = poincare_crossings(res.t[tail], res.x[2, tail], res.x[5, tail], float(res.x[2, tail].mean()))
    assert mets[30].frequency_hz == pytest.approx(1 / np.diff(cr).mean(), rel=1e-4)
    assert mets[30].frequency_hz == pytest.approx(10.94, abs=0.01)  # the "clean 10.9 Hz cycle"
    assert all(abs(m.floquet[0]) < 1 for m in mets.values())


def test_floquet_says_why_it_is_empty(rom4, plant049):
    t = np.arange(0, 40, 0.005)
    w, d = 2 * np.pi * 4, 0.03
    qp = np.sin(w * t) + 0.3 * np.sin(w * t / math.sqrt(5))
    dqp = w * np.cos(w * t) + 0.3 * w / math.sqrt(5) * np.cos(w * t / math.sqrt(5))
    met = analyze(synthetic(t, d * qp, d * dqp), d, plant=plant049)
    assert met.regime == "nonperiodic" and met.floquet == () and "not periodic" in met.floquet_note
    p1 = analyze(synthetic(t, d * np.sin(w * t), d * w * np.cos(w * t)), d)
    assert p1.regime == "lco" and p1.floquet == () and "no plant" in p1.floquet_note
