"""Benchmark of the nonlinear rocket.

* the numeric model ``derive_nonlinear(N).numeric()`` in a fresh process, the import of
  segrocket included (the time a script waits for it), run twice in a row (N = 3, 10, 20,
  40): nothing is derived and nothing is cached, so both runs cost the same; and whether
  SymPy was imported;
* the SymPy expressions (Kane's method, on first access to ``mass_matrix``) in a fresh
  process (N = 3, 5, 10);
* a 30 s closed-loop manoeuvre (WBC designed on the linear model, 0.01 rad step of the
  pair (delta, alpha1), the nonlinear plant, DOP853 rtol 1e-9), N = 3 (Table 1) and 10 (the
  30 m vehicle of Table 1 split into 10 segments, ``beam_parameters``), against the
  same loop around the *linear* plant through the same integrator, measured in the same
  run (the ratio is the price of the nonlinear plant), and the exact linear response
  (``simulate`` without plant) for scale.

    python bench/nonlinear.py [--repeat 3]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

LOAD = r"""
import time
t = time.perf_counter()
import sys, segrocket
segrocket.derive_nonlinear(int(sys.argv[1])).numeric()
seconds = time.perf_counter() - t
import json
print(json.dumps({"seconds": seconds, "sympy": "sympy" in sys.modules}))
"""

DERIVE = r"""
import json, sys, time
from segrocket import derive_nonlinear
rocket = derive_nonlinear(int(sys.argv[1]))
t = time.perf_counter()
rocket.mass_matrix
print(json.dumps({"seconds": time.perf_counter() - t}))
"""


def child(code, n, env):
    out = subprocess.run([sys.executable, "-c", code, str(n)], capture_output=True, text=True,
                         check=True, env=env)
    return json.loads(out.stdout)


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    env = {**os.environ, "SEGROCKET_CACHE_DIR": tempfile.mkdtemp(prefix="segrocket-bench-")}
    print("| N | import + derive_nonlinear(N).numeric(), 1st process [s] | 2nd process [s] "
          "| SymPy imported | cache files |")
    print("|---:|---:|---:|:---:|---:|")
    for n in (3, 10, 20, 40):
        first, second = child(LOAD, n, env), child(LOAD, n, env)
        files = len(os.listdir(env["SEGROCKET_CACHE_DIR"]))
        sympy = "yes" if first["sympy"] or second["sympy"] else "no"
        print(f"| {n} | {first['seconds']:.2f} | {second['seconds']:.2f} | {sympy} | {files} |",
              flush=True)
    print("\n| N | SymPy expressions (Kane), first access, fresh process [s] |")
    print("|---:|---:|")
    for n in (3, 5, 10):
        print(f"| {n} | {child(DERIVE, n, env)['seconds']:.2f} |", flush=True)

    from segrocket import beam_parameters, derive, derive_nonlinear, rocket_chain, simulate, wbc
    from segrocket.wavecontrol._nonlinear_loop import nonlinear_step_response
    print("\n| N | nonlinear plant, 30 s [s] | linear plant, same integrator [s] | ratio "
          "| exact linear simulate [s] |")
    print("|---:|---:|---:|---:|---:|")
    for n in (3, 10):
        # N = 3: Table 1; N = 10: the same 30 m vehicle split into 10 segments (Table 1's
        # values per segment would make a 100 m rocket with no feasible (delta, alpha1))
        params = None if n == 3 else beam_parameters(n, length=30.0, mass=1.5e5, EI=6e8,
                                                     thrust=2.3e6)
        model = derive(n).numeric(params)
        plant = derive_nonlinear(n).numeric(params)
        chain = rocket_chain(model, "delta", "alpha1")
        controller = wbc(chain)

        def run(p, model=model, chain=chain, controller=controller):
            return nonlinear_step_response(model, chain, controller, p, r=0.01, saturation=None,
                                           rate_limit=None, actuator_lag=0.0, t_end=30.0)
        nonlinear = best(lambda run=run, plant=plant: run(plant), args.repeat)
        linear = best(lambda run=run: run(None), args.repeat)
        exact = best(lambda model=model: simulate(model, "delta", "alpha1", t_end=30.0),
                     args.repeat)
        print(f"| {n} | {nonlinear:.2f} | {linear:.2f} | {nonlinear / linear:.1f}x "
              f"| {exact:.3f} |", flush=True)


if __name__ == "__main__":
    main()
