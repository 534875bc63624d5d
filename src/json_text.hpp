#pragma once
// The text of the JSON that kickgas writes (the summary JSON, `kickgas plan --json`): built as
// nlohmann::ordered_json, so that members keep the documented order and strings are escaped by
// the library. Internal to kickgas_core (nlohmann-json is a private dependency).
#include <string>

#include <nlohmann/json.hpp>

namespace kickgas {

// The object's members one per line, and the elements of a member that is an array one per line;
// everything else compact. Strings are escaped to ASCII (\uXXXX for non-ASCII, invalid UTF-8
// replaced by U+FFFD); non-finite numbers are null; doubles in the shortest form that reads back
// as the same double. Ends with a newline.
std::string json_text(const nlohmann::ordered_json& object);

}  // namespace kickgas
