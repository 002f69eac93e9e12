"""Start-up benchmark: ``segrocket paper --no-figures`` against bare imports.

Each command runs in a fresh process, ``--repeat`` times; the table gives the median wall
clock and the ratio to the baseline measured in the same run, the bare
``python -c "import numpy, scipy.linalg, sympy"`` (the three libraries the paper
reproduction needs). The model cache is warmed first (one untimed run) and kept in a
temporary folder, so the timings are those of a user's second and later runs.

    python bench/startup.py [--repeat 7]
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

COMMANDS = {
    "baseline: import numpy, scipy.linalg, sympy": [sys.executable, "-c",
                                                    "import numpy, scipy.linalg, sympy"],
    "import segrocket": [sys.executable, "-c", "import segrocket"],
    "segrocket derive -N 3 -q (cache hit)": [sys.executable, "-m", "segrocket", "derive", "-N",
                                              "3", "-q"],
    "segrocket paper --no-figures -q": [sys.executable, "-m", "segrocket", "paper",
                                        "--no-figures", "-q"],
}


def wall(cmd, env):
    start = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "SEGROCKET_CACHE_DIR": cache}
        for cmd in COMMANDS.values():  # warm the cache and the page cache
            wall(cmd, env)
        times = {name: [] for name in COMMANDS}
        for _ in range(args.repeat):  # interleaved, so that machine noise hits all alike
            for name, cmd in COMMANDS.items():
                times[name].append(wall(cmd, env))
    base = statistics.median(next(iter(times.values())))
    print(f"| command | median [s] (of {args.repeat}) | ratio to baseline |")
    print("|:---|---:|---:|")
    for name, values in times.items():
        median = statistics.median(values)
        print(f"| {name} | {median:.2f} | {median / base:.2f} |")


if __name__ == "__main__":
    main()
