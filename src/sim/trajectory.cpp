// Procedural drives and KITTI pose files (include/fusion/sim/trajectory.hpp).
//
// The procedural driver is a small vehicle model integrated at 100 Hz and sampled at 10 Hz, made
// to cover the odometry network's labels (delta_d 0-2.70 m, delta_theta ±5.6° per frame):
//  - city stretches (90-300 s) of blocks (8-14 m/s, 60-250 m) that end at an intersection where the
//    car goes straight, turns 90° on a 9-22 m radius at 4-6.5 m/s (lateral acceleration <= 3.5 m/s²),
//    or takes a tight corner (90°, 5-8 m) or a U-turn / hairpin (180°, 5-6.5 m) at 4-6 m/s, near
//    full lock, up to 5.5°/frame (yaw rate <= 0.96 rad/s, lateral acceleration <= 4.7 m/s²);
//    before that it may stop for 2-20 s (a real standstill: the pose does not move) or crawl in a
//    queue at 0.3-3 m/s for 3-8 s. The manoeuvres are dealt from shuffled decks (every 11 blocks
//    hold each turn kind, every 10 blocks two stops, a crawl and a crawl then stop), so that
//    even a short drive covers them;
//  - highway stretches (30-90 s) at 19-26.9 m/s (up to 2.69 m/frame; the fast end dealt twice as
//    often), speed changes every 300-900 m, curvature radius >= 800 m. World::around lays highway
//    road above kHighwaySceneSpeed (16 m/s), which the city never reaches and the highway never
//    drops under while cruising.
// The `turns` style (DriveStyle) keeps to the city, with blocks of 10-40 m at 5-10 m/s that end in
// a turn 10 times out of 11 (its deck per side: two ordinary turns, two tight corners, a U-turn),
// with fewer holds. 28 % of its frames turn faster than 1°/frame and 11 % faster than 3°, against 7 % and 2.4 % for
// `mixed` (3 seeds of 2000 frames; the six 2500-frame mixed drives of tools/make_kitti_split.sh).
// Acceleration is limited to +2 / -3.5 m/s² with a jerk limit, curvature ramps in and out like a
// clothoid, the road height is smooth noise over the map (grades up to about 3 %; by place, so a
// road driven twice is at the same height), and the body pitches with acceleration and rolls with
// lateral acceleration. The drive steers back toward the start when it wanders over ~1.5 km away,
// so the world stays small.
#include "fusion/sim/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "fusion/sim/random.hpp"

namespace fusion::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

Eigen::Isometry3d interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double alpha) {
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = qa.slerp(alpha, qb).normalized().toRotationMatrix();
  out.translation() = a.translation() + alpha * (b.translation() - a.translation());
  return out;
}

double wrap_angle(double a) {
  while (a > kPi) a -= 2.0 * kPi;
  while (a < -kPi) a += 2.0 * kPi;
  return a;
}

// Parses the 12 numbers of one pose line; returns false with `why` on failure.
bool parse_pose_line(const std::string& line, Eigen::Isometry3d& pose, std::string& why) {
  double v[12];
  const char* p = line.c_str();
  int count = 0;
  while (true) {
    while (*p == ' ' || *p == '\t' || *p == '\r') ++p;
    if (*p == '\0') break;
    char* end = nullptr;
    const double x = std::strtod(p, &end);
    if (end == p) {
      why = "expected a number, found '" + std::string(p, std::min<std::size_t>(std::strlen(p), 20)) + "'";
      return false;
    }
    if (count < 12) v[count] = x;
    ++count;
    p = end;
  }
  if (count != 12) {
    why = "expected 12 numbers (3x4 row-major pose), found " + std::to_string(count);
    return false;
  }
  for (double x : v)
    if (!std::isfinite(x)) {
      why = "non-finite value";
      return false;
    }
  pose = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) pose.matrix()(r, c) = v[r * 4 + c];
  const Eigen::Matrix3d R = pose.linear();
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho > 1e-3 || R.determinant() < 0.0) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "rotation is not a rotation (max |R^T R - I| = %.3g, det = %.3g)", ortho,
                  R.determinant());
    why = buf;
    return false;
  }
  return true;
}

Trajectory parse_poses_text(const std::string& text, const std::string& name) {
  Trajectory traj;
  std::istringstream in(text);
  std::string line;
  std::size_t line_no = 0, blank_line = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) {
      if (blank_line == 0) blank_line = line_no;
      continue;
    }
    if (blank_line != 0)
      throw std::runtime_error(name + ":" + std::to_string(blank_line) + ": blank line inside the pose list");
    Eigen::Isometry3d pose;
    std::string why;
    if (!parse_pose_line(line, pose, why)) throw std::runtime_error(name + ":" + std::to_string(line_no) + ": " + why);
    if (!traj.poses.empty()) {
      const double step = (pose.translation() - traj.poses.back().translation()).norm();
      if (step > 50.0)
        throw std::runtime_error(name + ":" + std::to_string(line_no) + ": the camera moves " + std::to_string(step) +
                                 " m in one frame (at most 50 m expected at 10 Hz)");
    }
    traj.poses.push_back(pose);
  }
  if (traj.poses.empty()) throw std::runtime_error(name + ": no poses (expected one 3x4 pose a line)");
  // KITTI's first pose is the identity; re-express the others relative to it if it is not.
  const Eigen::Isometry3d first = traj.poses.front();
  const double off = (first.matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff();
  if (off > 1e-4) {
    const Eigen::Isometry3d inv = first.inverse();
    for (auto& p : traj.poses) p = inv * p;
    traj.rebased = true;
  }
  return traj;
}

// ---- procedural driver ------------------------------------------------------------------------

// Speeds and manoeuvre limits of the procedural driver.
constexpr double kCitySpeedMin = 8.0, kCitySpeedMax = 14.0;         // m/s, cruise in a city block
constexpr double kHighwaySpeedMin = 19.0, kHighwaySpeedMax = 26.9;  // m/s: delta_d stays under 2.70 m/frame
static_assert(kCitySpeedMax < kHighwaySceneSpeed && kHighwaySceneSpeed < kHighwaySpeedMin,
              "World::around must see city blocks as town and highway stretches as highway");
static_assert(kHighwaySpeedMax <= kMaxProceduralSpeed, "highway cruise above the speed clamp");
constexpr double kTurnLateralAccel = 3.5;       // m/s², ordinary 90° turns
constexpr double kTightTurnLateralAccel = 4.7;  // m/s², tight corners and U-turns at low speed (~0.48 g)
constexpr double kMaxYawRate = 0.96;            // rad/s: 5.5°/frame
constexpr double kMaxCurvature = 0.2;           // 1/m: a 5 m radius, about a car's full lock
constexpr double kCurvatureSlope = 0.1 / 6.0;   // 1/m², curvature ramp per metre of travel
constexpr double kTightCurvatureSlope = 0.1 / 2.5;  // 1/m², quicker steering into a tight turn
constexpr double kCrawlSpeedMin = 0.3, kCrawlSpeedMax = 3.0;  // m/s, creeping in a queue
constexpr double kPlannedBraking = 1.8;         // m/s², braking planned ahead of a stop, turn or queue

// A shuffled bag of cards, dealt one at a time and reshuffled when empty, so that every run of
// `cards.size()` deals holds each card: even a short drive meets every manoeuvre.
template <class Card>
struct Deck {
  std::vector<Card> cards;
  std::size_t next = 0;

  Card deal(Rng& rng) {
    if (next == 0)
      for (std::size_t i = cards.size(); i > 1; --i) std::swap(cards[i - 1], cards[rng.below(std::uint32_t(i))]);
    const Card card = cards[next];
    next = (next + 1) % cards.size();
    return card;
  }
};

struct Driver {
  enum class Regime { city, highway };
  enum class Event { straight, left, right };
  enum class Phase { drive, stopped, turning, crawling };
  // What a city block ends with, and what holds the car up before that.
  enum class Manoeuvre { straight, left, right, tight_left, tight_right, u_turn_left, u_turn_right };
  enum class Hold { none, stop, crawl, crawl_then_stop };

  Rng rng;
  std::uint32_t noise_seed;
  Regime regime = Regime::city;
  Phase phase = Phase::drive;
  double t = 0, x = 0, y = 0, psi = 0, v = 0, a = 0, kappa = 0, s = 0;
  double cruise_v = 10, regime_end = 0;
  double s_event = 0, turn_radius = 12, turn_v = 5, wait_until = 0;
  double turn_angle = kPi / 2, turned = 0, curvature_slope = kCurvatureSlope;
  double s_crawl = 0, crawl_v = 1, crawl_hold = 5, crawl_until = 0;
  Event event = Event::straight;
  bool stop_first = false, ramping_out = false, crawl_ahead = false, crawl_reached = false;
  Deck<Manoeuvre> manoeuvres{{Manoeuvre::straight, Manoeuvre::straight, Manoeuvre::straight, Manoeuvre::left,
                              Manoeuvre::left, Manoeuvre::right, Manoeuvre::right, Manoeuvre::tight_left,
                              Manoeuvre::tight_right, Manoeuvre::u_turn_left, Manoeuvre::u_turn_right}};
  Deck<Hold> holds{{Hold::none, Hold::none, Hold::none, Hold::none, Hold::none, Hold::none, Hold::stop, Hold::stop,
                    Hold::crawl, Hold::crawl_then_stop}};
  // Highway cruise bands, m/s: the fast end twice, so that frames near 2.7 m are not rare.
  Deck<std::pair<double, double>> highway_speeds{{{kHighwaySpeedMin, 22.0}, {22.0, 24.5}, {24.5, kHighwaySpeedMax},
                                                  {24.5, kHighwaySpeedMax}}};

  DriveStyle style = DriveStyle::mixed;

  Driver(std::uint64_t seed, DriveStyle drive_style)
      : rng(hash_of(seed, 0x7A11ull)), noise_seed(std::uint32_t(hash_of(seed, 0xBEEFull))), style(drive_style) {
    if (style == DriveStyle::turns) {
      manoeuvres.cards = {Manoeuvre::straight, Manoeuvre::left,        Manoeuvre::right,       Manoeuvre::tight_left,
                          Manoeuvre::tight_right, Manoeuvre::u_turn_left, Manoeuvre::u_turn_right, Manoeuvre::left,
                          Manoeuvre::right,    Manoeuvre::tight_left,  Manoeuvre::tight_right};
      holds.cards = {Hold::none, Hold::none, Hold::none, Hold::none, Hold::none, Hold::none, Hold::none, Hold::none,
                     Hold::stop, Hold::crawl};
    }
    regime = style == DriveStyle::mixed && rng.chance(0.2) ? Regime::highway : Regime::city;
    regime_end = regime == Regime::city ? rng.uniform(90, 300) : rng.uniform(30, 90);
    cruise_v = regime == Regime::city ? rng.uniform(kCitySpeedMin, kCitySpeedMax)
                                      : highway_cruise_speed();
    v = rng.chance(0.4) ? 0.0 : cruise_v * rng.uniform(0.6, 1.0);
    psi = rng.uniform(-kPi, kPi);
    new_block();
  }

  double distance_from_start() const { return std::hypot(x, y); }

  double highway_cruise_speed() {
    const auto [lo, hi] = highway_speeds.deal(rng);
    return rng.uniform(lo, hi);
  }

  void new_block() {
    phase = Phase::drive;
    ramping_out = false;
    crawl_ahead = false;
    curvature_slope = kCurvatureSlope;
    if (t >= regime_end && style == DriveStyle::mixed) {
      regime = regime == Regime::city ? Regime::highway : Regime::city;
      regime_end = t + (regime == Regime::city ? rng.uniform(90, 300) : rng.uniform(30, 90));
    }
    if (regime == Regime::highway) {
      cruise_v = highway_cruise_speed();
      s_event = s + rng.uniform(300, 900);
      event = Event::straight;
      stop_first = false;
      return;
    }
    const bool turns = style == DriveStyle::turns;
    cruise_v = turns ? rng.uniform(5.0, 10.0) : rng.uniform(kCitySpeedMin, kCitySpeedMax);
    double length = turns ? rng.uniform(10, 40) : rng.uniform(60, 250);
    const Manoeuvre m = manoeuvres.deal(rng);
    const Hold hold = holds.deal(rng);
    const bool tight = m == Manoeuvre::tight_left || m == Manoeuvre::tight_right || m == Manoeuvre::u_turn_left ||
                       m == Manoeuvre::u_turn_right;
    event = m == Manoeuvre::straight ? Event::straight
            : m == Manoeuvre::left || m == Manoeuvre::tight_left || m == Manoeuvre::u_turn_left ? Event::left
                                                                                                  : Event::right;
    if (distance_from_start() > 1200 && event != Event::straight && rng.chance(0.85)) {
      // Turn toward the start: left if the start lies to the left of the heading.
      const double to_start = std::atan2(-y, -x);
      event = wrap_angle(to_start - psi) > 0 ? Event::left : Event::right;
    }
    stop_first = hold == Hold::stop || hold == Hold::crawl_then_stop;
    if (tight) {
      // Near full lock: a tight corner (90°) or a U-turn / hairpin (180°) on a 5-8 m radius.
      turn_angle = m == Manoeuvre::u_turn_left || m == Manoeuvre::u_turn_right ? kPi : kPi / 2;
      turn_radius = turn_angle > kPi / 2 ? rng.uniform(5, 6.5) : rng.uniform(5, 8);
      turn_v = std::min({rng.uniform(4.0, 6.2), std::sqrt(kTightTurnLateralAccel * turn_radius), kMaxYawRate * turn_radius});
      curvature_slope = kTightCurvatureSlope;
    } else {
      turn_angle = kPi / 2;
      turn_radius = event == Event::right ? rng.uniform(9, 16) : rng.uniform(12, 22);
      turn_v = std::min(rng.uniform(4.0, 6.5), std::sqrt(kTurnLateralAccel * turn_radius));
    }
    // Room to brake for the intersection (coming off a fast highway stretch, say).
    const double v_at_event = stop_first ? 0.0 : event == Event::straight ? v : turn_v;
    length = std::max(length, (v * v - v_at_event * v_at_event) / (2 * kPlannedBraking) + 15.0);
    if (hold == Hold::crawl || hold == Hold::crawl_then_stop) {
      // Queueing traffic in the block: slow to a crawl for a few seconds, then go on. The queue
      // lies past the braking distance and the crawl ends well before the intersection.
      crawl_v = rng.uniform(kCrawlSpeedMin, kCrawlSpeedMax);
      crawl_hold = rng.uniform(3, 8);
      const double v_before = std::max(v, cruise_v);
      const double braking = (v_before * v_before - crawl_v * crawl_v) / (2 * kPlannedBraking) + 5.0;
      const double crawl_and_margin = 1.4 * kCrawlSpeedMax * crawl_hold + 15.0;
      length = std::max(length, braking + crawl_and_margin + 10.0);
      crawl_ahead = true;
      crawl_reached = false;
      s_crawl = s + rng.uniform(braking, length - crawl_and_margin);
    }
    s_event = s + length;
  }

  void start_turn() {
    phase = Phase::turning;
    turned = 0.0;
  }

  void step(double dt) {
    const double b = kPlannedBraking;
    double v_cmd = cruise_v;
    double kappa_goal = 0.0;
    const double dist = s_event - s;
    if (phase == Phase::stopped) {
      v_cmd = 0.0;
      if (t >= wait_until) {
        stop_first = false;
        if (event == Event::straight) {
          phase = Phase::drive;
          s_event = s;  // cross the intersection, then a new block
        } else {
          start_turn();
        }
      }
    } else if (phase == Phase::crawling) {
      // Creep with the queue, its pace wandering ±30 %; the hold starts once down to crawling speed.
      v_cmd = std::clamp(crawl_v * (1.0 + 0.3 * value_noise2(t / 1.5, 9.5, noise_seed + 31)), kCrawlSpeedMin,
                         kCrawlSpeedMax);
      kappa_goal = (1.0 / 600) * value_noise2(s / 150.0, 0.5, noise_seed);  // the block's gentle bends
      if (!crawl_reached && v < crawl_v * 1.3 + 0.2) {
        crawl_reached = true;
        crawl_until = t + crawl_hold;
      }
      if ((crawl_reached && t >= crawl_until) || dist < 10.0) {
        phase = Phase::drive;
        crawl_ahead = false;
      }
    } else if (phase == Phase::drive) {
      // Gentle bends inside a block; on the highway, home toward the start when far out.
      const double amp = regime == Regime::city ? 1.0 / 600 : 1.0 / 1500;
      kappa_goal = amp * value_noise2(s / 150.0, 0.5, noise_seed);
      if (regime == Regime::highway && distance_from_start() > 1800) {
        const double to_start = std::atan2(-y, -x);
        kappa_goal += (wrap_angle(to_start - psi) > 0 ? 1.0 : -1.0) / 900.0;
      }
      if (stop_first) v_cmd = std::min(v_cmd, std::sqrt(std::max(0.0, 2 * b * (dist - 1.0))));
      if (event != Event::straight) v_cmd = std::min(v_cmd, std::sqrt(turn_v * turn_v + 2 * b * std::max(0.0, dist)));
      if (crawl_ahead) v_cmd = std::min(v_cmd, std::sqrt(crawl_v * crawl_v + 2 * b * std::max(0.0, s_crawl - s)));
      if (crawl_ahead && s >= s_crawl) {
        phase = Phase::crawling;
      } else if (stop_first && dist < 2.0 && v < 0.4) {
        phase = Phase::stopped;
        v = a = 0.0;
        wait_until = t + rng.uniform(2, 20);
      } else if (dist <= 0.0) {
        if (event == Event::straight) new_block();
        else start_turn();
      }
    }
    if (phase == Phase::turning) {
      v_cmd = turn_v;
      const double dir = event == Event::left ? 1.0 : -1.0;
      // Straighten out so that the curvature reaches zero as the heading reaches the goal.
      const double remaining = turn_angle - turned;
      if (!ramping_out && remaining <= kappa * kappa / (2.0 * curvature_slope)) ramping_out = true;
      kappa_goal = ramping_out ? 0.0 : dir / turn_radius;
      if (ramping_out && std::abs(kappa) < 1e-4) new_block();
    }
    // Speed: proportional controller with braking feed-forward for a stop line, a turn or a queue
    // ahead, acceleration and jerk limited.
    double a_cmd = std::clamp(0.8 * (v_cmd - v), -3.0, regime == Regime::city ? 2.0 : 1.5);
    if (phase == Phase::drive && stop_first) {
      const double need = v * v / (2.0 * std::max(dist - 1.0, 0.05));
      if (need > 0.3) a_cmd = std::min(a_cmd, -std::min(need, 3.5));
    } else if (phase == Phase::drive && event != Event::straight && v > turn_v && dist > 0.0) {
      const double need = (v * v - turn_v * turn_v) / (2.0 * std::max(dist, 0.5));
      if (need > 0.3) a_cmd = std::min(a_cmd, -std::min(need, 3.0));
    }
    if (phase == Phase::drive && crawl_ahead && v > crawl_v && s < s_crawl) {
      const double need = (v * v - crawl_v * crawl_v) / (2.0 * std::max(s_crawl - s, 0.5));
      if (need > 0.3) a_cmd = std::min(a_cmd, -std::min(need, 3.0));
    }
    a += std::clamp(a_cmd - a, -4.0 * dt, 4.0 * dt);
    if (phase == Phase::stopped) a = 0.0;
    // Curvature: a clothoid-like ramp (0.1 1/m over 6 m of travel, 2.5 m into a tight turn).
    kappa_goal = std::clamp(kappa_goal, -kMaxCurvature, kMaxCurvature);
    const double kappa_rate = std::max(v, 1.0) * curvature_slope;
    kappa += std::clamp(kappa_goal - kappa, -kappa_rate * dt, kappa_rate * dt);
    v = std::clamp(v + a * dt, 0.0, kMaxProceduralSpeed);
    if (v == 0.0 && a < 0.0) a = 0.0;
    // Never beyond full lock, the yaw-rate limit or the tight-turn lateral acceleration, whatever
    // the speed on entering a turn.
    const double kappa_limit = std::min({kMaxCurvature, kMaxYawRate / std::max(v, 1e-3),
                                         kTightTurnLateralAccel / std::max(v * v, 1e-6)});
    kappa = std::clamp(kappa, -kappa_limit, kappa_limit);
    const double dpsi = v * kappa * dt;
    if (phase == Phase::turning) turned += event == Event::left ? dpsi : -dpsi;
    psi = wrap_angle(psi + dpsi);
    x += v * std::cos(psi) * dt;
    y += v * std::sin(psi) * dt;
    s += v * dt;
    t += dt;
  }

  // Road height at a place (not at an arc length: a U-turn or a loop that comes back past a place
  // finds the road there at the height it had before).
  double height(double at_x, double at_y) const { return 5.0 * fbm2(at_x / 400.0, at_y / 400.0, noise_seed + 11, 3); }

  Eigen::Isometry3d camera_pose() const {
    const double ahead_x = std::cos(psi), ahead_y = std::sin(psi);
    const double grade = (height(x + ahead_x, y + ahead_y) - height(x - ahead_x, y - ahead_y)) / 2.0;
    const double vib_p = 0.05 * kDeg * value_noise2(t * 2.0, 1.5, noise_seed + 21);
    const double vib_r = 0.05 * kDeg * value_noise2(t * 2.0, 7.5, noise_seed + 23);
    const double pitch_up = std::atan(grade) + 0.25 * kDeg * a + vib_p;   // nose up when accelerating
    const double roll = 0.35 * kDeg * v * v * kappa + vib_r;             // body rolls out of the turn
    const Eigen::Matrix3d R_world_vehicle = (Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()) *
                                             Eigen::AngleAxisd(-pitch_up, Eigen::Vector3d::UnitY()) *
                                             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                                .toRotationMatrix();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R_world_vehicle * world_from_camera_axes();
    T.translation() = Eigen::Vector3d(x, y, height(x, y) + kCameraHeight);
    return T;
  }
};

}  // namespace

Eigen::Matrix3d world_from_camera_axes() {
  Eigen::Matrix3d A;
  A << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return A;
}

Eigen::Isometry3d Trajectory::pose_at(double frame) const {
  if (poses.empty()) throw std::logic_error("Trajectory::pose_at on an empty trajectory");
  if (poses.size() == 1) return poses.front();
  const double last = double(poses.size() - 2);
  const double i = std::clamp(std::floor(frame), 0.0, last);
  const auto k = std::size_t(i);
  return interpolate(poses[k], poses[k + 1], frame - i);
}

Eigen::Isometry3d Trajectory::world_pose_at(double frame) const {
  Eigen::Isometry3d A = Eigen::Isometry3d::Identity();
  A.linear() = world_from_camera_axes();
  return A * pose_at(frame);
}

const char* drive_style_name(DriveStyle style) {
  return style == DriveStyle::turns ? "turns" : "mixed";
}

DriveStyle parse_drive_style(const std::string& name) {
  for (DriveStyle s : {DriveStyle::mixed, DriveStyle::turns})
    if (name == drive_style_name(s)) return s;
  throw std::invalid_argument("--drive: expected mixed or turns, found '" + name + "'");
}

Trajectory procedural_trajectory(std::size_t frames, std::uint64_t seed, DriveStyle style) {
  if (frames == 0) throw std::invalid_argument("procedural trajectory: frames must be at least 1");
  Driver d(seed, style);
  std::vector<Eigen::Isometry3d> world;
  world.reserve(frames);
  const int substeps = 10;
  for (std::size_t i = 0; i < frames; ++i) {
    if (i > 0)
      for (int k = 0; k < substeps; ++k) d.step(kFramePeriod / substeps);
    world.push_back(d.camera_pose());
  }
  Trajectory traj;
  const Eigen::Isometry3d inv0 = world.front().inverse();
  for (const auto& T : world) traj.poses.push_back(inv0 * T);
  // Round-trip through the file format so the simulated poses are exactly the written ones.
  Trajectory exact = parse_poses_text(format_kitti_poses(traj), "procedural trajectory");
  exact.rebased = false;
  return exact;
}

Trajectory load_kitti_poses(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the poses file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_poses_text(ss.str(), path);
}

std::string format_kitti_poses(const Trajectory& trajectory) {
  std::string out;
  out.reserve(trajectory.size() * 160);
  char buf[32];
  for (const auto& p : trajectory.poses) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) {
        std::snprintf(buf, sizeof buf, "%e", p.matrix()(r, c));
        if (r != 0 || c != 0) out += ' ';
        out += buf;
      }
    out += '\n';
  }
  return out;
}

FrameMotion frame_motion(const Eigen::Isometry3d& previous, const Eigen::Isometry3d& current) {
  const Eigen::Isometry3d rel = previous.inverse() * current;
  const Eigen::Matrix3d R = rel.linear();
  return {std::hypot(rel.translation().x(), rel.translation().z()), std::atan2(R(0, 2), R(2, 2))};
}

}  // namespace fusion::sim
