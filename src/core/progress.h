// Progress for long work, on stderr: a redrawn bar on a terminal, a line per ~10 % (and
// at the end) otherwise, so logs stay readable. Also the one-line warning format.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace cbr {

class Progress {
public:
    Progress(std::string label, std::size_t total, bool enabled = true);
    ~Progress();
    void step(const std::string& item = {});  // one unit done
    void finish();

private:
    void draw(const std::string& item);
    std::string label_;
    std::size_t total_, done_ = 0;
    int lastDecile_ = -1;
    bool enabled_, tty_, finished_ = false;
    std::chrono::steady_clock::time_point start_;
};

void warn(const std::string& message);  // "cbrtf: warning: <message>" on stderr

}  // namespace cbr
