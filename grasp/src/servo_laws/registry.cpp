// The servo laws by name: one line per law. Each law's file defines its parse function.
#include <algorithm>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/grasp/servo_law.h"

namespace vsgrasp {

ServoLawMaker parseStopAndLook(const ConfigNode& section);  // stop_and_look.cpp
ServoLawMaker parseWhileMoving(const ConfigNode& section);  // while_moving.cpp

namespace {

struct RegisteredLaw {
  const char* name;
  ServoLawMaker (*parse)(const ConfigNode& section);  // nullptr: registered, not implemented yet
  const char* pending = "";                           // why not yet
};

const RegisteredLaw kServoLaws[] = {
    {"stop_and_look", parseStopAndLook},
    {"while_moving", parseWhileMoving},
    {"paper_proportional", nullptr, "not implemented yet, see issue 33"},
};

}  // namespace

std::vector<std::string> servoLawNames() {
  std::vector<std::string> names;
  for (const RegisteredLaw& law : kServoLaws) names.push_back(law.name);
  return names;
}

void checkServoLaw(const std::string& name, const ConfigNode& node, const std::string& key) {
  const auto law = std::find_if(std::begin(kServoLaws), std::end(kServoLaws),
                                [&](const RegisteredLaw& l) { return name == l.name; });
  if (law != std::end(kServoLaws) && law->parse) return;
  if (law != std::end(kServoLaws)) node.fail(key, name + ": " + law->pending);
  std::string known;
  for (const RegisteredLaw& l : kServoLaws)
    if (l.parse) known += (known.empty() ? "" : ", ") + std::string(l.name);
  node.fail(key, "unknown servo law '" + name + "' (known: " + known + ")");
}

std::map<std::string, ServoLawMaker> parseServoLaws(const ConfigNode& servo) {
  std::map<std::string, ServoLawMaker> laws;
  for (const RegisteredLaw& law : kServoLaws)
    if (law.parse) laws[law.name] = law.parse(servo.child(law.name));
  return laws;
}

}  // namespace vsgrasp
