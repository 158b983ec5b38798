"""Physics checks of the Wong-Reece / Bekker model against closed forms and known trends."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.errors import ConfigError
from workbench.sim.terramechanics import (
    JLU_MARS2,
    ForceTable,
    Wheel,
    bekker_static_sinkage,
    bulldozing_resistance,
    get_soil,
    wheel_forces,
)

WHEEL = Wheel()


def test_bekker_closed_form_hand_computed():
    # W = 150 N, b = 0.4, r = 0.25, JLU Mars-2: k = 15.69e3 / 0.4 + 983.36e3 = 1.022585e6
    k = 15.69e3 / 0.4 + 983.36e3
    expected = (3 * 150 / ((3 - 1.023) * k * 0.4 * np.sqrt(0.5))) ** (2 / (2 * 1.023 + 1))
    assert bekker_static_sinkage(150.0, WHEEL, JLU_MARS2) == pytest.approx(expected, rel=1e-12)
    assert 0.008 < expected < 0.011  # ~9 mm


@pytest.mark.parametrize("load", [80.0, 150.0, 300.0])
def test_static_sinkage_matches_bekker(load):
    # At zero slip the Wong-Reece load balance should land near
    # Bekker's closed form (which uses the small-sinkage chord approximation and a parabolic
    # stress distribution, so agreement is approximate: within 30 %).
    soil = JLU_MARS2
    table = ForceTable.build(WHEEL, soil, n_sinkage=300, max_sinkage=0.06)
    z_wr = float(table.sinkage_for(0.0, load))
    z_b = bekker_static_sinkage(load, WHEEL, soil)
    assert z_wr == pytest.approx(z_b, rel=0.3)


def test_load_grows_with_sinkage_and_sinkage_with_load():
    z = np.linspace(0.002, 0.05, 30)
    W, _, _ = wheel_forces(0.2, z, WHEEL, JLU_MARS2)
    assert np.all(np.diff(W) > 0)
    table = ForceTable.build(WHEEL, JLU_MARS2)
    zs = table.sinkage_for(0.2, np.array([100.0, 200.0, 300.0]))
    assert np.all(np.diff(zs) > 0)


def test_slip_sinkage_deepens_with_slip():
    # Ishigami et al. 2007: n = n0 + n1 |s| -> same load, more sinkage at higher slip.
    table = ForceTable.build(WHEEL, JLU_MARS2)
    z = table.sinkage_for(np.array([0.0, 0.3, 0.6, 0.9]), 150.0)
    assert np.all(np.diff(z) > 0)
    assert z[-1] > 1.5 * z[0]


def test_drawbar_pull_rises_then_saturates_and_torque_rises():
    table = ForceTable.build(WHEEL, JLU_MARS2)
    s = np.linspace(0.0, 1.0, 21)
    z = table.sinkage_for(s, 150.0)
    dp, T = table.forces(s, z)
    assert dp[0] < 0  # compaction resistance exceeds thrust at zero slip
    assert dp[10] > 0
    # Wong-Reece: steep rise at small slip, then the curve flattens (saturation).
    assert dp[4] - dp[0] > 3 * (dp[-1] - dp[-5])
    assert dp[-1] - dp[-5] < 0.1 * (dp.max() - dp.min())
    assert np.all(np.diff(T) > 0)


def test_bulldozing_resistance_rankine():
    kp = np.tan(np.radians(45 + 37.2 / 2)) ** 2
    h = 0.05
    expected = 0.4 * (0.5 * 1500 * 9.81 * h**2 * kp + 2 * 609.0 * h * np.sqrt(kp))
    assert float(bulldozing_resistance(h, WHEEL, JLU_MARS2)) == pytest.approx(expected)
    assert float(bulldozing_resistance(0.0, WHEEL, JLU_MARS2)) == 0.0


def test_soil_lookup_and_errors():
    assert get_soil("jlu_mars2") is JLU_MARS2
    with pytest.raises(ConfigError, match="unknown soil"):
        get_soil("cheese")
    with pytest.raises(ConfigError):
        Wheel(radius=-1.0)
