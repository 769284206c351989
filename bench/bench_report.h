// A Google Benchmark reporter that also keeps each benchmark's median wall time, so a benchmark
// can print its figures as ratios against a baseline measured in the same run.
#pragma once

#include <benchmark/benchmark.h>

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

} // namespace wavelod::bench
