// The cell's URDF: each robot's document copied element by element into one new document under
// a `world` link, its names prefixed.

#include "narrate/urdf/compose.hpp"

#include <tinyxml2.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <set>

#include "narrate/core/error.hpp"
#include "narrate/urdf/validator.hpp"

namespace narrate {
namespace {

using tinyxml2::XMLDocument;
using tinyxml2::XMLElement;

// Enough digits that the pose reads back as the same doubles.
std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v == 0.0 ? 0.0 : v);  // no "-0"
  return buf;
}

// "r p y" of URDF's fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll).
std::string rpy_of(const std::array<double, 4>& q) {
  const Eigen::Matrix3d r =
      Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized().toRotationMatrix();
  const Eigen::Vector3d ypr = r.eulerAngles(2, 1, 0);
  return number(ypr.z()) + " " + number(ypr.y()) + " " + number(ypr.x());
}

void prefix_attribute(XMLElement* e, const char* attribute, const std::string& prefix) {
  if (!e) return;
  if (const char* v = e->Attribute(attribute)) e->SetAttribute(attribute, (prefix + v).c_str());
}

// The element's copy, renamed: its own name, and the references inside it to names of the
// same robot (a joint's parent, child and mimic; a visual's material).
XMLElement* renamed_copy(const XMLElement& e, XMLDocument& into, const std::string& prefix,
                         const std::set<std::string>& materials) {
  XMLElement* c = e.DeepClone(&into)->ToElement();
  prefix_attribute(c, "name", prefix);
  const std::string kind = e.Name();
  if (kind == "joint") {
    prefix_attribute(c->FirstChildElement("parent"), "link", prefix);
    prefix_attribute(c->FirstChildElement("child"), "link", prefix);
    prefix_attribute(c->FirstChildElement("mimic"), "joint", prefix);
  } else if (kind == "link") {
    for (XMLElement* v = c->FirstChildElement("visual"); v; v = v->NextSiblingElement("visual")) {
      XMLElement* m = v->FirstChildElement("material");
      if (m && m->Attribute("name") && materials.count(m->Attribute("name")))
        prefix_attribute(m, "name", prefix);
    }
  }
  return c;
}

// The fixed joint from `parent` to the robot's root link, at the robot's pose.
XMLElement* fixed_joint(XMLDocument& into, const PlacedUrdf& r, const std::string& parent,
                        const std::string& root) {
  XMLElement* j = into.NewElement("joint");
  j->SetAttribute("name", (parent + "_to_" + r.prefix + root).c_str());
  j->SetAttribute("type", "fixed");
  XMLElement* origin = j->InsertNewChildElement("origin");
  origin->SetAttribute(
      "xyz",
      (number(r.position[0]) + " " + number(r.position[1]) + " " + number(r.position[2])).c_str());
  origin->SetAttribute("rpy", rpy_of(r.orientation).c_str());
  j->InsertNewChildElement("parent")->SetAttribute("link", parent.c_str());
  j->InsertNewChildElement("child")->SetAttribute("link", (r.prefix + root).c_str());
  return j;
}

// Copies one robot into the cell's <robot> element, its root fixed to `parent`.
void add_robot(const PlacedUrdf& r, XMLDocument& cell, XMLElement* robot,
               const std::string& parent) {
  const UrdfIndex index = validate_urdf(r.xml, r.origin);
  XMLDocument doc;
  doc.Parse(r.xml.c_str(), r.xml.size());  // the validator has parsed it already
  const XMLElement* top = doc.RootElement();
  std::set<std::string> materials;
  for (const XMLElement* m = top->FirstChildElement("material"); m;
       m = m->NextSiblingElement("material"))
    if (m->Attribute("name")) materials.insert(m->Attribute("name"));
  for (const XMLElement* e = top->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const std::string kind = e->Name();
    if (kind == "link" || kind == "joint" || kind == "material")
      robot->InsertEndChild(renamed_copy(*e, cell, r.prefix, materials));
  }
  robot->InsertEndChild(fixed_joint(cell, r, parent, index.root_link));
}

// The document as text, checked by the validator.
std::string checked_text(const XMLDocument& doc, const UrdfOrigin& origin) {
  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  std::string xml = printer.CStr();
  validate_urdf(xml, origin);
  return xml;
}

}  // namespace

std::string compose_cell_urdf(const std::string& name, const std::vector<PlacedUrdf>& robots) {
  if (robots.empty()) throw InputError("cell URDF '" + name + "': no robot to compose");
  XMLDocument cell;
  cell.InsertEndChild(cell.NewDeclaration());
  XMLElement* robot = cell.NewElement("robot");
  robot->SetAttribute("name", name.c_str());
  cell.InsertEndChild(robot);
  robot->InsertNewChildElement("link")->SetAttribute("name", "world");
  for (const PlacedUrdf& r : robots) add_robot(r, cell, robot, "world");
  UrdfOrigin origin = robots.front().origin;
  origin.source = "cell URDF '" + name + "'";
  return checked_text(cell, origin);  // names two robots share, a 'world' link of their own
}

std::string attach_urdf(const PlacedUrdf& arm, const std::string& parent_link,
                        const PlacedUrdf& tool) {
  const UrdfIndex index = validate_urdf(arm.xml, arm.origin);
  if (index.link_line(parent_link) == 0)
    throw InputError(arm.origin.source + ": no link '" + parent_link + "' to attach " +
                     tool.origin.source + " to");
  XMLDocument doc;
  doc.Parse(arm.xml.c_str(), arm.xml.size());
  add_robot(tool, doc, doc.RootElement(), parent_link);
  UrdfOrigin origin = arm.origin;
  origin.source = arm.origin.source + " with " + tool.origin.source;
  return checked_text(doc, origin);
}

}  // namespace narrate
