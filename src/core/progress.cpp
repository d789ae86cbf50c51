// Progress bar and warnings on stderr.
#include "core/progress.h"

#include <cstdio>
#include <unistd.h>

namespace cbr {

Progress::Progress(std::string label, std::size_t total, bool enabled)
    : label_(std::move(label)), total_(total), enabled_(enabled), tty_(::isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() {
    if (tty_ && enabled_ && !finished_ && done_ > 0) std::fputc('\n', stderr);
}

void Progress::step(const std::string& item) {
    ++done_;
    draw(item);
}

void Progress::finish() {
    if (finished_) return;
    finished_ = true;
    if (!enabled_) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (tty_) std::fputc('\n', stderr);
    std::fprintf(stderr, "%s: %zu/%zu done in %.1f s\n", label_.c_str(), done_, total_, s);
}

void Progress::draw(const std::string& item) {
    if (!enabled_ || total_ == 0) return;
    const double frac = double(done_) / double(total_);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (tty_) {
        constexpr int kWidth = 30;
        const int filled = int(frac * kWidth);
        std::fprintf(stderr, "\r%s [%.*s%*s] %zu/%zu %.0fs %s\x1b[K", label_.c_str(), filled,
                     "##############################", kWidth - filled, "", done_, total_, s, item.c_str());
        std::fflush(stderr);
        return;
    }
    const int decile = int(frac * 10);
    if (decile == lastDecile_ && done_ != total_) return;
    lastDecile_ = decile;
    std::fprintf(stderr, "%s: %zu/%zu (%.0f%%) %.1fs %s\n", label_.c_str(), done_, total_, frac * 100, s, item.c_str());
}

void warn(const std::string& message) { std::fprintf(stderr, "cbrtf: warning: %s\n", message.c_str()); }

}  // namespace cbr
