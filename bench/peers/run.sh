#!/usr/bin/env bash
# lobe beside Mitsuba 3 (llvm_ad_rgb and scalar_rgb), Cycles (bpy) and Embree (embreex) on the
# bench scenes, on this machine, in one run:
#
#   bash bench/peers/run.sh                  # everything: ~30 min on 2 cores
#   bash bench/peers/run.sh --only bunny --no-scalar
#   bash bench/peers/run.sh --rays-only      # rays and BVH builds beside Embree only: ~1.5 min
#   bash bench/peers/run.sh --same-brdf      # images against Mitsuba with lobe's BRDF (same_brdf.py): ~6 min
#   bash bench/peers/run.sh --equal-error    # lobe and Mitsuba llvm at equal error, every sampler (equal_error.py)
#
# Installs the peers from PyPI into target/peers-venv (once; bpy only for a run with Cycles).
# Mitsuba's llvm variant needs a shared libLLVM: Debian 12's LLVM 14 and 15 abort on AVX-512
# machines ("Cannot select ... fminimum"), LLVM 19 works (`apt-get install libllvm19`); set
# DRJIT_LIBLLVM_PATH to use another. Prints the tables of docs/performance.md; results in target/peers/results.json.
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=target/peers-venv
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q mitsuba==3.9.1 embreex==4.4.0.post1 numpy==1.26.4 scipy==1.13.1
fi
# bpy (Cycles) is a whole Blender: installed only for a run that renders with it.
cycles=yes
for arg in "$@"; do
    case "$arg" in --no-cycles | --rays-only | --same-brdf | --equal-error) cycles=no ;; esac
done
if [ "$cycles" = yes ] && ! "$venv/bin/pip" show -q bpy >/dev/null 2>&1; then
    "$venv/bin/pip" install -q bpy==5.0.1 || echo "bpy (Cycles) did not install; run with --no-cycles" >&2
fi
# same_brdf.py's statistics; a virtualenv made before it was needed gets it now.
"$venv/bin/python" -c "import scipy" 2>/dev/null || "$venv/bin/pip" install -q scipy==1.13.1
if [ -z "${DRJIT_LIBLLVM_PATH:-}" ]; then
    for lib in /usr/lib/x86_64-linux-gnu/libLLVM.so.19.1 /usr/lib/x86_64-linux-gnu/libLLVM-19.so; do
        [ -e "$lib" ] && export DRJIT_LIBLLVM_PATH="$lib" && break
    done
fi
[ -n "${DRJIT_LIBLLVM_PATH:-}" ] || echo "no libLLVM 19 found: Mitsuba's llvm variant may abort (apt-get install libllvm19)" >&2
cargo build --release --quiet
./target/release/lobe bench --generate
script=compare.py
case "${1:-}" in
    --same-brdf) script=same_brdf.py; shift ;;
    --equal-error) script=equal_error.py; shift ;;
esac
exec "$venv/bin/python" "bench/peers/$script" "$@"
