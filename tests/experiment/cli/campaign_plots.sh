#!/bin/sh
# `softshape experiment` on a campaign spec runs python/plot_campaign.py: the four campaign plots
# are written. Exit 77 (skipped) without matplotlib.
# Usage: campaign_plots.sh <softshape> <spec.yaml> <scratch folder>
set -eu
cli=$1
spec=$2
tmp=$3
/usr/bin/python3 -c "import matplotlib" 2>/dev/null || { echo "no matplotlib: skipped"; exit 77; }
rm -rf "$tmp"
"$cli" experiment "$spec" --no-logs --jobs 2 --out "$tmp" >"$tmp.log" 2>&1 || [ $? -eq 1 ]
grep -q "plots in $tmp/sv1/small/plots" "$tmp.log" || { cat "$tmp.log"; exit 1; }
for p in campaign_pass campaign_factors campaign_dist campaign_map; do
  [ -s "$tmp/sv1/small/plots/$p.png" ] || { echo "FAIL: $p.png missing"; exit 1; }
done
# Not a campaign folder: exit status 2 and a message.
code=0
/usr/bin/python3 "$(dirname "$0")/../../../python/plot_campaign.py" "$tmp" 2>"$tmp.err" || code=$?
if [ "$code" -ne 2 ] || ! grep -q "not a campaign folder" "$tmp.err"; then
  cat "$tmp.err"
  exit 1
fi
echo "ok"
