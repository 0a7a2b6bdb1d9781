"""Argument checks shared by every helper module.

Each check either returns the argument converted to a float ``ndarray`` or raises
``ValueError`` whose message starts with the argument's name and states the violated
condition, e.g. ``"Q: must be symmetric (max |Q - Q^T| = 0.5)"``.  Helpers never
return silent NaNs: non-finite input is rejected here.
"""

from __future__ import annotations

import numbers
import warnings

import numpy as np


def _floats(name: str, value) -> np.ndarray:
    """``np.asarray(value, dtype=float)``, or a ``ValueError`` naming the argument when ``value`` is
    not real-numeric (a string, ``None``, a ragged list, a complex number, an object)."""
    if isinstance(value, np.ndarray) and value.dtype.kind in "fiub":
        return np.asarray(value, dtype=float)                     # the hot path: no copy for floats
    if value is None or isinstance(value, (str, bytes)):
        raise ValueError(f"{name}: must be numeric (an array of real numbers), got {_short(value)}")
    try:
        raw = np.asarray(value)
        if raw.dtype.kind == "c":
            raise ValueError(f"{name}: must be real, got complex entries")
        return np.asarray(raw, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        if str(exc).startswith(f"{name}: "):
            raise
        raise ValueError(f"{name}: must be numeric (an array of real numbers), got {_short(value)}") from None


def _short(value, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "..."


def as_array(name: str, value, *, finite: bool = False) -> np.ndarray:
    """Return ``value`` as a float ``ndarray`` of any shape (a scalar gives a 0-D array).

    For arguments that are elementwise (a time grid, a membership grade, an angle): a value that
    is not real-numeric raises ``ValueError("<name>: must be numeric ...")`` instead of numpy's
    anonymous "could not convert string to float". ``finite=True`` also rejects NaN and inf.
    """
    arr = _floats(name, value)
    if finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: must be finite (contains NaN or inf)")
    return arr


def as_complex(name: str, value) -> np.ndarray:
    """Return ``value`` as a complex ``ndarray`` of any shape (poles, zeros, points of the s- or
    z-plane), or ``ValueError("<name>: must be numeric ...")`` instead of Python's anonymous
    "complex() arg is a malformed string"."""
    if isinstance(value, np.ndarray) and value.dtype.kind in "fiubc":
        return np.asarray(value, dtype=complex)                   # the hot path
    if value is None or isinstance(value, (str, bytes)):
        raise ValueError(f"{name}: must be numeric (an array of real or complex numbers), got {_short(value)}")
    try:
        return np.asarray(value, dtype=complex)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name}: must be numeric (an array of real or complex numbers), got {_short(value)}") from None


def check_instance(name: str, value, cls, what: str):
    """Return ``value`` if it is a ``cls``, else ``ValueError("<name>: must be <what>, got <type>")``:
    for object arguments (a controller, a design, a model, a Generator)."""
    if not isinstance(value, cls):
        raise ValueError(f"{name}: must be {what}, got {type(value).__name__}")
    return value


def check_callable(name: str, value, how: str = ""):
    """Return ``value`` if it is callable, else ``ValueError("<name>: must be callable<how>, got <type>")``
    (``how`` says how it is called, e.g. ``" as T(a, b) on arrays of grades"``)."""
    if not callable(value):
        raise ValueError(f"{name}: must be callable{how}, got {type(value).__name__}")
    return value


def as_matrix(name: str, value, *, shape=None, square: bool = False) -> np.ndarray:
    """Return ``value`` as a finite 2-D float array, checking its shape.

    Parameters
    ----------
    name : str
        Argument name used in the error message.
    value : array_like
        The matrix.
    shape : tuple of (int or None), optional
        Required shape; ``None`` entries are free.
    square : bool
        Require a square matrix.

    A value that is not numeric (``"abc"``, ``None``, ``[[1, "x"]]``, a complex matrix) raises
    ``ValueError("<name>: must be numeric ...")``, not numpy's anonymous conversion error.
    """
    arr = _floats(name, value)
    if arr.ndim != 2:
        raise ValueError(f"{name}: must be a 2-D matrix, got {arr.ndim}-D with shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name}: must not be empty, got shape {arr.shape}")
    if square and arr.shape[0] != arr.shape[1]:
        raise ValueError(f"{name}: must be square, got shape {arr.shape}")
    if shape is not None:
        for axis, (got, want) in enumerate(zip(arr.shape, shape)):
            if want is not None and got != want:
                raise ValueError(f"{name}: must have shape {tuple(shape)} "
                                 f"(axis {axis} of size {want}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: must be finite (contains NaN or inf)")
    return arr


def as_vector(name: str, value, *, size: int | None = None) -> np.ndarray:
    """Return ``value`` as a finite 1-D float array (a column vector of the seed).

    A ``(n, 1)`` or ``(1, n)`` array is accepted and flattened. A non-numeric value raises
    ``ValueError("<name>: must be numeric ...")``.
    """
    arr = _floats(name, value)
    if arr.ndim == 2 and 1 in arr.shape:
        arr = arr.reshape(-1)
    if arr.ndim != 1:
        raise ValueError(f"{name}: must be a vector, got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name}: must not be empty")
    if size is not None and arr.size != size:
        raise ValueError(f"{name}: must have {size} entries, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: must be finite (contains NaN or inf)")
    return arr


def check_symmetric(name: str, value, *, rtol: float = 1e-10) -> np.ndarray:
    """Return ``value`` as a square matrix after checking ``|A - A^T| <= rtol * max(1, |A|)``."""
    arr = as_matrix(name, value, square=True)
    asym = float(np.max(np.abs(arr - arr.T)))
    scale = max(1.0, float(np.max(np.abs(arr))))
    if asym > rtol * scale:
        raise ValueError(f"{name}: must be symmetric (max |{name} - {name}^T| = {asym:.3g})")
    return arr


def check_definite(name: str, value, *, strict: bool = True, rtol: float = 1e-12) -> np.ndarray:
    """Return a symmetric matrix after checking it is positive (semi)definite.

    ``strict=True`` requires every eigenvalue ``> rtol * max|eig|``; ``strict=False``
    allows eigenvalues down to ``-rtol * max|eig|`` (positive semidefinite).
    """
    arr = check_symmetric(name, value)
    eig = np.linalg.eigvalsh((arr + arr.T) / 2)
    scale = max(float(np.max(np.abs(eig))), np.finfo(float).tiny)
    if strict and eig[0] <= rtol * scale:
        raise ValueError(f"{name}: must be positive definite (smallest eigenvalue {eig[0]:.3g})")
    if not strict and eig[0] < -rtol * scale:
        raise ValueError(f"{name}: must be positive semidefinite (smallest eigenvalue {eig[0]:.3g})")
    return arr


def check_nonsingular(name: str, value, *, max_cond: float = 1e12) -> np.ndarray:
    """Return a square matrix after checking its 2-norm condition number is below ``max_cond``."""
    arr = as_matrix(name, value, square=True)
    cond = np.linalg.cond(arr)
    if not np.isfinite(cond) or cond > max_cond:
        raise ValueError(f"{name}: must be nonsingular (condition number {cond:.3g} > {max_cond:.0e})")
    return arr


def check_int(name: str, value, *, low: int | None = None, high: int | None = None) -> int:
    """Return ``value`` as an ``int`` after checking ``low <= value <= high``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name}: must be an integer, got {value!r}")
    value = int(value)
    if low is not None and value < low:
        raise ValueError(f"{name}: must be >= {low}, got {value}")
    if high is not None and value > high:
        raise ValueError(f"{name}: must be <= {high}, got {value}")
    return value


def check_scalar(name: str, value, *, low: float | None = None, high: float | None = None,
                 low_open: bool = False, high_open: bool = False) -> float:
    """Return ``value`` as a finite ``float`` inside the given (open or closed) interval."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name}: must be a real number, got {value!r}")
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"{name}: must be finite, got {value}")
    if low is not None and (value <= low if low_open else value < low):
        raise ValueError(f"{name}: must be {'>' if low_open else '>='} {low}, got {value}")
    if high is not None and (value >= high if high_open else value > high):
        raise ValueError(f"{name}: must be {'<' if high_open else '<='} {high}, got {value}")
    return value


#: The remedy a failed covariance factorization suggests.
COVARIANCE_HINT = ("check that it is a valid covariance (symmetric, positive definite), e.g. use the Joseph-form "
                   "update or add a small multiple of the identity")


def cholesky(name: str, M, *, hint: str = "pass a valid covariance (symmetric, positive definite)") -> np.ndarray:
    """Lower Cholesky factor ``L`` (``M = L L^T``), or a ``ValueError`` naming the matrix.

    A bare ``LinAlgError`` says neither which matrix failed nor what to do; this message
    gives the name, the smallest eigenvalue and ``hint``.
    """
    M = _floats(name, M)
    if M.ndim != 2 or M.shape[0] != M.shape[1] or M.size == 0:
        raise ValueError(f"{name}: must be a non-empty square matrix, got shape {M.shape}")
    try:
        return np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        eig = np.linalg.eigvalsh((M + M.T) / 2)
        raise ValueError(f"{name}: Cholesky factorization failed because the matrix is not positive "
                         f"definite (smallest eigenvalue {eig[0]:.3g}); {hint}") from None


def check_covariance(name: str, value, size: int | None = None, *, strict: bool = True,
                     fast: bool = False) -> np.ndarray:
    """A symmetric positive definite (``strict``) or semidefinite ``size x size`` matrix, else ``ValueError``.

    The one covariance (and weight) check of the project. ``fast=True`` first tries a Cholesky
    factorization of a symmetric matrix and accepts it when that succeeds (a hot path, e.g. a UKF
    step); only when it fails is the eigenvalue test of :func:`check_definite` run, so the error
    message is the same.
    """
    if fast:
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):        # not numeric: as_matrix below says so, naming it
            arr = np.empty(0)
        if (arr.ndim == 2 and arr.shape[0] == arr.shape[1] and arr.size and (size is None or arr.shape[0] == size)
                and np.isfinite(arr).all()):
            scale = max(1.0, float(np.abs(arr).max()))
            if float(np.abs(arr - arr.T).max()) <= 1e-10 * scale:
                try:
                    np.linalg.cholesky(arr)
                    return arr
                except np.linalg.LinAlgError:
                    pass
    arr = as_matrix(name, value, square=True)
    if size is not None and arr.shape[0] != size:
        raise ValueError(f"{name}: must have shape ({size}, {size}), got {arr.shape}")
    return check_definite(name, arr, strict=strict)


# --- definiteness of the matrices a recursion produces ----------------------------------------------

class DefinitenessWarning(UserWarning):
    """A recursion produced a covariance or cost-to-go matrix that is no longer symmetric positive
    semidefinite. The message starts with the matrix's name, gives the first step where it happened,
    the smallest eigenvalue there and the remedy."""


#: Tolerances of :func:`first_indefinite`, relative to the diagonal scaling: the smallest eigenvalue
#: of ``D^-1 P D^-1`` may be this negative (rounding of a singular ``P``) ...
INDEFINITE_RTOL = 1e-9
#: A negative eigenvalue of ``P`` no larger than ``ROUNDING_FLOOR * n * eps * max|eig(P)|`` is
#: rounding of a singular semidefinite matrix, not a loss of definiteness.
ROUNDING_FLOOR = 64
#: ... and ``|P_ij - P_ji| / sqrt(P_ii P_jj)`` this large (a symmetrized update gives 0, an
#: unsymmetrized one on a well-conditioned problem 1e-13).
ASYMMETRY_RTOL = 1e-6


def first_indefinite(Ps, *, rtol: float = INDEFINITE_RTOL, sym_rtol: float = ASYMMETRY_RTOL):
    """Where a stack of covariances ``Ps`` (``(N, n, n)`` or one matrix) stops being valid, or ``None``.

    The test is invariant to the scaling of the states (a constant-acceleration model mixes variances
    of 1e-12 and 1e2): with ``D = diag(P)^(1/2)`` it looks at ``D^-1 P D^-1``, whose eigenvalues have
    the signs of those of ``P`` (congruence). ``P[k]`` is **indefinite** when that matrix has an
    eigenvalue below ``-rtol`` and the negative eigenvalue of ``P`` is above the rounding level of
    its norm (``ROUNDING_FLOOR * n * eps * max|eig|``: a singular semidefinite matrix computed in
    double precision is not flagged), a diagonal entry of ``P`` is negative, or an entry is NaN/inf; it is
    **asymmetric** when ``max |P_ij - P_ji| / sqrt(P_ii P_jj) > sym_rtol``. Cost: one vectorized pass
    and one batched Cholesky of the stack when every matrix passes (a few percent of a filter loop);
    the eigenvalues are computed only when that fails.

    Returns
    -------
    None, or a tuple ``(k_asym, asymmetry, k_indef, min_eig)``: the first asymmetric step and its
    relative asymmetry, the first indefinite step and the smallest eigenvalue of ``P`` there (each
    pair ``(None, 0.0)`` when it does not happen).
    """
    P = np.asarray(Ps, dtype=float)
    if P.ndim == 2:
        P = P[None]
    n = P.shape[-1]
    d = np.diagonal(P, axis1=1, axis2=2)
    finite = np.isfinite(P).all(axis=(1, 2))
    scale = np.sqrt(np.where(d > 0, d, 1.0))
    with np.errstate(invalid="ignore", over="ignore"):
        S = P / (scale[:, :, None] * scale[:, None, :])
        asym = np.abs(S - S.swapaxes(1, 2)).max(axis=(1, 2))
    indef = ~finite | (d < 0).any(axis=1)
    asymmetric = finite & ~(asym <= sym_rtol)
    S = 0.5 * (S + S.swapaxes(1, 2))
    checked = False
    if not indef.any():
        try:
            np.linalg.cholesky(S + rtol * np.eye(n))
            checked = True
        except np.linalg.LinAlgError:
            pass
    if not checked:
        ok = ~indef
        eig = np.full(P.shape[0], np.inf)
        eig[ok] = np.linalg.eigvalsh(S[ok])[:, 0]
        cand = np.flatnonzero(eig < -rtol)
        if cand.size:
            # ... unless the negative eigenvalue of P is at the rounding level of its norm: a singular
            # semidefinite matrix (a cost-to-go with Q = 0) computed in double precision
            Pc = 0.5 * (P[cand] + P[cand].swapaxes(1, 2))
            lam = np.linalg.eigvalsh(Pc)
            floor = ROUNDING_FLOOR * n * np.finfo(float).eps * np.abs(lam).max(axis=1)
            indef[cand[lam[:, 0] < -floor]] = True
    if not (indef.any() or asymmetric.any()):
        return None
    k_asym = int(np.argmax(asymmetric)) if asymmetric.any() else None
    k_indef = int(np.argmax(indef)) if indef.any() else None
    min_eig = 0.0
    if k_indef is not None:
        Pk = P[k_indef]
        min_eig = float(np.linalg.eigvalsh(0.5 * (Pk + Pk.T))[0]) if finite[k_indef] else float("nan")
    return k_asym, (float(asym[k_asym]) if k_asym is not None else 0.0), k_indef, min_eig


def warn_if_indefinite(name: str, Ps, *, what: str, remedy: str, step=lambda k: k,
                       rtol: float = INDEFINITE_RTOL, sym_rtol: float = ASYMMETRY_RTOL,
                       stacklevel: int = 3) -> int | None:
    """Warn (:class:`DefinitenessWarning`) at the first step where a recursion's matrix lost symmetry
    or positive semidefiniteness (:func:`first_indefinite`); return that index (or ``None``).

    ``what`` names the recursion (e.g. ``"the gain-form update (10.30)"``), ``remedy`` says what to
    do, ``step(k)`` maps the index in ``Ps`` to the step number the caller's user sees (``step=None``
    for a single update: the message then says "in this update").
    """
    found = first_indefinite(Ps, rtol=rtol, sym_rtol=sym_rtol)
    if found is None:
        return None
    k_asym, asym, k_indef, eig = found
    at = (lambda k: "in this update") if step is None else (lambda k: f"at step {step(k)}")
    parts = []
    if k_asym is not None:
        parts.append(f"symmetry {at(k_asym)} (relative asymmetry {asym:.2g})")
    if k_indef is not None:
        parts.append(f"positive semidefiniteness {at(k_indef)} ("
                     + ("it contains NaN or inf" if not np.isfinite(eig) else f"smallest eigenvalue {eig:.3g}")
                     + ")")
    first = min(k for k in (k_asym, k_indef) if k is not None)
    tail = "" if step is None else f"; the matrices from step {step(first)} on are not valid"
    warnings.warn(f"{name}: {what} lost {' and '.join(parts)}{tail}; {remedy}", DefinitenessWarning,
                  stacklevel=stacklevel)
    return first
