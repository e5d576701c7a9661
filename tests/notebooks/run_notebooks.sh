#!/bin/sh
# Executes every notebook notebooks/0*.ipynb headless on the sweep shipped in notebooks/data/
# (CTest test `notebooks`, tests/CMakeLists.txt). Fails when a cell raises, when a cell runs
# longer than 120 s, or when an executed notebook has no figure.
#   sh tests/notebooks/run_notebooks.sh REPO [JUPYTER_NBCONVERT] [GRANMIX_EXE]
set -eu
repo=$(cd "$1" && pwd)
nbconvert=${2:-jupyter-nbconvert}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/granmix_notebooks.XXXXXX")
trap 'rm -rf "$tmp"' EXIT INT TERM

export PATH="/usr/bin:$PATH"             # Debian's python3 with numpy/h5py/matplotlib
export GRANMIX_SWEEP="$repo/notebooks/data"
unset GRANMIX_SAVE_FIGURES || true        # never overwrite docs/figures from the test
export MPLBACKEND=Agg
export JUPYTER_RUNTIME_DIR="$tmp/runtime"
export IPYTHONDIR="$tmp/ipython"
export PYDEVD_DISABLE_FILE_VALIDATION=1
if [ $# -ge 3 ] && [ -x "$3" ]; then export GRANMIX_EXE="$3"; fi

cd "$repo/notebooks"
set -- 0*.ipynb
[ -e "$1" ] || { echo "no notebooks in $repo/notebooks"; exit 1; }
start=$(date +%s)
"$nbconvert" --to notebook --execute --ExecutePreprocessor.timeout=120 \
  --ExecutePreprocessor.kernel_name=python3 --output-dir "$tmp/out" "$@" 2>"$tmp/log" || {
  cat "$tmp/log"; exit 1; }
end=$(date +%s)

/usr/bin/python3 - "$tmp/out" "$@" <<'EOF'
import sys, nbformat
from pathlib import Path
out, names = Path(sys.argv[1]), sys.argv[2:]
failed = 0
for n in names:
    p = out / n
    if not p.exists():
        print(f"{n}: not written"); failed += 1; continue
    nb = nbformat.read(p, as_version=4)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    images = sum("image/png" in o.get("data", {}) for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []))
    claims = sum(c.cell_type == "markdown" and "paper" in c.source for c in nb.cells)
    print(f"{n}: {images} figures, {claims} claims, {len(errors)} errors")
    if errors or images == 0:
        failed += 1
print(f"{len(names) - failed} passed, {failed} failed")
sys.exit(1 if failed else 0)
EOF
echo "notebooks executed in $((end - start)) s"
