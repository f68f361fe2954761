// libFuzzer harness: decode_checkpoint on arbitrary bytes, then restore_world when the
// image holds a "world" section. Both document InputError as their only answer to a
// damaged or malicious file ("can never crash the reader", checkpoint.hpp).
// Each input is tried twice: as it is (header and checksum checks), and with its last
// 8 bytes replaced by the checksum of the rest, so that mutations of the sections reach
// the section parsers instead of stopping at the checksum mismatch.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include "polydem/checkpoint.hpp"
#include "polydem/input_error.hpp"
#include "polydem/state_hash.hpp"
#include "polydem/world.hpp"

namespace {

void decode_and_restore(std::string_view bytes) {
  try {
    const polydem::Checkpoint c = polydem::decode_checkpoint(bytes, "fuzz.bin");
    if (c.sections.count("world")) {
      const polydem::World w = polydem::restore_world(c, "fuzz.bin");
      (void)w;
    }
  } catch (const polydem::InputError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > (1u << 20)) return -1;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  decode_and_restore(bytes);
  if (size >= 8) {
    std::string fixed(bytes);
    polydem::Fnv1a f;  // the checkpoint checksum: FNV-1a 64 of every byte before it
    f.add(fixed.data(), size - 8);
    std::memcpy(fixed.data() + size - 8, &f.h, 8);
    if (fixed != bytes) decode_and_restore(fixed);
  }
  return 0;
}
