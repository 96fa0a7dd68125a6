#!/usr/bin/env bash
# The GPU check (issue 32) on a machine without a package registry: installs the wheels that
# benchmarks/gpu_wheels.sh downloaded, makes zoco importable, shows the device, and runs
# benchmarks/gpu_check.py in one process under five minutes.
#
#   bash benchmarks/gpu_check.sh WHEELDIR [OUT] [gpu_check.py options, e.g. --small]
#
# OUT defaults to $OUT, else ./gpu-check. The wheels go into a folder of their own on PYTHONPATH
# (GPU_KIT_SITE, default $TMPDIR or /tmp), so the image's own packages stay as they are.
set -uo pipefail

wheels=${1:?usage: bash benchmarks/gpu_check.sh WHEELDIR [OUT] [options]}
shift
out=${OUT:-$PWD/gpu-check}
if [[ $# -gt 0 && $1 != --* ]]; then out=$1; shift; fi
python=${PYTHON:-python3}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
site=${GPU_KIT_SITE:-${TMPDIR:-/tmp}/zoco-gpu-site}
cd "$root" || exit 1

shopt -s nullglob
kit=("$wheels"/*.whl)
((${#kit[@]})) || { echo "no wheels in $wheels: run benchmarks/gpu_wheels.sh first" >&2; exit 1; }
rm -rf "$site" && mkdir -p "$site"
# No index, no dependencies: exactly the kit, on top of what the image has.
"$python" -m pip install -q --disable-pip-version-check --no-index --no-deps --no-compile --upgrade \
  --find-links "$wheels" --target "$site" "${kit[@]}" || exit 1
export PYTHONPATH="$site${PYTHONPATH:+:$PYTHONPATH}"

# zoco reads its version from its installed metadata (zoco/__init__.py, manifest.py): install it
# editable; where that fails (no setuptools, a read-only environment), put src on the path and give
# it a minimal dist-info of its own.
if ! "$python" -m pip install -q --disable-pip-version-check --no-index --no-deps --no-build-isolation -e . \
     >"$site/zoco-install.log" 2>&1; then
  version=$(sed -n 's/^version = "\(.*\)"/\1/p' pyproject.toml)
  mkdir -p "$site/zoco-$version.dist-info"
  printf 'Metadata-Version: 2.1\nName: zoco\nVersion: %s\n' "$version" >"$site/zoco-$version.dist-info/METADATA"
  export PYTHONPATH="$root/src:$PYTHONPATH"
  echo "# pip install -e . failed (see $site/zoco-install.log): zoco from src with a metadata shim"
fi
"$python" -c "import zoco, mujoco; print('# zoco', zoco.__version__, 'from', zoco.__file__, '| mujoco', mujoco.__version__)" \
  || exit 1

if command -v nvidia-smi >/dev/null; then
  nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader
fi
"$python" -c "import jax; print('# jax', jax.__version__, jax.devices())" || echo "# jax does not import"

PYTHONUNBUFFERED=1 timeout 300 "$python" benchmarks/gpu_check.py "$out" "$@"
rc=$?
if ((rc == 124)); then
  echo "# the check ran past its five minutes; the parts it finished are in $out"
fi
exit $rc
