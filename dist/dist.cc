#include "dist/dist.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <future>
#include <optional>
#include <thread>

#ifdef REWARDC_HAVE_MPI
#include <mpi.h>
#endif

#include "base/clock.h"

namespace rewardc::dist {
namespace {

World* g_world = nullptr;

// Whether a launcher that starts MPI jobs started this process: Open MPI's
// mpirun sets OMPI_COMM_WORLD_SIZE, PMIx launchers (srun --mpi=pmix) PMIX_RANK,
// PMI-1/2 launchers PMI_RANK.
bool LaunchedByMpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK"}) {
    if (std::getenv(name) != nullptr) return true;
  }
  return false;
}

// Sleeps between polls: short right after a message, up to 2 ms when
// nothing comes. A worker waits for items while rank 0 asks the LLM and must
// not spin a core meanwhile, as Open MPI's blocking receives do; 500 polls a
// second cost well under 1 % of a core, and the delay they add to an item
// (at most 2 ms on each side) is small beside a training.
class Backoff {
 public:
  void Reset() { wait_ = std::chrono::microseconds(100); }
  void Wait() {
    std::this_thread::sleep_for(wait_);
    wait_ = std::min(wait_ * 2, std::chrono::microseconds(2'000));
  }

 private:
  std::chrono::microseconds wait_{100};
};

#ifdef REWARDC_HAVE_MPI
// The item's result as the message carries it.
nlohmann::json ResultMessage(size_t index, const base::Expected<nlohmann::json>& result) {
  nlohmann::json m = {{"index", index}};
  if (result.ok()) {
    m["result"] = *result;
  } else {
    m["error"] = result.error();
  }
  return m;
}

base::Expected<nlohmann::json> ResultOfMessage(const nlohmann::json& m) {
  if (m.contains("error") && m["error"].is_string()) {
    return base::Unexpected(m["error"].get<std::string>());
  }
  if (!m.contains("result")) return base::Unexpected("a worker sent a result without a value");
  return m["result"];
}

constexpr int kItemTag = 1;
constexpr int kResultTag = 2;
constexpr int kStopTag = 3;

// Sends message as CBOR; returns its size in bytes.
size_t Send(const nlohmann::json& message, int dest, int tag) {
  const std::vector<uint8_t> bytes = nlohmann::json::to_cbor(message);
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, dest, tag, MPI_COMM_WORLD);
  return bytes.size();
}

// Receives the message that status announced.
nlohmann::json Receive(const MPI_Status& status, size_t* size = nullptr) {
  int count = 0;
  MPI_Get_count(&status, MPI_BYTE, &count);
  std::vector<uint8_t> bytes(static_cast<size_t>(count));
  MPI_Recv(bytes.data(), count, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD,
           MPI_STATUS_IGNORE);
  if (size != nullptr) *size = bytes.size();
  if (bytes.empty()) return nlohmann::json();
  return nlohmann::json::from_cbor(bytes, true, false);  // discarded when malformed
}

// The test hook of the fault tests: once a worker has sent this many results
// it ends itself on receiving the next item, without replying, as a node that
// dies mid-training would; the item's result then never arrives, so the job
// cannot finish. Read from REWARDC_DIST_TEST_DIE_AFTER.
int DieAfter() {
  const char* v = std::getenv("REWARDC_DIST_TEST_DIE_AFTER");
  return v == nullptr ? -1 : std::atoi(v);
}

// The other test hook: a worker reports the item with this index as failed
// (as a training that fails would) without running it. From
// REWARDC_DIST_TEST_FAIL_ITEM.
long FailItem() {
  const char* v = std::getenv("REWARDC_DIST_TEST_FAIL_ITEM");
  return v == nullptr ? -1 : std::atol(v);
}
#endif

}  // namespace

bool Built() {
#ifdef REWARDC_HAVE_MPI
  return true;
#else
  return false;
#endif
}

std::string Description() {
#ifdef REWARDC_HAVE_MPI
  char version[MPI_MAX_LIBRARY_VERSION_STRING] = {};
  int length = 0;
  MPI_Get_library_version(version, &length);
  std::string line(version, static_cast<size_t>(length));
  line = line.substr(0, line.find_first_of(",\n"));
  const World* w = CurrentWorld();
  if (w != nullptr && w->size() > 1) {
    return line + ", " + std::to_string(w->size()) + " ranks";
  }
  return line + " (work items spread over ranks under mpirun)";
#else
  return "not built (runs on one machine)";
#endif
}

World::World(int* argc, char*** argv) {
#ifdef REWARDC_HAVE_MPI
  if (LaunchedByMpi()) {
    int provided = 0;
    // only the main thread calls MPI; rank 0 runs its own items on another thread
    MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
    initialised_ = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
#else
  (void)argc;
  (void)argv;
  // started by mpirun without MPI support: rank 0 runs everything alone, the
  // others end at once (Serve), rather than P copies each running the command
  if (const char* rank = std::getenv("OMPI_COMM_WORLD_RANK"); LaunchedByMpi() && rank != nullptr) {
    rank_ = std::atoi(rank);
  }
#endif
  g_world = this;
}

World::~World() {
  StopWorkers();
#ifdef REWARDC_HAVE_MPI
  if (initialised_) MPI_Finalize();
#endif
  g_world = nullptr;
}

void World::StopWorkers() {
  if (stopped_ || rank_ != 0) return;
  stopped_ = true;
#ifdef REWARDC_HAVE_MPI
  for (int w = 1; w < size_; ++w) MPI_Send(nullptr, 0, MPI_BYTE, w, kStopTag, MPI_COMM_WORLD);
#endif
}

int World::Serve(const Runner& run) {
#ifdef REWARDC_HAVE_MPI
  const int die_after = DieAfter();
  const long fail_item = FailItem();
  int sent = 0;
  Backoff backoff;
  for (;;) {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (flag == 0) {
      backoff.Wait();
      continue;
    }
    backoff.Reset();
    const nlohmann::json message = Receive(status);
    if (status.MPI_TAG == kStopTag) return 0;
    if (!message.is_object() || !message.contains("index") ||
        !message["index"].is_number_unsigned()) {
      // rank 0 sent what it never sends; exiting non-zero ends the job
      std::fprintf(stderr, "rewardc: rank %d: malformed work item message\n", rank_);
      return 2;
    }
    if (sent == die_after) std::_Exit(3);
    const size_t index = message["index"].get<size_t>();
    const auto start = std::chrono::steady_clock::now();
    nlohmann::json reply =
        ResultMessage(index, static_cast<long>(index) == fail_item
                                 ? base::Unexpected("item " + std::to_string(index) +
                                                    " failed (REWARDC_DIST_TEST_FAIL_ITEM)")
                                 : RunGuarded(run, message.value("item", nlohmann::json())));
    reply["run_seconds"] = base::SecondsSince(start);
    Send(reply, 0, kResultTag);
    ++sent;
  }
#else
  (void)run;
  std::fprintf(stderr,
               "rewardc: rank %d: this rewardc was built without MPI; rank 0 runs every work "
               "item alone\n",
               rank_);
  return 0;
#endif
}

World* CurrentWorld() { return g_world; }

base::Expected<nlohmann::json> RunGuarded(const Runner& run, const nlohmann::json& item) {
  try {
    return run(item);
  } catch (const std::exception& e) {
    return base::Unexpected(std::string("work item failed: ") + e.what());
  } catch (...) {
    return base::Unexpected(std::string("work item failed with an unknown exception"));
  }
}

std::vector<base::Expected<nlohmann::json>> Map(const std::vector<nlohmann::json>& items,
                                                const Runner& run, const ResultFn& on_result) {
  return MapIndexed(
      items, [&run](size_t, const nlohmann::json& item) { return run(item); }, on_result);
}

std::vector<base::Expected<nlohmann::json>> MapIndexed(const std::vector<nlohmann::json>& items,
                                                       const IndexedRunner& run_indexed,
                                                       const ResultFn& on_result) {
  const size_t n = items.size();
  // rank 0's runner for item i (RunGuarded turns its exceptions into errors)
  const auto local_run = [&](size_t i) {
    return RunGuarded([&](const nlohmann::json& item) { return run_indexed(i, item); }, items[i]);
  };
  std::vector<std::optional<base::Expected<nlohmann::json>>> results(n);
  size_t done = 0;
  const auto deliver = [&](size_t index, base::Expected<nlohmann::json> result) {
    if (on_result) on_result(index, result);
    results[index] = std::move(result);
    ++done;
  };
  const World* world = CurrentWorld();
  if (world == nullptr || world->size() <= 1) {
    for (size_t i = 0; i < n; ++i) deliver(i, local_run(i));
  } else {
#ifdef REWARDC_HAVE_MPI
    std::deque<int> idle;
    for (int w = 1; w < world->size(); ++w) idle.push_back(w);
    std::vector<long> in_flight(static_cast<size_t>(world->size()), -1);
    std::vector<size_t> sent_bytes(static_cast<size_t>(world->size()), 0);
    std::vector<std::chrono::steady_clock::time_point> sent_at(static_cast<size_t>(world->size()));
    // REWARDC_DIST_STATS=FILE: one JSON line per item a worker ran (its
    // index, the number of items of its Map call, sizes, round trip, the
    // worker's own time), for bench/mpi_bench.py and the mpi tests
    const char* stats_path = std::getenv("REWARDC_DIST_STATS");
    std::FILE* stats = stats_path == nullptr ? nullptr : std::fopen(stats_path, "a");
    std::future<base::Expected<nlohmann::json>> local;
    size_t local_index = 0;
    size_t next = 0;
    Backoff backoff;
    while (done < n) {
      while (next < n && !idle.empty()) {
        const int w = idle.front();
        idle.pop_front();
        sent_at[static_cast<size_t>(w)] = std::chrono::steady_clock::now();
        sent_bytes[static_cast<size_t>(w)] =
            Send({{"index", next}, {"item", items[next]}}, w, kItemTag);
        in_flight[static_cast<size_t>(w)] = static_cast<long>(next++);
      }
      if (!local.valid() && next < n) {
        local_index = next++;
        local = std::async(std::launch::async,
                           [&local_run, local_index] { return local_run(local_index); });
      }
      bool any = false;
      if (local.valid() && local.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
        deliver(local_index, local.get());
        any = true;
      }
      int flag = 0;
      MPI_Status status;
      MPI_Iprobe(MPI_ANY_SOURCE, kResultTag, MPI_COMM_WORLD, &flag, &status);
      if (flag != 0) {
        size_t received_bytes = 0;
        const nlohmann::json message = Receive(status, &received_bytes);
        const int w = status.MPI_SOURCE;
        const long index = in_flight[static_cast<size_t>(w)];
        if (stats != nullptr && message.is_object()) {
          const nlohmann::json line = {
              {"index", index},
              {"batch_items", n},
              {"rank", w},
              {"item_bytes", sent_bytes[static_cast<size_t>(w)]},
              {"result_bytes", received_bytes},
              {"round_trip_seconds", base::SecondsSince(sent_at[static_cast<size_t>(w)])},
              {"run_seconds", message.value("run_seconds", 0.0)}};
          std::fprintf(stats, "%s\n", line.dump().c_str());
          std::fflush(stats);
        }
        in_flight[static_cast<size_t>(w)] = -1;
        idle.push_back(w);
        if (index >= 0) {
          if (message.is_object() && message.value("index", -1L) == index) {
            deliver(static_cast<size_t>(index), ResultOfMessage(message));
          } else {
            deliver(static_cast<size_t>(index),
                    base::Unexpected("rank " + std::to_string(w) + " sent a malformed result"));
          }
        }
        any = true;
      }
      if (any) {
        backoff.Reset();
      } else {
        backoff.Wait();
      }
    }
    if (stats != nullptr) std::fclose(stats);
#endif
  }
  std::vector<base::Expected<nlohmann::json>> out;
  out.reserve(n);
  for (auto& r : results) out.push_back(std::move(*r));
  return out;
}

}  // namespace rewardc::dist
