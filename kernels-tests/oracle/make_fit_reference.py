"""Reference data for the fitting's optimisers (kernels-tests/fit.rs).

- nelder_mead.csv: scipy's Nelder–Mead minima of three known problems from
  the same initial simplices the test gives argmin's.
- adam.csv: the iterates of Adam (Kingma & Ba 2015, Algorithm 1, written
  here in numpy) on the Rosenbrock function.
- choice_data.csv / choice_fit.csv: answers simulated from the response model
  P(r) = (1 - eps) softmax(-beta D)_r + eps / n, and scipy's L-BFGS-B maximum
  of its likelihood over (ln beta, logit eps), the best of several starts.

Run: pip install numpy scipy; python3 kernels-tests/oracle/make_fit_reference.py
"""

import csv
import os

import numpy as np
from scipy.optimize import minimize

OUT = os.path.join(os.path.dirname(__file__), "..", "data", "fit")


def rosenbrock(x):
    return (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2


def rosenbrock_grad(x):
    return np.array(
        [-2 * (1 - x[0]) - 400 * x[0] * (x[1] - x[0] ** 2), 200 * (x[1] - x[0] ** 2)]
    )


def quadratic(x):
    c = np.array([0.5, -1.0, 2.0])
    w = np.array([1.0, 3.0, 0.5])
    return float(np.sum(w * (x - c) ** 2) + 0.5 * x[0] * x[1])


def beale(x):
    a, b = x
    return (
        (1.5 - a + a * b) ** 2
        + (2.25 - a + a * b**2) ** 2
        + (2.625 - a + a * b**3) ** 2
    )


PROBLEMS = {
    "rosenbrock": (rosenbrock, [[-1.2, 1.0], [-1.0, 1.0], [-1.2, 1.2]]),
    "quadratic": (
        quadratic,
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    ),
    "beale": (beale, [[1.0, 1.0], [1.5, 1.0], [1.0, 1.5]]),
}


def nelder_mead():
    with open(os.path.join(OUT, "nelder_mead.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["problem", "x0", "x1", "x2", "f"])
        for name, (fun, simplex) in PROBLEMS.items():
            r = minimize(
                fun,
                np.array(simplex[0]),
                method="Nelder-Mead",
                options={
                    "initial_simplex": np.array(simplex),
                    "xatol": 1e-10,
                    "fatol": 1e-14,
                    "maxiter": 20000,
                    "maxfev": 40000,
                },
            )
            x = list(r.x) + [""] * (3 - len(r.x))
            w.writerow([name] + [repr(float(v)) if v != "" else "" for v in x] + [repr(float(r.fun))])


def adam():
    x = np.array([-1.2, 1.0])
    m = np.zeros(2)
    v = np.zeros(2)
    lr, b1, b2, eps = 0.01, 0.9, 0.999, 1e-8
    with open(os.path.join(OUT, "adam.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["step", "x0", "x1"])
        for t in range(1, 2001):
            g = rosenbrock_grad(x)
            m = b1 * m + (1 - b1) * g
            v = b2 * v + (1 - b2) * g * g
            mhat = m / (1 - b1**t)
            vhat = v / (1 - b2**t)
            x = x - lr * mhat / (np.sqrt(vhat) + eps)
            if t in (1, 2, 10, 100, 500, 2000):
                w.writerow([t, repr(float(x[0])), repr(float(x[1]))])


def choice():
    rng = np.random.default_rng(7)
    n, options, beta, lapse = 400, 6, 6.0, 0.1
    costs = rng.uniform(0.0, 1.0, size=(n, options))
    choices = []
    for d in costs:
        p = np.exp(-beta * (d - d.min()))
        p /= p.sum()
        p = (1 - lapse) * p + lapse / options
        choices.append(int(rng.choice(options, p=p)))
    with open(os.path.join(OUT, "choice_data.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([f"c{i}" for i in range(options)] + ["choice"])
        for d, c in zip(costs, choices):
            w.writerow([repr(float(x)) for x in d] + [c])

    def nll(u):
        b, e = np.exp(u[0]), 1 / (1 + np.exp(-u[1]))
        total = 0.0
        for d, c in zip(costs, choices):
            p = np.exp(-b * (d - d.min()))
            p /= p.sum()
            total -= np.log((1 - e) * p[c] + e / options)
        return total / n

    best = None
    for start in ([0.0, -3.0], [1.0, 0.0], [2.5, -1.0], [3.0, -4.0]):
        r = minimize(nll, np.array(start), method="L-BFGS-B", options={"ftol": 1e-15, "gtol": 1e-12})
        if best is None or r.fun < best.fun:
            best = r
    with open(os.path.join(OUT, "choice_fit.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["beta", "lapse", "log_likelihood"])
        u = best.x
        w.writerow(
            [repr(float(np.exp(u[0]))), repr(float(1 / (1 + np.exp(-u[1])))), repr(float(-best.fun * n))]
        )


if __name__ == "__main__":
    nelder_mead()
    adam()
    choice()
