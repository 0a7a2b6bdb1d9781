"""Chapter 8 (empty in the seed): graphs for multi-agent control.

Built from F. Bullo, *Lectures on Network Systems*, ed. 1.6 (2022), ch. 3 (graphs and
digraphs, connectivity), ch. 4 (adjacency matrix, §4.5 spectral graph theory) and ch. 6
(the Laplacian matrix, §6.3 algebraic connectivity); M. Mesbahi and M. Egerstedt, *Graph
Theoretic Methods in Multiagent Networks* (Princeton, 2010), ch. 2; and R. Olfati-Saber,
J. A. Fax and R. M. Murray, "Consensus and cooperation in networked multi-agent systems",
Proc. IEEE 95(1), 2007, §II.

Conventions (one meaning per symbol, used in :mod:`helpers.consensus` too):

* ``A`` is the weighted adjacency matrix, ``a_ij >= 0``, zero diagonal (no self-loops).
  ``a_ij > 0`` means **agent i receives x_j** (information flows j -> i); the consensus
  protocol is ``xdot_i = sum_j a_ij (x_j - x_i)``.  An undirected graph has ``A = A^T``.
* ``D = diag(A 1)`` (in-degree: the weight of what agent i receives) and the Laplacian
  ``L = D - A``, so ``L 1 = 0`` for every graph.  networkx, given ``DiGraph`` edges
  ``i -> j`` for ``a_ij > 0``, builds the same ``L`` (it calls our in-degree the out-degree
  of ``i``); Bullo writes the same matrix with the same edge orientation.
* Eigenvalues of a symmetric ``L``: ``0 = lam_1 <= lam_2 <= ... <= lam_n = lam_max``;
  ``lam_2`` is the algebraic connectivity (Fiedler value), positive iff connected.
* A *root* of a digraph is a node from which information reaches every node; the digraph
  has a (rooted, directed) spanning tree iff it has a root; then 0 is a simple eigenvalue of
  ``L`` and the left eigenvector ``w^T L = 0``, ``w >= 0``, ``1^T w = 1`` is positive exactly
  on the roots.

Only numpy and scipy are imported (no plotting).
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.csgraph

from .validation import check_instance
from .validation import as_matrix, check_int, check_scalar

#: The standard families :func:`standard_graph` builds, in the widgets' order.
FAMILIES = ("path", "cycle", "star", "complete", "grid", "random")

# ----------------------------------------------------------------------------------------
# 1. Matrices
# ----------------------------------------------------------------------------------------


def adjacency(A, *, directed: bool = True, name: str = "A") -> np.ndarray:
    """Validated weighted adjacency matrix (a float copy).

    Parameters
    ----------
    A : array_like, (n, n)
        ``a_ij >= 0`` is the weight with which agent ``i`` uses ``x_j``; zero diagonal.
    directed : bool
        ``False`` requires ``A = A^T`` (an undirected graph).
    name : str
        Argument name for the messages.

    Raises
    ------
    ValueError
        Not square, non-finite, a negative weight, a self-loop, or (``directed=False``)
        not symmetric.
    """
    try:
        A = np.asarray(A, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a numeric matrix, got {type(A).__name__} {A!r:.40}") from None
    A = as_matrix(name, A, square=True)
    if np.any(A < 0):
        i, j = np.argwhere(A < 0)[0]
        raise ValueError(f"{name}: weights must be >= 0, got {name}[{i},{j}] = {A[i, j]:g}")
    if np.any(np.diag(A) != 0):
        i = int(np.flatnonzero(np.diag(A))[0])
        raise ValueError(f"{name}: must have a zero diagonal (no self-loops), got {name}[{i},{i}] = {A[i, i]:g}")
    if not directed:
        asym = float(np.max(np.abs(A - A.T)))
        if asym > 1e-12 * max(1.0, float(np.max(A))):
            raise ValueError(f"{name}: must be symmetric for an undirected graph "
                             f"(max |{name} - {name}^T| = {asym:.3g})")
        A = 0.5 * (A + A.T)
    return A.copy()


def is_symmetric(A) -> bool:
    """``True`` when the (validated) adjacency is symmetric, i.e. the graph is undirected."""
    A = adjacency(A)
    return bool(np.max(np.abs(A - A.T)) <= 1e-12 * max(1.0, float(np.max(A))))


def degree_matrix(A) -> np.ndarray:
    """``D = diag(A 1)``: the (in-)degree matrix, ``d_i = sum_j a_ij``."""
    A = adjacency(A)
    return np.diag(A.sum(axis=1))


def laplacian(A, *, directed: bool = True) -> np.ndarray:
    """Laplacian ``L = D - A`` (Bullo §6.1; Olfati-Saber, Fax & Murray 2007, §II).

    ``L 1 = 0``; for an undirected graph ``L = L^T >= 0`` and
    ``x^T L x = 1/2 sum_ij a_ij (x_i - x_j)^2``.
    """
    A = adjacency(A, directed=directed)
    return np.diag(A.sum(axis=1)) - A


def sparse_laplacian(A) -> scipy.sparse.csr_matrix:
    """:func:`laplacian` as a CSR matrix (for the simulations on large sparse graphs)."""
    return scipy.sparse.csr_matrix(laplacian(A))


def incidence_matrix(A) -> tuple[np.ndarray, np.ndarray]:
    """Oriented incidence matrix ``E`` (n x m) and edge weights ``w`` of an undirected graph.

    Edge ``k`` joins ``i < j`` with ``E[i, k] = 1``, ``E[j, k] = -1``; then
    ``L = E diag(w) E^T`` (Bullo ch. 9; Mesbahi & Egerstedt §2.3).
    """
    A = adjacency(A, directed=False)
    i, j = np.nonzero(np.triu(A, 1))
    n, m = A.shape[0], i.size
    E = np.zeros((n, m))
    E[i, np.arange(m)] = 1.0
    E[j, np.arange(m)] = -1.0
    return E, A[i, j]


def from_edges(n: int, edges, weights=None, *, directed: bool = False) -> np.ndarray:
    """Adjacency from a list of edges ``(i, j)``.

    Undirected: ``a_ij = a_ji = w``.  Directed: ``(i, j)`` means *i receives from j*,
    ``a_ij = w`` (the protocol's orientation, see the module docstring).
    """
    n = check_int("n", n, low=1)
    edges = np.asarray(edges, dtype=int).reshape(-1, 2)
    w = np.ones(len(edges)) if weights is None else np.asarray(weights, dtype=float).reshape(-1)
    if w.size != len(edges):
        raise ValueError(f"weights: must have one entry per edge ({len(edges)}), got {w.size}")
    if edges.size and (edges.min() < 0 or edges.max() >= n):
        raise ValueError(f"edges: node indices must be in 0..{n - 1}, got {edges.min()}..{edges.max()}")
    if np.any(edges[:, 0] == edges[:, 1]):
        raise ValueError("edges: self-loops (i, i) are not allowed")
    A = np.zeros((n, n))
    A[edges[:, 0], edges[:, 1]] = w
    if not directed:
        A[edges[:, 1], edges[:, 0]] = w
    return adjacency(A, directed=directed)


# ----------------------------------------------------------------------------------------
# 2. Standard families
# ----------------------------------------------------------------------------------------


def path_graph(n: int) -> np.ndarray:
    """Path ``0 - 1 - ... - (n-1)``."""
    n = check_int("n", n, low=2)
    return from_edges(n, np.c_[np.arange(n - 1), np.arange(1, n)])


def cycle_graph(n: int) -> np.ndarray:
    """Cycle of ``n >= 3`` nodes."""
    n = check_int("n", n, low=3)
    return from_edges(n, np.c_[np.arange(n), (np.arange(n) + 1) % n])


def directed_cycle(n: int) -> np.ndarray:
    """Directed cycle: agent ``i`` receives from ``i + 1 (mod n)`` only."""
    n = check_int("n", n, low=2)
    return from_edges(n, np.c_[np.arange(n), (np.arange(n) + 1) % n], directed=True)


def star_graph(n: int) -> np.ndarray:
    """Star with hub ``0`` and ``n - 1`` leaves."""
    n = check_int("n", n, low=2)
    return from_edges(n, np.c_[np.zeros(n - 1, int), np.arange(1, n)])


def complete_graph(n: int) -> np.ndarray:
    """Complete graph ``K_n``."""
    n = check_int("n", n, low=2)
    return np.ones((n, n)) - np.eye(n)


def grid_graph(rows: int, cols: int) -> np.ndarray:
    """``rows x cols`` grid (4-neighbour lattice); node ``r * cols + c``."""
    rows = check_int("rows", rows, low=1)
    cols = check_int("cols", cols, low=1)
    if rows * cols < 2:
        raise ValueError(f"rows: the grid needs at least 2 nodes, got {rows} x {cols}")
    idx = np.arange(rows * cols).reshape(rows, cols)
    edges = np.r_[np.c_[idx[:, :-1].ravel(), idx[:, 1:].ravel()],
                  np.c_[idx[:-1, :].ravel(), idx[1:, :].ravel()]]
    return from_edges(rows * cols, edges)


def grid_shape(n: int) -> tuple[int, int]:
    """The most square ``rows x cols = n`` with ``rows <= cols`` (a prime ``n`` gives ``1 x n``)."""
    n = check_int("n", n, low=2)
    rows = max(d for d in range(1, int(np.sqrt(n)) + 1) if n % d == 0)
    return rows, n // rows


@dataclass(frozen=True)
class GeometricGraph:
    """A random geometric graph: adjacency and the node positions in the unit square."""

    A: np.ndarray
    positions: np.ndarray
    radius: float


def random_geometric_graph(n: int, radius: float, rng: np.random.Generator) -> GeometricGraph:
    """``n`` points uniform in ``[0, 1]^2``, an edge wherever the distance is ``<= radius``.

    The positions are the first ``2 n`` draws of ``rng`` (``rng.random((n, 2))``), so the
    same generator state gives the same graph as networkx's ``random_geometric_graph``
    fed these positions (its rule is also ``<= radius``).
    """
    n = check_int("n", n, low=2)
    radius = check_scalar("radius", radius, low=0.0, low_open=True)
    check_instance("rng", rng, np.random.Generator, "a numpy.random.Generator")
    pos = rng.random((n, 2))
    d2 = np.sum((pos[:, None, :] - pos[None, :, :]) ** 2, axis=-1)
    A = (d2 <= radius ** 2).astype(float)
    np.fill_diagonal(A, 0.0)
    return GeometricGraph(A=A, positions=pos, radius=radius)


def connectivity_radius(n: int) -> float:
    """``sqrt(4 log n / (pi n))``, i.e. ``pi r^2 n = 4 log n``: the default radius of the
    ``"random"`` family.  Connectivity of a random geometric graph sets in around
    ``pi r^2 n = log n`` (Penrose 1997); at four times that most seeds give a connected graph
    for ``n = 10 ... 30`` (20 of 21 seeds at ``n = 10`` and ``n = 30``), but a draw with an
    isolated node still happens, and is then reported as disconnected."""
    n = check_int("n", n, low=2)
    return float(np.sqrt(4.0 * np.log(n) / (np.pi * n)))


@dataclass(frozen=True)
class Graph:
    """A named graph with positions for drawing."""

    name: str
    A: np.ndarray
    positions: np.ndarray


def _circle(n: int, start: float = np.pi / 2) -> np.ndarray:
    th = start - 2 * np.pi * np.arange(n) / n
    return np.c_[np.cos(th), np.sin(th)]


def standard_graph(name: str, n: int, *, rng: np.random.Generator | None = None,
                   radius: float | None = None) -> Graph:
    """One of :data:`FAMILIES` with ``n`` nodes and drawing positions.

    ``"grid"`` uses :func:`grid_shape` (``n = 12`` gives 3 x 4, a prime ``n`` a 1 x n path);
    ``"random"`` is :func:`random_geometric_graph` (needs ``rng``; ``radius`` defaults to
    :func:`connectivity_radius`).  Positions: path on a line, cycle/star/complete on a
    circle (star hub in the centre), grid on the lattice, random at its points.
    """
    if name not in FAMILIES:
        raise ValueError(f"name: must be one of {FAMILIES}, got {name!r}")
    n = check_int("n", n, low=3 if name == "cycle" else 2)
    if name == "path":
        return Graph(name, path_graph(n), np.c_[np.linspace(-1, 1, n), np.zeros(n)])
    if name == "cycle":
        return Graph(name, cycle_graph(n), _circle(n))
    if name == "star":
        return Graph(name, star_graph(n), np.r_[[[0.0, 0.0]], _circle(n - 1)])
    if name == "complete":
        return Graph(name, complete_graph(n), _circle(n))
    if name == "grid":
        r, c = grid_shape(n)
        rr, cc = np.divmod(np.arange(n), c)
        return Graph(f"grid {r}x{c}", grid_graph(r, c), np.c_[cc, -rr].astype(float))
    if rng is None:
        raise ValueError("rng: the random family needs a numpy.random.Generator")
    g = random_geometric_graph(n, connectivity_radius(n) if radius is None else radius, rng)
    return Graph(name, g.A, g.positions)


# ----------------------------------------------------------------------------------------
# 3. Connectivity, components, spanning trees
# ----------------------------------------------------------------------------------------


def components(A) -> list[list[int]]:
    """Connected components (weakly connected for a digraph), each a sorted node list,
    ordered by their smallest node."""
    A = adjacency(A)
    k, labels = scipy.sparse.csgraph.connected_components(scipy.sparse.csr_matrix(A),
                                                          directed=True, connection="weak")
    comps = [np.flatnonzero(labels == c).tolist() for c in range(k)]
    return sorted(comps, key=lambda c: c[0])


def is_connected(A) -> bool:
    """``True`` when the graph has one (weakly) connected component."""
    return len(components(A)) == 1


def format_components(comps) -> str:
    """``"{0, 1, 2}, {3, 4}"`` (long components abbreviated)."""
    if isinstance(comps, (str, bytes)) or not all(
            not isinstance(c, (str, bytes)) and all(isinstance(i, numbers.Integral) for i in c) for c in comps):
        raise ValueError(f"comps: must be a list of components (sequences of node indices), got {comps!r:.60}")
    def one(c):
        return "{" + (", ".join(map(str, c)) if len(c) <= 6 else
                      f"{c[0]}, {c[1]}, ..., {c[-1]} ({len(c)} nodes)") + "}"
    return ", ".join(one(c) for c in comps)


def check_connected(A, *, name: str = "A") -> np.ndarray:
    """The validated adjacency, or ``ValueError`` naming the components of a disconnected graph."""
    A = adjacency(A, name=name)
    comps = components(A)
    if len(comps) > 1:
        raise ValueError(f"{name}: the graph is disconnected, so no consensus over all agents "
                         f"is possible; {len(comps)} components: {format_components(comps)}")
    return A


def roots(A) -> np.ndarray:
    """Nodes from which information reaches every node (sorted); empty if there are none.

    Information flows ``j -> i`` where ``a_ij > 0``.  The strongly connected components
    that receive nothing from other components are the *source* components; the digraph
    has a spanning tree iff there is exactly one, and its nodes are the roots.  For an
    undirected graph the roots are all nodes when connected, none otherwise.
    """
    A = adjacency(A)
    n = A.shape[0]
    k, lab = scipy.sparse.csgraph.connected_components(scipy.sparse.csr_matrix(A.T),
                                                       directed=True, connection="strong")
    i, j = np.nonzero(A)
    cross = lab[i] != lab[j]
    receives = np.zeros(k, bool)
    receives[lab[i][cross]] = True
    sources = np.flatnonzero(~receives)
    if len(sources) != 1:
        return np.array([], dtype=int)
    return np.flatnonzero(lab == sources[0]) if n else np.array([], dtype=int)


def require_roots(A, consequence: str) -> np.ndarray:
    """The roots of ``A``, or ``ValueError``: naming the components of a disconnected graph,
    else saying that the digraph has no rooted spanning tree and ``consequence``."""
    r = roots(A)
    if r.size == 0:
        check_connected(A)
        raise ValueError(f"A: the digraph has no rooted spanning tree (no node reaches every node), {consequence}")
    return r


def has_spanning_tree(A) -> bool:
    """``True`` iff the digraph contains a rooted (directed) spanning tree."""
    return roots(A).size > 0


@dataclass(frozen=True)
class SpanningTree:
    """A (breadth-first) spanning tree: ``parent[i]`` is the node ``i`` receives from
    (``-1`` at the root); ``edges`` are the pairs ``(i, parent[i])``."""

    root: int
    parent: np.ndarray
    edges: np.ndarray


def spanning_tree(A, root: int | None = None) -> SpanningTree:
    """Breadth-first spanning tree from ``root`` (default: the smallest root).

    Raises ``ValueError`` when the graph has no spanning tree (naming the components of a
    disconnected graph) or ``root`` is not a root.
    """
    A = adjacency(A)
    r = require_roots(A, "so it has no spanning tree")
    if root is None:
        root = int(r[0])
    root = check_int("root", root, low=0, high=A.shape[0] - 1)
    if root not in r:
        raise ValueError(f"root: node {root} does not reach every node; roots are {r.tolist()}")
    # scipy's BFS follows edges p -> q where M[p, q] != 0; information flows j -> i for a_ij.
    _, pred = scipy.sparse.csgraph.breadth_first_order(scipy.sparse.csr_matrix(A.T), root,
                                                       directed=True, return_predecessors=True)
    parent = np.where(pred < 0, -1, pred).astype(int)
    parent[root] = -1
    child = np.flatnonzero(parent >= 0)
    return SpanningTree(root=root, parent=parent, edges=np.c_[child, parent[child]])


def count_spanning_trees(A) -> float:
    """Number of spanning trees of an undirected (weighted: sum of weight products) graph by
    Kirchhoff's matrix-tree theorem: any cofactor of ``L`` (here ``det L[1:, 1:]``).

    Closed forms: path 1, star 1, cycle ``n``, complete ``n^(n-2)`` (Cayley).
    """
    L = laplacian(A, directed=False)
    return float(np.linalg.det(L[1:, 1:])) if L.shape[0] > 1 else 1.0


# ----------------------------------------------------------------------------------------
# 4. Spectra
# ----------------------------------------------------------------------------------------


def laplacian_spectrum(A) -> np.ndarray:
    """Ascending eigenvalues of the Laplacian of an undirected graph (``eigvalsh``)."""
    L = laplacian(A, directed=False)
    lam = np.linalg.eigvalsh(L)
    return np.where(np.abs(lam) < 1e-12 * max(1.0, float(lam[-1])), 0.0, lam)


def algebraic_connectivity(A) -> float:
    """``lam_2`` of an undirected graph (Fiedler 1973; Bullo §6.3): ``> 0`` iff connected.

    ``lam_2 = min { x^T L x / x^T x : x != 0, 1^T x = 0 }`` is the decay rate of the
    disagreement of ``xdot = -L x``.
    """
    lam = laplacian_spectrum(A)
    return float(lam[1]) if lam.size > 1 else 0.0


def lambda_max(A) -> float:
    """Largest Laplacian eigenvalue of an undirected graph; ``<= 2 max_i d_i``
    (Anderson & Morley 1985), ``>= max_i d_i + 1`` when there is an edge."""
    return float(laplacian_spectrum(A)[-1])


def fiedler_vector(A) -> np.ndarray:
    """Unit eigenvector of ``lam_2`` (sign fixed so that its first nonzero entry is negative);
    its sign pattern splits the graph into two well-connected halves."""
    L = laplacian(A, directed=False)
    lam, V = np.linalg.eigh(L)
    v = V[:, 1]
    nz = np.flatnonzero(np.abs(v) > 1e-12)
    return -v if nz.size and v[nz[0]] > 0 else v


def max_degree(A) -> float:
    """``Delta = max_i sum_j a_ij`` (the largest in-degree)."""
    A = adjacency(A)
    return float(A.sum(axis=1).max())


def left_perron_vector(A) -> np.ndarray:
    """Left null vector of ``L``: ``w^T L = 0``, ``w >= 0``, ``1^T w = 1``.

    Exists and is unique iff the digraph has a spanning tree; then ``w_i > 0`` exactly at
    the roots, and ``xdot = -L x`` converges to ``(w^T x(0)) 1`` (Olfati-Saber, Fax &
    Murray 2007, §II; Bullo ch. 7).  ``w`` is also the left Perron vector of the
    Perron matrix ``I - eps L``.  For a balanced digraph (``1^T L = 0``) ``w = 1/n``.
    """
    A = adjacency(A)
    r = require_roots(A, "so 0 is not a simple eigenvalue of L and there is no unique consensus value")
    L = np.diag(A.sum(axis=1)) - A
    # Only the roots carry weight; on them L restricted is irreducible and w solves
    # w_r^T L_rr = 0 (the roots receive only from roots).
    Lr = L[np.ix_(r, r)]
    if r.size == 1:
        wr = np.ones(1)
    else:
        ns = scipy.linalg.null_space(Lr.T)
        wr = ns[:, 0]
        wr = wr / wr.sum()
    w = np.zeros(A.shape[0])
    w[r] = np.clip(wr, 0.0, None)
    return w / w.sum()


# ----------------------------------------------------------------------------------------
# 5. Closed forms
# ----------------------------------------------------------------------------------------


def closed_form_spectrum(name: str, n: int) -> np.ndarray:
    """Ascending Laplacian eigenvalues of a standard family in closed form.

    * path ``P_n``: ``2 (1 - cos(pi k / n))``, ``k = 0..n-1`` (``lam_2 = 2(1 - cos(pi/n))``);
    * cycle ``C_n``: ``2 (1 - cos(2 pi k / n))`` (``lam_2 = 2(1 - cos(2 pi/n))``);
    * star ``S_n``: ``0, 1 (n - 2 times), n`` (``lam_2 = 1`` for ``n >= 3``);
    * complete ``K_n``: ``0, n (n - 1 times)``;
    * grid ``r x c`` (as :func:`grid_shape`): all sums ``mu_i + nu_j`` of the path spectra
      of ``P_r`` and ``P_c`` (Cartesian product; Mesbahi & Egerstedt §2.4).
    """
    n = check_int("n", n, low=2)
    k = np.arange(n)
    if name == "path":
        lam = 2 * (1 - np.cos(np.pi * k / n))
    elif name == "cycle":
        lam = 2 * (1 - np.cos(2 * np.pi * k / n))
    elif name == "star":
        lam = np.r_[0.0, np.ones(n - 2), float(n)]
    elif name == "complete":
        lam = np.r_[0.0, np.full(n - 1, float(n))]
    elif name == "grid":
        r, c = grid_shape(n)
        mu = 2 * (1 - np.cos(np.pi * np.arange(r) / r))
        nu = 2 * (1 - np.cos(np.pi * np.arange(c) / c))
        lam = (mu[:, None] + nu[None, :]).ravel()
    else:
        raise ValueError(f"name: closed forms exist for path, cycle, star, complete, grid; got {name!r}")
    return np.sort(lam)
