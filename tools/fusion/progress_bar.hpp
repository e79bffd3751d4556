// A progress line on stderr for the long commands (prep, run, sim): a bar with rate and ETA on a
// terminal, one line per 10 % otherwise (logs stay readable).
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace fusion::cli {

class ProgressBar {
 public:
  explicit ProgressBar(std::string label, std::string unit = "frames")
      : label_(std::move(label)), unit_(std::move(unit)), tty_(isatty(2) != 0), start_(Clock::now()) {}

  void operator()(std::size_t done, std::size_t total) {
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const double rate = elapsed > 0 ? double(done) / elapsed : 0.0;
    const double eta = rate > 0 ? double(total - done) / rate : 0.0;
    const int percent = total ? static_cast<int>(100 * done / total) : 100;
    if (tty_) {
      constexpr int width = 30;
      const int filled = total ? static_cast<int>(width * done / total) : width;
      std::string bar(static_cast<std::size_t>(filled), '#');
      bar.append(static_cast<std::size_t>(width - filled), '-');
      std::fprintf(stderr, "\r%s [%s] %zu/%zu %s %5.1f %s/s ETA %3.0f s ", label_.c_str(), bar.c_str(), done, total,
                   unit_.c_str(), rate, unit_.c_str(), eta);
      if (done == total) std::fprintf(stderr, "\n");
    } else if (percent / 10 > last_decile_ || done == total) {
      last_decile_ = percent / 10;
      std::fprintf(stderr, "%s: %zu/%zu %s (%d %%), %.1f %s/s\n", label_.c_str(), done, total, unit_.c_str(), percent,
                   rate, unit_.c_str());
    }
    std::fflush(stderr);
  }

  double elapsed_seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  using Clock = std::chrono::steady_clock;
  std::string label_, unit_;
  bool tty_;
  Clock::time_point start_;
  int last_decile_ = -1;
};

}  // namespace fusion::cli
