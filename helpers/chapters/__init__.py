"""Presentation modules: one per notebook, ``ch<notebook stem>.py``.

Each holds its chapter's scenarios, figure builders, views and widgets (``WIDGETS``) and exercises
(``EXERCISES``); the algorithms it calls live in the flat topic modules of :mod:`helpers`. The
chapters are listed in :mod:`helpers.manifest`.
"""

import numpy as _np


def _show(v, digits: int) -> str:
    """A value (scalar or array) in a few significant digits, the same on every machine."""
    a = _np.asarray(v)
    if a.dtype == bool:
        return str(a.tolist()) if a.ndim else str(bool(a))
    flat = a.ravel()
    def one(x):
        def real(r):
            r = 0.0 if abs(r) <= 1e-10 else float(r)    # round-off zero (as tests/nbval_sanitize.cfg), and no "-0"
            return f"{r + 0.0:.{digits}g}"
        if _np.iscomplexobj(x):
            im = real(x.imag)
            return f"{real(x.real)}{'' if im.startswith('-') else '+'}{im}j"
        return real(x)
    if a.ndim == 0:
        return one(a[()])
    if flat.size <= 4:
        shown = ", ".join(one(x) for x in flat)
    else:
        shown = f"{one(flat[0])}, {one(flat[1])}, ..., {one(flat[-1])}"
    return f"[{shown}]" + (f" ({a.size} values)" if a.size > 4 else "")


def side_by_side(rows, *, digits: int = 6, header=("quantity", "computed", "reference", "max |difference|")) -> str:
    """An aligned table of computed values beside their references, the difference and a verdict.

    Parameters
    ----------
    rows : iterable of (label, computed, reference, tol) or (label, computed, reference, tol, relative)
        ``computed`` and ``reference`` are scalars or arrays of the same shape.  ``tol = 0`` asks for
        exact equality; otherwise the largest difference must be below ``tol`` (relative to the
        largest ``|reference|`` if ``relative``).  A difference below ``tol`` is printed as the bound
        ``< tol`` and an exact one as ``0``: their digits are round-off, and depend on the machine.
    digits : int
        Significant digits of the printed values (of an array longer than 4: its first two and its last entry).

    Returns
    -------
    str
        One line per row (the values, the difference, ``agree`` or ``differ``) under a header.
    """
    table = []
    for row in rows:
        label, computed, reference, tol, *rest = row
        relative = bool(rest[0]) if rest else False
        c, r = _np.asarray(computed), _np.asarray(reference)
        if c.shape != r.shape:
            raise ValueError(f"{label}: computed has shape {c.shape}, reference {r.shape}")
        d = float(_np.max(_np.abs(c.astype(complex) - r.astype(complex)))) if c.size else 0.0
        if relative and d > 0:
            d /= max(float(_np.max(_np.abs(r))), _np.finfo(float).tiny)
        kind = "rel. " if relative else ""
        if tol == 0:
            ok, diff = d == 0.0, "0" if d == 0.0 else f"{kind}{d:.3g} (not exact)"
        else:
            ok = d < tol
            diff = f"{kind}< {tol:.0e}" if ok else f"{kind}{d:.3g} (> {tol:.0e})"
        table.append((str(label), _show(c, digits), _show(r, digits), diff, "agree" if ok else "differ"))
    widths = [max(len(h), *(len(t[k]) for t in table)) for k, h in enumerate(header)]
    line = lambda cells: "  ".join(s.ljust(w) for s, w in zip(cells, widths)).rstrip()
    widths.append(len("verdict"))
    return "\n".join(line(cells) for cells in [(*header, "verdict")] + table)
