// The evaluation's cluster path (tools/eval/run.sh --slurm) on a throwaway one-node Slurm on localhost
// (tools/eval/slurm/localhost.sh, its own munged, slurmctld and slurmd in a temp folder). The tiny
// manifest (the sphere at tiny settings and a missing object) goes through Slurm and through the local
// run; checked: (a) every rule job went through Slurm (one job log per rule job, each job id COMPLETED
// in the controller under the rule's name, allocated in the controller's log, the controller's submit
// count), the rules' threads and memory as the jobs' CPUs and memory; (b) the same table rows (timing
// columns aside) and stage statuses as the local run; (c) resume: a second run submits nothing. Bad
// input: a partition the cluster does not have, a bad --jobs, an unknown job id for the status command.
//
// Label "slurm": not in the default `ctest --preset release` (it starts daemons, as root); run it with
// `ctest --preset slurm`. Registered only when sbatch, slurmctld and munged were found at configure time.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <future>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "datasets/core/files.h"
#include "datasets/core/json_io.h"
#include "tools_fixtures.h"

namespace pong::tools {
namespace {

using pong::testing::CommandResult;
using pong::testing::run_shell;
using pong::testing::temp_dir;

const std::string kRoot = PONG_SOURCE_DIR;

// One CSV record per line (aggregate.py's table.csv: fields with commas are double-quoted, no newlines).
std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
      out.back() += '"';
      ++i;
    } else if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

// table.csv without its timing columns (*_seconds: wall-clock, differs run to run), as header -> value rows.
std::vector<std::map<std::string, std::string>> table_without_times(const fs::path& csv) {
  std::stringstream ss(read_file(csv));
  std::string line;
  std::getline(ss, line);
  const auto header = csv_fields(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(ss, line)) {
    const auto f = csv_fields(line);
    EXPECT_EQ(f.size(), header.size()) << csv << ": " << line;
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < std::min(f.size(), header.size()); ++i) {
      if (header[i].size() >= 7 && header[i].compare(header[i].size() - 7, 7, "seconds") == 0) continue;
      row[header[i]] = f[i];
    }
    rows.push_back(row);
  }
  return rows;
}

// objects/<object>/status/<stage>.json -> "status: reason" for every stage of every object.
std::map<std::string, std::string> statuses(const fs::path& out) {
  std::map<std::string, std::string> s;
  for (const auto& obj : fs::directory_iterator(out / "objects")) {
    for (const auto& f : fs::directory_iterator(obj.path() / "status")) {
      if (f.path().extension() != ".json") continue;
      const auto j = JsonReader::from_file(f.path());
      s[obj.path().filename().string() + "/" + f.path().stem().string()] =
          j.at("status").string() + ": " + j.string_or("reason", "");
    }
  }
  return s;
}

// The Slurm job logs (slurm/<rule>/<label>-<jobid>.log, tools/eval/slurm/submit.py): job id -> rule.
std::map<std::string, std::string> slurm_jobs(const fs::path& out) {
  std::map<std::string, std::string> jobs;
  if (!fs::exists(out / "slurm")) return jobs;
  const std::regex id(R"(-([0-9]+)\.log$)");
  for (const auto& rule : fs::directory_iterator(out / "slurm")) {
    for (const auto& f : fs::directory_iterator(rule.path())) {
      std::smatch m;
      const std::string name = f.path().filename().string();
      if (std::regex_search(name, m, id)) jobs[m[1]] = rule.path().filename().string();
    }
  }
  return jobs;
}

class SlurmLocalhost : public ::testing::Test {
 protected:
  void SetUp() override {
    if (::geteuid() != 0) GTEST_SKIP() << "the localhost cluster runs slurmctld/slurmd as root";
    dir_ = temp_dir("slurm");
    state_ = dir_ / "cluster";
    const auto r = run_shell(kRoot + "/tools/eval/slurm/localhost.sh start " + state_.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    started_ = true;
    ASSERT_NE(r.output.find("export SLURM_CONF=" + (state_ / "slurm.conf").string()), std::string::npos) << r.output;
    ::setenv("SLURM_CONF", (state_ / "slurm.conf").c_str(), 1);
    write_file_atomic(dir_ / "tiny.json", R"({"format": "pong-dataset", "version": 1, "name": "tiny", "seed": 2,
      "objects": ["sphere", "no_such_object"],
      "captures": [{"name": "ring", "views": 12, "size": [40, 40], "elevations_deg": [20, 50]}]})");
  }
  void TearDown() override {
    if (!started_) return;
    const auto r = run_shell(kRoot + "/tools/eval/slurm/localhost.sh stop " + state_.string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(run_shell(kRoot + "/tools/eval/slurm/localhost.sh status " + state_.string()).exit_code, 1);
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string eval_cmd(const std::string& out, const std::string& extra) const {
    return kRoot + "/tools/eval/run.sh " + (dir_ / "tiny.json").string() + " " + (dir_ / out).string() + " --settings " +
           kRoot + "/tools/eval/settings/tiny.json --pong " + PONG_BINARY + " " + extra;
  }
  // The controller's count of submitted batch jobs since it started (sdiag; no accounting needed).
  static long submitted() {
    const auto r = run_shell("sdiag");
    std::smatch m;
    const std::regex re(R"(Jobs submitted:\s*([0-9]+))");
    if (r.exit_code != 0 || !std::regex_search(r.output, m, re)) {
      ADD_FAILURE() << "sdiag: " << r.output;
      return -1;
    }
    return std::stol(m[1]);
  }
  static std::string job_info(const std::string& id) { return run_shell("scontrol show job -o " + id).output; }

  fs::path dir_, state_;
  bool started_ = false;
};

TEST_F(SlurmLocalhost, RunsEveryRuleAsAJobWithTheLocalRunsOutputsAndResumes) {
  const long before = submitted();
  // The local run (the reference for (b)) alongside the Slurm run: the Slurm run mostly waits (job
  // start-up, polling), so together they take little more than the Slurm run alone.
  auto local = std::async(std::launch::async, [this] { return run_shell(eval_cmd("local", "")); });
  auto r = run_shell(eval_cmd("slurm", "--slurm --jobs 4 --fast-poll"));
  const auto local_run = local.get();
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_EQ(local_run.exit_code, 0) << local_run.output;
  const fs::path out = dir_ / "slurm";

  // (a) One Slurm job per rule job: 7 stages x 2 objects, execute_config, table, plots.
  const auto jobs = slurm_jobs(out);
  std::map<std::string, int> per_rule;
  for (const auto& [id, rule] : jobs) ++per_rule[rule];
  const std::map<std::string, int> expected = {{"capture", 2}, {"reconstruct", 2}, {"surface", 2}, {"surface_accuracy", 2},
                                               {"decompose", 2}, {"grasp", 2},    {"execute", 2},  {"execute_config", 1},
                                               {"table", 1},   {"plots", 1}};
  EXPECT_EQ(per_rule, expected) << r.output;
  // Every job the controller was given is one of these (the local run submitted nothing).
  const long after_slurm = submitted();
  EXPECT_EQ(after_slurm - before, static_cast<long>(jobs.size()));
  EXPECT_FALSE(fs::exists(dir_ / "local" / "slurm"));
  const std::string ctld_log = read_file(state_ / "slurmctld.log");
  for (const auto& [id, rule] : jobs) {
    const std::string info = job_info(id);
    EXPECT_NE(info.find("JobState=COMPLETED"), std::string::npos) << id << ": " << info;
    EXPECT_NE(info.find("JobName=pong-" + rule + "-"), std::string::npos) << id << ": " << info;
    // Started by the main scheduler or by backfill: each logs it its own way.
    EXPECT_TRUE(ctld_log.find("Allocate JobId=" + id + " NodeList=localhost") != std::string::npos ||
                ctld_log.find("Started JobId=" + id + " in local on localhost") != std::string::npos)
        << id << " not started on localhost by the controller";
    // The rule's threads and memory (Snakefile: reconstruct 2 threads) as the job's CPUs and memory.
    const std::string cpus = rule == "reconstruct" ? "NumCPUs=2 " : "NumCPUs=1 ";
    EXPECT_NE(info.find(cpus), std::string::npos) << rule << " " << id << ": " << info;
    EXPECT_NE(info.find(rule == "reconstruct" ? "MinMemoryNode=2000M " : "MinMemoryNode=1000M "), std::string::npos) << info;
    // The job's log is Snakemake's log of exactly that rule.
    const auto log = read_file(out / "slurm" / rule / [&] {
      for (const auto& f : fs::directory_iterator(out / "slurm" / rule))
        if (f.path().filename().string().find("-" + id + ".log") != std::string::npos) return f.path().filename();
      return fs::path("missing");
    }());
    EXPECT_NE(log.find("rule " + rule + ":"), std::string::npos) << log;
  }

  // (b) The same outputs as the local run.
  const auto slurm_rows = table_without_times(out / "table.csv");
  const auto local_rows = table_without_times(dir_ / "local" / "table.csv");
  ASSERT_EQ(slurm_rows.size(), 2u);
  EXPECT_EQ(slurm_rows, local_rows);
  EXPECT_EQ(slurm_rows[0].at("object"), "sphere");
  EXPECT_EQ(slurm_rows[0].at("status"), "done");
  EXPECT_EQ(slurm_rows[1].at("status"), "failed");
  EXPECT_EQ(slurm_rows[1].at("failed_stage"), "capture");
  const auto st = statuses(out);
  EXPECT_EQ(st.size(), 14u);  // 7 stages x 2 objects
  EXPECT_EQ(st, statuses(dir_ / "local"));
  EXPECT_EQ(st.at("sphere/execute_pong").rfind("done", 0), 0u);
  EXPECT_EQ(st.at("no_such_object/surface").rfind("skipped: upstream capture failed", 0), 0u) << st.at("no_such_object/surface");
  EXPECT_NE(st.at("no_such_object/capture").find("no_such_object' is neither"), std::string::npos);
  for (const char* f : {"trials.csv", "summary.md", "plots/index.json"}) EXPECT_TRUE(fs::exists(out / f)) << f;

  // (c) Resume: nothing submitted, nothing rewritten.
  const auto fit_time = fs::last_write_time(out / "objects" / "sphere" / "status" / "reconstruct.json");
  r = run_shell(eval_cmd("slurm", "--slurm --jobs 4 --fast-poll"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("Nothing to be done"), std::string::npos) << r.output;
  EXPECT_EQ(submitted(), after_slurm);
  EXPECT_EQ(slurm_jobs(out).size(), jobs.size());
  EXPECT_EQ(fs::last_write_time(out / "objects" / "sphere" / "status" / "reconstruct.json"), fit_time);
}

TEST_F(SlurmLocalhost, RefusedSubmissionsAndBadOptionsAreReported) {
  // A partition the cluster does not have: sbatch refuses, the run fails naming it, no stage ran.
  auto r = run_shell(eval_cmd("bad_partition", "--slurm --fast-poll --sbatch --partition=no_such_partition"));
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("no_such_partition"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("sbatch refused"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "bad_partition" / "objects" / "sphere" / "status" / "capture.json"));
  EXPECT_EQ(submitted(), 0);

  r = run_shell(eval_cmd("bad_jobs", "--slurm --jobs 0"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--jobs 0: expected a positive integer"), std::string::npos) << r.output;

  // The status command: a job id the controller never had is a failure (one line, as Snakemake wants).
  r = run_shell("{ " + kRoot + "/tools/eval/slurm/status.py 987654 2>/dev/null; }");  // stdout only
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, "failed\n");
  r = run_shell("{ " + kRoot + "/tools/eval/slurm/status.py 987654 2>&1 >/dev/null; }");  // stderr only: why
  EXPECT_NE(r.output.find("job 987654: unknown to scontrol and sacct"), std::string::npos) << r.output;
  r = run_shell(kRoot + "/tools/eval/slurm/status.py not_a_job");
  EXPECT_NE(r.exit_code, 0);
  // And a job that ran: success.
  r = run_shell("sbatch --parsable --output=/dev/null --wrap=true");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string id = r.output.substr(0, r.output.find_first_of(";\n"));
  for (int i = 0; i < 100 && job_info(id).find("JobState=COMPLETED") == std::string::npos; ++i) ::usleep(100000);
  r = run_shell(kRoot + "/tools/eval/slurm/status.py " + id);
  EXPECT_EQ(r.output, "success\n");
}

}  // namespace
}  // namespace pong::tools
