#include "track/opendrive.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "common/error.h"
#include "track/speed_profile.h"

namespace pf {
namespace {

// A road of one geometry `shape` (e.g. <arc curvature="0.02"/>) from (x, y)
// at heading hdg, with lanes 1 (3 m) and -1 (3.5 m) of type driving, and
// `extra` inside <road> (type records, lane offsets).
std::string OneRoad(const std::string& shape, double length, const std::string& extra = "", double x = 0.0,
                    double y = 0.0, double hdg = 0.0) {
  return "<?xml version=\"1.0\"?>\n<OpenDRIVE>\n<header revMajor=\"1\" revMinor=\"6\"/>\n"
         "<road id=\"7\" length=\"" +
         std::to_string(length) + "\" junction=\"-1\">\n" + extra + "<planView>\n<geometry s=\"0\" x=\"" +
         FormatExact(x) + "\" y=\"" + FormatExact(y) + "\" hdg=\"" + FormatExact(hdg) + "\" length=\"" +
         FormatExact(length) + "\">\n" + shape +
         "\n</geometry>\n</planView>\n"
         "<lanes><laneSection s=\"0\">\n"
         "<left><lane id=\"1\" type=\"driving\"><width sOffset=\"0\" a=\"3\" b=\"0\" c=\"0\" d=\"0\"/></lane></left>\n"
         "<center><lane id=\"0\" type=\"none\"/></center>\n"
         "<right><lane id=\"-1\" type=\"driving\"><width sOffset=\"0\" a=\"3.5\" b=\"0\" c=\"0\" "
         "d=\"0\"/></lane></right>\n"
         "</laneSection></lanes>\n</road>\n</OpenDRIVE>\n";
}

OdrMap Parse(const std::string& xml) { return ParseOpenDrive(xml, "test.xodr"); }

// Curvature of the circle through three points.
double Circumcurvature(const Path& p, std::size_t i) {
  const double ax = p.x[i - 1], ay = p.y[i - 1], bx = p.x[i], by = p.y[i], cx = p.x[i + 1], cy = p.y[i + 1];
  const double cross = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
  return 2.0 * cross / (std::hypot(bx - ax, by - ay) * std::hypot(cx - bx, cy - by) * std::hypot(cx - ax, cy - ay));
}

std::string ErrorOf(const std::string& xml, OdrImportOptions o = {}) {
  try {
    ImportOpenDrive(Parse(xml), o);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(OpenDrive, CircleHasCurvatureOneOverRAtEveryWaypoint) {
  const double r = 50.0, len = 1.5 * M_PI * r;
  const OdrMap map = Parse(OneRoad("<arc curvature=\"0.02\"/>", len));
  OdrReferenceLine ref(map.roads[0]);
  for (double s = 0.0; s <= len; s += 0.37) {
    const OdrPose p = ref.At(s);
    EXPECT_NEAR(p.kappa, 1.0 / r, 1e-9);
    EXPECT_NEAR(std::hypot(p.x, p.y - r), r, 1e-9) << s;
    EXPECT_NEAR(p.hdg, s / r, 1e-12);
  }
  // Lane -1 is 1.75 m outside the reference line: a circle of radius r + 1.75.
  const Path path = ImportOpenDrive(map, {});
  ASSERT_EQ(path.size(), static_cast<std::size_t>(std::floor(len * (r + 1.75) / r)) + 1);
  for (std::size_t i = 0; i < path.size(); ++i) {
    EXPECT_NEAR(std::hypot(path.x[i], path.y[i] - r), r + 1.75, 1e-9) << i;
    if (i > 0 && i + 1 < path.size()) {
      EXPECT_NEAR(Circumcurvature(path, i), 1.0 / (r + 1.75), 1e-9) << i;
    }
    if (i > 0) {
      EXPECT_NEAR(path.s[i] - path.s[i - 1], 1.0, 1e-4) << i;
    }
  }
}

TEST(OpenDrive, StraightLineLaneCentresAndSpacing) {
  const OdrMap map = Parse(OneRoad("<line/>", 100.0, "", 10.0, 20.0, M_PI / 2));
  OdrImportOptions o;
  o.spacing = 0.5;
  const Path right = ImportOpenDrive(map, o);
  ASSERT_EQ(right.size(), 201u);
  for (std::size_t i = 0; i < right.size(); ++i) {
    EXPECT_NEAR(right.x[i], 10.0 + 1.75, 1e-12);  // heading +y: right is +x
    EXPECT_NEAR(right.y[i], 20.0 + 0.5 * i, 1e-9);
  }
  o.lane = 1;  // the left lane, driven against the road's direction
  const Path left = ImportOpenDrive(map, o);
  ASSERT_EQ(left.size(), 201u);
  EXPECT_NEAR(left.x.front(), 10.0 - 1.5, 1e-12);
  EXPECT_NEAR(left.y.front(), 120.0, 1e-9);
  EXPECT_NEAR(left.y.back(), 20.0, 1e-9);
}

// A clothoid from curvature 0 to 0.02 over 100 m, from the origin at heading 0.
// Its end point is sqrt(pi/c) (C(z), S(z)), z = L sqrt(c/pi), c = 0.02 / 100,
// computed with mpmath at 40 digits:
//   python3 -c "import mpmath as mp; mp.mp.dps=40; c=mp.mpf('0.02')/100; z=100*mp.sqrt(c/mp.pi);
//     k=mp.sqrt(mp.pi/c); print(k*mp.fresnelc(z), k*mp.fresnels(z))"
TEST(OpenDrive, ClothoidEndPointAgainstFresnelIntegrals) {
  OdrGeometry g;
  g.kind = OdrGeometry::Kind::kSpiral;
  g.length = 100.0;
  g.curv_start = 0.0;
  g.curv_end = 0.02;
  const OdrPose end = EvalGeometry(g, 100.0);
  EXPECT_NEAR(end.x, 90.45242379002720814747884, 1e-9);
  EXPECT_NEAR(end.y, 31.02683017233811018081524, 1e-9);
  EXPECT_NEAR(end.hdg, 0.5 * 0.02 * 100.0, 1e-12);
  for (double s = 0.0; s <= 100.0; s += 3.3) EXPECT_NEAR(EvalGeometry(g, s).kappa, 0.02 * s / 100.0, 1e-12);
}

// A clothoid from curvature 0.01 to -0.03 over 150 m from (10, -5) at heading
// 0.3, against mpmath's quadrature at 40 digits:
//   python3 -c "import mpmath as mp; mp.mp.dps=40; r=mp.mpf('-0.04')/150;
//     th=lambda u: mp.mpf('0.3')+mp.mpf('0.01')*u+r*u*u/2;
//     print(10+mp.quad(lambda u: mp.cos(th(u)),[0,50,100,150]), -5+mp.quad(lambda u: mp.sin(th(u)),[0,50,100,150]))"
TEST(OpenDrive, ClothoidThroughZeroCurvatureAndItsWaypoints) {
  const OdrMap map = Parse(OneRoad("<spiral curvStart=\"0.01\" curvEnd=\"-0.03\"/>", 150.0, "", 10.0, -5.0, 0.3));
  OdrReferenceLine ref(map.roads[0]);
  OdrPose p;
  for (double s = 0.0; s <= 150.0; s += 0.25) {
    p = ref.At(s);
    EXPECT_NEAR(p.kappa, 0.01 - 0.04 * s / 150.0, 1e-12);
    // The incremental evaluation agrees with the direct one.
    const OdrPose q = EvalGeometry(map.roads[0].plan_view[0], s);
    EXPECT_NEAR(p.x, q.x, 1e-9);
    EXPECT_NEAR(p.y, q.y, 1e-9);
  }
  EXPECT_NEAR(p.x, 142.8290153508688801365771, 1e-9);
  EXPECT_NEAR(p.y, 4.464635909761987566803898, 1e-9);
  // The waypoints of the lane centre follow the curvature of the offset curve,
  // kappa / (1 - t kappa) with t = -1.75, to the discretisation's error.
  OdrImportOptions o;
  const Path path = ImportOpenDrive(map, o);
  double s = 0.0, arc = 0.0;
  for (std::size_t i = 1; i + 1 < path.size(); ++i) {
    // The reference s of waypoint i: the offset curve's arc length grows by (1 - t kappa) ds.
    while (arc < path.s[i]) {
      const double k = 0.01 - 0.04 * s / 150.0;
      arc += 0.001 * (1.0 + 1.75 * k);
      s += 0.001;
    }
    const double k = 0.01 - 0.04 * s / 150.0;
    EXPECT_NEAR(Circumcurvature(path, i), k / (1.0 + 1.75 * k), 2e-5) << i;
  }
}

// paramPoly3 u = p, v = c p^2 (a parabola), in both pRange forms, against
// its closed form: position (p, c p^2) turned by hdg, curvature
// 2c / (1 + 4 c^2 p^2)^1.5.
TEST(OpenDrive, ParamPoly3AgainstItsClosedForm) {
  const double c = 0.004, len = 80.0, hdg = -0.7;
  const OdrMap arc =
      Parse(OneRoad("<paramPoly3 aU=\"0\" bU=\"1\" cU=\"0\" dU=\"0\" aV=\"0\" bV=\"0\" cV=\"0.004\" "
                    "dV=\"0\" pRange=\"arcLength\"/>",
                    len, "", 3.0, 4.0, hdg));
  // normalized: p in [0, 1], so u = len p, v = c len^2 p^2.
  const OdrMap norm =
      Parse(OneRoad("<paramPoly3 aU=\"0\" bU=\"80\" cU=\"0\" dU=\"0\" aV=\"0\" bV=\"0\" cV=\"25.6\" "
                    "dV=\"0\" pRange=\"normalized\"/>",
                    len, "", 3.0, 4.0, hdg));
  for (const OdrMap* m : {&arc, &norm}) {
    OdrReferenceLine ref(m->roads[0]);
    for (double p = 0.0; p <= len; p += 2.5) {
      const OdrPose q = ref.At(p);
      const double u = p, v = c * p * p;
      EXPECT_NEAR(q.x, 3.0 + u * std::cos(hdg) - v * std::sin(hdg), 1e-9);
      EXPECT_NEAR(q.y, 4.0 + u * std::sin(hdg) + v * std::cos(hdg), 1e-9);
      EXPECT_NEAR(q.hdg, hdg + std::atan(2.0 * c * p), 1e-12);
      EXPECT_NEAR(q.kappa, 2.0 * c / std::pow(1.0 + 4.0 * c * c * p * p, 1.5), 1e-12);
    }
  }
}

// poly3 v = c u^2: s is arc length, so at s the parameter u solves
// u sqrt(1 + 4c^2u^2) / 2 + asinh(2cu) / (4c) = s.
TEST(OpenDrive, Poly3IsEvaluatedByArcLength) {
  const double c = 0.01;
  OdrGeometry g;
  g.kind = OdrGeometry::Kind::kPoly3;
  g.c = c;
  g.length = 60.0;
  for (double u : {0.0, 5.0, 17.5, 40.0}) {
    const double s = u * std::sqrt(1.0 + 4.0 * c * c * u * u) / 2.0 + std::asinh(2.0 * c * u) / (4.0 * c);
    const OdrPose p = EvalGeometry(g, s);
    EXPECT_NEAR(p.x, u, 1e-9);
    EXPECT_NEAR(p.y, c * u * u, 1e-9);
  }
}

TEST(OpenDrive, LaneOffsetsAndWidthsAgainstHandComputedPoints) {
  // Straight along x; laneOffset 0.5 + 0.01 s; lane -1 3 m; lane -2 3.5 + 0.01 ds from s = 0.
  const std::string xml =
      "<OpenDRIVE><road id=\"1\" length=\"100\"><planView><geometry s=\"0\" x=\"0\" y=\"0\" hdg=\"0\" "
      "length=\"100\"><line/></geometry></planView><lanes>"
      "<laneOffset s=\"0\" a=\"0.5\" b=\"0.01\" c=\"0\" d=\"0\"/>"
      "<laneSection s=\"0\"><right>"
      "<lane id=\"-1\" type=\"driving\"><width sOffset=\"0\" a=\"3\" b=\"0\" c=\"0\" d=\"0\"/></lane>"
      "<lane id=\"-2\" type=\"driving\"><width sOffset=\"0\" a=\"3.5\" b=\"0.01\" c=\"0\" d=\"0\"/></lane>"
      "<lane id=\"-3\" type=\"shoulder\"><width sOffset=\"0\" a=\"1\" b=\"0\" c=\"0\" d=\"0\"/></lane>"
      "</right></laneSection>"
      "<laneSection s=\"50\"><right>"
      "<lane id=\"-1\" type=\"driving\"><width sOffset=\"0\" a=\"3\" b=\"0\" c=\"0\" d=\"0\"/>"
      "<width sOffset=\"20\" a=\"3\" b=\"0\" c=\"0.001\" d=\"0\"/></lane>"
      "<lane id=\"-2\" type=\"driving\"><width sOffset=\"0\" a=\"4\" b=\"0\" c=\"0\" d=\"0\"/></lane>"
      "</right></laneSection></lanes></road></OpenDRIVE>";
  const OdrMap map = Parse(xml);
  const OdrRoad& r = map.roads[0];
  EXPECT_EQ(OdrDefaultLane(r, 0.0), -2);  // the shoulder is not a driving lane
  // s = 10: offset 0.6; lane -2 centre 0.6 - 3 - (3.5 + 0.1) / 2 = -4.2.
  EXPECT_NEAR(OdrLaneCentreOffset(map, r, -2, 10.0), -4.2, 1e-12);
  EXPECT_NEAR(OdrLaneCentreOffset(map, r, -1, 10.0), 0.6 - 1.5, 1e-12);
  // s = 80: offset 1.3; lane -1 is 3 + 0.001 * 10^2 = 3.1 wide; lane -2 4 m.
  EXPECT_NEAR(OdrLaneCentreOffset(map, r, -1, 80.0), 1.3 - 1.55, 1e-12);
  EXPECT_NEAR(OdrLaneCentreOffset(map, r, -2, 80.0), 1.3 - 3.1 - 2.0, 1e-12);
  OdrImportOptions o;
  o.from = 10.0;
  o.length = 5.0;
  const Path p = ImportOpenDrive(map, o);
  ASSERT_GE(p.size(), 5u);
  // --from is arc length along the lane centre, which the slope of the
  // offsets lengthens by a few hundredths of a millimetre over 10 m.
  EXPECT_NEAR(p.x[0], 10.0, 1e-3);
  EXPECT_NEAR(p.y[0], -4.2, 1e-5);
  // Lane -3 is no driving lane, but may be asked for.
  EXPECT_NEAR(OdrLaneCentreOffset(map, r, -3, 10.0), 0.6 - 3.0 - 3.6 - 0.5, 1e-12);
  o.lane = -3;
  EXPECT_NE(ErrorOf(xml, o).find("has no lane -3 at s = 50"), std::string::npos) << ErrorOf(xml, o);
}

// A lane opens on the inside at s = 50 (lane -1 of the second section), the
// reference line moves out by its width, and the lane driven, -1 before,
// carries on as -2 (its successor link): its centre stays at y = -1.75.
// Keeping the id -1 would jump to 3 - 1.5 = 1.5.
TEST(OpenDrive, LaneLinksAreFollowedFromSectionToSection) {
  const std::string xml =
      "<OpenDRIVE><road id=\"1\" length=\"100\"><planView><geometry s=\"0\" x=\"0\" y=\"0\" hdg=\"0\" "
      "length=\"100\"><line/></geometry></planView><lanes>"
      "<laneOffset s=\"50\" a=\"3\" b=\"0\" c=\"0\" d=\"0\"/>"
      "<laneSection s=\"0\"><left><lane id=\"1\" type=\"driving\"><link><successor id=\"1\"/></link>"
      "<width sOffset=\"0\" a=\"3.5\" b=\"0\" c=\"0\" d=\"0\"/></lane></left><right>"
      "<lane id=\"-1\" type=\"driving\"><link><successor id=\"-2\"/></link>"
      "<width sOffset=\"0\" a=\"3.5\" b=\"0\" c=\"0\" d=\"0\"/></lane></right></laneSection>"
      "<laneSection s=\"50\"><left><lane id=\"1\" type=\"driving\"><link><predecessor id=\"1\"/></link>"
      "<width sOffset=\"0\" a=\"3.5\" b=\"0\" c=\"0\" d=\"0\"/></lane></left><right>"
      "<lane id=\"-1\" type=\"driving\"><width sOffset=\"0\" a=\"3\" b=\"0\" c=\"0\" d=\"0\"/></lane>"
      "<lane id=\"-2\" type=\"driving\"><link><predecessor id=\"-1\"/></link>"
      "<width sOffset=\"0\" a=\"3.5\" b=\"0\" c=\"0\" d=\"0\"/></lane></right></laneSection>"
      "</lanes></road></OpenDRIVE>";
  const OdrMap map = Parse(xml);
  const Path forward = ImportOpenDrive(map, {});
  ASSERT_EQ(forward.size(), 101u);
  for (std::size_t i = 0; i < forward.size(); ++i) EXPECT_NEAR(forward.y[i], -1.75, 1e-12) << i;
  // Lane -2 from the start: the first section has none.
  OdrImportOptions o;
  o.lane = -2;
  EXPECT_NE(ErrorOf(xml, o).find("road 1 has no lane -2 at s = "), std::string::npos) << ErrorOf(xml, o);
  // Lane 1 keeps its id, and the step of the lane offset moves its centre
  // from 1.75 to 4.75 at s = 50: refused.
  o.lane = 1;
  EXPECT_NE(ErrorOf(xml, o).find("(1 before, 1 here) of road 1 jumps 3 m sideways at s = 50"), std::string::npos)
      << ErrorOf(xml, o);
  // Without the link, lane -1 would jump from -1.75 to 1.5: refused, naming the section.
  std::string unlinked = xml;
  unlinked.replace(unlinked.find("<link><successor id=\"-2\"/></link>"), 33, "");
  EXPECT_EQ(ErrorOf(unlinked),
            "test.xodr:1: <laneSection>: the centre of the lane driven (-1 before, -1 here) of road "
            "1 jumps 3.25 m sideways at s = 50 (a lane that ends or begins there, or a step in the "
            "lane offset; choose another lane with --lane)");
}

TEST(OpenDrive, SpeedRecordsAndTheLateralCap) {
  const double r = 40.0;
  const std::string types =
      "<type s=\"0\" type=\"rural\"><speed max=\"90\" unit=\"km/h\"/></type>"
      "<type s=\"100\" type=\"town\"/>";
  const OdrMap map = Parse(OneRoad("<arc curvature=\"0.025\"/>", 200.0, types));
  EXPECT_DOUBLE_EQ(OdrSpeedLimit(map.roads[0], 50.0), 25.0);
  EXPECT_DOUBLE_EQ(OdrSpeedLimit(map.roads[0], 150.0), 25.0);  // the record holds until another
  OdrImportOptions o;
  const Path uncapped = ImportOpenDrive(map, o);
  for (double v : uncapped.v_ref) EXPECT_DOUBLE_EQ(v, 25.0);
  o.max_lateral_accel = 3.0;
  o.max_long_accel = 2.0;
  const Path capped = ImportOpenDrive(map, o);
  const double kappa = 1.0 / (r + 1.75);
  for (std::size_t i = 0; i < capped.size(); ++i) {
    EXPECT_LE(capped.v_ref[i], std::sqrt(3.0 / SpeedCapCurvature(capped, i)));
    EXPECT_LE(capped.v_ref[i], std::sqrt(3.0 / kappa) * (1.0 + 1e-9)) << i;
  }
  EXPECT_NEAR(capped.v_ref[100], std::sqrt(3.0 / kappa), 1e-3);
  o.speed = 5.0;
  for (double v : ImportOpenDrive(map, o).v_ref) EXPECT_DOUBLE_EQ(v, 5.0);
  // Without a speed record, the road type's general limit.
  const OdrMap motorway = Parse(OneRoad("<line/>", 50.0, "<type s=\"0\" type=\"motorway\"/>"));
  EXPECT_DOUBLE_EQ(OdrSpeedLimit(motorway.roads[0], 10.0), 130.0 / 3.6);
}

TEST(OpenDrive, LinkedRoadsAreJoinedInDrivingOrder) {
  // Road 1: straight 50 m along x; road 2: an arc entered at its end (so
  // driven backwards, on its left lane); road 3 after road 2's start.
  const std::string lanes =
      "<lanes><laneSection s=\"0\"><left><lane id=\"1\" type=\"driving\"><width sOffset=\"0\" a=\"3\" b=\"0\" "
      "c=\"0\" d=\"0\"/></lane></left><right><lane id=\"-1\" type=\"driving\"><width sOffset=\"0\" a=\"3\" b=\"0\" "
      "c=\"0\" d=\"0\"/></lane></right></laneSection></lanes>";
  // Road 2 runs from the end of its arc back to (50, 0): it starts at the
  // point the arc (curvature -0.02 driven forward from (50, 0) at heading 0)
  // reaches after 30 m, heading the opposite way and curving left.
  OdrGeometry fwd;
  fwd.kind = OdrGeometry::Kind::kArc;
  fwd.x = 50.0;
  fwd.curvature = -0.02;
  fwd.length = 30.0;
  const OdrPose e = EvalGeometry(fwd, 30.0);
  const std::string xml =
      "<OpenDRIVE><road id=\"1\" length=\"50\"><link><successor elementType=\"road\" elementId=\"2\" "
      "contactPoint=\"end\"/></link><planView><geometry s=\"0\" x=\"0\" y=\"0\" hdg=\"0\" length=\"50\"><line/>"
      "</geometry></planView>" +
      lanes +
      "</road>"
      "<road id=\"2\" length=\"30\"><link><successor elementType=\"road\" elementId=\"1\" contactPoint=\"end\"/>"
      "</link><planView><geometry s=\"0\" x=\"" +
      FormatExact(e.x) + "\" y=\"" + FormatExact(e.y) + "\" hdg=\"" + FormatExact(e.hdg + M_PI) +
      "\" length=\"30\"><arc curvature=\"0.02\"/></geometry></planView>" + lanes +
      "</road><road id=\"3\" length=\"10\"><planView><geometry s=\"0\" x=\"0\" y=\"50\" hdg=\"0\" length=\"10\">"
      "<line/></geometry></planView>" +
      lanes + "</road></OpenDRIVE>";
  const OdrMap map = Parse(xml);
  OdrImportOptions o;
  o.roads = {"1", "2"};
  const Path p = ImportOpenDrive(map, o);
  // Road 2 turns right, its lane on the inside: radius 48.5.
  const double total = 50.0 + 30.0 * 48.5 / 50.0;
  EXPECT_NEAR(p.length(), std::floor(total), 1e-3);
  for (std::size_t i = 1; i < p.size(); ++i) EXPECT_NEAR(p.s[i] - p.s[i - 1], 1.0, 1e-3) << i;
  // The end: road 2's start, 1.5 m to the right of its reversed reference line.
  const double ex = e.x + 1.5 * std::sin(e.hdg), ey = e.y - 1.5 * std::cos(e.hdg);
  EXPECT_NEAR(std::hypot(p.x.back() - ex, p.y.back() - ey), total - std::floor(total), 1e-3);
  o.roads = {"1", "3"};
  EXPECT_NE(ErrorOf(xml, o).find("not linked to road 1"), std::string::npos) << ErrorOf(xml, o);
  o.roads = {"1", "9"};
  EXPECT_NE(ErrorOf(xml, o).find("no road with id \"9\""), std::string::npos);
}

TEST(OpenDrive, MalformedFilesAreOneLineErrorsNamingElementAndLine) {
  auto parse_error = [](const std::string& xml) {
    try {
      ParseOpenDrive(xml, "ROAD.xodr");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string good = OneRoad("<arc curvature=\"0.02\"/>", 10.0);
  EXPECT_EQ(parse_error(good), "");
  std::string bad = good;
  bad.replace(bad.find("curvature=\"0.02\""), 16, "");
  EXPECT_EQ(parse_error(bad), "ROAD.xodr:7: <arc>: attribute \"curvature\" is missing");
  bad = good;
  bad.replace(bad.find("0.02"), 4, "0.0x");
  EXPECT_EQ(parse_error(bad), "ROAD.xodr:7: <arc>: attribute \"curvature\" = \"0.0x\" is not a number");
  bad = good;
  bad.replace(bad.find("0.02"), 4, "1e400");
  EXPECT_NE(parse_error(bad).find("not a finite number"), std::string::npos);
  bad = good;
  bad.replace(bad.find("0.02"), 4, "20");
  EXPECT_EQ(parse_error(bad), "ROAD.xodr:7: <arc>: attribute \"curvature\" = 20: must be in [-10, 10] 1/m");
  bad = good;
  bad.replace(bad.find("<arc"), 4, "<circle");
  EXPECT_NE(parse_error(bad).find("ROAD.xodr:7: <circle>: unknown geometry"), std::string::npos);
  EXPECT_NE(parse_error("<OpenDRIVE><road id=\"1\">\n<planView>\n</OpenDRIVE>")
                .find("ROAD.xodr:2: malformed XML: XML_ERROR_MISMATCHED_ELEMENT"),
            std::string::npos);
  EXPECT_EQ(parse_error(""), "ROAD.xodr: malformed XML: XML_ERROR_EMPTY_DOCUMENT");
  EXPECT_EQ(parse_error("<roads/>"), "ROAD.xodr:1: <roads>: the root element must be <OpenDRIVE>");
  EXPECT_EQ(parse_error("<OpenDRIVE>\n</OpenDRIVE>"), "ROAD.xodr:1: <OpenDRIVE>: no <road> in the file");
  EXPECT_EQ(parse_error("<OpenDRIVE>\n<road id=\"1\"/></OpenDRIVE>"), "ROAD.xodr:2: <road>: no <planView>");
  const std::string speed =
      OneRoad("<line/>", 10.0, "<type s=\"0\" type=\"town\">\n<speed max=\"50\" unit=\"kph\"/></type>\n");
  EXPECT_EQ(parse_error(speed),
            "ROAD.xodr:6: <speed>: attribute \"unit\" = \"kph\" must be \"m/s\", \"km/h\" or \"mph\"");
}

}  // namespace
}  // namespace pf
