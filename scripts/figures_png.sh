#!/usr/bin/env bash
# PNG copies of a run's SVG figures (DIR/figures/*.svg -> *.png) at twice the
# SVG's size, for readers and documents that want picture files. Rendered by
# rsvg-convert (Debian librsvg2-bin; scripts/install_deps.sh installs it).
#   scripts/figures_png.sh DIR [more DIRs]
set -euo pipefail
command -v rsvg-convert > /dev/null ||
  { echo "figures_png: rsvg-convert missing (scripts/install_deps.sh installs librsvg2-bin)" >&2; exit 1; }
for dir in "$@"; do
  shopt -s nullglob
  svgs=("$dir"/figures/*.svg)
  [ ${#svgs[@]} -gt 0 ] || { echo "figures_png: no SVG in $dir/figures (run pathfollow report $dir)" >&2; exit 1; }
  for svg in "${svgs[@]}"; do
    png="${svg%.svg}.png"
    # Into a temporary file first, so a failed conversion leaves no half PNG.
    rsvg-convert --zoom 2 --background-color white --output "$png.tmp" "$svg"
    mv "$png.tmp" "$png"
    echo "figures_png: $png"
  done
done
