"""The Parameters tab (left): safety zone, geometry method, shaping, comfort
thresholds and weights. Every change recomputes everything at once."""

from __future__ import annotations

import trajeval_viz as tv

from .. import plots
from . import Panel


class ParametersPanel(Panel):
    def __init__(self, app):
        super().__init__(app)
        gui = self.gui
        with gui.add_folder("Weights and comfort"):
            self.w1 = gui.add_number("w1 (time)", 1.0, min=0.0, max=1e6, step=0.1)
            self.w2 = gui.add_number("w2 (safety)", 1.0, min=0.0, max=1e6, step=0.1)
            self.tau_long = gui.add_number("τ_long (m/s³)", 0.9, min=0.0, max=20.0, step=0.05)
            self.tau_lat = gui.add_number("τ_lat (m/s³)", 0.9, min=0.0, max=20.0, step=0.05)
        with gui.add_folder("Safety zone and geometry"):
            self.ttc = gui.add_slider("TTC threshold (s)", 0.0, 5.0, 0.1, 1.5)
            self.d_safe = gui.add_slider("d_safe (m)", 0.0, 3.0, 0.05, 0.5)
            self.length = gui.add_number(
                "Length (m, 0: as recorded)", 0.0, min=0.0, max=30.0, step=0.1
            )
            self.width = gui.add_number(
                "Width (m, 0: as recorded)", 0.0, min=0.0, max=5.0, step=0.1
            )
            self.samples = gui.add_slider("Samples N", 8, 512, 8, 64)
            self.method = gui.add_dropdown("Method", tv.METHODS, initial_value="paper")
            self.continuous = gui.add_checkbox(
                "Check between samples",
                False,
                hint="exact contact and sup Int between the time samples (docs/metrics.md)",
            )
        with gui.add_folder("Shaping β and ψ", expand_by_default=False):
            self.beta_m = gui.add_number("β M", 1.0, min=0.01, max=100.0, step=0.1)
            self.beta_p = gui.add_number("β p", 5.0, min=0.01, max=100.0, step=0.1)
            self.beta_alpha = gui.add_number("β α", 0.5, min=0.01, max=10.0, step=0.05)
            self.beta_plot = gui.add_uplot(**plots.beta_plot(self.s.evaluation), height=150)
            self.beta_legend = gui.add_html(
                '<div class="tv-plot-legend">'
                + plots.swatch((37, 99, 235), "β(x) = C_safe for max Int x")
                + ' <span class="tv-key">● the current max Int</span></div>'
            )
            self.psi_m = gui.add_number("ψ M", 1.0, min=0.01, max=100.0, step=0.1)
            self.psi_p = gui.add_number("ψ p", 5.0, min=0.01, max=100.0, step=0.1)
        for handle in self._controls():
            handle.on_update(app.guarded(self._on_change))

    def _controls(self):
        return (
            self.ttc, self.d_safe, self.length, self.width, self.samples, self.method,
            self.continuous, self.w1, self.w2, self.tau_long, self.tau_lat,
            self.beta_m, self.beta_p, self.beta_alpha, self.psi_m, self.psi_p,
        )  # fmt: skip

    def sync(self) -> None:
        p = self.s.params
        for handle, value in zip(
            self._controls(),
            (
                p.ttc_th,
                p.d_safe,
                p.length or 0.0,
                p.width or 0.0,
                p.samples,
                p.method,
                p.continuous,
                p.w1,
                p.w2,
                p.tau_long,
                p.tau_lat,
                p.beta.M,
                p.beta.p,
                p.beta.alpha,
                p.psi.M,
                p.psi.p,
            ),  # fmt: skip
            strict=True,
        ):
            handle.value = value

    def refresh(self) -> None:
        plots.apply(self.beta_plot, plots.beta_plot(self.s.evaluation))

    def changes(self) -> dict:
        """The parameter overrides the controls state."""
        return {
            "ttc_th": float(self.ttc.value),
            "d_safe": float(self.d_safe.value),
            "length": float(self.length.value) or None,
            "width": float(self.width.value) or None,
            "samples": int(self.samples.value),
            "method": self.method.value,
            "continuous": bool(self.continuous.value),
            "beta": {
                "M": float(self.beta_m.value),
                "p": float(self.beta_p.value),
                "alpha": float(self.beta_alpha.value),
            },
            "psi": {"M": float(self.psi_m.value), "p": float(self.psi_p.value)},
            "tau_long": float(self.tau_long.value),
            "tau_lat": float(self.tau_lat.value),
            "w1": float(self.w1.value),
            "w2": float(self.w2.value),
        }

    def _on_change(self, _event) -> None:
        before, self.s.changes = self.s.params, self.changes()
        if self.app.live.auto.value:  # the round's first best redraws everything (~60 ms)
            self.s.recompute()
        else:
            self.app.recompute()
        self.app.compare.worker.request()  # the Compare tab follows in the background
        self.app.live.changed(set(self.s.changed_params(since=before)))
