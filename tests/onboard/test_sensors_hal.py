"""Hardware interfaces and the simulated bus, clock and ESC outputs.

Reference figures: servo pulse range 1000-2000 µs (onboard spec, appendix H), 7-bit I2C
addresses (I2C specification UM10204), the MPU6050 at 0x68.
"""

import time

import pytest

from copterlab.errors import CopterlabError
from copterlab.onboard import hal
from copterlab.onboard.hal import BusError, EscOutputError, validate_pulses_us
from copterlab.onboard.sim.bus import SimI2CBus
from copterlab.onboard.sim.clock import SimClock
from copterlab.onboard.sim.esc_outputs import RecordingEscOutputs


class _Echo:
    """A trivial device: a 256-byte register file."""

    def __init__(self):
        self.regs = bytearray(256)

    def write(self, register, data):
        self.regs[register:register + len(data)] = data

    def read(self, register, length):
        return bytes(self.regs[register:register + length])


def test_sim_parts_satisfy_the_protocols():
    assert isinstance(SimI2CBus(), hal.I2CBus)
    assert isinstance(SimClock(), hal.Clock)
    assert isinstance(hal.SystemClock(), hal.Clock)
    assert isinstance(RecordingEscOutputs(4), hal.EscOutputs)


def test_pulse_validation():
    assert validate_pulses_us([1000, 1500.0, 2000, 1234], 4) == (1000, 1500, 2000, 1234)
    with pytest.raises(EscOutputError, match="channel 1: pulse 999"):
        validate_pulses_us([1000, 999, 1000, 1000], 4)
    with pytest.raises(EscOutputError, match="channel 3: pulse 2001"):
        validate_pulses_us([1000, 1000, 1000, 2001], 4)
    with pytest.raises(EscOutputError, match="3 pulses, expected 4"):
        validate_pulses_us([1000] * 3, 4)
    with pytest.raises(EscOutputError, match="not an integer"):
        validate_pulses_us([1000, 1500.5, 1000, 1000], 4)
    with pytest.raises(EscOutputError, match="not an integer"):
        validate_pulses_us([1000, float("nan"), 1000, 1000], 4)
    with pytest.raises(EscOutputError, match="not an integer"):
        validate_pulses_us([1000, True, 1000, 1000], 4)


def test_bus_error_is_both_a_copterlab_error_and_an_oserror():
    e = BusError("x", address=0x68, register=0x3B, kind="timeout")
    assert isinstance(e, CopterlabError) and isinstance(e, OSError)
    assert (e.address, e.register, e.kind) == (0x68, 0x3B, "timeout")


def test_bus_routes_by_address_and_logs():
    bus = SimI2CBus(log=True)
    a, b = _Echo(), _Echo()
    bus.attach(0x68, a)
    bus.attach(0x69, b)
    bus.write_register(0x68, 0x10, b"\x01\x02")
    bus.write_register(0x69, 0x10, b"\x03")
    assert bus.read_registers(0x68, 0x10, 2) == b"\x01\x02"
    assert bus.read_registers(0x69, 0x10, 1) == b"\x03"
    assert [t.direction for t in bus.transactions] == ["write", "write", "read", "read"]
    assert (bus.n_reads, bus.n_writes) == (2, 2)
    with pytest.raises(CopterlabError, match="already has a device"):
        bus.attach(0x68, _Echo())
    bus.detach(0x69)
    with pytest.raises(BusError, match="no device"):
        bus.read_registers(0x69, 0x10, 1)


def test_bus_fault_injection_counts_and_filters():
    bus = SimI2CBus()
    bus.attach(0x68, _Echo())
    bus.inject_fault("nack", address=0x68, register=0x3B, direction="read", count=2)
    bus.read_registers(0x68, 0x00, 1)  # another register: unaffected
    bus.write_register(0x68, 0x3B, b"\x00")  # a write: unaffected
    for _ in range(2):
        with pytest.raises(BusError) as info:
            bus.read_registers(0x68, 0x3B, 14)
        assert info.value.kind == "nack"
        assert "address 0x68, register 0x3B not acknowledged" in str(info.value)
    bus.read_registers(0x68, 0x3B, 14)  # the two faults are used up
    bus.inject_fault("timeout", count=None)  # any transaction, until cleared
    for _ in range(5):
        with pytest.raises(BusError, match="timed out"):
            bus.write_register(0x68, 0x01, b"\x00")
    bus.clear_faults()
    bus.write_register(0x68, 0x01, b"\x00")


def test_bus_rejects_malformed_transactions():
    bus = SimI2CBus()
    bus.attach(0x68, _Echo())
    with pytest.raises(CopterlabError, match="7-bit"):
        bus.read_registers(0x80, 0, 1)
    with pytest.raises(CopterlabError, match="0x00-0xFF"):
        bus.read_registers(0x68, 256, 1)
    with pytest.raises(CopterlabError, match="length"):
        bus.read_registers(0x68, 0, 0)
    with pytest.raises(CopterlabError, match="zero bytes"):
        bus.write_register(0x68, 0, b"")
    with pytest.raises(CopterlabError, match="fault kind"):
        bus.inject_fault("smoke")


def test_sim_clock_advances_only_when_told_and_reports_intervals():
    seen = []
    clock = SimClock(1.0, on_advance=lambda a, b: seen.append((a, b)))
    assert clock.now_s() == 1.0
    clock.sleep_until(1.5)
    clock.sleep_until(1.2)  # in the past: no-op
    clock.advance(0.25)
    clock.set_time(2.0)
    assert clock.now_s() == 2.0
    assert seen == [(1.0, 1.5), (1.5, 1.75), (1.75, 2.0)]
    with pytest.raises(CopterlabError, match="before the current time"):
        clock.set_time(1.0)
    with pytest.raises(CopterlabError, match=">= 0"):
        clock.advance(-0.1)


def test_system_clock_is_monotonic_and_sleeps():
    clock = hal.SystemClock()
    t0 = clock.now_s()
    clock.sleep_until(t0 - 1.0)  # past deadline: returns at once
    clock.sleep_until(t0 + 0.01)
    assert clock.now_s() >= t0 + 0.01
    assert clock.now_s() <= time.monotonic()


def test_recording_esc_outputs_keep_a_timed_history():
    clock = SimClock()
    esc = RecordingEscOutputs(4, clock=clock)
    assert esc.n_channels == 4
    assert esc.last_pulses_us == (1000,) * 4  # zero throttle before any command
    esc.write_pulses_us([1000, 1100, 1200, 1300])
    clock.advance(0.015)  # appendix H: a command every 15 ms
    esc.write_pulses_us([1500] * 4)
    assert esc.times_s().tolist() == [0.0, 0.015]
    assert esc.pulses_array_us().shape == (2, 4)
    df = esc.to_dataframe()
    assert list(df.columns) == ["time_s", "pulse_0_us", "pulse_1_us", "pulse_2_us",
                                "pulse_3_us"]
    assert df["pulse_3_us"].tolist() == [1300, 1500]
    with pytest.raises(EscOutputError):
        esc.write_pulses_us([2500] * 4)
    assert esc.last_pulses_us == (1500,) * 4  # a rejected command changes nothing
    quiet = RecordingEscOutputs(2, keep_history=False)
    quiet.write_pulses_us([1000, 2000])
    assert quiet.history == [] and quiet.n_writes == 1


def test_linux_i2c_bus_reports_os_errors_as_bus_errors(tmp_path):
    with pytest.raises(CopterlabError, match="cannot open I2C bus /dev/i2c-999"):
        hal.LinuxI2CBus(999)
    # a regular file is not an i2c-dev device: the I2C_SLAVE ioctl fails (ENOTTY), which
    # must surface as a BusError naming the address and register
    f = tmp_path / "not-i2c"
    f.write_bytes(b"")
    bus = hal.LinuxI2CBus(path=str(f))
    with pytest.raises(BusError) as info:
        bus.read_registers(0x68, 0x75, 1)
    assert info.value.address == 0x68 and "0x75" in str(info.value)
    bus.close()
