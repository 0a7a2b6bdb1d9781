"""Chapter 7 MRAS adaptation-gain widget, exercised headlessly."""

import ipywidgets
import matplotlib.pyplot as plt

from helpers import adaptive as ad
from helpers.widgets import ViewResult


def _controls(w):
    return {c.description: c for c in w.children if isinstance(c, ipywidgets.ValueWidget)}


def test_mras_widget():
    plt.close("all")
    w = ad.mras_widget()
    c = _controls(w)
    assert set(c) == {"adaptation gain", "command amplitude"}
    assert all(ctrl.continuous_update is False for ctrl in c.values())
    assert isinstance(w.result, ViewResult)
    assert w.result.readout.startswith("gamma=1 amplitude=1: final parameter error 1.06")
    c["adaptation gain"].value = 100.0
    assert "RAN AWAY" in w.result.readout and "final parameter error inf" in w.result.readout
    c["adaptation gain"].value = 20.0
    assert w.result.data["final_error"] < 1e-3
    c["command amplitude"].value = 2.0
    assert w.result.data["final_error"] > 10
    assert "\n" not in w.result.readout
    assert plt.get_fignums() == []
