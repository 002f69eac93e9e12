"""Benchmark of the nonlinear multibody model (:class:`segrocket.NonlinearMultibody`).

* per-call ``rhs(t, x, u)`` of ``segmented_rocket(N, params).nonlinear()`` (a tapered
  30 m rocket, per-segment masses, inertias and joint stiffnesses) at N = 3, 10, 20, 40,
  against a plain NumPy right-hand side of the same rocket written here independently
  (Lagrange's equations in absolute angles, ``derivation/MODEL.md``, "Nonlinear model":
  ``M_alpha = diag(I) + G o cos(alpha_j - alpha_k)``, velocity terms ``G_jk sin(alpha_j -
  alpha_k) w_k^2``, turned to the relative coordinates), and against the engine of a
  baseline revision (``--baseline``, imported next to this tree with ``_baseline``), all
  in the same run, interleaved; with the largest differences of the accelerations over
  random large-angle states (relative to their largest entry; the mass matrix's condition
  number bounds what any two correct solvers can agree to: ``cond(M) eps`` is printed);
* the build of the plant (``Multibody.nonlinear()``) at N = 10 and 40;
* a 10 s closed-loop manoeuvre at N = 10 (the tapered rocket) and N = 20 (the 30 m
  vehicle of Table 1 as a uniform rocket, ``beam_parameters(20, length=30, mass=1.5e5,
  EI=6e8, thrust=2.3e6)``: the model of ``derive_nonlinear(20)`` at those parameters): WBC
  designed on the linear model, 1 mrad step of (delta, alpha1), ``simulate(...,
  plant=nonlinear, t_end=10)`` (DOP853, rtol 1e-9), wall and CPU time against the loop of
  a baseline revision (``--loop-baseline``, interleaved), the number of plant
  evaluations, and the same loop around the linear plant through the same integrator (a
  saturation that never acts) for scale.

    python bench/nonlinear_rhs.py [--baseline b04ef20] [--loop-baseline 245a331] [--repeat 5]
"""

import argparse
import sys
import time
import timeit
from pathlib import Path

import numpy as np

import segrocket

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _baseline import import_revision, short_revision


def tapered(n):
    """A 30 m, 150 t rocket in N segments: mass 1.3 .. 0.7 of the mean from the bottom up,
    rods (I = m h^2 / 12), joints 1.2 .. 0.8 of EI / h with EI = 6e8 N m^2, T = 2.3 MN."""
    s = np.linspace(0.0, 1.0, n)
    m = 1.5e5 / n * (1.3 - 0.6 * s)
    h = np.full(n, 30.0 / n)
    k = 6e8 / (30.0 / n) * (1.2 - 0.4 * np.linspace(0.0, 1.0, max(n - 1, 1)))[:n - 1]
    return {"m": tuple(m), "I": tuple(m * h ** 2 / 12), "h": tuple(h), "k": tuple(k),
            "T": 2.3e6}


class PlainRocket:
    """The segmented rocket's nonlinear equations in plain NumPy (independent of segrocket).

    Absolute angles ``alpha = cumsum(q)``; the mass centre of segment i is at ``sum_(j<i)
    h_j x_j + h_i/2 x_i`` from the base, ``x_j = (cos alpha_j, sin alpha_j)``; from the
    system mass centre the lever rows are ``L = Lambda - m^T Lambda / M_t``, so ``T = 1/2
    w^T (diag(I) + G o cos(alpha_j - alpha_k)) w`` with ``G = L^T diag(m) L``. The thrust
    ``T (cos(alpha_1 - delta), sin(alpha_1 - delta))`` acts at the base, the thruster
    ``f_i`` at the top of segment i along ``-x_i^perp``; virtual work gives their
    generalised forces on the absolute angles."""

    def __init__(self, params):
        m, inertia, h = (np.asarray(params[x], dtype=float) for x in ("m", "I", "h"))
        n = m.size
        lam = np.tril(np.ones((n, n)), -1) * h + np.diag(h / 2)
        centre = m @ lam / m.sum()
        lever = lam - centre
        self.n, self.G, self.inertia = n, lever.T @ (m[:, None] * lever), inertia
        self.k, self.T = np.asarray(params["k"], dtype=float), float(params["T"])
        self.thrust_lever = -centre
        self.thruster_levers = np.tril(np.ones((n, n))) * h - centre
        self.diagonal = np.diag_indices(n)

    def rhs(self, t, x, u):
        n = self.n
        q, qd = x[:n], x[n:]
        a, w = np.cumsum(q), np.cumsum(qd)
        d = a[:, None] - a[None, :]
        cos, sin = np.cos(d), np.sin(d)
        Ma = self.G * cos
        Ma[self.diagonal] += self.inertia
        Qa = -(self.G * sin) @ (w * w)
        Qa += self.T * self.thrust_lever * np.sin(a[0] - u[0] - a)
        Qa -= ((u[1:, None] * self.thruster_levers) * cos).sum(axis=0)
        # alpha = C q with C the lower triangle of ones: C^T X C by sums from the end
        M = np.cumsum(np.cumsum(Ma[::-1], axis=0)[::-1][:, ::-1], axis=1)[:, ::-1]
        Q = np.cumsum(Qa[::-1])[::-1]
        Q[1:] -= self.k * q[1:]
        return np.concatenate([qd, np.linalg.solve(M, Q)])


def per_call(fn, repeat, number):
    return min(timeit.repeat(fn, repeat=repeat, number=number)) / number


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="b04ef20",
                        help="git revision whose engine is timed and compared (default the "
                             "engine before the frame-space rewrite)")
    parser.add_argument("--loop-baseline", default="245a331",
                        help="git revision whose closed loop the manoeuvres are timed against "
                             "(default the loop before its one-BLAS-thread integration)")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    old = import_revision(args.baseline)
    rng = np.random.default_rng(2024)
    print(f"baseline engine: {short_revision(args.baseline)}\n")
    print("| N | plain NumPy [us] | engine [us] | engine / plain | baseline engine [us] "
          "| baseline / engine | max diff vs plain | vs baseline | cond(M) eps |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for n in (3, 10, 20, 40):
        params = tapered(n)
        plant = segrocket.segmented_rocket(n, params).nonlinear()
        ref = old.segmented_rocket(n, params).nonlinear()
        plain = PlainRocket(params)
        states = [(np.concatenate([rng.normal(0, 0.5, n), rng.normal(0, 1.0, n)]),
                   np.concatenate([[rng.normal(0, 0.1)], rng.normal(0, 1e5, n)]))
                  for _ in range(20)]
        vs_plain = vs_ref = cond = 0.0
        for x, u in states:
            a, b, c = plant.rhs(0.0, x, u)[n:], plain.rhs(0.0, x, u)[n:], ref.rhs(0.0, x, u)[n:]
            scale = np.abs(b).max()
            vs_plain = max(vs_plain, np.abs(a - b).max() / scale)
            vs_ref = max(vs_ref, np.abs(a - c).max() / scale)
            cond = max(cond, np.linalg.cond(plant.mass_matrix(x[:n])) * np.finfo(float).eps)
        x, u = states[0]
        number = 2000 if n <= 20 else 1000
        t_plain = per_call(lambda x=x, u=u, p=plain: p.rhs(0.0, x, u), args.repeat, number)
        t_new = per_call(lambda x=x, u=u, p=plant: p.rhs(0.0, x, u), args.repeat, number)
        t_old = per_call(lambda x=x, u=u, p=ref: p.rhs(0.0, x, u), args.repeat, number // 10)
        print(f"| {n} | {t_plain * 1e6:.1f} | {t_new * 1e6:.1f} | {t_new / t_plain:.2f}x "
              f"| {t_old * 1e6:.0f} | {t_old / t_new:.0f}x | {vs_plain:.1e} | {vs_ref:.1e} "
              f"| {cond:.1e} |", flush=True)

    print("\n| N | build of segmented_rocket(N, params).nonlinear() [ms] |")
    print("|---:|---:|")
    for n in (10, 40):
        params = tapered(n)
        seconds = best(lambda n=n, p=params: segrocket.segmented_rocket(n, p).nonlinear(),
                       args.repeat)
        print(f"| {n} | {seconds * 1e3:.1f} |", flush=True)

    loop_old = import_revision(args.loop_baseline, alias="segrocket_loop_baseline")
    print(f"\nmanoeuvres against the loop of {short_revision(args.loop_baseline)}")
    print("\n| N | rocket | 10 s manoeuvre, nonlinear plant [s] | CPU [s] | baseline [s] "
          "| baseline CPU [s] | plant evaluations | per evaluation [us] "
          "| linear plant, same integrator [s] |")
    print("|---:|:---|---:|---:|---:|---:|---:|---:|---:|")
    for n, label, params in ((10, "tapered", tapered(10)),
                             (20, "uniform 30 m", segrocket.beam_parameters(
                                 20, length=30.0, mass=1.5e5, EI=6e8, thrust=2.3e6))):
        manoeuvre(n, label, params, loop_old, args.repeat)


def manoeuvre(n, label, params, old, repeat):
    """One row of the manoeuvre table: ``simulate(..., plant=nonlinear, t_end=10)`` of this
    tree and of the baseline, interleaved (best wall and CPU time of ``repeat``)."""
    description = segrocket.segmented_rocket(n, params)
    model, plant = description.numeric(), description.nonlinear()
    reference = old.segmented_rocket(n, params)
    old_model, old_plant = reference.numeric(), reference.nonlinear()
    calls = [0]
    counted = description.nonlinear()
    inner = counted._rates              # what the loop calls: q''(x, u) without checks

    def counting(x, u):
        calls[0] += 1
        return inner(x, u)
    counted._rates = counting
    segrocket.simulate(model, "delta", "alpha1", r=1e-3, plant=counted, t_end=10.0)
    runs = {"new": lambda: segrocket.simulate(model, "delta", "alpha1", r=1e-3, plant=plant,
                                              t_end=10.0),
            "old": lambda: old.simulate(old_model, "delta", "alpha1", r=1e-3, plant=old_plant,
                                        t_end=10.0)}
    wall = dict.fromkeys(runs, np.inf)
    cpu = dict.fromkeys(runs, np.inf)
    for _ in range(repeat):
        for key, run in runs.items():
            start, clock = time.perf_counter(), time.process_time()
            run()
            wall[key] = min(wall[key], time.perf_counter() - start)
            cpu[key] = min(cpu[key], time.process_time() - clock)
    linear = best(lambda: segrocket.simulate(model, "delta", "alpha1", r=1e-3,
                                             saturation={"delta": 1.0}, t_end=10.0), repeat)
    print(f"| {n} | {label} | {wall['new']:.2f} | {cpu['new']:.2f} | {wall['old']:.2f} "
          f"| {cpu['old']:.2f} | {calls[0]} | {cpu['new'] / calls[0] * 1e6:.0f} "
          f"| {linear:.2f} |", flush=True)


if __name__ == "__main__":
    main()
