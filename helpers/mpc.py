"""Chapter 6.1.1, *Model and Constraint*: the linear constraint forms of MPC, eqs. (6.1)-(6.3).

Only the constraint bookkeeping of chapter 6 lives here; the finite-horizon LQR of 6.1.3
((6.4)-(6.7)) is in :mod:`helpers.lqr`. Every constraint is written as ``G z <= h``; a point
satisfies it when every row does (:func:`satisfies`).
"""

from __future__ import annotations

import numpy as np

from .validation import as_matrix, as_vector


def input_bounds(u_min, u_max) -> tuple[np.ndarray, np.ndarray]:
    """Input limits ``u_min <= u(k) <= u_max`` as ``[-I; I] u(k) <= [-u_min; u_max]``, eq. (6.1).

    Returns
    -------
    G : ndarray, shape (2m, m)
    h : ndarray, shape (2m,)
    """
    u_min = as_vector("u_min", u_min)
    u_max = as_vector("u_max", u_max, size=u_min.size)
    if np.any(u_min > u_max):
        raise ValueError("u_max: must be >= u_min in every entry")
    eye = np.eye(u_min.size)
    return np.vstack([-eye, eye]), np.concatenate([-u_min, u_max])


def augmented_constraints(F, f, u_min, u_max, du_min=None, du_max=None):
    """All constraints of 6.1.1 in the form (6.3), ``F~ x~(k) + E u(k) <= e``, ``x~ = [x(k); u(k-1)]``.

    Stacks, in this order: the input limits (6.1), the state constraints ``F x(k) <= f`` (6.2)
    and, when given, the rate limits ``du_min <= u(k) - u(k-1) <= du_max`` written as the
    seed does, ``[0 -I; 0 I] x~ + [I; -I] u <= [du_max; -du_min]``.

    Parameters
    ----------
    F : array_like, shape (r, n)
    f : array_like, shape (r,)
    u_min, u_max : array_like, shape (m,)
    du_min, du_max : array_like, shape (m,), optional
        Both or neither.

    Returns
    -------
    Ft : ndarray, shape (q, n + m)
    E : ndarray, shape (q, m)
    e : ndarray, shape (q,)
    """
    F = as_matrix("F", F)
    f = as_vector("f", f, size=F.shape[0])
    G_u, h_u = input_bounds(u_min, u_max)
    n, m = F.shape[1], G_u.shape[1]
    blocks_x = [np.zeros((2 * m, n + m)), np.hstack([F, np.zeros((F.shape[0], m))])]
    blocks_u = [G_u, np.zeros((F.shape[0], m))]
    rhs = [h_u, f]
    if (du_min is None) != (du_max is None):
        raise ValueError("du_min, du_max: give both rate limits or neither")
    if du_min is not None:
        du_min = as_vector("du_min", du_min, size=m)
        du_max = as_vector("du_max", du_max, size=m)
        if np.any(du_min > du_max):
            raise ValueError("du_max: must be >= du_min in every entry")
        eye = np.eye(m)
        blocks_x.append(np.block([[np.zeros((m, n)), -eye], [np.zeros((m, n)), eye]]))
        blocks_u.append(np.vstack([eye, -eye]))
        rhs.append(np.concatenate([du_max, -du_min]))
    return np.vstack(blocks_x), np.vstack(blocks_u), np.concatenate(rhs)


def satisfies(G, z, h, *, atol: float = 0.0) -> bool:
    """True when ``G z <= h + atol`` holds in every row."""
    G = as_matrix("G", G)
    z = as_vector("z", z, size=G.shape[1])
    h = as_vector("h", h, size=G.shape[0])
    return bool(np.all(G @ z <= h + atol))
