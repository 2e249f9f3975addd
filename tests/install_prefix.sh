#!/usr/bin/env bash
# An installed grainpress needs no source tree (issue 23): `cmake --install`
# into a temporary prefix, then, from another temporary directory and with
# nothing pointing back at the source tree, the installed binary validates
# every installed campaign, runs one, and an installed Python tool reads the
# database it wrote.
#   tests/install_prefix.sh CMAKE BUILD_DIR SOURCE_DIR PYTHON3 [tiny|quickstart]
# tiny (the unit test): the tiny bulk campaign of tests/campaign_fixture.hpp,
# seconds. quickstart (the long test): the installed campaigns/quickstart.yaml,
# about a minute on 2 cores.
set -euo pipefail
cmake=$1 build=$2 src=$3 py=$4 mode=${5:-tiny}
w=$(mktemp -d)
trap 'rm -rf "$w"' EXIT
prefix="$w/prefix"
fail() { echo "FAIL: $*"; exit 1; }

"$cmake" --install "$build" --prefix "$prefix" >"$w/install.log" 2>&1 || { cat "$w/install.log"; fail "cmake --install"; }

# What lands where (CMakeLists.txt, the install rules).
for f in bin/grainpress bin/grainpress-plot bin/grainpress-analyse bin/grainpress-accuracy; do
  [[ -x "$prefix/$f" ]] || fail "$f not installed (or not executable)"
done
for f in share/grainpress/python/grainpress_analysis/__init__.py \
         share/grainpress/schemas/campaign.schema.json share/grainpress/schemas/results.sql \
         share/grainpress/schemas/checkpoint.md share/doc/grainpress/README.md share/doc/grainpress/campaigns.md; do
  [[ -f "$prefix/$f" ]] || fail "$f not installed"
done
shipped=("$src"/campaigns/*.yaml)
installed=("$prefix"/share/grainpress/campaigns/*.yaml)
[[ ${#installed[@]} -eq ${#shipped[@]} ]] ||
  fail "${#installed[@]} campaigns installed, ${#shipped[@]} shipped"

# Nothing installed names the source tree (the binary compiles the schema in
# and knows no GP_SOURCE_DIR; the scripts find their package relative to
# themselves).
if grep -rlF "$src" "$prefix"; then fail "the files above name the source tree $src"; fi

# From elsewhere, with no schema override, no Python path, bytecode written
# (so the package's __pycache__ shows which copy was imported).
run="$w/elsewhere"
mkdir -p "$run"
cd "$run"
unset GRAINPRESS_SCHEMA PYTHONPATH PYTHONDONTWRITEBYTECODE PYTHONHOME
export PATH="$prefix/bin:/usr/bin:/bin"

for c in "${installed[@]}"; do
  out=$(grainpress validate "$c" 2>&1) || fail "grainpress validate $c: $out"
  [[ $out == ok ]] || fail "grainpress validate $c printed: $out"
done

# GRAINPRESS_SCHEMA overrides the built-in schema, and a bad one is an error
# naming it (non-zero exit, no fallback to the built-in one).
"$py" - "$prefix/share/grainpress/schemas/campaign.schema.json" "$run/stricter.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["required"].append("only_in_the_override")
s.setdefault("properties", {})["only_in_the_override"] = {"type": "string"}
json.dump(s, open(sys.argv[2], "w"))
PY
qs="$prefix/share/grainpress/campaigns/quickstart.yaml"
if out=$(GRAINPRESS_SCHEMA="$run/stricter.json" grainpress validate "$qs" 2>&1); then
  fail "GRAINPRESS_SCHEMA was not used: $out"
fi
[[ $out == *only_in_the_override* ]] || fail "GRAINPRESS_SCHEMA was not used: $out"
echo '{"type": ' >"$run/broken.json"
for bad in "$run/broken.json" "$run/missing.json"; do
  if out=$(GRAINPRESS_SCHEMA="$bad" grainpress validate "$qs" 2>&1); then fail "GRAINPRESS_SCHEMA=$bad accepted: $out"; fi
  [[ $out == *"$bad"* ]] || fail "GRAINPRESS_SCHEMA=$bad: the error does not name the file: $out"
done

# A run from the installed binary.
if [[ $mode == quickstart ]]; then
  campaign=$qs
else
  # tests/campaign_fixture.hpp's tiny campaign (tiny_campaign_text("[1.0, 0.02]")).
  campaign="$run/tiny.yaml"
  cat >"$campaign" <<'YAML'
name: tiny
scene:
  bulk:
    side: 6.0
effects: [bonds, plasticity, contacts, contact_cubic, damping]
sweep:
  eps_p: [1.0, 0.02]
  seeds: [3]
protocol:
  dt: 0.1
  schedule:
    - {rate: 2.0e-4}
  stop:
    volumetric_strain: 0.09
  thermo_every: 50
measure:
  targets: [0.665, 0.68]
  phi:
    points: 20000
  moduli: {}
  strains:
    bins: 20
  snapshot: true
checkpoint:
  every_seconds: 900
  every_strain: 0.005
  keep: 3
YAML
fi
grainpress run "$campaign" --workdir "$run/campaign" >"$w/run.log" 2>&1 || { tail -20 "$w/run.log"; fail "grainpress run"; }
db="$run/campaign/results.sqlite"
[[ -f $db ]] || fail "no $db after the run"
rows=$("$py" -c "import sqlite3, sys; print(sqlite3.connect(sys.argv[1]).execute('select count(*) from jobs').fetchone()[0])" "$db")
[[ $rows -ge 2 ]] || fail "$rows jobs in $db, expected at least 2"

# The installed tools import the installed package, also through a symlink.
"$py" "$prefix/bin/grainpress-analyse" "$db" >"$w/analyse.log" 2>&1 || { cat "$w/analyse.log"; fail "grainpress-analyse"; }
cat "$w/analyse.log"
# each tool speaks under the name it was started by
grep -q "^grainpress-analyse: " "$w/analyse.log" || fail "grainpress-analyse's messages do not carry its name"
[[ -d "$prefix/share/grainpress/python/grainpress_analysis/__pycache__" ]] ||
  fail "grainpress-analyse did not import the installed package"
# A figure from the run's rows, through a symlink to the installed script:
# the bulk solid's Fig. 10 for the tiny campaign, the packing's Fig. 3 for the
# quick start (tests/plot_real_db.sh checks what the figures show).
ln -s "$prefix/bin/grainpress-plot" "$run/plot-link"
fig=$([[ $mode == quickstart ]] && echo fig03_pressure || echo fig10_bulk)
"$py" "$run/plot-link" "$db" "$run/figs" --only "$fig" --dpi 40 >"$w/plot.log" 2>&1 || { cat "$w/plot.log"; fail "grainpress-plot"; }
[[ -s "$run/figs/$fig.png" ]] || { cat "$w/plot.log"; fail "grainpress-plot wrote no $fig.png"; }
grep -q "^plot-link: wrote " "$w/plot.log" || { cat "$w/plot.log"; fail "grainpress-plot's messages do not carry the name it was started by"; }
# The third tool, started through its #! line.
"$prefix/bin/grainpress-accuracy" --help >"$w/help.log" 2>&1 || { cat "$w/help.log"; fail "grainpress-accuracy --help"; }
grep -q "^usage: grainpress-accuracy " "$w/help.log" || { cat "$w/help.log"; fail "grainpress-accuracy --help names another program"; }
grep -q "tools/" "$w/help.log" && { cat "$w/help.log"; fail "grainpress-accuracy --help speaks of tools/"; }
echo "installed into $prefix: ok"
