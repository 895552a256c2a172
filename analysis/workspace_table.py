"""Print the headline numbers of the studies written by ``workspace_full.py`` (OUT/NAME/summary.json).

    .venv/bin/python analysis/workspace_table.py out/ws_full
"""

import json
import sys
from pathlib import Path

root = Path(sys.argv[1])
timings = json.loads((root / "timings.json").read_text()) if (root / "timings.json").exists() else {}
for d in sorted(p for p in root.iterdir() if (p / "summary.json").exists()):
    s = json.loads((d / "summary.json").read_text())
    t = timings.get(d.name, {})
    head = f"{d.name:<22} {t.get('wall_s', float('nan')):7.1f} s load {t.get('load_before', [float('nan')])[0]:5.1f}"
    if "volume_m3" in s:
        print(head, f"h_max {s['h_max_m']} m, h_start {s['h_start_m']}, volume {s['volume_m3'] * 1e3:.2f} dm3, max area {s['max_area_m2'] * 1e4:.0f} cm2,"
              f" convex {s['convex_layers']}/{s['convex_layers'] + s['nonconvex_layers']} {s['convex_heights_m']}, res {s['resolution']}, stops {s['stopped_by']}")
    else:
        print(head, f"torsion span {s['torsion_span_rad']:.3f} rad {s['torsion_interval_rad']}, zero-torsion tilt min {s['zero_torsion_min_tilt_rad']} max {s['zero_torsion_max_tilt_rad']} rad,"
              f" best section {s.get('best_torsion_section')}, res {s['resolution']}, stops {s['stopped_by']}")
