#include "offset_diff_drive/link/reply_faults.h"

#include <cmath>
#include <string>

#include "offset_diff_drive/config/error.h"

namespace odd::link {
namespace {

bool every(int n, std::uint64_t k) {
  return n > 0 && k % static_cast<std::uint64_t>(n) == 0;
}

}  // namespace

void ReplyFaults::validate(const char* section) const {
  const std::string where = std::string(section) + ": ";
  const std::pair<const char*, int> counts[] = {
      {"drop_every", drop_every},       {"duplicate_every", duplicate_every},
      {"reorder_every", reorder_every}, {"corrupt_every", corrupt_every},
      {"truncate_every", truncate_every}, {"empty_every", empty_every},
      {"foreign_every", foreign_every}};
  for (const auto& [name, n] : counts) {
    if (n < 0) throw config::Error(where + "'" + name + "' must be >= 0, got " + std::to_string(n));
  }
  for (const auto& [name, x] : {std::pair<const char*, double>{"drop_fraction", drop_fraction},
                                {"corrupt_fraction", corrupt_fraction}}) {
    if (!(x >= 0.0 && x <= 1.0)) {
      throw config::Error(where + "'" + name + "' must be in [0, 1], got " + std::to_string(x));
    }
  }
  if (!(delay_ms >= 0.0 && std::isfinite(delay_ms))) {
    throw config::Error(where + "'delay_ms' must be finite and >= 0, got " +
                        std::to_string(delay_ms));
  }
  if (!std::isfinite(silent_after) || !std::isfinite(silent_for)) {
    throw config::Error(where + "'silent_after' and 'silent_for' must be finite");
  }
}

FaultyReplies::FaultyReplies(const ReplyFaults& f, const char* section) : f_(f), rng_(f.seed) {
  f_.validate(section);
}

bool FaultyReplies::pass(double t_s, std::int64_t now_ns, const std::uint8_t* reply,
                         std::size_t n, std::vector<Outgoing>* out) {
  const std::uint64_t k = ++replies_;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const bool silent = f_.silent_after >= 0 && t_s >= f_.silent_after &&
                      (f_.silent_for < 0 || t_s < f_.silent_after + f_.silent_for);
  if (silent || every(f_.drop_every, k) || (f_.drop_fraction > 0 && u(rng_) < f_.drop_fraction)) {
    ++dropped_;
    return false;
  }
  std::vector<std::uint8_t> b(reply, reply + n);
  if ((every(f_.corrupt_every, k) || (f_.corrupt_fraction > 0 && u(rng_) < f_.corrupt_fraction)) &&
      b.size() > kCorruptByte) {
    b[kCorruptByte] ^= 0x01;
    ++corrupted_;
  }
  if (every(f_.truncate_every, k)) b.resize(b.size() > kTruncateBytes ? b.size() - kTruncateBytes : 0);
  const std::int64_t due = now_ns + static_cast<std::int64_t>(std::llround(f_.delay_ms * 1e6));
  if (every(f_.reorder_every, k) && held_.empty()) {
    held_ = std::move(b);
    return false;
  }
  out->push_back({due, b, false});
  if (!held_.empty()) {  // the held one goes after this newer one
    out->push_back({due, std::move(held_), false});
    held_.clear();
  }
  if (every(f_.duplicate_every, k)) out->push_back({due, b, false});
  if (every(f_.foreign_every, k)) out->push_back({due, b, true});
  if (every(f_.empty_every, k)) out->push_back({due, {}, false});
  return true;
}

}  // namespace odd::link
