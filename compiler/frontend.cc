#include "compiler/frontend.h"

#include <pthread.h>
#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <utility>

#include "compiler/extract.h"
#include "compiler/parse.h"

namespace rewardc::compiler {
namespace {

// Stack for the front-end thread: recursion in the parser and the checker is
// bounded by the input limits to a few thousand frames of under 1 KiB.
constexpr size_t kFrontEndStackBytes = 256u << 20;

// A long-lived thread with a large stack that runs one job at a time for the
// thread that owns it. Creating a thread per call cost more than the front end
// itself on small inputs (mapping and releasing the 256 MiB stack, and under
// AddressSanitizer poisoning its shadow and setting up the thread's allocator),
// so each calling thread gets one worker, created on its first call and joined
// when the calling thread ends. Callers on different threads never share a
// worker, so concurrent front ends still run in parallel. Stack pages a deep
// input touched stay committed until the worker ends.
class LargeStackWorker {
 public:
  LargeStackWorker() : owner_pid_(::getpid()) {
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setstacksize(&attr, kFrontEndStackBytes);
    started_ = pthread_create(&thread_, &attr, &LargeStackWorker::Main, this) == 0;
    pthread_attr_destroy(&attr);
  }
  ~LargeStackWorker() {
    if (!started_) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    pthread_join(thread_, nullptr);
  }
  LargeStackWorker(const LargeStackWorker&) = delete;
  LargeStackWorker& operator=(const LargeStackWorker&) = delete;

  // Whether the thread exists (pthread_create can fail).
  bool started() const { return started_; }
  // Whether this object was inherited through fork(): the child process has
  // only the forking thread, so the worker thread is not there.
  bool forked() const { return owner_pid_ != ::getpid(); }

  // Runs fn on the worker and waits for it; fn's exception is rethrown here.
  void Run(const std::function<void()>& fn) {
    std::unique_lock<std::mutex> lock(mutex_);
    job_ = &fn;
    error_ = nullptr;
    wake_.notify_all();
    done_.wait(lock, [&] { return job_ == nullptr; });
    if (error_) std::rethrow_exception(error_);
  }

  // True on a worker thread: a nested call runs in place (the stack is large).
  static bool OnWorker() { return on_worker_; }

 private:
  static void* Main(void* self) {
    on_worker_ = true;
    static_cast<LargeStackWorker*>(self)->Loop();
    return nullptr;
  }
  void Loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wake_.wait(lock, [&] { return stop_ || job_ != nullptr; });
      if (job_ == nullptr) return;  // stop_
      const std::function<void()>* fn = job_;
      lock.unlock();
      std::exception_ptr error;
      try {
        (*fn)();
      } catch (...) {
        error = std::current_exception();
      }
      lock.lock();
      error_ = error;
      job_ = nullptr;
      done_.notify_all();
    }
  }

  static thread_local bool on_worker_;
  const pid_t owner_pid_;
  pthread_t thread_{};
  bool started_ = false;
  std::mutex mutex_;
  std::condition_variable wake_;  // a job or stop_ for the worker
  std::condition_variable done_;  // the job finished, for the caller
  const std::function<void()>* job_ = nullptr;
  std::exception_ptr error_;
  bool stop_ = false;
};
thread_local bool LargeStackWorker::on_worker_ = false;

// Whether the calling thread has kFrontEndStackBytes of stack left below
// this frame, so the front end can run in place: handing a job to the worker
// and waiting for it costs two futex wake-ups, more than the whole front end
// on a short input. Threads made with a large stack, and a main thread whose
// stack limit is raised before the program starts (fuzz/fuzz_util.h), qualify.
bool CallerStackIsLarge() {
  // The lowest address of this thread's stack (0: unknown), found once.
  thread_local const uintptr_t low = [] {
    uintptr_t addr = 0;
    pthread_attr_t attr;
    if (pthread_getattr_np(pthread_self(), &attr) != 0) return addr;
    void* stack = nullptr;
    size_t size = 0;
    if (pthread_attr_getstack(&attr, &stack, &size) == 0) addr = reinterpret_cast<uintptr_t>(stack);
    pthread_attr_destroy(&attr);
    return addr;
  }();
  const uintptr_t sp = reinterpret_cast<uintptr_t>(__builtin_frame_address(0));
  return low != 0 && sp > low && sp - low >= kFrontEndStackBytes;
}

void RunWithLargeStack(const std::function<void()>& fn) {
  if (LargeStackWorker::OnWorker() || CallerStackIsLarge()) {
    fn();
    return;
  }
  thread_local std::unique_ptr<LargeStackWorker> worker;
  if (worker && worker->forked())
    (void)worker.release();  // its thread is the parent's: never join it
  if (!worker || !worker->started()) worker = std::make_unique<LargeStackWorker>();
  if (!worker->started()) {
    fn();  // no thread available: run here
    return;
  }
  worker->Run(fn);
}

// Input over the size limits gives an empty SourceFile, a diagnostic and
// *too_large: the whole input is capped at kMaxInputBytes; plain source (no
// markdown fences) at kMaxSourceBytes, the code limit, before any work.
std::unique_ptr<SourceFile> Load(std::string name, std::string text, DiagnosticSink& sink,
                                 bool* too_large) {
  const bool markdown = text.size() <= kMaxInputBytes && (text.find("```") != std::string::npos ||
                                                          text.find("~~~") != std::string::npos);
  *too_large = text.size() > kMaxInputBytes || (!markdown && CodeBytes(text) > kMaxSourceBytes);
  if (*too_large) {
    const size_t size = text.size();
    auto empty = std::make_unique<SourceFile>(std::move(name), std::string());
    sink.Emit(Code::E0002, Span{0, 0},
              "the input is " + std::to_string(size) + " bytes; the limit is " +
                  std::to_string(markdown ? kMaxInputBytes : kMaxSourceBytes) + " bytes");
    return empty;
  }
  const std::vector<Utf8Problem> problems = SanitizeUtf8(text);
  auto source = std::make_unique<SourceFile>(std::move(name), std::move(text));
  for (const Utf8Problem& p : problems) {
    const uint32_t at = source->LineStart(p.line) + static_cast<uint32_t>(p.column - 1);
    sink.Emit(Code::E0001, Span{at, at + 1}, "invalid UTF-8 or NUL byte in the input");
  }
  return source;
}

// Parser complaints that only repeat an earlier report are dropped:
//  - on a line whose characters were already reported (E0001, E0003, E0004):
//    syntax errors and "unreachable code", which the parser's recovery produced;
//  - after input was cut short (a limit) or a bracket never closed, where
//    everything was read wrongly; checking is then skipped (returns true).
bool DropConsequences(const SourceFile& src, DiagnosticSink& sink) {
  std::vector<Diagnostic>& diags = sink.diagnostics();
  std::set<int> bad_lines;
  uint32_t cut = UINT32_MAX;
  for (const Diagnostic& d : diags) {
    if (d.code == Code::E0003 || d.code == Code::E0004 || d.code == Code::E0001) {
      bad_lines.insert(src.Position(d.span.begin).line);
    }
    if (d.code == Code::E0002 || d.code == Code::E0005) cut = std::min(cut, d.span.begin);
  }
  diags.erase(
      std::remove_if(diags.begin(), diags.end(),
                     [&](const Diagnostic& d) {
                       const bool parser = d.code == Code::E0013 || d.code == Code::E0008;
                       // what the parser's recovery made of a bad line is not news
                       const bool recovery = parser || d.code == Code::W0302;
                       return (parser && d.span.begin >= cut) ||
                              (recovery && bad_lines.count(src.Position(d.span.begin).line));
                     }),
      diags.end());
  return cut != UINT32_MAX;
}

}  // namespace

FrontEnd RunFrontEnd(std::string name, std::string text, const tasks::TaskSpec& task,
                     const CheckOptions& options) {
  FrontEnd fe;
  RunWithLargeStack([&] {
    bool too_large = false;
    fe.source = Load(std::move(name), std::move(text), fe.sink, &too_large);
    if (!too_large) {
      if (!ExtractCode(*fe.source, fe.sink)) {
        fe.sink.SortByPosition();
        return;
      }
      fe.module = Parse(*fe.source, fe.sink);
      if (!DropConsequences(*fe.source, fe.sink)) {
        fe.check = Check(fe.module, *fe.source, task, fe.sink, options);
        DropConsequences(*fe.source, fe.sink);  // the checker's echoes of a bad character
      }
    }
    fe.sink.SortByPosition();
  });
  return fe;
}

FrontEnd ParseOnly(std::string name, std::string text) {
  FrontEnd fe;
  RunWithLargeStack([&] {
    bool too_large = false;
    fe.source = Load(std::move(name), std::move(text), fe.sink, &too_large);
    if (!too_large && ExtractCode(*fe.source, fe.sink)) fe.module = Parse(*fe.source, fe.sink);
    fe.sink.SortByPosition();
  });
  return fe;
}

}  // namespace rewardc::compiler
