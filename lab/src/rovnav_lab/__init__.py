"""rovnav lab: deterministic lockstep mission runs, reports and benchmarks."""
