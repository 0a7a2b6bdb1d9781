"""Chapter 8 (empty in the seed): consensus, leader-follower and formation control.

Sources (cited in the notebook with sections):

* R. Olfati-Saber and R. M. Murray, "Consensus problems in networks of agents with
  switching topology and time-delays", IEEE TAC 49(9), 2004 (OM04): the protocol
  ``xdot = -L x``, the rate ``lam_2``, switching networks, and the delay margin
  ``tau < pi / (2 lam_max)`` of ``xdot(t) = -L x(t - tau)`` (Theorem 10).
* R. Olfati-Saber, J. A. Fax and R. M. Murray, "Consensus and cooperation in networked
  multi-agent systems", Proc. IEEE 95(1), 2007 (OFM07), §II: directed graphs and the left
  eigenvector, the Perron matrix ``P = I - eps L`` and ``eps < 1/Delta``.
* F. Bullo, *Lectures on Network Systems*, ed. 1.6, 2022: ch. 5 (discrete-time averaging,
  §5.3 weight design incl. Metropolis-Hastings), ch. 7 (continuous-time averaging), ch. 8
  (diffusively coupled linear systems).
* M. Mesbahi and M. Egerstedt, *Graph Theoretic Methods in Multiagent Networks*, 2010:
  ch. 3 (agreement protocol), ch. 6 (formation control), ch. 10 (leaders, inputs).
* L. Xiao and S. Boyd, "Fast linear iterations for distributed averaging", Systems &
  Control Letters 53, 2004: the best constant step ``eps* = 2 / (lam_2 + lam_n)``.
* Z. Li, Z. Duan, G. Chen and L. Huang, "Consensus of multiagent systems and
  synchronization of complex networks: a unified viewpoint", IEEE TCAS-I 57(1), 2010:
  linear agents, the decomposition into ``A - c lam_i B K``, consensus regions; with the
  Riccati gain ``K = R^{-1} B^T S`` (H. Zhang, F. L. Lewis and A. Das, IEEE TAC 56(8), 2011)
  the region is ``[1/2, inf)``, so ``c >= 1 / (2 lam_2)`` suffices (derived in
  :func:`riccati_coupling_threshold`).

Every simulation is vectorised over the agents: exact matrix exponentials
(``eigh`` of a symmetric ``L``, ``scipy.linalg.expm`` of small and sparse Taylor steps of
large systems), sparse
matrix-vector products in the discrete and delayed iterations, with only the time steps in
a Python loop.  States ``x0`` are ``(n,)`` (one scalar per agent) or ``(n, d)`` (e.g. planar
positions, one row per agent); trajectories are ``(num, n)`` or ``(num, n, d)``.

Conventions: as :mod:`helpers.graphs` (``a_ij > 0``: agent i receives x_j; ``L = D - A``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.csgraph
import scipy.special

from . import graphs
from .validation import as_array, as_matrix, as_vector, check_int, check_scalar

# ----------------------------------------------------------------------------------------
# 0. Shared pieces
# ----------------------------------------------------------------------------------------


def _states(name: str, x0, n: int) -> np.ndarray:
    """``x0`` as a finite ``(n,)`` or ``(n, d)`` float array."""
    x = np.asarray(x0, dtype=float)
    if x.ndim not in (1, 2) or x.shape[0] != n:
        raise ValueError(f"{name}: must have shape ({n},) or ({n}, d), one row per agent, got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name}: must be finite (contains NaN or inf)")
    return x


def _times(T, num) -> np.ndarray:
    T = check_scalar("T", T, low=0.0, low_open=True)
    num = check_int("num", num, low=2)
    return np.linspace(0.0, T, num)


def _eps(eps) -> float:
    return check_scalar("eps", eps, low=0.0, low_open=True)


@dataclass(frozen=True)
class Trajectory:
    """Times ``t`` (s, or step index for discrete runs) and states ``x`` (``(len(t), n[, d])``)."""

    t: np.ndarray
    x: np.ndarray


#: Up to this many agents the simulations use dense matrices (a dense product is faster
#: than a sparse one for small n); above it, CSR matrices and sparse products.
DENSE_MAX = 200


def _operator(M):
    """``M`` as a dense array (small) or CSR matrix (large), for repeated products."""
    if scipy.sparse.issparse(M):
        return M.toarray() if M.shape[0] <= DENSE_MAX else M.tocsr()
    M = np.asarray(M, float)
    return M if M.shape[0] <= DENSE_MAX else scipy.sparse.csr_matrix(M)


def taylor_steps(M, z0, h: float, num: int) -> np.ndarray:
    """``z_k = expm(M k h) z0`` for ``k < num`` by a truncated Taylor series per sub-step.

    ``M`` is shifted by ``mu = trace(M) / n`` (``expm(M h) = e^{mu h} expm((M - mu I) h)``)
    and each step ``h`` split into ``s`` sub-steps with ``||(M - mu I) h / s||_1 <= 1``;
    the series has the fewest terms ``m`` with ``theta^(m+1) / (m+1)! <= 2^-53``
    (``theta = ||(M - mu I) h / s||_1``; ``m = 17`` at ``theta = 1``).  Cost: ``num * s * (terms)`` sparse products, linear in the
    number of nonzeros (the scheme of Al-Mohy & Higham 2011 with the exact 1-norm, which
    for a Laplacian is just twice the largest degree).
    """
    if not scipy.sparse.issparse(M):
        M = scipy.sparse.csr_matrix(as_matrix("M", M, square=True))
    z0 = as_array("z0", z0)
    h = check_scalar("h", h)
    num = check_int("num", num, low=1)
    n = M.shape[0]
    mu = float(M.diagonal().sum()) / n
    Ms = (M - mu * scipy.sparse.identity(n, format="csr")).tocsr()
    norm1 = float(abs(Ms).sum(axis=0).max())
    s = max(1, int(np.ceil(norm1 * h)))
    dt = h / s
    theta = norm1 * dt                                   # <= 1
    m = 1                                                # terms: theta^m / m! <= 2^-53
    while theta ** (m + 1) / math.factorial(m + 1) > 2.0 ** -53 and m < 30:
        m += 1
    out = np.empty((num,) + z0.shape)
    out[0] = z0
    z = z0.copy()
    scale = np.exp(mu * dt)
    coef = dt / np.arange(1, m + 1)
    for k in range(1, num):
        for _ in range(s):
            term = z
            acc = z.copy()
            for c in coef:
                term = (Ms @ term) * c
                acc += term
            z = acc * scale
        out[k] = z
    return out


def lti_trajectory(M, z0, t) -> np.ndarray:
    """``z(t_k) = expm(M t_k) z0`` on a uniform grid ``t`` starting at 0 (vectorised).

    Up to :data:`DENSE_MAX` rows: one ``scipy.linalg.expm(M h)`` and ``len(t) - 1``
    matrix products; larger (or sparse) ``M``: :func:`taylor_steps`, sparse products only,
    never forming the exponential.
    """
    z0 = as_array("z0", z0)
    t = as_vector("t", t)
    if t.size < 2:
        raise ValueError(f"t: must have at least 2 points (a uniform grid), got {t.size}")
    h = float(t[1] - t[0])
    sparse = scipy.sparse.issparse(M)
    if not sparse:
        M = as_matrix("M", M, square=True)
    if M.shape[0] > DENSE_MAX:
        return taylor_steps(scipy.sparse.csr_matrix(M), z0, h, t.size)
    M = M.toarray() if sparse else M
    Phi = scipy.linalg.expm(M * h)
    out = np.empty((t.size,) + z0.shape)
    out[0] = z0
    for k in range(1, t.size):
        out[k] = Phi @ out[k - 1]
    return out


def disagreement(x, w=None) -> np.ndarray:
    """``||x(t) - 1 (w^T x(t))||`` over the agents (and coordinates) at every time.

    ``w`` defaults to ``1/n`` (distance from the current average); pass the left Perron
    vector of a digraph for its invariant weighted average.
    """
    x = as_array("x", x)
    if x.ndim < 2:
        raise ValueError(f"x: must have shape (num, n[, d]) (time by agents), got {x.shape}")
    n = x.shape[1]
    w = np.full(n, 1.0 / n) if w is None else as_vector("w", w, size=n)
    m = np.einsum("i,ti...->t...", w, x)
    return np.sqrt(np.sum((x - m[:, None, ...]) ** 2, axis=tuple(range(1, x.ndim))))


# ----------------------------------------------------------------------------------------
# 1. Continuous-time consensus  xdot = -L x
# ----------------------------------------------------------------------------------------


def consensus_continuous(A, x0, T: float, num: int = 201, *, method: str = "auto") -> Trajectory:
    """Exact solution ``x(t) = expm(-L t) x(0)`` of ``xdot_i = sum_j a_ij (x_j - x_i)``.

    ``method``: ``"eig"`` (symmetric ``L`` only: ``V diag(exp(-lam t)) V^T x0`` for all
    times at once), ``"expm"`` (any digraph: dense ``expm(-L h)`` and one product per
    output time), ``"taylor"`` (any digraph, sparse: :func:`taylor_steps`, linear in the
    number of edges), ``"auto"`` (up to :data:`DENSE_MAX` agents ``eig`` for undirected
    and ``expm`` for directed graphs, ``taylor`` above).

    On a connected undirected graph ``x -> mean(x0) 1`` and the disagreement obeys
    ``||x(t) - mean 1|| <= exp(-lam_2 t) ||x(0) - mean 1||`` (OM04 §III; Bullo ch. 7); on a
    digraph with a spanning tree ``x -> (w^T x0) 1`` with ``w`` the left Perron vector.
    """
    A = graphs.adjacency(A)
    n = A.shape[0]
    x0 = _states("x0", x0, n)
    t = _times(T, num)
    sym = graphs.is_symmetric(A)
    if method not in ("auto", "eig", "expm", "taylor"):
        raise ValueError(f"method: must be 'auto', 'eig', 'expm' or 'taylor', got {method!r}")
    if method == "eig" and not sym:
        raise ValueError("method: 'eig' needs an undirected graph (symmetric A); use 'expm'")
    if method == "eig" or (method == "auto" and sym and n <= DENSE_MAX):
        lam, V = np.linalg.eigh(graphs.laplacian(A, directed=False))
        c = np.tensordot(V.T, x0, axes=1)                         # modal coordinates
        decay = np.exp(-np.outer(t, lam))                         # (num, n)
        x = np.einsum("ij,tj...->ti...", V, decay.reshape(decay.shape + (1,) * (x0.ndim - 1)) * c)
        return Trajectory(t, x)
    if method == "taylor" or (method == "auto" and n > DENSE_MAX):
        return Trajectory(t, taylor_steps(-graphs.sparse_laplacian(A), x0, t[1] - t[0], t.size))
    return Trajectory(t, lti_trajectory(-graphs.laplacian(A), x0, t))


def consensus_value(A, x0) -> np.ndarray:
    """The limit ``w^T x(0)`` of ``xdot = -L x`` (the average on a connected undirected graph).

    Raises ``ValueError`` naming the components when the graph is disconnected, or when a
    digraph has no spanning tree.
    """
    A = graphs.adjacency(A)
    x0 = _states("x0", x0, A.shape[0])
    w = graphs.left_perron_vector(A)
    return np.tensordot(w, x0, axes=1)


def decay_bound(A, x0, t) -> np.ndarray:
    """``exp(-lam_2 t) ||x(0) - mean 1||``: the disagreement bound on a connected undirected graph."""
    A = graphs.check_connected(graphs.adjacency(A, directed=False))
    x0 = _states("x0", x0, A.shape[0])
    lam2 = graphs.algebraic_connectivity(A)
    d0 = disagreement(x0[None, ...])[0]
    return np.exp(-lam2 * np.asarray(t, float)) * d0


# ----------------------------------------------------------------------------------------
# 2. Discrete-time consensus  x(k+1) = (I - eps L) x(k)
# ----------------------------------------------------------------------------------------


def perron_matrix(A, eps: float) -> np.ndarray:
    """``P = I - eps L`` (OFM07 §II.C).  For ``0 < eps <= 1/Delta`` it is row stochastic and
    nonnegative; for ``eps < 1/Delta`` its diagonal is also positive."""
    eps = _eps(eps)
    L = graphs.laplacian(A)
    return np.eye(L.shape[0]) - eps * L


def metropolis_weights(A) -> np.ndarray:
    """Metropolis-Hastings weights of an undirected graph (Xiao, Boyd & Lall 2005; Bullo §5.3).

    ``W_ij = 1 / (1 + max(d_i, d_j))`` on each edge (``d`` = number of neighbours),
    ``W_ii = 1 - sum_j W_ij``.  ``W`` is symmetric, doubly stochastic with a positive
    diagonal, built from local information only (each agent needs its neighbours' degrees,
    no global ``lam_max``), and converges to the average on every connected graph.
    """
    A = graphs.adjacency(A, directed=False)
    E = (A > 0).astype(float)
    d = E.sum(axis=1)
    W = E / (1.0 + np.maximum(d[:, None], d[None, :]))
    W[np.diag_indices_from(W)] = 1.0 - W.sum(axis=1)
    return W


def iterate(W, x0, N: int) -> Trajectory:
    """``x(k+1) = W x(k)`` for ``k = 0..N-1`` (sparse product per step); ``t`` is ``0..N``."""
    W = as_matrix("W", W, square=True)
    n = W.shape[0]
    x0 = _states("x0", x0, n)
    N = check_int("N", N, low=1)
    Ws = _operator(W)
    x = np.empty((N + 1,) + x0.shape)
    x[0] = x0
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(N):
            x[k + 1] = Ws @ x[k]
    if not np.all(np.isfinite(x)):
        raise ValueError("W: the iteration overflowed (it diverges); use fewer steps N or a smaller eps")
    return Trajectory(np.arange(N + 1.0), x)


def consensus_discrete(A, x0, eps: float, N: int) -> Trajectory:
    """``x(k+1) = (I - eps L) x(k)``: :func:`iterate` with the Perron matrix."""
    return iterate(perron_matrix(A, eps), x0, N)


@dataclass(frozen=True)
class StepSizes:
    """Step-size facts of ``x(k+1) = (I - eps L) x(k)`` on one graph.

    ``eps_stochastic = 1/Delta``: below it ``I - eps L`` is nonnegative with a positive
    diagonal (a convex combination, sufficient for consensus on a graph with a spanning
    tree; OFM07 Lemma 3 / Theorem 2).  ``eps_max``: consensus iff ``0 < eps < eps_max``;
    ``2 / lam_max`` on an undirected graph, ``min 2 Re(lam) / |lam|^2`` over the nonzero
    eigenvalues of a digraph.  ``eps_best = 2 / (lam_2 + lam_n)`` minimises the
    convergence factor, which is then ``rho_best = (lam_n - lam_2) / (lam_n + lam_2)``
    (undirected only; ``nan`` for a digraph).
    """

    eps_stochastic: float
    eps_max: float
    eps_best: float
    rho_best: float


def _nonzero_eigenvalues(A) -> np.ndarray:
    """Laplacian eigenvalues without the one at 0 (the graph must have a spanning tree)."""
    A = graphs.adjacency(A)
    graphs.require_roots(A, "so 0 is a repeated eigenvalue of L and the agents cannot agree")
    if graphs.is_symmetric(A):
        return graphs.laplacian_spectrum(A)[1:].astype(complex)
    lam = np.linalg.eigvals(graphs.laplacian(A))
    return np.delete(lam, np.argmin(np.abs(lam)))


def step_sizes(A) -> StepSizes:
    """The :class:`StepSizes` of a graph with a spanning tree."""
    A = graphs.adjacency(A)
    lam = _nonzero_eigenvalues(A)
    eps_max = float(np.min(2 * lam.real / np.abs(lam) ** 2))
    if graphs.is_symmetric(A):
        l2, ln = float(lam.real.min()), float(lam.real.max())
        best, rho = 2.0 / (l2 + ln), (ln - l2) / (ln + l2)
    else:
        best = rho = float("nan")
    return StepSizes(1.0 / graphs.max_degree(A), eps_max, best, rho)


def convergence_factor(A, eps: float) -> float:
    """``rho(eps) = max_{i >= 2} |1 - eps lam_i|``: the disagreement shrinks like ``rho^k``.

    On an undirected connected graph this is ``max(|1 - eps lam_2|, |1 - eps lam_n|)`` and
    equals ``||I - eps L - 1 1^T / n||_2``.
    """
    eps = _eps(eps)
    return float(np.max(np.abs(1.0 - eps * _nonzero_eigenvalues(A))))


def essential_spectral_radius(W) -> float:
    """Second largest ``|eigenvalue|`` of a row-stochastic ``W`` (convergence factor of ``x <- W x``)."""
    W = as_matrix("W", W, square=True)
    mu = np.sort(np.abs(np.linalg.eigvals(W)))
    return float(mu[-2]) if mu.size > 1 else 0.0


def discrete_verdict(A, eps: float, *, tol: float = 1e-9) -> str:
    """One of ``"converges"``, ``"oscillates"`` (``rho = 1``: the mode at ``lam_n`` flips sign
    forever) or ``"diverges"``, from :func:`convergence_factor`."""
    rho = convergence_factor(A, eps)
    if rho < 1 - tol:
        return "converges"
    return "oscillates" if rho <= 1 + tol else "diverges"


# ----------------------------------------------------------------------------------------
# 3. Switching topologies
# ----------------------------------------------------------------------------------------


def union_graph(As) -> np.ndarray:
    """Adjacency of the union (edge weights added) of several graphs on the same nodes."""
    As = [graphs.adjacency(A, name=f"As[{k}]") for k, A in enumerate(As)]
    if not As:
        raise ValueError("As: needs at least one graph")
    n = As[0].shape[0]
    for k, A in enumerate(As):
        if A.shape[0] != n:
            raise ValueError(f"As[{k}]: has {A.shape[0]} nodes, As[0] has {n}")
    return np.sum(As, axis=0)


def consensus_switching(As, x0, dwell: float, T: float, steps_per_dwell: int = 20) -> Trajectory:
    """``xdot = -L_{sigma(t)} x`` with the graphs ``As`` applied in turn, each for ``dwell`` s.

    Exact: one ``expm(-L_k h)`` per graph (``h = dwell / steps_per_dwell``), then a matrix
    product per step.  With undirected graphs whose union is connected the agents reach the
    average even if every single graph is disconnected (Jadbabaie, Lin & Morse, IEEE TAC
    48(6), 2003, the jointly connected case; OM04 §VI for balanced digraphs).
    """
    U = union_graph(As)
    n = U.shape[0]
    x0 = _states("x0", x0, n)
    dwell = check_scalar("dwell", dwell, low=0.0, low_open=True)
    T = check_scalar("T", T, low=0.0, low_open=True)
    m = check_int("steps_per_dwell", steps_per_dwell, low=1)
    h = dwell / m
    N = int(np.ceil(T / h - 1e-9))
    Phis = [scipy.linalg.expm(-graphs.laplacian(A) * h) for A in As]   # switching: small n
    x = np.empty((N + 1,) + x0.shape)
    x[0] = x0
    for k in range(N):
        x[k + 1] = Phis[(k // m) % len(Phis)] @ x[k]
    return Trajectory(np.arange(N + 1) * h, x)


def switching_contraction(As, dwell: float) -> float:
    """Factor by which one full period (every graph once, ``dwell`` s each) shrinks the
    disagreement in the worst case: ``||Phi (I - 1 1^T / n)||_2`` with
    ``Phi = expm(-L_K dwell) ... expm(-L_1 dwell)``.  ``< 1`` iff the union is connected
    (undirected graphs)."""
    U = union_graph(As)
    n = U.shape[0]
    dwell = check_scalar("dwell", dwell, low=0.0, low_open=True)
    Phi = np.eye(n)
    for A in As:
        Phi = scipy.linalg.expm(-graphs.laplacian(A) * dwell) @ Phi
    return float(np.linalg.norm(Phi @ (np.eye(n) - 1.0 / n), 2))


# ----------------------------------------------------------------------------------------
# 4. Time delay  xdot(t) = -L x(t - tau)
# ----------------------------------------------------------------------------------------


def delay_margin(A) -> float:
    """``tau* = pi / (2 lam_max)``: ``xdot(t) = -L x(t - tau)`` on a connected undirected graph
    reaches the average iff ``0 <= tau < tau*`` (OM04 Theorem 10).

    Derivation: in the eigenbasis of ``L`` each mode is ``zdot = -lam z(t - tau)``; a root
    ``s = j w`` of ``s + lam e^{-s tau} = 0`` needs ``w = lam`` and ``lam tau = pi/2``, and the
    roots move right as ``tau`` grows, so the first mode to go unstable is ``lam_max``.
    """
    A = graphs.check_connected(graphs.adjacency(A, directed=False))
    return float(np.pi / (2.0 * graphs.lambda_max(A)))


def delay_mode_rates(A, tau: float) -> np.ndarray:
    """Rightmost characteristic root ``s_i = W_0(-lam_i tau) / tau`` of each mode
    ``zdot = -lam_i z(t - tau)`` (Lambert W, principal branch), for the eigenvalues
    ``lam_2 .. lam_n`` of an undirected graph; ``-lam_i`` at ``tau = 0``.

    ``max Re s_i < 0`` iff ``tau < pi / (2 lam_max)``; the disagreement of
    :func:`consensus_delayed` decays (or grows) like ``exp(max_i Re s_i t)``.
    """
    A = graphs.check_connected(graphs.adjacency(A, directed=False))
    tau = check_scalar("tau", tau, low=0.0)
    lam = graphs.laplacian_spectrum(A)[1:]
    if tau == 0:
        return (-lam).astype(complex)
    return scipy.special.lambertw(-lam * tau, 0) / tau


def consensus_delayed(A, x0, tau: float, T: float, *, h: float | None = None) -> Trajectory:
    """``xdot(t) = -L x(t - tau)`` with the constant history ``x(t) = x0`` for ``t <= 0``.

    Method of steps on a grid ``h = tau / m`` (``m`` integer): the trapezoidal rule on the
    delayed term, ``x_{k+1} = x_k - (h/2) L (x_{k-m} + x_{k+1-m})``, which is explicit for
    ``m >= 1`` and second-order accurate.  The history buffer holds ``L x_j`` of the past
    steps, each a vector over all agents (one sparse product per step).  ``h`` defaults to
    the largest ``tau / m <= min(tau / 20, 0.025 / Delta, T / 50)`` (``2 Delta >= lam_max``);
    ``tau = 0`` gives the exact
    :func:`consensus_continuous` on the same grid.
    """
    A = graphs.adjacency(A)
    n = A.shape[0]
    x0 = _states("x0", x0, n)
    tau = check_scalar("tau", tau, low=0.0)
    T = check_scalar("T", T, low=0.0, low_open=True)
    Ls = _operator(graphs.laplacian(A))
    lmax = 2.0 * graphs.max_degree(A) or 1.0            # Gershgorin: |lam| <= 2 Delta
    if h is None:
        h_target = min(tau / 20 if tau > 0 else np.inf, 0.05 / lmax, T / 50)
    else:
        h_target = check_scalar("h", h, low=0.0, low_open=True)
    if tau == 0:
        N = int(np.ceil(T / h_target))
        return consensus_continuous(A, x0, N * h_target, N + 1)
    m = max(1, int(np.ceil(tau / h_target - 1e-9)))
    h = tau / m
    N = int(np.ceil(T / h - 1e-9))
    x = np.empty((N + 1,) + x0.shape)
    x[0] = x0
    # Lx[j] = L x_j; for j < 0 the history is x0, so L x_j = L x0.
    Lx = np.empty_like(x)
    Lx0 = Ls @ x0
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(N):
            Lx[k] = Ls @ x[k]
            a = Lx[k - m] if k - m >= 0 else Lx0
            b = Lx[k + 1 - m] if k + 1 - m >= 0 else Lx0
            x[k + 1] = x[k] - 0.5 * h * (a + b)
    if not np.all(np.isfinite(x)):
        raise ValueError("tau: the delayed run overflowed (far above the delay margin); shorten T")
    return Trajectory(np.arange(N + 1) * h, x)


# ----------------------------------------------------------------------------------------
# 5. Leaders: pinning and tracking
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Leader:
    """Leader motion ``p0(t) = c^T expm(S t) W0`` (an autonomous linear exosystem).

    ``S`` is ``(q, q)``, ``c`` ``(q,)``, ``W0`` ``(q, d)``: one column per coordinate.  The
    velocity is ``c^T S expm(S t) W0`` and the acceleration ``c^T S^2 expm(S t) W0``.
    """

    S: np.ndarray
    c: np.ndarray
    W0: np.ndarray
    name: str = "leader"

    def position(self, t) -> np.ndarray:
        """``p0`` on a uniform time grid ``t`` starting at 0: ``(len(t), d)``."""
        t = np.asarray(t, float)
        return np.einsum("q,tqd->td", self.c, lti_trajectory(self.S, self.W0, t))


def leader_static(p) -> Leader:
    """A leader at rest at ``p`` (scalar or a point)."""
    p = np.atleast_1d(as_array("p", p))
    return Leader(np.zeros((1, 1)), np.ones(1), p[None, :], "static")


def leader_ramp(p, v) -> Leader:
    """``p0(t) = p + v t`` (constant velocity ``v``)."""
    p, v = np.atleast_1d(as_array("p", p)), np.atleast_1d(as_array("v", v))
    if p.shape != v.shape:
        raise ValueError(f"v: must have the shape of p {p.shape}, got {v.shape}")
    return Leader(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([1.0, 0.0]), np.stack([p, v]), "ramp")


def leader_circle(center, radius: float, omega: float) -> Leader:
    """Planar circle ``p0(t) = center + radius (cos(omega t), sin(omega t))``."""
    center = as_vector("center", center, size=2)
    radius = check_scalar("radius", radius, low=0.0)
    omega = check_scalar("omega", omega)
    S = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -omega ** 2, 0.0]])
    W0 = np.array([[center[0], center[1]], [radius, 0.0], [0.0, radius * omega]])
    return Leader(S, np.array([1.0, 1.0, 0.0]), W0, "circle")


def pinning_matrix(A, g) -> np.ndarray:
    """``H = L + diag(g)``: the error ``e = x - 1 x0`` of pinned followers obeys ``edot = -H e``
    for a leader at rest.  ``-H`` is Hurwitz iff the leader reaches every agent (every
    agent is pinned or receives, through a chain, from a pinned one); then the rate is
    ``min Re eig(H)`` (for an undirected graph ``lam_min(L + G)``; Mesbahi & Egerstedt ch. 10)."""
    A = graphs.adjacency(A)
    n = A.shape[0]
    g = np.asarray(g, float).reshape(-1)
    if g.size != n:
        raise ValueError(f"g: must have one pinning gain per agent ({n}), got {g.size}")
    if np.any(g < 0) or not np.all(np.isfinite(g)):
        raise ValueError(f"g: pinning gains must be finite and >= 0, got min {g.min():g}")
    if not np.any(g > 0):
        raise ValueError("g: at least one agent must be pinned to the leader (all gains are 0)")
    # The augmented graph: node n is the leader; agent i receives from it with weight g_i.
    Aug = np.zeros((n + 1, n + 1))
    Aug[:n, :n] = A
    Aug[:n, n] = g
    r = graphs.roots(Aug)
    if n not in r:
        reach = scipy.sparse.csgraph.breadth_first_order(scipy.sparse.csr_matrix(Aug.T), n, directed=True,
                                        return_predecessors=False)
        missing = sorted(set(range(n)) - set(reach.tolist()))
        raise ValueError("g: the leader does not reach every agent; agents "
                         f"{graphs.format_components([missing])} receive nothing from it, "
                         "directly or through neighbours; pin one of them")
    return np.diag(A.sum(axis=1)) - A + np.diag(g)


def ramp_lag(A, g, v) -> np.ndarray:
    """Steady lag ``x_i(t) - x0(t) -> -(H^{-1} 1)_i v`` of single-integrator followers of a
    leader moving at constant speed ``v`` without velocity feed-forward."""
    H = pinning_matrix(A, g)
    v = np.atleast_1d(np.asarray(v, float))
    return -np.outer(np.linalg.solve(H, np.ones(H.shape[0])), v)


# ----------------------------------------------------------------------------------------
# 6. Formation control
# ----------------------------------------------------------------------------------------

#: Formation shapes of :func:`formation_offsets`.
SHAPES = ("line", "wedge", "circle", "grid")


def formation_offsets(shape: str, n: int, spacing: float = 1.0) -> np.ndarray:
    """Desired planar offsets ``r_i`` (``(n, 2)``, centroid at 0) of ``n`` agents.

    ``line``: along y at ``spacing``; ``wedge``: a V opening backwards (-x) with agent 0 at
    the apex; ``circle``: regular polygon with side ``spacing``; ``grid``: the most square
    lattice (:func:`helpers.graphs.grid_shape`) with pitch ``spacing``.
    """
    n = check_int("n", n, low=2)
    spacing = check_scalar("spacing", spacing, low=0.0, low_open=True)
    if shape == "line":
        r = np.c_[np.zeros(n), spacing * (np.arange(n) - (n - 1) / 2)]
    elif shape == "wedge":
        k = np.arange(n)
        arm = (k + 1) // 2                               # 0, 1, 1, 2, 2, ...
        side = np.where(k % 2 == 1, 1.0, -1.0)
        side[0] = 0.0
        s = spacing / np.sqrt(2)
        r = np.c_[-s * arm, s * arm * side]
    elif shape == "circle":
        R = spacing / (2 * np.sin(np.pi / n))
        th = np.pi / 2 - 2 * np.pi * np.arange(n) / n
        r = R * np.c_[np.cos(th), np.sin(th)]
    elif shape == "grid":
        rows, cols = graphs.grid_shape(n)
        rr, cc = np.divmod(np.arange(n), cols)
        r = spacing * np.c_[cc, -rr].astype(float)
    else:
        raise ValueError(f"shape: must be one of {SHAPES}, got {shape!r}")
    return r - r.mean(axis=0)


@dataclass(frozen=True)
class FormationRun:
    """Result of :func:`simulate_formation`.

    ``p`` ``(num, n, d)`` positions, ``v`` velocities (double integrator, else ``None``),
    ``leader`` ``(num, d)`` leader positions (``None`` leaderless), ``offsets`` ``(num, n, d)``
    the formation commanded at each time, ``dmin`` ``(num,)`` smallest distance between two
    agents, ``eig`` the eigenvalues of the error dynamics (stable iff all ``Re < 0``, apart
    from the zero modes of a leaderless formation).
    """

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray | None
    leader: np.ndarray | None
    offsets: np.ndarray
    dmin: np.ndarray
    eig: np.ndarray


def min_pairwise_distance(p) -> np.ndarray:
    """``min_{i<j} ||p_i(t) - p_j(t)||`` at every time, for ``p`` of shape ``(num, n, d)``."""
    p = as_array("p", p)
    if p.ndim != 3:
        raise ValueError(f"p: must have shape (num, n, d), got {p.shape}")
    d2 = np.sum((p[:, :, None, :] - p[:, None, :, :]) ** 2, axis=-1)
    n = p.shape[1]
    iu = np.triu_indices(n, 1)
    return np.sqrt(d2[:, iu[0], iu[1]].min(axis=1))


def simulate_formation(A, offsets, p0, T: float, num: int = 301, *, model: str = "single",
                       kp: float = 1.0, kv: float = 1.0, g=None, leader: Leader | None = None,
                       feedforward: bool = True, v0=None, switch=None) -> FormationRun:
    """Displacement-based formation control (Mesbahi & Egerstedt ch. 6; OFM07 §VI-style).

    Single integrator ``pdot_i = u_i``::

        u_i = -kp [ sum_j a_ij ((p_i - r_i) - (p_j - r_j)) + g_i (p_i - r_i - p0) ] + ff * p0dot

    Double integrator ``pddot_i = u_i``::

        u_i = -kp [ same ] - kv [ sum_j a_ij (v_i - v_j) + g_i (v_i - p0dot) ] + ff * p0ddot

    ``r_i`` are the ``offsets`` (``(n, d)``); without a leader (``g`` is ``None``) the agents
    reach the shape up to a common translation (the centroid of ``p - r`` is kept by the
    single integrator).  With a leader (``g >= 0`` pinning gains and a :class:`Leader`) the
    errors ``p_i - r_i - p0`` obey ``edot = -kp H e`` (single) or
    ``eddot = -kp H e - kv H edot`` (double, ``H = L + diag(g)``) when ``feedforward``;
    the double integrator is stable for all ``kp, kv > 0`` when ``H`` has real positive
    eigenvalues, and its modes ``s^2 + kv mu s + kp mu`` are oscillatory when
    ``kv^2 mu < 4 kp``.  ``switch = (t_s, offsets2)`` changes the shape at ``t_s``.

    The closed loop with the leader exosystem is one linear system, solved exactly by
    :func:`lti_trajectory` (vectorised over the agents and coordinates).
    """
    Aa = graphs.adjacency(A)
    n = Aa.shape[0]
    r1 = np.asarray(offsets, float)
    if r1.ndim != 2 or r1.shape[0] != n:
        raise ValueError(f"offsets: must have shape ({n}, d), got {r1.shape}")
    d = r1.shape[1]
    P0 = np.asarray(p0, float)
    if P0.shape != (n, d):
        raise ValueError(f"p0: must have shape ({n}, {d}), got {P0.shape}")
    if model not in ("single", "double"):
        raise ValueError(f"model: must be 'single' or 'double', got {model!r}")
    kp = check_scalar("kp", kp, low=0.0, low_open=True)
    kv = check_scalar("kv", kv, low=0.0, low_open=True)
    t = _times(T, num)
    if g is None:
        if leader is not None:
            raise ValueError("g: a leader needs pinning gains g (one per agent)")
        graphs.check_connected(Aa)
        H = graphs.laplacian(Aa)
        gv = np.zeros(n)
        lead = leader_static(np.zeros(d))
    else:
        H = pinning_matrix(Aa, g)
        gv = np.asarray(g, float).reshape(-1)
        lead = leader if leader is not None else leader_static(np.zeros(d))
    if lead.W0.shape[1] != d:
        raise ValueError(f"leader: moves in {lead.W0.shape[1]} dimensions, the offsets in {d}")
    S, c = lead.S, lead.c
    q = S.shape[0]
    ff = 1.0 if (feedforward and g is not None) else 0.0
    one = np.ones((n, 1))
    if model == "single":
        # z = [p; r; w]
        M = np.zeros((2 * n + q, 2 * n + q))
        M[:n, :n] = -kp * H
        M[:n, n:2 * n] = kp * H
        M[:n, 2 * n:] = kp * np.outer(gv, c) + ff * one @ (c @ S)[None, :]
        M[2 * n:, 2 * n:] = S
        eig = np.linalg.eigvals(-kp * H)
    else:
        # z = [p; v; r; w]
        M = np.zeros((3 * n + q, 3 * n + q))
        M[:n, n:2 * n] = np.eye(n)
        M[n:2 * n, :n] = -kp * H
        M[n:2 * n, n:2 * n] = -kv * H
        M[n:2 * n, 2 * n:3 * n] = kp * H
        M[n:2 * n, 3 * n:] = (kp * np.outer(gv, c) + kv * np.outer(gv, c @ S)
                              + ff * one @ (c @ S @ S)[None, :])
        M[3 * n:, 3 * n:] = S
        Z = np.zeros((n, n))
        eig = np.linalg.eigvals(np.block([[Z, np.eye(n)], [-kp * H, -kv * H]]))
    V0 = np.zeros((n, d)) if v0 is None else np.asarray(v0, float)
    if V0.shape != (n, d):
        raise ValueError(f"v0: must have shape ({n}, {d}), got {V0.shape}")
    z0 = (np.vstack([P0, r1, lead.W0]) if model == "single"
          else np.vstack([P0, V0, r1, lead.W0]))
    rsl = slice(n, 2 * n) if model == "single" else slice(2 * n, 3 * n)
    offs = np.broadcast_to(r1, (t.size, n, d)).copy()
    if switch is None:
        Z = lti_trajectory(M, z0, t)
    else:
        t_s, r2 = switch
        t_s = check_scalar("switch[0]", t_s, low=0.0, low_open=True, high=float(t[-1]))
        r2 = np.asarray(r2, float)
        if r2.shape != (n, d):
            raise ValueError(f"switch[1]: the new offsets must have shape ({n}, {d}), got {r2.shape}")
        # The switch acts at the first grid time t[k_s] >= t_s (k_s >= 1 since t_s > 0).
        k_s = int(np.searchsorted(t, t_s - 1e-12))
        Z1 = lti_trajectory(M, z0, t[:k_s + 1])
        z_s = Z1[k_s].copy()
        z_s[rsl] = r2
        Z2 = lti_trajectory(M, z_s, t[k_s:] - t[k_s]) if t.size - k_s >= 2 else z_s[None]
        Z = np.concatenate([Z1[:k_s], Z2])
        offs[k_s:] = r2
    p = Z[:, :n]
    v = None if model == "single" else Z[:, n:2 * n]
    wq = Z[:, -q:]
    lead_pos = None if g is None else np.einsum("q,tqd->td", c, wq)
    return FormationRun(t=t, p=p, v=v, leader=lead_pos, offsets=offs,
                        dmin=min_pairwise_distance(p), eig=eig)


def leader_tracking(A, g, x0, leader: Leader, T: float, num: int = 301, *,
                    feedforward: bool = False) -> FormationRun:
    """Pinned single-integrator followers ``xdot_i = -sum_j a_ij (x_i - x_j) - g_i (x_i - x0)
    [+ x0dot]`` of a moving leader: :func:`simulate_formation` with zero offsets.

    ``x0`` is ``(n,)`` (scalars; returned as ``(num, n, 1)``) or ``(n, d)``.  Without
    feed-forward a leader at constant speed ``v`` is followed with the lag
    :func:`ramp_lag`; with it (every agent knows ``x0dot``) the error decays to 0.
    """
    X0 = as_array("x0", x0)
    X0 = X0[:, None] if X0.ndim == 1 else X0
    return simulate_formation(A, np.zeros_like(X0), X0, T, num, g=g, leader=leader,
                              feedforward=feedforward)


def double_integrator_damping(A, kp: float, kv: float, g=None) -> float:
    """Smallest damping ratio ``zeta = kv sqrt(mu) / (2 sqrt(kp))`` over the (real, positive)
    eigenvalues ``mu`` of ``H`` (``L + diag(g)``, or ``L`` without its zero mode): every
    mode is non-oscillatory iff ``zeta >= 1``, i.e. ``kv^2 mu_min >= 4 kp``."""
    Aa = graphs.adjacency(A, directed=False)
    kp = check_scalar("kp", kp, low=0.0, low_open=True)
    kv = check_scalar("kv", kv, low=0.0, low_open=True)
    if g is None:
        mu = graphs.algebraic_connectivity(graphs.check_connected(Aa))
    else:
        mu = float(np.linalg.eigvalsh(pinning_matrix(Aa, g))[0])
    return float(kv * np.sqrt(mu) / (2.0 * np.sqrt(kp)))


# ----------------------------------------------------------------------------------------
# 7. Identical linear agents with a Riccati-designed coupling
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RiccatiCoupling:
    """Design of ``u_i = -c K sum_j a_ij (x_i - x_j)`` for ``xdot_i = A x_i + B u_i``.

    ``K = R^{-1} B^T S`` (CARE (5.32) of chapter 5), ``c_sufficient = 1 / (2 lam_2)``,
    ``sigma_low`` the lower end of the stabilising gain interval of ``A - sigma B K``
    (``<= 1/2`` for LQR), ``c_exact = sigma_low / lam_2`` (below it the slowest
    disagreement mode ``A - c lam_2 B K`` is unstable).
    """

    K: np.ndarray
    S: np.ndarray
    lam2: float
    c_sufficient: float
    sigma_low: float
    c_exact: float


def riccati_coupling_threshold(A, B, Q, R, lam2: float) -> RiccatiCoupling:
    """Coupling gain threshold of the Riccati design on a graph with algebraic connectivity ``lam2``.

    Derivation (Li et al. 2010 reduce consensus to the stability of ``A - c lam_i B K``,
    ``i = 2..n``; Zhang, Lewis & Das 2011 use the Riccati gain).  With ``S`` the
    stabilising CARE solution, ``A^T S + S A - S B R^{-1} B^T S + Q = 0`` and
    ``K = R^{-1} B^T S``; for a real ``sigma``::

        (A - sigma B K)^T S + S (A - sigma B K) = -Q + (1 - 2 sigma) S B R^{-1} B^T S,

    which is ``<= -Q < 0`` for every ``sigma >= 1/2`` (``Q > 0``; for ``Q >= 0`` with
    ``(A, Q^{1/2})`` observable, LaSalle gives the same).  So ``V = x^T S x`` proves every
    mode ``A - c lam_i B K`` stable as soon as ``c lam_2 >= 1/2``: **``c >= 1 / (2 lam_2)``
    is sufficient** on an undirected connected graph (every ``lam_i >= lam_2``).  It is
    not necessary: the exact threshold is ``c > sigma_low / lam_2`` with ``sigma_low <= 1/2``
    the lower end of the stabilising interval of ``A - sigma B K``
    (:func:`helpers.lqr.gain_interval`; its upper end is ``inf`` for LQR).
    """
    # helpers.lqr still carries chapter 5's widgets (issue 12, transitional): imported here so
    # that importing this algorithm module alone pulls in no UI package
    from .lqr import gain_interval, lqr

    lam2 = check_scalar("lam2", lam2, low=0.0, low_open=True)
    K, S, _ = lqr(A, B, Q, R)
    A_ = as_matrix("A", A, square=True)
    B_ = as_matrix("B", B, shape=(A_.shape[0], None))
    lo, _hi = gain_interval(A_, B_, K, discrete=False)
    return RiccatiCoupling(K=K, S=S, lam2=lam2, c_sufficient=1.0 / (2.0 * lam2),
                           sigma_low=lo, c_exact=lo / lam2)


def disagreement_abscissa(A, B, K, lams, c: float) -> np.ndarray:
    """``max Re eig(A - c lam_i B K)`` for each ``lam_i`` in ``lams`` (Li et al. 2010's
    decomposition): the disagreement decays iff all are ``< 0``."""
    A = as_matrix("A", A, square=True)
    B = as_matrix("B", B, shape=(A.shape[0], None))
    K = as_matrix("K", K, shape=(B.shape[1], A.shape[0]))
    c = check_scalar("c", c, low=0.0)
    lams = np.atleast_1d(np.asarray(lams, float))
    M = A[None] - c * lams[:, None, None] * (B @ K)[None]
    return np.linalg.eigvals(M).real.max(axis=1)


def linear_agents(Ag, A, B, K, c: float, X0, T: float, num: int = 201) -> Trajectory:
    """``xdot_i = A x_i - c B K sum_j a_ij (x_i - x_j)`` for every agent, exactly.

    The stacked state (agent-major) obeys ``xdot = (I_n kron A - c L kron B K) x``,
    solved with :func:`lti_trajectory` (sparse Kronecker product for large ``n``).
    ``X0`` is ``(n, p)`` (one row per agent); the result ``x`` is ``(num, n, p)``.
    On consensus every agent approaches ``expm(A t) (w^T X0)`` (Li et al. 2010).
    """
    Ag = graphs.adjacency(Ag, name="Ag")
    n = Ag.shape[0]
    A = as_matrix("A", A, square=True)
    p = A.shape[0]
    B = as_matrix("B", B, shape=(p, None))
    K = as_matrix("K", K, shape=(B.shape[1], p))
    c = check_scalar("c", c, low=0.0)
    X0 = as_matrix("X0", X0, shape=(n, p))
    t = _times(T, num)
    L = graphs.sparse_laplacian(Ag)
    M = scipy.sparse.kron(scipy.sparse.identity(n), A) - c * scipy.sparse.kron(L, B @ K)
    z = lti_trajectory(M.tocsr(), X0.reshape(-1), t)
    return Trajectory(t, z.reshape(t.size, n, p))


def agreement_trajectory(Ag, A, X0, t) -> np.ndarray:
    """``expm(A t) (w^T X0)``: the trajectory every agent approaches, ``(len(t), p)``."""
    w = graphs.left_perron_vector(Ag)
    A = as_matrix("A", A, square=True)
    xbar = w @ as_matrix("X0", X0, shape=(w.size, A.shape[0]))
    t = np.asarray(t, float)
    h = t[1] - t[0] if t.size > 1 else 0.0
    return lti_trajectory(A, xbar, t) if t.size > 1 and h > 0 else xbar[None]
