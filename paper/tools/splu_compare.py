#!/usr/bin/env python3
"""Side-by-side sparse LU timing: SciPy's SuperLU (scipy.sparse.linalg.splu) versus faer (the
`lu_mtx` example) on the same Matrix Market file, e.g. the `jacobian.mtx` written by `ldpm jacobian`.

Usage: python3 paper/tools/splu_compare.py DIR/jacobian.mtx [REPEATS]

SciPy is installed into paper/tools/.venv on first use (pip, from PyPI) if it is not importable.
SuperLU is run with its defaults (COLAMD column ordering, partial pivoting threshold 1.0), the same
ordering family faer uses. Both runs are single-threaded; the minimum over REPEATS runs is reported.
"""
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
VENV = os.path.join(HERE, ".venv")


def ensure_scipy():
    try:
        import scipy  # noqa: F401
        return sys.executable
    except ImportError:
        py = os.path.join(VENV, "bin", "python")
        if not os.path.exists(py):
            subprocess.check_call([sys.executable, "-m", "venv", VENV])
        subprocess.check_call([py, "-m", "pip", "install", "-q", "scipy", "numpy"])
        return py


def scipy_times(path, reps):
    import numpy as np
    import scipy
    import scipy.io
    import scipy.sparse.linalg as sla

    a = scipy.io.mmread(path).tocsc()
    n = a.shape[0]
    b = 1.0 + (np.arange(n) % 7)
    num = []
    sol = []
    for _ in range(reps):
        t = time.perf_counter()
        lu = sla.splu(a, permc_spec="COLAMD")
        num.append(time.perf_counter() - t)
        t = time.perf_counter()
        x = lu.solve(b)
        sol.append(time.perf_counter() - t)
    rr = np.linalg.norm(a @ x - b) / np.linalg.norm(b)
    return {
        "solver": f"scipy {scipy.__version__} splu (SuperLU, COLAMD)",
        "n": n,
        "nnz": int(a.nnz),
        "numeric_seconds": min(num),
        "solve_seconds": min(sol),
        "relative_residual": float(rr),
        "fill_nnz_l_plus_u": int(lu.L.nnz + lu.U.nnz),
    }


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    path = sys.argv[1]
    reps = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    if "--scipy-only" in sys.argv:
        print(json.dumps(scipy_times(path, reps)))
        return
    py = ensure_scipy()
    s = subprocess.run([py, os.path.abspath(__file__), path, str(reps), "--scipy-only"],
                       check=True, capture_output=True, text=True, env=env)
    sp = json.loads(s.stdout)
    root = os.path.dirname(os.path.dirname(HERE))
    f = subprocess.run(["cargo", "run", "--release", "-q", "--example", "lu_mtx", "--", path, str(reps)],
                       check=True, capture_output=True, text=True, cwd=root, env=env)
    fa = json.loads(f.stdout.strip().splitlines()[-1])
    print(json.dumps({"scipy": sp, "faer": fa,
                      "faer_numeric_over_scipy": fa["numeric_seconds"] / sp["numeric_seconds"]}, indent=2))


if __name__ == "__main__":
    main()
