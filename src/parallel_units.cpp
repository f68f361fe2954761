#include "polydem/parallel_units.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#ifdef POLYDEM_HAVE_OPENMP
#include <omp.h>
#endif

namespace polydem {

void run_units(std::size_t units, int jobs, const std::function<void(std::size_t)>& unit) {
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> failed{units};  // lowest failing unit so far; units = none
  std::mutex m;
  std::exception_ptr error;
  auto worker = [&] {
#ifdef POLYDEM_HAVE_OPENMP
    if (jobs > 1) omp_set_num_threads(1);  // one simulation per thread
#endif
    for (std::size_t k; (k = next.fetch_add(1)) < units && k < failed.load();) {
      try {
        unit(k);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(m);
        if (k < failed.load()) {
          failed = k;
          error = std::current_exception();
        }
      }
    }
  };
  const int n = std::max(1, std::min<int>(jobs, static_cast<int>(units)));
  std::vector<std::thread> pool;
#ifdef POLYDEM_HAVE_OPENMP
  const int caller_threads = omp_get_max_threads();  // the caller is a worker too: restore it
#endif
  for (int t = 1; t < n; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
#ifdef POLYDEM_HAVE_OPENMP
  omp_set_num_threads(caller_threads);
#endif
  if (error) std::rethrow_exception(error);
}

}  // namespace polydem
