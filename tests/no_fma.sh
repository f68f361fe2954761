#!/bin/sh
# Determinism by construction (CMakeLists.txt, practices.md): the library's floating-point
# operations round one by one, so every SIMD path (scalar, AVX2, AVX-512) and every thread
# count gives the same bits. -ffp-contract=off is not enough on its own: with flags that
# enable FMA (-march=native, -march=x86-64-v3), GCC 12's vectorizer still fuses
# multiply-add pairs into vfmaddsub (found in Grains::update_world; docs/performance.md,
# "A walk from the last step's crossings"). This check fails for any fused instruction
# in the library's code (x86-64 mnemonics: vfmadd*, vfmsub*, vfnmadd*, vfnmsub*; the test
# is registered on x86-64 only). std::fma, exact by definition, is a libm call in a
# baseline build; inlined by such flags, it is reported too.
# Usage: no_fma.sh OBJDUMP LIBRARY
set -eu
objdump="$1"
lib="$2"
listing=$(mktemp)
trap 'rm -f "$listing"' EXIT
if ! "$objdump" -d --no-show-raw-insn "$lib" > "$listing"; then
  echo "no_fma: '$objdump -d $lib' failed"
  exit 1
fi
functions=$(grep -c '^[0-9a-f]* <.*>:$' "$listing" || true)
if [ "$functions" -eq 0 ]; then
  echo "no_fma: no function found in the disassembly of $lib"
  exit 1
fi
fused=$(awk '
  /^[0-9a-f]+ <.*>:$/ { fn = substr($2, 1, length($2) - 1) }
  /\tvfn?m(add|sub)/ { n[fn]++ }
  END { for (f in n) printf "%s: %d fused multiply-add instructions\n", f, n[f] }' "$listing")
if [ -n "$fused" ]; then
  echo "no_fma: $lib has fused multiply-add instructions (each rounds once where the"
  echo "separate multiply and add round twice, so the bits differ from the other paths):"
  echo "$fused"
  echo "(built with flags that enable FMA? the library is built for the x86-64 baseline and"
  echo " chooses its vector instructions at run time)"
  exit 1
fi
echo "no_fma: no fused multiply-add in the $functions functions of $lib"
