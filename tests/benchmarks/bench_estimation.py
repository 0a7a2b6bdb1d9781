"""Benchmark for chapter 10 (helpers/kalman.py, helpers/unscented.py), side by side with filterpy.

    .venv/bin/python tests/benchmarks/bench_estimation.py

Prints, in one run, the time per filter step of this project's KF and UKF next to
filterpy's on the same model and data (ratio = ours / filterpy, < 1 means faster), and
the time of each widget callback including rendering the figure to PNG (target <= 150 ms).
filterpy is a test-only oracle: it is imported here, never in helpers/.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from helpers import kalman as km  # noqa: E402
from timing import best_of  # noqa: E402
from helpers import matrix_algebra as ma  # noqa: E402
from helpers import unscented as ut  # noqa: E402


def bench_kf(n_steps=2000, planar=False):
    """Constant-velocity target: on a line (n=2, m=1) or in the plane (n=4, m=2)."""
    from filterpy.kalman import KalmanFilter

    rng = np.random.default_rng(0)
    m = km.constant_velocity_model(1.0, 0.01, 1.0)
    if planar:
        m = {k: np.kron(np.eye(2), v) for k, v in m.items()}
    GQG = m["G"] @ m["Q"] @ m["G"].T
    n = m["A"].shape[0]
    xs, ys = km.simulate(m["A"], m["C"], m["Q"], m["R"], np.ones(n), n_steps, rng, G=m["G"])
    x0, P0 = np.zeros(n), 10 * np.eye(n)

    def ours():
        km.kalman_filter(ys, x0, P0, m["A"], m["C"], GQG, m["R"])

    def theirs():
        f = KalmanFilter(dim_x=n, dim_z=ys.shape[1])
        f.x, f.P, f.F, f.H, f.Q, f.R = x0.copy(), P0.copy(), m["A"], m["C"], GQG, m["R"]
        f.update(ys[0])
        for y in ys[1:]:
            f.predict()
            f.update(y)

    return best_of(ours, repeat=5) / n_steps, best_of(theirs, repeat=5) / n_steps


def bench_ukf(n_steps=300):
    from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

    dt = 0.1
    fx = lambda X: np.vstack([X[0] + dt * X[1], X[1] - dt * np.sin(X[0]) + dt * 0.1 * X[2], 0.95 * X[2]])  # noqa: E731
    hx = lambda X: np.vstack([np.hypot(X[0], 1.0 + X[2]), np.arctan2(X[0], 2.0)])  # noqa: E731
    fx_rows = lambda x, dt: fx(x[:, None])[:, 0]  # noqa: E731
    hx_rows = lambda x: hx(x[:, None])[:, 0]  # noqa: E731
    Q, R = 0.01 * np.eye(3), 0.05 * np.eye(2)
    x0, P0 = np.array([0.3, 0.0, 0.1]), 0.2 * np.eye(3)
    rng = np.random.default_rng(1)
    ys = rng.standard_normal((n_steps, 2)) * 0.2 + np.array([1.0, 0.0])

    def ours():
        x, P = x0, P0
        for y in ys:
            s = ut.ukf_step_additive(x, P, y, fx, hx, Q, R, 0.3, 2.0, 0.0)
            x, P = s.x, s.P
        return x

    def theirs():
        f = UnscentedKalmanFilter(dim_x=3, dim_z=2, dt=dt, hx=hx_rows, fx=fx_rows,
                                  points=MerweScaledSigmaPoints(3, 0.3, 2.0, 0.0))
        f.x, f.P, f.Q, f.R = x0.copy(), P0.copy(), Q, R
        for y in ys:
            f.predict()
            f.update(y)
        return f.x

    assert np.allclose(ours(), theirs(), atol=1e-8)
    return best_of(ours, repeat=5) / n_steps, best_of(theirs, repeat=5) / n_steps


def bench_view(view, **params):
    def run():
        r = view(**params)
        buf = io.BytesIO()
        r.figure.savefig(buf, format="png")      # what the inline backend does
    run()                                          # warm-up (font cache, imports)
    return best_of(run, repeat=5)


def main():
    rows = []
    ours, theirs = bench_kf()
    rows.append(("KF step, CV line (n=2, m=1)", ours, theirs))
    ours, theirs = bench_kf(planar=True)
    rows.append(("KF step, CV plane (n=4, m=2)", ours, theirs))
    ours, theirs = bench_ukf()
    rows.append(("UKF step, 3-state additive model", ours, theirs))
    print(f"{'benchmark':36} {'ours':>11} {'filterpy':>11} {'ratio':>7}")
    for name, a, b in rows:
        print(f"{name:36} {a * 1e6:8.1f} us {b * 1e6:8.1f} us {a / b:7.2f}")
    print()
    # The Appendix A identity widget (one axes) is measured in the same run as a yardstick of
    # how fast this machine renders matplotlib at that moment.
    ref = bench_view(ma.identity_view, n=4, seed=0)
    print(f"{'widget callback incl. PNG render':36} {'time':>11} {'target':>9} {'vs. App. A widget':>18}")
    print(f"{'identity_view (Appendix A, yardstick)':36} {ref * 1e3:8.1f} ms {150:6d} ms {1.0:18.2f}")
    for name, view, params in (("qr_view (defaults)", km.qr_view, {}),
                               ("ut_view (defaults)", ut.ut_view, {}),
                               ("ut_view (alpha=1e-3)", ut.ut_view, {"alpha": 1e-3}),
                               ("ut_view (refused, kappa=-2.5)", ut.ut_view, {"kappa": -2.5})):
        t = bench_view(view, **params)
        print(f"{name:36} {t * 1e3:8.1f} ms {150:6d} ms {t / ref:18.2f}  {'ok' if t <= 0.150 else 'over target'}")


if __name__ == "__main__":
    main()
