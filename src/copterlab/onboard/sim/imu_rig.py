"""A ready-wired simulated IMU for software-in-the-loop: chip, bus and driver together,
fed from the flight simulator's state each plant step."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from copterlab.onboard.hal import Clock
from copterlab.onboard.mpu6050 import DEFAULT_ADDRESS, IDENTITY_3, MPU6050
from copterlab.onboard.sim.bus import SimI2CBus
from copterlab.onboard.sim.mpu6050_device import (
    MPU6050Imperfections,
    SimMPU6050,
    specific_force_body,
)


@dataclass
class SimImuRig:
    """A :class:`SimMPU6050` on a :class:`SimI2CBus` with its :class:`MPU6050` driver.

    Attributes
    ----------
    bus, device, driver
        The parts; the flight code uses ``driver`` (or ``bus`` with its own driver).
    lever_arm_b : ndarray (3,) or None
        IMU position relative to the centre of mass, body frame [m].
    """

    bus: SimI2CBus
    device: SimMPU6050
    driver: MPU6050
    lever_arm_b: np.ndarray | None = None

    @classmethod
    def create(cls, clock: Clock, *, imperfections: MPU6050Imperfections | None = None,
               seed: int = 0, R_bs: Sequence[Sequence[float]] = IDENTITY_3,
               lever_arm_b: Sequence[float] | None = None, address: int = DEFAULT_ADDRESS,
               **driver_kwargs) -> SimImuRig:
        """Wire a chip (drawn from ``seed`` unless ``imperfections`` is given), a bus and a
        driver on ``clock``; ``driver_kwargs`` go to :class:`MPU6050` (ranges, DLPF,
        rate). The driver is not initialised: the flight code does that."""
        device = SimMPU6050(imperfections, seed=seed, R_bs=R_bs)
        bus = SimI2CBus()
        bus.attach(address, device)
        driver = MPU6050(bus, address, clock=clock, R_bs=R_bs, **driver_kwargs)
        arm = None if lever_arm_b is None else np.asarray(lever_arm_b, dtype=float)
        return cls(bus, device, driver, arm)

    def feed(self, time_s: float, R_eb, accel_e, omega_b, omega_dot_b=None,
             temperature_c: float | None = None) -> None:
        """Give the chip the true motion at ``time_s`` [s].

        Parameters
        ----------
        R_eb : (3, 3)
            Body → Earth rotation.
        accel_e : (3,)
            Acceleration of the centre of mass, Earth frame (z up) [m/s²].
        omega_b : (3,)
            Body rate [rad/s].
        omega_dot_b : (3,), optional
            Angular acceleration [rad/s²] (used with a lever arm).
        temperature_c : float, optional
            Die temperature [°C].
        """
        f_b = specific_force_body(accel_e, R_eb, omega_b=omega_b, omega_dot_b=omega_dot_b,
                                  lever_arm_b=self.lever_arm_b)
        self.device.set_truth(f_b, omega_b, temperature_c, time_s)
