#!/usr/bin/env bash
# PNG copies of a run's SVG figures (RUN/figures/*.svg -> *.png), rendered by
# Debian's headless Chromium at twice the SVG's size, for readers and
# documents that want picture files.
#   scripts/figures_png.sh RUN [more RUNs]
set -euo pipefail
[ -x /usr/bin/chromium ] || { echo "figures_png: /usr/bin/chromium missing (scripts/install_deps.sh installs it)" >&2; exit 1; }
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
for run in "$@"; do
  shopt -s nullglob
  svgs=("$run"/figures/*.svg)
  [ ${#svgs[@]} -gt 0 ] || { echo "figures_png: no SVG in $run/figures (run pathfollow report $run)" >&2; exit 1; }
  for svg in "${svgs[@]}"; do
    # The SVG's own size, from its root element (width="W" height="H").
    read -r w h < <(grep -o -m1 '<svg[^>]*' "$svg" | sed -E 's/.*width="([0-9.]+)".*height="([0-9.]+)".*/\1 \2/')
    w=${w%.*}; h=${h%.*}
    html="$profile/page.html"
    printf '<html><body style="margin:0;background:#fff"><img src="file://%s" width="%s" height="%s"></body></html>' \
      "$(realpath "$svg")" "$w" "$h" > "$html"
    timeout 120 /usr/bin/chromium --headless --no-sandbox --disable-gpu --no-first-run \
      --disable-background-networking --user-data-dir="$profile/chrome" --force-device-scale-factor=2 \
      --hide-scrollbars --window-size="$w,$h" --screenshot="${svg%.svg}.png" "file://$html" > /dev/null 2>&1
    echo "figures_png: ${svg%.svg}.png"
  done
done
