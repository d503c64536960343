"""Simulated hardware behind the :mod:`copterlab.onboard.hal` interfaces.

* :mod:`.bus` - an I2C bus that routes transactions to simulated devices by address and
  can inject faults (NACK, timeout);
* :mod:`.clock` - a clock that advances only when told to (or when the code sleeps);
* :mod:`.mpu6050_device` - a register-level MPU6050 answering from the simulator's truth;
* :mod:`.esc_outputs` - ESC outputs that record every command.
"""
