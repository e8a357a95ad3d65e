// Distribution of work items over MPI ranks: rank 0 runs the command, the
// other ranks run the items it hands out.
//
// Consumes: a list of work items (JSON values: what to compile, train and
// evaluate, with its seed and thread count) and a function that runs one.
// Produces: one result per item (a JSON value, or an error message), in item
// order, and a callback on rank 0 as each result arrives.
//
// Under `mpirun -n P` (P > 1), rank 0 sends each item to a free worker rank
// and runs one item at a time itself, on a thread of its own, so P ranks are
// P training slots; workers wait for items until rank 0 ends. Without mpirun,
// with one rank, or in a build without MPI, the items run one after another
// on the calling thread, as a loop over them would. Which rank runs an item
// never changes its result: an item carries everything it depends on, its
// seed included. Messages are CBOR (nlohmann::json's binary encoding, so
// policy bytes travel as bytes); every message is {"index", "item"} or
// {"index", "result"}.
//
// Faults: an item whose runner fails or throws comes back as that item's
// error ({"error": "..."}), and the worker goes on. A rank that dies ends the
// job (mpirun's default); what rank 0 wrote before stays, so a command that
// writes each result as it arrives can resume.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/status.h"

namespace rewardc::dist {

// Runs one item; an error for that item only.
using Runner = std::function<base::Expected<nlohmann::json>(const nlohmann::json& item)>;
// Called on rank 0's calling thread as each result arrives (in arrival order).
using ResultFn = std::function<void(size_t index, const base::Expected<nlohmann::json>& result)>;

// Whether this binary was built with MPI, and the library's version line
// ("MPI: Open MPI v4.1.4 ..., not running under mpirun").
bool Built();
std::string Description();

// The MPI job of this process: initialised in the constructor when the
// process was started by mpirun (or srun), a job of one rank otherwise.
// Exactly one lives in main; on rank 0 its destructor tells the workers to
// stop, on every rank it finalises MPI.
class World {
 public:
  World(int* argc, char*** argv);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool is_root() const { return rank_ == 0; }
  // On a worker rank: runs the items rank 0 sends until it says stop.
  // Returns the process's exit status.
  int Serve(const Runner& run);
  // Stops the workers (rank 0); the destructor does it when not done before.
  void StopWorkers();

 private:
  int rank_ = 0;
  int size_ = 1;
  bool initialised_ = false;
  bool stopped_ = false;
};

// The World of this process (null before it is made: a library's tests run
// without one, locally).
World* CurrentWorld();

// Runs every item (on rank 0 only) and returns the results in item order.
// runner runs the items rank 0 takes itself (and all of them locally).
std::vector<base::Expected<nlohmann::json>> Map(const std::vector<nlohmann::json>& items,
                                                const Runner& run, const ResultFn& on_result = {});

// Map with a runner told which item it runs (its index in items): for a
// caller that merged several lists of items into one, to run each on rank 0
// with what its own list needs.
using IndexedRunner =
    std::function<base::Expected<nlohmann::json>(size_t index, const nlohmann::json& item)>;
std::vector<base::Expected<nlohmann::json>> MapIndexed(const std::vector<nlohmann::json>& items,
                                                       const IndexedRunner& run,
                                                       const ResultFn& on_result = {});

// A runner that turns exceptions into the item's error.
base::Expected<nlohmann::json> RunGuarded(const Runner& run, const nlohmann::json& item);

}  // namespace rewardc::dist
