// ASAM OpenDRIVE import (docs/cli.md, "path import"): a road network parsed
// from a .xodr file as plain data, the evaluation of a road's reference line
// and lane centres by s, and the reference path along one lane of a road or
// of a chain of linked roads.
//
// What is read: each road's plan view (line, arc, spiral, poly3 and
// paramPoly3 geometries), its lane offsets, its lane sections with their
// lanes' widths and links, its type and speed records and its predecessor
// and successor links. Elevation, superelevation, lane borders, objects and
// signals are not: the path is the lane centre seen from above.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "track/path.h"

namespace pf {

// Limits of what the importer accepts (docs/reliability.md): a road of at
// most 20 km (OpenDRIVE roads run from junction to junction, rarely beyond
// a few km), curvature up to 10 1/m (a radius of 10 cm; a road's tightest is
// metres) and polynomial coefficients up to 1e12 in magnitude, which keep
// every evaluation finite and bounded in work.
constexpr double kOdrMaxRoadLength = 2e4;  // [m]
constexpr double kOdrMaxCurvature = 10.0;  // [1/m]
constexpr double kOdrMaxCoefficient = 1e12;

// One plan-view record: the reference line from s to s + length.
struct OdrGeometry {
  enum class Kind { kLine, kArc, kSpiral, kPoly3, kParamPoly3 };
  Kind kind = Kind::kLine;
  double s = 0.0, x = 0.0, y = 0.0, hdg = 0.0, length = 0.0;
  double curvature = 0.0;                         // arc [1/m]
  double curv_start = 0.0, curv_end = 0.0;        // spiral [1/m], linear in s between
  double a = 0.0, b = 0.0, c = 0.0, d = 0.0;      // poly3: v(u) = a + b u + c u^2 + d u^3
  double au = 0.0, bu = 0.0, cu = 0.0, du = 0.0;  // paramPoly3: u(p), v(p)
  double av = 0.0, bv = 0.0, cv = 0.0, dv = 0.0;
  bool normalized = true;  // paramPoly3 pRange: p in [0, 1] ("normalized") or [0, length] ("arcLength")
  int line = 0;            // line of <geometry> in the file
};

// A cubic a + b ds + c ds^2 + d ds^3 from `s` on (laneOffset, lane width).
struct OdrCubic {
  double s = 0.0;  // start: road s (laneOffset) or offset from the lane section's start (width sOffset)
  double a = 0.0, b = 0.0, c = 0.0, d = 0.0;
  double At(double ds) const { return a + ds * (b + ds * (c + ds * d)); }
};

struct OdrLane {
  int id = 0;                    // > 0 left of the reference line, < 0 right
  std::string type;              // "driving", "shoulder", "sidewalk", ...
  std::vector<OdrCubic> widths;  // by sOffset, ascending
  bool has_border = false;       // <border> records instead of widths (not supported)
  bool has_predecessor = false, has_successor = false;
  int predecessor = 0, successor = 0;  // lane ids in the neighbouring section or road
  int line = 0;
};

struct OdrLaneSection {
  double s = 0.0;
  std::vector<OdrLane> lanes;  // left and right lanes (the centre lane has no width)
  int line = 0;
  const OdrLane* Find(int id) const;
};

// A speed record: the road's <type s=...><speed max=... unit=.../></type>.
struct OdrSpeed {
  double s = 0.0;
  std::string road_type;  // the type's "type" attribute ("motorway", "town", ...)
  double max = 0.0;       // [m/s]; 0: no record (none, "no limit" or "undefined")
  int line = 0;
};

struct OdrLink {
  bool present = false;
  bool is_road = true;  // elementType "road" (else "junction")
  std::string id;       // elementId
  std::string contact;  // contactPoint: "start", "end" or "" (not given)
};

struct OdrRoad {
  std::string id, name, junction = "-1";
  bool left_hand = false;  // rule="LHT": positive lanes drive in the road's direction
  double length = 0.0;     // the sum of the plan view's lengths
  OdrLink predecessor, successor;
  std::vector<OdrGeometry> plan_view;         // ascending s
  std::vector<OdrCubic> lane_offsets;         // ascending s
  std::vector<OdrLaneSection> lane_sections;  // ascending s
  std::vector<OdrSpeed> speeds;               // ascending s
  int line = 0;
};

struct OdrMap {
  std::string file;  // as errors name it
  std::vector<OdrRoad> roads;
  const OdrRoad* Find(const std::string& id) const;
};

// Parses OpenDRIVE XML. Errors are one line, "FILE:LINE: <element>: what".
OdrMap ParseOpenDrive(const std::string& xml, const std::string& file);
OdrMap LoadOpenDrive(const std::string& file);

// The reference line at a point: position, heading [rad] and curvature [1/m].
struct OdrPose {
  double x = 0.0, y = 0.0, hdg = 0.0, kappa = 0.0;
};

// Geometry g at ds in [0, g.length] from its start (clamped). A spiral is
// integrated numerically (Gauss-Legendre on pieces short enough that the
// heading turns by at most 0.25 rad), so this costs O(1 + ds |kappa|).
OdrPose EvalGeometry(const OdrGeometry& g, double ds);

// The reference line of a road by s, evaluated in order of increasing s in
// amortised O(1) (a spiral is integrated on from the previous point); any
// order is allowed and gives the same values to rounding.
class OdrReferenceLine {
 public:
  explicit OdrReferenceLine(const OdrRoad& road) : road_(&road) {}
  OdrPose At(double s);

 private:
  const OdrRoad* road_;
  std::size_t geom_ = 0;
  double u_ = 0.0;  // spiral: the last point integrated to
  double ux_ = 0.0, uy_ = 0.0;
  bool have_ = false;
};

// The road's laneOffset at s [m] (0 without records).
double OdrLaneOffset(const OdrRoad& road, double s);
// The lane section in force at s (the last whose s <= s; the first before it).
const OdrLaneSection& OdrSectionAt(const OdrRoad& road, double s);
// Lateral offset [m] of lane `lane`'s centre from the reference line at s
// (positive to the left): laneOffset plus the widths of the lanes between,
// plus half its own. Throws pf::Error if the lane does not exist there or
// has no widths.
double OdrLaneCentreOffset(const OdrMap& map, const OdrRoad& road, int lane, double s);
// The default lane: the rightmost lane of type "driving" in the road's
// direction (the most negative id) of the section at s; 0 if none.
int OdrDefaultLane(const OdrRoad& road, double s);

// The speed limit at s [m/s]: the last speed record at or before s, else the
// general limit of the road type in force there (motorway 130 km/h, rural
// 100 km/h, townExpressway 80 km/h, lowSpeed 30 km/h, any other or none
// 50 km/h).
double OdrSpeedLimit(const OdrRoad& road, double s);

struct OdrImportOptions {
  std::vector<std::string> roads;  // road ids in driving order; empty: the first road of the file
  int lane = 0;                    // the lane where the first road is entered; 0: OdrDefaultLane
  double from = 0.0;               // [m] start, arc length along the lane centre
  double length = 0.0;             // [m] length of the path; 0: to the end of the last road
  double spacing = 1.0;            // [m] waypoint spacing
  double max_lateral_accel = 0.0;  // [m/s^2] speed cap (track/speed_profile.h); 0: off
  double max_long_accel = 0.0;     // [m/s^2] reachability of the capped profile; 0: off
  double speed = 0.0;              // [m/s] constant v_ref instead of the map's; 0: the map's
  // "" if valid, else "--option = value: why".
  std::string Validate() const;
};

// The path along the centre of the chosen lane, which follows the lanes'
// links from one lane section to the next: waypoints every `spacing`
// metres of its arc length from `from`, each on the lane centre as evaluated
// (not interpolated), with v_ref the speed limit there (or `speed`), capped
// by the lateral-acceleration limit. A negative lane is driven in the road's
// direction, a positive one against it (the other way round on a road with
// rule="LHT"). Consecutive roads of `roads` must be
// linked (a predecessor or successor record of either naming the other);
// the lane carries on through the lane links where given, else keeps its id
// (negated where the direction of travel flips). Throws pf::Error naming
// what is wrong.
Path ImportOpenDrive(const OdrMap& map, const OdrImportOptions& options);

}  // namespace pf
