// Lock-step: several sequential computations that each block on a question
// (a point to evaluate, a batch of trainings), answered together.
//
// Consumes: n tasks, each a function that runs to its end and now and then
// calls Ask(k, question) for an answer it cannot compute itself; and a serve
// function that answers a round's questions at once. Produces: the tasks run
// to their ends, their answers given in rounds.
//
// Why threads: the computations here are NLopt searches and the tuner's
// loops, which take their answers as return values of a callback; the only
// way to pause one mid-call and give the answer later, without changing it,
// is to let it wait on a thread of its own. Only one task runs at a time,
// always in index order within a round, and serve runs on the thread that
// called Run (the one that talks to MPI), so the tasks see the same answers
// in the same order as if they ran one after another, and anything they
// share (a log, a counter, NLopt's generator) is touched in an order that
// does not depend on the scheduler.
//
// A round: each task still running, in index order, runs until it asks (or
// ends); then serve(tasks, questions) answers every question of the round,
// one answer per question, in the same order. Rounds go on until every task
// has ended. A task that throws ends there; Run rethrows the first such
// exception (lowest index) after every task has ended.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

namespace rewardc::base {

template <typename Question, typename Answer>
class LockStep {
 public:
  using Task = std::function<void(size_t k)>;
  // tasks[i] asked questions[i]; one answer each, in order
  using Serve = std::function<std::vector<Answer>(const std::vector<size_t>& tasks,
                                                  std::vector<Question>& questions)>;

  explicit LockStep(size_t n) : runs_(n) {}
  LockStep(const LockStep&) = delete;
  LockStep& operator=(const LockStep&) = delete;

  // From task k (inside Run): hands over q and waits for its answer.
  Answer Ask(size_t k, Question q) {
    std::unique_lock<std::mutex> lock(mutex_);
    Slot& s = runs_[k];
    s.question = std::move(q);
    s.state = State::kAsked;
    changed_.notify_all();
    changed_.wait(lock, [&] { return s.state == State::kTurn; });
    return std::move(s.answer);
  }

  // Runs task(0) ... task(n - 1) to their ends (the file comment).
  void Run(const Task& task, const Serve& serve) {
    const size_t n = runs_.size();
    std::vector<std::thread> threads;
    threads.reserve(n);
    for (size_t k = 0; k < n; ++k) {
      threads.emplace_back([this, &task, k] {
        {
          std::unique_lock<std::mutex> lock(mutex_);
          changed_.wait(lock, [&] { return runs_[k].state == State::kTurn; });
        }
        std::exception_ptr error;
        try {
          task(k);
        } catch (...) {
          error = std::current_exception();
        }
        std::lock_guard<std::mutex> lock(mutex_);
        runs_[k].error = error;
        runs_[k].state = State::kDone;
        changed_.notify_all();
      });
    }
    std::exception_ptr serve_error;
    for (;;) {
      std::vector<size_t> asked;
      std::vector<Question> questions;
      for (size_t k = 0; k < n; ++k) {
        if (Turn(k)) {
          asked.push_back(k);
          questions.push_back(std::move(runs_[k].question));
        }
      }
      if (asked.empty()) break;  // every task ended
      std::vector<Answer> answers;
      if (!serve_error) {
        try {
          answers = serve(asked, questions);
          if (answers.size() != asked.size())
            throw std::logic_error("LockStep: serve gave a wrong number of answers");
        } catch (...) {
          serve_error = std::current_exception();
        }
      }
      // after a failed serve the tasks still get (empty) answers, so that
      // they can end; the error is Run's
      answers.resize(asked.size());
      std::lock_guard<std::mutex> lock(mutex_);
      for (size_t i = 0; i < asked.size(); ++i) runs_[asked[i]].answer = std::move(answers[i]);
    }
    for (std::thread& t : threads) t.join();
    if (serve_error) std::rethrow_exception(serve_error);
    for (const Slot& s : runs_) {
      if (s.error) std::rethrow_exception(s.error);
    }
  }

 private:
  enum class State { kWaiting, kTurn, kAsked, kDone };
  struct Slot {
    State state = State::kWaiting;
    Question question{};
    Answer answer{};
    std::exception_ptr error;
  };

  // Lets task k run until it asks or ends; true when it asked.
  bool Turn(size_t k) {
    std::unique_lock<std::mutex> lock(mutex_);
    Slot& s = runs_[k];
    if (s.state == State::kDone) return false;
    s.state = State::kTurn;
    changed_.notify_all();
    changed_.wait(lock, [&] { return s.state == State::kAsked || s.state == State::kDone; });
    return s.state == State::kAsked;
  }

  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<Slot> runs_;
};

}  // namespace rewardc::base
