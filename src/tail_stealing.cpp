#include "polydem/tail_stealing.hpp"

#include <chrono>
#include <thread>

namespace polydem::detail {

namespace {
int g_delay_thread = -1;
int g_delay_us = 0;
std::atomic<std::size_t> g_stolen{0};
}  // namespace

void set_tail_stealing_delay(int thread, int microseconds) {
  g_delay_thread = thread;
  g_delay_us = microseconds;
}

std::size_t tail_stealing_stolen(bool reset) {
  return reset ? g_stolen.exchange(0, std::memory_order_relaxed) : g_stolen.load(std::memory_order_relaxed);
}

void tail_stealing_test_delay(int thread) {
  if (thread == g_delay_thread && g_delay_us > 0) std::this_thread::sleep_for(std::chrono::microseconds(g_delay_us));
}

void tail_stealing_count(std::size_t stolen) {
  if (stolen > 0) g_stolen.fetch_add(stolen, std::memory_order_relaxed);
}

}  // namespace polydem::detail
