"""Onboard sensor chain: per-call cost of the estimators, the driver and the simulated
chip, and the roll/pitch accuracy of both estimators on synthetic truth.

Usage: python benchmarks/onboard_sensors.py [--json] [--quick]
"""

from __future__ import annotations

import argparse
import json
import time


def _per_call_us(fn, n):
    fn()  # warm (JIT compile / caches)
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions, one seed")
    args = parser.parse_args()

    from copterlab.onboard.estimators import AttitudeEKF, ComplementaryFilter
    from copterlab.onboard.hal import ImuSample
    from copterlab.onboard.mpu6050 import MPU6050
    from copterlab.onboard.sim.bus import SimI2CBus
    from copterlab.onboard.sim.clock import SimClock
    from copterlab.onboard.sim.mpu6050_device import SimMPU6050
    from copterlab.onboard.sim.synthetic import hover_truth, manoeuvre_truth, run_sensor_chain

    n = 5000 if args.quick else 20000
    out: dict[str, float | int | str] = {}
    sample = ImuSample(0.0, (0.3, -0.2, 9.7), (0.01, -0.02, 0.03), 25.0)
    for name, est in (("complementary", ComplementaryFilter()), ("ekf", AttitudeEKF())):
        est.update(sample, 0.002)
        out[f"{name}_update_us"] = _per_call_us(lambda e=est: e.update(sample, 0.002), n)

    dev = SimMPU6050(seed=0)  # a chip drawn within the datasheet tolerances
    bus = SimI2CBus()
    bus.attach(0x68, dev)
    drv = MPU6050(bus, clock=SimClock(), reset=False)
    drv.initialize()
    state = {"t": 0.0}

    def step():
        state["t"] += 0.001
        dev.set_truth((0.1, 0.2, 9.8), (0.01, 0.02, 0.03), None, state["t"])

    out["device_set_truth_us"] = _per_call_us(step, n)
    out["driver_read_us"] = _per_call_us(drv.read, n)

    from copterlab.flight.simulate import simulate
    from copterlab.flight.trajectory import smooth_square
    from copterlab.flight.vehicle import thesis_vehicle
    from copterlab.onboard.sim.synthetic import truth_from_flight

    square = truth_from_flight(simulate(thesis_vehicle(), smooth_square()))
    square.name = "square"
    seeds = (1,) if args.quick else (1, 2, 3)
    for truth in (hover_truth(), manoeuvre_truth(), square):
        for name, cls in (("complementary", ComplementaryFilter), ("ekf", AttitudeEKF)):
            rms, mx = [], []
            t0 = time.perf_counter()
            for seed in seeds:
                r = run_sensor_chain(truth, cls(), seed=seed)
                rms.append(r.tilt_rms_deg)
                mx.append(max(r.roll_max_deg, r.pitch_max_deg))
            wall = (time.perf_counter() - t0) / len(seeds)
            key = f"{truth.name}_{name}"
            out[f"{key}_tilt_rms_deg_worst"] = max(rms)
            out[f"{key}_tilt_max_deg_worst"] = max(mx)
            out[f"{key}_chain_wall_s"] = wall
            out[f"{key}_sim_seconds"] = float(truth.time_s[-1])
    out["seeds"] = len(seeds)

    if args.json:
        print(json.dumps(out))
        return
    print("per call (best of 3):")
    for k in ("complementary_update_us", "ekf_update_us", "device_set_truth_us",
              "driver_read_us"):
        print(f"  {k:28s} {out[k]:8.2f} µs")
    print(f"roll/pitch error through the full chain (worst of {len(seeds)} chips):")
    for truth in ("hover", "manoeuvre", "square"):
        for name in ("complementary", "ekf"):
            key = f"{truth}_{name}"
            print(f"  {key:24s} RMS {out[key + '_tilt_rms_deg_worst']:.3f}°  "
                  f"max {out[key + '_tilt_max_deg_worst']:.3f}°  "
                  f"({out[key + '_sim_seconds']:.0f} s simulated in "
                  f"{out[key + '_chain_wall_s']:.2f} s)")


if __name__ == "__main__":
    main()
