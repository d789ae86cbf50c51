// The one way cbrtf runs work on several threads. A thread count means the same everywhere:
// 0 is all the hardware's cores, n >= 1 is n threads, and never more threads than jobs.
// Jobs run on worker threads with the calling thread as one of them; the first exception a
// job throws stops the loop (no new job starts) and is rethrown on the calling thread.
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

namespace cbr {

// `threads` resolved for `jobs` jobs: 1..jobs (1 when there are none).
unsigned threadCount(unsigned threads, std::size_t jobs);

// job(i) for every i in [0, count), taken in turn by threadCount(threads, count) threads.
void parallelFor(std::size_t count, unsigned threads, const std::function<void(std::size_t)>& job);

// For coarse, independent jobs (one volume each) whose results must be consumed in order:
// `done(i, result)` is called in index order, on the calling thread, as soon as jobs 0..i
// have finished, so output and progress stay deterministic. Here the calling thread only
// consumes; `workers` threads (same meaning as above) run the jobs.
template <class Result, class Job, class Done>
void orderedParallel(std::size_t count, unsigned workers, Job job, Done done) {
    std::vector<std::optional<Result>> results(count);
    std::mutex m;
    std::condition_variable cv;
    std::atomic<std::size_t> next{0};
    std::exception_ptr failure;
    auto work = [&] {
        for (std::size_t i; (i = next.fetch_add(1)) < count;) {
            {
                std::lock_guard lock(m);
                if (failure) return;
            }
            try {
                Result r = job(i);
                std::lock_guard lock(m);
                results[i] = std::move(r);
            } catch (...) {
                std::lock_guard lock(m);
                if (!failure) failure = std::current_exception();
            }
            cv.notify_all();
        }
    };
    std::vector<std::thread> pool;
    for (unsigned w = 0, n = threadCount(workers, count); w < n; ++w) pool.emplace_back(work);
    std::exception_ptr doneFailure;
    for (std::size_t i = 0; i < count && !doneFailure; ++i) {
        std::unique_lock lock(m);
        cv.wait(lock, [&] { return results[i].has_value() || failure; });
        if (!results[i]) break;
        Result r = std::move(*results[i]);
        results[i].reset();
        lock.unlock();
        try {
            done(i, std::move(r));
        } catch (...) {
            doneFailure = std::current_exception();
            std::lock_guard relock(m);
            failure = doneFailure;
        }
    }
    for (auto& t : pool) t.join();
    if (failure) std::rethrow_exception(failure);
}

}  // namespace cbr
