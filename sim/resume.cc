#include "sim/resume.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <cstdio>
#include <exception>
#include <sstream>
#include <thread>
#include <unistd.h>

#include "sim/error.h"
#include "sim/rng.h"
#include "sim/version.h"

namespace preflight {
namespace fs = std::filesystem;

namespace {

constexpr const char* kCommandFile = "command.json";
constexpr const char* kJournal = ".journal";
constexpr const char* kJournalMagic = "PFJ1";

std::string CommandJson(const CommandIdentity& id) {
  nlohmann::ordered_json j;
  j["format"] = "preflight-command/1";
  j["command"] = id.command;
  j["identity"] = id.Hash();
  j["preflight_version"] = VersionString();
  j["inputs"] = nlohmann::ordered_json::parse(id.inputs);
  return j.dump(2) + "\n";
}

// The identity recorded in a folder's command.json, or "" when there is none / it is unreadable.
std::string IdentityIn(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_regular_file(dir / kCommandFile, ec)) return "";
  try {
    const auto j = nlohmann::json::parse(ReadFile(dir / kCommandFile));
    return j.at("identity").get<std::string>();
  } catch (const std::exception&) {
    return "";
  }
}

bool IsEmptyDir(const fs::path& dir) {
  std::error_code ec;
  return fs::is_directory(dir, ec) && fs::directory_iterator(dir, ec) == fs::directory_iterator();
}

struct JournalEntry {
  std::vector<std::tuple<std::string, std::string, uint64_t>> files;  // path, hash, size
  std::string payload;
};

// One record of the append-only journal: "PFJ1 <length>\n<body>\n<hash of body>\n", the body
// holding the key, the case's files (hash, size, path) and the payload. A record cut short by a
// kill fails its hash and ends the log there.
std::string EncodeJournal(const std::string& key, const JournalEntry& e) {
  std::ostringstream s;
  s << key << "\n" << e.files.size() << "\n";
  for (const auto& [path, hash, size] : e.files) s << hash << " " << size << " " << path << "\n";
  s << e.payload.size() << "\n" << e.payload;
  const std::string body = s.str();
  return std::string(kJournalMagic) + " " + std::to_string(body.size()) + "\n" + body + "\n" +
         Hex64(HashBytes(body)) + "\n";
}

bool DecodeBody(const std::string& body, std::string* key, JournalEntry* e) {
  std::istringstream s(body);
  size_t n = 0;
  if (!std::getline(s, *key) || key->empty() || !(s >> n)) return false;
  s.get();
  for (size_t i = 0; i < n; ++i) {
    std::string hash, path;
    uint64_t size = 0;
    if (!(s >> hash >> size)) return false;
    s.get();
    if (!std::getline(s, path)) return false;
    e->files.emplace_back(path, hash, size);
  }
  size_t len = 0;
  if (!(s >> len)) return false;
  s.get();
  e->payload.resize(len);
  s.read(e->payload.data(), static_cast<std::streamsize>(len));
  return static_cast<size_t>(s.gcount()) == len && s.peek() == std::char_traits<char>::eof();
}

// Every intact record of a log, in order (stops at the first damaged one).
std::vector<std::pair<std::string, JournalEntry>> DecodeJournal(const std::string& text) {
  std::vector<std::pair<std::string, JournalEntry>> out;
  size_t at = 0;
  const std::string magic = std::string(kJournalMagic) + " ";
  while (at < text.size()) {
    if (text.compare(at, magic.size(), magic) != 0) break;
    const size_t nl = text.find('\n', at);
    if (nl == std::string::npos) break;
    const std::string len_text = text.substr(at + magic.size(), nl - at - magic.size());
    if (len_text.empty() || len_text.size() > 15 || len_text.find_first_not_of("0123456789") != std::string::npos) break;
    const size_t len = std::stoull(len_text);
    if (len > text.size() || nl + 1 + len + 18 > text.size()) break;
    const std::string body = text.substr(nl + 1, len);
    const size_t h = nl + 1 + len;
    if (text[h] != '\n' || text[h + 17] != '\n' || text.compare(h + 1, 16, Hex64(HashBytes(body))) != 0) break;
    std::pair<std::string, JournalEntry> rec;
    if (!DecodeBody(body, &rec.first, &rec.second)) break;
    out.push_back(std::move(rec));
    at = h + 18;
  }
  return out;
}

// A relative path that stays inside its folder (a damaged journal cannot name ../x).
bool Inside(const std::string& rel) {
  const fs::path p = fs::path(rel).lexically_normal();
  return !rel.empty() && p.is_relative() && *p.begin() != ".." && p.string() != ".";
}

}  // namespace

std::string CommandIdentity::Hash() const {
  return Hex64(HashBytes(command + "\n" + VersionString() + "\n" + inputs));
}

std::string HashFile(const fs::path& path) { return Hex64(HashBytes(ReadFile(path))); }

ResumableDir::ResumableDir(const fs::path& out, CommandIdentity identity, bool overwrite)
    : out_(StagedDir::NormalizedOut(out)), identity_(std::move(identity)) {
  const std::string id = identity_.Hash();
  std::error_code ec;
  if (fs::exists(out_, ec)) {
    if (!fs::is_directory(out_, ec))
      throw InputError("output path '" + out_.string() + "' exists and is not a folder (valid: a new or empty folder)");
    const std::string theirs = IdentityIn(out_);
    if (!overwrite && !IsEmptyDir(out_) && theirs != id)
      throw InputError("output folder '" + out_.string() + "' " +
                       (theirs.empty() ? std::string("is not empty and was not written by preflight ") + identity_.command
                                       : "was written by a different command (identity " + theirs + ", this " +
                                             identity_.command + " is " + id + ")") +
                       "; use another --out, or --overwrite to replace it whole");
  }
  // Stale staging of this output: adopt the one of a dead process with this identity (the most
  // finished cases), remove the others of dead processes; a live one is another run in progress.
  fs::path adopt;
  size_t adopt_cases = 0;
  for (const auto& [path, pid] : StagedDir::StagingFolders(out_)) {
    // A process killed a moment ago may still be tearing down: give it a few seconds.
    for (int i = 0; i < 30 && StagedDir::ProcessAlive(pid) && pid != static_cast<long>(::getpid()); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (StagedDir::ProcessAlive(pid))
      throw InputError("output folder '" + out_.string() + "' is being written by another preflight (pid " +
                       std::to_string(pid) + ", staging '" + path.string() + "'); wait for it or use another --out");
    if (IdentityIn(path) != id) continue;
    size_t n = 0;  // bytes of journal: the most finished cases
    for (fs::directory_iterator it(path / kJournal, ec), end; !ec && it != end; it.increment(ec))
      n += static_cast<size_t>(fs::file_size(it->path(), ec));
    ec.clear();
    if (adopt.empty() || n > adopt_cases) adopt = path, adopt_cases = n;
  }
  if (!adopt.empty()) {
    const fs::path mine = StagedDir::StagingPath(out_);
    fs::rename(adopt, mine, ec);
    if (ec) throw InputError("cannot resume into '" + out_.string() + "': " + ec.message());
    dir_ = std::make_unique<StagedDir>(out_, mine);
    // Verify every finished case by its files' hashes; keep exactly the verified files.
    std::map<std::string, bool> keep;  // relative path -> kept
    keep[kCommandFile] = true;
    std::vector<fs::path> logs;
    for (fs::directory_iterator it(mine / kJournal, ec), end; !ec && it != end; it.increment(ec))
      if (it->path().filename().string().rfind("log-", 0) == 0) logs.push_back(it->path());
    std::sort(logs.begin(), logs.end());
    for (const fs::path& log : logs) {
      keep[fs::relative(log, mine).lexically_normal().string()] = true;
      std::string text;
      try {
        text = ReadFile(log);
      } catch (const InputError&) {
        continue;
      }
      for (auto& [key, e] : DecodeJournal(text)) {
        bool ok = true;
        uint64_t bytes = 0;
        for (const auto& [rel, hash, size] : e.files) {
          std::error_code ec2;
          ok = ok && Inside(rel) && fs::is_regular_file(mine / rel, ec2) && fs::file_size(mine / rel, ec2) == size &&
               HashFile(mine / rel) == hash;
          bytes += size;
        }
        if (!ok) continue;
        if (!finished_.count(key)) finished_bytes_ += bytes;
        finished_[key] = std::move(e.payload);
        for (const auto& f : e.files) keep[fs::path(std::get<0>(f)).lexically_normal().string()] = true;
      }
    }
    ec.clear();
    // Everything else (a case cut short, temporary files) goes.
    std::vector<fs::path> drop;
    for (fs::recursive_directory_iterator it(mine, ec), end; !ec && it != end; it.increment(ec)) {
      if (it->is_directory()) continue;
      const std::string rel = fs::relative(it->path(), mine).lexically_normal().string();
      if (!keep.count(rel)) drop.push_back(it->path());
    }
    for (const auto& p : drop) fs::remove(p, ec);
  } else {
    dir_ = std::make_unique<StagedDir>(out_);
  }
  dir_->Write(kCommandFile, CommandJson(identity_));
}

ResumableDir::~ResumableDir() {
  // Unwinding from an exception (exit 3 follows): the finished cases stay for the same command to
  // resume. Left without one (an object dropped without Commit), the staging goes as before.
  if (!committed_ && dir_ && std::uncaught_exceptions() > 0 && (journal_ || !finished_.empty())) dir_->Keep();
}

uint64_t ResumableDir::FinishCase(const std::string& key, const std::vector<std::pair<std::string, std::string>>& files,
                                  const std::string& payload) {
  JournalEntry e;
  uint64_t bytes = 0;
  for (const auto& [rel, hash] : files) {
    const fs::path p = dir_->staging() / rel;
    std::error_code ec;
    const uint64_t size = fs::file_size(p, ec);
    if (ec) throw InputError("cannot read back '" + p.string() + "': " + ec.message());
    e.files.emplace_back(rel, hash.empty() ? HashFile(p) : hash, size);
    bytes += size;
  }
  e.payload = payload;
  // Appended after the case's files are written: a record exists only for a case whose files
  // do (one write; a kill can cut only the last record short, and its hash then fails).
  const std::string record = EncodeJournal(key, e);
  std::lock_guard<std::mutex> lock(mutex_);
  if (!journal_) {
    std::error_code ec;
    fs::create_directories(dir_->staging() / kJournal, ec);
    journal_path_ = dir_->staging() / kJournal / ("log-" + fs::path(StagedDir::StagingPath(out_)).filename().string());
    journal_ = std::make_unique<std::ofstream>(journal_path_, std::ios::binary | std::ios::app);
  }
  journal_->write(record.data(), static_cast<std::streamsize>(record.size()));
  journal_->flush();
  if (!*journal_) throw RuntimeFailure("cannot write the resume journal '" + journal_path_.string() + "'");
  return bytes;
}

void ResumableDir::Commit() {
  journal_.reset();
  std::error_code ec;
  fs::remove_all(dir_->staging() / kJournal, ec);
  dir_->CommitReplacing();
  committed_ = true;
}

namespace {
double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

std::string HumanBytes(double b) {
  const char* units[] = {"B", "kB", "MB", "GB", "TB", "PB"};
  int u = 0;
  while (b >= 1000 && u < 5) b /= 1000, ++u;
  char buf[32];
  std::snprintf(buf, sizeof(buf), u == 0 ? "%.0f %s" : "%.1f %s", b, units[u]);
  return buf;
}

std::string HumanSeconds(double s) {
  char buf[48];
  if (!(s < 1e12)) return "a very long time";
  if (s < 60) std::snprintf(buf, sizeof(buf), "%.1f s", s);
  else if (s < 3600) std::snprintf(buf, sizeof(buf), "%d min %02d s", static_cast<int>(s / 60), static_cast<int>(s) % 60);
  else if (s < 86400 * 3) std::snprintf(buf, sizeof(buf), "%d h %02d min", static_cast<int>(s / 3600), static_cast<int>(s / 60) % 60);
  else std::snprintf(buf, sizeof(buf), "%.0f days", s / 86400);
  return buf;
}

ProgressMeter::ProgressMeter(std::string what, int64_t total, int64_t done, fs::path out, bool force)
    : what_(std::move(what)), total_(total), done_(done), resumed_(done), out_(std::move(out)), force_(force),
      start_s_(NowS()), last_s_(start_s_) {
  print_ = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  free_bytes_ = [this]() -> uint64_t {
    const double b = FreeBytes(out_);
    return b >= 1.8e19 ? UINT64_MAX : static_cast<uint64_t>(b);
  };
  if (resumed_ > 0)
    print_(what_ + ": resuming: " + std::to_string(resumed_) + " of " + std::to_string(total_) +
           " cases already finished (verified by hash)");
}

void ProgressMeter::DiskCheck(const std::string& what, double bytes_per_case, int64_t cases_left,
                              const fs::path& out, double free_bytes, bool force,
                              const std::function<void(const std::string&)>& print, const std::string& note) {
  const double need = bytes_per_case * static_cast<double>(cases_left);
  if (!(need > free_bytes)) return;
  const std::string msg = "the " + std::to_string(cases_left) + " cases left need about " + HumanBytes(need) + " (" +
                          HumanBytes(bytes_per_case) + " per case) and the disk of '" + out.string() + "' has " +
                          HumanBytes(free_bytes) + " free";
  if (!force) throw RuntimeFailure(what + ": " + msg + "; free some space, lower --count, or pass --force" + note);
  print(what + ": " + msg + "; running anyway (--force)");
}

double ProgressMeter::FreeBytes(const fs::path& out) {
  std::error_code ec;
  const auto info = fs::space(out.has_parent_path() ? out.parent_path() : fs::path("."), ec);
  return ec ? 1e300 : static_cast<double>(info.available);
}

void ProgressMeter::Done(uint64_t bytes) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++done_, ++run_;
  bytes_ += bytes;
  const double now = NowS(), elapsed = now - start_s_;
  const int64_t left = total_ - done_;
  const double per_case_s = elapsed / run_, per_case_b = static_cast<double>(bytes_) / run_;
  const double need = per_case_b * static_cast<double>(left);
  // The disk check comes from the first case, before the rest is started.
  if (run_ == 1 && left > 0)
    DiskCheck(what_, per_case_b, left, out_, static_cast<double>(free_bytes_()), force_, print_,
              " (the finished case is kept: the same command resumes it)");
  if (left <= 0) return;
  if (!estimated_) {
    // The time estimate once the rate means something (the first cases pay the start-up).
    if (elapsed < 2.0) return;
    estimated_ = true;
    last_s_ = now;
    if (per_case_s * static_cast<double>(left) >= 10)
      print_(what_ + ": estimate from the first " + std::to_string(run_) + " case(s): " +
             HumanSeconds(per_case_s * static_cast<double>(left)) + " and " + HumanBytes(need) + " for the " +
             std::to_string(left) + " cases left (" + HumanBytes(per_case_b) + " per case; " +
             HumanBytes(static_cast<double>(free_bytes_())) + " free)");
    return;
  }
  if (now - last_s_ < 5.0) return;
  last_s_ = now;
  char rate[32];
  std::snprintf(rate, sizeof(rate), "%.3g", run_ / std::max(elapsed, 1e-9));
  print_(what_ + ": " + std::to_string(done_) + "/" + std::to_string(total_) + " cases, " + rate + " cases/s, ETA " +
         HumanSeconds(per_case_s * static_cast<double>(left)));
}

}  // namespace preflight
