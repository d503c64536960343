"""A simulated I2C bus (implements :class:`copterlab.onboard.hal.I2CBus`).

Devices are attached at 7-bit addresses; a transaction to an empty address is not
acknowledged (:class:`~copterlab.onboard.hal.BusError` of kind ``"nack"``), as on a real
bus. Faults can be injected to test the error paths of drivers: a NACK or a timeout on a
given address / register / direction, once, a number of times, or until cleared.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from copterlab.errors import CopterlabError
from copterlab.onboard.hal import BusError

FAULT_KINDS = ("nack", "timeout")
"""Fault kinds :meth:`SimI2CBus.inject_fault` accepts."""


@runtime_checkable
class SimI2CDevice(Protocol):
    """What a simulated device on :class:`SimI2CBus` implements."""

    def write(self, register: int, data: bytes) -> None:
        """Handle a register write (auto-incrementing from ``register``)."""
        ...

    def read(self, register: int, length: int) -> bytes:
        """Handle a burst read of ``length`` registers from ``register``."""
        ...


@dataclass
class _Fault:
    kind: str
    address: int | None
    register: int | None
    direction: str | None
    remaining: int | None  # None: until cleared

    def matches(self, address: int, register: int, direction: str) -> bool:
        return ((self.address is None or self.address == address)
                and (self.register is None or self.register == register)
                and (self.direction is None or self.direction == direction))


@dataclass(frozen=True, slots=True)
class Transaction:
    """One bus transaction, as logged by :class:`SimI2CBus`.

    Attributes
    ----------
    direction : str
        ``"read"`` or ``"write"``.
    address, register : int
        Device address and first register.
    data : bytes
        Bytes written or read (empty if the transaction failed).
    error : str or None
        Fault kind if it failed.
    """

    direction: str
    address: int
    register: int
    data: bytes
    error: str | None


class SimI2CBus:
    """An I2C bus in memory, routing register transactions to devices by address.

    Parameters
    ----------
    log : bool
        Keep a log of every transaction in :attr:`transactions` (for tests; off by default
        so that a long SITL run does not grow memory).
    """

    def __init__(self, log: bool = False) -> None:
        self._devices: dict[int, SimI2CDevice] = {}
        self._faults: list[_Fault] = []
        self._log = log
        self.transactions: list[Transaction] = []
        self.n_reads = 0
        self.n_writes = 0

    # -- configuration -------------------------------------------------------------
    def attach(self, address: int, device: SimI2CDevice) -> None:
        """Attach ``device`` at 7-bit ``address``; raises if the address is taken."""
        _check_address(address)
        if address in self._devices:
            raise CopterlabError(f"I2C address 0x{address:02X} already has a device")
        self._devices[address] = device

    def detach(self, address: int) -> None:
        """Remove the device at ``address`` (it then NACKs, like an unplugged sensor)."""
        self._devices.pop(address, None)

    def inject_fault(self, kind: str = "nack", *, address: int | None = None,
                     register: int | None = None, direction: str | None = None,
                     count: int | None = 1) -> None:
        """Make matching transactions fail.

        Parameters
        ----------
        kind : {"nack", "timeout"}
            Failure reported in the :class:`BusError`.
        address, register : int, optional
            Restrict the fault to one address / first register (None: any).
        direction : {"read", "write"}, optional
            Restrict the fault to reads or writes (None: both).
        count : int or None
            Number of transactions to fail; None fails until :meth:`clear_faults`.
        """
        if kind not in FAULT_KINDS:
            raise CopterlabError(f"unknown I2C fault kind {kind!r}; choose from {FAULT_KINDS}")
        if direction not in (None, "read", "write"):
            raise CopterlabError(f"fault direction must be 'read', 'write' or None, "
                                 f"got {direction!r}")
        if count is not None and count < 1:
            raise CopterlabError(f"fault count must be >= 1 or None, got {count}")
        self._faults.append(_Fault(kind, address, register, direction, count))

    def clear_faults(self) -> None:
        """Remove all injected faults."""
        self._faults.clear()

    # -- I2CBus interface ------------------------------------------------------------
    def write_register(self, address: int, register: int, data: bytes) -> None:
        """Write ``data`` to the device at ``address`` from ``register`` on."""
        _check_address(address)
        _check_register(register)
        data = bytes(data)
        if not data:
            raise CopterlabError("I2C write of zero bytes")
        self.n_writes += 1
        device = self._transaction_target("write", address, register)
        device.write(register, data)
        if self._log:
            self.transactions.append(Transaction("write", address, register, data, None))

    def read_registers(self, address: int, register: int, length: int) -> bytes:
        """Read ``length`` bytes from the device at ``address`` from ``register`` on."""
        _check_address(address)
        _check_register(register)
        if length < 1:
            raise CopterlabError(f"I2C read length must be >= 1, got {length}")
        self.n_reads += 1
        device = self._transaction_target("read", address, register)
        data = bytes(device.read(register, length))
        if len(data) != length:  # a device model bug, not a bus condition
            raise RuntimeError(f"device at 0x{address:02X} returned {len(data)} bytes, "
                               f"{length} requested")
        if self._log:
            self.transactions.append(Transaction("read", address, register, data, None))
        return data

    # -- internals -------------------------------------------------------------------
    def _transaction_target(self, direction: str, address: int, register: int) -> SimI2CDevice:
        for fault in self._faults:
            if fault.matches(address, register, direction):
                if fault.remaining is not None:
                    fault.remaining -= 1
                    if fault.remaining == 0:
                        self._faults.remove(fault)
                self._fail(fault.kind, direction, address, register)
        device = self._devices.get(address)
        if device is None:
            self._fail("nack", direction, address, register, detail="no device at address")
        return device

    def _fail(self, kind: str, direction: str, address: int, register: int,
              detail: str = "injected fault"):
        if self._log:
            self.transactions.append(Transaction(direction, address, register, b"", kind))
        what = "not acknowledged" if kind == "nack" else "timed out"
        raise BusError(
            f"I2C {direction} at address 0x{address:02X}, register 0x{register:02X} "
            f"{what} ({detail})",
            address=address, register=register, kind=kind,
        )


def _check_address(address: int) -> None:
    if not 0 <= address <= 0x7F:
        raise CopterlabError(f"I2C address {address!r} outside the 7-bit range 0x00-0x7F")


def _check_register(register: int) -> None:
    if not 0 <= register <= 0xFF:
        raise CopterlabError(f"I2C register {register!r} outside 0x00-0xFF")
