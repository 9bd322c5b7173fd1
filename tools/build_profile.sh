#!/usr/bin/env bash
# Where a clean build's time goes: configures a fresh build tree with a compiler launcher that logs
# each translation unit's and each link's CPU time (user + system, which a busy machine inflates
# far less than wall time), builds it, and prints the totals by kind and the heaviest steps.
#   tools/build_profile.sh [build-dir] [extra cmake args...]   (default build/profile)
# The log is <build-dir>/build_profile.tsv: seconds, kind (compile|link), target file.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dir="${1:-$here/build/profile}"
shift || true
export SKIP_DEFAULT_XML_FILE=1
rm -rf "$dir"
mkdir -p "$dir"
log="$dir/build_profile.tsv"
launcher="$dir/time_step.sh"
cat >"$launcher" <<'SH'
#!/usr/bin/env bash
# $1.. is the compiler command; the output file follows -o.
out="?"; kind=link; prev=""
for a in "$@"; do
  if [ "$prev" = "-o" ]; then out="$a"; fi
  if [ "$a" = "-c" ]; then kind=compile; fi
  prev="$a"
done
/usr/bin/time -f "%U %S" -o "$0.$$" "$@"
rc=$?
read -r u s <"$0.$$" 2>/dev/null || { u=0; s=0; }
rm -f "$0.$$"
case "$out" in /*) ;; *) out="$PWD/$out" ;; esac
awk -v u="$u" -v s="$s" -v k="$kind" -v o="${out#"$(dirname "$0")"/}" 'BEGIN { printf "%.2f\t%s\t%s\n", u + s, k, o }' \
  >>"$(dirname "$0")/build_profile.tsv"
exit $rc
SH
chmod +x "$launcher"
# The release preset's flags, in another binary directory.
(cd "$here" && cmake --preset release -B "$dir" \
  -DCMAKE_CXX_COMPILER_LAUNCHER="$launcher" -DCMAKE_CXX_LINKER_LAUNCHER="$launcher" "$@" >/dev/null)
start=$(date +%s)
cmake --build "$dir" -j "$(nproc)" >/dev/null
end=$(date +%s)
awk -F'\t' -v wall=$((end - start)) '
  { total += $1; by[$2] += $1; n[$2]++
    k = $3
    if (k ~ /TypeObject/) g = "generated TypeObject"; else if (k ~ /^idl\//) g = "generated types";
    else if (k ~ /^tests\/bench|^bench\//) g = "benchmarks"; else if (k ~ /^tests\/|^tests$/) g = "tests";
    else g = "product"
    grp[g] += $1 }
  END {
    printf "wall %d s on %s cores; CPU %.0f s: compile %.0f s (%d units), link %.0f s (%d links)\n",
      wall, ENVIRON["NPROC"], total, by["compile"], n["compile"], by["link"], n["link"]
    for (g in grp) printf "  %-22s %7.0f s\n", g, grp[g]
  }' NPROC="$(nproc)" "$log"
echo "heaviest steps (CPU s):"
sort -rn "$log" | head -25
