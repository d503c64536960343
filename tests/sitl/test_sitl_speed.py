"""The fast path of the SITL and its pacing (docs/sitl.md, "Speed").

* The compiled world loop (plant, rotor vibration, MPU6050 filter between two control
  ticks, ``Sitl._advance``) gives the same numbers, bit for bit, as the per-step Python
  path it replaces (``Sitl._python_step``, also what runs while the chip is asleep or the
  battery drains): a take-off, a hover and a landing flown both ways.
* Pacing at K × real time and lockstep: checked on a fake wall clock (no timing in a
  test): the sleeps add up to t/K; lockstep slips when the machine is late, free pacing
  catches up instead.
"""

import math

import numpy as np
import pytest
from sitl_setup import ALTITUDE_M, fly_to_mission, make_sitl

import copterlab.sitl.harness as harness
from copterlab.errors import CopterlabError
from copterlab.sitl.harness import Pacing, SitlBattery
from copterlab.sitl.scenario import run_scenario


def _flight(force_python: bool, monkeypatch, **kw):
    sitl = make_sitl(seed=2, **kw)
    if force_python:
        monkeypatch.setattr(sitl.imu, "chip_kernel", lambda: None)
    try:
        r = run_scenario(sitl, "hover", altitude_m=ALTITUDE_M, hover_s=1.0)
        assert r.exit_status == "completed", r.exit_reason
        rec = sitl.record
        return (r, rec.position_e.copy(), rec.euler_estimate_rad.copy(), rec.pulses_us.copy(),
                sitl.imu.read(0x3B, 14), sitl.position_sensor.n_fixes)
    finally:
        sitl.close()


def test_compiled_world_loop_equals_the_python_steps(monkeypatch):
    fast = _flight(False, monkeypatch)
    slow = _flight(True, monkeypatch)
    assert fast[0].ticks == slow[0].ticks > 1500
    np.testing.assert_array_equal(fast[1], slow[1])  # true positions
    np.testing.assert_array_equal(fast[2], slow[2])  # estimated attitude
    np.testing.assert_array_equal(fast[3], slow[3])  # ESC pulses
    assert fast[4] == slow[4]  # the chip's registers at the end
    assert fast[5] == slow[5] > 100  # position fixes
    assert fast[0].events == slow[0].events
    assert any(e.startswith("touchdown") for _, e in fast[0].events)


def test_a_draining_battery_takes_the_per_step_path(monkeypatch):
    calls = []
    step = harness.Sitl._python_step

    def counted(self):
        calls.append(1)
        step(self)

    monkeypatch.setattr(harness.Sitl, "_python_step", counted)
    sitl = make_sitl(seed=2, battery=SitlBattery(drain_v_per_s=0.01))
    try:
        assert not sitl.battery.voltage_constant
        sitl.run_for(3.0)
        # one compiled step at a time (the voltage changes every step); the Python path
        # only before the chip samples (power-up, reset wait)
        assert sitl._k_plant == 3000
        assert sitl.battery.time_s == pytest.approx(3.0)
        assert 0 < len(calls) < 300
    finally:
        sitl.close()


class _FakeWall:
    """The harness's ``time`` module on a fake clock: ``monotonic`` (read once per clock
    advance) lets ``work_s`` of wall time pass first (the machine's own computing time),
    ``sleep`` moves it on."""

    def __init__(self, work_s=0.0):
        self.now = 100.0
        self.slept = 0.0
        self.work_s = work_s

    def monotonic(self):
        self.now += self.work_s
        return self.now

    def sleep(self, s):
        assert s > 0
        self.slept += s
        self.now += s


def _paced(monkeypatch, wall, **kw):
    monkeypatch.setattr(harness, "time", wall)
    sitl = make_sitl(seed=1, **kw)
    t0 = wall.now
    sitl.run_for(2.0)
    return sitl, wall.now - t0


@pytest.mark.parametrize("k", [1.0, 10.0, 0.5])
def test_pacing_runs_k_times_real_time(monkeypatch, k):
    wall = _FakeWall(work_s=1e-5)
    sitl, elapsed = _paced(monkeypatch, wall, pacing=Pacing(speed_factor=k))
    assert sitl.realtime and sitl.speed_factor == k
    # 2 s simulated take 2/K s of wall time, to the first tick's 4 ms
    assert elapsed == pytest.approx(2.0 / k, abs=0.005 / k + 1e-4)
    assert sitl.lockstep_slip_s == 0.0


def test_lockstep_slips_where_free_pacing_catches_up(monkeypatch):
    # a machine that needs 10 ms of wall time per 4 ms tick cannot run at 1x
    slow = 0.010
    free, elapsed_free = _paced(monkeypatch, _FakeWall(work_s=slow),
                                pacing=Pacing(speed_factor=1.0))
    lock, elapsed_lock = _paced(monkeypatch, _FakeWall(work_s=slow),
                                pacing=Pacing(speed_factor=1.0, lockstep=True))
    assert free.lockstep_slip_s == 0.0 and free.n_lockstep_slips == 0
    assert lock.n_lockstep_slips > 400 and lock.lockstep_slip_s > 2.5
    # both took the machine's time (no sleeping when late): about 5 s for 2 s simulated
    assert elapsed_free == pytest.approx(5.0, rel=0.05)
    assert elapsed_lock == pytest.approx(5.0, rel=0.05)


def test_lockstep_keeps_simulated_time_on_k_times_wall_time(monkeypatch):
    # after a stall of 1 s of wall time (a debugger, a swap) lockstep resumes at K x from
    # there: simulated time = K·(wall − wall0) with the new wall0, never a 10x burst
    wall = _FakeWall(work_s=1e-5)
    monkeypatch.setattr(harness, "time", wall)
    sitl = make_sitl(seed=1, pacing=Pacing(speed_factor=2.0, lockstep=True))
    sitl.run_for(1.0)
    wall.now += 1.0
    sitl.run_for(0.02)  # the late tick slips
    slipped = sitl.lockstep_slip_s
    assert slipped == pytest.approx(2.0, abs=0.02)
    w0 = wall.now
    sitl.run_for(1.0)
    assert wall.now - w0 == pytest.approx(0.5, abs=0.005)
    assert sitl.lockstep_slip_s == slipped


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), 1e4, True, "2"])
def test_speed_factor_must_be_a_positive_number(bad):
    with pytest.raises(CopterlabError, match="speed factor"):
        make_sitl(seed=1, pacing=Pacing(speed_factor=bad))


def test_paced_params_scale_the_link_loss_timeout():
    assert harness.paced_params(None) == {}
    assert harness.paced_params(1.0) == {}
    assert harness.paced_params(4.0) == {"FS_GCS_TIMEOUT": 20.0}
    assert harness.paced_params(100.0) == {"FS_GCS_TIMEOUT": 120.0}  # the parameter's max


class _Every:
    """A sampler without ``next_sample_s``: called after every plant step."""

    def __init__(self):
        self.times = []

    def sample(self, t, state):
        assert state.shape[0] >= 13
        self.times.append(t)


class _TenHz(_Every):
    """A 10 Hz sampler that tells the compiled loop when it is next due."""

    def __init__(self):
        super().__init__()
        self.next_sample_s = 0.1

    def sample(self, t, state):
        if t + 1e-9 >= self.next_sample_s:
            self.times.append(t)
            self.next_sample_s += 0.1


def test_step_samplers_see_every_due_step():
    sitl = make_sitl(seed=1)
    ten, every = _TenHz(), _Every()
    sitl.add_step_sampler(ten)
    sitl.add_step_sampler(every)
    try:
        sitl.run_for(1.0)
        n = sitl._k_plant
    finally:
        sitl.close()
    assert n >= 1000
    assert ten.times == pytest.approx([0.1 * k for k in range(1, n // 100 + 1)], abs=1e-9)
    assert every.times == pytest.approx([0.001 * k for k in range(1, n + 1)], abs=1e-9)
    with pytest.raises(CopterlabError, match="sample"):
        sitl.add_step_sampler(object())


@pytest.mark.parametrize("args, message", [
    (["--speed-factor", "2"], "give --mavlink"),
    (["--lockstep"], "give --mavlink"),
    (["--speed-factor", "0", "--mavlink", "udpout:127.0.0.1:14599"], "speed factor"),
    (["--speed-factor", "nan", "--mavlink", "udpout:127.0.0.1:14599"], "speed factor"),
])
def test_cli_pacing_options_need_a_link_and_a_positive_factor(args, message):
    from typer.testing import CliRunner

    from copterlab.cli import app

    res = CliRunner().invoke(app, ["sitl", "--scenario", "idle", "--duration", "1", *args])
    assert res.exit_code == 2 and message in res.output, res.output


def test_a_battery_model_of_its_own_is_not_held_constant():
    class Sagging(harness.SimBattery):
        @property
        def voltage_v(self):
            return 16.0 - 0.1 * self.time_s

    b = Sagging(16.0, 0.0)
    assert harness.SimBattery(16.0, 0.0).voltage_constant
    assert not b.voltage_constant
    b.override_v = 12.0
    assert b.voltage_constant


class _SteppedBattery(harness.SimBattery):
    """A voltage that falls in steps every 10 ms (like an energy model updated at
    intervals), saying when it next changes."""

    def __init__(self):
        super().__init__(16.0, 0.0)

    @property
    def voltage_v(self):
        return 16.0 - 0.001 * math.floor(self.time_s / 0.01 + 1e-9)

    @property
    def voltage_constant_until_s(self):
        return (math.floor(self.time_s / 0.01 + 1e-9) + 1) * 0.01 - 1e-9


def _stepped_flight(force_python, monkeypatch):
    sitl = make_sitl(seed=3)
    b = _SteppedBattery()
    sitl.battery = sitl.fc.battery = sitl.motors.battery = b
    if force_python:
        monkeypatch.setattr(sitl.imu, "chip_kernel", lambda: None)
    try:
        fly_to_mission(sitl, "hover")  # calibrate, arm, take off: the voltage sets the ESCs
        sitl.run_for(1.0)
        return sitl.plant.s.copy(), sitl.record.pulses_us.copy(), b.voltage_v, sitl.time_s
    finally:
        sitl.close()


def test_a_battery_updated_at_intervals_gives_the_per_step_numbers(monkeypatch):
    fast = _stepped_flight(False, monkeypatch)
    slow = _stepped_flight(True, monkeypatch)
    np.testing.assert_array_equal(fast[0], slow[0])
    np.testing.assert_array_equal(fast[1], slow[1])
    assert fast[3] == slow[3] > 5.0
    assert fast[2] == slow[2] == pytest.approx(16.0 - 0.1 * fast[3], abs=0.002)
    assert fast[0][2] > 2.0  # airborne
