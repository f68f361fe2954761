// Checkpoints: a restored run continues bit-identically (contact history included, at a
// moment with sliding contacts); damaged files are refused with InputError, never a
// crash; run control (progress, stop flag, schedule); the CLI's --resume.
#include "file_util.hpp"
#include "process_support.hpp"
#include <gtest/gtest.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "polydem/checkpoint.hpp"
#include "polydem/polygon.hpp"
#include "polydem/run_control.hpp"
#include "polydem/state_hash.hpp"
#include "polydem/voronoi.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace polydem;

namespace {

fs::path temp_dir(const std::string& name) { return polydem::test::fresh_dir("test_checkpoint_tmp", name); }

using polydem::test::slurp;  // file_util.hpp
using polydem::test::spit;

// A 10 x 10 Voronoi sample (shrink 0.9) falling under strong gravity into a box of three
// fixed grains; mu = 0.1 so that many contacts slide; no damping; dt = 0.02 t_s.
World falling_sample() {
  VoronoiOptions o;
  o.nx = o.ny = 10;
  o.width = o.height = 0.01;
  o.shrink = 0.9;
  o.seed = 11;
  const Sample s = generate_voronoi(o);
  Material m = test::elastic_material(1e8, 0.1);
  double area = 0.0;
  for (const auto& p : s.grains) area += polygon_area(p);
  const double m0 = m.density * area / static_cast<double>(s.grains.size());
  const double t_s = std::sqrt(m0 / m.contact.kn);
  const double dt = 0.02 * t_s;
  Grains g;
  for (auto p : s.grains) {
    for (Vec2& v : p) v += Vec2{0.001, 0.00005};
    g.add(p, m.density, 0, Motion::Free, {}, 0.0, dt);
  }
  g.add(test::box({0.006, -0.0005}, 0.014, 0.001), m.density, 0, Motion::Fixed, {}, 0.0, dt);
  g.add(test::box({-0.0005, 0.006}, 0.001, 0.012), m.density, 0, Motion::Fixed, {}, 0.0, dt);
  g.add(test::box({0.0125, 0.006}, 0.001, 0.012), m.density, 0, Motion::Fixed, {}, 0.0, dt);
  WorldSettings st;
  st.dt = dt;
  st.gravity = {0.0, -2e5};
  return World(std::move(g), {m}, st);
}

constexpr std::uint64_t kN = 1500, kM = 400;

template <class F>
std::string input_error_reason(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

// Shared fixture: one checkpointed run, computed once.
struct Reference {
  fs::path dir;
  std::string file;
  std::uint64_t hash_continued = 0;
  std::uint64_t hash_uninterrupted = 0;
  std::size_t sliding = 0, contacts = 0;
};

const Reference& reference() {
  static const Reference r = [] {
    Reference ref;
    ref.dir = temp_dir("reference");
    ref.file = (ref.dir / "checkpoint.bin").string();
    World w = falling_sample();
    w.run(kN - 1);
    w.record_contacts = true;  // recording does not change the state
    w.step();
    for (const ContactRecord& c : w.records) ref.sliding += c.result.sliding ? 1 : 0;
    ref.contacts = w.records.size();
    write_checkpoint(ref.file, make_checkpoint(w));
    w.run(kM);
    ref.hash_continued = state_hash(w);
    World u = falling_sample();
    u.run(kN + kM);
    ref.hash_uninterrupted = state_hash(u);
    return ref;
  }();
  return r;
}

}  // namespace

TEST(Checkpoint, RestoredRunContinuesBitIdentically) {
  const Reference& ref = reference();
  // The checkpoint is taken in the middle of the action: many contacts, many sliding.
  EXPECT_GT(ref.contacts, 100u);
  EXPECT_GT(ref.sliding, 5u) << ref.sliding << " of " << ref.contacts << " contacts at the Coulomb limit";
  EXPECT_EQ(ref.hash_continued, ref.hash_uninterrupted);
  std::cout << "checkpoint at step " << kN << ": " << ref.contacts << " contacts, " << ref.sliding << " sliding\n";

  World r = restore_world(read_checkpoint(ref.file), ref.file);
  EXPECT_EQ(r.step_count, kN);
  EXPECT_GT(r.pairs.active_count(), 100u);
  r.run(kM);
  EXPECT_EQ(hash_hex(state_hash(r)), hash_hex(ref.hash_uninterrupted));
}

TEST(Checkpoint, SerialisationIsCompleteAndDeterministic) {
  World w = falling_sample();
  w.run(200);
  const std::string a = encode_checkpoint(make_checkpoint(w));
  World r = restore_world(decode_checkpoint(a, "mem"), "mem");
  EXPECT_EQ(encode_checkpoint(make_checkpoint(r)), a);  // nothing lost, nothing reordered
  EXPECT_EQ(r.broadphase.rebuild_count(), w.broadphase.rebuild_count());
  EXPECT_EQ(r.broadphase.skin, w.broadphase.skin);
  EXPECT_EQ(r.energies.dissipated_friction, w.energies.dissipated_friction);
  EXPECT_EQ(r.energies.work_external, w.energies.work_external);
  w.run(300);
  r.run(300);
  EXPECT_EQ(r.broadphase.rebuild_count(), w.broadphase.rebuild_count());
  EXPECT_EQ(state_hash(r), state_hash(w));
  EXPECT_EQ(r.energies.balance(), w.energies.balance());
}

TEST(Checkpoint, WritingTwiceKeepsThePreviousAndItRestarts) {
  const fs::path dir = temp_dir("prev");
  const std::string file = (dir / "checkpoint.bin").string();
  World w = falling_sample();
  w.run(300);
  write_checkpoint(file, make_checkpoint(w));
  EXPECT_FALSE(fs::exists(file + ".prev"));
  World copy = restore_world(read_checkpoint(file), file);
  w.run(50);
  write_checkpoint(file, make_checkpoint(w));
  ASSERT_TRUE(fs::exists(file + ".prev"));
  EXPECT_EQ(restore_world(read_checkpoint(file), file).step_count, 350u);
  World p = restore_world(read_checkpoint(file + ".prev"), file + ".prev");
  EXPECT_EQ(p.step_count, 300u);
  p.run(100);
  copy.run(100);
  w.run(50);
  EXPECT_EQ(state_hash(p), state_hash(w));
  EXPECT_EQ(state_hash(copy), state_hash(w));
}

TEST(Checkpoint, OverlapHintsAreRestoredCheckedAndOptional) {
  // The overlap kernel's hints (PairList::hint) decide the next step's overlaps where they
  // certify (docs/geometry.md, "The last step's crossings"), so they are part of the state
  // (RestoredRunContinuesBitIdentically and SerialisationIsCompleteAndDeterministic restore
  // them too). Here: they round-trip exactly, a value that is not a hint is refused with
  // the key, and a checkpoint without the section (written before hints existed) still
  // restores, with no hints.
  World w = falling_sample();
  w.run(kN);  // settled on the box: many contacts
  std::size_t hinted = 0;
  for (std::uint16_t h : w.pairs.hint) hinted += h != 0;
  ASSERT_GT(hinted, 20u) << "the run must carry hints for the test to mean anything";
  Checkpoint c = make_checkpoint(w);
  ASSERT_EQ(c.sections.count("pair_hints"), 1u);
  EXPECT_EQ(restore_world(c, "mem").pairs.hint, w.pairs.hint);

  for (std::uint16_t bad : {std::uint16_t{0x0001}, std::uint16_t{0x9000}, std::uint16_t{0xffff}}) {
    Checkpoint d = c;
    std::vector<std::uint16_t> hints = w.pairs.hint;
    hints[hints.size() / 2] = bad;
    BinWriter h;
    h.put_vector(hints);
    d.sections["pair_hints"] = h.bytes;
    const std::string what = input_error_reason([&] { restore_world(d, "f.bin"); });
    EXPECT_NE(what.find("f.bin:0: pair_hints.hint: pair "), std::string::npos) << what;
    EXPECT_NE(what.find("neither 0 nor a hint"), std::string::npos) << what;
  }
  {
    Checkpoint d = c;
    BinWriter h;
    h.put_vector(std::vector<std::uint16_t>(w.pairs.size() + 1, 0));
    d.sections["pair_hints"] = h.bytes;
    EXPECT_NE(input_error_reason([&] { restore_world(d, "f.bin"); }).find("pair_hints.hint"), std::string::npos);
  }
  Checkpoint old = c;
  old.sections.erase("pair_hints");
  World r = restore_world(old, "old.bin");
  EXPECT_EQ(std::count(r.pairs.hint.begin(), r.pairs.hint.end(), std::uint16_t{0}),
            static_cast<std::ptrdiff_t>(r.pairs.size()));
  r.run(50);  // and it runs on, the hints formed again by its first step
  std::size_t again = 0;
  for (std::uint16_t h : r.pairs.hint) again += h != 0;
  EXPECT_GT(again, 20u);
}

TEST(Checkpoint, DamagedFilesAreRefusedWithTheReason) {
  World w = falling_sample();
  w.run(100);
  const std::string good = encode_checkpoint(make_checkpoint(w));
  const fs::path dir = temp_dir("damaged");
  const std::string f = (dir / "c.bin").string();

  EXPECT_NE(input_error_reason([&] { read_checkpoint((dir / "missing.bin").string()); }).find("cannot open"),
            std::string::npos);

  // One flipped byte anywhere.
  const std::size_t n = good.size();
  const std::pair<std::size_t, const char*> flips[] = {
      {0, "not a polydem checkpoint"}, {7, "not a polydem checkpoint"}, {8, "written by format"},
      {12, "byte order"},              {17, "corrupted or truncated"},  {40, "corrupted or truncated"},
      {n / 2, "corrupted or truncated"}, {n - 9, "corrupted or truncated"}, {n - 1, "corrupted or truncated"}};
  for (const auto& [pos, expected] : flips) {
    std::string bad = good;
    bad[pos] = static_cast<char>(bad[pos] ^ 0x5a);
    spit(f, bad);
    const std::string what = input_error_reason([&] { read_checkpoint(f); });
    EXPECT_NE(what.find(expected), std::string::npos) << "byte " << pos << ": " << what;
    EXPECT_EQ(what.rfind(f, 0), 0u) << what;  // names the file
  }

  // Truncated at every length of a sample (all lengths near the header, then a spread).
  for (std::size_t len = 0; len < n; len += (len < 64 ? 1 : n / 97 + 1)) {
    spit(f, good.substr(0, len));
    const std::string what = input_error_reason([&] { read_checkpoint(f); });
    EXPECT_NE(what.find("truncated"), std::string::npos) << "length " << len << ": " << what;
  }

  // Wrong version, wrong magic.
  std::string v2 = good;
  v2[8] = 2;
  EXPECT_NE(input_error_reason([&] { decode_checkpoint(v2, "x"); }).find("written by format 2, this program reads 1"),
            std::string::npos);
  EXPECT_NE(input_error_reason([&] { decode_checkpoint("#!/bin/sh\necho hello, world\n", "x"); })
                .find("not a polydem checkpoint"),
            std::string::npos);

  // Trailing bytes behind the last section, under a valid checksum.
  std::string body = good.substr(0, n - 8) + "xyz";
  Fnv1a h;
  h.add(body.data(), body.size());
  body.append(reinterpret_cast<const char*>(&h.h), 8);
  EXPECT_NE(input_error_reason([&] { decode_checkpoint(body, "x"); }).find("trailing bytes"), std::string::npos);

  // A truncated section inside a valid container, and trailing bytes inside a section.
  Checkpoint c = make_checkpoint(w);
  c.sections["world"].resize(c.sections["world"].size() - 3);
  EXPECT_NE(input_error_reason([&] { restore_world(c, "x"); }).find("truncated"), std::string::npos);
  c = make_checkpoint(w);
  c.sections["world"] += "junk";
  EXPECT_NE(input_error_reason([&] { restore_world(c, "x"); }).find("trailing bytes"), std::string::npos);
  c = make_checkpoint(w);
  c.sections.erase("world");
  EXPECT_NE(input_error_reason([&] { restore_world(c, "x"); }).find("missing section"), std::string::npos);

  // A radius below the largest centre-vertex distance (the Verlet check would miss turns).
  const double radius3 = w.grains.radius[3];
  w.grains.radius[3] *= 0.5;
  EXPECT_NE(input_error_reason([&] {
              deserialize_world(serialize_world(w), "x");
            }).find("grain 3: smaller than its largest centre-vertex distance"),
            std::string::npos);
  w.grains.radius[3] = radius3;

  // Values out of the scene file's ranges under a valid checksum (a hand-edited
  // checkpoint): each is refused naming its key and the value, before any step runs.
  {
    const std::string sec = serialize_world(w);
    const std::size_t law_len = w.settings().contact_law.size();
    const std::size_t materials = 8 * 4 + 8 + law_len + 8 + 8;  // dt, gravity, fraction; law; threads; skin
    const std::size_t density = materials + 8 + 8 + w.materials()[0].name.size();
    using Get = double (*)(const World&);
    const struct {
      std::size_t at;
      double value;
      const char* key;
      const char* got;
      Get get;  // the field, to show the offset is its
    } cases[] = {
        {24, 0.0, "max_overlap_fraction", "", [](const World& x) { return x.settings().max_overlap_fraction; }},
        {24, 1.5, "max_overlap_fraction", "", [](const World& x) { return x.settings().max_overlap_fraction; }},
        {density, 0.0, "material.density", "(got 0)", [](const World& x) { return x.materials()[0].density; }},
        {density + 8, -1.0, "material.kn", "(got -1)", [](const World& x) { return x.materials()[0].contact.kn; }},
        {density + 16, -2.0, "material.kt", "(got -2)", [](const World& x) { return x.materials()[0].contact.kt; }},
        {density + 24, -0.25, "material.mu", "(got -0.25)", [](const World& x) { return x.materials()[0].contact.mu; }},
        {density + 32, -3.0, "material.gamma_n", "(got -3)",
         [](const World& x) { return x.materials()[0].contact.gamma_n; }},
        {density + 40, -4.0, "material.gamma_t", "(got -4)",
         [](const World& x) { return x.materials()[0].contact.gamma_t; }}};
    for (const auto& c : cases) {
      std::string bad = sec;
      std::memcpy(bad.data() + c.at, &c.value, 8);
      const std::string what = input_error_reason([&] { deserialize_world(bad, "edited.bin"); });
      EXPECT_NE(what.find(c.key), std::string::npos) << c.key << ": " << what;
      EXPECT_NE(what.find(c.got), std::string::npos) << c.key << ": " << what;
      EXPECT_EQ(what.rfind("edited.bin", 0), 0u) << what;
      // An in-range value at the same offset restores, into the field named (a value
      // other than the field's own: 0.25 -> 0.1875, 0 -> 0.0625).
      const double ok = 0.5 * c.get(w) + 0.0625;
      ASSERT_NE(ok, c.get(w)) << c.key;
      std::string edited = sec;
      std::memcpy(edited.data() + c.at, &ok, 8);
      EXPECT_EQ(c.get(deserialize_world(edited, "x")), ok) << c.key;
    }
  }

  // Inconsistent array sizes.
  w.grains.area.pop_back();
  EXPECT_NE(input_error_reason([&] { deserialize_world(serialize_world(w), "x"); }).find("inconsistent array sizes"),
            std::string::npos);
}

TEST(Checkpoint, RandomMutationsNeverCrash) {
  // A small in-test fuzzer: the checksum is recomputed, so every mutation reaches the
  // section parser. Each must either restore or throw InputError.
  World w = falling_sample();
  w.run(50);
  const Checkpoint c0 = make_checkpoint(w);
  test::SplitMix rng(5);
  int refused = 0;
  for (int it = 0; it < 300; ++it) {
    Checkpoint c = c0;
    std::string& s = c.sections["world"];
    const int flips = 1 + static_cast<int>(rng.next() % 4);
    for (int k = 0; k < flips; ++k) s[rng.next() % s.size()] = static_cast<char>(rng.next());
    if (it % 7 == 0) s.resize(rng.next() % s.size());
    try {
      const std::string bytes = encode_checkpoint(c);
      (void)restore_world(decode_checkpoint(bytes, "fuzz"), "fuzz");
    } catch (const InputError&) {
      ++refused;
    }
  }
  EXPECT_GT(refused, 150);  // most mutations hit a checked field or the state hash
}

TEST(RunControl, ProgressLineModeQuietAndBar) {
  std::ostringstream out;
  {
    Progress p("run", 100.0, false, out, {.terminal = 0, .interval_seconds = 0.0, .check_every = 1});
    EXPECT_FALSE(p.terminal());
    for (int k = 1; k <= 100; ++k) p.update(k);
    p.finish();
    p.finish();
  }
  const std::string s = out.str();
  EXPECT_NE(s.find("run: 1.0% (1 / 100), "), std::string::npos) << s;
  EXPECT_NE(s.find("/s, elapsed 0:00:00, ETA "), std::string::npos) << s;
  EXPECT_NE(s.find("run: done 100 in 0:00:00 ("), std::string::npos) << s;
  EXPECT_EQ(s.find('\r'), std::string::npos);

  std::ostringstream q;
  {
    Progress p("run", 100.0, true, q, {.terminal = 0, .interval_seconds = 0.0, .check_every = 1});
    for (int k = 1; k <= 100; ++k) p.update(k);
    p.finish();
  }
  EXPECT_EQ(q.str(), "");

  std::ostringstream slow;  // default 10 s cadence: nothing before finish()
  {
    Progress p("run", 1000.0, false, slow);
    for (int k = 1; k <= 1000; ++k) p.update(k);
    EXPECT_EQ(slow.str(), "");
  }

  std::ostringstream bar;
  {
    Progress p("settle", 10.0, false, bar, {.terminal = 1, .redraw_seconds = 0.0, .check_every = 1});
    p.update(5);
    p.finish();
  }
  EXPECT_NE(bar.str().find("\rsettle [===============>"), std::string::npos) << bar.str();
  EXPECT_NE(bar.str().find(" 50.0%"), std::string::npos) << bar.str();
  EXPECT_EQ(format_duration(3725.0), "1:02:05");
}

TEST(RunControl, StopFlagAndSchedule) {
  request_stop(0);
  EXPECT_FALSE(stop_requested());
  install_stop_handlers();
  std::raise(SIGTERM);  // handled: the process survives and records it
  EXPECT_TRUE(stop_requested());
  EXPECT_EQ(stop_signal(), SIGTERM);
  request_stop(0);
  std::signal(SIGTERM, SIG_DFL);
  std::signal(SIGINT, SIG_DFL);

  CheckpointSchedule by_steps(10);
  EXPECT_TRUE(by_steps.enabled());
  EXPECT_FALSE(by_steps.due(9));
  EXPECT_TRUE(by_steps.due(10));
  EXPECT_FALSE(by_steps.due(11));
  EXPECT_TRUE(by_steps.due(20));
  CheckpointSchedule never;
  EXPECT_FALSE(never.enabled());
  EXPECT_FALSE(never.due(10));
  CheckpointSchedule by_time(0, 1e-9);
  EXPECT_TRUE(by_time.due(1));
}

namespace {

using polydem::test::sh;  // process_support.hpp

// The voronoi_settle example with strong gravity, so that contacts form early.
std::string cli_scene(const fs::path& dir) {
  std::string text = slurp(fs::path(POLYDEM_SOURCE_DIR) / "examples" / "voronoi_settle.toml");
  auto replace = [&](const std::string& from, const std::string& to) {
    const auto p = text.find(from);
    ASSERT_NE(p, std::string::npos) << from;
    text.replace(p, from.size(), to);
  };
  replace("duration = 0.005", "steps = 24000");
  replace("gravity = [0.0, -9.81]", "gravity = [0.0, -2e4]");
  replace("every = 2000", "every = 3000");
  const fs::path p = dir / "settle.toml";
  spit(p, text);
  return p.string();
}

std::string hash_line(const fs::path& log) {
  const std::string s = slurp(log);
  const auto p = s.rfind("state hash: ");
  return p == std::string::npos ? "(no hash in " + log.string() + ")" : s.substr(p);
}

}  // namespace

TEST(Cli, ResumeAfterKillOrSignalGivesTheUninterruptedHash) {
  const fs::path dir = temp_dir("cli");
  const std::string scene = cli_scene(dir);
  const std::string exe = std::string(POLYDEM_BINARY_DIR) + "/polydem run " + scene + " -q ";
  // A: uninterrupted.
  ASSERT_EQ(sh(exe + "-o " + (dir / "a").string() + " > " + (dir / "a.log").string()), 0);
  const std::string a = hash_line(dir / "a.log");
  ASSERT_EQ(a.rfind("state hash: ", 0), 0u) << a;

  // B: checkpoints every 5000 steps, "killed -9" after step 12345, resumed from 10000.
  const std::string b = (dir / "b").string();
  EXPECT_EQ(sh(exe + "-o " + b + " --checkpoint-every 5000 --stop-after-steps 12345 > /dev/null 2>&1"), 137);
  EXPECT_NE(slurp(dir / "b" / "run.json").find("\"status\": \"running\""), std::string::npos);
  EXPECT_EQ(restore_world(read_checkpoint(b + "/checkpoint.bin"), "b").step_count, 10000u);
  EXPECT_EQ(restore_world(read_checkpoint(b + "/checkpoint.bin.prev"), "b").step_count, 5000u);
  ASSERT_EQ(sh(exe + "-o " + b + " --checkpoint-every 5000 --resume > " + (dir / "b.log").string()), 0);
  EXPECT_EQ(hash_line(dir / "b.log"), a);
  EXPECT_NE(slurp(dir / "b" / "run.json").find("\"status\": \"completed\""), std::string::npos);
  // The final checkpoint of a completed run: resuming it changes nothing, neither the
  // state nor a file of the run (its series were once moved aside and replaced by
  // headers, and run.json rewritten).
  const std::map<std::string, std::string> before = polydem::test::file_tree(b);
  ASSERT_EQ(sh(exe + "-o " + b + " --resume > " + (dir / "b2.log").string()), 0);
  EXPECT_EQ(hash_line(dir / "b2.log"), a);
  std::map<std::string, std::string> after = polydem::test::file_tree(b);
  EXPECT_EQ(after.size(), before.size());
  for (const auto& [name, text] : before)
    EXPECT_EQ(after[name], text) << name << " changed by resuming a completed run";
  // A final checkpoint whose run.json does not say "completed" (a signal in the last
  // step, a kill before run.json was written): resuming it completes the books.
  {
    std::string j = slurp(dir / "b" / "run.json");
    const auto at = j.find("\"status\": \"completed\"");
    ASSERT_NE(at, std::string::npos);
    spit(dir / "b" / "run.json", j.replace(at, 21, "\"status\": \"interrupted\""));
    ASSERT_EQ(sh(exe + "-o " + b + " --resume > " + (dir / "b3.log").string()), 0);
    EXPECT_EQ(hash_line(dir / "b3.log"), a);
    EXPECT_NE(slurp(dir / "b" / "run.json").find("\"status\": \"completed\""), std::string::npos);
  }

  // C: SIGTERM mid-run -> final checkpoint, exit 143; --resume completes it. The signal
  // is sent once run.json exists (the handlers are installed before it is written): a
  // fixed delay alone raced with a slow start (sanitizer build on a loaded machine), and a
  // SIGTERM before the handlers also gives 143, by the default action, without checkpoint.
  const std::string c = (dir / "c").string();
  const int rc = sh("sh -c '" + exe + "-o " + c + " > /dev/null 2>&1 & p=$!; i=0; while [ ! -e " + c +
                    "/run.json ] && [ $i -lt 1200 ]; do sleep 0.05; i=$((i+1)); done; sleep 0.3; kill -TERM $p; wait $p'");
  if (rc == 143) {
    EXPECT_NE(slurp(dir / "c" / "run.json").find("\"status\": \"interrupted\""), std::string::npos);
    ASSERT_EQ(sh(exe + "-o " + c + " --resume > " + (dir / "c.log").string()), 0);
    EXPECT_EQ(hash_line(dir / "c.log"), a);
  } else {
    EXPECT_EQ(rc, 0) << "the run finished before the signal; nothing to check";
  }

  // Resume refuses another scene, and a directory without a checkpoint.
  const fs::path other = dir / "other.toml";
  spit(other, slurp(scene) + "\n# changed\n");
  EXPECT_EQ(sh(std::string(POLYDEM_BINARY_DIR) + "/polydem run " + other.string() + " -q -o " + b +
               " --resume > /dev/null 2>&1"),
            2);
  EXPECT_EQ(sh(exe + "-o " + (dir / "none").string() + " --resume > /dev/null 2>&1"), 2);
}

// Counts and seeds read into unsigned integers: CLI11 2.1 read "-1" (and any number past
// 2^64) as 2^64 - 1 without a word. Refused with exit 2, naming the option and the
// value, before anything is written.
TEST(Cli, CountsAndSeedsMustBeWholeNumbersAtLeastZero) {
  const fs::path dir = temp_dir("uint");
  const std::string exe = std::string(POLYDEM_BINARY_DIR) + "/polydem ";
  const std::string scene = std::string(POLYDEM_SOURCE_DIR) + "/examples/collision.toml";
  int k = 0;
  for (const std::string bad : {"-1", "=-7", " 99999999999999999999", " 1.5", " +3", " ''"}) {
    const fs::path out = dir / ("out" + std::to_string(k)), log = dir / ("log" + std::to_string(k++));
    const std::string value = bad[0] == '=' ? bad : " " + bad;
    EXPECT_EQ(sh(exe + "run " + scene + " -q -o " + out.string() + " --checkpoint-every" + value + " > " +
                 log.string() + " 2>&1"),
              2)
        << bad;
    EXPECT_NE(slurp(log).find("--checkpoint-every"), std::string::npos) << slurp(log);
    EXPECT_FALSE(fs::exists(out)) << bad;
  }
  const fs::path sample = dir / "sample.toml", log = dir / "seed.log";
  EXPECT_EQ(sh(exe + "generate --seed -1 -o " + sample.string() + " > " + log.string() + " 2>&1"), 2);
  EXPECT_NE(slurp(log).find("--seed: '-1'"), std::string::npos) << slurp(log);
  EXPECT_FALSE(fs::exists(sample));
  // The largest value is a value.
  EXPECT_EQ(sh(exe + "generate --nx 2 --ny 2 --seed 18446744073709551615 -o " + sample.string() + " > " + log.string() +
               " 2>&1"),
            0)
      << slurp(log);
  EXPECT_NE(slurp(sample).find("18446744073709551615"), std::string::npos);
}
