#pragma once
// The rig mapping as a YAML node, for the files that embed it (session.yaml embeds the rig file
// as used under its key `rig`). Private to the formats component.

#include <yaml-cpp/yaml.h>

#include "rigcal/calib/formats/rig_config.h"
#include "yaml_io.h"

namespace rigcal {

// Validates as parse_rig_config does; error keys are prefixed with the value's key.
RigConfig rig_config_from_value(const yaml_io::Value& value);
void emit_rig_config(YAML::Emitter& out, const RigConfig& rig);  // one mapping

}  // namespace rigcal
