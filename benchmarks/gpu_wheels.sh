#!/usr/bin/env bash
# The offline wheel kit for a GPU machine without a registry (issue 32): downloads exactly the wheels
# that its image lacks for zoco's core, [mjx] and [warp] (CPython 3.12, x86-64 Linux), prints each
# size, and keeps only what fits beside the working tree in the 64 MiB that travels with a run.
#
#   bash benchmarks/gpu_wheels.sh DIR       # on a machine that reaches the package registry
#
# The image already has jax/jaxlib (CUDA), numpy, scipy, h5py, matplotlib, pillow, rich, typer,
# pyyaml, typing-extensions, absl-py, etils and pytest, so everything is fetched with --no-deps from
# the explicit lists below. Versions are the ones zoco was tested with (MuJoCo 4.0.1); mujoco's
# glfw, pyopengl and mujoco-studio (viewer and rendering) are left out: a rollout check needs none.
# DIR should lie outside the repository or in a folder that git ignores; never commit wheels.
# Environment: GPU_KIT_BUDGET_MIB (default 64), GPU_KIT_TREE_BYTES (default: measured with git).
set -euo pipefail

dir=${1:?usage: bash benchmarks/gpu_wheels.sh DIR}
budget_mib=${GPU_KIT_BUDGET_MIB:-64}
python=${PYTHON:-python3}

CORE=(mujoco==4.0.1 mujoco-core==4.0.1 pydantic==2.13.4 pydantic-core==2.46.4 annotated-types==0.7.0
      typing-inspection==0.4.2)
MJX=(mujoco-mjx==3.17.0 trimesh==5.2.5)   # trimesh: mujoco.mjx imports it for meshes
WARP=(mujoco-warp==4.0.0 warp-lang==1.19.0)
KIT=(CORE MJX WARP)

# pip matches a manylinux tag exactly, so name every level; the wheels it picks need glibc 2.28 at
# most (warp-lang, mujoco-core), which any current GPU image has.
PLATFORMS=()
for tag in manylinux_2_39 manylinux_2_35 manylinux_2_34 manylinux_2_28 manylinux_2_27 manylinux_2_24 \
           manylinux_2_17 manylinux2014 manylinux1; do
  PLATFORMS+=(--platform "${tag}_x86_64")
done

mib() { awk -v b="$1" 'BEGIN { printf "%.2f", b / 1048576 }'; }

mkdir -p "$dir"
declare -A group_bytes
for group in "${KIT[@]}"; do
  declare -n specs=$group
  "$python" -m pip download -q --disable-pip-version-check --no-deps --only-binary=:all: \
    --python-version 3.12 --implementation cp --abi cp312 --abi abi3 --abi none "${PLATFORMS[@]}" \
    --platform any -d "$dir" "${specs[@]}"
  bytes=0
  for spec in "${specs[@]}"; do
    name=${spec%%==*}
    file=$(ls "$dir"/"${name//-/_}"-"${spec##*==}"-*.whl 2>/dev/null | head -1 || true)
    [[ -n $file ]] || { echo "missing wheel for $spec in $dir" >&2; exit 1; }
    size=$(stat -c %s "$file")
    bytes=$((bytes + size))
    printf '%-5s %-26s %7s MiB  %s\n' "$group" "$spec" "$(mib "$size")" "$(basename "$file")"
  done
  group_bytes[$group]=$bytes
done

# What travels besides the wheels: the working tree (tracked and untracked files git does not ignore).
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
if [[ -z ${GPU_KIT_TREE_BYTES:-} ]]; then
  GPU_KIT_TREE_BYTES=$(cd "$root" && git ls-files -co --exclude-standard -z | du -cb --files0-from=- | tail -1 | cut -f1)
fi
budget=$((budget_mib * 1048576 - GPU_KIT_TREE_BYTES))

total=$((group_bytes[CORE] + group_bytes[MJX] + group_bytes[WARP]))
echo "core $(mib "${group_bytes[CORE]}") MiB, mjx $(mib "${group_bytes[MJX]}") MiB, warp $(mib "${group_bytes[WARP]}") MiB;" \
     "total $(mib $total) MiB; working tree $(mib "$GPU_KIT_TREE_BYTES") MiB; room for wheels $(mib $budget) MiB" \
     "of ${budget_mib} MiB"

if ((total <= budget)); then
  echo "fits: core + mjx + warp"
  exit 0
fi
if ((group_bytes[CORE] + group_bytes[MJX] > budget)); then
  echo "does not fit: even core + mjx ($(mib $((group_bytes[CORE] + group_bytes[MJX]))) MiB) exceed the room" >&2
  exit 1
fi
for spec in "${WARP[@]}"; do
  name=${spec%%==*}
  rm -f "$dir"/"${name//-/_}"-"${spec##*==}"-*.whl
done
echo "does not fit with warp: the warp backend stays out (${WARP[*]}: $(mib "${group_bytes[WARP]}") MiB);" \
     "kept core + mjx, $(mib $((group_bytes[CORE] + group_bytes[MJX]))) MiB"
