// Events/s of the ECD events.txt parser, against a plain memchr line scan of the same bytes
// in the same run (the bound for any line-based parser).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>

#include "efio/plugins/ecd/ecd_source.hpp"
#include "efio/plugins/ecd/line_parsers.hpp"
#include "efio/plugins/ecd/line_reader.hpp"

namespace {

constexpr std::size_t kLines = 2'000'000;

// Lines as the ECD prints them: "0.003811000 96 133 0".
const std::string& eventText() {
  static const std::string text = [] {
    std::string s;
    s.reserve(kLines * 24);
    std::mt19937 rng(3);
    char line[64];
    long long t_us = 1'000'000;
    for (std::size_t i = 0; i < kLines; ++i) {
      t_us += rng() % 3;
      const unsigned x = rng() % 240, y = rng() % 180, p = rng() % 2;
      const int n = std::snprintf(line, sizeof line, "%lld.%06lld000 %u %u %u\n", t_us / 1'000'000, t_us % 1'000'000, x, y, p);
      s.append(line, static_cast<std::size_t>(n));
    }
    return s;
  }();
  return text;
}

void BM_MemchrLineScan(benchmark::State& state) {
  const std::string& text = eventText();
  for (auto _ : state) {
    std::size_t lines = 0;
    const char* p = text.data();
    const char* end = p + text.size();
    while (const void* nl = std::memchr(p, '\n', static_cast<std::size_t>(end - p))) {
      p = static_cast<const char*>(nl) + 1;
      ++lines;
    }
    benchmark::DoNotOptimize(lines);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kLines));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * text.size()));
}

void BM_ParseEventLines(benchmark::State& state) {
  const std::string& text = eventText();
  for (auto _ : state) {
    std::int64_t sum = 0;
    std::size_t errors = 0;
    const char* p = text.data();
    const char* end = p + text.size();
    efio::Event e;
    while (const void* nl = std::memchr(p, '\n', static_cast<std::size_t>(end - p))) {
      const char* line_end = static_cast<const char*>(nl);
      errors += efio::ecd::parseEventLine(std::string_view(p, static_cast<std::size_t>(line_end - p)), 240, 180, e) !=
                efio::ecd::LineError::None;
      sum += e.t + e.x;
      p = line_end + 1;
    }
    if (errors) state.SkipWithError("parse error");
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kLines));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * text.size()));
}

// The whole path of the ECD source: buffered file reading + parsing (file in page cache).
void BM_ReadEventsFile(benchmark::State& state) {
  const auto path = std::filesystem::temp_directory_path() / "efio-bench-events.txt";
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    std::fwrite(eventText().data(), 1, eventText().size(), f);
    std::fclose(f);
  }
  for (auto _ : state) {
    efio::ecd::LineReader reader(path.string());
    std::string_view line;
    efio::Event e;
    std::int64_t sum = 0;
    std::size_t errors = 0;
    while (reader.next(line)) {
      errors += efio::ecd::parseEventLine(line, 240, 180, e) != efio::ecd::LineError::None;
      sum += e.t + e.x;
    }
    if (errors) state.SkipWithError("parse error");
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kLines));
  std::filesystem::remove(path);
}

// The ECD source itself over a folder of these events: reading, parsing, the order check
// and the 50 ms batches, as efio_run gets them.
void BM_EcdSourceEvents(benchmark::State& state) {
  const auto folder = std::filesystem::temp_directory_path() / "efio-bench-ecd-folder";
  std::filesystem::create_directories(folder);
  {
    std::FILE* f = std::fopen((folder / "events.txt").c_str(), "wb");
    std::fwrite(eventText().data(), 1, eventText().size(), f);
    std::fclose(f);
  }
  for (auto _ : state) {
    efio::ecd::EcdSource source(folder);
    std::size_t events = 0;
    while (const auto batch = source.next()) events += batch->events.size();
    if (events != kLines) state.SkipWithError("events lost");
    benchmark::DoNotOptimize(events);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kLines));
  std::filesystem::remove_all(folder);
}

}  // namespace

BENCHMARK(BM_MemchrLineScan)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ParseEventLines)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadEventsFile)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EcdSourceEvents)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
