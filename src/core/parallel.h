// A small ordered parallel loop for coarse, independent jobs (one volume each): `workers`
// threads take indices in turn; `done(i)` is called in index order, on the calling thread,
// as soon as jobs 0..i have finished, so output and progress stay deterministic.
// The first exception thrown by a job stops the loop and is rethrown.
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

namespace cbr {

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
    for (unsigned w = 0; w < std::max(1u, workers); ++w) pool.emplace_back(work);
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
