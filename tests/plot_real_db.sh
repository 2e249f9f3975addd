#!/usr/bin/env bash
# tools/plot on a real results database (issue 5): the quick-start campaign
# and a small bulk-solid compaction (for Fig. 10) run into one database, then
# every figure must be written, PNG and PDF, and not be blank.
#   tests/plot_real_db.sh GRAINPRESS_BINARY SOURCE_DIR PYTHON3
set -euo pipefail
bin=$1 root=$2 py=$3
w=$(mktemp -d)
trap 'rm -rf "$w"' EXIT
db="$w/qs/results.sqlite"
"$bin" run "$root/campaigns/quickstart.yaml" --workdir "$w/qs" >"$w/quickstart.log" 2>&1 ||
  { tail -20 "$w/quickstart.log"; exit 1; }
cat >"$w/bulk.yaml" <<'YAML'
name: bulk-tiny
scene:
  bulk:
    side: 6.0
sweep:
  eps_p: [1.0, 0.02]
protocol:
  dt: 0.1
  schedule:
    - {rate: 2.0e-4}
  stop:
    volumetric_strain: 0.09
  thermo_every: 50
YAML
"$bin" run "$w/bulk.yaml" --workdir "$w/bulk" --db "$db" >"$w/bulk.log" 2>&1 || { tail -20 "$w/bulk.log"; exit 1; }
"$py" "$root/tools/plot" "$db" "$w/figs" --dpi 60 >"$w/plot.log" 2>&1 || { cat "$w/plot.log"; exit 1; }
cat "$w/plot.log"
if grep -q skipped "$w/plot.log"; then echo "a figure was skipped"; exit 1; fi
"$py" - "$root/tools" "$w/figs" <<'PY'
import os, sys
sys.path.insert(0, sys.argv[1])
from grainpress_analysis import figures
from matplotlib import image
# Same criterion as tests/python/test_plot.py: a blank (one-colour) image has
# grey-level variance 0, a drawn figure of order 1e-2.
for name, _ in figures.FIGURES:
    png, pdf = (os.path.join(sys.argv[2], name + ext) for ext in (".png", ".pdf"))
    assert os.path.isfile(png) and os.path.isfile(pdf), name
    img = image.imread(png)
    grey = img[..., :3].mean(axis=-1) if img.ndim == 3 else img
    assert grey.var() > 1e-4, f"{name} is blank (variance {grey.var():.2e})"
    print(f"{name}: ok, grey-level variance {grey.var():.3f}")
PY
