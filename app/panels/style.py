"""The CSS of the debugger's HTML blocks (legends, metric tables, state line)."""

CSS = """<style>
.tv-title{font-size:13px;margin:2px 0 4px}
.tv-state{font-size:13px;line-height:1.3;padding:3px 6px;border-radius:6px;background:#f3f4f6}
.tv-state b{font-weight:600}
.tv-badge{display:inline-block;padding:0 6px;border-radius:8px;color:#fff;font-size:12px}
.tv-legend{font-size:11.5px;line-height:1.6;color:#374151}
.tv-plot-legend{font-size:11.5px;line-height:1.35;color:#374151}
.tv-grid{display:grid;grid-template-columns:1fr 1fr;column-gap:6px;line-height:1.45;
  margin:2px 0 4px;padding:3px 5px;border:1px solid #e5e7eb;border-radius:6px}
.tv-key{display:inline-block;margin-right:9px;white-space:nowrap}
.tv-line{display:inline-block;width:16px;height:0;vertical-align:middle;margin-right:4px}
.tv-fill{display:inline-block;width:12px;height:10px;vertical-align:middle;margin-right:4px;
  border-radius:2px}
.tv-dot{display:inline-block;width:7px;height:7px;border:2px solid #111827;border-radius:50%;
  background:#fff;vertical-align:middle;margin-right:4px}
.tv-muted{color:#6b7280}
.tv-metrics{border-collapse:collapse;width:100%;font-size:12.5px;line-height:1.3}
.tv-metrics td{padding:0 4px;vertical-align:top}
.tv-metrics td.k{color:#4b5563;white-space:nowrap}
.tv-metrics td.v{font-variant-numeric:tabular-nums}
.tv-explain{font-size:12.5px;line-height:1.3}
.tv-warn{color:#92400e;background:#fef3c7;padding:0 5px;border-radius:4px}
.tv-status{font-size:13px;padding:3px 6px;border-radius:6px}
.tv-decision{color:#4c1d95}
.tv-live{font-size:12px;line-height:1.4;padding:2px 6px;border-radius:6px;background:#f3f4f6;
  color:#374151}
.tv-live-running{background:#dbeafe;color:#1e3a8a}
.tv-live-done{background:#dcfce7;color:#14532d}
.tv-live-unsafe{background:#ffedd5;color:#7c2d12;font-weight:500}
.tv-live-failed{background:#fee2e2;color:#7f1d1d}
</style>"""
