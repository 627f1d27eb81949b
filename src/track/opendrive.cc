#include "track/opendrive.h"

#include <tinyxml2.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <set>

#include "common/error.h"
#include "common/io.h"
#include "common/one_line.h"
#include "track/speed_profile.h"

namespace pf {

namespace {

using tinyxml2::XMLElement;

// ---- parsing ----

class Parser {
 public:
  explicit Parser(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const XMLElement* e, const std::string& why) const {
    throw Error(file_ + ":" + std::to_string(e->GetLineNum()) + ": <" + OneLine(e->Name()) + ">: " + why);
  }

  const char* Text(const XMLElement* e, const char* attr, bool required) const {
    const char* v = e->Attribute(attr);
    if (v == nullptr && required) Fail(e, std::string("attribute \"") + attr + "\" is missing");
    return v;
  }

  static std::string Trim(const char* v) {
    std::string s(v);
    const auto b = s.find_first_not_of(" \t\r\n");
    if (b == std::string::npos) return {};
    return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
  }

  // A finite number; `fallback` when the attribute is absent and not required.
  double Number(const XMLElement* e, const char* attr, bool required = true, double fallback = 0.0) const {
    const char* raw = Text(e, attr, required);
    if (raw == nullptr) return fallback;
    const std::string t = Trim(raw);
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(t.c_str(), &end);
    if (t.empty() || end != t.c_str() + t.size())
      Fail(e, std::string("attribute \"") + attr + "\" = \"" + OneLine(raw) + "\" is not a number");
    if (errno == ERANGE || !std::isfinite(v))
      Fail(e, std::string("attribute \"") + attr + "\" = \"" + OneLine(raw) +
                  "\" is not a finite number that a double holds");
    return v;
  }

  double Bounded(const XMLElement* e, const char* attr, double lo, double hi, const char* unit) const {
    const double v = Number(e, attr);
    if (!(v >= lo && v <= hi))
      Fail(e, std::string("attribute \"") + attr + "\" = " + FormatExact(v) + ": must be in [" + FormatExact(lo) +
                  ", " + FormatExact(hi) + "]" + unit);
    return v;
  }

  // A polynomial coefficient: bounded so that no evaluation over a road's
  // length overflows (a real road's are far smaller).
  double Coefficient(const XMLElement* e, const char* attr) const {
    return Bounded(e, attr, -kOdrMaxCoefficient, kOdrMaxCoefficient, "");
  }

  int Integer(const XMLElement* e, const char* attr) const {
    const char* raw = Text(e, attr, true);
    const std::string t = Trim(raw);
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(t.c_str(), &end, 10);
    if (t.empty() || end != t.c_str() + t.size() || errno == ERANGE || v < -1000 || v > 1000)
      Fail(e, std::string("attribute \"") + attr + "\" = \"" + OneLine(raw) + "\" is not an integer in [-1000, 1000]");
    return static_cast<int>(v);
  }

  // Records in ascending order of their start.
  void CheckAscending(const XMLElement* e, double s, double prev, bool first, const char* what) const {
    if (!first && s < prev)
      Fail(e, std::string(what) + " = " + FormatExact(s) + " comes before the previous record's " + FormatExact(prev));
  }

  OdrGeometry Geometry(const XMLElement* e) const {
    OdrGeometry g;
    g.line = e->GetLineNum();
    g.s = Bounded(e, "s", 0.0, kOdrMaxRoadLength, " m");
    g.x = Bounded(e, "x", -kMaxCoordinate, kMaxCoordinate, " m");
    g.y = Bounded(e, "y", -kMaxCoordinate, kMaxCoordinate, " m");
    g.hdg = Bounded(e, "hdg", -1e3, 1e3, " rad");
    g.length = Bounded(e, "length", 0.0, kOdrMaxRoadLength, " m");
    const XMLElement* k = e->FirstChildElement();
    if (k == nullptr) Fail(e, "no <line>, <arc>, <spiral>, <poly3> or <paramPoly3> inside");
    const std::string kind = k->Name();
    const char* unit = " 1/m";
    if (kind == "line") {
      g.kind = OdrGeometry::Kind::kLine;
    } else if (kind == "arc") {
      g.kind = OdrGeometry::Kind::kArc;
      g.curvature = Bounded(k, "curvature", -kOdrMaxCurvature, kOdrMaxCurvature, unit);
    } else if (kind == "spiral") {
      g.kind = OdrGeometry::Kind::kSpiral;
      g.curv_start = Bounded(k, "curvStart", -kOdrMaxCurvature, kOdrMaxCurvature, unit);
      g.curv_end = Bounded(k, "curvEnd", -kOdrMaxCurvature, kOdrMaxCurvature, unit);
    } else if (kind == "poly3") {
      g.kind = OdrGeometry::Kind::kPoly3;
      g.a = Coefficient(k, "a"), g.b = Coefficient(k, "b"), g.c = Coefficient(k, "c"), g.d = Coefficient(k, "d");
    } else if (kind == "paramPoly3") {
      g.kind = OdrGeometry::Kind::kParamPoly3;
      g.au = Coefficient(k, "aU"), g.bu = Coefficient(k, "bU"), g.cu = Coefficient(k, "cU"),
      g.du = Coefficient(k, "dU");
      g.av = Coefficient(k, "aV"), g.bv = Coefficient(k, "bV"), g.cv = Coefficient(k, "cV"),
      g.dv = Coefficient(k, "dV");
      const char* range = Text(k, "pRange", false);
      const std::string r = range == nullptr ? "normalized" : Trim(range);
      if (r != "normalized" && r != "arcLength")
        Fail(k, "attribute \"pRange\" = \"" + OneLine(range) + "\" must be \"arcLength\" or \"normalized\"");
      g.normalized = r == "normalized";
    } else {
      Fail(k, "unknown geometry (expected <line>, <arc>, <spiral>, <poly3> or <paramPoly3>)");
    }
    return g;
  }

  OdrCubic Cubic(const XMLElement* e, const char* start) const {
    OdrCubic c;
    c.s = Bounded(e, start, 0.0, kOdrMaxRoadLength, " m");
    c.a = Coefficient(e, "a"), c.b = Coefficient(e, "b"), c.c = Coefficient(e, "c"), c.d = Coefficient(e, "d");
    return c;
  }

  static void LaneLink(const XMLElement* lane, const Parser& p, OdrLane* out) {
    const XMLElement* link = lane->FirstChildElement("link");
    if (link == nullptr) return;
    if (const XMLElement* e = link->FirstChildElement("predecessor")) {
      out->has_predecessor = true;
      out->predecessor = p.Integer(e, "id");
    }
    if (const XMLElement* e = link->FirstChildElement("successor")) {
      out->has_successor = true;
      out->successor = p.Integer(e, "id");
    }
  }

  OdrLaneSection Section(const XMLElement* e) const {
    OdrLaneSection sec;
    sec.line = e->GetLineNum();
    sec.s = Bounded(e, "s", 0.0, kOdrMaxRoadLength, " m");
    for (const char* side : {"left", "right"}) {
      const XMLElement* group = e->FirstChildElement(side);
      if (group == nullptr) continue;
      for (const XMLElement* l = group->FirstChildElement("lane"); l; l = l->NextSiblingElement("lane")) {
        OdrLane lane;
        lane.line = l->GetLineNum();
        lane.id = Integer(l, "id");
        const bool left = std::string(side) == "left";
        if (lane.id == 0 || (lane.id > 0) != left)
          Fail(l, "lane id " + std::to_string(lane.id) + " in <" + side + "> must be " + (left ? "> 0" : "< 0"));
        if (sec.Find(lane.id) != nullptr)
          Fail(l, "lane id " + std::to_string(lane.id) + " appears twice in the section");
        if (const char* t = l->Attribute("type")) lane.type = Trim(t);
        bool first = true;
        double prev = 0.0;
        for (const XMLElement* w = l->FirstChildElement("width"); w; w = w->NextSiblingElement("width")) {
          OdrCubic c = Cubic(w, "sOffset");
          CheckAscending(w, c.s, prev, first, "sOffset");
          prev = c.s, first = false;
          lane.widths.push_back(c);
        }
        lane.has_border = l->FirstChildElement("border") != nullptr;
        LaneLink(l, *this, &lane);
        sec.lanes.push_back(lane);
      }
    }
    return sec;
  }

  static double SpeedUnit(const Parser& p, const XMLElement* e) {
    const char* u = e->Attribute("unit");
    const std::string unit = u == nullptr ? "m/s" : Trim(u);
    if (unit == "m/s") return 1.0;
    if (unit == "km/h") return 1.0 / 3.6;
    if (unit == "mph") return 0.44704;
    p.Fail(e, "attribute \"unit\" = \"" + OneLine(u) + "\" must be \"m/s\", \"km/h\" or \"mph\"");
  }

  OdrSpeed Speed(const XMLElement* type) const {
    OdrSpeed sp;
    sp.line = type->GetLineNum();
    sp.s = Bounded(type, "s", 0.0, kOdrMaxRoadLength, " m");
    if (const char* t = type->Attribute("type")) sp.road_type = Trim(t);
    const XMLElement* e = type->FirstChildElement("speed");
    if (e == nullptr) return sp;
    const char* raw = Text(e, "max", true);
    const std::string m = Trim(raw);
    if (m == "no limit" || m == "undefined") return sp;
    const double v = Number(e, "max") * SpeedUnit(*this, e);
    if (!(v >= kMinVRef && v <= kMaxVRef))
      Fail(e, "attribute \"max\" = \"" + OneLine(raw) + "\" is not in [" + FormatExact(kMinVRef) + ", " +
                  FormatExact(kMaxVRef) + "] m/s");
    sp.max = v;
    return sp;
  }

  OdrLink Link(const XMLElement* e) const {
    OdrLink l;
    if (e == nullptr) return l;
    l.present = true;
    const std::string type = Trim(Text(e, "elementType", true));
    if (type != "road" && type != "junction")
      Fail(e, "attribute \"elementType\" = \"" + OneLine(type.c_str()) + "\" must be \"road\" or \"junction\"");
    l.is_road = type == "road";
    l.id = Trim(Text(e, "elementId", true));
    if (const char* c = e->Attribute("contactPoint")) {
      l.contact = Trim(c);
      if (l.contact != "start" && l.contact != "end")
        Fail(e, "attribute \"contactPoint\" = \"" + OneLine(c) + "\" must be \"start\" or \"end\"");
    }
    return l;
  }

  OdrRoad Road(const XMLElement* e) const {
    OdrRoad r;
    r.line = e->GetLineNum();
    r.id = Trim(Text(e, "id", true));
    if (r.id.empty()) Fail(e, "attribute \"id\" is empty");
    if (const char* n = e->Attribute("name")) r.name = n;
    if (const char* j = e->Attribute("junction")) r.junction = Trim(j);
    if (const char* rule = e->Attribute("rule")) {
      const std::string t = Trim(rule);
      if (t != "RHT" && t != "LHT")
        Fail(e, "attribute \"rule\" = \"" + OneLine(rule) + "\" must be \"RHT\" or \"LHT\"");
      r.left_hand = t == "LHT";
    }
    if (const XMLElement* link = e->FirstChildElement("link")) {
      r.predecessor = Link(link->FirstChildElement("predecessor"));
      r.successor = Link(link->FirstChildElement("successor"));
    }
    bool first = true;
    double prev = 0.0;
    for (const XMLElement* t = e->FirstChildElement("type"); t; t = t->NextSiblingElement("type")) {
      OdrSpeed sp = Speed(t);
      CheckAscending(t, sp.s, prev, first, "s");
      prev = sp.s, first = false;
      r.speeds.push_back(sp);
    }
    const XMLElement* pv = e->FirstChildElement("planView");
    if (pv == nullptr) Fail(e, "no <planView>");
    first = true;
    for (const XMLElement* g = pv->FirstChildElement("geometry"); g; g = g->NextSiblingElement("geometry")) {
      OdrGeometry geo = Geometry(g);
      if (!first) {
        const OdrGeometry& last = r.plan_view.back();
        CheckAscending(g, geo.s, last.s, false, "s");
      }
      first = false;
      r.plan_view.push_back(geo);
    }
    if (r.plan_view.empty()) Fail(pv, "no <geometry>");
    const OdrGeometry& last = r.plan_view.back();
    r.length = last.s + last.length;
    if (!(r.length > r.plan_view.front().s)) Fail(e, "the plan view has zero length");
    if (r.length > kOdrMaxRoadLength)
      Fail(pv, "the road is " + FormatExact(r.length) + " m long, more than " + FormatExact(kOdrMaxRoadLength) + " m");
    if (const XMLElement* lanes = e->FirstChildElement("lanes")) {
      first = true;
      for (const XMLElement* o = lanes->FirstChildElement("laneOffset"); o; o = o->NextSiblingElement("laneOffset")) {
        OdrCubic c = Cubic(o, "s");
        CheckAscending(o, c.s, prev, first, "s");
        prev = c.s, first = false;
        r.lane_offsets.push_back(c);
      }
      first = true;
      for (const XMLElement* s = lanes->FirstChildElement("laneSection"); s; s = s->NextSiblingElement("laneSection")) {
        OdrLaneSection sec = Section(s);
        CheckAscending(s, sec.s, prev, first, "s");
        prev = sec.s, first = false;
        r.lane_sections.push_back(std::move(sec));
      }
    }
    return r;
  }

  OdrMap Map(const std::string& xml) const {
    tinyxml2::XMLDocument doc;
    doc.Parse(xml.data(), xml.size());
    if (doc.Error()) {
      // ErrorStr: "Error=NAME ErrorID=N (0xN) Line number=L[: detail]".
      const std::string str = doc.ErrorStr();
      const auto colon = str.find(": ");
      const std::string detail = colon == std::string::npos ? "" : " (" + str.substr(colon + 2) + ")";
      const int line = doc.ErrorLineNum();
      throw Error(file_ + (line > 0 ? ":" + std::to_string(line) : std::string()) +
                  ": malformed XML: " + OneLine(doc.ErrorName() + detail));
    }
    const XMLElement* root = doc.RootElement();
    if (root == nullptr) throw Error(file_ + ": no XML element in the file");
    if (std::string(root->Name()) != "OpenDRIVE") Fail(root, "the root element must be <OpenDRIVE>");
    OdrMap map;
    map.file = file_;
    std::set<std::string> ids;
    for (const XMLElement* r = root->FirstChildElement("road"); r; r = r->NextSiblingElement("road")) {
      OdrRoad road = Road(r);
      if (!ids.insert(road.id).second) Fail(r, "road id \"" + OneLine(road.id) + "\" appears twice");
      map.roads.push_back(std::move(road));
    }
    if (map.roads.empty()) Fail(root, "no <road> in the file");
    return map;
  }

 private:
  std::string file_;
};

// ---- geometry ----

// 8-point Gauss-Legendre nodes on [-1, 1] and weights.
constexpr double kGlNode[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267, 0.9602898564975363};
constexpr double kGlWeight[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};

template <typename F>
double GaussLegendre(double a, double b, F f) {
  const double m = 0.5 * (a + b), h = 0.5 * (b - a);
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) sum += kGlWeight[i] * (f(m - h * kGlNode[i]) + f(m + h * kGlNode[i]));
  return sum * h;
}

// A spiral's rate of change of curvature [1/m^2]; 0 for a spiral shorter
// than a nanometre, which is a point.
double SpiralRate(const OdrGeometry& g) { return g.length > 1e-9 ? (g.curv_end - g.curv_start) / g.length : 0.0; }

// A spiral's heading, relative to hdg, at arc length u from its start.
double SpiralTheta(const OdrGeometry& g, double u) { return u * (g.curv_start + 0.5 * SpiralRate(g) * u); }

// Integrates a spiral's position from arc length u0 (at x0, y0) to u1 >= u0,
// in pieces over which the heading turns by at most 0.5 rad.
void IntegrateSpiral(const OdrGeometry& g, double u0, double u1, double* x, double* y) {
  const double rate = SpiralRate(g);
  const double kmax = std::max({std::abs(g.curv_start), std::abs(g.curv_end), 1e-9});
  double h = std::min(10.0, 0.5 / kmax);
  if (rate != 0.0) h = std::min(h, 1.0 / std::sqrt(std::abs(rate)));
  const auto pieces = static_cast<long>(std::ceil((u1 - u0) / h));
  for (long i = 0; i < pieces; ++i) {
    const double a = u0 + (u1 - u0) * static_cast<double>(i) / static_cast<double>(pieces);
    const double b = i + 1 == pieces ? u1 : u0 + (u1 - u0) * static_cast<double>(i + 1) / static_cast<double>(pieces);
    *x += GaussLegendre(a, b, [&](double u) { return std::cos(g.hdg + SpiralTheta(g, u)); });
    *y += GaussLegendre(a, b, [&](double u) { return std::sin(g.hdg + SpiralTheta(g, u)); });
  }
}

double Poly3Slope(const OdrGeometry& g, double u) { return g.b + u * (2.0 * g.c + 3.0 * g.d * u); }

// Arc length of a poly3 from u0 to u1.
double Poly3Arc(const OdrGeometry& g, double u0, double u1) {
  const auto pieces = std::clamp(static_cast<long>(std::ceil(std::abs(u1 - u0))), 1L, 10000L);
  double sum = 0.0;
  for (long i = 0; i < pieces; ++i) {
    const double a = u0 + (u1 - u0) * static_cast<double>(i) / static_cast<double>(pieces);
    const double b = u0 + (u1 - u0) * static_cast<double>(i + 1) / static_cast<double>(pieces);
    sum += GaussLegendre(a, b, [&](double u) { return std::hypot(1.0, Poly3Slope(g, u)); });
  }
  return sum;
}

// The poly3 parameter u past u0 where the arc length from u0 is `arc` (the
// arc length grows at least as fast as u, so u - u0 is in [0, arc]).
double Poly3Param(const OdrGeometry& g, double u0, double arc) {
  double lo = u0, hi = u0 + arc, u = u0 + arc / std::hypot(1.0, Poly3Slope(g, u0));
  if (!(u >= lo && u <= hi)) u = 0.5 * (lo + hi);
  for (int it = 0; it < 60; ++it) {
    const double f = Poly3Arc(g, u0, u) - arc;
    if (std::abs(f) <= 1e-13 * (1.0 + arc)) break;
    if (f > 0.0) {
      hi = u;
    } else {
      lo = u;
    }
    double next = u - f / std::hypot(1.0, Poly3Slope(g, u));
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);  // Newton left the bracket (or NaN): bisect
    u = next;
  }
  return u;
}

OdrPose Poly3Pose(const OdrGeometry& g, double u) {
  const double v = g.a + u * (g.b + u * (g.c + u * g.d));
  const double dv = Poly3Slope(g, u), ddv = 2.0 * g.c + 6.0 * g.d * u;
  const double ch = std::cos(g.hdg), sh = std::sin(g.hdg);
  OdrPose p;
  p.x = g.x + u * ch - v * sh;
  p.y = g.y + u * sh + v * ch;
  p.hdg = g.hdg + std::atan(dv);
  p.kappa = ddv / std::pow(1.0 + dv * dv, 1.5);
  return p;
}

OdrPose ParamPoly3Pose(const OdrGeometry& g, double ds) {
  const double p = g.normalized ? (g.length > 0.0 ? ds / g.length : 0.0) : ds;
  const double u = g.au + p * (g.bu + p * (g.cu + p * g.du));
  const double v = g.av + p * (g.bv + p * (g.cv + p * g.dv));
  const double du = g.bu + p * (2.0 * g.cu + 3.0 * g.du * p), dv = g.bv + p * (2.0 * g.cv + 3.0 * g.dv * p);
  const double ddu = 2.0 * g.cu + 6.0 * g.du * p, ddv = 2.0 * g.cv + 6.0 * g.dv * p;
  const double ch = std::cos(g.hdg), sh = std::sin(g.hdg);
  OdrPose out;
  out.x = g.x + u * ch - v * sh;
  out.y = g.y + u * sh + v * ch;
  out.hdg = g.hdg + std::atan2(dv, du);
  const double speed2 = du * du + dv * dv;
  out.kappa = speed2 > 0.0 ? (du * ddv - dv * ddu) / std::pow(speed2, 1.5) : 0.0;
  return out;
}

OdrPose ArcPose(const OdrGeometry& g, double ds, double kappa) {
  // Chord 2 sin(k ds / 2) / k along the mean heading: exact, and stable as k -> 0.
  const double half = 0.5 * kappa * ds;
  const double chord = half == 0.0 ? ds : ds * std::sin(half) / half;
  OdrPose p;
  p.x = g.x + chord * std::cos(g.hdg + half);
  p.y = g.y + chord * std::sin(g.hdg + half);
  p.hdg = g.hdg + kappa * ds;
  p.kappa = kappa;
  return p;
}

template <typename T, typename S>
std::size_t LastAtOrBefore(const std::vector<T>& v, double s, S start) {
  std::size_t i = 0;
  while (i + 1 < v.size() && start(v[i + 1]) <= s) ++i;
  return i;
}

}  // namespace

const OdrLane* OdrLaneSection::Find(int id) const {
  for (const OdrLane& l : lanes)
    if (l.id == id) return &l;
  return nullptr;
}

const OdrRoad* OdrMap::Find(const std::string& id) const {
  for (const OdrRoad& r : roads)
    if (r.id == id) return &r;
  return nullptr;
}

OdrMap ParseOpenDrive(const std::string& xml, const std::string& file) { return Parser(file).Map(xml); }

OdrMap LoadOpenDrive(const std::string& file) { return ParseOpenDrive(ReadFile(file, kRoadMapFileLimit), file); }

OdrPose EvalGeometry(const OdrGeometry& g, double ds) {
  ds = std::clamp(ds, 0.0, g.length);
  switch (g.kind) {
    case OdrGeometry::Kind::kLine:
      return ArcPose(g, ds, 0.0);
    case OdrGeometry::Kind::kArc:
      return ArcPose(g, ds, g.curvature);
    case OdrGeometry::Kind::kSpiral: {
      OdrPose p;
      p.x = g.x, p.y = g.y;
      IntegrateSpiral(g, 0.0, ds, &p.x, &p.y);
      p.hdg = g.hdg + SpiralTheta(g, ds);
      p.kappa = g.curv_start + SpiralRate(g) * ds;
      return p;
    }
    case OdrGeometry::Kind::kPoly3:
      return Poly3Pose(g, Poly3Param(g, 0.0, ds));
    case OdrGeometry::Kind::kParamPoly3:
      return ParamPoly3Pose(g, ds);
  }
  return {};
}

OdrPose OdrReferenceLine::At(double s) {
  const std::vector<OdrGeometry>& pv = road_->plan_view;
  const std::size_t gi = LastAtOrBefore(pv, s, [](const OdrGeometry& g) { return g.s; });
  const OdrGeometry& g = pv[gi];
  const double ds = std::clamp(s - g.s, 0.0, g.length);
  if (g.kind != OdrGeometry::Kind::kSpiral && g.kind != OdrGeometry::Kind::kPoly3) return EvalGeometry(g, ds);
  // Carry on from the previous point of the same geometry where it is behind.
  if (!have_ || gi != geom_ || ds < u_) {
    geom_ = gi, have_ = true;
    u_ = 0.0;
    ux_ = g.kind == OdrGeometry::Kind::kSpiral ? g.x : 0.0;  // poly3: ux_ is the parameter u
    uy_ = g.y;
  }
  if (g.kind == OdrGeometry::Kind::kPoly3) {
    ux_ = Poly3Param(g, ux_, ds - u_);
    u_ = ds;
    return Poly3Pose(g, ux_);
  }
  IntegrateSpiral(g, u_, ds, &ux_, &uy_);
  u_ = ds;
  OdrPose p;
  p.x = ux_, p.y = uy_;
  p.hdg = g.hdg + SpiralTheta(g, ds);
  p.kappa = g.curv_start + SpiralRate(g) * ds;
  return p;
}

double OdrLaneOffset(const OdrRoad& road, double s) {
  if (road.lane_offsets.empty() || s < road.lane_offsets.front().s) return 0.0;
  const OdrCubic& c = road.lane_offsets[LastAtOrBefore(road.lane_offsets, s, [](const OdrCubic& o) { return o.s; })];
  return c.At(s - c.s);
}

const OdrLaneSection& OdrSectionAt(const OdrRoad& road, double s) {
  return road.lane_sections[LastAtOrBefore(road.lane_sections, s, [](const OdrLaneSection& l) { return l.s; })];
}

namespace {

// The laneOffset at s as the records before s give it (its limit from below).
double LaneOffsetBefore(const OdrRoad& road, double s) {
  const OdrCubic* in_force = nullptr;
  for (const OdrCubic& c : road.lane_offsets)
    if (c.s < s) in_force = &c;
  return in_force == nullptr ? 0.0 : in_force->At(s - in_force->s);
}

// The centre offset of `lane` at s with the widths of section `sec` (the one
// in force at s, or at a boundary the one before it), and the laneOffset at
// s or (`before`) its limit from below.
double CentreOffsetIn(const OdrMap& map, const OdrRoad& road, const OdrLaneSection& sec, int lane, double s,
                      bool before = false) {
  if (lane == 0)
    throw Error(map.file + ":" + std::to_string(sec.line) + ": <laneSection>: lane 0 of road " + OneLine(road.id) +
                " is the centre lane, which has no width to drive in");
  const double ds = std::max(0.0, s - sec.s);
  const int sign = lane > 0 ? 1 : -1;
  double t = before ? LaneOffsetBefore(road, s) : OdrLaneOffset(road, s);
  for (int id = sign; id != lane + sign; id += sign) {
    const OdrLane* l = sec.Find(id);
    if (l == nullptr)
      throw Error(map.file + ":" + std::to_string(sec.line) + ": <laneSection>: road " + OneLine(road.id) +
                  " has no lane " + std::to_string(id) + " at s = " + FormatExact(s) +
                  (id == lane ? "" : " (on the way to lane " + std::to_string(lane) + ")"));
    if (l->widths.empty())
      throw Error(map.file + ":" + std::to_string(l->line) + ": <lane>: lane " + std::to_string(id) + " of road " +
                  OneLine(road.id) + " has no <width>" +
                  (l->has_border ? " (<border> records are not supported)" : ""));
    const OdrCubic& w = l->widths[LastAtOrBefore(l->widths, ds, [](const OdrCubic& c) { return c.s; })];
    const double width = w.At(std::max(0.0, ds - w.s));
    t += sign * (id == lane ? 0.5 * width : width);
  }
  return t;
}

}  // namespace

double OdrLaneCentreOffset(const OdrMap& map, const OdrRoad& road, int lane, double s) {
  if (road.lane_sections.empty())
    throw Error(map.file + ":" + std::to_string(road.line) + ": <road> " + OneLine(road.id) + ": no <laneSection>");
  return CentreOffsetIn(map, road, OdrSectionAt(road, s), lane, s);
}

int OdrDefaultLane(const OdrRoad& road, double s) {
  if (road.lane_sections.empty()) return 0;
  const OdrLaneSection& sec = OdrSectionAt(road, s);
  int best = 0;
  for (const OdrLane& l : sec.lanes) {
    if (l.type != "driving") continue;
    const bool forward = road.left_hand ? l.id > 0 : l.id < 0;
    if (forward && std::abs(l.id) > std::abs(best)) best = l.id;
  }
  return best;
}

double OdrSpeedLimit(const OdrRoad& road, double s) {
  std::string type;
  double limit = 0.0;
  for (const OdrSpeed& sp : road.speeds) {
    if (sp.s > s) break;
    if (sp.max > 0.0) limit = sp.max;
    type = sp.road_type;
  }
  if (limit > 0.0) return limit;
  if (type == "motorway") return 130.0 / 3.6;
  if (type == "rural") return 100.0 / 3.6;
  if (type == "townExpressway") return 80.0 / 3.6;
  if (type == "lowSpeed") return 30.0 / 3.6;
  return 50.0 / 3.6;
}

std::string OdrImportOptions::Validate() const {
  if (!(from >= 0.0 && from <= 1e6)) return ValueError("--from", from, "must be in [0, 1e6] m");
  if (!(length >= 0.0 && length <= 1e6))
    return ValueError("--length", length, "must be 0 (to the end) or in (0, 1e6] m");
  if (!(spacing >= 0.01 && spacing <= 1e3)) return ValueError("--spacing", spacing, "must be in [0.01, 1000] m");
  if (length > 0.0 && length < spacing) return ValueError("--length", length, "must be at least --spacing");
  if (!(max_lateral_accel == 0.0 || (max_lateral_accel >= 0.5 && max_lateral_accel <= 30.0)))
    return ValueError("--max-lateral-accel", max_lateral_accel, "must be 0 (off) or in [0.5, 30] m/s^2");
  if (!(max_long_accel >= 0.0 && max_long_accel <= 100.0))
    return ValueError("max_long_accel", max_long_accel, "must be in [0, 100] m/s^2");
  if (!(speed == 0.0 || (speed >= kMinVRef && speed <= kMaxVRef)))
    return ValueError("--speed", speed, "must be 0 (the map's) or in [0.1, 100] m/s");
  if (lane < -1000 || lane > 1000) return ValueError("--lane", lane, "must be in [-1000, 1000]");
  return {};
}

namespace {

struct Leg {
  const OdrRoad* road = nullptr;
  int lane = 0;  // where the leg starts
  bool forward = true;
  std::vector<int> lanes;  // the lane in each lane section of the road
  int exit_lane() const { return forward ? lanes.back() : lanes.front(); }
};

// The lane in each section of a road, from `lane` in the section where the
// leg enters (the first driven forward, the last backwards) on through the
// lanes' successor (or predecessor) links; a lane without a link keeps its id.
std::vector<int> FollowLane(const OdrRoad& r, int lane, bool forward) {
  const std::size_t n = r.lane_sections.size();
  std::vector<int> lanes(n, lane);
  for (std::size_t k = 1; k < n; ++k) {
    const std::size_t from = forward ? k - 1 : n - k, to = forward ? k : n - k - 1;
    int id = lanes[from];
    if (const OdrLane* l = r.lane_sections[from].Find(id)) {
      if (forward && l->has_successor) id = l->successor;
      if (!forward && l->has_predecessor) id = l->predecessor;
    }
    lanes[to] = id;
  }
  return lanes;
}

bool DrivesForward(const OdrRoad& r, int lane) { return r.left_hand ? lane > 0 : lane < 0; }

std::string Where(const OdrMap& map, const OdrRoad& r) {
  return map.file + ":" + std::to_string(r.line) + ": <road> " + OneLine(r.id);
}

// How the chain enters `next` from `prev` (driven forward or not): true if
// at its start. Throws if neither names the other in a link.
bool EntersAtStart(const OdrMap& map, const Leg& prev, const OdrRoad& next) {
  const OdrRoad& p = *prev.road;
  const std::string exit_end = prev.forward ? "end" : "start";
  auto names = [](const OdrLink& l, const OdrRoad& r) { return l.present && l.is_road && l.id == r.id; };
  auto check_contact = [&](const OdrLink& l) {
    if (!l.contact.empty() && l.contact != exit_end)
      throw Error(Where(map, next) + ": its link to road " + OneLine(p.id) + " is at that road's " + l.contact +
                  ", but the chain leaves it at its " + exit_end);
  };
  if (names(next.predecessor, p)) {
    check_contact(next.predecessor);
    return true;
  }
  if (names(next.successor, p)) {
    check_contact(next.successor);
    return false;
  }
  const OdrLink& out = prev.forward ? p.successor : p.predecessor;
  if (names(out, next)) return out.contact != "end";
  throw Error(Where(map, next) + ": not linked to road " + OneLine(p.id) +
              " (neither names the other as predecessor or successor)");
}

std::vector<Leg> Chain(const OdrMap& map, const OdrImportOptions& o) {
  std::vector<std::string> ids = o.roads;
  if (ids.empty()) ids.push_back(map.roads.front().id);
  std::vector<Leg> legs;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const OdrRoad* r = map.Find(ids[i]);
    if (r == nullptr) throw Error(map.file + ": no road with id \"" + OneLine(ids[i]) + "\"");
    if (r->lane_sections.empty()) throw Error(Where(map, *r) + ": no <lanes> with a <laneSection>");
    Leg leg;
    leg.road = r;
    if (i == 0) {
      leg.lane = o.lane != 0 ? o.lane : OdrDefaultLane(*r, r->plan_view.front().s);
      if (leg.lane == 0)
        throw Error(Where(map, *r) + ": no driving lane in the road's direction at its start (choose one with --lane)");
      leg.forward = DrivesForward(*r, leg.lane);
    } else {
      const Leg& prev = legs.back();
      leg.forward = EntersAtStart(map, prev, *r);
      const OdrRoad& p = *prev.road;
      const OdrLaneSection& exit = prev.forward ? p.lane_sections.back() : p.lane_sections.front();
      const int prev_lane = prev.exit_lane();
      const OdrLane* l = exit.Find(prev_lane);
      int next_lane = 0;
      if (l != nullptr && prev.forward && l->has_successor) next_lane = l->successor;
      if (l != nullptr && !prev.forward && l->has_predecessor) next_lane = l->predecessor;
      if (next_lane == 0) next_lane = DrivesForward(*r, prev_lane) == leg.forward ? prev_lane : -prev_lane;
      if (DrivesForward(*r, next_lane) != leg.forward)
        throw Error(Where(map, *r) + ": lane " + std::to_string(next_lane) + ", which road " + OneLine(p.id) +
                    "'s lane " + std::to_string(prev_lane) + " leads to, drives against the chain");
      leg.lane = next_lane;
    }
    leg.lanes = FollowLane(*r, leg.lane, leg.forward);
    legs.push_back(leg);
  }
  return legs;
}

struct Sample {
  double x = 0.0, y = 0.0;
  double s = 0.0;  // road s
  std::size_t leg = 0;
};

void LaneCentre(const OdrMap& map, const Leg& leg, OdrReferenceLine* ref, double s, double* x, double* y) {
  const OdrPose p = ref->At(s);
  const std::vector<OdrLaneSection>& secs = leg.road->lane_sections;
  const int lane = leg.lanes[LastAtOrBefore(secs, s, [](const OdrLaneSection& l) { return l.s; })];
  const double t = OdrLaneCentreOffset(map, *leg.road, lane, s);
  *x = p.x - t * std::sin(p.hdg);
  *y = p.y + t * std::cos(p.hdg);
  if (!std::isfinite(*x) || !std::isfinite(*y) || !(std::abs(*x) <= kMaxCoordinate && std::abs(*y) <= kMaxCoordinate))
    throw Error(Where(map, *leg.road) + ": the centre of lane " + std::to_string(lane) + " at s = " + FormatExact(s) +
                " is not finite or farther than " + FormatExact(kMaxCoordinate) + " m from the origin");
}

}  // namespace

Path ImportOpenDrive(const OdrMap& map, const OdrImportOptions& o) {
  if (const std::string err = o.Validate(); !err.empty()) throw Error(err);
  const std::vector<Leg> legs = Chain(map, o);

  // Each road's plan view is continuous: a geometry starts where the one
  // before it ends (to 10 cm; maps written with a few digits are off by
  // millimetres).
  for (const Leg& leg : legs) {
    const std::vector<OdrGeometry>& pv = leg.road->plan_view;
    for (std::size_t i = 1; i < pv.size(); ++i) {
      const OdrPose end = EvalGeometry(pv[i - 1], pv[i - 1].length);
      const double gap = std::hypot(pv[i].x - end.x, pv[i].y - end.y);
      if (!(gap <= 0.1))
        throw Error(map.file + ":" + std::to_string(pv[i].line) + ": <geometry>: starts " + FormatExact(gap) +
                    " m from where the geometry before it ends (more than 0.1 m)");
    }
  }

  // The lane driven is continuous from one lane section to the next: a lane
  // that ends (its width down to 0, its successor the lane beside it) or
  // starts would make the centre jump sideways, which no car follows.
  // The same at the start of each laneOffset record.
  for (const Leg& leg : legs) {
    const OdrRoad& r = *leg.road;
    const std::vector<OdrLaneSection>& secs = r.lane_sections;
    auto section_before = [&](double sb) {  // the last section that starts before sb
      std::size_t k = 0;
      while (k + 1 < secs.size() && secs[k + 1].s < sb) ++k;
      return k;
    };
    auto check = [&](double sb, int line, const char* element) {
      if (sb <= r.plan_view.front().s || sb >= r.length) return;
      const std::size_t k0 = section_before(sb);
      const std::size_t k1 = LastAtOrBefore(secs, sb, [](const OdrLaneSection& l) { return l.s; });
      const double jump = std::abs(CentreOffsetIn(map, r, secs[k1], leg.lanes[k1], sb) -
                                   CentreOffsetIn(map, r, secs[k0], leg.lanes[k0], sb, true));
      if (!(jump <= 0.1))
        throw Error(
            map.file + ":" + std::to_string(line) + ": <" + element + ">: the centre of the lane driven (" +
            std::to_string(leg.lanes[k0]) + " before, " + std::to_string(leg.lanes[k1]) + " here) of road " +
            OneLine(r.id) + " jumps " + FormatExact(jump) + " m sideways at s = " + FormatExact(sb) +
            " (a lane that ends or begins there, or a step in the lane offset; choose another lane with --lane)");
    };
    for (std::size_t k = 1; k < secs.size(); ++k) check(secs[k].s, secs[k].line, "laneSection");
    for (const OdrCubic& c : r.lane_offsets) check(c.s, r.line, "laneOffset");
  }

  // The lane centre sampled densely in road s; its arc length (chords) maps
  // the path's arc length back to road s. At most about a million samples a
  // road.
  const double fine = std::min(0.1, 0.25 * o.spacing);
  std::vector<Sample> dense;
  std::vector<double> arc;
  for (std::size_t k = 0; k < legs.size(); ++k) {
    const Leg& leg = legs[k];
    const OdrRoad& r = *leg.road;
    const double s0 = r.plan_view.front().s, s1 = r.length;
    const double step = std::max(fine, (s1 - s0) * 1e-6);
    const auto n = static_cast<std::size_t>(std::ceil((s1 - s0) / step)) + 1;
    OdrReferenceLine ref(r);
    std::vector<Sample> pts(n);
    for (std::size_t j = 0; j < n; ++j) {
      Sample& p = pts[j];
      p.s = j + 1 == n ? s1 : s0 + (s1 - s0) * static_cast<double>(j) / static_cast<double>(n - 1);
      p.leg = k;
      LaneCentre(map, leg, &ref, p.s, &p.x, &p.y);
    }
    if (!leg.forward) std::reverse(pts.begin(), pts.end());
    if (!dense.empty()) {
      const double gap = std::hypot(pts.front().x - dense.back().x, pts.front().y - dense.back().y);
      if (gap > 1.0)
        throw Error(Where(map, r) + ": lane " + std::to_string(leg.lane) + " starts " + FormatExact(gap) +
                    " m from where road " + OneLine(legs[k - 1].road->id) + "'s lane " +
                    std::to_string(legs[k - 1].lane) + " ends (more than 1 m)");
      if (gap <= 1e-6) pts.erase(pts.begin());  // the same point
    }
    for (const Sample& p : pts) {
      const double d = dense.empty() ? 0.0 : std::hypot(p.x - dense.back().x, p.y - dense.back().y);
      if (!dense.empty() && d == 0.0) continue;  // a degenerate lane centre (zero-radius offset)
      arc.push_back(dense.empty() ? 0.0 : arc.back() + d);
      dense.push_back(p);
    }
  }
  const double total = arc.back();
  if (!(total > 0.0))
    throw Error(Where(map, *legs.front().road) + ": the centre of lane " + std::to_string(legs.front().lane) +
                " has zero length");
  if (!(o.from < total))
    throw Error(map.file + ": --from " + FormatExact(o.from) + " is not before the end of the lane (" +
                FormatExact(total) + " m)");
  const double length = o.length > 0.0 ? o.length : total - o.from;
  if (o.from + length > total + 1e-9)
    throw Error(map.file + ": --from " + FormatExact(o.from) + " + --length " + FormatExact(length) +
                " goes past the end of the lane (" + FormatExact(total) + " m)");
  if (!(length / o.spacing <= 1e6))
    throw Error(map.file + ": --length " + FormatExact(length) + " at --spacing " + FormatExact(o.spacing) +
                " gives more than 1e6 waypoints");
  const auto count = static_cast<std::size_t>(std::floor(length / o.spacing + 1e-9)) + 1;
  if (count < 2)
    throw Error(map.file + ": the lane from --from " + FormatExact(o.from) + " is " + FormatExact(length) +
                " m long, shorter than --spacing " + FormatExact(o.spacing));

  // Each waypoint on the lane centre at its road s, evaluated in order of
  // increasing s per road (a spiral is integrated onwards).
  struct Query {
    std::size_t leg, index;
    double s;
  };
  std::vector<Query> queries;
  Path path;
  path.x.assign(count, 0.0), path.y.assign(count, 0.0), path.v_ref.assign(count, 0.0);
  std::size_t j = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const double at = std::min(o.from + static_cast<double>(k) * o.spacing, total);
    while (j + 2 < dense.size() && arc[j + 1] <= at) ++j;
    const Sample &a = dense[j], &b = dense[j + 1];
    const double t = std::clamp((at - arc[j]) / (arc[j + 1] - arc[j]), 0.0, 1.0);
    if (a.leg == b.leg) {
      queries.push_back({a.leg, k, a.s + t * (b.s - a.s)});
    } else {  // across the joint of two roads: between their end points
      path.x[k] = a.x + t * (b.x - a.x);
      path.y[k] = a.y + t * (b.y - a.y);
      const Sample& near = t < 0.5 ? a : b;
      path.v_ref[k] = OdrSpeedLimit(*legs[near.leg].road, near.s);
    }
  }
  std::sort(queries.begin(), queries.end(),
            [](const Query& p, const Query& q) { return p.leg != q.leg ? p.leg < q.leg : p.s < q.s; });
  for (std::size_t q = 0; q < queries.size();) {
    const Leg& leg = legs[queries[q].leg];
    OdrReferenceLine ref(*leg.road);
    for (const std::size_t first = queries[q].leg; q < queries.size() && queries[q].leg == first; ++q) {
      const Query& qu = queries[q];
      LaneCentre(map, leg, &ref, qu.s, &path.x[qu.index], &path.y[qu.index]);
      path.v_ref[qu.index] = OdrSpeedLimit(*leg.road, qu.s);
    }
  }
  if (o.speed > 0.0) std::fill(path.v_ref.begin(), path.v_ref.end(), o.speed);
  path.ComputeArcLength();
  if (const std::string err = path.Validate(); !err.empty())
    throw Error(Where(map, *legs.front().road) + ", lane " + std::to_string(legs.front().lane) + ": " + err);
  CapSpeedByLateralAccel(o.max_lateral_accel, o.max_long_accel, &path);
  return path;
}

}  // namespace pf
