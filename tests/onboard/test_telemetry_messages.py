"""The one table of periodic telemetry messages (``telemetry.PERIODIC_MESSAGES``).

References: the message ids of the MAVLink ``common`` dialect as pymavlink generates them
(``MAVLINK_MSG_ID_<NAME>``, exact), and the default rates that docs/onboard-link.md states
in its message table (exact).
"""

import dataclasses
import re
from pathlib import Path

import pytest

from copterlab.onboard.telemetry import PERIODIC_MESSAGES, TelemetryError, TelemetryRates

DOC = Path(__file__).resolve().parents[2] / "docs" / "onboard-link.md"


def test_ids_are_the_mavlink_common_ids():
    common = pytest.importorskip("pymavlink.dialects.v20.common",
                                 reason="needs pymavlink (the MAVLink dialect)")
    for kind, name, msg_id, _ in PERIODIC_MESSAGES:
        assert getattr(common, f"MAVLINK_MSG_ID_{name}") == msg_id, kind
    assert len({row[0] for row in PERIODIC_MESSAGES}) == len(PERIODIC_MESSAGES)
    assert len({row[2] for row in PERIODIC_MESSAGES}) == len(PERIODIC_MESSAGES)


def test_rates_follow_the_table_and_the_documented_defaults():
    rates = TelemetryRates()
    names = [f.name for f in dataclasses.fields(TelemetryRates)]
    assert names == [f"{kind}_hz" for kind, _, _, _ in PERIODIC_MESSAGES]
    documented = dict(re.findall(r"^\| ([A-Z_]+) \| ([0-9.]+) Hz \|", DOC.read_text("utf-8"),
                                 re.MULTILINE))
    for kind, name, _, rate in PERIODIC_MESSAGES:
        assert getattr(rates, f"{kind}_hz") == rate
        if name in documented:  # HOME_POSITION and MISSION_CURRENT are described in prose
            assert float(documented[name]) == rate, name
    assert len(documented) >= 10
    with pytest.raises(TelemetryError, match="vfr_hud_hz"):
        TelemetryRates(vfr_hud_hz=-1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        rates.attitude_hz = 1.0
