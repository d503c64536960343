"""Flight-simulation throughput: one vehicle with time series, and a batch of vehicles.

    python benchmarks/simulate.py [--vehicles N] [--threads T] [--repeats R] [--json]

Figures (single thread unless --threads): ``single_steps_per_second`` — plant steps per
second of wall time for the default controller on the full model along the smooth square
(20 s at 1 kHz, controller 500/100 Hz, time series kept), best of 5 warm runs;
``batched_vehicle_steps_per_second`` — vehicle-steps per second for N perturbed vehicles
(Monte-Carlo ranges of the spec: full nonlinear 6-DOF, RK4 at 1 kHz, default controller at
500/100 Hz, trajectory evaluated, statistics per vehicle, no time series), best of R warm
runs (``batched_vehicle_steps_per_second_all`` lists every run). JIT compilation is
excluded (warm-up). ``load_average_1min`` is the machine's load when the run ended (the
machine is shared: compare figures at similar load).
"""

import argparse
import json
import os
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", type=int, default=10_000)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=3, help="batched runs (best is reported)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args()

    import numba

    from copterlab.flight.batch import monte_carlo
    from copterlab.flight.simulate import simulate
    from copterlab.flight.trajectory import smooth_square
    from copterlab.flight.vehicle import thesis_vehicle

    numba.set_num_threads(max(1, min(args.threads, numba.config.NUMBA_NUM_THREADS)))
    v, traj = thesis_vehicle(), smooth_square()
    simulate(v, traj)  # compile / load the cache
    best = float("inf")
    steps = 0
    for _ in range(5):
        t = time.perf_counter()
        r = simulate(v, traj)
        best = min(best, time.perf_counter() - t)
        steps = r.steps
    single = steps / best

    monte_carlo(2, seed=0, trajectory=traj)  # compile
    rates = []
    wall = float("inf")
    mc = None
    for _ in range(max(1, args.repeats)):
        t = time.perf_counter()
        mc = monte_carlo(args.vehicles, seed=0, trajectory=traj)
        w = time.perf_counter() - t
        rates.append(float(mc.batch.steps.sum()) / w)
        wall = min(wall, w)
    batched = max(rates)
    out = {"single_steps_per_second": single, "batched_vehicle_steps_per_second": batched,
           "vehicles": args.vehicles, "threads": numba.get_num_threads(),
           "single_flight_wall_s": best, "batch_wall_s": wall,
           "batched_vehicle_steps_per_second_all": rates,
           "batch_failure_rate": mc.failure_rate,
           "load_average_1min": os.getloadavg()[0], "cpu_count": os.cpu_count()}
    if args.json:
        print(json.dumps(out))
    else:
        print(f"single vehicle: {single:,.0f} plant steps/s ({best * 1e3:.1f} ms per 20 s "
              f"flight with time series)")
        print(f"batched: {batched:,.0f} vehicle-steps/s over {args.vehicles} vehicles "
              f"(best of {len(rates)}: {wall:.1f} s; all "
              f"{', '.join(f'{r / 1e6:.1f} M' for r in rates)}; "
              f"{numba.get_num_threads()} thread(s)), failure rate "
              f"{100 * mc.failure_rate:.2f} %; load {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
