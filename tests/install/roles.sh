#!/usr/bin/env bash
# Each role's install on its own, in fresh virtual environments under build/venvs/ (make test-install):
#   server   `pip install .`            publishes the demo bundle, serves it, answers the participant link;
#   process  `pip install '.[process]'` builds the demo survey with no torch installed, identical to build/demo.
# Needs the demo bundle (make bundle; REFERENCE_BUNDLE=DIR compares with another build of the same tree) and the
# web build (make web). Writes only under build/ and a temporary folder.
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
PYTHON=${PYTHON:-python3}
VENVS=$ROOT/build/venvs
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT

# uv (the dev extra's, from PyPI) creates and fills each venv: the same packages from the same index as pip, resolved
# and installed in seconds from its cache instead of a minute or more per role.
UV=${UV:-$ROOT/.venv/bin/uv}
[ -x "$UV" ] || { echo "install-roles: $UV not found: run make python-deps (uv is in the dev extra)" >&2; exit 1; }

fresh_venv() {  # fresh_venv NAME SPEC -> build/venvs/NAME with SPEC installed (not editable: the package alone)
  local t0=$SECONDS
  rm -rf "$VENVS/$1"
  "$UV" venv -q --no-python-downloads --python "$(command -v "$PYTHON")" "$VENVS/$1"
  "$UV" pip install -q --python "$VENVS/$1/bin/python" "$2"
  echo "install-roles: $1: $(du -sh "$VENVS/$1"/lib/python3*/site-packages | cut -f1) of packages in $((SECONDS - t0)) s"
}

absent() {  # absent NAME MODULE... : fail when the venv can import one of them
  "$VENVS/$1/bin/python" - "${@:2}" <<'PY'
import importlib.util, sys
found = [m for m in sys.argv[1:] if importlib.util.find_spec(m) is not None]
sys.exit(f"install-roles: installed although this role must not need it: {found}" if found else 0)
PY
}

# -- server: publish + serve + GET the participant link, from a folder that is not the project -------------------
fresh_venv server "$ROOT"
absent server torch pybullet onnxruntime
export JITTERLAB_INSTANCE=$WORK/instance JITTERLAB_WEB_DIST=$ROOT/web/dist
unset DATABASE_URL
cd "$WORK"
"$VENVS/server/bin/jitterlab" publish "$ROOT/build/demo"
port=$("$VENVS/server/bin/python" -c "import socket; s = socket.socket(); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])")
"$VENVS/server/bin/jitterlab" serve --port "$port" > "$WORK/serve.log" 2>&1 &
server_pid=$!
trap 'kill "$server_pid" 2>/dev/null || true; rm -rf "$WORK"' EXIT
# Up to 120 s for the first answer (a loaded machine takes long to import the server), unless the server exits.
for _ in $(seq 600); do
  curl -fs -o /dev/null "http://127.0.0.1:$port/api/v1/surveys/demo" && break
  kill -0 "$server_pid" 2>/dev/null || break
  sleep 0.2
done
code=$(curl -s -o "$WORK/page.html" -w '%{http_code}' "http://127.0.0.1:$port/s/demo" || true)
asset=$(grep -o 'src="/assets/[^"]*\.js"' "$WORK/page.html" | head -1 | cut -d'"' -f2 || true)
if [ "$code" != 200 ] || [ -z "$asset" ] || [ "$(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$port$asset")" != 200 ]; then
  echo "install-roles: server: /s/demo answered $code (asset '${asset}')" >&2; cat "$WORK/serve.log" >&2; exit 1
fi
kill "$server_pid"
echo "install-roles: server: serves /s/demo and its app from the server-only install"
cd "$ROOT"

# -- process: the builder without torch builds the demo survey, byte for byte the bundle of the full install -------
fresh_venv process "$ROOT[process]"
absent process torch
# From another folder: the installed (not editable) package reads its shipped models as package data.
cd "$WORK"
"$VENVS/process/bin/python" -c 'import os, processing, sys; m = processing.load("deepmimic/walk"); out = processing.smooth(m, "lstm"); assert "torch" not in sys.modules; print(f"install-roles: process: processing.smooth(m, \"lstm\") from {os.getcwd()}: {out.n_frames} frames")'
"$VENVS/process/bin/jitterlab" build "$ROOT/survey_configs/demo.yaml" --out "$WORK/demo" --quiet
"$VENVS/process/bin/python" - "${REFERENCE_BUNDLE:-$ROOT/build/demo}" "$WORK/demo" <<'PY'
# The learned smoother runs from its ONNX export in both installs, so every file must be the same, not just close.
import hashlib, sys
from pathlib import Path
full, torch_free = (Path(p) for p in sys.argv[1:])
def digests(root):
    return {p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in root.rglob("*") if p.is_file() and ".cache" not in p.parts}
a, b = digests(full), digests(torch_free)
differ = sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k))
if differ:
    sys.exit(f"install-roles: process: {len(differ)} of {len(a)} bundle files differ from {full}: {differ[:5]}")
print(f"install-roles: process: built survey_configs/demo.yaml without torch, all {len(a)} files equal to {full}")
PY
