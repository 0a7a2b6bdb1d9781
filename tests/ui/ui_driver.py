"""Drive JupyterLab and Voila pages with Playwright: run notebooks, find and exercise widgets.

Nothing here knows a particular notebook (``ui_expect.py`` reads the manifest).  A *widget* is
every ``ipywidgets.interactive`` (``div.widget-interact``) on the page, as built by
``helpers.widgets.Widget.widget()``: its controls come first, its output area last; the output's
first line is the readout the callback prints, followed by the figure (``<img>``).

Waiting without sleeping
------------------------
Every widget gets a *probe* (:data:`_PROBE_JS`): a MutationObserver on its output area that
counts each new image, stamps when it was added to the page and when it was decoded and
painted, and a capture listener that stamps the key press, click or menu change that moved a
control (``event.timeStamp``, the page's clock).  After moving a control the suite waits, in the
page, for the next new image (or an error) -- :func:`wait_new_image` -- instead of polling from
Python: one round trip per move, and the callback's completion is known exactly, so a slider
step too fine for the printed readout is nudged further at once, a frozen figure fails at once,
and the key-to-image latency (:func:`time_control`) comes out of the same stamps.

In JupyterLab a :class:`LabNotebook` is one notebook in a page (tab) of its own: it can be opened
and its cells started without waiting (:meth:`LabNotebook.start_open`, :meth:`LabNotebook.start_run`),
so several notebooks run at once in the one server while another one is being driven. A page is
used again for a later notebook once its notebook is closed (:meth:`LabNotebook.detach`), so the
page holds one notebook at a time and ``shell.currentWidget`` is always that notebook.
"""

from __future__ import annotations

import json
import os
import re
import time
from dataclasses import dataclass, field
from pathlib import Path

# The notebooks under test: notebooks/ (UI_NOTEBOOKS=dir points the suite elsewhere, e.g. to try it).
NOTEBOOK_DIR = Path(os.environ.get("UI_NOTEBOOKS", Path(__file__).resolve().parents[2] / "notebooks"))
WIDGET_FAILURE_TEXTS = ("Failed to display Jupyter Widget", "Error displaying widget")
WIDGET_SELECTOR = ".widget-interact"
#: Per notebook: seconds spent opening it (page and kernel), running its cells, moving its widgets,
#: filling its exercise, and from its test's start to its end; the suite prints them at the end.
COSTS: dict[str, dict[str, float]] = {}
# Clearing the outputs before a run: instant on an idle machine, but it took more than 10 s on a
# 2-core machine at load 15 (the first bound, 10 s, failed a notebook there).
CLEAR_TIMEOUT_MS = 120_000

# Shared JS: the widget's output area, its readout line, a hash of each image, the error text.
_STATE_FN = r"""
const uiHash = (s) => { let x = 2166136261 >>> 0;
  for (let i = 0; i < s.length; i++) { x ^= s.charCodeAt(i); x = Math.imul(x, 16777619) >>> 0; }
  return s.length + ':' + x.toString(16); };
const uiOut = (el) => Array.from(el.children).find(c => c.classList.contains('widget-output'));
const uiState = (el) => {
  const out = uiOut(el);
  if (!out) return {readout: '', imgs: [], err: 'widget has no output area'};
  const first = out.querySelector('.jp-OutputArea-output');
  const readout = first ? (first.innerText || '').trim().split('\n')[0].trim() : '';
  const imgs = Array.from(out.querySelectorAll('img')).map(i => uiHash(i.getAttribute('src') || ''));
  const err = Array.from(out.querySelectorAll('[data-mime-type="application/vnd.jupyter.stderr"]'))
      .map(e => e.innerText).filter(t => /Traceback|\w+(Error|Exception)\b/.test(t)).join('\n');
  return {readout, imgs, err};
};
"""

_STATE_JS = "(el) => {" + _STATE_FN + "return uiState(el); }"

# The probe (see the module docstring).  el.__uiProbe.events: one record per new image, with
# n (its number), input (the stamp of the last control event before it, or null), added,
# decoded, shown (first animation frame after decoding), readout at that moment, hash.
_PROBE_JS = "(el) => {" + _STATE_FN + r"""
  if (el.__uiProbe) { el.__uiProbe.input = null; return el.__uiProbe.imgs; }
  const out = uiOut(el);
  const p = {imgs: 0, input: null, inputKind: '', events: []};
  el.__uiProbe = p;
  if (!out) return 0;
  const onImg = (img) => {
    const src = img.getAttribute('src') || '';
    if (!src || img.__uiSrc === src) return;
    img.__uiSrc = src;
    p.imgs += 1;
    const st = uiState(el);
    const rec = {n: p.imgs, input: p.input, inputKind: p.inputKind, added: performance.now(),
                 decoded: null, shown: null, readout: st.readout, hash: uiHash(src)};
    p.input = null;
    p.events.push(rec);
    if (p.events.length > 200) p.events.splice(0, 100);
    const done = () => { rec.decoded = performance.now();
      requestAnimationFrame(() => { rec.shown = performance.now(); }); };
    (img.decode ? img.decode() : Promise.resolve()).then(done, done);
  };
  new MutationObserver((muts) => {
    for (const m of muts) {
      if (m.type === 'attributes') { if (m.target.tagName === 'IMG') onImg(m.target); continue; }
      for (const n of m.addedNodes) {
        if (n.nodeType !== 1) continue;
        if (n.tagName === 'IMG') onImg(n); else n.querySelectorAll('img').forEach(onImg);
      }
    }
  }).observe(out, {childList: true, subtree: true, attributes: true, attributeFilter: ['src']});
  const mark = (e) => { if (p.input === null && !uiOut(el).contains(e.target)) {
    p.input = e.timeStamp; p.inputKind = e.type; } };
  for (const type of ['keydown', 'change', 'click']) el.addEventListener(type, mark, true);
  return 0;
}
"""

# Resolves (truthy) when image number > since is shown, or the output shows an error.
_NEW_IMAGE_JS = "([el, since]) => {" + _STATE_FN + r"""
  const p = el.__uiProbe, st = uiState(el);
  if (st.err) return {state: st, event: null};
  const ev = p.events.filter(e => e.n > since && e.shown !== null);
  if (!ev.length) return false;
  return {state: st, event: ev[ev.length - 1], count: p.imgs};
}
"""

# The movable controls of a widget, in page order: for each control its first movable node (a
# slider handle, a menu, a number box, a checkbox, a text box).  With [mark, k], mark the k-th
# with data-ui-control and say what it is; with [null, 0], only count them.
_MARK_CONTROL_JS = r"""
(el, [mark, k]) => {
  const controls = Array.from(el.children).filter(c => !c.classList.contains('widget-output'));
  const kinds = [['slider', '.noUi-handle'], ['select', 'select'],
                 ['number', 'input[type=number]'], ['checkbox', 'input[type=checkbox]'],
                 ['text', 'input[type=text], textarea']];
  const movable = [];
  for (const c of controls) {
    for (const [kind, sel] of kinds) {
      const node = c.matches(sel) ? c : c.querySelector(sel);
      if (node && !node.disabled) { movable.push([kind, c, node]); break; }
    }
  }
  if (mark === null) return movable.length;
  if (k >= movable.length) return null;
  const [kind, c, node] = movable[k];
  el.querySelectorAll('[data-ui-control="' + mark + '"]').forEach(n => n.removeAttribute('data-ui-control'));
  node.setAttribute('data-ui-control', mark);
  const label = c.querySelector('.widget-label');
  return {kind, label: label ? label.innerText : '',
          now: node.getAttribute('aria-valuenow'), max: node.getAttribute('aria-valuemax'),
          min: node.getAttribute('aria-valuemin'),
          orientation: node.getAttribute('aria-orientation'),
          options: node.options ? node.options.length : 0,
          index: node.selectedIndex === undefined ? -1 : node.selectedIndex};
}
"""


@dataclass
class WidgetCheck:
    """What exercising one control of one widget showed."""

    control: str
    readout_before: str
    readout_after: str
    seconds: float
    screenshot: Path | None
    latency_s: float | None = None   # key press -> new image shown, of the last move


def widget_state(widget) -> dict:
    return widget.evaluate(_STATE_JS)


def install_probe(widget) -> int:
    """Install the widget's probe (idempotent); return how many new images it has seen."""
    return widget.evaluate(_PROBE_JS)


def _poll(page, fn, timeout_s: float, what: str):
    """Call ``fn()`` until it returns a truthy value; raise AssertionError(what) on timeout."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = fn()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(what)
        page.wait_for_timeout(100)


def _fail_on_error(state: dict, where: str) -> None:
    if state["err"]:
        raise AssertionError(f"{where}: the widget's callback raised:\n{state['err'][-2000:]}")


def _short(state: dict) -> str:
    return json.dumps({"readout": state["readout"], "images": len(state["imgs"]), "err": state["err"][-300:]})


def wait_rendered(page, widget, where: str, timeout_s: float) -> dict:
    """Wait until the widget shows a readout line and at least one image; install its probe."""
    handle = widget.element_handle(timeout=timeout_s * 1000)
    try:
        page.wait_for_function(
            "(el) => {" + _STATE_FN + "const s = uiState(el); return !!(s.err || (s.readout && s.imgs.length)); }",
            arg=handle, timeout=timeout_s * 1000, polling=100)
    except Exception as exc:
        if "Timeout" not in type(exc).__name__:
            raise
        raise AssertionError(f"{where}: no readout line and plot image appeared within {timeout_s:.0f} s "
                             f"(last state: {_short(widget_state(widget))})") from None
    state = widget_state(widget)
    _fail_on_error(state, where)
    install_probe(widget)
    return state


def wait_new_image(page, widget, since: int, timeout_s: float):
    """Wait until the widget shows image number ``since + 1`` or later, or an error.

    Returns ``{"state": ..., "event": ...}`` (``event`` is None on an error), or None on timeout.
    """
    try:
        handle = page.wait_for_function(_NEW_IMAGE_JS, arg=[widget.element_handle(), since],
                                        timeout=max(timeout_s, 0.05) * 1000, polling="raf")
    except Exception as exc:
        if "Timeout" in type(exc).__name__:
            return None
        raise
    return handle.json_value()


def count_controls(widget) -> int:
    """How many movable controls the widget has."""
    return widget.evaluate(_MARK_CONTROL_JS, [None, 0])


def move_control(page, widget, mark: str, attempt: int = 0, index: int = 0, back: bool = False) -> str | None:
    """Move the widget's ``index``-th control (page order) as a user would; return a description.

    ``attempt`` 0 is one step.  A slider can be nudged further when its readout rounds one
    step away (a fine step under a coarsely printed value): attempt 1 presses PageUp (five
    steps), attempt 2 End (the end of the range); for other controls, and past that, there is
    nothing more to try and the function returns None.  ``back`` moves the other way (a slider
    one step back, a menu to the option before): the latency benchmark goes to and fro.
    """
    info = widget.evaluate(_MARK_CONTROL_JS, [mark, index])
    if info is None:
        raise AssertionError(f"{mark}: the widget has no control number {index + 1} the suite can move "
                             "(slider, dropdown, number box, checkbox or text box)")
    control = page.locator(f'[data-ui-control="{mark}"]')
    control.scroll_into_view_if_needed()
    kind = info["kind"]
    if kind == "slider":  # keyboard on the handle, away from the end of the range
        if attempt == 0:
            vertical = info.get("orientation") == "vertical"
            now = None if info["now"] is None else float(info["now"])
            at_max = now is not None and info["max"] is not None and now >= float(info["max"])
            at_min = now is not None and info["min"] is not None and now <= float(info["min"])
            down = (not at_min) if back else at_max
            widget.evaluate("(el, down) => { el.dataset.uiDown = down ? '1' : ''; }", down)
            key = ("ArrowDown" if vertical else "ArrowLeft") if down else \
                  ("ArrowUp" if vertical else "ArrowRight")
        elif attempt in (1, 2):
            down = widget.evaluate("el => el.dataset.uiDown === '1'")
            key = {1: "PageDown" if down else "PageUp", 2: "Home" if down else "End"}[attempt]
        else:
            return None
        control.focus()
        control.press(key)
        return f"slider '{info['label']}' {key}"
    if attempt:
        return None
    if kind == "select":
        if info["options"] < 2:
            raise AssertionError(f"{mark}: the dropdown '{info['label']}' has a single option")
        step = -1 if back else 1
        new = info["index"] + step
        if not 0 <= new < info["options"]:
            new = info["index"] - step
        control.select_option(index=new)
        return f"dropdown '{info['label']}' -> option {new}"
    if kind == "checkbox":
        control.click()
        return f"checkbox '{info['label']}' toggled"
    if kind == "number":
        control.focus()
        control.press("ArrowDown" if back else "ArrowUp")
        control.press("Enter")
        return f"number box '{info['label']}' {'ArrowDown' if back else 'ArrowUp'}"
    control.fill(control.input_value() + "x")
    control.press("Enter")
    return f"text box '{info['label']}' edited"


def _event_latency(event: dict | None) -> float | None:
    if not event or event.get("input") is None or event.get("shown") is None:
        return None
    return (event["shown"] - event["input"]) / 1000


def exercise_widget(page, widget, where: str, screenshot: Path | None = None,
                    render_timeout_s: float = 60, update_timeout_s: float = 60,
                    image_timeout_s: float = 20, nudge_s: float = 8, index: int = 0,
                    figure_only: bool = False) -> WidgetCheck:
    """Move control ``index``; require the readout line to change, then the plot image to change.

    After each move the suite waits for the callback's next image (the callback prints the
    readout before it displays the figure, so when the new image is shown the readout is the
    new one).  A slider whose new image comes with an unchanged readout is moved further at once
    (see :func:`move_control`); a move that brings no new image within ``update_timeout_s`` (a
    dead control, or a callback that never finishes) fails, and so does a new readout with the
    same image as before (a frozen figure).  With ``figure_only`` a changed plot image is accepted
    in place of a new readout: for parameters the readout does not print (e.g. the corners of a
    membership function), the figure is the evidence.  ``image_timeout_s`` and ``nudge_s`` are
    kept for callers: the wait for a new image is ``update_timeout_s``, a nudge happens as soon as
    the callback's image shows the readout unchanged.
    """
    before = wait_rendered(page, widget, where, render_timeout_s)
    t0 = time.monotonic()
    mark = re.sub(r"[^A-Za-z0-9_-]", "_", where)
    actions: list[str] = []
    attempt, result, state, image_new = 0, None, before, False
    while True:
        since = install_probe(widget)
        action = move_control(page, widget, mark, attempt, index=index)
        if action is None:
            break
        actions.append(action)
        result = wait_new_image(page, widget, since, update_timeout_s)
        if result is None:
            state = widget_state(widget)
            _fail_on_error(state, f"{where} after {', '.join(actions)}")
            if state["readout"] == before["readout"]:
                raise AssertionError(
                    f"{where}: after {', '.join(actions)} the readout line did not change within "
                    f"{update_timeout_s:.0f} s and no new plot came (still {before['readout']!r}; "
                    f"last state: {_short(state)})")
            raise AssertionError(
                f"{where}: after {', '.join(actions)} the readout changed but the plot image did not change "
                f"within {update_timeout_s:.0f} s (a figure that never updates)")
        state = result["state"]
        _fail_on_error(state, f"{where} after {', '.join(actions)}")
        readout_new = bool(state["readout"]) and state["readout"] != before["readout"]
        image_new = bool(state["imgs"]) and state["imgs"] != before["imgs"]
        if readout_new or (figure_only and image_new):
            break
        attempt += 1
    action = ", ".join(actions)
    if result is None or not (state["readout"] != before["readout"] or (figure_only and image_new)):
        raise AssertionError(
            f"{where}: after {action} the readout line did not change (still {before['readout']!r}; "
            f"last state: {_short(state)})")
    if not image_new:
        raise AssertionError(
            f"{where}: after {action} the readout changed but the plot image did not change "
            f"(a figure that never updates: the callback displayed the same image)")
    seconds = time.monotonic() - t0
    if screenshot is not None:
        take_screenshot(page, widget, screenshot)
    return WidgetCheck(action, before["readout"], state["readout"], seconds, screenshot,
                       _event_latency(result["event"]))


@dataclass
class Latency:
    """One timed move: key press (or click, menu change) -> new image shown, in seconds, and
    where the time went when the page can see the kernel's messages (JupyterLab)."""

    control: str
    total: float
    parts: dict = field(default_factory=dict)
    readout: str = ""


def time_control(page, widget, where: str, index: int, moves: int, timeout_s: float = 60,
                 kernel_log=None) -> list[Latency]:
    """Move control ``index`` ``moves`` times, to and fro, and time each move from the key press
    to the new image being shown (decoded, and the first animation frame after).

    ``kernel_log(t0, t1)``, when given, returns the kernel messages the page saw in that window
    (see :meth:`LabNotebook.kernel_messages`): the move's time is then split into
    ``frontend`` (key -> comm message sent), ``to_kernel`` (sent -> kernel busy), ``kernel``
    (busy -> display_data sent: the view, the PNG and the readout), ``to_page`` (display_data
    -> image in the page: server, websocket, output area) and ``decode`` (added -> shown).
    """
    wait_rendered(page, widget, where, timeout_s)
    mark = re.sub(r"[^A-Za-z0-9_-]", "_", where)
    out = []
    for k in range(moves):
        since = install_probe(widget)
        action = move_control(page, widget, mark, 0, index=index, back=bool(k % 2))
        result = wait_new_image(page, widget, since, timeout_s)
        if result is None:
            raise AssertionError(f"{where}: no new image within {timeout_s:.0f} s after {action}")
        _fail_on_error(result["state"], f"{where} after {action}")
        ev = result["event"]
        total = _event_latency(ev)
        if total is None:
            raise AssertionError(f"{where}: the image after {action} has no input stamp: {ev}")
        parts = {}
        if kernel_log is not None:
            parts = _split(ev, kernel_log(ev["input"], ev["added"]))
        out.append(Latency(action, total, parts, ev["readout"]))
    return out


def _split(ev: dict, messages: list[dict]) -> dict:
    """Where one move's time went (seconds), from the page's stamps (``at``: page clock, ms;
    ``epoch``: the same instant as wall-clock ms) and the kernel's message headers (``date``:
    wall-clock ms; the kernel runs on the same machine, so the clocks agree to about 1 ms)."""
    sent = [m for m in messages if m["dir"] == "send" and m["type"] == "comm_msg"]
    shown = {m["parent"]: m for m in messages if m["type"] == "display_data"}
    busy = {m["parent"]: m for m in messages if m["type"] == "status" and m.get("state") == "busy"}
    for m in reversed(sent):     # the comm message whose callback displayed the image
        if m["id"] in shown and m["id"] in busy:
            d, b = shown[m["id"]], busy[m["id"]]
            origin = d["epoch"] - d["at"]            # page clock 0 as wall-clock ms
            return {"frontend": (m["at"] - ev["input"]) / 1000,
                    "to_kernel": (b["date"] - m["epoch"]) / 1000,
                    "kernel": (d["date"] - b["date"]) / 1000,
                    "to_page": (origin + ev["added"] - d["date"]) / 1000,
                    "decode": (ev["shown"] - ev["added"]) / 1000}
    return {}


def percentile(values: list[float], q: float) -> float:
    """The ``q``-quantile (0..1) of ``values``, linear between order statistics."""
    xs = sorted(values)
    pos = q * (len(xs) - 1)
    lo = int(pos)
    hi = min(lo + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (pos - lo)


def take_screenshot(page, widget, path: Path) -> None:
    """Screenshot the whole widget: grow the viewport to fit it (JupyterLab clips to its panel)."""
    size = page.viewport_size
    box = widget.bounding_box()
    if size and box and box["height"] + 250 > size["height"]:
        page.set_viewport_size({"width": size["width"], "height": int(box["height"]) + 250})
    try:
        widget.scroll_into_view_if_needed()
        widget.screenshot(path=str(path))
    finally:
        if size:
            page.set_viewport_size(size)


def page_widget_failures(page) -> list[str]:
    text = page.evaluate("() => document.body.innerText")
    return [t for t in WIDGET_FAILURE_TEXTS if t in text]


# --------------------------------------------------------------------------- JupyterLab

_KERNEL_READY_JS = r"""
() => {
  const w = window.jupyterapp && window.jupyterapp.shell.currentWidget;
  return !!(w && w.content && w.context && w.context.isReady && w.sessionContext &&
            w.sessionContext.session && w.sessionContext.session.kernel &&
            w.sessionContext.session.kernel.status === 'idle');
}
"""

# Close every document of the main area without saving (marked clean: no dialog); the number of
# notebook panels left in the page (0 when the page can take the next notebook).
_DETACH_JS = r"""
() => {
  const app = window.jupyterapp;
  if (!app) return -1;
  for (const w of Array.from(app.shell.widgets('main'))) {
    if (w.context && w.context.model) w.context.model.dirty = false;
    w.dispose();
  }
  return document.querySelectorAll('.jp-NotebookPanel').length;
}
"""

# Done when the kernel is idle, no cell is running, and either a cell failed or every cell of
# the run (all code cells, or the indices given) has an execution count.
_RUN_DONE_JS = r"""
(indices) => {
  const w = window.jupyterapp.shell.currentWidget;
  const all = w.content.widgets;
  const cells = indices === null ? all.filter(c => c.model.type === 'code')
                                 : indices.map(i => all[i]).filter(c => c && c.model.type === 'code');
  const kernel = w.sessionContext.session && w.sessionContext.session.kernel;
  if (!kernel || kernel.status !== 'idle') return false;
  if (indices !== null && !w.__uiRunFinished) return false;
  if (cells.some(c => c.model.executionState === 'running')) return false;
  const hasError = cells.some(c => { const o = c.model.outputs;
    for (let i = 0; i < o.length; i++) if (o.get(i).type === 'error') return true; return false; });
  return hasError || cells.every(c => c.model.executionCount !== null);
}
"""

# Per code cell: errors, whether it ran, and widget outputs in the model vs widgets rendered.
_CELL_REPORT_JS = r"""
() => {
  const w = window.jupyterapp.shell.currentWidget;
  const WIDGET = 'application/vnd.jupyter.widget-view+json';
  const report = [];
  w.content.widgets.forEach((cell, index) => {
    if (cell.model.type !== 'code') return;
    const outs = cell.model.outputs, errors = [];
    let widgetOutputs = 0;
    for (let i = 0; i < outs.length; i++) {
      const o = outs.get(i).toJSON();
      if (o.output_type === 'error') errors.push(`${o.ename}: ${o.evalue}`);
      if (o.data && o.data[WIDGET]) widgetOutputs += 1;
    }
    const area = cell.outputArea ? cell.outputArea.node : cell.node;
    const rendered = Array.from(area.querySelectorAll('.jp-OutputArea-output'))
        .filter(n => n.parentElement && n.parentElement.parentElement === area &&
                     n.querySelector(':scope > .jupyter-widgets')).length;
    report.push({index, count: cell.model.executionCount, errors, widgetOutputs, rendered,
                 source: cell.model.sharedModel.getSource().slice(0, 120)});
  });
  return report;
}
"""

# Run the cells with these indices, one after the other (as "Run Selected Cell" would).
_RUN_CELLS_JS = r"""
(indices) => {
  const app = window.jupyterapp, w = app.shell.currentWidget, nb = w.content;
  w.__uiRunFinished = false;
  (async () => {
    try {
      for (const i of indices) {
        nb.deselectAll(); nb.activeCellIndex = i;
        await app.commands.execute('notebook:run-cell');
      }
    } finally { w.__uiRunFinished = true; }
  })();
}
"""

# The kernel messages the page sends and receives, stamped on arrival (the latency split).
_KERNEL_LOG_JS = r"""
() => {
  const k = window.jupyterapp.shell.currentWidget.sessionContext.session.kernel;
  if (window.__uiKernelLog && window.__uiKernelLogFor === k) return;
  const log = []; window.__uiKernelLog = log; window.__uiKernelLogFor = k;
  const keep = {send: ['comm_msg'], recv: ['status', 'display_data', 'stream']};
  k.anyMessage.connect((_, a) => {
    const m = a.msg, type = m.header.msg_type;
    if (!(keep[a.direction] || []).includes(type)) return;
    const at = performance.now();
    log.push({dir: a.direction, type, id: m.header.msg_id,
              parent: m.parent_header ? m.parent_header.msg_id : null, date: Date.parse(m.header.date),
              at, epoch: performance.timeOrigin + at,
              state: type === 'status' ? m.content.execution_state : undefined});
    if (log.length > 4000) log.splice(0, 2000);
  });
}
"""

_KERNEL_MESSAGES_JS = r"""
([t0, t1]) => (window.__uiKernelLog || []).filter(m => m.at >= t0 - 1 && m.at <= t1 + 1)
"""


class LabNotebook:
    """One notebook in its own JupyterLab page (tab) of a shared browser context.

    The steps can be started without waiting: :meth:`start_open` (navigate), then, when
    :meth:`kernel_ready`, :meth:`start_run` (clear outputs, run all cells or the given ones);
    :meth:`finish_run` waits for the end and returns the per-cell report.
    """

    def __init__(self, context, server, name: str, page=None):
        self.name, self.server = name, server
        # A page of an earlier notebook (see :meth:`detach`) has JupyterLab loaded: the notebook
        # is opened in it as a document, without loading the application again.
        self.reused = page is not None
        if page is None:
            page = context.new_page()
            page.on("console", lambda m: m.type == "error" and page.console_errors.append(m.text))
        self.page = page
        self.page.console_errors = []
        self.cells: list[int] | None = None
        self.state = "new"           # new -> opening -> running -> done
        self.kernel_id: str | None = None
        self.error: Exception | None = None
        self.timings: dict[str, float] = {}
        self._t0 = time.monotonic()

    # -- opening ------------------------------------------------------------------------------
    def start_open(self) -> None:
        workspace = "ui-" + re.sub(r"[^A-Za-z0-9_-]", "-", Path(self.name).stem)
        self._t0 = time.monotonic()
        if self.reused:
            self.page.evaluate("(p) => { window.jupyterapp.commands.execute('docmanager:open', {path: p}); }", self.name)
        else:
            self.page.goto(f"{self.server.url}/lab/workspaces/{workspace}/tree/{self.name}?token={self.server.token}",
                           wait_until="commit", timeout=120_000)
        self.state = "opening"

    def kernel_ready(self) -> bool:
        """True once the notebook is open and its kernel idle; accepts JupyterLab's kernel dialog
        (a notebook without kernelspec metadata makes it ask: take its default)."""
        try:
            if self.page.evaluate(_KERNEL_READY_JS):
                self.timings.setdefault("open", time.monotonic() - self._t0)
                self.kernel_id = self.page.evaluate(
                    "() => window.jupyterapp.shell.currentWidget.sessionContext.session.kernel.id")
                return True
            dialog = self.page.locator(".jp-Dialog")
            if dialog.count():
                text = dialog.first.inner_text()
                if "Select Kernel" in text or "kernel" in text.lower():
                    dialog.first.locator(".jp-Dialog-button.jp-mod-accept").first.click()
                else:
                    raise AssertionError(f"{self.name}: JupyterLab shows a dialog: {text[:500]!r}")
        except Exception as exc:   # the page is still loading (navigation, no app yet)
            if isinstance(exc, AssertionError):
                raise
        return False

    def wait_ready(self, timeout_s: float, pump=None) -> None:
        deadline = time.monotonic() + timeout_s
        while not self.kernel_ready():
            if time.monotonic() > deadline:
                raise AssertionError(f"{self.name}: the kernel was not ready (idle) within {timeout_s:.0f} s")
            if pump:
                pump()
            self.page.wait_for_timeout(200)

    # -- running ------------------------------------------------------------------------------
    def start_run(self, cells: list[int] | None = None) -> None:
        """Clear all outputs (so a stale execution count cannot pass for a new one), then run
        every cell (*Run All Cells*, ``cells=None``) or the cells with these indices, in order."""
        page = self.page
        page.evaluate("() => window.jupyterapp.commands.execute('notebook:clear-all-cell-outputs')")
        page.wait_for_function(
            "() => window.jupyterapp.shell.currentWidget.content.widgets"
            ".every(c => c.model.type !== 'code' || c.model.executionCount === null)", timeout=CLEAR_TIMEOUT_MS)
        self.cells = None if cells is None else list(cells)
        self._t_run = time.monotonic()
        if cells is None:
            page.evaluate("() => { window.jupyterapp.commands.execute('notebook:run-all-cells'); }")
        else:
            page.evaluate(_RUN_CELLS_JS, self.cells)
        self.state = "running"

    def run_done(self) -> bool:
        done = bool(self.page.evaluate(_RUN_DONE_JS, self.cells))
        if done and "run" not in self.timings:
            self.timings["run"] = time.monotonic() - self._t_run
        return done

    def finish_run(self, timeout_s: float, settle_s: float = 30, pump=None) -> list[dict]:
        """Wait until the run is done (or stopped at an error); return the per-cell report."""
        deadline = time.monotonic() + timeout_s
        while not self.run_done():
            if time.monotonic() > deadline:
                raise AssertionError(f"{self.name}: the cells did not finish within {timeout_s:.0f} s")
            if pump:
                pump()
            self.page.wait_for_timeout(250)
        self.state = "done"
        report = settle_widgets(self.page, settle_s)
        if self.cells is not None:
            ran = set(self.cells)
            report = [c for c in report if c["index"] in ran]
        return report

    # -- kernel messages (latency split) --------------------------------------------------------
    def log_kernel_messages(self) -> None:
        self.page.evaluate(_KERNEL_LOG_JS)

    def kernel_messages(self, t0: float, t1: float) -> list[dict]:
        return self.page.evaluate(_KERNEL_MESSAGES_JS, [t0, t1])

    # -- cells --------------------------------------------------------------------------------
    def cell(self, index: int):
        """A locator for cell ``index`` (its node gets data-ui-cell)."""
        self.page.evaluate("(i) => window.jupyterapp.shell.currentWidget.content.widgets[i]"
                           ".node.setAttribute('data-ui-cell', String(i))", index)
        return self.page.locator(f'[data-ui-cell="{index}"]')

    def cell_info(self, index: int) -> dict:
        return self.page.evaluate(
            "(i) => { const c = window.jupyterapp.shell.currentWidget.content.widgets[i];"
            " const outs = []; for (let k = 0; k < c.model.outputs.length; k++) outs.push(c.model.outputs.get(k).toJSON());"
            " return {source: c.model.sharedModel.getSource(), count: c.model.executionCount,"
            " state: c.model.executionState, outputs: outs}; }", index)

    def _current_kernel_id(self) -> str | None:
        if self.kernel_id is not None:
            return self.kernel_id
        try:
            return self.page.evaluate(
                "() => { const w = window.jupyterapp && window.jupyterapp.shell.currentWidget;"
                " const k = w && w.sessionContext && w.sessionContext.session && w.sessionContext.session.kernel;"
                " return k ? k.id : null; }")
        except Exception:
            return None

    def close(self) -> None:
        """Close the page and shut the notebook's kernel down, by its id, through the server's
        REST API (whatever state the page is in: a failed test must not leave a busy kernel)."""
        self.detach(keep=False)

    def detach(self, keep: bool = True):
        """Close the notebook (its document, unsaved, and its kernel) but keep the page, with
        JupyterLab loaded, for the next notebook; returns the page, or ``None`` (page closed)
        when ``keep`` is false or the page is not clean afterwards (a dialog, a document left,
        no application).

        Loading JupyterLab is most of the cost of opening a notebook in a new page (6-9 of the
        14-19 CPU-seconds in Chromium on a 2-core Xeon, and 18-25 s of wall time under load)."""
        kernel_id = self._current_kernel_id()
        page = None
        if keep:
            try:
                left = self.page.evaluate(_DETACH_JS)
                if left == 0 and not self.page.locator(".jp-Dialog").count():
                    page = self.page
            except Exception:
                page = None
        if page is None:
            try:
                self.page.close()
            except Exception:
                pass
        if kernel_id:
            shutdown_kernel_by_id(self.server, kernel_id)
        self.state = "closed"
        return page


def shutdown_kernel_by_id(server, kernel_id: str, timeout_s: float = 30) -> None:
    """DELETE /api/kernels/<id>: the server ends that kernel (best effort; the server's own
    teardown ends any kernel left)."""
    import urllib.error
    import urllib.request

    req = urllib.request.Request(f"{server.url}/api/kernels/{kernel_id}?token={server.token}", method="DELETE")
    try:
        urllib.request.urlopen(req, timeout=timeout_s).close()
    except (urllib.error.URLError, OSError):
        pass


def settle_widgets(page, settle_s: float) -> list[dict]:
    """Widget views render asynchronously: give them time to appear (or to fail visibly)."""
    deadline = time.monotonic() + settle_s
    while True:
        report = page.evaluate(_CELL_REPORT_JS)
        settled = all(c["widgetOutputs"] == c["rendered"] for c in report)
        if settled or page_widget_failures(page) or time.monotonic() > deadline:
            return report
        page.wait_for_timeout(100)


def output_text(outputs: list[dict]) -> str:
    """The text of a cell's outputs (streams, text/plain results, errors)."""
    parts = []
    for o in outputs:
        if o.get("output_type") == "stream":
            parts.append(o.get("text", ""))
        elif o.get("output_type") == "error":
            parts.append(f"{o.get('ename')}: {o.get('evalue')}")
        elif "text/plain" in o.get("data", {}):
            parts.append(o["data"]["text/plain"])
    return "".join(parts)


def edit_and_run(nb: LabNotebook, stub: int, check: int, source: str, timeout_s: float = 60) -> str:
    """Type ``source`` into cell ``stub`` through the page, run it and cell ``check`` (Shift+Enter
    twice, as a student does), and return the check cell's output text."""
    page = nb.page
    before = nb.cell_info(check)["count"]
    cell = nb.cell(stub)
    cell.scroll_into_view_if_needed()
    cell.locator(".cm-content").click()           # edit mode in the stub cell
    page.keyboard.press("Control+a")              # the cell's whole text (CodeMirror)
    page.keyboard.insert_text(source)
    typed = nb.cell_info(stub)["source"]
    if typed != source:
        raise AssertionError(f"{nb.name}: typing into cell {stub} gave {typed!r}, not {source!r}")
    page.keyboard.press("Shift+Enter")            # run the stub; the check cell is selected
    active = page.evaluate("() => window.jupyterapp.shell.currentWidget.content.activeCellIndex")
    if active != check:
        raise AssertionError(f"{nb.name}: after Shift+Enter in cell {stub} the active cell is {active}, "
                             f"not the check cell {check}")
    page.keyboard.press("Shift+Enter")            # run the check cell
    deadline = time.monotonic() + timeout_s
    while True:
        info = nb.cell_info(check)
        if info["count"] is not None and info["count"] != before and info["state"] != "running" \
                and info["outputs"]:
            return output_text(info["outputs"])
        if time.monotonic() > deadline:
            raise AssertionError(f"{nb.name}: the check cell {check} did not run within {timeout_s:.0f} s "
                                 f"(state {info['state']}, outputs {output_text(info['outputs'])!r})")
        page.wait_for_timeout(100)


def cell_problems(report: list[dict]) -> list[str]:
    problems = []
    for cell in report:
        where = f"cell {cell['index']} ({cell['source'].splitlines()[0] if cell['source'] else ''!r})"
        for err in cell["errors"]:
            problems.append(f"{where} raised {err}")
        if cell["count"] is None and not cell["errors"]:
            problems.append(f"{where} did not run")
        if cell["widgetOutputs"] != cell["rendered"]:
            problems.append(f"{where}: {cell['widgetOutputs']} widget output(s) but {cell['rendered']} "
                            "rendered (widget extension missing or widget failed to display)")
    return problems


# --------------------------------------------------------------------------- one page, one call

def open_in_lab(page, server, name: str, timeout_s: float) -> None:
    """Open notebook ``name`` in ``page`` (its own workspace) and wait until its kernel is idle."""
    workspace = "ui-" + re.sub(r"[^A-Za-z0-9_-]", "-", Path(name).stem)
    page.goto(f"{server.url}/lab/workspaces/{workspace}/tree/{name}?token={server.token}",
              wait_until="domcontentloaded", timeout=timeout_s * 1000)
    deadline = time.monotonic() + timeout_s
    while not page.evaluate(_KERNEL_READY_JS):
        dialog = page.locator(".jp-Dialog")
        if dialog.count():
            text = dialog.first.inner_text()
            if "Select Kernel" in text or "kernel" in text.lower():
                dialog.first.locator(".jp-Dialog-button.jp-mod-accept").first.click()
            else:
                raise AssertionError(f"{name}: JupyterLab shows a dialog: {text[:500]!r}")
        if time.monotonic() > deadline:
            raise AssertionError(f"{name}: the kernel was not ready (idle) within {timeout_s:.0f} s")
        page.wait_for_timeout(250)


def run_all_cells(page, timeout_s: float, settle_s: float = 30) -> list[dict]:
    """Clear outputs, *Run All Cells*, wait until done; return the per-cell report."""
    page.evaluate("() => window.jupyterapp.commands.execute('notebook:clear-all-cell-outputs')")
    page.wait_for_function(
        "() => window.jupyterapp.shell.currentWidget.content.widgets"
        ".every(c => c.model.type !== 'code' || c.model.executionCount === null)", timeout=CLEAR_TIMEOUT_MS)
    page.evaluate("() => { window.jupyterapp.commands.execute('notebook:run-all-cells'); }")
    page.wait_for_function(_RUN_DONE_JS, arg=None, timeout=timeout_s * 1000, polling=250)
    return settle_widgets(page, settle_s)


def shutdown_kernel(page) -> None:
    """Shut the notebook's kernel down (frees its memory before the next notebook runs)."""
    try:
        page.evaluate("async () => { const w = window.jupyterapp.shell.currentWidget;"
                      " if (w && w.sessionContext) await w.sessionContext.shutdown(); }")
    except Exception:  # the page may already be gone; the server's teardown ends the kernel then
        pass


class LabPool:
    """Several notebooks open at once in the one JupyterLab server.

    ``order`` is the sequence in which the tests will :meth:`take` them. Taking one opens it and
    the next ones up to ``width`` pages in all (each its own page and kernel), and starts their
    cells as soon as their kernels are ready (:meth:`pump`, called while the suite waits or
    between widget moves); so while one notebook's widgets are being moved, the following
    notebooks load and execute. :meth:`release` shuts a notebook's kernel down and closes the
    notebook; its page, with JupyterLab loaded, opens the next notebook (:meth:`LabNotebook.detach`),
    so the application loads about ``width`` times per session, not once per notebook.
    """

    def __init__(self, context, server, order: list[str], cells_of, width: int = 3,
                 kernel_timeout_s: float = 120):
        self.context, self.server, self.order = context, server, list(order)
        self.cells_of, self.width, self.kernel_timeout_s = cells_of, max(1, width), kernel_timeout_s
        self.open: dict[str, LabNotebook] = {}
        self.idle_pages: list = []          # pages of released notebooks, JupyterLab loaded
        self.pages_loaded = 0               # JupyterLab page loads in all

    def _ensure(self, name: str) -> LabNotebook:
        if name not in self.open:
            page = self.idle_pages.pop() if self.idle_pages else None
            self.pages_loaded += page is None
            nb = LabNotebook(self.context, self.server, name, page=page)
            nb.start_open()
            self.open[name] = nb
        return self.open[name]

    def pump(self) -> None:
        """Start the cells of every open notebook whose kernel has become ready."""
        for nb in list(self.open.values()):
            if nb.state != "opening":
                continue
            try:
                if nb.kernel_ready():
                    nb.start_run(self.cells_of(nb.name))
            except Exception as exc:   # reported by that notebook's own test (take), not this one
                nb.state, nb.error = "failed", exc

    def take(self, name: str) -> LabNotebook:
        """Notebook ``name``, opened and its cells started; the next ones are opened too.

        On any failure the notebook is released (page closed, kernel shut down) before the
        error propagates, so a failed notebook never holds a place in the pool."""
        nb = self._ensure(name)
        try:
            if nb.state == "failed":
                raise AssertionError(f"{name}: opening or starting its cells failed: {nb.error!r}")
            if name in self.order:
                i = self.order.index(name)
                for other in self.order[i + 1:]:
                    if len(self.open) >= self.width:
                        break
                    self._ensure(other)
            if nb.state == "opening":
                nb.wait_ready(self.kernel_timeout_s, pump=self.pump)
                nb.start_run(self.cells_of(name))
            self.pump()
        except BaseException:
            self.release(nb)
            raise
        return nb

    def release(self, nb: LabNotebook) -> None:
        page = nb.detach()
        if page is not None:
            self.idle_pages.append(page)
        self.open.pop(nb.name, None)

    def close_all(self) -> None:
        for nb in list(self.open.values()):
            nb.close()
            self.open.pop(nb.name, None)
        for page in self.idle_pages:
            try:
                page.close()
            except Exception:
                pass
        self.idle_pages.clear()
