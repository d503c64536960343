"""ESC command mapping and arming sequence; fixed-rate loop and its dt guard.

References: servo pulse convention 1000 µs = stop, 2000 µs = full (spec/onboard.md),
exact integer µs; the propulsion chain eqs 3.5, 3.12-3.14 (σ = 1 exactly at the
full-throttle speed of physics.powertrain, tolerance 1e-9 relative); loop timing exact in
simulated time (tolerance 1e-12 s).
"""

from __future__ import annotations

import math

import pytest

from copterlab.errors import CopterlabError
from copterlab.onboard.esc import (
    EscArming,
    EscConfig,
    EscPhase,
    SpeedToThrottle,
    command_to_pulse_us,
    pulse_to_command,
)
from copterlab.onboard.hal import EscOutputError
from copterlab.onboard.loop import FixedRateLoop, guard_dt
from copterlab.onboard.modes import MotorMode
from copterlab.onboard.params import default_parameter_store
from copterlab.onboard.sim.clock import SimClock
from copterlab.onboard.sim.esc_outputs import RecordingEscOutputs
from copterlab.physics import motor
from copterlab.physics.powertrain import full_throttle_speed

ON, IDLE, OFF = MotorMode.ACTIVE, MotorMode.IDLE, MotorMode.OFF


@pytest.mark.parametrize(("cmd", "pulse"), [(0.0, 1000), (1.0, 2000), (0.5, 1500),
                                            (0.1234, 1123), (-0.2, 1000), (1.3, 2000),
                                            (math.nan, 1000)])
def test_modes_esc_command_mapping(cmd, pulse):
    assert command_to_pulse_us(cmd) == pulse
    if 0.0 <= cmd <= 1.0:
        assert pulse_to_command(pulse) == pytest.approx(cmd, abs=0.0005)


def test_modes_esc_floor_is_idle():
    assert command_to_pulse_us(0.0, floor_us=1100) == 1100
    assert command_to_pulse_us(math.nan, floor_us=1100) == 1100
    assert command_to_pulse_us(0.5, floor_us=1100) == 1500


def _run(esc, t_end, mode, cmd, dt=0.01, t0=0.0):
    out = []
    n = int(round((t_end - t0) / dt))
    for k in range(n + 1):
        t = t0 + k * dt
        out.append((t, esc.update(t, mode, [cmd] * esc.n_channels)))
    return out


def test_modes_esc_never_full_throttle_at_power_up():
    hw = RecordingEscOutputs(4)
    esc = EscArming(hw, EscConfig(idle_us=1100, hold_s=3.0, spool_s=1.0, slew_per_s=20.0))
    assert hw.history[0].pulses_us == (1000,) * 4  # power-up: zero throttle
    # The controller asks for full throttle from the very first step after arming.
    log = _run(esc, 6.0, ON, 1.0)
    for t, pulses in log:
        assert len(set(pulses)) == 1
        p = pulses[0]
        if t < 3.0 - 1e-9:
            assert p == 1000  # hold
        elif t < 4.0 - 1e-9:
            assert 1000 <= p <= 1100  # spool-up ramp to idle
        assert p <= 2000
    first_full = min(t for t, pulses in log if pulses[0] == 2000)
    # hold 3 s + spool 1 s + slew (1 - 0.1)/20 = 0.045 s, less the one 10 ms step whose
    # slew is credited at the start of READY: full throttle no earlier than 4.035 s.
    assert first_full >= 4.035 - 1e-9
    ramp = [p[0] for t, p in log if 3.0 <= t <= 4.0]
    assert ramp == sorted(ramp)  # monotonic spool
    # slew limit: at most 20/s x 0.01 s x 1000 µs = 200 µs per step (+1 for rounding)
    steps = [b[1][0] - a[1][0] for a, b in zip(log, log[1:], strict=False)]
    assert max(steps) <= 201


def test_modes_esc_cut_is_immediate_and_rearm_restarts_hold():
    hw = RecordingEscOutputs(4)
    esc = EscArming(hw, EscConfig(idle_us=1100, hold_s=0.5, spool_s=0.2, slew_per_s=1000.0))
    _run(esc, 1.0, ON, 0.8)
    assert esc.ready and esc.pulses_us == (1800,) * 4
    assert esc.update(1.01, OFF) == (1000,) * 4  # motors off: no ramp down
    assert esc.phase is EscPhase.OFF
    assert esc.update(1.02, ON, [0.8] * 4) == (1000,) * 4  # re-armed: hold again
    assert esc.phase is EscPhase.HOLD
    log = _run(esc, 2.0, IDLE, 0.8, t0=1.03)
    assert log[-1][1] == (1100,) * 4  # idle when armed on the ground


def test_modes_esc_bad_commands():
    hw = RecordingEscOutputs(4)
    esc = EscArming(hw, EscConfig(hold_s=0.0, spool_s=0.0, slew_per_s=math.inf))
    assert esc.update(0.0, ON, [0.5, math.nan, 0.0, 2.0]) == (1500, 1100, 1100, 2000)
    assert esc.n_invalid_commands == 1
    with pytest.raises(EscOutputError, match="3 channels, expected 4"):
        esc.update(0.1, ON, [0.5] * 3)
    with pytest.raises(CopterlabError, match="idle pulse"):
        EscConfig(idle_us=900)
    with pytest.raises(CopterlabError, match="hold_s"):
        EscConfig(hold_s=math.nan)


def test_modes_esc_config_from_params_and_live_changes():
    p = default_parameter_store()
    cfg = EscConfig.from_params(p)
    assert cfg == EscConfig(idle_us=1100, hold_s=3.0, spool_s=1.0, slew_per_s=20.0)
    esc = EscArming.with_params(RecordingEscOutputs(4), p)
    p.set("ESC_IDLE_US", 1150)
    p.set("ESC_HOLD_S", 0.5)
    p.set("ESC_SPOOL_S", 0.0)
    assert esc.config == EscConfig(idle_us=1150, hold_s=0.5, spool_s=0.0, slew_per_s=20.0)
    esc.update(0.0, IDLE)
    assert esc.update(0.5, IDLE) == (1150,) * 4  # hold over, no spool: idle at once


def test_modes_esc_speed_to_throttle_matches_full_throttle_speed():
    # Thesis build (spec/onboard.md): X2306 1700 KV, I_m0 1 A at 10 V, R_m 0.076 ohm;
    # F45A R_e 0.01 ohm; 4S 14.8 V. Propeller: C_M = 0.004, D = 5.1 in (illustrative).
    k_e = float(motor.back_emf_constant(1700.0, 1.0, 10.0, 0.076))
    model = SpeedToThrottle(torque_coeff=0.004, air_density_kg_m3=1.225,
                            diameter_m=0.12954, back_emf_constant_v_s_rad=k_e,
                            no_load_current_a=1.0, motor_resistance_ohm=0.076,
                            esc_resistance_ohm=0.01)
    w_max = float(full_throttle_speed(14.8, 0.004, 1.225, 0.12954, k_e,
                                      motor.torque_constant(k_e), 1.0, 0.076, 0.01))
    assert model.throttle(w_max, 14.8) == pytest.approx(1.0, rel=1e-9)
    assert model.throttle(0.0, 14.8) == 0.0
    assert 0.0 < model.throttle(0.5 * w_max, 14.8) < 1.0
    assert model.throttle(1.1 * w_max, 14.8) > 1.0  # out of reach: not clipped here


# --- loop -----------------------------------------------------------------------------------
class ScriptedClock:
    """A clock whose readings come from a list (to produce stalls, zero and negative dt)."""

    def __init__(self, readings):
        self.readings = list(readings)
        self.i = 0
        self.sleeps = []

    def now_s(self):
        v = self.readings[min(self.i, len(self.readings) - 1)]
        self.i += 1
        return v

    def sleep_until(self, t_s):
        self.sleeps.append(t_s)


def test_modes_loop_fixed_rate_on_sim_clock():
    clock = SimClock()
    loop = FixedRateLoop(clock, 250.0)
    ticks = [loop.wait() for _ in range(100)]
    for k, tick in enumerate(ticks):
        assert tick.index == k
        assert tick.time_s == pytest.approx(k * 0.004, abs=1e-12)
        assert tick.dt_s == pytest.approx(0.004, abs=1e-12)
        assert not tick.dt_guarded and not tick.overrun
    assert loop.n_overruns == 0 and loop.n_dt_guarded == 0 and loop.n_iterations == 100


def test_modes_loop_overrun_is_counted_and_dt_clipped_without_burst():
    clock = SimClock()
    loop = FixedRateLoop(clock, 100.0)
    loop.wait()
    loop.wait()  # t = 0.01
    clock.advance(1.0)  # the work of this iteration stalled for 1 s
    tick = loop.wait()
    assert tick.overrun and tick.dt_guarded
    assert tick.raw_dt_s == pytest.approx(1.0, abs=1e-12)
    assert tick.dt_s == pytest.approx(0.05, abs=1e-12)  # 5 periods
    nxt = loop.wait()  # re-synchronised: one period later, not a burst of 100
    assert nxt.time_s - tick.time_s == pytest.approx(0.01, abs=1e-12)
    assert not nxt.overrun and not nxt.dt_guarded
    assert loop.n_overruns == 1 and loop.n_dt_guarded == 1
    assert loop.max_raw_dt_s == pytest.approx(1.0, abs=1e-12)


def test_modes_loop_zero_and_backward_dt_use_the_period():
    # readings: first wait; then (before-sleep, after-sleep) pairs
    clock = ScriptedClock([5.0, 5.0, 5.0, 5.0, 4.9, 4.9, 5.0001])
    loop = FixedRateLoop(clock, 100.0)
    loop.wait()
    zero = loop.wait()  # the clock did not move
    assert zero.raw_dt_s == 0.0 and zero.dt_s == 0.01 and zero.dt_guarded
    back = loop.wait()  # the clock went back 0.1 s
    assert back.raw_dt_s == pytest.approx(-0.1) and back.dt_s == 0.01 and back.dt_guarded
    tiny = loop.wait()  # 0.1 ms after the latest reading: below 0.1 period
    assert tiny.dt_s == pytest.approx(0.001) and tiny.dt_guarded
    assert loop.n_dt_guarded == 3
    assert all(math.isfinite(t.dt_s) and t.dt_s > 0 for t in (zero, back, tiny))


@pytest.mark.parametrize(("raw", "dt", "reason"),
                         [(0.004, 0.004, ""), (0.0, 0.004, "non-positive"),
                          (-1.0, 0.004, "non-positive"), (math.nan, 0.004, "non-finite"),
                          (math.inf, 0.004, "non-finite"), (1e-6, 0.0004, "too small"),
                          (0.5, 0.02, "too large")])
def test_modes_loop_guard_dt(raw, dt, reason):
    g = guard_dt(raw, 0.004, 0.0004, 0.02)
    assert g.dt_s == dt and g.reason == reason and g.guarded == bool(reason)


@pytest.mark.parametrize("rate", [0.0, -5.0, math.nan, math.inf])
def test_modes_loop_bad_rate(rate):
    with pytest.raises(CopterlabError, match="loop rate"):
        FixedRateLoop(SimClock(), rate)
