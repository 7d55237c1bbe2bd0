// The servo laws by name: one line per law. Each law's file defines its parse function.
#include <algorithm>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/grasp/servo_law.h"

namespace vsgrasp {

ServoLawMaker parseStopAndLook(const ConfigNode& section);        // stop_and_look.cpp
ServoLawMaker parseWhileMoving(const ConfigNode& section);        // while_moving.cpp
ServoLawMaker parsePaperProportional(const ConfigNode& section);  // paper_proportional.cpp

namespace {

struct RegisteredLaw {
  const char* name;
  ServoLawMaker (*parse)(const ConfigNode& section);
};

const RegisteredLaw kServoLaws[] = {
    {"stop_and_look", parseStopAndLook},
    {"while_moving", parseWhileMoving},
    {"paper_proportional", parsePaperProportional},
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
  if (law != std::end(kServoLaws)) return;
  std::string known;
  for (const RegisteredLaw& l : kServoLaws) known += (known.empty() ? "" : ", ") + std::string(l.name);
  node.fail(key, "unknown servo law '" + name + "' (known: " + known + ")");
}

std::map<std::string, ServoLawMaker> parseServoLaws(const ConfigNode& servo) {
  std::map<std::string, ServoLawMaker> laws;
  for (const RegisteredLaw& law : kServoLaws) laws[law.name] = law.parse(servo.child(law.name));
  return laws;
}

}  // namespace vsgrasp
