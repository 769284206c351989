// A Google Benchmark reporter that also keeps each benchmark's median wall time, so a benchmark
// can print its figures as ratios against a baseline measured in the same run.
#pragma once

#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>

namespace wavelod::bench
{

class MedianReporter : public benchmark::ConsoleReporter
{
public:
    MedianReporter() : benchmark::ConsoleReporter(OO_Tabular) {}

    void ReportRuns(const std::vector<Run>& runs) override
    {
        for (const Run& run : runs)
            if (run.run_type == Run::RT_Aggregate && run.aggregate_name == "median")
                seconds[run.run_name.function_name +
                        (run.run_name.args.empty() ? "" : "/" + run.run_name.args)] =
                    run.GetAdjustedRealTime() * secondsPerUnit(run.time_unit);
        ConsoleReporter::ReportRuns(runs);
    }

    std::map<std::string, double> seconds; // "name" or "name/args" -> median seconds

    // Prints every benchmark's median and its ratio to `baseline`'s; false when the baseline did
    // not run (filtered out).
    bool printRatios(const std::string& baseline) const
    {
        auto it = seconds.find(baseline);
        if (it == seconds.end())
            return false;
        std::printf("\n%-42s %10s %12s\n", "benchmark (median)", "seconds", "x baseline");
        for (const auto& [name, s] : seconds)
            std::printf("%-42s %10.3f %12.2f\n", name.c_str(), s, s / it->second);
        return true;
    }

private:
    static double secondsPerUnit(benchmark::TimeUnit unit)
    {
        switch (unit)
        {
        case benchmark::kNanosecond:
            return 1e-9;
        case benchmark::kMicrosecond:
            return 1e-6;
        case benchmark::kMillisecond:
            return 1e-3;
        case benchmark::kSecond:
            return 1.0;
        }
        return 1.0;
    }
};

// The benchmarks here time whole operations on large meshes: one iteration each, median of 3.
inline benchmark::internal::Benchmark* medianOfThree(benchmark::internal::Benchmark* b)
{
    return b->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(3)->ReportAggregatesOnly();
}

} // namespace wavelod::bench
