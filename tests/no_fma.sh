#!/bin/sh
# Determinism by construction (CMakeLists.txt, practices.md): the library's floating-point
# operations round one by one, so every SIMD path (scalar, AVX2, AVX-512) and every thread
# count gives the same bits. -ffp-contract=off is not enough on its own: with flags that
# enable FMA (-march=native, -march=x86-64-v3), GCC 12's vectorizer still fuses
# multiply-add pairs into vfmaddsub (found in Grains::update_world; docs/performance.md,
# "A walk from the last step's crossings"). This check fails for any fused instruction
# in the library's code (x86-64 mnemonics: vfmadd*, vfmsub*, vfnmadd*, vfnmsub*).
set -eu
lib="$1"
fused=$(objdump -d --no-show-raw-insn "$lib" | awk '
  /^[0-9a-f]+ <.*>:$/ { fn = substr($2, 1, length($2) - 1) }
  /\tvfn?m(add|sub)/ { n[fn]++ }
  END { for (f in n) printf "%s: %d fused multiply-add instructions\n", f, n[f] }')
if [ -n "$fused" ]; then
  echo "no_fma: $lib has fused multiply-add instructions, which change results by an ulp:"
  echo "$fused"
  echo "(built with flags that enable FMA? the library is built for the x86-64 baseline and"
  echo " chooses its vector instructions at run time)"
  exit 1
fi
echo "no_fma: no fused multiply-add in $lib"
