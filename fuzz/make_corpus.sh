#!/bin/sh
# Seed corpus for the fuzz targets: copies the models in tests/data and the committed inputs
# of fuzz/corpus (and fuzz/crashes) into OUT/vtu and OUT/ex.
#   fuzz/make_corpus.sh [OUT]   (default: build-fuzz/corpus)
# The two-file legacy EX model (cap_lv_16) becomes one input: the .exnode text, a line
# "%%split%%", then the .exelem text (fuzz_ex.cpp splits it again).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
data="$root/tests/data"
out=${1:-"$root/build-fuzz/corpus"}
mkdir -p "$out/vtu" "$out/ex"
for f in "$data"/vtu/*.vtu "$here"/corpus/vtu/*; do
  [ -f "$f" ] && cp "$f" "$out/vtu/"
done
for f in "$data"/ex/*/*.exf "$data"/ex/*/*.ex2 "$data"/ex/*/*.exfile "$here"/corpus/ex/* \
         "$here"/crashes/ex/*; do
  [ -f "$f" ] && cp "$f" "$out/ex/"
done
for d in "$data"/ex/*/; do
  node=$(ls "$d"*.exnode 2>/dev/null | head -n 1 || true)
  elem=$(ls "$d"*.exelem 2>/dev/null | head -n 1 || true)
  if [ -n "$node" ] && [ -n "$elem" ]; then
    { cat "$node"; printf '\n%%%%split%%%%\n'; cat "$elem"; } > "$out/ex/$(basename "$d").split"
  fi
done
chmod -R u+w "$out"
echo "corpus: $(ls "$out/vtu" | wc -l) VTU inputs, $(ls "$out/ex" | wc -l) EX inputs in $out"
