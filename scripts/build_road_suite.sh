#!/usr/bin/env bash
# Rebuilds the real-road suite tracks/roads/ (tracks/roads/README.md): cuts
# segments of 300-500 m out of the OpenDRIVE maps in tracks/roads/sources/
# with `pathfollow path import`, and writes each as tracks/roads/NAME.csv and
# its row of tracks/roads/sources/segments.csv (how it was cut, so that a test can
# cut it again and compare).
#
#   scripts/build_road_suite.sh [--esmini DIR] [--pathfollow BIN]
#
# --esmini DIR: first copy the maps from an esmini checkout (DIR/resources/xodr)
#               into tracks/roads/sources/, to refresh them from upstream.
# --pathfollow BIN: the binary (default build/pathfollow).
#
# Every segment's speed: the map's speed records where it has them, else the
# general limit of its road type (track/opendrive.h), else the class speed
# the table gives (--speed; the esmini maps without records), always capped
# by the lateral acceleration A_LAT and made reachable with vehicle.max_accel.
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BIN="$ROOT/build/pathfollow"
ESMINI=""
while [ $# -gt 0 ]; do
  case "$1" in
    --esmini) ESMINI="$2"; shift 2 ;;
    --pathfollow) BIN="$2"; shift 2 ;;
    *) echo "build_road_suite.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
OUT="$ROOT/tracks/roads"
SRC="$OUT/sources"

# Half the friction of a wet road (mu = 0.6) times g, as the realistic
# conditions cap generated tracks (docs/robustness.md): every condition's car
# can hold the speeds.
A_LAT=2.943
LENGTH=400

# The maps taken from esmini (MPL-2.0): its demo maps (resources/xodr) and
# one of its unit tests' (EnvironmentSimulator/Unittest/xodr).
MAPS=(e6mini soderleden jolengatan fabriksgatan curves tunnels velodrome crest-curve curve_r100 two_plus_one)
UNITTEST_MAPS=(simple_highway)
if [ -n "$ESMINI" ]; then
  mkdir -p "$SRC"
  for m in "${MAPS[@]}"; do cp "$ESMINI/resources/xodr/$m.xodr" "$SRC/$m.xodr"; done
  for m in "${UNITTEST_MAPS[@]}"; do cp "$ESMINI/EnvironmentSimulator/Unittest/xodr/$m.xodr" "$SRC/$m.xodr"; done
fi

# NAME  MAP  ROAD  LANE  FROM  LENGTH  CLASS  SPEED
#   ROAD: a road id, or linked ids in driving order (through a junction's connecting road);
#   LANE: a lane id, or "-" for the default (the rightmost driving lane);
#   SPEED: "-" for the map's records or road type, else m/s for a map without them.
SEGMENTS="
highway_e6_r4_0000     e6mini        0    -4  0     $LENGTH highway 30
highway_e6_r4_0500     e6mini        0    -4  500   $LENGTH highway 30
highway_e6_r4_1000     e6mini        0    -4  1000  $LENGTH highway 30
highway_e6_r2_0250     e6mini        0    -2  250   $LENGTH highway 30
highway_e6_l4_0000     e6mini        0     4  0     $LENGTH highway 30
highway_e6_l4_0500     e6mini        0     4  500   $LENGTH highway 30
highway_e6_l4_1000     e6mini        0     4  1000  $LENGTH highway 30
highway_e6_l2_0750     e6mini        0     2  750   $LENGTH highway 30
highway_simple_r3_0000   simple_highway 0 -  0     $LENGTH highway 30
highway_simple_r3_0387   simple_highway 0 -  387   $LENGTH highway 30
highway_simple_r1_0774   simple_highway 0 -1 770   $LENGTH highway 30
highway_simple_l3_0000   simple_highway 0  3 0     $LENGTH highway 30
highway_simple_l3_0600   simple_highway 0  3 600   $LENGTH highway 30
highway_soderleden_r2_0000 soderleden 0   -2  0     $LENGTH highway -
highway_soderleden_r2_0500 soderleden 0   -2  500   $LENGTH highway -
highway_soderleden_r2_1000 soderleden 0   -2  1000  $LENGTH highway -
urban_jolengatan_r_0000  jolengatan  1    -   0     $LENGTH urban   -
urban_jolengatan_r_0390  jolengatan  1    -   390   $LENGTH urban   -
urban_jolengatan_l_0000  jolengatan  1     1  0     $LENGTH urban   -
urban_jolengatan_l_0390  jolengatan  1     1  390   $LENGTH urban   -
urban_fabriksgatan_2_14_0 fabriksgatan 2,14,0 - 0    $LENGTH urban   -
urban_fabriksgatan_0_9_2  fabriksgatan 0,9,2  1 0    $LENGTH urban   -
rural_curves_r_0000      curves      1    -   0     $LENGTH rural   25
rural_curves_r_0375      curves      1    -   375   $LENGTH rural   25
rural_curves_r_0750      curves      1    -   750   $LENGTH rural   25
rural_curves_l_0000      curves      1     1  0     $LENGTH rural   25
rural_curves_l_0375      curves      1     1  375   $LENGTH rural   25
rural_curves_l_0750      curves      1     1  750   $LENGTH rural   25
rural_tunnels_r_0000     tunnels     1    -   0     $LENGTH rural   25
rural_tunnels_l_0150     tunnels     1     1  150   $LENGTH rural   25
rural_tunnels2_r         tunnels     2    -   0     300     rural   25
rural_crest_r            crest-curve 0    -   0     300     rural   25
rural_crest_l            crest-curve 0     1  0     300     rural   25
rural_curve_r100_r       curve_r100  0    -   340   $LENGTH rural   25
rural_curve_r100_l       curve_r100  0     1  0     $LENGTH rural   25
rural_two_plus_one_r     two_plus_one 1   -   0     $LENGTH rural   25
rural_two_plus_one_l     two_plus_one 1    2  50    $LENGTH rural   25
track_velodrome_r3_0300  velodrome   1    -   300   $LENGTH track   25
track_velodrome_r1_0850  velodrome   1    -1  850   $LENGTH track   25
track_velodrome_r3_1600  velodrome   1    -   1600  $LENGTH track   25
"

[ -x "$BIN" ] || { echo "build_road_suite.sh: no $BIN; build first (scripts/build.sh)" >&2; exit 2; }
rm -f "$OUT"/*.csv
MANIFEST="$SRC/segments.csv"  # not in $OUT: every *.csv there is a path (--paths DIR)
echo "name,map,road,lane,from,length,class,speed,max_lateral_accel" > "$MANIFEST.tmp"
count=0
while read -r name map road lane from length class speed; do
  [ -n "$name" ] || continue
  args=("$SRC/$map.xodr" --out "$OUT/$name.csv" --road "$road" --from "$from" --length "$length"
        --max-lateral-accel "$A_LAT")
  [ "$lane" = "-" ] || args+=(--lane "$lane")
  [ "$speed" = "-" ] || args+=(--speed "$speed")
  "$BIN" path import "${args[@]}"
  # segments.csv lists a chain of roads with "+" between the ids.
  echo "$name,$map,${road//,/+},$lane,$from,$length,$class,$speed,$A_LAT" >> "$MANIFEST.tmp"
  count=$((count + 1))
done <<< "$SEGMENTS"
mv "$MANIFEST.tmp" "$MANIFEST"
echo "build_road_suite.sh: wrote $count segments and $MANIFEST"
