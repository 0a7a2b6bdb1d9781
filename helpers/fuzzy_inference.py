"""Chapter 12.2, *Fuzzy Control System*: a Mamdani inference engine in MATLAB's conventions.

Python counterpart of the Fuzzy Logic Toolbox calls the seed uses (``mamfis``, ``addRule``,
``evalfis``, ``gensurf``, ``defuzz``):

* :class:`MamdaniFIS` holds named input / output :class:`Variable` objects with ranges and
  named membership functions (:class:`MF`, any type of :data:`helpers.fuzzy_sets.MF_FUNCTIONS`)
  and :class:`Rule` objects parsed from MATLAB's text form::

      "if torque_frequency is fine and torque_amplitude is fine then vibration_likelihood is very_likely"

  with ``and``, ``or``, ``not``, ``is not``, parentheses and a trailing weight ``(0.5)``.
  :func:`parse_rule` is a tokenizer plus recursive-descent parser (no ``eval``/``exec``);
  every error is a ``ValueError`` naming the offending token and its character position.
* The methods are configurable, with ``mamfis`` defaults: AND ``min``, OR ``max``,
  implication ``min``, aggregation ``max``, defuzzification ``centroid`` on a
  ``num_points = 101`` sample of each output range.
* :meth:`MamdaniFIS.evalfis` evaluates one point or an ``(N, n_inputs)`` batch in one
  vectorized pass.  As in MATLAB, an input outside its range triggers a warning (the value is
  used as given, not clipped), and an output whose aggregated set is empty (no rule fired)
  is set to the middle of its range, with a warning.
* :func:`defuzz` implements MATLAB's discrete ``defuzz(x, mf, method)``: centroid, bisector,
  mom, som, lom (``som``/``lom`` pick the maximizer of smallest / largest *absolute* value,
  as MATLAB's ``defuzz.m`` does).  scikit-fuzzy differs: its centroid and bisector integrate
  the piecewise-linear interpolant (after inserting the points where each clipped output set
  meets its cut level), and its som/lom are plain min/max of the maximizers.
* :func:`gensurf` is MATLAB's ``gensurf`` (15 x 15 grid by default).

Differences from MATLAB are listed in the docstrings; the main ones: a rule antecedent may
mix ``and`` and ``or`` with parentheses (MATLAB's text rules use a single connective per
rule; precedence here is ``not`` > ``and`` > ``or``), and membership-function parameters are
validated (order, positive widths) when they are set.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field

import numpy as np

from .fuzzy_sets import MF_FUNCTIONS, SNORMS, TNORMS, check_mf_params
from .validation import check_instance
from .validation import as_array, check_int

class FISWarning(UserWarning):
    """MATLAB-style diagnostics of :meth:`MamdaniFIS.evalfis` (input out of range, no rule fired).

    A ``UserWarning`` rather than a ``RuntimeWarning``: it reports a property of the data,
    not a floating-point event (the test suite turns RuntimeWarnings from helpers into errors).
    """


# ----------------------------------------------------------------------------------------
# Defuzzification (MATLAB's discrete definitions)
# ----------------------------------------------------------------------------------------

DEFUZZ_METHODS = ("centroid", "bisector", "mom", "som", "lom")


def _max_mask(mf: np.ndarray) -> np.ndarray:
    return mf == mf.max(axis=-1, keepdims=True)


def defuzz(x, mf, method: str = "centroid"):
    """MATLAB ``defuzz(x, mf, method)`` on sampled points; ``mf`` may be a batch ``(..., n)``.

    Parameters
    ----------
    x : array_like, shape (n,)
        Output universe samples (increasing).
    mf : array_like, shape (n,) or (..., n)
        Aggregated membership values at ``x`` (non-negative; ``sum`` aggregation may exceed 1).
    method : {"centroid", "bisector", "mom", "som", "lom"}
        ``centroid``: ``sum(mf x) / sum(mf)``.
        ``bisector``: the first ``x_k`` whose running sum ``mf_1 + ... + mf_k`` reaches half
        of ``sum(mf)`` (MATLAB's loop in ``defuzz.m``; always a sample point).
        ``mom``: mean of the ``x_k`` where ``mf`` equals its maximum.
        ``som`` / ``lom``: the maximizer of smallest / largest ``|x_k|`` (first on ties), as
        MATLAB's ``defuzz.m`` computes it (``defuzz(-1:0.5:1, [.1 .8 .8 .8 .1], 'lom')`` is
        ``-0.5``); MATLAB's current documentation says "smallest / largest value", which is
        the same on a non-negative universe.

    Returns
    -------
    float or ndarray
        A float for 1-D ``mf``, else an array of shape ``mf.shape[:-1]``.

    Raises
    ------
    ValueError
        Unknown method, mismatched sizes, NaN, negative grades, or an all-zero set
        (MATLAB errors too; :meth:`MamdaniFIS.evalfis` handles that case before calling).
    """
    x = as_array("x", x)
    mf = as_array("mf", mf)
    if method not in DEFUZZ_METHODS:
        raise ValueError(f"method: unknown defuzzification {method!r}; known: {', '.join(DEFUZZ_METHODS)}")
    if x.ndim != 1 or mf.shape[-1:] != x.shape:
        raise ValueError(f"mf: last axis must match x of shape {x.shape}, got {mf.shape}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(mf))):
        raise ValueError("mf: must be finite (contains NaN or inf)")
    if np.any(mf < 0):
        raise ValueError("mf: membership values must be >= 0")
    total = mf.sum(axis=-1)
    if np.any(total <= 0):
        raise ValueError("mf: total area is zero (an empty fuzzy set cannot be defuzzified)")
    if method == "centroid":
        out = (mf @ x) / total
    elif method == "bisector":
        k = np.argmax(np.cumsum(mf, axis=-1) >= total[..., None] / 2.0, axis=-1)
        out = x[k]
    else:
        mask = _max_mask(mf)
        if method == "mom":
            out = (mask @ x) / mask.sum(axis=-1)
        else:
            ax = np.where(mask, np.abs(x), np.inf if method == "som" else -np.inf)
            k = np.argmin(ax, axis=-1) if method == "som" else np.argmax(ax, axis=-1)
            out = x[k]
    return float(out) if np.ndim(out) == 0 else out


# ----------------------------------------------------------------------------------------
# Variables and membership functions
# ----------------------------------------------------------------------------------------

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_KEYWORDS = {"if", "then", "is", "and", "or", "not"}


def _check_name(what: str, name: str) -> str:
    if not isinstance(name, str) or not _NAME.match(name) or name.lower() in _KEYWORDS:
        raise ValueError(f"{what}: {name!r} is not a valid name (letters, digits, '_', "
                         f"not starting with a digit, not a keyword)")
    return name


@dataclass
class MF:
    """A named membership function ``mf_type(x, params)`` (MATLAB ``fismf``)."""

    name: str
    type: str
    params: np.ndarray

    def __post_init__(self):
        _check_name("name", self.name)
        self.params = check_mf_params(self.type, self.params)

    def __call__(self, x) -> np.ndarray:
        return MF_FUNCTIONS[self.type][0](x, self.params)


@dataclass
class Variable:
    """An input or output variable (MATLAB ``fisvar``): name, range and membership functions."""

    name: str
    range: tuple[float, float]
    mfs: list[MF] = field(default_factory=list)

    def __post_init__(self):
        _check_name("name", self.name)
        lo, hi = (float(v) for v in self.range)
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ValueError(f"range: {self.name} needs a finite range with lower < upper, "
                             f"got {self.range!r}")
        self.range = (lo, hi)

    def add_mf(self, name: str, mf_type: str, params) -> "Variable":
        if name in self.terms():
            raise ValueError(f"name: {self.name} already has a membership function {name!r}")
        self.mfs.append(MF(name, mf_type, params))
        return self

    def terms(self) -> list[str]:
        return [mf.name for mf in self.mfs]

    def term_index(self, name: str) -> int:
        return self.terms().index(name)

    def fuzzify(self, x) -> np.ndarray:
        """Membership grades of ``x`` in every term: shape ``x.shape + (n_terms,)``."""
        x = np.asarray(x, dtype=float)
        return np.stack([mf(x) for mf in self.mfs], axis=-1)


# ----------------------------------------------------------------------------------------
# Rules: tokenizer and recursive-descent parser (no eval / exec)
# ----------------------------------------------------------------------------------------

_TOKEN = re.compile(r"\s*(?:(?P<num>\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?)"
                    r"|(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<punct>[(),])|(?P<bad>\S))")


@dataclass(frozen=True)
class Token:
    kind: str      # "num", "name", "kw", "punct", "end"
    text: str
    pos: int       # 0-based character offset in the rule string


def tokenize(rule: str) -> list[Token]:
    """Split a rule's text into tokens; an illegal character raises ``ValueError`` with its position."""
    check_instance("rule", rule, str, "a string")
    text = rule
    tokens, pos = [], 0
    while True:
        m = _TOKEN.match(text, pos)
        if m is None or m.end() == pos:
            break
        pos = m.end()
        kind = m.lastgroup
        tok = m.group(kind)
        start = m.start(kind)
        if kind == "bad":
            raise ValueError(f"rule: unexpected character {tok!r} at position {start}")
        if kind == "name" and tok.lower() in _KEYWORDS:
            tokens.append(Token("kw", tok.lower(), start))
        else:
            tokens.append(Token(kind, tok, start))
    tokens.append(Token("end", "", len(text)))
    return tokens


# Antecedent AST: ("is", input_index, term_index, negated) | ("not", node)
#                 | ("and", (nodes...)) | ("or", (nodes...))


@dataclass(frozen=True)
class Rule:
    """A parsed rule: antecedent tree, consequents ``(output, term, negated)``, weight, text."""

    antecedent: tuple
    consequents: tuple[tuple[int, int, bool], ...]
    weight: float
    text: str


class _Parser:
    """Grammar (keywords case-insensitive)::

        rule        := "if" expr "then" consequent ("," consequent | "and" consequent)* [weight] END
        expr        := term ("or" term)*
        term        := factor ("and" factor)*
        factor      := "not" factor | "(" expr ")" | clause
        clause      := NAME "is" ["not"] NAME          (input variable, its term)
        consequent  := ["("] NAME "is" ["not"] NAME [")"]   (output variable, its term)
        weight      := "(" NUMBER ")"                   (0 <= weight <= 1)
    """

    def __init__(self, text: str, inputs: list[Variable], outputs: list[Variable]):
        self.text = text
        self.toks = tokenize(text)
        self.i = 0
        self.inputs = {v.name: (k, v) for k, v in enumerate(inputs)}
        self.outputs = {v.name: (k, v) for k, v in enumerate(outputs)}

    # -- helpers
    @property
    def tok(self) -> Token:
        return self.toks[self.i]

    def _err(self, msg: str, tok: Token | None = None) -> ValueError:
        tok = self.tok if tok is None else tok
        shown = "end of rule" if tok.kind == "end" else repr(tok.text)
        return ValueError(f"rule: {msg}, got {shown} at position {tok.pos} in {self.text!r}")

    def _expect_kw(self, kw: str) -> Token:
        if self.tok.kind == "kw" and self.tok.text == kw:
            self.i += 1
            return self.toks[self.i - 1]
        raise self._err(f"expected {kw!r}")

    def _accept(self, kind: str, text: str) -> bool:
        if self.tok.kind == kind and self.tok.text == text:
            self.i += 1
            return True
        return False

    # -- grammar
    def parse(self) -> Rule:
        self._expect_kw("if")
        ante = self._expr()
        self._expect_kw("then")
        cons = [self._consequent()]
        weight = 1.0
        while True:
            if self._accept("punct", ",") or self._accept("kw", "and"):
                cons.append(self._consequent())
                continue
            if (self.tok.kind == "punct" and self.tok.text == "(" and
                    self.toks[self.i + 1].kind == "num"):
                self.i += 1
                num = self.tok
                weight = float(num.text)
                if not 0.0 <= weight <= 1.0:
                    raise self._err("weight must lie in [0, 1]", num)
                self.i += 1
                if not self._accept("punct", ")"):
                    raise self._err("expected ')' after the weight")
            break
        if self.tok.kind != "end":
            raise self._err("unexpected token after the consequent")
        outs = [c[0] for c in cons]
        if len(set(outs)) != len(outs):
            raise self._err("an output variable appears twice in the consequent", self.toks[-1])
        return Rule(ante, tuple(cons), weight, self.text)

    def _expr(self):
        nodes = [self._term()]
        while self._accept("kw", "or"):
            nodes.append(self._term())
        return nodes[0] if len(nodes) == 1 else ("or", tuple(nodes))

    def _term(self):
        nodes = [self._factor()]
        while self.tok.kind == "kw" and self.tok.text == "and":
            self.i += 1
            nodes.append(self._factor())
        return nodes[0] if len(nodes) == 1 else ("and", tuple(nodes))

    def _factor(self):
        if self._accept("kw", "not"):
            return ("not", self._factor())
        if self._accept("punct", "("):
            node = self._expr()
            if not self._accept("punct", ")"):
                raise self._err("expected ')'")
            return node
        return self._clause(self.inputs, "input")

    def _clause(self, table, role):
        var_tok = self.tok
        if var_tok.kind != "name":
            raise self._err(f"expected an {role} variable name")
        if var_tok.text not in table:
            other = self.outputs if role == "input" else self.inputs
            hint = f" ({var_tok.text!r} is an {'output' if role == 'input' else 'input'})" \
                if var_tok.text in other else ""
            raise self._err(f"unknown {role} variable{hint}; known: {', '.join(table) or 'none'}",
                            var_tok)
        self.i += 1
        self._expect_kw("is")
        negated = self._accept("kw", "not")
        term_tok = self.tok
        k, var = table[var_tok.text]
        if term_tok.kind != "name":
            raise self._err(f"expected a term of {var.name}")
        if term_tok.text not in var.terms():
            raise self._err(f"unknown term of {role} {var.name!r}; known: {', '.join(var.terms())}",
                            term_tok)
        self.i += 1
        return ("is", k, var.term_index(term_tok.text), negated)

    def _consequent(self):
        paren = self._accept("punct", "(")
        _, k, t, neg = self._clause(self.outputs, "output")
        if paren and not self._accept("punct", ")"):
            raise self._err("expected ')'")
        return (k, t, neg)


def _check_variables(name: str, variables) -> list:
    if isinstance(variables, (str, bytes)) or not all(isinstance(v, Variable) for v in variables):
        raise ValueError(f"{name}: must be a list of Variable (helpers.fuzzy_inference.Variable), "
                         f"got {type(variables).__name__}")
    return variables


def parse_rule(rule: str, inputs: list[Variable], outputs: list[Variable]) -> Rule:
    """Parse one rule in MATLAB's text form against the given variables (see :class:`_Parser`)."""
    return _Parser(rule, _check_variables("inputs", inputs), _check_variables("outputs", outputs)).parse()


def rule_to_text(rule: Rule, inputs: list[Variable], outputs: list[Variable]) -> str:
    """Canonical text of a parsed rule (round-trips through :func:`parse_rule`)."""
    check_instance("rule", rule, Rule, "a Rule (from parse_rule)")
    inputs, outputs = _check_variables("inputs", inputs), _check_variables("outputs", outputs)

    def node(n, top=False):
        if n[0] == "is":
            v = inputs[n[1]]
            return f"{v.name} is {'not ' if n[3] else ''}{v.mfs[n[2]].name}"
        if n[0] == "not":
            return f"not {node(n[1])}"
        s = f" {n[0]} ".join(node(c) for c in n[1])
        return s if top else f"({s})"

    cons = " and ".join(f"{outputs[k].name} is {'not ' if neg else ''}{outputs[k].mfs[t].name}"
                        for k, t, neg in rule.consequents)
    w = "" if rule.weight == 1.0 else f" ({rule.weight:g})"
    return f"if {node(rule.antecedent, top=True)} then {cons}{w}"


# ----------------------------------------------------------------------------------------
# The Mamdani FIS
# ----------------------------------------------------------------------------------------

IMPLICATIONS = ("min", "prod")
AGGREGATIONS = ("max", "sum", "probor")


def _choice(name: str, value: str, allowed) -> str:
    if value not in allowed:
        raise ValueError(f"{name}: unknown method {value!r}; known: {', '.join(allowed)}")
    return value


class MamdaniFIS:
    """A Mamdani fuzzy inference system (MATLAB ``mamfis``).

    Parameters
    ----------
    name : str
    and_method : {"min", "prod", "bounded", "drastic"}
        t-norm for ``and`` (MATLAB: ``min`` | ``prod``).
    or_method : {"max", "probor", "bounded", "drastic"}
        s-norm for ``or`` (MATLAB: ``max`` | ``probor``).
    implication : {"min", "prod"}
        How a rule's firing strength shapes its consequent set (clip or scale).
    aggregation : {"max", "sum", "probor"}
        How the rules' consequent sets are combined per output.
    defuzz_method : {"centroid", "bisector", "mom", "som", "lom"}
    num_points : int
        Output samples for defuzzification (MATLAB ``NumSamplePoints``, default 101).
    """

    def __init__(self, name: str = "fis", *, and_method: str = "min", or_method: str = "max",
                 implication: str = "min", aggregation: str = "max",
                 defuzz_method: str = "centroid", num_points: int = 101):
        self.name = name
        self.and_method = _choice("and_method", and_method, TNORMS)
        self.or_method = _choice("or_method", or_method, SNORMS)
        self.implication = _choice("implication", implication, IMPLICATIONS)
        self.aggregation = _choice("aggregation", aggregation, AGGREGATIONS)
        self.defuzz_method = _choice("defuzz_method", defuzz_method, DEFUZZ_METHODS)
        self.num_points = check_int("num_points", num_points, low=2)
        self.inputs: list[Variable] = []
        self.outputs: list[Variable] = []
        self.rules: list[Rule] = []

    # -- construction (MATLAB addInput / addOutput / addMF / addRule)
    def _var(self, role: str, name: str) -> Variable:
        table = self.inputs if role == "input" else self.outputs
        for v in table:
            if v.name == name:
                return v
        raise ValueError(f"name: unknown {role} variable {name!r}")

    def add_input(self, name: str, range) -> "MamdaniFIS":
        self._unique(name)
        self.inputs.append(Variable(name, tuple(range)))
        return self

    def add_output(self, name: str, range) -> "MamdaniFIS":
        self._unique(name)
        self.outputs.append(Variable(name, tuple(range)))
        return self

    def _unique(self, name):
        if any(v.name == name for v in self.inputs + self.outputs):
            raise ValueError(f"name: variable {name!r} already exists")

    def add_mf(self, role: str, var: str, name: str, mf_type: str, params) -> "MamdaniFIS":
        if role not in ("input", "output"):
            raise ValueError(f"role: must be 'input' or 'output', got {role!r}")
        self._var(role, var).add_mf(name, mf_type, params)
        return self

    def add_rule(self, rules) -> "MamdaniFIS":
        """Parse and append one rule string or a list of them (MATLAB ``addRule``)."""
        texts = [rules] if isinstance(rules, str) else list(rules)
        parsed = [parse_rule(t, self.inputs, self.outputs) for t in texts]
        self.rules.extend(parsed)
        return self

    def copy(self) -> "MamdaniFIS":
        new = MamdaniFIS(self.name, and_method=self.and_method, or_method=self.or_method,
                         implication=self.implication, aggregation=self.aggregation,
                         defuzz_method=self.defuzz_method, num_points=self.num_points)
        for src, dst in ((self.inputs, new.inputs), (self.outputs, new.outputs)):
            for v in src:
                dst.append(Variable(v.name, v.range, [MF(m.name, m.type, m.params.copy())
                                                       for m in v.mfs]))
        new.rules = list(self.rules)
        return new

    # -- evaluation
    def output_grid(self, k: int = 0) -> np.ndarray:
        lo, hi = self.outputs[k].range
        return np.linspace(lo, hi, self.num_points)

    def _check_inputs(self, X) -> tuple[np.ndarray, bool]:
        X = np.asarray(X, dtype=float)
        single = X.ndim == 1
        if single:
            X = X[None, :]
        n = len(self.inputs)
        if X.ndim != 2 or X.shape[1] != n:
            raise ValueError(f"X: must have {n} input columns (one point or an (N, {n}) batch), "
                             f"got shape {X.shape if not single else X.shape[1:]}")
        if np.isnan(X).any():
            i, j = np.argwhere(np.isnan(X))[0]
            raise ValueError(f"X: input {j + 1} ({self.inputs[j].name}) is NaN at row {i}")
        if not np.all(np.isfinite(X)):
            raise ValueError("X: must be finite (contains inf)")
        for j, v in enumerate(self.inputs):
            lo, hi = v.range
            bad = (X[:, j] < lo) | (X[:, j] > hi)
            if bad.any():
                val = X[bad, j][0]
                more = f" ({int(bad.sum())} points)" if bad.sum() > 1 else ""
                warnings.warn(f"Input {j + 1} ({v.name}) expects a value in range [{lo:g} {hi:g}], "
                              f"but has a value of {val:g}{more}.", FISWarning, stacklevel=3)
        return X, single

    def _eval_node(self, node, grades):
        kind = node[0]
        if kind == "is":
            mu = grades[node[1]][:, node[2]]
            return 1.0 - mu if node[3] else mu
        if kind == "not":
            return 1.0 - self._eval_node(node[1], grades)
        op = TNORMS[self.and_method] if kind == "and" else SNORMS[self.or_method]
        vals = [self._eval_node(c, grades) for c in node[1]]
        out = vals[0]
        for v in vals[1:]:
            out = op(out, v)
        return out

    def firing_strengths(self, X) -> np.ndarray:
        """Weighted firing strength of every rule: shape ``(N, n_rules)`` (or ``(n_rules,)``)."""
        X, single = self._check_inputs(X)
        W = self._firing(X)
        return W[0] if single else W

    def _firing(self, X):
        if not self.rules:
            raise ValueError("rules: the FIS has no rules")
        grades = [v.fuzzify(X[:, j]) for j, v in enumerate(self.inputs)]
        return np.stack([r.weight * self._eval_node(r.antecedent, grades) for r in self.rules],
                        axis=1)

    def _aggregate(self, W, k):
        y = self.output_grid(k)
        out = self.outputs[k]
        term_mfs = np.stack([mf(y) for mf in out.mfs])          # (n_terms, P)
        agg = np.zeros((W.shape[0], y.size))
        for r, rule in enumerate(self.rules):
            for ko, t, neg in rule.consequents:
                if ko != k:
                    continue
                mu = 1.0 - term_mfs[t] if neg else term_mfs[t]
                w = W[:, r, None]
                imp = np.minimum(w, mu) if self.implication == "min" else w * mu
                if self.aggregation == "max":
                    np.maximum(agg, imp, out=agg)
                elif self.aggregation == "sum":
                    agg += imp
                else:
                    agg = agg + imp - agg * imp
        return y, agg

    def implied_sets(self, X, k: int = 0):
        """Each rule's output set on output ``k`` after implication, for one input point.

        Returns ``(y, W, sets)``: the output grid, the firing strengths ``(n_rules,)`` and
        ``sets`` of shape ``(n_rules, P)`` -- the consequent's membership function clipped
        (``min``) or scaled (``prod``) by the rule's strength, zero for a rule that does not
        conclude on output ``k``.  Their aggregation is :meth:`aggregate`.
        """
        X, single = self._check_inputs(X)
        if not single:
            raise ValueError(f"X: implied_sets takes one input point, got {X.shape[0]}")
        k = check_int("k", k, low=0, high=len(self.outputs) - 1)
        W = self._firing(X)[0]
        y = self.output_grid(k)
        out = self.outputs[k]
        sets = np.zeros((len(self.rules), y.size))
        for r, rule in enumerate(self.rules):
            for ko, t, neg in rule.consequents:
                if ko == k:
                    mu = out.mfs[t](y)
                    mu = 1.0 - mu if neg else mu
                    imp = np.minimum(W[r], mu) if self.implication == "min" else W[r] * mu
                    np.maximum(sets[r], imp, out=sets[r])
        return y, W, sets

    def aggregate(self, X, k: int = 0):
        """Output grid and aggregated output set(s): ``(y, agg)`` with ``agg`` of shape ``(N, P)``."""
        X, single = self._check_inputs(X)
        y, agg = self._aggregate(self._firing(X), check_int("k", k, low=0, high=len(self.outputs) - 1))
        return y, (agg[0] if single else agg)

    def evalfis(self, X, *, method: str | None = None):
        """Crisp output(s) for one input point or an ``(N, n_inputs)`` batch (MATLAB ``evalfis``).

        Returns a float (one point, one output), an ``(n_outputs,)`` array (one point), an
        ``(N,)`` array (batch, one output) or ``(N, n_outputs)``.  ``method`` overrides the
        FIS's defuzzification method.
        """
        method = self.defuzz_method if method is None else _choice("method", method, DEFUZZ_METHODS)
        X, single = self._check_inputs(X)
        W = self._firing(X)
        Y = np.empty((X.shape[0], len(self.outputs)))
        for k, out in enumerate(self.outputs):
            y, agg = self._aggregate(W, k)
            empty = agg.sum(axis=1) <= 0
            if empty.any():
                mid = 0.5 * (out.range[0] + out.range[1])
                more = f" ({int(empty.sum())} of {empty.size} points)" if empty.size > 1 else ""
                warnings.warn(f"No rules fired for Output {k + 1} ({out.name}){more}. Defuzzified "
                              f"output value set to its mean range value {mid:g}.",
                              FISWarning, stacklevel=2)
                Y[empty, k] = mid
            if (~empty).any():
                Y[~empty, k] = defuzz(y, agg[~empty], method)
        if single:
            return float(Y[0, 0]) if Y.shape[1] == 1 else Y[0]
        return Y[:, 0] if Y.shape[1] == 1 else Y


def gensurf(fis: MamdaniFIS, n_grid=15, inputs=(0, 1), output: int = 0, ref=None, *,
            method: str | None = None):
    """MATLAB ``gensurf``: the output over a grid of two inputs (others held at ``ref``).

    Parameters
    ----------
    n_grid : int or (int, int)
        Grid points per input (MATLAB ``NumGridPoints``, default 15).
    inputs : (int, int)
        Indices of the two inputs that span the grid.
    ref : array_like, optional
        Values of the other inputs (default: middle of their ranges, as MATLAB).

    Returns
    -------
    X1, X2, Z : ndarray, shape (n2, n1)
        ``meshgrid`` of the two inputs and the output.
    """
    if not (hasattr(fis, "inputs") and callable(getattr(fis, "evalfis", None))):
        raise ValueError(f"fis: must be a fuzzy inference system (a MamdaniFIS), got {type(fis).__name__}")
    n1, n2 = (n_grid, n_grid) if np.isscalar(n_grid) else n_grid
    n1, n2 = check_int("n_grid", int(n1), low=2), check_int("n_grid", int(n2), low=2)
    i, j = inputs
    if len(fis.inputs) < 2 or i == j:
        raise ValueError("inputs: need two distinct inputs of a FIS with at least two inputs")
    x1 = np.linspace(*fis.inputs[i].range, n1)
    x2 = np.linspace(*fis.inputs[j].range, n2)
    X1, X2 = np.meshgrid(x1, x2)
    base = np.array([0.5 * sum(v.range) for v in fis.inputs]) if ref is None \
        else np.asarray(ref, dtype=float)
    X = np.tile(base, (X1.size, 1))
    X[:, i], X[:, j] = X1.ravel(), X2.ravel()
    Z = np.asarray(fis.evalfis(X, method=method))
    Z = Z if Z.ndim == 1 else Z[:, output]
    return X1, X2, Z.reshape(X1.shape)
