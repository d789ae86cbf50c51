// The one exception type the library throws for bad input: it carries the file (or
// argument) and the reason, so the CLI can print `cbrtf: error: <reason> (<file>)`.
#pragma once

#include <stdexcept>
#include <string>

namespace cbr {

class Error : public std::runtime_error {
public:
    Error(std::string reason, std::string where = {})
        : std::runtime_error(where.empty() ? reason : reason + " (" + where + ")"),
          reason_(std::move(reason)), where_(std::move(where)) {}
    const std::string& reason() const { return reason_; }
    const std::string& where() const { return where_; }

private:
    std::string reason_;
    std::string where_;
};

}  // namespace cbr
