"""Writes tests/measured/data/*.csv: synthetic thrust-stand exports of a known truth (run
from the repository root with PYTHONPATH=src; the truth is TRUTH in test_measured_exports)."""
import numpy as np

from copterlab.measured.measured_propeller import ConstantPropeller
from copterlab.measured.motor_fit import synthetic_sweep
from copterlab.measured.operating import MotorConstants, ThrottleMap
from copterlab.units import GRAM_FORCE, INCH, KILOGRAM_FORCE, POUND_FORCE, RPM

truth = MotorConstants(1 / (800 * RPM), 0.6, 0.12)
prop = ConstantPropeller("p", 10 * INCH, 4.5 * INCH, 2, 0.11, 0.0075, "t")
tmap = ThrottleMap(np.array([0, 0.1, 0.5, 1.0]), np.array([0, 0.08, 0.55, 1.0]))
cmds = np.array([1000.0] + list(np.arange(1100, 2001, 100.0)))
s = synthetic_sweep(truth, prop, 12.6, cmds, tmap, esc_switching_coeff=0.04,
                    battery_resistance_ohm=0.15)
d = "tests/measured/data/"
# RCbenchmark 1520 (no torque cell): BOM, CR line endings, thrust in gf, both speed columns
# (optical unused: 0), trailing comma and an App message column, µ as UTF-8
head = ("Time (s),ESC signal (µs),Servo 1 (µs),Servo 2 (µs),Servo 3 (µs),Thrust (gf),"
        "Voltage (V),Current (A),Motor Electrical Speed (RPM),Motor Optical Speed (RPM),"
        "Electrical Power (W),Overall Efficiency (gf/W),App message")
rows = [head]
for i in range(len(s)):
    t = s.thrust_n[i] / GRAM_FORCE
    p = s.voltage_v[i] * s.current_a[i]
    eff = t / p if p > 0 else 0.0
    rows.append(f"{1.5 * i:.3f},{s.command_us[i]:g},,,,{t:.4f},{s.voltage_v[i]:.5f},"
                f"{s.current_a[i]:.5f},{s.speed_rpm[i]:.1f},0,{p:.4f},{eff:.4f},")
open(d + "tyto1520_notorque_gf_bom_cr.csv", "wb").write(
    ("\ufeff" + "\r".join(rows) + "\r").encode("utf-8"))
# RCbenchmark 1580 (torque cell): CRLF, thrust in kgf, optical speed only
head = ("Time (s),ESC signal (µs),Servo 1 (µs),Servo 2 (µs),Servo 3 (µs),AccX (g),AccY (g),"
        "AccZ (g),Torque (N·m),Thrust (kgf),Voltage (V),Current (A),"
        "Motor Optical Speed (RPM),Electrical Power (W),Mechanical Power (W),"
        "Motor Efficiency (%),Propeller Mech. Efficiency (kgf/W),Overall Efficiency (kgf/W),"
        "Vibration (g)")
rows = [head]
for i in range(len(s)):
    t = s.thrust_n[i] / KILOGRAM_FORCE
    p = s.voltage_v[i] * s.current_a[i]
    pm = s.torque_nm[i] * s.speed_rad_s[i]
    rows.append(f"{1.5 * i:.3f},{s.command_us[i]:g},,,,0.01,0.02,1.00,{s.torque_nm[i]:.6f},"
                f"{t:.6f},{s.voltage_v[i]:.5f},{s.current_a[i]:.5f},{s.speed_rpm[i]:.1f},"
                f"{p:.4f},{pm:.4f},{100 * pm / p if p else 0:.3f},"
                f"{t / pm if pm else 0:.5f},{t / p if p else 0:.5f},0.05")
open(d + "tyto1580_torque_kgf_crlf.csv", "wb").write(("\r\n".join(rows) + "\r\n").encode())
# older export written as Windows-1252 (µ is the byte 0xB5), thrust in lbf, LF; the first
# running point has a negative idle thrust (load-cell tare drift)
head = ("Time (s),ESC signal (µs),Thrust (lbf),Voltage (V),Current (A),"
        "Motor Electrical Speed (RPM)")
rows = [head]
for i in range(len(s)):
    t = s.thrust_n[i] / POUND_FORCE
    if i == 1:
        t = -0.0021
    rows.append(f"{1.5 * i:.3f},{s.command_us[i]:g},{t:.6f},{s.voltage_v[i]:.5f},"
                f"{s.current_a[i]:.5f},{s.speed_rpm[i]:.1f}")
open(d + "rcbenchmark_cp1252_lbf.csv", "wb").write(("\n".join(rows) + "\n").encode("cp1252"))
