#!/usr/bin/env bash
# Bakes one corpus with two curvbake binaries and compares the outputs byte for byte.
#   scripts/compare-bakes.sh OLD_BIN NEW_BIN [WORK_DIR]
# Corpus: every fixture, the shared real meshes (../shared/real-meshes, when present) and a
# noisy copy of each OBJ; flag sets: every preset, cotan, principal, every pack mode, a world
# space bake and a weld tolerance. Prints the count compared and every difference; exit 1 on
# any difference or when the two binaries disagree on success.
set -euo pipefail
old=$(realpath "$1"); new=$(realpath "$2")
work=${3:-$(mktemp -d)}
cd "$(dirname "$0")/.."
mkdir -p "$work/in"

inputs=()
for f in fixtures/generated/*.glb fixtures/generated/*.gltf fixtures/gltf-samples/*.gltf fixtures/real-meshes/*.obj; do
  inputs+=("$f")
done
if [[ -d ../shared/real-meshes ]]; then
  for f in ../shared/real-meshes/*.obj; do
    [[ -e fixtures/real-meshes/$(basename "$f") ]] || inputs+=("$f")
  done
fi
# Noisy copies: each vertex line moved by a fixed pseudo-random 0.3 % of its coordinates.
for f in fixtures/real-meshes/*.obj; do
  out="$work/in/noisy_$(basename "$f")"
  awk 'BEGIN{s=12345} /^v /{for(i=2;i<=4;i++){s=(s*1103515245+12345)%2147483648; $i=$i*(1+0.003*(s/2147483648-0.5))}} {print}' "$f" >"$out"
  inputs+=("$out")
done

flagsets=(
  ""
  "--preset fast"
  "--preset balanced"
  "--preset accurate"
  "--method cotan"
  "--principal"
  "--pack texcoord:3"
  "--pack color:g --replace-vertex-colors"
  "--pack color1"
  "--pack portable"
  "--normalize bbox --space mesh"
  "--weld-tolerance 1e-4 --rings 3 --degree 3 --smooth 4"
)

compared=0; differ=0
for f in "${inputs[@]}"; do
  for k in "${!flagsets[@]}"; do
    flags=${flagsets[$k]}
    stem=$(basename "${f%.*}")_$k
    a="$work/old/$stem.glb"; b="$work/new/$stem.glb"
    mkdir -p "$work/old" "$work/new"
    # shellcheck disable=SC2086
    ra=0; "$old" bake "$f" -o "$a" -q $flags 2>"$work/old/$stem.err" || ra=$?
    # shellcheck disable=SC2086
    rb=0; "$new" bake "$f" -o "$b" -q $flags 2>"$work/new/$stem.err" || rb=$?
    compared=$((compared + 1))
    if [[ $ra -ne $rb ]]; then
      echo "DIFF exit $ra vs $rb: $f $flags"; differ=$((differ + 1)); continue
    fi
    if [[ $ra -eq 0 ]] && ! cmp -s "$a" "$b"; then
      echo "DIFF bytes: $f $flags"; differ=$((differ + 1))
    fi
  done
done
echo "compared $compared bakes ($((${#inputs[@]})) inputs x ${#flagsets[@]} flag sets): $differ differ"
[[ $differ -eq 0 ]]
